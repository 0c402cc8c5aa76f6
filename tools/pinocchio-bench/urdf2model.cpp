// URDF -> Pinocchio model archive, for bench.cpp (see README.md).
//
//   urdf2model ROBOT.urdf OUT.model
//
// Built WITHOUT -march=native so that its Eigen ABI (16-byte alignment) matches
// libpinocchio_parsers of the `pin` wheel, which fills the Model in place.
// bench.cpp is built with -march=native (32-byte alignment with AVX), a
// different ABI: it must not share a Model object with the wheel's library,
// so the model crosses over as a Boost binary archive (element-wise, layout-free).
// Fixed base (no root joint); <mimic> joints are independent (mimic=false).
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/serialization.hpp>
#include <cstdio>

int main(int argc, char **argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s ROBOT.urdf OUT.model\n", argv[0]);
    return 2;
  }
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], model, /*verbose=*/false, /*mimic=*/false);
  model.saveToBinary(argv[2]);
  return 0;
}
