//! `cargo xtask`: the project's automation, as plain functions over
//! processes (no dependency on the project's crates).
//!
//! ```text
//! cargo xtask ci       fmt check, clippy -D warnings, `test`, docs -D warnings
//! cargo xtask test     the workspace's tests with all features (unit, integration,
//!                      doc), then every crate built and tested on its own
//! cargo xtask bench    criterion benches of shri-dynamics + `shri dynamics bench` summaries
//! cargo xtask repro    the main job: runs the reproduction and writes out/repro/
//! cargo xtask conformance [ROBOTS_DIR]
//!                      opt-in: compare `shri dynamics eval` with Pinocchio
//!                      (needs Python and `pip install pin numpy`)
//! ```

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

type Result<T> = std::result::Result<T, String>;

/// Every member but xtask: each is built and tested on its own by `test`
/// (with its default features, and with `--no-default-features` when its
/// defaults are not empty).
const CRATES: &[&str] = &[
    "shri-core",
    "shri-dynamics",
    "shri-nn",
    "shri-blf",
    "shri-riccati",
    "shri-impedance",
    "shri-aan",
    "shri-plant",
    "shri-bridge-zenoh",
    "shri",
];
/// Crates with criterion benches (`cargo xtask bench`).
const BENCHED: &[&str] = &[
    "shri-dynamics",
    "shri-nn",
    "shri-blf",
    "shri-riccati",
    "shri-impedance",
    "shri-aan",
    "shri-plant",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("$ {}", render(cmd));
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| format!("{}: {e}", render(cmd)))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`{}` failed ({status})", render(cmd)))
    }
}

