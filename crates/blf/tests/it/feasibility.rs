//! Tests of the §3.4 feasibility check (`shri_blf::feasibility`).
//!
//! Tolerances used here:
//! * constraint margins: `MARGIN_TOLERANCE = 1e-8` (the crate's own);
//! * SLSQP vs COBYLA: `1e-8` on every design variable and on `J`. Both
//!   keep only points feasible to 1e-12; SLSQP (analytic gradients) reaches
//!   the §3.6.1 vertex to ~1e-13 from distant starts, COBYLA stops when its
//!   trust radius reaches `rhoend = 1e-11` and, at a vertex where the active
//!   constraints fix every variable, its linear models are exact up to the
//!   curvature of `tanh`, so it lands within a few `rhoend` (observed
//!   ~1e-12). 1e-8 is a thousand times looser than either, still far below
//!   any meaningful digit of a gain;
//! * closed forms (D) of the module docs: `1e-9`.

use proptest::prelude::*;
use shri_blf::feasibility::{
    ConstraintKind, DesignPoint, FeasibilityError, FeasibilityProblem, FixedDesign,
    MARGIN_TOLERANCE, Solver,
};

const AGREE: f64 = 1e-8;

/// `c₁ = (k_v − x̄_d1)/(1 + tanh m)`, `k_c = c₁ tanh m` (module docs, (D)).
fn closed_form(kv: f64, xd1: f64, m: f64) -> (f64, f64) {
    let c1 = (kv - xd1) / (1.0 + m.tanh());
    (c1, c1 * m.tanh())
}

fn all_vars(p: &DesignPoint) -> Vec<f64> {
    [&p.a, &p.b, &p.c1, &p.kc]
        .into_iter()
        .flatten()
        .copied()
        .collect()
}

fn assert_feasible(problem: &FeasibilityProblem, point: &DesignPoint) {
    for c in problem.check(point).expect("valid point") {
        assert!(c.margin >= -MARGIN_TOLERANCE, "{c} violated");
    }
}

/// Feasibility for the grid searches: the solver's own points satisfy the
/// constraints to ~1e-12 (it records iterates within 1e-12), so the grid
/// uses 1e-11; any grid step (≥ 1e-4) that improved `J` by more than the
/// 1e-10 slack allowed below would have to violate a constraint by far more.
fn grid_feasible(problem: &FeasibilityProblem, point: &DesignPoint) -> bool {
    problem
        .check(point)
        .expect("valid point")
        .iter()
        .all(|c| c.margin >= -GRID_FEAS)
}

const GRID_FEAS: f64 = 1e-11;
const GRID_SLACK: f64 = 1e-10;

fn with_joint0(point: &DesignPoint, v: [f64; 4]) -> DesignPoint {
    let mut p = point.clone();
    p.a[0] = v[0];
    p.b[0] = v[1];
    p.c1[0] = v[2];
    p.kc[0] = v[3];
    p
}

#[test]
fn thesis_3_6_1_data_is_the_thesis_s() {
    let p = FeasibilityProblem::thesis_3_6_1();
    assert_eq!(p.kv, [3.0, 3.0]); // k_vi = 3
    assert_eq!(p.xd1_bar, [1.0, 1.0]); // x_d = [cos t, −cos t]
    assert_eq!(p.kb, [1.2931, 1.2931]); // printed |a*| = |b*|
    assert_eq!(p.qd0, [0.0, 0.0]);
    assert_eq!(p.xd_dot0, [0.0, 0.0]);
    let e0 = std::f64::consts::FRAC_PI_4 - 1.0; // q(0) − x_d(0)
    assert_eq!(p.e0, Some(vec![e0, -e0]));
    assert_eq!((p.gamma1, p.gamma2), (3.0, 1.0));
    assert_eq!(p.strict_margin, 0.0);
    assert_eq!(p.fixed, FixedDesign::default());
    p.validate().unwrap();
}

