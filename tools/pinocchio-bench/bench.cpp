// Pinocchio speed baseline for shri (opt-in tool, see README.md / build.sh).
//
//   bench ROBOT.urdf|ROBOT.model [--frame NAME] [--inputs N] [--seed S] [--min-time SEC] [--check]
//
// Loads the URDF with a fixed base (no root joint; <mimic> joints independent):
// a .urdf is converted by the helper `urdf2model` (next to this binary, or
// $URDF2MODEL) into a Boost binary archive that is then loaded here (see
// urdf2model.cpp for why: Eigen ABI of -march=native vs the wheel's library).
// It
// draws N (default 1000) seeded random inputs (q = pinocchio::randomConfiguration
// within the URDF limits, qd, qdd, tau uniform in [-2, 2]) and, after a warm-up,
// measures the mean time per call, cycling through the inputs, of:
//
//   fk        forwardKinematics(model, data, q)
//   jacobian  forwardKinematics(model, data, q)
//             + computeFrameJacobian(model, data, q, ee, LOCAL_WORLD_ALIGNED, J)
//             ee = the last leaf BODY frame (a BODY frame no other frame hangs
//             from, highest index) or --frame NAME
//   rnea      rnea(model, data, q, qd, qdd)
//   crba      crba(model, data, q)      (upper triangle only, not symmetrised)
//   coriolis  computeCoriolisMatrix(model, data, q, qd)
//   gravity   computeGeneralizedGravity(model, data, q)
//   aba       aba(model, data, q, qd, tau)
//
// Each quantity is timed in 10 batches of >= --min-time/10 seconds (default
// total 1 s); the reported value is the mean over all timed calls, in ns
// ("min_batch" repeats the figures as the lowest batch mean). Prints one JSON
// object on stdout. --check also prints (stderr) the results of the
// first input, to be compared with the Python bindings.
//
// The algorithms are header-only templates instantiated here with -O3
// -march=native (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION is deliberately not
// defined); this binary links no pinocchio library at all.

#include <pinocchio/serialization.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <random>
#include <set>
#include <string>
#include <vector>
#include <unistd.h>
#include <limits.h>

using namespace pinocchio;

static volatile double g_sink = 0.0;

struct Timing {
  double mean;       // mean ns per call over all timed calls
  double min_batch;  // lowest batch mean (less sensitive to a noisy machine)
};

