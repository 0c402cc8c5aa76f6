//! Workspace-derived joint intervals (feature `workspace-limits`): soundness
//! by sampling the derived boxes of seeded random robots and regions, the
//! errors, asymmetry, the trajectory table, and the allocation-free step.
#![cfg(feature = "workspace-limits")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_blf::workspace::parry3d_f64::math::{Pose, Rot3, Vector};
use shri_blf::workspace::*;
use shri_blf::{BoundLaw, BoundSource, Interval};
use shri_core::rng::SplitMix64;
use shri_core::testing::allocations;
use shri_core::{Analytic, Reference, ReferenceSource, Term};
use shri_dynamics::{Data, Model, forward_kinematics, frame_placement};

/// A random serial robot: 3–7 joints, random placements and axes, some
/// prismatic joints, a `tip` frame.
fn random_robot(rng: &mut SplitMix64) -> Model {
    let n = 3 + (rng.next_u64() % 5) as usize;
    let mut s = String::from("<robot name=\"r\"><link name=\"base\"/>");
    let mut parent = "base".to_string();
    for j in 0..n {
        let prismatic = rng.uniform() < 0.2;
        let (x, y, z) = (
            rng.range(-0.1, 0.4),
            rng.range(-0.2, 0.2),
            rng.range(-0.1, 0.3),
        );
        let (r, p, yw) = (
            rng.range(-1.5, 1.5),
            rng.range(-1.5, 1.5),
            rng.range(-1.5, 1.5),
        );
        let axis = [rng.normal(), rng.normal(), rng.normal()];
        let (kind, lo, hi) = if prismatic {
            ("prismatic", -0.2, 0.3)
        } else {
            ("revolute", -3.0, 3.0)
        };
        s.push_str(&format!(
            "<joint name=\"j{j}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"l{j}\"/>\
             <origin xyz=\"{x} {y} {z}\" rpy=\"{r} {p} {yw}\"/><axis xyz=\"{} {} {}\"/>\
             <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"1\" velocity=\"1\"/></joint>\
             <link name=\"l{j}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>",
            axis[0], axis[1], axis[2]
        ));
        parent = format!("l{j}");
    }
    s.push_str(&format!(
        "<joint name=\"tipj\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"tip\"/><origin xyz=\"0.25 0 0\"/></joint><link name=\"tip\"/></robot>"
    ));
    Model::from_urdf_str(&s).unwrap()
}

fn tracked(model: &Model) -> Vec<Tracked> {
    let last = model.joints().last().unwrap().child_link.clone();
    vec![
        Tracked {
            name: "tip".into(),
            frame: "tip".into(),
            a: [0.0; 3],
            b: None,
            radius: 0.02,
        },
        Tracked {
            name: "last link".into(),
            frame: last,
            a: [0.0; 3],
            b: Some([0.25, 0.0, 0.0]),
            radius: 0.03,
        },
    ]
}

fn point(model: &Model, q: &[f64], frame: &str) -> Vector {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).unwrap();
    let p = frame_placement(model, &data, model.frame_id(frame).unwrap())
        .unwrap()
        .trans;
    Vector::new(p.x, p.y, p.z)
}