#[test]
fn optimum_satisfies_every_constraint() {
    let p = FeasibilityProblem::thesis_3_6_1();
    for solver in [Solver::Slsqp, Solver::Cobyla] {
        let r = p.solve_with(solver).unwrap();
        assert_eq!(r.solver, solver);
        assert!(r.evaluations > 0 && r.solver_runs > 0);
        assert_eq!(r.constraints.len(), 2 * 9);
        assert!(
            r.min_margin() >= -MARGIN_TOLERANCE,
            "{solver}: {:?}",
            r.constraints
        );
        assert_feasible(&p, &r.point);
        // the reported constraints are the check() of the reported point
        assert_eq!(r.constraints, p.check(&r.point).unwrap());
        assert!((r.objective - p.objective(&r.point).unwrap()).abs() < 1e-14);
        // Active set (D): both lines of (3.27) and both ends of the interval.
        for i in 0..2 {
            for kind in [
                "velocity_bound",
                "z_barrier_upper",
                "z_barrier_lower",
                "interval_lower",
                "interval_upper",
            ] {
                let c = r.constraint(&format!("{kind}[{i}]")).unwrap();
                assert!(c.margin.abs() < 1e-8, "{solver}: {c} should be active");
            }
            // Theorem 3.1 quantities
            assert!((r.alpha_bar[i] - (r.point.c1[i] + 1.0)).abs() < 1e-15);
            assert!((r.z_max[i] - r.point.kc[i]).abs() < 1e-8);
        }
    }
}

#[test]
fn optimum_matches_closed_form_and_errata() {
    let p = FeasibilityProblem::thesis_3_6_1();
    let r = p.solve().unwrap();
    let (c1, kc) = closed_form(3.0, 1.0, 1.2931);
    for i in 0..2 {
        assert!((r.point.c1[i] - c1).abs() < 1e-9, "c1 = {}", r.point.c1[i]);
        assert!((r.point.kc[i] - kc).abs() < 1e-9, "kc = {}", r.point.kc[i]);
        assert!((r.point.a[i] + 1.2931).abs() < 1e-9);
        assert!((r.point.b[i] - 1.2931).abs() < 1e-9);
        // ERRATA (D): "about c₁ = 1.075, k_c = 0.925"; calibration 1.0753 / 0.9247
        assert!((r.point.c1[i] - 1.0753).abs() < 1e-4);
        assert!((r.point.kc[i] - 0.9247).abs() < 1e-4);
    }
    let j = -2.0 * (3.0 * c1 + kc + 2.0 * 1.2931);
    assert!((r.objective - j).abs() < 1e-9, "J = {}", r.objective);
}

#[test]
fn optimum_moves_with_kb_as_the_errata_says() {
    // ERRATA calibration: k_b = 1, 1.5, 2 → c₁ ≈ 1.135, 1.050, 1.018
    for (kb, expected) in [(1.0, 1.135), (1.5, 1.050), (2.0, 1.018)] {
        let mut p = FeasibilityProblem::thesis_3_6_1();
        p.kb = vec![kb, kb];
        let r = p.solve().unwrap();
        let (c1, kc) = closed_form(3.0, 1.0, kb);
        assert!((r.point.c1[0] - c1).abs() < 1e-9);
        assert!((r.point.kc[0] - kc).abs() < 1e-9);
        assert!(
            (r.point.c1[0] - expected).abs() < 1e-3,
            "kb = {kb}: c1 = {}",
            r.point.c1[0]
        );
    }
}

#[test]
fn optimum_is_locally_optimal_on_a_grid() {
    let p = FeasibilityProblem::thesis_3_6_1();
    let r = p.solve().unwrap();
    let v0 = [r.point.a[0], r.point.b[0], r.point.c1[0], r.point.kc[0]];
    let mut n_feasible = 0;
    for h in [1e-4, 1e-3, 1e-2, 1e-1] {
        let steps = [-2.0, -1.0, 0.0, 1.0, 2.0];
        for da in steps {
            for db in steps {
                for dc in steps {
                    for dk in steps {
                        let v = [
                            v0[0] + h * da,
                            v0[1] + h * db,
                            v0[2] + h * dc,
                            v0[3] + h * dk,
                        ];
                        let q = with_joint0(&r.point, v);
                        if grid_feasible(&p, &q) {
                            n_feasible += 1;
                            let j = p.objective(&q).unwrap();
                            assert!(j >= r.objective - GRID_SLACK, "lower J = {j} at {v:?}");
                        }
                    }
                }
            }
        }
    }
    assert!(
        n_feasible > 50,
        "the grid must contain feasible points ({n_feasible})"
    );
}

