//! The sampled-data safety filter alone: the guarantee between samples
//! (a dense check of the worst-case trajectory of every period), recursive
//! viability, the margin's necessity under model error, an adversarial
//! nominal controller at 1 kHz, the torque path, and no allocation.

use proptest::prelude::*;
use shri_blf::{JointBounds, PositionBound, SafetyConfig, SafetyFilter, Status, VelocityBound};
use shri_core::testing::allocations;

const T: f64 = 1e-3;

fn config(n: usize, rel: f64, abs: f64, b: f64) -> SafetyConfig {
    SafetyConfig {
        period: T,
        authority: vec![40.0; n],
        relative_margin: rel,
        absolute_margin: vec![abs; n],
        bound_accel_max: vec![b; n],
        torque_limits: vec![],
    }
}

/// One period of a joint whose realised acceleration is `gain·a + d` (held
/// over the period): the position and velocity at `substeps` points
/// (exact, the motion is a parabola), and whether any left
/// `[lo(t), hi(t)]`.
struct Joint {
    q: f64,
    v: f64,
}

impl Joint {
    /// Advances one period; returns the smallest gap to the bounds seen at
    /// any of the substeps (negative: crossed).
    fn advance(
        &mut self,
        acc: f64,
        t0: f64,
        bound: &dyn Fn(f64) -> (f64, f64),
        substeps: usize,
    ) -> f64 {
        let mut worst = f64::INFINITY;
        for k in 1..=substeps {
            let s = T * k as f64 / substeps as f64;
            let q = self.q + self.v * s + 0.5 * acc * s * s;
            let (lo, hi) = bound(t0 + s);
            worst = worst.min(hi - q).min(q - lo);
        }
        self.q += self.v * T + 0.5 * acc * T * T;
        self.v += acc * T;
        worst
    }
}

fn constant(lo: f64, hi: f64) -> JointBounds {
    JointBounds {
        position: Some(PositionBound::constant(lo, hi)),
        velocity: None,
    }
}

#[test]
fn the_nominal_command_passes_unchanged_where_it_is_safe() {
    let mut f = SafetyFilter::new(config(3, 0.25, 0.5, 0.0)).unwrap();
    let b = [constant(-1.0, 1.0); 3];
    let a_nom = [1.5, -2.0, 0.25];
    let mut a = [0.0; 3];
    let st = f
        .filter_acceleration(&[0.0; 3], &[0.0; 3], &b, &a_nom, &mut a)
        .unwrap();
    assert_eq!(st, Status::Nominal);
    assert_eq!(a, a_nom);
}

/// The adversarial nominal controller — full authority toward the nearer
/// bound, every sample — filtered at 1 kHz on three joints whose realised
/// acceleration differs from the command by up to the stated margins
/// (gain 0.8 or 1.25, the ±20 % inertia of the issue, and an offset), with
/// constant and moving (sinusoidal, as (2.45)) bounds: no substep leaves
/// the bounds in 10 s.
#[test]
fn an_adversarial_controller_filtered_at_1khz_never_crosses() {
    let (rel, abs) = (0.25, 0.5);
    // the bounds' centre moves as 0.2 sin(2t): |b̈| ≤ 0.8
    let b_acc = 0.8;
    let mut f = SafetyFilter::new(config(3, rel, abs, b_acc)).unwrap();
    let moving = |t: f64| {
        let c = 0.2 * (2.0 * t).sin();
        (c - 0.5, c + 0.6)
    };
    let fixed = |_t: f64| (-1.0, 0.3);
    let bound_fns: [&dyn Fn(f64) -> (f64, f64); 3] = [&moving, &fixed, &moving];
    let gains = [0.8, 1.25, 1.25];
    let offsets = [0.5, -0.5, 0.3];
    let mut joints = [
        Joint { q: 0.0, v: 0.0 },
        Joint { q: -0.2, v: 2.0 },
        Joint { q: 0.1, v: -1.0 },
    ];
    let mut worst = f64::INFINITY;
    let mut active = 0usize;
    let steps = 10_000;
    for k in 0..steps {
        let t = k as f64 * T;
        let mut bounds = [JointBounds::default(); 3];
        let mut a_nom = [0.0; 3];
        let (mut q, mut v) = ([0.0; 3], [0.0; 3]);
        for i in 0..3 {
            let (lo, hi) = bound_fns[i](t);
            let moving_i = i != 1;
            let c_dot = if moving_i { 0.4 * (2.0 * t).cos() } else { 0.0 };
            bounds[i].position = Some(PositionBound {
                lower: lo,
                upper: hi,
                d_lower: c_dot,
                d_upper: c_dot,
                accel_bound: if moving_i { b_acc } else { 0.0 },
            });
            q[i] = joints[i].q;
            v[i] = joints[i].v;
            a_nom[i] = if hi - q[i] < q[i] - lo { 40.0 } else { -40.0 };
        }
        let mut a = [0.0; 3];
        let st = f
            .filter_acceleration(&q, &v, &bounds, &a_nom, &mut a)
            .unwrap();
        assert!(!matches!(st, Status::NotViable(_)), "t = {t}: {st:?}");
        if st.active() {
            active += 1;
        }
        for i in 0..3 {
            // the worst realisation in the band, toward the nearer bound
            let real = gains[i] * a[i] + offsets[i];
            worst = worst.min(joints[i].advance(real, t, bound_fns[i], 50));
        }
    }
    eprintln!(
        "adversarial at 1 kHz: smallest gap over every substep {worst:.3e}, filter active {:.1} % of samples",
        100.0 * active as f64 / steps as f64
    );
    // the worst realisation meets a bound exactly where the filter is tight:
    // a gap of −1e-12 rad is rounding, not a crossing
    assert!(worst >= -1e-12, "crossed by {worst}");
    assert!(active > steps / 2, "the adversary was not filtered");
}

