//! `shri dynamics eval`: every output field of `../shared/dynamics-schema.md`.
//!
//! Joint-indexed arrays follow the input document's `joint_names` (matched to
//! the model by name, so any order works); Jacobian columns too. Links
//! without an `ee_links` list get Jacobians for every leaf link. Schema
//! version 2 (`tools/conformance/schema-v2.md`) adds `mimic`: with
//! `"coupled"` the URDF is loaded with its mimic joints coupled and the
//! joint-indexed arrays are per degree of freedom.

use std::path::Path;

use serde_json::{Map, Value, json};
use shri_dynamics::{
    Data, FrameId, MimicMode, Model, ReferenceFrame, Transform, UrdfOptions, Vec3, aba as forward,
    coriolis_matrix, crba, forward_kinematics, frame_jacobian, gravity, kinetic_energy, rnea,
    update_frame_placements,
};

use super::load_model_with;
use crate::CaseError;

fn err(msg: impl Into<String>) -> CaseError {
    CaseError(msg.into())
}

fn number_array(v: &Value, what: &str, n: usize) -> Result<Vec<f64>, CaseError> {
    let arr = v
        .as_array()
        .ok_or_else(|| err(format!("{what}: expected an array of {n} numbers")))?;
    if arr.len() != n {
        return Err(err(format!(
            "{what}: has {} entries, expected {n}",
            arr.len()
        )));
    }
    arr.iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .ok_or_else(|| err(format!("{what}[{i}]: not a number")))
        })
        .collect()
}

fn pose_json(x: &Transform) -> Value {
    let r = &x.rot;
    json!({
        "translation": [x.trans.x, x.trans.y, x.trans.z],
        "rotation": [[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]],
    })
}

/// The path of the first `null` (a non-finite number) in `v`, if any.
fn first_non_finite(v: &Value, path: &str) -> Option<String> {
    match v {
        Value::Null => Some(path.to_owned()),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_non_finite(x, &format!("{path}[{i}]"))),
        Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| first_non_finite(x, &format!("{path}.{k}"))),
        _ => None,
    }
}

/// Runs the command.
///
/// Without `aba`, `qdd_aba` is left out of every sample (a robot whose
/// `M(q)` is singular has none; every other field is defined).
pub fn run(
    urdf: &Path,
    inputs: &Path,
    options: UrdfOptions,
    aba: bool,
    out: &Path,
) -> Result<(), CaseError> {
    let text =
        std::fs::read_to_string(inputs).map_err(|e| err(format!("{}: {e}", inputs.display())))?;
    let input: Value =
        serde_json::from_str(&text).map_err(|e| err(format!("{}: {e}", inputs.display())))?;
    let (_, mimic) =
        version_and_mimic(&input).map_err(|e| err(format!("{}: {}", inputs.display(), e.0)))?;
    let mut model = load_model_with(urdf, options.with_mimic(mimic))?.model;
    let doc = evaluate_with(&mut model, &input, aba)
        .map_err(|e| err(format!("{}: {}", inputs.display(), e.0)))?;
    let mut s = serde_json::to_string(&doc)?;
    s.push('\n');
    std::fs::write(out, s).map_err(|e| err(format!("{}: {e}", out.display())))?;
    Ok(())
}

/// Writes an input document with `n` seeded samples: `q` uniform within the
/// position limits (±π where unlimited), `qd`, `qdd`, `tau` uniform in ±2;
/// `ee_links` are the leaf links.
///
/// With `options.mimic` coupled, the document is schema version 2 and its joints
/// are the degrees of freedom (`tools/conformance/schema-v2.md`).
pub fn sample(
    urdf: &Path,
    n: usize,
    seed: u64,
    options: UrdfOptions,
    out: &Path,
) -> Result<(), CaseError> {
    let model = load_model_with(urdf, options)?.model;
    let doc = sample_doc(&model, &urdf.to_string_lossy(), n, seed);
    std::fs::write(out, serde_json::to_string_pretty(&doc)? + "\n")
        .map_err(|e| err(format!("{}: {e}", out.display())))?;
    Ok(())
}

