//! `shri sim SCENARIO.toml --out DIR` and `shri repro --case NAME --out DIR`:
//! run a scenario file, write `trace.csv` and `metrics.json`.

use std::path::{Path, PathBuf};

use shri_dynamics::{Model, robots};
use shri_plant::plot::{PlotSpec, plot_png};
use shri_plant::scenario::{Scenario, tracking_metrics};

use crate::{CliError, load_model};

fn robot_model(scenario: &Scenario, scenario_path: &Path) -> Result<Model, CliError> {
    if let Some((_, urdf)) = robots::ALL.iter().find(|(name, _)| *name == scenario.robot) {
        return Model::from_urdf_str(urdf)
            .map_err(|e| CliError(format!("bundled robot '{}': {e}", scenario.robot)));
    }
    let dir = scenario_path.parent().unwrap_or(Path::new("."));
    load_model(&dir.join(&scenario.robot))
}

/// Runs the scenario at `path`, writing into `out`.
pub fn run(path: &Path, out: &Path) -> Result<(), CliError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    let ctx = |e: shri_plant::SimError| CliError(format!("{}: {e}", path.display()));
    let scenario = Scenario::from_toml_str(&text).map_err(ctx)?;
    let model = robot_model(&scenario, path)?;
    let mut sim = scenario.build(&model).map_err(ctx)?;
    let stats = sim.run().map_err(ctx)?;
    std::fs::create_dir_all(out).map_err(|e| CliError(format!("{}: {e}", out.display())))?;
    let trace_path = out.join("trace.csv");
    let file = std::fs::File::create(&trace_path)
        .map_err(|e| CliError(format!("{}: {e}", trace_path.display())))?;
    sim.trace()
        .write_csv(std::io::BufWriter::new(file))
        .map_err(|e| CliError(format!("{}: {e}", trace_path.display())))?;
    let mut metrics = tracking_metrics(sim.trace(), model.n_joints());
    metrics.insert("controller_calls", stats.controller_calls as f64);
    let json = metrics
        .to_json()
        .map_err(|name| CliError(format!("metric '{name}' is not finite")))?;
    let metrics_path = out.join("metrics.json");
    std::fs::write(&metrics_path, json)
        .map_err(|e| CliError(format!("{}: {e}", metrics_path.display())))?;
    let names = model.joint_names();
    let unit = |j: usize| {
        if model.joints()[j].joint_type == shri_dynamics::JointType::Prismatic {
            "m"
        } else {
            "rad"
        }
    };
    let any_prismatic = (0..names.len()).any(|j| unit(j) == "m");
    let figures = [
        PlotSpec {
            title: format!("{}: joint positions and references", scenario.name),
            y_label: if any_prismatic {
                "q (rad, m)".into()
            } else {
                "q (rad)".into()
            },
            series: names
                .iter()
                .map(|n| (format!("q[{n}]"), format!("q {n}")))
                .collect(),
            dashed: (0..names.len())
                .map(|j| (format!("r[{j}]"), format!("q_d {}", names[j])))
                .collect(),
            size: (900, 500),
        },
        PlotSpec {
            title: format!("{}: control inputs", scenario.name),
            y_label: if scenario.motors.is_some() {
                "u (V)".into()
            } else {
                "τ (N m, N)".into()
            },
            series: names
                .iter()
                .map(|n| (format!("u[{n}]"), format!("u {n}")))
                .collect(),
            dashed: vec![],
            size: (900, 500),
        },
    ];
    for (file, spec) in ["positions.png", "inputs.png"].iter().zip(&figures) {
        plot_png(sim.trace(), spec, &out.join(file)).map_err(|e| CliError(e.to_string()))?;
    }
    println!(
        "{}: {} rows -> {} (trace.csv, metrics.json, positions.png, inputs.png)",
        scenario.name,
        stats.rows,
        out.display()
    );
    Ok(())
}

/// The scenario file of a named case study.
pub fn case_path(name: &str, dir: Option<&Path>) -> Result<PathBuf, CliError> {
    let candidates: Vec<PathBuf> = match dir {
        Some(d) => vec![d.to_path_buf()],
        None => vec![
            PathBuf::from("scenarios"),
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"),
        ],
    };
    for d in &candidates {
        let p = d.join(format!("{name}.toml"));
        if p.exists() {
            return Ok(p);
        }
    }
    let known: Vec<String> = candidates
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.path()
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        })
        .collect();
    Err(CliError(format!(
        "no case study '{name}' (known: {})",
        known.join(", ")
    )))
}
