//! The `shri` command line as a process: the dynamics tools against
//! their schema and a committed Pinocchio reference, scenarios and their
//! errors, sweeps, and the whole reproduction.

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::{Value, json};

use crate::common::{root, scenarios_dir};

fn shri(args: &[&str]) -> Output {
    crate::common::shri().args(args).output().expect("runs")
}

fn robot(name: &str) -> String {
    root()
        .join("crates/dynamics/robots")
        .join(format!("{name}.urdf"))
        .to_string_lossy()
        .into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shri-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn matf(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vecf).collect()
}

fn eval(urdf: &str, input: &Path, out: &Path) -> Value {
    let o = shri(&[
        "dynamics",
        "eval",
        "--urdf",
        urdf,
        "--inputs",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    read(out)
}

#[test]
fn eval_writes_every_schema_field_consistently() {
    let _cpu = crate::common::shared();
    // the tree twice: its mimic joint independent (schema 1) and coupled
    // (schema 2, one degree of freedom fewer)
    for (name, mimic) in [
        ("rrp", "independent"),
        ("two_link_ch6", "independent"),
        ("arm7", "independent"),
        ("tree", "independent"),
        ("tree", "coupled"),
    ] {
        let urdf = robot(name);
        let input = tmp(&format!("{name}-{mimic}.in.json"));
        let out = tmp(&format!("{name}-{mimic}.out.json"));
        let o = shri(&[
            "dynamics",
            "sample",
            "--urdf",
            &urdf,
            "--samples",
            "4",
            "--mimic",
            mimic,
            "--out",
            input.to_str().unwrap(),
        ]);
        assert!(o.status.success());
        let doc = eval(&urdf, &input, &out);
        let coupled = mimic == "coupled";
        assert_eq!(doc["schema_version"], if coupled { 2 } else { 1 });
        let n = doc["joint_names"].as_array().unwrap().len();
        if coupled {
            assert_eq!(doc["mimic"], "coupled");
            assert_eq!(n, 9);
            let m = &doc["mimic_joints"]["r_wrist_1"];
            assert_eq!(
                (
                    m["mimics"].as_str(),
                    m["multiplier"].as_f64(),
                    m["offset"].as_f64()
                ),
                (Some("r_elbow"), Some(0.5), Some(0.1))
            );
        }
        let moving = n + usize::from(coupled);
        let links = doc["link_names"].as_array().unwrap().len();
        let samples = doc["samples"].as_array().unwrap();
        assert_eq!(samples.len(), 4);
        let inp = read(&input);
        for (s, si) in samples.iter().zip(inp["samples"].as_array().unwrap()) {
            for k in ["q", "qd", "qdd", "tau"] {
                assert_eq!(s[k], si[k], "{name}: {k} not echoed");
            }
            assert_eq!(s["link_poses"].as_object().unwrap().len(), links);
            assert_eq!(s["joint_poses"].as_object().unwrap().len(), moving);
            let mut keys: Vec<&String> = s["jacobians"].as_object().unwrap().keys().collect();
            let mut ee: Vec<String> = doc["ee_links"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_str().unwrap().to_owned())
                .collect();
            keys.sort();
            ee.sort();
            assert_eq!(keys.len(), ee.len());
            assert!(!ee.is_empty());
            assert!(keys.iter().zip(&ee).all(|(k, e)| *k == e));
            for (_, j) in s["jacobians"].as_object().unwrap() {
                for key in ["world", "local_world_aligned"] {
                    let m = matf(&j[key]);
                    assert_eq!((m.len(), m[0].len()), (6, n));
                }
            }
            // τ_rnea = M q̈ + C q̇ + G, and M q̈_aba + C q̇ + G = τ
            let (m, c, g) = (matf(&s["M"]), matf(&s["C"]), vecf(&s["G"]));
            let (qd, qdd, tau) = (vecf(&s["qd"]), vecf(&s["qdd"]), vecf(&s["tau"]));
            let (tau_rnea, qdd_aba) = (vecf(&s["tau_rnea"]), vecf(&s["qdd_aba"]));
            for i in 0..n {
                let lhs: f64 = (0..n)
                    .map(|j| m[i][j] * qdd[j] + c[i][j] * qd[j])
                    .sum::<f64>()
                    + g[i];
                assert!(
                    (lhs - tau_rnea[i]).abs() < 1e-9 * (1.0 + lhs.abs()),
                    "{name}: RNEA"
                );
                let lhs: f64 = (0..n)
                    .map(|j| m[i][j] * qdd_aba[j] + c[i][j] * qd[j])
                    .sum::<f64>()
                    + g[i];
                assert!(
                    (lhs - tau[i]).abs() < 1e-9 * (1.0 + tau[i].abs()),
                    "{name}: ABA"
                );
                for (j, row) in m.iter().enumerate() {
                    assert_eq!(m[i][j], row[i], "{name}: M symmetric");
                }
            }
            let ke: f64 = 0.5
                * (0..n)
                    .map(|i| (0..n).map(|j| qd[i] * m[i][j] * qd[j]).sum::<f64>())
                    .sum::<f64>();
            assert!((ke - s["kinetic_energy"].as_f64().unwrap()).abs() < 1e-12 * (1.0 + ke));
        }
    }
}

#[test]
fn eval_follows_the_input_joint_order() {
    let _cpu = crate::common::shared();
    let urdf = robot("tree");
    let input = tmp("tree.order.in.json");
    shri(&[
        "dynamics",
        "sample",
        "--urdf",
        &urdf,
        "--samples",
        "2",
        "--out",
        input.to_str().unwrap(),
    ]);
    let straight = eval(&urdf, &input, &tmp("tree.order.out.json"));
    // reverse the document's joint order (and every joint-indexed input)
    let mut doc = read(&input);
    let rev = |v: &Value| Value::Array(v.as_array().unwrap().iter().rev().cloned().collect());
    doc["joint_names"] = rev(&doc["joint_names"]);
    for s in doc["samples"].as_array_mut().unwrap() {
        for k in ["q", "qd", "qdd", "tau"] {
            s[k] = rev(&s[k]);
        }
    }
    let reversed_in = tmp("tree.rev.in.json");
    std::fs::write(&reversed_in, doc.to_string()).unwrap();
    let reversed = eval(&urdf, &reversed_in, &tmp("tree.rev.out.json"));
    let n = straight["joint_names"].as_array().unwrap().len();
    for (a, b) in straight["samples"]
        .as_array()
        .unwrap()
        .iter()
        .zip(reversed["samples"].as_array().unwrap())
    {
        let r = |i: usize| n - 1 - i;
        for key in ["G", "tau_rnea", "qdd_aba"] {
            let (va, vb) = (vecf(&a[key]), vecf(&b[key]));
            for i in 0..n {
                assert_eq!(va[i], vb[r(i)], "{key}");
            }
        }
        for key in ["M", "C"] {
            let (ma, mb) = (matf(&a[key]), matf(&b[key]));
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(ma[i][j], mb[r(i)][r(j)], "{key}");
                }
            }
        }
        for (link, ja) in a["jacobians"].as_object().unwrap() {
            for key in ["world", "local_world_aligned"] {
                let (x, y) = (matf(&ja[key]), matf(&b["jacobians"][link][key]));
                for row in 0..6 {
                    for j in 0..n {
                        assert_eq!(x[row][j], y[row][r(j)], "J {link} {key}");
                    }
                }
            }
        }
        assert_eq!(a["joint_poses"], b["joint_poses"]);
        assert_eq!(a["link_poses"], b["link_poses"]);
    }
}