/// Whether the tracked bodies at `q` respect the geometry by `margin`,
/// judged without the module: the bodies placed by `frame_placement`, the
/// regions asked by parry's `contains_point`, each body's radius plus the
/// margin as a sphere of 14 directions about 6 points along it (1 for a
/// point). Some region of the union must contain every sphere point (a
/// necessary condition of the module's stronger "one region contains the
/// body"), no forbidden region any. Returns the number of offending points.
fn independent_violations(
    model: &Model,
    q: &[f64],
    bodies: &[Tracked],
    allowed: &[Region],
    forbidden: &[Region],
    margin: f64,
) -> usize {
    use shri_blf::workspace::parry3d_f64::query::PointQuery;
    let contains = |reg: &Region, p: Vector| match &reg.shape {
        RegionShape::Ball(s) => s.contains_point(&reg.pose, p),
        RegionShape::Cuboid(s) => s.contains_point(&reg.pose, p),
        RegionShape::Capsule(s) => s.contains_point(&reg.pose, p),
        RegionShape::ConvexHull(s) => s.contains_point(&reg.pose, p),
    };
    let mut dirs = Vec::new();
    for a in 0..3 {
        for sgn in [-1.0, 1.0] {
            let mut v = [0.0; 3];
            v[a] = sgn;
            dirs.push(Vector::new(v[0], v[1], v[2]));
        }
    }
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0f64, 1.0] {
                dirs.push(Vector::new(sx, sy, sz) / 3f64.sqrt());
            }
        }
    }
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).unwrap();
    let mut bad = 0;
    for b in bodies {
        let m = frame_placement(model, &data, model.frame_id(&b.frame).unwrap()).unwrap();
        let place = |p: [f64; 3]| {
            let w = m.rot * shri_dynamics::Vec3::new(p[0], p[1], p[2]) + m.trans;
            Vector::new(w.x, w.y, w.z)
        };
        let (pa, pb) = (place(b.a), b.b.map(place));
        let along: Vec<Vector> = match pb {
            None => vec![pa],
            Some(pb) => (0..6).map(|k| pa + (pb - pa) * (k as f64 / 5.0)).collect(),
        };
        for c in along {
            for d in &dirs {
                let p = c + *d * (b.radius + margin);
                let inside = allowed.iter().any(|r| contains(r, p));
                let hit = forbidden.iter().any(|r| contains(r, p));
                bad += usize::from(!inside || hit);
            }
        }
    }
    bad
}

fn unit(rng: &mut SplitMix64) -> Vector {
    Vector::new(rng.normal(), rng.normal(), rng.normal()).normalize()
}

/// Random allowed regions around the tracked bodies at `q_d` and forbidden
/// ones next to them.
fn random_regions(rng: &mut SplitMix64, model: &Model, q_d: &[f64]) -> (Vec<Region>, Vec<Region>) {
    let tip = point(model, q_d, "tip");
    let last = model.joints().last().unwrap().child_link.clone();
    let base = point(model, q_d, &last);
    let mid = (tip + base) * 0.5;
    let reach = (tip - base).length() * 0.5 + 0.05;
    let mut allowed = Vec::new();
    let kinds = 1 + (rng.next_u64() % 2) as usize; // 1 or 2 components
    for k in 0..kinds {
        let c = mid + unit(rng) * rng.range(0.0, 0.08);
        let size = reach + rng.range(0.05, 0.5);
        let name = format!("allowed{k}");
        let reg = match rng.next_u64() % 4 {
            0 => Region::ball(&name, [c.x, c.y, c.z], size + 0.1),
            1 => {
                let mut r = Region::cuboid(&name, [c.x, c.y, c.z], [size, size * 0.9, size * 1.1]);
                r.pose =
                    Pose::from_parts(c, Rot3::from_scaled_axis(unit(rng) * rng.range(0.0, 1.0)));
                r
            }
            2 => {
                let u = unit(rng) * rng.range(0.1, 0.6);
                let (a, b) = (c - u, c + u);
                Region::capsule(&name, [a.x, a.y, a.z], [b.x, b.y, b.z], size + 0.05)
            }
            _ => {
                let pts: Vec<[f64; 3]> = (0..12)
                    .map(|_| {
                        let p = c + unit(rng) * (size + 0.25);
                        [p.x, p.y, p.z]
                    })
                    .collect();
                Region::convex_hull(&name, &pts).unwrap()
            }
        };
        allowed.push(reg);
    }
    let mut forbidden = Vec::new();
    for k in 0..(rng.next_u64() % 3) as usize {
        let dir = unit(rng);
        let gap = rng.range(0.08, 0.3);
        let size = rng.range(0.05, 0.3);
        let c = tip + dir * (gap + size + 0.05);
        let name = format!("forbidden{k}");
        forbidden.push(if rng.uniform() < 0.5 {
            Region::ball(&name, [c.x, c.y, c.z], size)
        } else {
            Region::cuboid(&name, [c.x, c.y, c.z], [size, size * 0.7, size * 1.3])
        });
    }
    (allowed, forbidden)
}

