//! The `workspace-limits` case: the chapter-2 controller
//! ([`shri_blf::TanBlfController`]) on the §2.4 arm, with joint intervals
//! derived from workspace geometry ([`shri_blf::workspace`]): a reachable
//! workspace the tracked bodies must stay in and a forbidden region (the
//! patient's torso), intersected with (2.45) laws from the `[constraints]`
//! table (the funnel that admits the initial error).
//!
//! The scenario is an ordinary `tan-blf` file with a
//! `[constraints.workspace]` table ([`WorkspaceSpec`]). Extra metrics: `min_allowed_clearance`,
//! `min_forbidden_clearance` (signed distances along the run, the tracked
//! radii subtracted, positive = safe), `min_interval_width`,
//! `max_asymmetry` (largest ratio of the two sides of a derived interval);
//! extra trace columns `ee[x]`, `ee[z]`, the clearances, and the reference's
//! end-effector path and the shapes' outlines for the path figure.

use shri_blf::workspace::{Region, Tracked, WorkspaceBounds, WorkspaceLimits};
use shri_blf::{BoundSource, Centre};
use shri_core::{Reference, ReferenceSource};
use shri_dynamics::{Data, Model, forward_kinematics, frame_placement};
use shri_plant::Trace;
use shri_plot::XAxis;

use crate::CaseError;
use crate::figures::figure;
use crate::run::{CaseRun, column};
use crate::scenario::{RegionSpec, Scenario, WorkspaceSpec};

impl RegionSpec {
    fn build(&self) -> Result<Region, String> {
        Ok(match self {
            RegionSpec::Ball {
                name,
                centre,
                radius,
            } => Region::ball(name, *centre, *radius),
            RegionSpec::Cuboid {
                name,
                centre,
                half_extents,
            } => Region::cuboid(name, *centre, *half_extents),
            RegionSpec::Capsule { name, a, b, radius } => Region::capsule(name, *a, *b, *radius),
            RegionSpec::ConvexHull { name, points } => {
                Region::convex_hull(name, points).map_err(|e| e.to_string())?
            }
        })
    }

    /// Outline in the plane of world axes `(0, 2)` (x–z), `k` points.
    fn outline(&self, k: usize) -> Vec<[f64; 2]> {
        let circle = |c: [f64; 2], r: f64, from: f64, to: f64, m: usize| -> Vec<[f64; 2]> {
            (0..m)
                .map(|i| {
                    let a = from + (to - from) * i as f64 / (m - 1).max(1) as f64;
                    [c[0] + r * a.cos(), c[1] + r * a.sin()]
                })
                .collect()
        };
        let mut pts = match self {
            RegionSpec::Ball { centre, radius, .. } => circle(
                [centre[0], centre[2]],
                *radius,
                0.0,
                std::f64::consts::TAU,
                k,
            ),
            RegionSpec::Cuboid {
                centre,
                half_extents,
                ..
            } => {
                let (x0, x1) = (centre[0] - half_extents[0], centre[0] + half_extents[0]);
                let (z0, z1) = (centre[2] - half_extents[2], centre[2] + half_extents[2]);
                vec![[x0, z0], [x1, z0], [x1, z1], [x0, z1], [x0, z0]]
            }
            RegionSpec::Capsule { a, b, radius, .. } => {
                let ang = (b[2] - a[2]).atan2(b[0] - a[0]);
                let half = std::f64::consts::FRAC_PI_2;
                let m = k / 2;
                let mut v = circle([b[0], b[2]], *radius, ang - half, ang + half, m);
                v.extend(circle(
                    [a[0], a[2]],
                    *radius,
                    ang + half,
                    ang + 3.0 * half,
                    m,
                ));
                v.push(v[0]);
                v
            }
            RegionSpec::ConvexHull { points, .. } => {
                let mut v: Vec<[f64; 2]> = points.iter().map(|p| [p[0], p[2]]).collect();
                v.push(v[0]);
                v
            }
        };
        // resample to k points by repeating the last one
        while pts.len() < k {
            let last = pts[pts.len() - 1];
            pts.push(last);
        }
        pts.truncate(k);
        pts
    }
}