/// Without the margin (rel = abs = 0) the same adversary crosses when the
/// realised acceleration is 25 % above the command: the margin is needed.
#[test]
fn without_the_margin_model_error_crosses() {
    // the smallest gap over 2 s of the adversary, realised 25 % above the
    // command, under a filter with relative margin `rel`
    let smallest_gap = |rel: f64| {
        let mut f = SafetyFilter::new(config(1, rel, 0.0, 0.0)).unwrap();
        let b = [constant(-0.5, 0.5)];
        let mut j = Joint { q: 0.0, v: 0.0 };
        let mut worst = f64::INFINITY;
        for k in 0..2000 {
            let mut a = [0.0];
            f.filter_acceleration(&[j.q], &[j.v], &b, &[40.0], &mut a)
                .unwrap();
            worst = worst.min(j.advance(1.25 * a[0], k as f64 * T, &|_| (-0.5, 0.5), 50));
        }
        worst
    };
    let without = smallest_gap(0.0);
    assert!(without < 0.0, "expected a crossing, smallest gap {without}");
    // and with the margin that covers the 25 %, none
    let with = smallest_gap(0.25);
    assert!(with >= -1e-12, "{with}");
}

/// A velocity bound (chapter 3) is kept over the period with the margin.
#[test]
fn a_velocity_bound_is_kept_between_samples() {
    let mut f = SafetyFilter::new(config(1, 0.25, 0.5, 0.0)).unwrap();
    let b = [JointBounds {
        position: None,
        velocity: Some(VelocityBound::constant(-1.0, 1.0)),
    }];
    let mut v = 0.0;
    let mut worst = f64::INFINITY;
    for _ in 0..3000 {
        let mut a = [0.0];
        f.filter_acceleration(&[0.0], &[v], &b, &[40.0], &mut a)
            .unwrap();
        // worst realisation: above the command by the whole band
        let real = a[0] + 0.25 * a[0].abs() + 0.5;
        v += real * T;
        worst = worst.min(1.0 - v);
    }
    assert!(worst >= -1e-12, "{worst}");
    assert!(
        worst < 1e-2,
        "the filter should let the velocity approach its bound: {worst}"
    );
}