fn output(cmd: &mut Command) -> Result<String> {
    eprintln!("$ {}", render(cmd));
    let out = cmd
        .current_dir(root())
        .output()
        .map_err(|e| format!("{}: {e}", render(cmd)))?;
    if !out.status.success() {
        return Err(format!(
            "`{}` failed: {}",
            render(cmd),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn render(cmd: &Command) -> String {
    let mut s = cmd.get_program().to_string_lossy().into_owned();
    for a in cmd.get_args() {
        s.push(' ');
        s.push_str(&a.to_string_lossy());
    }
    s
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// The member's folder (`shri` is `crates/cli`).
fn crate_dir(krate: &str) -> PathBuf {
    let short = match krate {
        "shri" => "cli",
        k => k.strip_prefix("shri-").unwrap_or(k),
    };
    root().join("crates").join(short)
}

/// Whether the crate's manifest declares a non-empty `default` feature set.
fn has_default_features(krate: &str) -> Result<bool> {
    let path = crate_dir(krate).join("Cargo.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut in_features = false;
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') {
            in_features = line == "[features]";
        } else if in_features {
            if let Some(v) = line.strip_prefix("default") {
                let v = v.trim_start();
                if let Some(v) = v.strip_prefix('=') {
                    let v = v.trim();
                    return Ok(!(v.starts_with('[') && v[1..].trim_start().starts_with(']')));
                }
            }
        }
    }
    Ok(false)
}

/// All tests: the workspace with every feature of every crate (unit,
/// integration, bench targets in test mode, doctests), then each crate
/// alone, as a user who depends on it gets it: its default features (and
/// no default features when those differ), its own dependency features.
fn test() -> Result<()> {
    run(cargo().args(["test", "--workspace", "--all-targets", "--all-features"]))?;
    run(cargo().args(["test", "--workspace", "--doc", "--all-features"]))?;
    for krate in CRATES {
        run(cargo().args(["test", "-p", krate]))?;
        if has_default_features(krate)? {
            run(cargo().args(["test", "-p", krate, "--no-default-features"]))?;
        } else {
            eprintln!(
                "xtask: {krate} has no default features: the run above is also its --no-default-features run"
            );
        }
    }
    Ok(())
}

/// What CI runs (`.ci/run`): fmt, clippy `-D warnings` (default and all
/// features), every test of [`test`], docs with `-D warnings`.
fn ci() -> Result<()> {
    run(cargo().args(["fmt", "--all", "--", "--check"]))?;
    for features in [None, Some("--all-features")] {
        let mut clippy = cargo();
        clippy.args(["clippy", "--workspace", "--all-targets"]);
        clippy.args(features);
        run(clippy.args(["--", "-D", "warnings"]))?;
    }
    test()?;
    run(cargo()
        .args(["doc", "--workspace", "--no-deps", "--all-features"])
        .env("RUSTDOCFLAGS", "-D warnings"))?;
    Ok(())
}

fn shri_release() -> Result<PathBuf> {
    run(cargo().args(["build", "--release", "-p", "shri"]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    let target = if target.is_absolute() {
        target
    } else {
        root().join(target)
    };
    Ok(target.join("release/shri"))
}

fn bench() -> Result<()> {
    let mut bench = cargo();
    bench.arg("bench");
    for krate in BENCHED {
        bench.args(["-p", krate]);
    }
    run(&mut bench)?;
    let shri = shri_release()?;
    let mut urdfs = vec![root().join("crates/dynamics/robots/arm7.urdf")];
    let shared = root().join("../shared/robots");
    for f in ["iiwa14.urdf", "g1_29dof.urdf"] {
        if shared.join(f).exists() {
            urdfs.push(shared.join(f));
        }
    }
    for u in urdfs {
        let out = output(
            Command::new(&shri)
                .args(["dynamics", "bench", "--json", "--urdf"])
                .arg(&u),
        )?;
        print!("{out}");
    }
    Ok(())
}

fn repro() -> Result<()> {
    let shri = shri_release()?;
    let out_dir = root().join("out/repro");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let robots = [
        "rrp",
        "two_link_ch3",
        "two_link_ch4",
        "two_link_ch5",
        "two_link_ch6",
        "arm7",
        "tree",
    ];
    let mut report = String::from(
        "# shri reproduction report\n\nStage 1 (dynamics foundation): every robot of the thesis's case studies, \
         evaluated by `shri dynamics eval` on seeded samples (`<robot>.out.json`, schema version 1), checked by \
         `shri dynamics check` and timed by `shri dynamics bench`; then the baseline simulations and the case \
         studies of chapters 2–6.\n\n## Timing (mean ns per call)\n\n\
         | robot | DoF | fk | jacobian | rnea | crba | coriolis | gravity | aba |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut checks = String::from(
        "\n## Self-consistency (20 seeded states each)\n\n\
         | robot | min λ(M) ratio | RNEA∘ABA residual | Ṁ − 2C skew residual | power balance residual |\n|---|---|---|---|---|\n",
    );
    for r in robots {
        let urdf = root().join(format!("crates/dynamics/robots/{r}.urdf"));
        let inp = out_dir.join(format!("{r}.in.json"));
        let outp = out_dir.join(format!("{r}.out.json"));
        run(Command::new(&shri)
            .args([
                "dynamics",
                "sample",
                "--samples",
                "20",
                "--seed",
                "1",
                "--urdf",
            ])
            .arg(&urdf)
            .arg("--out")
            .arg(&inp))?;
        run(Command::new(&shri)
            .args(["dynamics", "eval", "--urdf"])
            .arg(&urdf)
            .arg("--inputs")
            .arg(&inp)
            .arg("--out")
            .arg(&outp))?;
        let b = output(
            Command::new(&shri)
                .args(["dynamics", "bench", "--json", "--calls", "20000", "--urdf"])
                .arg(&urdf),
        )?;
        let c = output(
            Command::new(&shri)
                .args(["dynamics", "check", "--json", "--urdf"])
                .arg(&urdf),
        )?;
        // tiny extraction from the flat JSON objects the CLI prints
        let field = |doc: &str, k: &str| -> String {
            doc.split(&format!("\"{k}\":"))
                .nth(1)
                .and_then(|t| t.split([',', '}']).next())
                .unwrap_or("?")
                .to_string()
        };
        let get = |k: &str| field(&b, k);
        let sci = |k: &str| {
            field(&c, k)
                .parse::<f64>()
                .map(|v| format!("{v:.2e}"))
                .unwrap_or_else(|_| "?".into())
        };
        checks.push_str(&format!(
            "| {r} | {} | {} | {} | {} |\n",
            sci("min_mass_eigen_ratio"),
            sci("max_rnea_aba_rel"),
            sci("max_skew_rel"),
            sci("max_power_rel")
        ));
        report.push_str(&format!(
            "| {r} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            get("nv"),
            get("fk"),
            get("jacobian"),
            get("rnea"),
            get("crba"),
            get("coriolis"),
            get("gravity"),
            get("aba")
        ));
    }
    report.push_str("\nTimes are mean ns per call on this machine (`shri dynamics bench`, 20 000 calls, seed 42).\n");
    report.push_str(&checks);
    report.push_str(
        "\nResiduals are relative (see `shri dynamics check --help`); the skew and power residuals use central \
         differences with h = 1e-6, so about 1e-9 is their floor.\n",
    );
    report.push_str("\n## Baseline simulations\n\n");
    for case in ["ct-pd-two-link", "ct-pd-rrp-motors"] {
        let dir = out_dir.join(case);
        run(Command::new(&shri)
            .args(["repro", "--case", case, "--out"])
            .arg(&dir)
            .arg("--scenarios")
            .arg(root().join("scenarios")))?;
        report.push_str(&format!(
            "* `{case}` (scenarios/{case}.toml): `{case}/trace.csv`, `{case}/metrics.json`, \
             ![positions]({case}/positions.png) ![inputs]({case}/inputs.png)\n"
        ));
    }
    report.push_str(&constrained_cases(&shri, &out_dir)?);
    let path = out_dir.join("REPORT.md");
    std::fs::write(&path, report).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// One claim of the thesis checked against a metric of a case's metrics.json.
struct Claim {
    /// What the thesis says (with the ERRATA correction where one applies).
    text: &'static str,
    /// The metric.
    metric: &'static str,
    /// The metric must be below this to hold (`None`: reported only).
    below: Option<f64>,
    /// The metric must be above this to hold.
    above: Option<f64>,
}

/// The case studies of chapters 2, 3 and 5: run each, then a table of the thesis's
/// claims beside the measured values, and the plots.
fn constrained_cases(shri: &Path, out_dir: &Path) -> Result<String> {
    let claim = |text, metric, below| Claim {
        text,
        metric,
        below,
        above: None,
    };
    let claim_above = |text, metric, above| Claim {
        text,
        metric,
        below: None,
        above: Some(above),
    };
    let ch6_plots: &[&str] = &[
        "positions.png",
        "velocities.png",
        "errors.png",
        "velocity_errors.png",
        "uncertainty.png",
        "control.png",
        "human.png",
        "weights.png",
    ];
    let cases: [(&str, &str, Vec<Claim>, &[&str]); 13] = [
        (
            "ch2-case1",
            "§2.4.1: RRP arm with DC motors, (2.45) constraints, saturated inputs",
            vec![
                claim(
                    "q never leaves (k̲_o, k̄_o): max |ξ| < 1",
                    "max_abs_xi",
                    Some(1.0),
                ),
                claim(
                    "errors converge to near zero within 2 s: max |e₁| for t ≥ 2 s ≤ 0.05 rad",
                    "max_abs_e1_after_2s",
                    Some(0.05),
                ),
                claim("NN weights bounded: max ‖Ŵ‖", "max_weight_norm", None),
                claim("estimates bounded: max D̂_r", "max_dr_hat", None),
                claim(
                    "peak commanded voltage |u| (V; the plant limits it to u_M)",
                    "peak_input",
                    None,
                ),
            ],
            &[
                "position_1.png",
                "position_2.png",
                "position_3.png",
                "error_1.png",
                "voltages.png",
                "weights.png",
                "estimates.png",
            ],
        ),
        (
            "ch2-case2",
            "§2.4.2: tight constraints a_o = [0.005, 0.01, 0.008], no saturation, 25 s",
            vec![
                claim(
                    "errors never violate the constraints: max |ξ| < 1",
                    "max_abs_xi",
                    Some(1.0),
                ),
                claim(
                    "joint 1: |e₁| < a_o for good after (s)",
                    "settle_time_0",
                    None,
                ),
                claim(
                    "joint 2: |e₁| < a_o for good after (s)",
                    "settle_time_1",
                    None,
                ),
                claim(
                    "joint 3: |e₁| < a_o for good after (s)",
                    "settle_time_2",
                    None,
                ),
            ],
            &["error_1.png", "error_2.png", "error_3.png", "torques.png"],
        ),
        (
            "ch3-case1",
            "§3.6.1: two-link arm, |q̇| < k_v = 3 rad/s, c₁, k_c from the corrected feasibility check",
            vec![
                claim(
                    "velocity never violates the constraint: max |q̇|/k_v < 1",
                    "max_velocity_ratio",
                    Some(1.0),
                ),
                claim(
                    "z stays inside ±k_c: max |z|/k_c < 1",
                    "max_abs_z_ratio",
                    Some(1.0),
                ),
                claim(
                    "tracking error over the last 2 s (rad)",
                    "max_abs_e_last_20pct",
                    None,
                ),
                claim("NN weights bounded: max ‖ω̂‖", "max_weight_norm", None),
            ],
            &[
                "position_1.png",
                "velocity_1.png",
                "z_1.png",
                "weights.png",
                "torques.png",
            ],
        ),
        (
            "ch3-case2",
            "§3.6.2: asymmetric time-varying velocity bounds (3.34), control (3.33)",
            vec![claim(
                "q̇ stays inside [k̲_v, k̄_v]: max |z|/k_w < 1",
                "max_velocity_ratio",
                Some(1.0),
            )],
            &["velocity_1.png", "velocity_2.png", "z_1.png", "z_2.png"],
        ),
        (
            "ch3-case3",
            "§3.6.3: secant vs log barrier, k_c = 2.5, c₁ = 2",
            vec![
                claim(
                    "sBLF needs less control than the log-BLF: peak barrier-term ratio sBLF/log < 1 (ERRATA: holds only while |z| < 0.486 k_c)",
                    "barrier_term_peak_ratio",
                    Some(1.0),
                ),
                claim(
                    "max |z|/k_c of the sBLF run (the ERRATA condition)",
                    "max_abs_z_ratio",
                    Some(0.486),
                ),
                claim(
                    "both runs keep |q̇| < k_v: sBLF max |q̇|/k_v",
                    "max_velocity_ratio",
                    Some(1.0),
                ),
                claim("log-BLF max |q̇|/k_v", "cmp_max_velocity_ratio", Some(1.0)),
            ],
            &["compare_barrier_term_1.png", "compare_velocity_1.png"],
        ),
        (
            "ch5",
            "§5.5: iDRE plan on the environment (5.33) (corrected A), IK, position control (5.28) corrected",
            vec![
                claim("λ(t₀)₁ (ERRATA: −8.80217)", "lambda0_0", None),
                claim("λ(t₀)₂ (ERRATA: −139.40772)", "lambda0_1", None),
                claim("λ(t₀)₃ (ERRATA: −1.30107)", "lambda0_2", None),
                claim("λ(t₀)₄ (ERRATA: −50.85129)", "lambda0_3", None),
                claim("cost (5.25) (ERRATA: ≈ 252.0)", "cost", None),
                claim("largest |f_e| component (ERRATA: ≈ 3.81 N)", "max_fe", None),
                claim(
                    "the plan reaches X_f: ‖X(t_f) − X_f‖ < 1e-8",
                    "endpoint_error",
                    Some(1e-8),
                ),
                claim(
                    "tracking error → 0: max |e| over the last 1 s < 1e-6 rad",
                    "max_abs_tracking_error_last_1s",
                    Some(1e-6),
                ),
            ],
            &[
                "positions.png",
                "errors.png",
                "force.png",
                "end_effector.png",
            ],
        ),
        (
            "ch4",
            "§4.4: neural adaptive impedance (Theorem 4.2, Algorithm 4.1 with B̂ ≥ B_min), human limb (4.4) with relative damping, against a fixed impedance",
            vec![
                claim(
                    "‖e₁(t)‖ < κ_e throughout: max ‖e₁‖/κ_e < 1 (the maximum is ‖e₁(0)‖ = 0.566 m)",
                    "max_e1_over_kappa",
                    Some(1.0),
                ),
                claim(
                    "e₁ ultimately bounded: max ‖e₁‖ over the last quarter (m)",
                    "max_e1_norm_last_quarter",
                    None,
                ),
                claim("NN weights bounded: max ‖Ŵ₁‖", "max_w1_norm", None),
                claim(
                    "impedance stays positive: min B̂_r (N s/m; floor B_min = 0.5)",
                    "min_damping",
                    None,
                ),
                claim("max B̂_r (N s/m)", "max_damping", None),
                claim(
                    "human force RMS, first quarter (N; K_in ramps it up from 0)",
                    "human_force_rms_first_quarter",
                    None,
                ),
                claim(
                    "human force RMS, last quarter (N)",
                    "human_force_rms_last_quarter",
                    None,
                ),
                claim(
                    "the human's force falls over the run: last/first quarter RMS < 1",
                    "human_force_rms_last_over_first_quarter",
                    Some(1.0),
                ),
                claim(
                    "fixed impedance B̂_r(0), K̂_r(0): human force RMS, last quarter (N)",
                    "human_force_rms_last_quarter_fixed",
                    None,
                ),
                claim(
                    "adapting the impedance lowers the human's force: adaptive/fixed last-quarter RMS < 1",
                    "human_force_rms_last_quarter_adaptive_over_fixed",
                    Some(1.0),
                ),
                claim(
                    "max |x − x_d| over the last quarter (m)",
                    "max_tracking_error_last_quarter",
                    None,
                ),
            ],
            &[
                "positions.png",
                "velocities.png",
                "path.png",
                "model_following_error.png",
                "damping.png",
                "stiffness.png",
                "human_force.png",
                "nn.png",
            ],
        ),
        (
            "ch4-fixed-impedance",
            "baseline the thesis lacks: §4.4 with the same inner loop and B_r, K_r fixed at the adaptive law's initial values",
            vec![
                claim(
                    "‖e₁(t)‖ < κ_e throughout: max ‖e₁‖/κ_e < 1",
                    "max_e1_over_kappa",
                    Some(1.0),
                ),
                claim("B_r (N s/m)", "min_damping", None),
                claim("K_r (N/m)", "min_stiffness", None),
                claim(
                    "human force RMS, last quarter (N)",
                    "human_force_rms_last_quarter",
                    None,
                ),
            ],
            &["human_force.png", "model_following_error.png"],
        ),
        (
            "workspace-limits",
            "issue 7: the §2.4 arm and chapter-2 controller with joint intervals derived from a capsule workspace and a forbidden torso box (certified, shri_blf::workspace), ∩ (2.45) funnel",
            vec![
                claim(
                    "the joint constraints are never violated: max |ξ| < 1",
                    "max_abs_xi",
                    Some(1.0),
                ),
                claim_above(
                    "every tracked body stays inside the workspace by the margin: min signed clearance > 0.01 m",
                    "min_allowed_clearance",
                    0.01,
                ),
                claim_above(
                    "… and out of the torso by the margin: min signed clearance > 0.01 m",
                    "min_forbidden_clearance",
                    0.01,
                ),
                claim(
                    "narrowest derived interval along q_d (rad or m)",
                    "min_interval_width",
                    None,
                ),
                claim(
                    "largest ratio of the two sides of a derived interval (asymmetry near the torso)",
                    "max_asymmetry",
                    None,
                ),
                claim("max |e₁| for t ≥ 2 s", "max_abs_e1_after_2s", None),
            ],
            &[
                "path.png",
                "clearances.png",
                "position_1.png",
                "position_2.png",
                "position_3.png",
            ],
        ),
        (
            "ch6",
            "§6.6 as printed (ERRATA robot: M₀ of the classic two-link arm, true plant 0.8·M₀; f_h = 2 + 4‖e‖ + 3‖ė‖; ι = 100), AAN law (6.19) corrected, against the plain law (6.14)",
            vec![
                claim(
                    "the tracking error enters the 0.01 rad bound and stays: exits after entry = 0",
                    "error_bound_exits_after_entry",
                    Some(0.5),
                ),
                claim("entered the bound at (s)", "error_bound_entered_at", None),
                claim(
                    "max |e| over the last 5 s (rad; ERRATA's independent run ≈ 1e-3)",
                    "max_abs_e_last_5s",
                    None,
                ),
                claim(
                    "‖E‖ over the last 5 s inside Theorem 6.1's residual radius ζ‖ε*‖: max ‖E‖ (rad, rad/s)",
                    "max_norm_E_last_5s",
                    None,
                ),
                claim(
                    "Theorem 6.1's radius ζ‖ε*‖ with ε* measured over the last 5 s",
                    "theory_radius_last_5s",
                    None,
                ),
                claim(
                    "estimated uncertainty f̂ tracks the true f of (6.8): correlation over the last 5 s (ERRATA ≈ 0.9998)",
                    "uncertainty_correlation_last_5s",
                    None,
                ),
                claim("robot's share of the work, AAN", "robot_work_share", None),
                claim(
                    "robot's share of the work, plain law (6.14)",
                    "robot_work_share_no_aan",
                    None,
                ),
                claim(
                    "change of the robot's share due to the AAN term (ERRATA: +2e-7, no effect)",
                    "robot_work_share_change",
                    None,
                ),
            ],
            ch6_plots,
        ),
        (
            "ch6-no-aan",
            "baseline the thesis lacks: §6.6 with the plain law (6.14) (+σ), no AAN term",
            vec![
                claim("max |e| over the last 5 s (rad)", "max_abs_e_last_5s", None),
                claim("robot's share of the work", "robot_work_share", None),
            ],
            &["errors.png", "uncertainty.png"],
        ),
        (
            "ch6-patient",
            "§6.6's robot and controller with a simulated patient (saturated, lagged PD toward q_d; our model), AAN with ι = 0.1, against the plain law",
            vec![
                claim(
                    "the AAN term lowers the robot's share of the work: share(AAN) − share(plain) < 0",
                    "robot_work_share_change",
                    Some(0.0),
                ),
                claim_above(
                    "at the cost of a larger error: max |e| last 5 s, AAN − plain > 0 (rad)",
                    "max_abs_e_last_5s_change",
                    0.0,
                ),
                claim("robot's share of the work, AAN", "robot_work_share", None),
                claim(
                    "robot's share of the work, plain law",
                    "robot_work_share_no_aan",
                    None,
                ),
                claim(
                    "change of the robot's own work W_r (J; the share falls mostly because the patient works more)",
                    "robot_work_change",
                    None,
                ),
                claim(
                    "change of the patient's work W_h (J)",
                    "human_work_change",
                    None,
                ),
                claim(
                    "max |e| over the last 5 s, AAN (rad)",
                    "max_abs_e_last_5s",
                    None,
                ),
                claim(
                    "fraction of the run the patient's torque is at its limit",
                    "patient_near_limit_fraction",
                    None,
                ),
            ],
            ch6_plots,
        ),
        (
            "ch6-patient-no-aan",
            "the simulated patient with the plain law (6.14): the robot does almost everything",
            vec![
                claim("max |e| over the last 5 s (rad)", "max_abs_e_last_5s", None),
                claim("robot's share of the work", "robot_work_share", None),
            ],
            &["errors.png", "human.png"],
        ),
    ];
    let mut md = String::from(
        "\n## Case studies (chapters 2 to 6)\n\n\
         Each case runs its scenario file (`scenarios/<case>.toml`) with `shri repro --case`, writing \
         `<case>/trace.csv`, `<case>/metrics.json` and the plots. Claims are the thesis's, read through \
         ERRATA; a claim with a threshold is checked (✓/✗), the others are reported.\n",
    );
    for (case, title, claims, plots) in cases {
        let dir = out_dir.join(case);
        let status = Command::new(shri)
            .args(["repro", "--case", case, "--out"])
            .arg(&dir)
            .arg("--scenarios")
            .arg(root().join("scenarios"))
            .current_dir(root())
            .status()
            .map_err(|e| format!("{case}: {e}"))?;
        md.push_str(&format!("\n### `{case}` — {title}\n\n"));
        if !status.success() {
            md.push_str(
                "**The run stopped early** (see its metrics: `stopped_at`, `stop_value`).\n\n",
            );
        }
        let metrics = std::fs::read_to_string(dir.join("metrics.json")).unwrap_or_default();
        let value = |k: &str| -> Option<f64> {
            metrics
                .split(&format!("\"{k}\":"))
                .nth(1)
                .and_then(|t| t.split([',', '}', '\n']).next())
                .and_then(|t| t.trim().parse().ok())
        };
        md.push_str("| claim | metric | measured | holds |\n|---|---|---|---|\n");
        for c in &claims {
            let v = value(c.metric);
            let holds = match (v, c.below, c.above) {
                (None, _, _) => "missing",
                (Some(v), Some(b), _) => {
                    if v < b {
                        "✓"
                    } else {
                        "✗"
                    }
                }
                (Some(v), None, Some(a)) => {
                    if v > a {
                        "✓"
                    } else {
                        "✗"
                    }
                }
                (Some(_), None, None) => "reported",
            };
            md.push_str(&format!(
                "| {} | `{}` | {} | {holds} |\n",
                c.text.replace('|', "\\|"),
                c.metric,
                v.map(|v| if v != 0.0 && v.abs() < 1e-3 {
                    format!("{v:.3e}")
                } else {
                    format!("{v:.6}")
                })
                .unwrap_or_else(|| "—".into())
            ));
        }
        md.push('\n');
        for p in plots {
            md.push_str(&format!("![{case} {p}]({case}/{p})\n"));
        }
    }
    // the assist-as-needed trade-off over the forgetting time constant ι
    let sweep_path = out_dir.join("ch6-patient").join("iota_sweep.md");
    let ok = Command::new(shri)
        .arg("aan-sweep")
        .arg(root().join("scenarios").join("ch6-patient.toml"))
        .arg("--out")
        .arg(&sweep_path)
        .stdout(std::process::Stdio::null())
        .current_dir(root())
        .status()
        .map_err(|e| format!("aan-sweep: {e}"))?
        .success();
    md.push_str(
        "\n### `ch6-patient` — the ι sweep (`shri aan-sweep scenarios/ch6-patient.toml`)\n\n\
         Smaller ι forgets faster ((6.19): rate γ‖E‖/ι). The robot's share of the work falls and \
         the error grows; the forgetting pulls f̂ toward 0, i.e. back to the nominal computed torque \
         (which over-lifts: M₀ = 1.25·M), so the patient's PD works against that offset.\n\n",
    );
    if ok {
        md.push_str(&std::fs::read_to_string(&sweep_path).unwrap_or_default());
    } else {
        md.push_str("**The sweep failed** (run the command above to see why).\n");
    }
    Ok(md)
}

fn conformance(dir: Option<String>) -> Result<()> {
    let shri = shri_release()?;
    let dir = dir.unwrap_or_else(|| "../shared/robots".into());
    run(Command::new("bash")
        .arg("tools/conformance/run.sh")
        .arg(dir)
        .env("SHRI", shri))
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_default();
    let r = match task.as_str() {
        "ci" => ci(),
        "test" => test(),
        "bench" => bench(),
        "repro" => repro(),
        "conformance" => conformance(args.next()),
        _ => Err("usage: cargo xtask <ci|test|bench|repro|conformance [ROBOTS_DIR]>".into()),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