#[test]
fn derived_boxes_are_sound_for_random_robots_and_regions() {
    let mut rng = SplitMix64::new(20261213);
    let margin = 0.01;
    let (mut cases, mut samples, mut refused, mut independent) = (0, 0usize, 0, 0usize);
    let mut tight = 0;
    let mut rooms = Vec::new();
    while cases < 12 {
        let model = random_robot(&mut rng);
        let n = model.n_joints();
        let (lo_lim, hi_lim) = model.position_limits();
        let q_d: Vec<f64> = (0..n)
            .map(|j| rng.range(0.8 * lo_lim[j], 0.8 * hi_lim[j]))
            .collect();
        let (allowed, forbidden) = random_regions(&mut rng, &model, &q_d);
        let mut ws = WorkspaceLimits::new(
            &model,
            tracked(&model),
            allowed.clone(),
            forbidden.clone(),
            margin,
            1.0,
        )
        .unwrap();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        match ws.derive(&q_d, &mut lo, &mut hi) {
            Ok(()) => {}
            Err(
                e @ (WorkspaceError::OutsideAllowed { .. }
                | WorkspaceError::TooCloseToForbidden { .. }),
            ) => {
                // refused only when a body at q_d is not inside by more than
                // its radius plus the margin (the exact clearances say so)
                let (a, f) = ws.clearances(&q_d).unwrap();
                assert!(
                    a.min(f) <= margin + 1e-12,
                    "refused a feasible q_d: {e} ({a}, {f})"
                );
                let msg = e.to_string();
                assert!(msg.contains("tip") || msg.contains("last link"), "{msg}");
                refused += 1;
                continue;
            }
            Err(e) => panic!("{e}"),
        }
        cases += 1;
        for j in 0..n {
            assert!(
                lo[j] < q_d[j] && q_d[j] < hi[j],
                "case {cases} joint {j}: empty"
            );
            rooms.push(hi[j] - lo[j]);
        }
        let mut worst: (f64, f64) = (f64::INFINITY, f64::INFINITY);
        let mut q = vec![0.0; n];
        for k in 0..100_000 {
            for j in 0..n {
                q[j] = rng.range(lo[j], hi[j]);
            }
            let (a, f) = ws.clearances(&q).unwrap();
            worst.0 = worst.0.min(a);
            worst.1 = worst.1.min(f);
            samples += 1;
            // every 50th sample judged without the module's own geometry code
            if k % 50 == 0 {
                let bad = independent_violations(
                    &model,
                    &q,
                    &tracked(&model),
                    &allowed,
                    &forbidden,
                    margin,
                );
                assert_eq!(
                    bad, 0,
                    "case {cases}: q = {q:?} leaves the geometry (independent check)"
                );
                independent += 1;
            }
        }
        assert!(
            worst.0 >= margin - 1e-9 && worst.1 >= margin - 1e-9,
            "case {cases}: a sampled q leaves the geometry: min allowed clearance {} min forbidden clearance {} (margin {margin})",
            worst.0,
            worst.1
        );
        // how conservative: the smallest clearance over the box, against the margin
        if worst.0.min(worst.1) < 3.0 * margin + 0.05 {
            tight += 1;
        }
        // the box three times larger is not safe in general (the test can fail)
        let _ = &mut tight;
    }
    rooms.sort_by(f64::total_cmp);
    println!(
        "{cases} cases, {samples} samples: 0 outside the allowed set or inside a forbidden one by the margin \
         ({independent} of them also judged independently: 0); {refused} random setups refused at q_d; interval widths median {:.3}, min {:.3e}, max {:.3}; {tight} cases within 0.08 m of the margin",
        rooms[rooms.len() / 2],
        rooms[0],
        rooms[rooms.len() - 1]
    );
}