#[test]
fn optimum_is_global_on_a_coarse_grid() {
    // Per joint (the problem is separable): the whole box of joint 0.
    let p = FeasibilityProblem::thesis_3_6_1();
    let r = p.solve().unwrap();
    let n = 16;
    let lin = |lo: f64, hi: f64, k: usize| lo + (hi - lo) * k as f64 / n as f64;
    for ia in 0..=n {
        for ib in 0..=n {
            let (a, b) = (lin(-1.2931, 1.2931, ia), lin(-1.2931, 1.2931, ib));
            for ic in 0..=n {
                for ik in 0..=n {
                    let q = with_joint0(&r.point, [a, b, lin(0.0, 2.0, ic), lin(0.0, 2.0, ik)]);
                    if grid_feasible(&p, &q) {
                        assert!(p.objective(&q).unwrap() >= r.objective - GRID_SLACK);
                    }
                }
            }
        }
    }
}

#[test]
fn the_problem_is_not_convex_a_b_zero_is_a_local_optimum() {
    // Why solve() uses several starts: a = b = 0, c₁ = 2, k_c = 0 is a local
    // optimum (J = −6 per joint) that no small feasible move improves.
    let p = FeasibilityProblem::thesis_3_6_1();
    let mut p0 = p.clone();
    p0.e0 = None; // e(0) = ±0.21 would exclude [0, 0]
    let base = p.solve().unwrap().point;
    let v0 = [0.0, 0.0, 2.0, 0.0];
    let q0 = with_joint0(&base, v0);
    assert!(grid_feasible(&p0, &q0));
    let j0 = p0.objective(&q0).unwrap();
    let h = 1e-3;
    let steps = [-1.0, 0.0, 1.0];
    for da in steps {
        for db in steps {
            for dc in steps {
                for dk in steps {
                    let v = [h * da, h * db, 2.0 + h * dc, h * dk];
                    let q = with_joint0(&base, v);
                    if grid_feasible(&p0, &q) {
                        assert!(p0.objective(&q).unwrap() >= j0 - GRID_SLACK, "at {v:?}");
                    }
                }
            }
        }
    }
    // ... and worse than the optimum found
    let r = p0.solve().unwrap();
    assert!(r.objective < j0 - 0.5);
}

fn assert_agree(
    what: &str,
    x: &shri_blf::feasibility::FeasibilityResult,
    y: &shri_blf::feasibility::FeasibilityResult,
) {
    for (u, v) in all_vars(&x.point).iter().zip(all_vars(&y.point)) {
        assert!(
            (u - v).abs() < AGREE,
            "{what}: {} {:?} vs {} {:?}",
            x.solver,
            x.point,
            y.solver,
            y.point
        );
    }
    assert!(
        (x.objective - y.objective).abs() < AGREE,
        "{what}: J {} vs {}",
        x.objective,
        y.objective
    );
}

fn agreement_cases() -> Vec<(&'static str, FeasibilityProblem)> {
    let mut cases = vec![("§3.6.1", FeasibilityProblem::thesis_3_6_1())];
    // non-zero q̇(0) − ẋ_d(0): asymmetric Z, no closed form
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.qd0 = vec![0.3, -0.2];
    p.e0 = None;
    cases.push(("q̇(0) ≠ 0", p));
    // a positive strict margin
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.strict_margin = 0.01;
    cases.push(("strict margin", p));
    cases
}

#[test]
fn slsqp_and_cobyla_agree() {
    // Global solves. (For §3.6.1 the start grid holds the optimum itself, so
    // this alone would be a weak cross-check: see the local solves below.)
    for (what, p) in agreement_cases() {
        let s = p.solve_with(Solver::Slsqp).unwrap();
        let c = p.solve_with(Solver::Cobyla).unwrap();
        assert_agree(what, &s, &c);
    }
}