/// The torque path: `τ = M a + h` of the filtered acceleration, the
/// nominal torque returned bit for bit when it is safe, saturation
/// reported, and not one allocation per step.
#[test]
fn the_torque_path_maps_through_the_mass_matrix_and_allocates_nothing() {
    let mut cfg = config(2, 0.25, 0.5, 0.0);
    // |M a + h| ≤ 2.3·40 + 1 within the authority: limits that honour it
    cfg.torque_limits = vec![(-100.0, 100.0), (-100.0, 100.0)];
    let mut tight = SafetyFilter::new(SafetyConfig {
        torque_limits: vec![(-50.0, 50.0), (-50.0, 50.0)],
        ..cfg.clone()
    })
    .unwrap();
    let mut f = SafetyFilter::new(cfg).unwrap();
    let m = [2.0, 0.3, 0.3, 1.0];
    let h = [1.0, -0.5];
    let b = [constant(-1.0, 1.0); 2];
    let mut tau = [0.0; 2];
    // safe: unchanged
    let st = f
        .filter_torque(&[0.0; 2], &[0.0; 2], &b, &m, &h, &[3.0, -1.0], &mut tau)
        .unwrap();
    assert_eq!((st, tau), (Status::Nominal, [3.0, -1.0]));
    // near the upper bound of joint 0, moving up: clamped
    let (q, qd) = ([0.995, 0.0], [0.54, 0.0]);
    let tau_nom = [40.0, 0.0];
    let st = f
        .filter_torque(&q, &qd, &b, &m, &h, &tau_nom, &mut tau)
        .unwrap();
    assert!(matches!(st, Status::Filtered(_)), "{st:?}");
    let mut a = [0.0; 2];
    // the same through the acceleration path
    let a_nom = {
        // M⁻¹(τ − h) for the 2×2 case
        let (r0, r1) = (tau_nom[0] - h[0], tau_nom[1] - h[1]);
        let det = m[0] * m[3] - m[1] * m[2];
        [(m[3] * r0 - m[1] * r1) / det, (m[0] * r1 - m[2] * r0) / det]
    };
    f.filter_acceleration(&q, &qd, &b, &a_nom, &mut a).unwrap();
    for i in 0..2 {
        let expect = h[i] + m[2 * i] * a[0] + m[2 * i + 1] * a[1];
        assert!((tau[i] - expect).abs() < 1e-9 * expect.abs().max(1.0));
    }
    // torque limits below what the authority needs: saturated, and said
    let mut t2 = [0.0; 2];
    let st = tight
        .filter_torque(&q, &qd, &b, &m, &h, &tau_nom, &mut t2)
        .unwrap();
    assert_eq!(st, Status::Saturated(0));
    assert_eq!(t2[0], -50.0);
    // no allocation in a step
    let n = allocations(|| {
        for _ in 0..100 {
            f.filter_torque(&q, &qd, &b, &m, &h, &tau_nom, &mut tau)
                .unwrap();
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn bad_configurations_and_inputs_are_typed_errors() {
    let e = SafetyFilter::new(config(1, 0.25, 30.0, 0.0)).unwrap_err();
    assert!(e.to_string().contains("braking authority"), "{e}");
    let e = SafetyFilter::new(SafetyConfig {
        period: 0.0,
        ..config(1, 0.0, 0.0, 0.0)
    })
    .unwrap_err();
    assert!(e.to_string().contains("period"), "{e}");
    let mut f = SafetyFilter::new(config(2, 0.0, 0.0, 0.0)).unwrap();
    let b = [constant(-1.0, 1.0); 2];
    let mut a = [0.0; 2];
    let e = f
        .filter_acceleration(&[0.0, f64::NAN], &[0.0; 2], &b, &[0.0; 2], &mut a)
        .unwrap_err();
    assert!(e.to_string().contains("joint 1"), "{e}");
    let e = f
        .filter_acceleration(&[0.0; 2], &[0.0; 2], &b, &[0.0, f64::INFINITY], &mut a)
        .unwrap_err();
    assert!(e.to_string().contains("nominal"), "{e}");
    let e = f
        .filter_acceleration(&[0.0; 3], &[0.0; 2], &b, &[0.0; 2], &mut a)
        .unwrap_err();
    assert!(e.to_string().contains("length of q"), "{e}");
    // a state that cannot stop: reported, and the command is finite
    let st = f
        .filter_acceleration(&[0.99, 0.0], &[50.0, 0.0], &b, &[0.0; 2], &mut a)
        .unwrap();
    assert_eq!(st, Status::NotViable(0));
    assert!(a.iter().all(|x| x.is_finite()));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(16), ..ProptestConfig::default() })]

    /// For random viable states (they can brake to rest inside the bounds)
    /// and any realisation in the error band of any command in the box
    /// (constant over the period): a command is admissible (the box is not
    /// empty), the dense trajectory stays inside over the period, and the
    /// next state is viable again.
    #[test]
    fn viable_states_stay_viable_and_inside(
        lo in -2.0f64..-0.1,
        width in 0.2f64..3.0,
        x in 0.0f64..1.0,
        v in -5.0f64..5.0,
        pick in 0.0f64..1.0,
        band in -1.0f64..1.0,
    ) {
        let (rel, abs) = (0.25, 0.5);
        let f = SafetyFilter::new(config(1, rel, abs, 0.0)).unwrap();
        let hi = lo + width;
        let q = lo + x * width;
        let b = [constant(lo, hi)];
        // viable, independently of the filter: each bound can be kept by
        // braking with the net authority A(1 − rel) − abs
        let a_net = 40.0 * (1.0 - rel) - abs;
        let can_stop = |q: f64, v: f64| {
            hi - q - v.max(0.0).powi(2) / (2.0 * a_net) >= 0.0
                && q - lo - (-v).max(0.0).powi(2) / (2.0 * a_net) >= 0.0
        };
        prop_assume!(can_stop(q, v));
        prop_assert!(f.viable(&[q], &[v], &b).unwrap());
        let (mut a_lo, mut a_hi) = ([0.0], [0.0]);
        f.admissible(&[q], &[v], &b, &mut a_lo, &mut a_hi).unwrap();
        prop_assert!(a_lo[0] <= a_hi[0]);
        let a = a_lo[0] + pick * (a_hi[0] - a_lo[0]);
        let real = a + band * (rel * a.abs() + abs);
        let mut j = Joint { q, v };
        let worst = j.advance(real, 0.0, &|_| (lo, hi), 200);
        prop_assert!(worst >= -1e-12, "crossed by {worst}");
        prop_assert!(can_stop(j.q, j.v), "next state cannot stop: q {} v {}", j.q, j.v);
        prop_assert!(f.viable(&[j.q], &[j.v], &b).unwrap());
    }
}