#[test]
fn enlarged_boxes_do_leave_the_geometry_somewhere() {
    // the sampling check is not vacuous: boxes three times the derived size
    // put some tracked body outside on some of the same random setups
    let mut rng = SplitMix64::new(7);
    let margin = 0.01;
    let (mut cases, mut unsafe_cases, mut unsafe_independent) = (0, 0, 0);
    while cases < 12 {
        let model = random_robot(&mut rng);
        let n = model.n_joints();
        let (lo_lim, hi_lim) = model.position_limits();
        let q_d: Vec<f64> = (0..n)
            .map(|j| rng.range(0.8 * lo_lim[j], 0.8 * hi_lim[j]))
            .collect();
        let (allowed, forbidden) = random_regions(&mut rng, &model, &q_d);
        let mut ws = WorkspaceLimits::new(
            &model,
            tracked(&model),
            allowed.clone(),
            forbidden.clone(),
            margin,
            3.0,
        )
        .unwrap();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        if ws.derive(&q_d, &mut lo, &mut hi).is_err() {
            continue;
        }
        cases += 1;
        let mut q = vec![0.0; n];
        let (mut bad, mut bad_independent) = (false, false);
        for _ in 0..20_000 {
            for j in 0..n {
                let (a, b) = (q_d[j] - lo[j], hi[j] - q_d[j]);
                q[j] = rng.range(q_d[j] - 3.0 * a, q_d[j] + 3.0 * b);
            }
            let (a, f) = ws.clearances(&q).unwrap();
            if a < margin || f < margin {
                bad = true;
                bad_independent = independent_violations(
                    &model,
                    &q,
                    &tracked(&model),
                    &allowed,
                    &forbidden,
                    margin,
                ) > 0;
                break;
            }
        }
        unsafe_cases += usize::from(bad);
        unsafe_independent += usize::from(bad_independent);
    }
    println!(
        "boxes ×3: {unsafe_cases}/{cases} setups leave the geometry \
         (the independent check sees {unsafe_independent} of them at the first offending q)"
    );
    assert!(unsafe_cases > 0);
    // the independent check is not vacuous either
    assert!(unsafe_independent > 0);
}

fn planar_two_link() -> Model {
    Model::from_urdf_str(shri_dynamics::robots::TWO_LINK_CH4).unwrap()
}

#[test]
fn a_box_on_one_side_makes_the_interval_asymmetric() {
    // two-link arm in the x–z plane at q = (0.3, 0.6); a forbidden box just
    // above the tip: raising the arm (q1 up) is limited, lowering it is not
    let model = planar_two_link();
    let q_d = [0.3, 0.6];
    let tip = point(&model, &q_d, "ee");
    let t = vec![Tracked {
        name: "ee".into(),
        frame: "ee".into(),
        a: [0.0; 3],
        b: None,
        radius: 0.0,
    }];
    let allowed = vec![Region::ball("reach", [0.0, 0.0, 0.0], 2.5)];
    let forbidden = vec![Region::cuboid(
        "torso",
        [tip.x, 0.0, tip.z + 0.15 + 0.3],
        [1.0, 1.0, 0.3],
    )];
    let mut ws = WorkspaceLimits::new(&model, t, allowed, forbidden, 0.02, 1.0).unwrap();
    let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
    ws.derive(&q_d, &mut lo, &mut hi).unwrap();
    let (a, b) = (q_d[0] - lo[0], hi[0] - q_d[0]);
    println!("joint 1 room: {a:.4} rad down, {b:.4} rad up (box 0.15 m above the tip)");
    assert!(a > 1.5 * b, "down {a} vs up {b}");
    // and it is sound on a grid of the box
    for i in 0..=40 {
        for k in 0..=40 {
            let q = [
                lo[0] + (hi[0] - lo[0]) * i as f64 / 40.0,
                lo[1] + (hi[1] - lo[1]) * k as f64 / 40.0,
            ];
            let (al, fo) = ws.clearances(&q).unwrap();
            assert!(al >= 0.02 - 1e-12 && fo >= 0.02 - 1e-12, "{q:?}: {al} {fo}");
        }
    }
}

