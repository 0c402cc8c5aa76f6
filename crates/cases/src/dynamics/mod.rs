//! The dynamics tools of the command line and of the reproduction's
//! dynamics stage: [`eval`] (every quantity of the dynamics JSON schema on
//! an input document), [`check`] (self-consistency on seeded states),
//! [`timing`] (mean ns per call of each algorithm), [`info`] (a URDF's
//! joints and frames), and [`stage`] (all of them on every bundled robot,
//! for `REPORT.md`).

pub mod check;
pub mod eval;
pub mod timing;

use std::path::Path;

use shri_dynamics::{LoadedUrdf, Model, UrdfOptions, robots};

use crate::CaseError;

/// Reads a URDF file and builds its model (mimic joints independent),
/// naming the file in any error and printing its warnings on stderr
/// (`warning: FILE: …`, one per line).
///
/// # Errors
/// An unreadable file or an invalid URDF.
pub fn load_model(path: &Path) -> Result<Model, CaseError> {
    Ok(load_model_with(path, UrdfOptions::default())?.model)
}

/// [`load_model`] with `options` (how to model mimic joints, the inertia
/// tolerance); the warnings are printed and returned.
///
/// # Errors
/// An unreadable file or an invalid URDF.
pub fn load_model_with(path: &Path, options: UrdfOptions) -> Result<LoadedUrdf, CaseError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    let loaded = Model::load_urdf_str(&text, options)
        .map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    for w in &loaded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(loaded)
}

/// A URDF's summary: joints, types, axes, limits, mass, frames.
///
/// # Errors
/// As [`load_model`].
pub fn info(path: &Path, options: UrdfOptions) -> Result<String, CaseError> {
    let model = load_model_with(path, options)?.model;
    let coupled = model.n_joints() - model.nv();
    let dofs = if coupled == 0 {
        format!("{} joints", model.nv())
    } else {
        format!(
            "{} degrees of freedom ({} moving joints, {coupled} coupled mimic)",
            model.nv(),
            model.n_joints()
        )
    };
    let mut s = format!(
        "robot {} : {dofs}, root link '{}', moving mass {:.4} kg\n",
        model.name(),
        model.root_link(),
        model.moving_mass()
    );
    let coords = model.joint_coordinates();
    for (k, j) in model.joints().iter().enumerate() {
        let (c, m, o) = coords[k];
        let slot = if coupled == 0 || model.joint_index(&j.name).is_some() {
            format!("q[{c}]")
        } else {
            format!("={m}·q[{c}]{o:+}")
        };
        let a = j.axis;
        s.push_str(&format!(
            "  {slot} {:<28} {:<10} axis [{:+.3} {:+.3} {:+.3}] limits [{}, {}] vel {} effort {}{}\n",
            j.name,
            j.joint_type.as_str(),
            a.x,
            a.y,
            a.z,
            j.limits.lower,
            j.limits.upper,
            j.limits.velocity,
            j.limits.effort,
            j.mimic
                .as_ref()
                .map(|m| if coupled == 0 {
                    format!(" (mimics {}, independent here)", m.joint)
                } else {
                    format!(" (mimics {}, coupled)", m.joint)
                })
                .unwrap_or_default()
        ));
    }
    let leaves: Vec<&str> = model
        .leaf_links()
        .iter()
        .map(|f| model.frames()[f.0].name.as_str())
        .collect();
    s.push_str(&format!(
        "  {} frames; leaf links: {}",
        model.frames().len(),
        leaves.join(", ")
    ));
    Ok(s)
}

/// The dynamics stage of the reproduction: every bundled robot sampled
/// (20 seeded states), evaluated into `out/dynamics/<robot>.{in,out}.json`,
/// checked and timed; the report's section (markdown).
///
/// # Errors
/// I/O failures, a bundled robot that does not load (a bug).
pub fn stage(out: &Path) -> Result<String, CaseError> {
    let dir = out.join("dynamics");
    std::fs::create_dir_all(&dir).map_err(|e| CaseError(format!("{}: {e}", dir.display())))?;
    let mut timing = String::from(
        "| robot | DoF | fk (ns) | jacobian (ns) | rnea (ns) | crba (ns) | coriolis (ns) | gravity (ns) | aba (ns) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut checks = String::from(
        "| robot | min λ(M) ratio | RNEA∘ABA residual | Ṁ − 2C skew residual | power balance residual |\n|---|---|---|---|---|\n",
    );
    for (name, urdf) in robots::ALL {
        let ctx = |e: String| CaseError(format!("bundled robot '{name}': {e}"));
        let mut model = Model::from_urdf_str(urdf).map_err(|e| ctx(e.to_string()))?;
        let input = eval::sample_doc(&model, &format!("bundled:{name}"), 20, 1);
        let output = eval::evaluate(&mut model, &input).map_err(|e| ctx(e.0))?;
        for (file, doc) in [("in", &input), ("out", &output)] {
            let p = dir.join(format!("{name}.{file}.json"));
            let text = serde_json::to_string_pretty(doc).map_err(|e| ctx(e.to_string()))?;
            std::fs::write(&p, text + "\n")
                .map_err(|e| CaseError(format!("{}: {e}", p.display())))?;
        }
        let c = check::report(&model, 20, 1).map_err(|e| ctx(e.0))?;
        let (_, times) = timing::measure(&model, 20_000, None, 42).map_err(|e| ctx(e.0))?;
        timing.push_str(&format!("| {name} | {} |", model.nv()));
        for (_, ns) in &times {
            timing.push_str(&format!(" {ns:.0} |"));
        }
        timing.push('\n');
        let sci = |k: &str| {
            c[k].as_f64()
                .map_or_else(|| "?".to_string(), |v| format!("{v:.2e}"))
        };
        checks.push_str(&format!(
            "| {name} | {} | {} | {} | {} |\n",
            sci("min_mass_eigen_ratio"),
            sci("max_rnea_aba_rel"),
            sci("max_skew_rel"),
            sci("max_power_rel")
        ));
    }
    Ok(format!(
        "## Dynamics (every bundled robot)\n\n\
         Each robot sampled (20 seeded states, seed 1) and evaluated in the `shri dynamics eval` format \
         (`dynamics/<robot>.in.json`, `.out.json`: FK, Jacobians, M, C, G, RNEA, ABA), checked as \
         `shri dynamics check` does, and timed as `shri dynamics bench` does (mean ns per call over \
         20 000 calls, seed 42; this stage runs alone). For statistically careful numbers see \
         `cargo xtask bench`.\n\n{timing}\n\
         Residuals are relative; the skew and power residuals use central differences with h = 1e-6, \
         so about 1e-9 is their floor. M must be positive definite (ratio > 0); RNEA∘ABA should be \
         at rounding level.\n\n{checks}\n"
    ))
}