/// The input document of [`sample`]; `urdf` is recorded as given.
pub fn sample_doc(model: &Model, urdf: &str, n: usize, seed: u64) -> Value {
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let nv = model.nv();
    let samples: Vec<Value> = (0..n)
        .map(|_| {
            let q = model.sample_configuration(|lo, hi| rng.range(lo, hi));
            let mut v = || (0..nv).map(|_| rng.range(-2.0, 2.0)).collect::<Vec<f64>>();
            json!({"q": q, "qd": v(), "qdd": v(), "tau": v()})
        })
        .collect();
    let leaves: Vec<&str> = model
        .leaf_links()
        .iter()
        .map(|f| model.frames()[f.0].name.as_str())
        .collect();
    let mut doc = json!({
        "schema_version": 1,
        "robot": model.name(),
        "urdf": urdf,
        "gravity": [0.0, 0.0, -9.81],
        "joint_names": model.joint_names(),
        "ee_links": leaves,
        "n_samples": n,
        "generator": {"program": "shri dynamics sample", "seed": seed},
        "samples": samples,
    });
    if model.mimic_mode() == MimicMode::Coupled {
        doc["schema_version"] = json!(2);
        doc["mimic"] = json!(MimicMode::Coupled.as_str());
    }
    doc
}

/// The schema version (1 or 2) and the mimic mode of a document.
///
/// # Errors
/// Another version, an unknown mode, or `"coupled"` in a version-1 document.
pub fn version_and_mimic(input: &Value) -> Result<(u64, MimicMode), CaseError> {
    let version = match input.get("schema_version").map(Value::as_u64) {
        None => 1,
        Some(Some(v @ (1 | 2))) => v,
        Some(_) => return Err(err("schema_version: versions 1 and 2 are understood")),
    };
    let mimic = match input.get("mimic") {
        None => MimicMode::Independent,
        Some(v) => v
            .as_str()
            .ok_or_else(|| err("mimic: expected \"independent\" or \"coupled\""))?
            .parse::<MimicMode>()
            .map_err(|e| err(format!("mimic: {e}")))?,
    };
    if version == 1 && mimic == MimicMode::Coupled {
        return Err(err("mimic: \"coupled\" needs schema_version 2"));
    }
    Ok((version, mimic))
}

/// The output document for an input document.
///
/// # Errors
/// A malformed input document, or a sample where an algorithm fails.
pub fn evaluate(model: &mut Model, input: &Value) -> Result<Value, CaseError> {
    evaluate_with(model, input, true)
}