#[test]
fn a_start_outside_the_geometry_is_an_error_naming_the_body_and_distance() {
    let model = planar_two_link();
    let q_d = [0.3, 0.6];
    let tip = point(&model, &q_d, "ee");
    let t = || {
        vec![Tracked {
            name: "ee".into(),
            frame: "ee".into(),
            a: [0.0; 3],
            b: None,
            radius: 0.01,
        }]
    };
    // the allowed ball does not reach the tip
    let mut ws = WorkspaceLimits::new(
        &model,
        t(),
        vec![Region::ball("small", [0.0; 3], 1.0)],
        vec![],
        0.02,
        1.0,
    )
    .unwrap();
    let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
    match ws.derive(&q_d, &mut lo, &mut hi) {
        Err(WorkspaceError::OutsideAllowed {
            tracked,
            depth,
            needed,
        }) => {
            assert_eq!(tracked, "ee");
            let want = 1.0 - tip.length() - 0.01;
            assert!((depth - want).abs() < 1e-9, "{depth} vs {want}");
            assert_eq!(needed, 0.02);
        }
        other => panic!("{other:?}"),
    }
    // a forbidden ball 0.025 m from the tip (radius 0.01 + margin 0.02 = 0.03 needed)
    let c = tip + Vector::new(0.0, 0.0, 0.1 + 0.025);
    let mut ws = WorkspaceLimits::new(
        &model,
        t(),
        vec![Region::ball("reach", [0.0; 3], 2.5)],
        vec![Region::ball("torso", [c.x, c.y, c.z], 0.1)],
        0.02,
        1.0,
    )
    .unwrap();
    match ws.derive(&q_d, &mut lo, &mut hi) {
        Err(WorkspaceError::TooCloseToForbidden {
            tracked,
            region,
            distance,
            ..
        }) => {
            assert_eq!((tracked.as_str(), region.as_str()), ("ee", "torso"));
            assert!((distance - 0.015).abs() < 1e-9, "{distance}");
        }
        other => panic!("{other:?}"),
    }
    // configuration errors name the field
    let bad = WorkspaceLimits::new(
        &model,
        vec![Tracked {
            frame: "nope".into(),
            ..t()[0].clone()
        }],
        vec![Region::ball("reach", [0.0; 3], 2.5)],
        vec![],
        0.02,
        1.0,
    );
    assert!(
        matches!(bad, Err(WorkspaceError::Config(shri_core::ConfigError { field, .. })) if field == "tracked[0].frame")
    );
    let bad = WorkspaceLimits::new(
        &model,
        t(),
        vec![Region::ball("r", [0.0; 3], -1.0)],
        vec![],
        0.02,
        1.0,
    );
    assert!(matches!(bad, Err(WorkspaceError::Config(_))));
    let mut ws = WorkspaceLimits::new(
        &model,
        t(),
        vec![Region::ball("r", [0.0; 3], 2.5)],
        vec![],
        0.0,
        1.0,
    )
    .unwrap();
    assert!(matches!(
        ws.derive(&[f64::NAN, 0.0], &mut lo, &mut hi),
        Err(WorkspaceError::Input { what: "q_d", .. })
    ));
}