fn err(scenario: &Scenario, e: impl std::fmt::Display) -> CaseError {
    scenario.err(e)
}

/// Builds the derivation of a scenario's `[constraints.workspace]`.
///
/// # Errors
/// An invalid table, naming the field.
pub fn limits(
    scenario: &Scenario,
    model: &Model,
) -> Result<(WorkspaceLimits, WorkspaceSpec), CaseError> {
    let spec = scenario
        .constraints
        .as_ref()
        .and_then(|c| c.workspace.clone())
        .ok_or_else(|| err(scenario, "[constraints.workspace] is required"))?;
    let build = |v: &[RegionSpec], what: &str| -> Result<Vec<Region>, CaseError> {
        v.iter()
            .enumerate()
            .map(|(k, r)| {
                r.build()
                    .map_err(|e| err(scenario, format!("constraints.workspace.{what}[{k}]: {e}")))
            })
            .collect()
    };
    let tracked = spec
        .tracked
        .iter()
        .map(|t| Tracked {
            name: t.name.clone(),
            frame: t.frame.clone(),
            a: t.a,
            b: t.b,
            radius: t.radius,
        })
        .collect();
    let ws = WorkspaceLimits::new(
        model,
        tracked,
        build(&spec.allowed, "allowed")?,
        build(&spec.forbidden, "forbidden")?,
        spec.margin,
        spec.max_room,
    )
    .map_err(|e| err(scenario, e))?;
    Ok((ws, spec))
}

/// The scenario's joint intervals: certified from its geometry along
/// `q_d(t)`, intersected with its (2.45) laws, checked to contain `q(0)`.
///
/// # Errors
/// An invalid scenario, geometry or constraints table; a reference whose
/// bodies are not inside the geometry by the margin (naming the body and
/// the time); a start `q(0)` outside the derived interval at `t = 0`.
pub fn bounds(scenario: &Scenario, model: &Model) -> Result<WorkspaceBounds, CaseError> {
    Ok(derive(scenario, model)?.0)
}

/// The bounds, the derivation, its spec and the laws.
fn derive(
    scenario: &Scenario,
    model: &Model,
) -> Result<
    (
        WorkspaceBounds,
        WorkspaceLimits,
        WorkspaceSpec,
        Vec<shri_blf::BoundLaw>,
    ),
    CaseError,
> {
    let n = model.nv();
    let (ws, spec) = limits(scenario, model)?;
    let (_, centre, laws) = crate::ch2::config(scenario, model)?;
    if centre != Centre::ReferencePosition || laws.len() != n {
        return Err(err(
            scenario,
            "constraints: one (2.45) law per joint, centre = \"reference_position\" (the funnel)",
        ));
    }
    let reference = scenario.analytic_reference()?;
    let mut ws = ws;
    let bounds = ws
        .tabulate(
            &reference,
            0.0,
            scenario.duration,
            spec.grid,
            spec.window,
            Some(laws.clone()),
        )
        .map_err(|e| err(scenario, e))?;
    // q(0) must lie inside the interval at t = 0
    let mut r0 = Reference::new(n);
    reference.eval(0.0, &mut r0);
    let mut iv0 = vec![shri_blf::Interval::default(); n];
    bounds.eval(0.0, &r0, &mut iv0);
    for (j, iv) in iv0.iter().enumerate() {
        let q = scenario.initial.q.get(j).copied().unwrap_or(f64::NAN);
        if !iv.contains(q) {
            return Err(err(
                scenario,
                format!(
                    "initial.q[{j}] = {q} is outside its derived interval ({}, {}) at t = 0",
                    iv.lower, iv.upper
                ),
            ));
        }
    }
    Ok((bounds, ws, spec, laws))
}