#[test]
fn slsqp_and_cobyla_agree_from_distant_starts() {
    // Local solves, no grid: each solver walks from a feasible interior start
    // and from an infeasible one (phase I first) to the global optimum.
    let starts = [
        DesignPoint::uniform(2, -0.5, 0.5, 0.5, 0.5),
        DesignPoint::uniform(2, -1.0, 1.2, 0.1, 1.5),
    ];
    for (what, p) in agreement_cases() {
        let global = p.solve().unwrap();
        for start in &starts {
            let s = p.solve_local(Solver::Slsqp, start).unwrap();
            let c = p.solve_local(Solver::Cobyla, start).unwrap();
            assert!(s.min_margin() >= -MARGIN_TOLERANCE && c.min_margin() >= -MARGIN_TOLERANCE);
            assert_agree(what, &s, &c);
            assert_agree(what, &s, &global);
        }
    }
}

#[test]
fn local_solve_validates_its_start() {
    let p = FeasibilityProblem::thesis_3_6_1();
    let mut start = DesignPoint::uniform(2, -0.5, 0.5, 0.5, 0.5);
    start.b[1] = f64::NAN;
    let e = p.solve_local(Solver::Slsqp, &start).unwrap_err();
    assert_eq!(e.field(), Some("point.b[1]"));
    start.b = vec![0.5];
    let e = p.solve_local(Solver::Cobyla, &start).unwrap_err();
    assert_eq!(e.field(), Some("point.b"));
}