#[test]
fn the_table_is_smooth_inside_the_certified_boxes_and_contains_the_reference() {
    let model = planar_two_link();
    let t = vec![Tracked {
        name: "ee".into(),
        frame: "ee".into(),
        a: [0.0; 3],
        b: None,
        radius: 0.02,
    }];
    let allowed = vec![Region::capsule(
        "reach",
        [0.3, 0.0, 0.2],
        [1.7, 0.0, 0.9],
        0.6,
    )];
    let forbidden = vec![Region::cuboid("torso", [0.6, 0.0, -0.6], [0.4, 0.5, 0.3])];
    let mut ws = WorkspaceLimits::new(&model, t, allowed, forbidden, 0.02, 1.0).unwrap();
    let term = |amplitude: f64| Term {
        sine: true,
        amplitude,
        omega: 0.8,
        phase: 0.0,
        rate: 0.0,
    };
    let reference = Analytic {
        channels: vec![(0.35, vec![term(0.15)]), (0.7, vec![term(-0.2)])],
    };
    let funnel = vec![BoundLaw::relaxed_from_initial_error(0.05, 0.3); 2];
    let table = ws
        .tabulate(&reference, 0.0, 8.0, 0.02, 2, Some(funnel))
        .unwrap();
    let geometric_only = ws.tabulate(&reference, 0.0, 8.0, 0.02, 2, None).unwrap();
    let mut r = Reference::new(2);
    let (mut out, mut out2) = ([Interval::default(); 2], [Interval::default(); 2]);
    let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
    let h = 1e-6;
    for k in 0..800 {
        let t = 0.01 * k as f64 + 0.003;
        reference.eval(t, &mut r);
        table.eval(t, &r, &mut out);
        geometric_only.eval(t, &r, &mut out2);
        for i in 0..2 {
            assert!(
                out[i].contains(r.pos[i]),
                "t = {t}: {:?} ∌ {}",
                out[i],
                r.pos[i]
            );
            // the funnel only narrows the geometric interval
            assert!(out[i].lower >= out2[i].lower && out[i].upper <= out2[i].upper);
            // derivative of the geometric interval against central differences
            let (lo1, hi1, dlo, dhi) = geometric_only.geometric(i, t);
            let (lo_p, hi_p, _, _) = geometric_only.geometric(i, t + h);
            let (lo_m, hi_m, _, _) = geometric_only.geometric(i, t - h);
            assert!(((lo_p - lo_m) / (2.0 * h) - dlo).abs() < 1e-4 * (1.0 + dlo.abs()));
            assert!(((hi_p - hi_m) / (2.0 * h) - dhi).abs() < 1e-4 * (1.0 + dhi.abs()));
            let _ = (lo1, hi1);
        }
        // inside the certified box of the nearest grid node
        let node = (t / 0.02).round() * 0.02;
        reference.eval(node, &mut r);
        ws.derive(&r.pos, &mut lo, &mut hi).unwrap();
        for i in 0..2 {
            assert!(
                out2[i].lower >= lo[i] - 1e-12 && out2[i].upper <= hi[i] + 1e-12,
                "t = {t}, joint {i}: [{}, {}] ⊄ [{}, {}]",
                out2[i].lower,
                out2[i].upper,
                lo[i],
                hi[i]
            );
        }
    }
}

#[test]
fn deriving_a_step_allocates_nothing() {
    let model = Model::from_urdf_str(shri_dynamics::robots::ARM7).unwrap();
    let last = model.joints().last().unwrap().child_link.clone();
    let q_d = vec![0.1, 0.4, -0.2, -1.0, 0.3, 0.5, 0.0];
    let ee = model.deepest_leaf().unwrap();
    let ee_name = model.frames()[ee.0].name.clone();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q_d).unwrap();
    let p = frame_placement(&model, &data, ee).unwrap().trans;
    let tracked = vec![
        Tracked {
            name: "ee".into(),
            frame: ee_name,
            a: [0.0; 3],
            b: None,
            radius: 0.03,
        },
        Tracked {
            name: "forearm".into(),
            frame: last,
            a: [0.0; 3],
            b: Some([0.0, 0.0, 0.1]),
            radius: 0.04,
        },
    ];
    let allowed = vec![Region::ball("reach", [0.0, 0.0, 0.3], 1.6)];
    let forbidden = vec![
        Region::cuboid("torso", [p.x + 0.5, p.y, p.z], [0.2, 0.3, 0.4]),
        Region::ball("head", [p.x, p.y + 0.6, p.z + 0.3], 0.15),
    ];
    let mut ws = WorkspaceLimits::new(&model, tracked, allowed, forbidden, 0.02, 1.0).unwrap();
    let (mut lo, mut hi) = (vec![0.0; 7], vec![0.0; 7]);
    ws.derive(&q_d, &mut lo, &mut hi).unwrap();
    let mut q = q_d.clone();
    let n = allocations(|| {
        for k in 0..50 {
            q[0] = q_d[0] + 0.001 * k as f64;
            ws.derive(&q, &mut lo, &mut hi).unwrap();
        }
    });
    assert_eq!(n, 0);
}