#[test]
fn bad_input_is_a_clear_error_with_exit_status_1() {
    let _cpu = crate::common::shared();
    let urdf = robot("two_link_ch4");
    let ok_input = tmp("bad.base.in.json");
    shri(&[
        "dynamics",
        "sample",
        "--urdf",
        &urdf,
        "--samples",
        "1",
        "--out",
        ok_input.to_str().unwrap(),
    ]);
    let out = tmp("bad.out.json");
    let run = |urdf: &str, doc: &Value| -> String {
        let p = tmp("bad.in.json");
        std::fs::write(&p, doc.to_string()).unwrap();
        let o = shri(&[
            "dynamics",
            "eval",
            "--urdf",
            urdf,
            "--inputs",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let base = read(&ok_input);
    let mut d = base.clone();
    d["samples"][0]["q"] = json!([0.1]);
    assert!(run(&urdf, &d).contains("samples[0].q: has 1 entries, expected 2"));
    let mut d = base.clone();
    d["joint_names"] = json!(["joint1", "nope"]);
    assert!(run(&urdf, &d).contains("'nope' is not a degree of freedom"));
    let mut d = base.clone();
    d["mimic"] = json!("coupled");
    assert!(run(&urdf, &d).contains("\"coupled\" needs schema_version 2"));
    d["schema_version"] = json!(3);
    assert!(run(&urdf, &d).contains("versions 1 and 2"));
    let mut d = base.clone();
    d["samples"][0].as_object_mut().unwrap().remove("tau");
    assert!(run(&urdf, &d).contains("missing field 'tau'"));
    let mut d = base.clone();
    d["ee_links"] = json!(["no_such_link"]);
    assert!(run(&urdf, &d).contains("no link named 'no_such_link'"));
    // a URDF with a NaN: the file and the element are named
    let bad_urdf = tmp("nan.urdf");
    std::fs::write(
        &bad_urdf,
        std::fs::read_to_string(robot("two_link_ch4"))
            .unwrap()
            .replacen("xyz=\"1", "xyz=\"nan", 1),
    )
    .unwrap();
    let msg = run(bad_urdf.to_str().unwrap(), &base);
    assert!(
        msg.contains("nan.urdf") && msg.contains("<origin>") && msg.contains("not a finite number"),
        "{msg}"
    );
    // missing files
    let o = shri(&["dynamics", "info", "--urdf", "/nonexistent/robot.urdf"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/robot.urdf"));
}

#[test]
fn bench_prints_every_algorithm() {
    let _cpu = crate::common::shared();
    let o = shri(&[
        "dynamics",
        "bench",
        "--urdf",
        &robot("arm7"),
        "--calls",
        "200",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "fk", "jacobian", "rnea", "crba", "coriolis", "gravity", "aba",
    ] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
    assert_eq!(v["nv"], 7);
}

#[test]
fn check_reports_small_residuals_for_the_bundled_robots() {
    let _cpu = crate::common::shared();
    for name in ["rrp", "tree"] {
        let o = shri(&[
            "dynamics",
            "check",
            "--urdf",
            &robot(name),
            "--samples",
            "5",
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(v["min_mass_eigen_ratio"].as_f64().unwrap() > 0.0);
        assert!(v["max_rnea_aba_rel"].as_f64().unwrap() < 1e-10);
        // central differences with h = 1e-6: truncation and round-off ≈ 1e-9
        assert!(v["max_skew_rel"].as_f64().unwrap() < 1e-6);
        assert!(v["max_power_rel"].as_f64().unwrap() < 1e-6);
    }
}

/// Every number of `reference` (recursively, objects by key) matches
/// `candidate` within `max(atol, rtol·|ref|)`; returns the count compared.
fn compare(candidate: &Value, reference: &Value, path: &str, rtol: f64, atol: f64) -> usize {
    match (candidate, reference) {
        (Value::Number(c), Value::Number(r)) => {
            let (c, r) = (c.as_f64().unwrap(), r.as_f64().unwrap());
            assert!(
                (c - r).abs() <= atol.max(rtol * r.abs()),
                "{path}: {c} vs reference {r}"
            );
            1
        }
        (Value::Array(c), Value::Array(r)) => {
            assert_eq!(c.len(), r.len(), "{path}: length");
            c.iter()
                .zip(r)
                .enumerate()
                .map(|(i, (c, r))| compare(c, r, &format!("{path}[{i}]"), rtol, atol))
                .sum()
        }
        (Value::Object(c), Value::Object(r)) => r
            .iter()
            .map(|(k, rv)| {
                let cv = c.get(k).unwrap_or_else(|| panic!("{path}.{k}: missing"));
                compare(cv, rv, &format!("{path}.{k}"), rtol, atol)
            })
            .sum(),
        (Value::String(c), Value::String(r)) => {
            assert_eq!(c, r, "{path}");
            0
        }
        (c, r) => panic!("{path}: {c} vs reference {r}"),
    }
}

#[test]
fn eval_matches_a_committed_pinocchio_reference() {
    let _cpu = crate::common::shared();
    // tests/data/*.ref.json were written once by tools/conformance/pinocchio_ref.py
    // (Pinocchio 4.1.0) from the *.in.json next to them; the tree's input has
    // a non-default gravity. This pins FK conventions (rpy, oblique and
    // negative axes, prismatic direction, rotated inertial frames, fixed-joint
    // merging, continuous and mimic joints) without Python at test time.
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    for name in ["arm7", "tree"] {
        let input = data.join(format!("{name}.in.json"));
        let out = tmp(&format!("{name}.pin.out.json"));
        let cand = eval(&robot(name), &input, &out);
        let reference = read(&data.join(format!("{name}.ref.json")));
        let fields = [
            "q",
            "qd",
            "qdd",
            "tau",
            "link_poses",
            "joint_poses",
            "jacobians",
            "M",
            "C",
            "G",
            "tau_rnea",
            "qdd_aba",
            "kinetic_energy",
        ];
        let mut count = 0;
        for (cs, rs) in cand["samples"]
            .as_array()
            .unwrap()
            .iter()
            .zip(reference["samples"].as_array().unwrap())
        {
            for f in fields {
                count += compare(&cs[f], &rs[f], f, 1e-8, 1e-10);
            }
        }
        assert_eq!(cand["joint_names"], reference["joint_names"]);
        assert!(count > 1000, "{name}: only {count} numbers compared");
    }
}

#[test]
fn eval_defaults_ee_links_to_the_leaf_links() {
    let _cpu = crate::common::shared();
    let urdf = robot("tree");
    let input = tmp("tree.noee.in.json");
    shri(&[
        "dynamics",
        "sample",
        "--urdf",
        &urdf,
        "--samples",
        "1",
        "--out",
        input.to_str().unwrap(),
    ]);
    let mut doc = read(&input);
    let listed = doc["ee_links"].clone();
    doc.as_object_mut().unwrap().remove("ee_links");
    std::fs::write(&input, doc.to_string()).unwrap();
    let out = eval(&urdf, &input, &tmp("tree.noee.out.json"));
    let mut leaves: Vec<&str> = listed
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mut got: Vec<&str> = out["samples"][0]["jacobians"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    leaves.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, leaves);
    assert_eq!(
        leaves,
        ["head", "imu_frame", "l_hand", "mast_head", "r_hand"]
    );
}

#[test]
fn sim_runs_the_baseline_scenarios_and_writes_trace_and_metrics() {
    let _cpu = crate::common::shared();
    for case in ["ct-pd-two-link", "ct-pd-rrp-motors"] {
        let out = tmp(&format!("sim-{case}"));
        let o = shri(&[
            "repro",
            "--case",
            case,
            "--out",
            out.to_str().unwrap(),
            "--scenarios",
            scenarios_dir().to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let header = csv.lines().next().unwrap();
        assert!(header.starts_with("t [s],q[joint1] [rad]"), "{header}");
        assert!(csv.lines().count() > 1000);
        for png in ["positions.png", "inputs.png"] {
            let bytes = std::fs::read(out.join(png)).unwrap();
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png} is not a PNG");
            assert!(
                bytes.len() > 20_000,
                "{png} is suspiciously small ({} bytes)",
                bytes.len()
            );
        }
        let m = read(&out.join("metrics.json"));
        // computed torque on the exact model: the error has decayed in the last 20 %
        for j in 0..2 {
            let tail = m[format!("max_abs_e_last_20pct_{j}")].as_f64().unwrap();
            assert!(tail < 1e-3, "{case}: joint {j} tail error {tail}");
        }
    }
}

#[test]
fn bad_scenarios_name_the_field() {
    let _cpu = crate::common::shared();
    let base = std::fs::read_to_string(scenarios_dir().join("ct-pd-rrp-motors.toml")).unwrap();
    let run = |text: &str| -> String {
        let p = tmp("bad-scenario.toml");
        std::fs::write(&p, text).unwrap();
        let o = shri(&[
            "sim",
            p.to_str().unwrap(),
            "--out",
            tmp("bad-scenario-out").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "accepted:\n{text}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let msg = run(&base.replace("duration = 10.0", "duration = 10.0\nspeed = 3"));
    assert!(
        msg.contains("unknown field") && msg.contains("speed"),
        "{msg}"
    );
    let msg = run(&base.replace("q = [-1.8, 0.8, -0.6]", "q = [-1.8, 0.8, -1.6]"));
    assert!(
        msg.contains("initial.q[2]") && msg.contains("outside the limits"),
        "{msg}"
    );
    let msg = run(&base.replace("q = [-1.8, 0.8, -0.6]", "q = [-1.8, 0.8]"));
    assert!(
        msg.contains("initial.q") && msg.contains("3 joints"),
        "{msg}"
    );
    let msg = run(&base.replacen("resistance = 1.6", "resistance = -1.6", 1));
    assert!(msg.contains("motors[0].resistance"), "{msg}");
    let msg = run(&base.replace("kind = \"computed-torque-pd\"", "kind = \"magic\""));
    assert!(msg.contains("magic"), "{msg}");
    let msg = run(&base.replace(
        "fn = \"sin\", amplitude = 1.0",
        "fn = \"tan\", amplitude = 1.0",
    ));
    assert!(msg.contains("reference[0].terms[0].fn"), "{msg}");
    let msg = run(&base.replace("period = 0.001", "period = 0.0"));
    assert!(msg.contains("period"), "{msg}");
    let msg = run(&base.replace("current_gain = 2.0\n", ""));
    assert!(msg.contains("controller.current_gain"), "{msg}");
    let msg = run(&base.replace("robot = \"rrp\"", "robot = \"missing.urdf\""));
    assert!(msg.contains("missing.urdf"), "{msg}");
    let msg = run("not = [toml");
    assert!(msg.contains("scenario"), "{msg}");
}

#[test]
fn monte_carlo_sweeps_are_reproducible_and_write_one_row_per_run() {
    let _cpu = crate::common::shared();
    let scenario = scenarios_dir().join("ct-pd-two-link.toml");
    let mut outputs = Vec::new();
    for k in 0..2 {
        let out = tmp(&format!("mc-{k}"));
        let o = shri(&[
            "sim",
            scenario.to_str().unwrap(),
            "--monte-carlo",
            "6",
            "--seed",
            "9",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push(std::fs::read_to_string(out.join("runs.csv")).unwrap());
        let m = read(&out.join("metrics.json"));
        assert_eq!(m["runs_ok"], 6.0);
    }
    assert_eq!(outputs[0], outputs[1], "same seed, same sweep");
    let lines: Vec<&str> = outputs[0].lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with("run,seed,status,"));
    // the initial positions differ between runs, so the largest errors do
    let col = lines[0]
        .split(',')
        .position(|c| c == "max_abs_e_0")
        .unwrap();
    let first: Vec<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(col).unwrap())
        .collect();
    assert!(first.windows(2).any(|w| w[0] != w[1]));
}

#[test]
fn repro_all_reports_every_case_with_its_claims_and_plots() {
    let _cpu = crate::common::shared();
    let out = tmp("repro-all");
    let o = shri(&[
        "repro",
        "--all",
        "--out",
        out.to_str().unwrap(),
        "--scenarios",
        scenarios_dir().to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(!report.contains("**Problems**"), "{report}");
    assert!(!report.contains("| missing |"), "{report}");
    for spec in shri_cases::claims::case_specs() {
        let head = format!("\n### `{}` — ", spec.name);
        let start = report
            .find(&head)
            .unwrap_or_else(|| panic!("no section for {}", spec.name));
        let section = &report[start + head.len()..];
        let section = &section[..section.find("\n### ").unwrap_or(section.len())];
        for c in &spec.claims {
            assert!(
                section.contains(&format!("`{}`", c.metric)),
                "{}: no row for {}",
                spec.name,
                c.metric
            );
        }
        assert!(section.contains("!["), "{}: no plot", spec.name);
        assert!(out.join(spec.name).join("trace.csv").exists());
    }
    // the sampled-data safety section and its sweeps (200 runs per rate:
    // the CI run of issue 16's Monte-Carlo classes)
    assert!(report.contains("## Safety when sampled"), "{report}");
    for rate in ["500hz", "1000hz", "2000hz"] {
        let m = crate::common::metrics_json(&out.join("safety-sweep").join(rate));
        let v = |k: &str| m[k].as_f64().unwrap_or_else(|| panic!("{rate}: no {k}"));
        eprintln!(
            "safety sweep {rate}: {} within ({} crossed, largest {:.6}), {} outside ({} crossed, largest {:.3})",
            v("runs_within_assumptions"),
            v("crossed_within_assumptions"),
            v("max_joint_limit_ratio_within_assumptions"),
            v("runs_outside_assumptions"),
            v("crossed_outside_assumptions"),
            v("max_joint_limit_ratio_outside_assumptions"),
        );
        assert_eq!(v("runs"), 200.0);
        // no run within the filter's assumptions crosses, at any substep
        assert_eq!(v("crossed_within_assumptions"), 0.0, "{rate}");
        assert!(
            v("max_joint_limit_ratio_within_assumptions") < 1.0,
            "{rate}"
        );
        // the classes are decided by the per-run check, not by the draw: at
        // least a quarter of the runs in each, and some outside cross (else
        // the outside class tests nothing); measured 94/122/122 within
        assert!(v("runs_within_assumptions") >= 50.0, "{rate}");
        assert!(v("runs_outside_assumptions") >= 50.0, "{rate}");
        assert!(v("crossed_outside_assumptions") > 0.0, "{rate}");
    }
    // the same classes behind the DC motors' lag (§2.4.1's loop): max |ξ|;
    // measured 134-142 within (0 crossed), 58-66 outside (2-5 crossed) per
    // rate for the 3 % file; for the thesis's own loop on the estimates
    // (ch2-case1-1khz) 141 within (0 crossed), 59 outside (29-45 crossed)
    for (dir, rate) in ["rrp-motors", "ch2-case1-1khz"]
        .iter()
        .flat_map(|d| ["500hz", "1000hz", "2000hz"].map(|r| (*d, r)))
    {
        let m = crate::common::metrics_json(&out.join("safety-sweep").join(dir).join(rate));
        let v = |k: &str| {
            m[k].as_f64()
                .unwrap_or_else(|| panic!("{dir} {rate}: no {k}"))
        };
        eprintln!(
            "{dir} sweep {rate}: {} within ({} crossed, largest {:.6}), {} outside ({} crossed, largest {:.3})",
            v("runs_within_assumptions"),
            v("crossed_within_assumptions"),
            v("max_abs_xi_within_assumptions"),
            v("runs_outside_assumptions"),
            v("crossed_outside_assumptions"),
            v("max_abs_xi_outside_assumptions"),
        );
        assert_eq!(v("runs"), 200.0);
        assert_eq!(v("crossed_within_assumptions"), 0.0, "{dir} {rate}");
        assert!(v("max_abs_xi_within_assumptions") < 1.0, "{dir} {rate}");
        assert!(v("runs_within_assumptions") >= 50.0, "{dir} {rate}");
        assert!(v("runs_outside_assumptions") >= 30.0, "{dir} {rate}");
        assert!(v("crossed_outside_assumptions") > 0.0, "{dir} {rate}");
    }
    // the metrics the issues name, in each case's metrics.json
    let ch6 = ["max_abs_e_last_5s", "robot_work_share"];
    for (case, keys) in [
        (
            "ch4",
            &[
                "max_e1_over_kappa",
                "human_force_rms_first_quarter",
                "human_force_rms_last_quarter",
                "min_damping",
            ][..],
        ),
        ("ch4-fixed-impedance", &["human_force_rms_last_quarter"][..]),
        ("ch6", &ch6[..]),
        ("ch6-no-aan", &ch6[..]),
        ("ch6-patient", &ch6[..]),
        ("ch6-patient-no-aan", &ch6[..]),
        (
            "workspace-limits",
            &[
                "min_allowed_clearance",
                "min_forbidden_clearance",
                "max_abs_xi",
            ][..],
        ),
        (
            "bridge-ch2-case1-1khz",
            &["max_abs_diff_vs_local", "max_abs_xi"][..],
        ),
    ] {
        let text = std::fs::read_to_string(out.join(case).join("metrics.json")).unwrap();
        let m: serde_json::Value = serde_json::from_str(&text).unwrap();
        for k in keys {
            assert!(m[k].as_f64().is_some_and(f64::is_finite), "{case}: {k}");
        }
    }
    // every embedded plot is a PNG next to the report
    let mut plots = 0;
    for link in report.split("](").skip(1) {
        let path = &link[..link.find(')').unwrap()];
        if path.ends_with(".png") {
            let bytes = std::fs::read(out.join(path)).unwrap();
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{path}");
            plots += 1;
        }
    }
    assert!(
        plots >= 2 * shri_cases::claims::case_specs().len(),
        "{plots} plots"
    );
    // the ι sweep: its table in the report and beside the case
    let sweep = std::fs::read_to_string(out.join("ch6-patient/iota_sweep.md")).unwrap();
    assert!(sweep.starts_with("| ι | robot work share |"), "{sweep}");
    assert!(report.contains(&sweep));
}

#[test]
fn dynamics_info_prints_the_warnings_and_models_mimic_joints_as_asked() {
    let urdf = robot("tree");
    let o = shri(&["dynamics", "info", "--urdf", &urdf]);
    assert!(o.status.success());
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(out.starts_with("robot tree : 10 joints,"), "{out}");
    assert!(
        err.lines().any(|l| l.starts_with("warning: ")
            && l.contains("joint 'r_wrist_1' mimics 'r_elbow'")),
        "{err}"
    );
    let o = shri(&["dynamics", "info", "--urdf", &urdf, "--mimic", "coupled"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("9 degrees of freedom (10 moving joints, 1 coupled mimic)"),
        "{out}"
    );
    assert!(
        out.contains("r_wrist_1") && out.contains("(mimics r_elbow, coupled)"),
        "{out}"
    );
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning:"));
    for bad in ["-1", "nan", "x"] {
        let arg = format!("--inertia-tolerance={bad}");
        let o = shri(&["dynamics", "info", "--urdf", &urdf, &arg]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("expected a number ≥ 0"));
    }
    let o = shri(&["dynamics", "info", "--urdf", &urdf, "--mimic", "both"]);
    assert_eq!(o.status.code(), Some(2));
}