#[test]
fn nonzero_initial_velocity_is_locally_optimal() {
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.qd0 = vec![0.3, -0.2];
    p.e0 = None;
    let r = p.solve().unwrap();
    assert_feasible(&p, &r.point);
    let steps = [-1.0, 0.0, 1.0];
    for joint in 0..2 {
        let v0 = [
            r.point.a[joint],
            r.point.b[joint],
            r.point.c1[joint],
            r.point.kc[joint],
        ];
        for h in [1e-3, 1e-2] {
            for da in steps {
                for db in steps {
                    for dc in steps {
                        for dk in steps {
                            let mut q = r.point.clone();
                            q.a[joint] = v0[0] + h * da;
                            q.b[joint] = v0[1] + h * db;
                            q.c1[joint] = v0[2] + h * dc;
                            q.kc[joint] = v0[3] + h * dk;
                            if grid_feasible(&p, &q) {
                                assert!(p.objective(&q).unwrap() >= r.objective - GRID_SLACK);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn strict_margin_is_honoured() {
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.strict_margin = 0.05;
    let r = p.solve().unwrap();
    for c in &r.constraints {
        assert!(c.margin >= -MARGIN_TOLERANCE, "{c}");
        if c.kind.is_strict() {
            assert!(c.value >= 0.05 - MARGIN_TOLERANCE, "{c}");
        }
    }
}

#[test]
fn printed_thesis_optimum_is_infeasible() {
    let p = FeasibilityProblem::thesis_3_6_1();
    let checked = p.check(&DesignPoint::thesis_3_6_1_printed()).unwrap();
    let violated: Vec<_> = checked.iter().filter(|c| !c.is_satisfied()).collect();
    let names: Vec<_> = violated.iter().map(|c| c.name()).collect();
    assert_eq!(names, ["velocity_bound[0]", "velocity_bound[1]"]);
    for c in violated {
        assert_eq!(c.kind, ConstraintKind::VelocityBound);
        assert_eq!(c.kind.equation(), "(3.27)");
        // 3 − (1.0704 + 1 + 1.0820) = 3 − 3.1524
        assert!((c.value + 0.1524).abs() < 1e-12, "{c}");
    }
    // the z-barrier line of (3.27) holds at the printed point
    let z = checked
        .iter()
        .find(|c| c.name() == "z_barrier_upper[0]")
        .unwrap();
    assert!(z.margin > 0.16);
}

#[test]
fn case_3_kc_2_5_is_infeasible() {
    let p = FeasibilityProblem::thesis_3_6_1();
    let checked = p.check(&DesignPoint::thesis_3_6_3()).unwrap();
    let violated: Vec<_> = checked.iter().filter(|c| !c.is_satisfied()).collect();
    assert_eq!(violated.len(), 2);
    for (i, c) in violated.iter().enumerate() {
        assert_eq!(c.name(), format!("velocity_bound[{i}]"));
        assert!((c.value + 2.5).abs() < 1e-12, "{c}"); // 3 − (2 + 1) − 2.5
    }
    // With k_c = 2.5 fixed, no c₁ works: the solver says so, naming (3.27).
    let mut fixed = p.clone();
    fixed.fixed.kc = Some(vec![2.5, 2.5]);
    for solver in [Solver::Slsqp, Solver::Cobyla] {
        match fixed.solve_with(solver) {
            Err(FeasibilityError::Infeasible { violated, best }) => {
                let names: Vec<_> = violated.iter().map(|c| c.name()).collect();
                assert_eq!(
                    names,
                    ["velocity_bound[0]", "velocity_bound[1]"],
                    "{solver}"
                );
                for c in &violated {
                    // best margin: 3 − 1 − 2.5 − c₁ at c₁ = 0
                    assert!((c.margin + 0.5).abs() < 1e-6, "{solver}: {c}");
                }
                assert_eq!(best.kc, [2.5, 2.5]);
                assert!(best.c1.iter().all(|&c| c.abs() < 1e-6));
                let msg = FeasibilityError::Infeasible { violated, best }.to_string();
                assert!(msg.contains("velocity_bound[0]"), "{msg}");
            }
            other => panic!("{solver}: expected Infeasible, got {other:?}"),
        }
    }
}

#[test]
fn infeasible_data_is_reported_not_solved() {
    // k_v below x̄_d1: (3.27) cannot hold for any c₁ ≥ 0, k_c ≥ 0.
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.kv = vec![3.0, 0.8];
    let err = p.solve().unwrap_err();
    let FeasibilityError::Infeasible { violated, .. } = &err else {
        panic!("expected Infeasible, got {err:?}");
    };
    assert!(violated.iter().all(|c| c.joint == 1));
    assert!(
        violated
            .iter()
            .any(|c| c.kind == ConstraintKind::VelocityBound)
    );
    let worst = violated.iter().map(|c| c.margin).fold(0.0, f64::min);
    assert!((worst + 0.2).abs() < 1e-6, "{err}");

    // |q̇(0)| too large for the room k_v − x̄_d1 = 2 left to k_c.
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.qd0 = vec![2.5, 0.0];
    assert!(matches!(
        p.solve(),
        Err(FeasibilityError::Infeasible { .. })
    ));
}

#[test]
fn fixed_interval_gives_the_closed_form() {
    // Ω₀ given as data: only c₁, k_c are optimised; Z = c₁ tanh(max(|a|, |b|)).
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.fixed.a = Some(vec![-0.5, -0.25]);
    p.fixed.b = Some(vec![0.3, 0.25]);
    for solver in [Solver::Slsqp, Solver::Cobyla] {
        let r = p.solve_with(solver).unwrap();
        assert_eq!(r.point.a, [-0.5, -0.25]);
        assert_eq!(r.point.b, [0.3, 0.25]);
        for (i, m) in [0.5, 0.25].into_iter().enumerate() {
            let (c1, kc) = closed_form(3.0, 1.0, m);
            assert!((r.point.c1[i] - c1).abs() < AGREE, "{solver}");
            assert!((r.point.kc[i] - kc).abs() < AGREE, "{solver}");
        }
    }
}

#[test]
fn everything_fixed_is_just_a_check() {
    let mut p = FeasibilityProblem::thesis_3_6_1();
    let printed = DesignPoint::thesis_3_6_1_printed();
    p.fixed = FixedDesign {
        a: Some(printed.a.clone()),
        b: Some(printed.b.clone()),
        c1: Some(printed.c1.clone()),
        kc: Some(printed.kc.clone()),
    };
    let Err(FeasibilityError::Infeasible { violated, best }) = p.solve() else {
        panic!("the printed optimum is infeasible");
    };
    assert_eq!(best, printed);
    assert!(
        violated
            .iter()
            .all(|c| c.kind == ConstraintKind::VelocityBound)
    );
}

#[test]
fn gamma1_below_gamma2_puts_everything_in_kc() {
    // LP vertex (D): with γ₁ < γ₂, c₁ → 0 (boundary of c₁ > 0), k_c = k_v − x̄_d1.
    let mut p = FeasibilityProblem::thesis_3_6_1();
    p.gamma1 = 0.5;
    let r = p.solve().unwrap();
    assert!(
        r.point.c1[0].abs() < 1e-8 && (r.point.kc[0] - 2.0).abs() < 1e-8,
        "{:?}",
        r.point
    );
    assert!(r.constraint("c1_positive[0]").unwrap().margin.abs() < 1e-8);
}

fn field_of(r: Result<impl std::fmt::Debug, FeasibilityError>) -> String {
    let e = r.expect_err("an input error");
    assert!(!e.to_string().is_empty());
    e.field()
        .expect("an input error names its field")
        .to_owned()
}

type Mutation = Box<dyn Fn(&mut FeasibilityProblem)>;

#[test]
fn bad_inputs_name_the_field() {
    let base = FeasibilityProblem::thesis_3_6_1();
    let cases: Vec<(&str, Mutation)> = vec![
        ("kv", Box::new(|p| p.kv.clear())),
        ("kv[1]", Box::new(|p| p.kv[1] = f64::NAN)),
        ("kv[0]", Box::new(|p| p.kv[0] = -3.0)),
        ("kv[0]", Box::new(|p| p.kv[0] = 0.0)),
        ("xd1_bar", Box::new(|p| p.xd1_bar = vec![1.0])),
        ("xd1_bar[0]", Box::new(|p| p.xd1_bar[0] = -1.0)),
        ("kb[1]", Box::new(|p| p.kb[1] = -1.2931)),
        ("kb[0]", Box::new(|p| p.kb[0] = 0.0)),
        ("kb[0]", Box::new(|p| p.kb[0] = f64::INFINITY)),
        ("qd0[0]", Box::new(|p| p.qd0[0] = f64::NEG_INFINITY)),
        ("xd_dot0", Box::new(|p| p.xd_dot0 = vec![0.0; 3])),
        ("gamma1", Box::new(|p| p.gamma1 = 0.0)),
        ("gamma2", Box::new(|p| p.gamma2 = f64::NAN)),
        ("strict_margin", Box::new(|p| p.strict_margin = -0.1)),
        ("e0", Box::new(|p| p.e0 = Some(vec![]))),
        ("e0[0]", Box::new(|p| p.e0 = Some(vec![1.5, 0.0]))),
        ("e0[1]", Box::new(|p| p.e0 = Some(vec![0.0, f64::NAN]))),
        ("fixed.kc", Box::new(|p| p.fixed.kc = Some(vec![2.5]))),
        (
            "fixed.c1[1]",
            Box::new(|p| p.fixed.c1 = Some(vec![1.0, f64::NAN])),
        ),
        (
            "fixed.a[0]",
            Box::new(|p| {
                p.fixed.a = Some(vec![0.5, -0.5]);
                p.fixed.b = Some(vec![0.5, 0.5]);
            }),
        ),
    ];
    for (field, mutate) in cases {
        let mut p = base.clone();
        mutate(&mut p);
        assert_eq!(field_of(p.validate()), field);
        assert_eq!(field_of(p.solve()), field);
        assert_eq!(field_of(p.solve_with(Solver::Cobyla)), field);
        assert_eq!(
            field_of(p.check(&DesignPoint::thesis_3_6_1_printed())),
            field
        );
    }
    // A bad design point
    let mut q = DesignPoint::thesis_3_6_1_printed();
    q.c1.pop();
    assert_eq!(field_of(base.check(&q)), "point.c1");
    let mut q = DesignPoint::thesis_3_6_1_printed();
    q.kc[1] = f64::NAN;
    assert_eq!(field_of(base.check(&q)), "point.kc[1]");
    assert_eq!(field_of(base.objective(&q)), "point.kc[1]");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Whatever the (valid) data, solve() returns either a point satisfying
    /// every constraint or Infeasible naming violated constraints; never a
    /// panic, never a silent wrong point.
    #[test]
    fn solve_is_total(
        kv in 0.05f64..6.0,
        xd1 in 0.0f64..3.0,
        kb in 0.01f64..3.0,
        qd0 in -2.0f64..2.0,
        xdd0 in -1.0f64..1.0,
        g1 in 0.1f64..5.0,
        g2 in 0.1f64..5.0,
        margin in prop_oneof![Just(0.0), 0.0f64..0.2],
        fix_kc in prop_oneof![Just(None), (0.0f64..4.0).prop_map(Some)],
    ) {
        let p = FeasibilityProblem {
            kv: vec![kv],
            xd1_bar: vec![xd1],
            kb: vec![kb],
            qd0: vec![qd0],
            xd_dot0: vec![xdd0],
            e0: None,
            gamma1: g1,
            gamma2: g2,
            strict_margin: margin,
            fixed: FixedDesign { kc: fix_kc.map(|k| vec![k]), ..FixedDesign::default() },
        };
        match p.solve() {
            Ok(r) => {
                prop_assert!(r.min_margin() >= -MARGIN_TOLERANCE, "{:?}", r.constraints);
                prop_assert!(r.objective.is_finite());
            }
            Err(FeasibilityError::Infeasible { violated, .. }) => {
                prop_assert!(!violated.is_empty());
                prop_assert!(violated.iter().all(|c| c.margin < -MARGIN_TOLERANCE));
                // No silent "infeasible" either: a simple witness design
                // (c₁ = δ, Ω₀ = [−δ/2, δ/2], k_c = |s| + c₁ tanh(δ/2) + δ
                // unless fixed) must then fail the check too.
                let s = qd0 - xdd0;
                let kc = fix_kc.unwrap_or(s.abs() + margin * (margin / 2.0).tanh() + margin);
                let witness = DesignPoint::uniform(1, -margin / 2.0, margin / 2.0, margin, kc);
                let ok = p.check(&witness).unwrap().iter().all(|c| c.margin >= 1e-9);
                prop_assert!(!ok, "claimed infeasible although {witness:?} is feasible");
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

#[test]
fn input_errors_are_typed() {
    let base = FeasibilityProblem::thesis_3_6_1();
    let mut p = base.clone();
    p.kb[0] = -1.0;
    assert!(matches!(
        p.validate(),
        Err(FeasibilityError::EmptyInterval { ref field, .. }) if field == "kb[0]"
    ));
    let mut p = base.clone();
    p.fixed.a = Some(vec![0.2, 0.0]);
    p.fixed.b = Some(vec![0.1, 0.5]);
    assert!(matches!(
        p.solve(),
        Err(FeasibilityError::EmptyInterval { ref field, lower, upper }) if field == "fixed.a[0]" && lower == 0.2 && upper == 0.1
    ));
    let mut p = base.clone();
    p.kv[1] = f64::NAN;
    assert!(
        matches!(p.solve(), Err(FeasibilityError::NonFinite { ref field, .. }) if field == "kv[1]")
    );
    let mut p = base.clone();
    p.kv.clear();
    assert!(matches!(p.solve(), Err(FeasibilityError::Empty { ref field }) if field == "kv"));
    let mut p = base.clone();
    p.xd1_bar.push(1.0);
    assert!(matches!(
        p.solve(),
        Err(FeasibilityError::LengthMismatch { ref field, len: 3, expected: 2 }) if field == "xd1_bar"
    ));
    let mut p = base;
    p.kv[0] = -3.0;
    let e = p.solve().expect_err("negative k_v");
    assert!(
        matches!(e, FeasibilityError::OutOfRange { ref field, value, .. } if field == "kv[0]" && value == -3.0)
    );
    assert!(e.to_string().contains("kv[0]"), "{e}");
}