/// Runs the scenario (see the module docs).
///
/// # Errors
/// As [`bounds`].
pub fn run(scenario: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    let n = model.nv();
    let (bounds, mut ws, spec, laws) = derive(scenario, model)?;
    let reference = scenario.analytic_reference()?;
    // the derived intervals at the grid nodes, for their metrics
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    let (mut min_width, mut max_asym) = (f64::INFINITY, 1.0f64);
    let mut r = Reference::new(n);
    let steps = (scenario.duration / spec.grid).ceil() as usize;
    for k in 0..=steps {
        reference.eval(k as f64 * spec.grid, &mut r);
        ws.derive(&r.pos, &mut lo, &mut hi)
            .map_err(|e| err(scenario, e))?;
        for j in 0..n {
            let (a, b) = (r.pos[j] - lo[j], hi[j] - r.pos[j]);
            min_width = min_width.min(a + b);
            max_asym = max_asym.max(a.max(b) / a.min(b));
        }
    }
    let mut run = crate::ch2::run_with(scenario, model, bounds, &laws)?;
    // clearances and the end-effector path along the run
    let names: Vec<String> = model.joint_names().to_vec();
    let qcols: Vec<Vec<f64>> = names
        .iter()
        .map(|nm| column(&run.trace, &format!("q[{nm}]")))
        .collect();
    let rows = run.trace.n_rows();
    // the paths of every tracked body's end points
    let mut track_pts: Vec<(String, shri_dynamics::FrameId, shri_dynamics::Vec3)> = Vec::new();
    for (k, t) in spec.tracked.iter().enumerate() {
        let f = model.frame_id(&t.frame).ok_or_else(|| {
            err(
                scenario,
                format!(
                    "constraints.workspace.tracked[{k}].frame: no frame '{}'",
                    t.frame
                ),
            )
        })?;
        let v = |p: [f64; 3]| shri_dynamics::Vec3::new(p[0], p[1], p[2]);
        match t.b {
            None => track_pts.push((t.name.clone(), f, v(t.a))),
            Some(b) => {
                track_pts.push((format!("{} a", t.name), f, v(t.a)));
                track_pts.push((format!("{} b", t.name), f, v(b)));
            }
        }
    }
    let first = &spec.tracked[0];
    let ee = model.frame_id(&first.frame).ok_or_else(|| {
        err(
            scenario,
            format!(
                "constraints.workspace.tracked[0].frame: no frame '{}'",
                first.frame
            ),
        )
    })?;
    let ee_offset = shri_dynamics::Vec3::new(first.a[0], first.a[1], first.a[2]);
    let mut data = Data::new(model);
    let mut extra: Vec<Vec<f64>> = Vec::with_capacity(rows);
    let (mut min_allowed, mut min_forbidden) = (f64::INFINITY, f64::INFINITY);
    let t = column(&run.trace, "t");
    let outlines: Vec<Vec<[f64; 2]>> = spec
        .allowed
        .iter()
        .chain(&spec.forbidden)
        .map(|r| r.outline(rows.max(2)))
        .collect();
    let xz = |data: &mut Data,
              q: &[f64],
              f: shri_dynamics::FrameId,
              off: shri_dynamics::Vec3|
     -> [f64; 2] {
        if forward_kinematics(model, data, q).is_ok()
            && let Ok(p) = frame_placement(model, data, f)
        {
            let w = p.rot * off + p.trans;
            [w.x, w.z]
        } else {
            [f64::NAN, f64::NAN]
        }
    };
    for row in 0..rows {
        let q: Vec<f64> = qcols.iter().map(|c| c[row]).collect();
        let (a, f) = ws.clearances(&q).map_err(|e| err(scenario, e))?;
        min_allowed = min_allowed.min(a);
        min_forbidden = min_forbidden.min(f);
        let p = xz(&mut data, &q, ee, ee_offset);
        reference.eval(t[row], &mut r);
        let pd = xz(&mut data, &r.pos, ee, ee_offset);
        let mut v = vec![p[0], p[1], pd[0], pd[1], a, f.min(1e3)];
        for o in &outlines {
            v.push(o[row.min(o.len() - 1)][0]);
            v.push(o[row.min(o.len() - 1)][1]);
        }
        for (_, fr, off) in &track_pts {
            let p = xz(&mut data, &q, *fr, *off);
            v.push(p[0]);
            v.push(p[1]);
        }
        extra.push(v);
    }
    let mut cols: Vec<(String, String)> = vec![
        ("ee[x]".into(), "m".into()),
        ("ee[z]".into(), "m".into()),
        ("ee_d[x]".into(), "m".into()),
        ("ee_d[z]".into(), "m".into()),
        ("allowed_clearance".into(), "m".into()),
        ("forbidden_clearance".into(), "m".into()),
    ];
    let region_names: Vec<String> = spec
        .allowed
        .iter()
        .chain(&spec.forbidden)
        .map(|r| match r {
            RegionSpec::Ball { name, .. }
            | RegionSpec::Cuboid { name, .. }
            | RegionSpec::Capsule { name, .. }
            | RegionSpec::ConvexHull { name, .. } => name.clone(),
        })
        .collect();
    for nm in &region_names {
        cols.push((format!("outline_{nm}[x]"), "m".into()));
        cols.push((format!("outline_{nm}[z]"), "m".into()));
    }
    for (nm, _, _) in &track_pts {
        cols.push((format!("path_{nm}[x]"), "m".into()));
        cols.push((format!("path_{nm}[z]"), "m".into()));
    }
    run.trace = append_columns(&run.trace, cols, &extra);
    run.metrics.insert("min_allowed_clearance", min_allowed);
    run.metrics.insert("min_forbidden_clearance", min_forbidden);
    run.metrics.insert("margin", spec.margin);
    run.metrics.insert("min_interval_width", min_width);
    run.metrics.insert("max_asymmetry", max_asym);
    // figures: the path against the shapes, and the clearances
    let s = &scenario.name;
    let mut series = Vec::new();
    let mut xs = Vec::new();
    for (nm, _, _) in &track_pts {
        series.push((format!("path_{nm}[z]"), format!("{nm} (actual)")));
        xs.push(format!("path_{nm}[x]"));
    }
    let mut dashed = vec![(
        "ee_d[z]".to_string(),
        format!("{}: reference (FK of q_d)", first.name),
    )];
    let mut dxs = vec!["ee_d[x]".to_string()];
    for (k, nm) in region_names.iter().enumerate() {
        let label = if k < spec.allowed.len() {
            format!("allowed: {nm}")
        } else {
            format!("forbidden: {nm}")
        };
        dashed.push((format!("outline_{nm}[z]"), label));
        dxs.push(format!("outline_{nm}[x]"));
    }
    xs.extend(dxs);
    let mut path = figure(
        format!("{s}: paths of the tracked bodies and the regions (x–z plane)"),
        "z (m)",
        series,
        dashed,
    );
    path.x_axis = Some(XAxis {
        label: "x (m)".into(),
        columns: xs,
    });
    path.size = (750, 700);
    run.figures.push(("path.png".into(), path));
    run.figures.push((
        "clearances.png".into(),
        figure(
            format!(
                "{s}: signed clearances of the tracked bodies (positive = safe) and the margin"
            ),
            "clearance (m)",
            vec![
                (
                    "allowed_clearance".into(),
                    "inside the allowed region".into(),
                ),
                (
                    "forbidden_clearance".into(),
                    "from the forbidden region".into(),
                ),
            ],
            vec![],
        )
        .with_hline(spec.margin, format!("margin {} m", spec.margin))
        .with_hline(0.0, "boundary (0)"),
    ));
    Ok(run)
}

/// A copy of `trace` with columns appended (`extra[row]` per row).
fn append_columns(trace: &Trace, cols: Vec<(String, String)>, extra: &[Vec<f64>]) -> Trace {
    let mut all: Vec<(String, String)> = trace
        .names()
        .iter()
        .cloned()
        .zip(trace.units().iter().cloned())
        .collect();
    all.extend(cols);
    let mut out = Trace::new(all, trace.n_rows());
    let mut row = Vec::new();
    for (r, e) in extra.iter().enumerate().take(trace.n_rows()) {
        row.clear();
        row.extend_from_slice(trace.row(r));
        row.extend_from_slice(e);
        out.push_row(&row);
    }
    out
}