template <class F>
static Timing time_ns(F &&f, std::size_t n_inputs, double min_time) {
  using clk = std::chrono::steady_clock;
  // warm-up: two passes over the inputs and at least 0.1 s
  {
    auto t0 = clk::now();
    std::size_t i = 0;
    while (i < 2 * n_inputs || std::chrono::duration<double>(clk::now() - t0).count() < 0.1) {
      f(i % n_inputs);
      ++i;
    }
  }
  const int batches = 10;
  double total_ns = 0.0, best = 1e300;
  unsigned long long total_calls = 0;
  for (int b = 0; b < batches; ++b) {
    std::size_t calls = 0;
    auto t0 = clk::now();
    double el = 0.0;
    do {
      for (std::size_t k = 0; k < n_inputs; ++k) f(k);
      calls += n_inputs;
      el = std::chrono::duration<double>(clk::now() - t0).count();
    } while (el < min_time / batches);
    total_ns += el * 1e9;
    total_calls += calls;
    best = std::min(best, el * 1e9 / double(calls));
  }
  return Timing{total_ns / double(total_calls), best};
}

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s ROBOT.urdf [--frame NAME] [--inputs N] [--seed S] [--min-time SEC] [--check]\n", argv[0]);
    return 2;
  }
  std::string urdf = argv[1], frame_name;
  std::size_t n_inputs = 1000;
  unsigned seed = 0;
  double min_time = 1.0;
  bool check = false;
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", a.c_str()); std::exit(2); }
      return argv[++i];
    };
    if (a == "--frame") frame_name = next();
    else if (a == "--inputs") n_inputs = std::stoul(next());
    else if (a == "--seed") seed = unsigned(std::stoul(next()));
    else if (a == "--min-time") min_time = std::stod(next());
    else if (a == "--check") check = true;
    else { std::fprintf(stderr, "unknown argument %s\n", a.c_str()); return 2; }
  }

  Model model;
  if (urdf.size() > 5 && urdf.substr(urdf.size() - 5) == ".urdf") {
    std::string conv;
    if (const char *e = std::getenv("URDF2MODEL")) conv = e;
    else {
      char buf[PATH_MAX];
      ssize_t len = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
      if (len <= 0) { std::fprintf(stderr, "cannot locate urdf2model\n"); return 2; }
      buf[len] = 0;
      conv = std::string(buf);
      conv = conv.substr(0, conv.find_last_of('/') + 1) + "urdf2model";
    }
    char tmpl[] = "/tmp/pinocchio-bench-XXXXXX";
    int fd = mkstemp(tmpl);
    if (fd < 0) { std::perror("mkstemp"); return 2; }
    close(fd);
    std::string cmd = "'" + conv + "' '" + urdf + "' '" + tmpl + "'";
    if (std::system(cmd.c_str()) != 0) { std::fprintf(stderr, "failed: %s\n", cmd.c_str()); unlink(tmpl); return 2; }
    model.loadFromBinary(tmpl);
    unlink(tmpl);
  } else {
    model.loadFromBinary(urdf);
  }
  Data data(model);

  // end-effector frame
  FrameIndex ee = 0;
  if (!frame_name.empty()) {
    if (!model.existFrame(frame_name, BODY)) { std::fprintf(stderr, "no BODY frame %s\n", frame_name.c_str()); return 2; }
    ee = model.getFrameId(frame_name, BODY);
  } else {
    std::set<FrameIndex> parents;
    for (std::size_t f = 0; f < model.frames.size(); ++f) parents.insert(model.frames[f].parentFrame);
    for (std::size_t f = 0; f < model.frames.size(); ++f)
      if (model.frames[f].type == BODY && !parents.count(f)) ee = f;
  }

  // inputs
  std::srand(seed);  // randomConfiguration uses std::rand
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::VectorXd lo = model.lowerPositionLimit, hi = model.upperPositionLimit;
  for (Eigen::Index k = 0; k < lo.size(); ++k) {  // unbounded (continuous) -> [-pi, pi] on the angle
    if (!std::isfinite(lo[k]) || !std::isfinite(hi[k]) || !(hi[k] > lo[k])) { lo[k] = -M_PI; hi[k] = M_PI; }
  }
  std::vector<Eigen::VectorXd> Q, V, A, T;
  for (std::size_t i = 0; i < n_inputs; ++i) {
    Q.push_back(randomConfiguration(model, lo, hi));
    Eigen::VectorXd v(model.nv), a(model.nv), t(model.nv);
    for (int k = 0; k < model.nv; ++k) { v[k] = u(rng); a[k] = u(rng); t[k] = u(rng); }
    V.push_back(v); A.push_back(a); T.push_back(t);
  }
  Data::Matrix6x J(6, model.nv);
  J.setZero();

  if (check) {
    const auto &q = Q[0], &v = V[0], &a = A[0], &t = T[0];
    Eigen::IOFormat fmt(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", ", ", "", "", "[", "]");
    std::cerr << "ee_frame " << model.frames[ee].name << "\nq " << q.transpose().format(fmt)
              << "\nqd " << v.transpose().format(fmt) << "\nqdd " << a.transpose().format(fmt)
              << "\ntau " << t.transpose().format(fmt) << "\n";
    std::cerr << "rnea " << rnea(model, data, q, v, a).transpose().format(fmt) << "\n";
    std::cerr << "aba " << aba(model, data, q, v, t).transpose().format(fmt) << "\n";
    std::cerr << "gravity " << computeGeneralizedGravity(model, data, q).transpose().format(fmt) << "\n";
    crba(model, data, q);
    std::cerr << "crba_diag " << data.M.diagonal().transpose().format(fmt) << "\n";
    std::cerr << "coriolis_row0 " << computeCoriolisMatrix(model, data, q, v).row(0).format(fmt) << "\n";
    forwardKinematics(model, data, q);
    computeFrameJacobian(model, data, q, ee, LOCAL_WORLD_ALIGNED, J);
    std::cerr << "jacobian_row0 " << J.row(0).format(fmt) << "\n";
  }

  Timing fk = time_ns([&](std::size_t i) { forwardKinematics(model, data, Q[i]); g_sink = data.oMi[model.njoints - 1].translation()[0]; }, n_inputs, min_time);
  Timing jac = time_ns([&](std::size_t i) {
    forwardKinematics(model, data, Q[i]);
    computeFrameJacobian(model, data, Q[i], ee, LOCAL_WORLD_ALIGNED, J);
    g_sink = J(0, 0);
  }, n_inputs, min_time);
  Timing t_rnea = time_ns([&](std::size_t i) { g_sink = rnea(model, data, Q[i], V[i], A[i])[0]; }, n_inputs, min_time);
  Timing t_crba = time_ns([&](std::size_t i) { g_sink = crba(model, data, Q[i])(0, 0); }, n_inputs, min_time);
  Timing t_cor = time_ns([&](std::size_t i) { g_sink = computeCoriolisMatrix(model, data, Q[i], V[i])(0, 0); }, n_inputs, min_time);
  Timing t_grav = time_ns([&](std::size_t i) { g_sink = computeGeneralizedGravity(model, data, Q[i])[0]; }, n_inputs, min_time);
  Timing t_aba = time_ns([&](std::size_t i) { g_sink = aba(model, data, Q[i], V[i], T[i])[0]; }, n_inputs, min_time);

  std::string robot = urdf.substr(urdf.find_last_of('/') + 1);
  robot = robot.substr(0, robot.find_last_of('.'));
  auto fields = [&](double Timing::*m) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "\"fk\": %.1f, \"jacobian\": %.1f, \"rnea\": %.1f, \"crba\": %.1f, \"coriolis\": %.1f, "
                  "\"gravity\": %.1f, \"aba\": %.1f",
                  fk.*m, jac.*m, t_rnea.*m, t_crba.*m, t_cor.*m, t_grav.*m, t_aba.*m);
    return std::string(buf);
  };
  std::printf("{\"robot\": \"%s\", \"nv\": %d, %s, \"min_batch\": {%s}, \"ee_frame\": \"%s\", "
              "\"inputs\": %zu, \"pinocchio\": \"%s\"}\n",
              robot.c_str(), model.nv, fields(&Timing::mean).c_str(), fields(&Timing::min_batch).c_str(),
              model.frames[ee].name.c_str(), n_inputs, PINOCCHIO_VERSION);
  return 0;
}