/// [`evaluate`], with `qdd_aba` left out when `aba` is false.
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_with(model: &mut Model, input: &Value, aba: bool) -> Result<Value, CaseError> {
    let n = model.nv();
    let (version, mimic) = version_and_mimic(input)?;
    if mimic == MimicMode::Independent && model.mimic_mode() == MimicMode::Coupled {
        return Err(err(
            "mimic: the document says \"independent\", the model couples its mimic joints",
        ));
    }
    if mimic == MimicMode::Coupled
        && model.mimic_mode() == MimicMode::Independent
        && model.joints().iter().any(|j| j.mimic.is_some())
    {
        return Err(err(
            "mimic: the document says \"coupled\", the model has independent mimic joints",
        ));
    }
    if let Some(g) = input.get("gravity") {
        let g = number_array(g, "gravity", 3)?;
        model.set_gravity(Vec3::new(g[0], g[1], g[2]));
    }
    let g = model.gravity();
    // joint order of the document
    let names: Vec<String> = match input.get("joint_names") {
        Some(v) => {
            let arr = v
                .as_array()
                .ok_or_else(|| err("joint_names: expected an array of strings"))?;
            arr.iter()
                .enumerate()
                .map(|(i, x)| {
                    x.as_str()
                        .map(str::to_owned)
                        .ok_or_else(|| err(format!("joint_names[{i}]: not a string")))
                })
                .collect::<Result<_, _>>()?
        }
        None => model.joint_names().to_vec(),
    };
    if names.len() != n {
        return Err(err(format!(
            "joint_names has {} joints, the URDF has {n} degrees of freedom",
            names.len()
        )));
    }
    // perm[k] = model index of document joint k
    let mut perm = Vec::with_capacity(n);
    for name in &names {
        let idx = model.joint_index(name).ok_or_else(|| {
            err(format!(
                "joint_names: '{name}' is not a degree of freedom of the URDF (a moving joint, not a coupled mimic)"
            ))
        })?;
        if perm.contains(&idx) {
            return Err(err(format!("joint_names: '{name}' appears twice")));
        }
        perm.push(idx);
    }
    let ee_links: Vec<(String, FrameId)> = match input.get("ee_links") {
        Some(v) => {
            let arr = v
                .as_array()
                .ok_or_else(|| err("ee_links: expected an array of link names"))?;
            arr.iter()
                .enumerate()
                .map(|(i, x)| {
                    let name = x
                        .as_str()
                        .ok_or_else(|| err(format!("ee_links[{i}]: not a string")))?;
                    let id = model
                        .frame_id(name)
                        .ok_or_else(|| err(format!("ee_links[{i}]: no link named '{name}'")))?;
                    if arr[..i].iter().any(|prev| prev.as_str() == Some(name)) {
                        return Err(err(format!("ee_links[{i}]: '{name}' is listed twice")));
                    }
                    Ok((name.to_owned(), id))
                })
                .collect::<Result<_, CaseError>>()?
        }
        None => model
            .leaf_links()
            .into_iter()
            .map(|f| (model.frames()[f.0].name.clone(), f))
            .collect(),
    };
    let samples = input
        .get("samples")
        .and_then(Value::as_array)
        .ok_or_else(|| err("samples: expected an array of samples"))?;

    let mut data = Data::new(model);
    let mut out_samples = Vec::with_capacity(samples.len());
    let to_model = |x: &[f64]| {
        let mut y = vec![0.0; n];
        for (k, &idx) in perm.iter().enumerate() {
            y[idx] = x[k];
        }
        y
    };
    let to_doc = |y: &[f64]| perm.iter().map(|&idx| y[idx]).collect::<Vec<f64>>();
    let mat_doc = |m: &nalgebra::DMatrix<f64>| {
        perm.iter()
            .map(|&i| perm.iter().map(|&j| m[(i, j)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    };
    for (si, sample) in samples.iter().enumerate() {
        let field = |name: &str| -> Result<Vec<f64>, CaseError> {
            let v = sample
                .get(name)
                .ok_or_else(|| err(format!("samples[{si}]: missing field '{name}'")))?;
            number_array(v, &format!("samples[{si}].{name}"), n)
        };
        let (q_doc, qd_doc, qdd_doc, tau_doc) =
            (field("q")?, field("qd")?, field("qdd")?, field("tau")?);
        let (q, qd, qdd, tau) = (
            to_model(&q_doc),
            to_model(&qd_doc),
            to_model(&qdd_doc),
            to_model(&tau_doc),
        );
        let ctx = |e: shri_dynamics::Error| err(format!("samples[{si}]: {e}"));

        forward_kinematics(model, &mut data, &q).map_err(ctx)?;
        let placements = update_frame_placements(model, &mut data).map_err(ctx)?;
        let mut link_poses = Map::new();
        for (f, x) in model.frames().iter().zip(placements) {
            link_poses.insert(f.name.clone(), pose_json(x));
        }
        let mut joint_poses = Map::new();
        for (k, j) in model.joints().iter().enumerate() {
            joint_poses.insert(j.name.clone(), pose_json(&data.body_placements()[k + 1]));
        }
        let mut jacobians = Map::new();
        for (name, id) in &ee_links {
            let mut both = Map::new();
            for (key, rf) in [
                ("world", ReferenceFrame::World),
                ("local_world_aligned", ReferenceFrame::LocalWorldAligned),
            ] {
                let j = frame_jacobian(model, &mut data, &q, *id, rf).map_err(ctx)?;
                let rows: Vec<Vec<f64>> = (0..6)
                    .map(|r| perm.iter().map(|&c| j[(r, c)]).collect())
                    .collect();
                both.insert(key.to_owned(), json!(rows));
            }
            jacobians.insert(name.clone(), Value::Object(both));
        }
        let m = mat_doc(crba(model, &mut data, &q).map_err(ctx)?);
        let c = mat_doc(coriolis_matrix(model, &mut data, &q, &qd).map_err(ctx)?);
        let gv = to_doc(gravity(model, &mut data, &q).map_err(ctx)?);
        let tau_rnea = to_doc(rnea(model, &mut data, &q, &qd, &qdd).map_err(ctx)?);
        let qdd_aba = if aba {
            Some(to_doc(
                forward(model, &mut data, &q, &qd, &tau).map_err(ctx)?,
            ))
        } else {
            None
        };
        let ke = kinetic_energy(model, &mut data, &q, &qd).map_err(ctx)?;
        let mut sample_out = json!({
            "q": q_doc, "qd": qd_doc, "qdd": qdd_doc, "tau": tau_doc,
            "link_poses": link_poses,
            "joint_poses": joint_poses,
            "jacobians": jacobians,
            "M": m, "C": c, "G": gv,
            "tau_rnea": tau_rnea,
            "kinetic_energy": ke,
        });
        if let Some(x) = qdd_aba {
            sample_out["qdd_aba"] = json!(x);
        }
        // serde_json writes a non-finite number as null, which the schema
        // forbids: a result that overflowed is an error naming where
        if let Some(field) = first_non_finite(&sample_out, "") {
            return Err(err(format!(
                "samples[{si}]: result {field} is not finite (the inputs are too large for double precision)"
            )));
        }
        out_samples.push(sample_out);
    }
    let joint_types: Vec<&str> = perm
        .iter()
        .filter_map(|&i| model.coordinate_joint(i))
        .map(|j| j.joint_type.as_str())
        .collect();
    let robot = input
        .get("robot")
        .and_then(Value::as_str)
        .unwrap_or(model.name())
        .to_owned();
    let mut doc = json!({
        "schema_version": 1,
        "robot": robot,
        "gravity": [g.x, g.y, g.z],
        "joint_names": names,
        "base": "fixed",
        "root_link": model.root_link(),
        "joint_types": joint_types,
        "link_names": model.frames().iter().map(|f| f.name.clone()).collect::<Vec<_>>(),
        "ee_links": ee_links.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(),
        "n_samples": out_samples.len(),
        "generator": {"program": "shri dynamics eval", "version": env!("CARGO_PKG_VERSION")},
        "samples": out_samples,
    });
    if let Some(u) = input.get("urdf") {
        doc["urdf"] = u.clone();
    }
    if version == 2 {
        doc["schema_version"] = json!(2);
        doc["mimic"] = json!(mimic.as_str());
        if model.mimic_mode() == MimicMode::Coupled {
            let coords = model.joint_coordinates();
            let mut mimics = Map::new();
            for (j, &(c, m, o)) in model.joints().iter().zip(&coords) {
                if model.joint_index(&j.name).is_none() {
                    mimics.insert(
                        j.name.clone(),
                        json!({"mimics": model.joint_names()[c], "multiplier": m, "offset": o}),
                    );
                }
            }
            doc["mimic_joints"] = Value::Object(mimics);
        }
    }
    Ok(doc)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;

    /// Inputs are read to the nearest double: serde_json's default parser
    /// can be one unit in the last place off (its `float_roundtrip`
    /// feature, on in the workspace, makes it exact): it read
    /// −7221366417596049.0 as −7221366417596050, and example-robot-data's
    /// iris (joint limits ±1e16) failed the conformance check on it.
    #[test]
    fn inputs_are_read_exactly_and_echoed_bit_for_bit() {
        let mut model = Model::from_urdf_str(shri_dynamics::robots::TWO_LINK_CH4).unwrap();
        let text = r#"{"schema_version": 1, "samples": [{"q": [-7221366417596049.0, 0.1], "qd": [0.30000000000000004, 0], "qdd": [0, 0], "tau": [0, 0]}]}"#;
        let input: Value = serde_json::from_str(text).unwrap();
        let out = evaluate(&mut model, &input).unwrap();
        let s = &out["samples"][0];
        assert_eq!(s["q"][0].as_f64(), Some(-7_221_366_417_596_049.0));
        assert_eq!(s["qd"][0].as_f64(), Some(0.1 + 0.2));
        let (sin, cos) = (-7_221_366_417_596_049.0_f64).sin_cos();
        let r = &s["joint_poses"]["joint1"]["rotation"];
        let link = model.joints()[0].axis;
        // the rotation about the joint's axis by q: its cosine on the diagonal
        // of the two other axes
        let k = (0..3).find(|&k| link[k] != 0.0).unwrap();
        let a = (k + 1) % 3;
        assert!(
            (r[a][a].as_f64().unwrap() - cos).abs() < 1e-12,
            "{r} vs cos {cos}, sin {sin}"
        );
    }
}
