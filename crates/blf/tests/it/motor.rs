//! The safety filter one state deeper ([`shri_blf::MotorFilter`]): two
//! DC-motor-driven joints commanded in volts, their currents lagging with
//! §2.4's `L/R = 3 ms` (three periods at 1 kHz), a plant 20 % heavier than
//! the filter's model, unmeasured disturbance torques and voltages. The
//! loop is integrated with RK4 at 20 substeps per period and every substep
//! is checked.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_blf::{
    InputLimit, JointBounds, Motor, MotorFilter, PositionBound, ResidualEstimate, SafetyConfig,
    SafetyFilter, Status, VelocityBound, VoltageEstimate,
};
use shri_core::testing::allocations;

const T: f64 = 1e-3;
const SUB: usize = 20;
/// The filter's model: `M` (constant, coupled) and the bias forces `h`.
const M: [f64; 4] = [0.5, 0.1, 0.1, 0.3];
const H: [f64; 2] = [2.0, -1.0];
/// The plant: `M` 20 % heavier, `h` off by 0.3 N m, a disturbance torque of
/// up to 1 N m and a voltage disturbance of up to 0.1 V.
const HEAVIER: f64 = 1.2;
/// The slew `J` (rad/s³): 40 rad/s² per period at 1 kHz, so that braking
/// from full authority takes two periods. One period's voltage for it:
/// `R (|h| + Σ|M| A)/K_N + R Σ|M| J T / (K_N (1 − e^{−T/τₑ}))` ≈ 1.4 + 4.5
/// V, plus the back-EMF, inside the 20 V limit.
const SLEW: f64 = 4e4;

/// §2.4's motor (`L/R` = 3 ms, 20 V tanh limit); also the estimates' tests'.
pub(crate) fn motor() -> Motor {
    Motor {
        inductance: 0.0048,
        resistance: 1.6,
        back_emf: 0.19,
        torque_constant: 30.0,
        limit: InputLimit::Tanh { max: 20.0 },
    }
}

/// The margins: `rel = 0.25` covers `M⁻¹_true M̂ = 1/1.2` (an error of
/// `|a|/6`); `abs` covers the torque error `0.3 + 1 = 1.3` N m through the
/// plant's `M⁻¹` (largest row sum 3.57 m⁻² kg⁻¹): 4.6 rad/s², taken as
/// [`ABS`]; the current margin [`CM`] the voltage disturbance's current
/// error over a period, `0.1 (1 − e^{−T/τₑ}) / R = 0.018` A, `K_N` times
/// that through `M⁻¹`: 1.9 rad/s² (the back-EMF's residual share,
/// `back_emf_margin`, is below 0.1 rad/s² here).
const ABS: f64 = 6.0;
/// See [`ABS`].
const CM: f64 = 2.5;

fn config(rel: f64, abs: f64, b: f64) -> SafetyConfig {
    SafetyConfig {
        period: T,
        authority: vec![40.0; 2],
        relative_margin: rel,
        absolute_margin: vec![abs; 2],
        bound_accel_max: vec![b; 2],
        torque_limits: vec![],
    }
}

/// The bounds at `t`: joint 0 around `0.2 sin 2t` (|b̈| ≤ 0.8), joint 1
/// fixed, its velocity within ±1.5 rad/s; with their rates.
fn bounds_at(t: f64) -> [JointBounds; 2] {
    let (c, cd) = (0.2 * (2.0 * t).sin(), 0.4 * (2.0 * t).cos());
    [
        JointBounds {
            position: Some(PositionBound {
                lower: c - 0.3,
                upper: c + 0.4,
                d_lower: cd,
                d_upper: cd,
                accel_bound: 0.8,
            }),
            velocity: None,
        },
        JointBounds {
            position: Some(PositionBound::constant(-0.5, 0.2)),
            velocity: Some(VelocityBound::constant(-1.5, 1.5)),
        },
    ]
}

/// The plant's state `[q0, q1, v0, v1, i0, i1]` and its derivative under
/// the applied voltage `u` (after the tanh limit), the disturbance torques
/// `d` and voltages `d_a`.
fn plant(x: &[f64; 6], u: &[f64; 2], d: [f64; 2], d_a: [f64; 2]) -> [f64; 6] {
    let mo = motor();
    let tau = [
        mo.torque_constant * x[4] - H[0] - 0.3 + d[0],
        mo.torque_constant * x[5] - H[1] + 0.3 + d[1],
    ];
    let (a, b, c) = (HEAVIER * M[0], HEAVIER * M[1], HEAVIER * M[3]);
    let det = a * c - b * b;
    let acc = [
        (c * tau[0] - b * tau[1]) / det,
        (a * tau[1] - b * tau[0]) / det,
    ];
    let di = |k: usize| {
        (mo.limit.apply(u[k]) + d_a[k] - mo.resistance * x[4 + k] - mo.back_emf * x[2 + k])
            / mo.inductance
    };
    [x[2], x[3], acc[0], acc[1], di(0), di(1)]
}

/// The plant under the disturbances of the runs at `t`.
fn deriv(x: &[f64; 6], u: &[f64; 2], t: f64) -> [f64; 6] {
    plant(x, u, [(3.0 * t).sin(), -1.0], [0.1, -0.1 * (5.0 * t).cos()])
}

/// One RK4 step of `f(t, x)` from `t` over `h`.
fn rk4(x: &mut [f64; 6], t: f64, h: f64, f: impl Fn(f64, &[f64; 6]) -> [f64; 6]) {
    let k1 = f(t, x);
    let xa: [f64; 6] = std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]);
    let k2 = f(t + 0.5 * h, &xa);
    let xb: [f64; 6] = std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]);
    let k3 = f(t + 0.5 * h, &xb);
    let xc: [f64; 6] = std::array::from_fn(|i| x[i] + h * k3[i]);
    let k4 = f(t + h, &xc);
    for i in 0..6 {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Runs `steps` periods from rest with the voltage from `command(t, x)`;
/// returns the smallest gap to the bounds (positions and velocities) over
/// every substep.
fn run(steps: usize, command: impl FnMut(f64, &[f64; 6]) -> [f64; 2]) -> f64 {
    run_on(steps, deriv, command)
}

/// [`run`] on the plant `f(x, u, t)`.
fn run_on(
    steps: usize,
    f: impl Fn(&[f64; 6], &[f64; 2], f64) -> [f64; 6],
    mut command: impl FnMut(f64, &[f64; 6]) -> [f64; 2],
) -> f64 {
    let mut x = [0.0, 0.0, 0.0, 0.0, H[0] / 30.0, H[1] / 30.0];
    let mut worst = f64::INFINITY;
    let h = T / SUB as f64;
    for k in 0..steps {
        let t0 = k as f64 * T;
        let u = command(t0, &x);
        for s in 0..SUB {
            let t = t0 + s as f64 * h;
            rk4(&mut x, t, h, |t, x| f(x, &u, t));
            let b = bounds_at(t + h);
            for j in 0..2 {
                let p = b[j].position.unwrap();
                worst = worst.min(p.upper - x[j]).min(x[j] - p.lower);
                if let Some(v) = b[j].velocity {
                    worst = worst.min(v.upper - x[2 + j]).min(x[2 + j] - v.lower);
                }
            }
        }
    }
    worst
}

/// Full voltage toward the nearer bound: the adversary.
fn adversary(t: f64, x: &[f64; 6]) -> [f64; 2] {
    let b = bounds_at(t);
    std::array::from_fn(|j| {
        let p = b[j].position.unwrap();
        if p.upper - x[j] < x[j] - p.lower {
            20.0
        } else {
            -20.0
        }
    })
}

fn filtered_adversary(
    f: &mut MotorFilter,
    stats: &mut [usize; 3],
) -> impl FnMut(f64, &[f64; 6]) -> [f64; 2] {
    move |t, x| {
        let mut u = [0.0; 2];
        let st = f
            .filter_voltage(
                &x[..2],
                &x[2..4],
                &x[4..],
                &bounds_at(t),
                &M,
                &H,
                &adversary(t, x),
                &mut u,
            )
            .unwrap();
        stats[0] += 1;
        if st.active() {
            stats[1] += 1;
        }
        if matches!(st, Status::NotViable(_) | Status::Saturated(_)) {
            stats[2] += 1;
        }
        u
    }
}

#[test]
fn an_adversarial_voltage_filtered_at_1khz_never_crosses_behind_the_current_lag() {
    let mut f = MotorFilter::new(
        config(0.25, ABS, 0.8),
        vec![motor(); 2],
        vec![SLEW; 2],
        vec![CM; 2],
    )
    .unwrap();
    let mut stats = [0usize; 3];
    let worst = run(5000, filtered_adversary(&mut f, &mut stats));
    eprintln!(
        "motor adversary at 1 kHz: smallest gap over every substep {worst:.3e}, filter active {} of {} samples, {} not viable or saturated",
        stats[1], stats[0], stats[2]
    );
    assert!(worst > 0.0, "crossed by {worst}");
    assert_eq!(stats[2], 0, "an assumption failed in the loop");
    assert!(stats[1] > stats[0] / 2, "the adversary was not filtered");
    // and unfiltered it leaves at once
    assert!(run(5000, adversary) < -0.1);
}

/// The lag is needed: the torque filter on the same plant, its torque sent
/// as the steady-state voltage `R τ/K_N + K_e q̇` (as if the current
/// followed the voltage at once), crosses.
#[test]
fn a_filter_that_ignores_the_current_lag_crosses() {
    let mut f = SafetyFilter::new(config(0.25, 12.0, 0.8)).unwrap();
    let mo = motor();
    let worst = run(5000, |t, x| {
        let nominal: [f64; 2] = std::array::from_fn(|j| {
            let v = adversary(t, x)[j];
            mo.torque_constant * (v - mo.back_emf * x[2 + j]) / mo.resistance
        });
        let mut tau = [0.0; 2];
        f.filter_torque(&x[..2], &x[2..4], &bounds_at(t), &M, &H, &nominal, &mut tau)
            .unwrap();
        std::array::from_fn(|j| {
            let (v, _) = mo
                .limit
                .invert(mo.resistance * tau[j] / mo.torque_constant + mo.back_emf * x[2 + j]);
            v
        })
    });
    assert!(worst < 0.0, "expected a crossing, smallest gap {worst}");
}

/// The margin is needed: with `rel = abs = 0` the heavier, disturbed
/// plant crosses under the same adversary.
#[test]
fn without_the_margin_the_motor_plant_crosses() {
    let mut f = MotorFilter::new(
        config(0.0, 0.0, 0.8),
        vec![motor(); 2],
        vec![SLEW; 2],
        vec![0.0; 2],
    )
    .unwrap();
    let mut stats = [0usize; 3];
    let worst = run(5000, filtered_adversary(&mut f, &mut stats));
    assert!(worst < 0.0, "expected a crossing, smallest gap {worst}");
}

#[test]
fn a_safe_nominal_voltage_passes_unchanged_and_nothing_is_allocated() {
    let mut f = MotorFilter::new(
        config(0.25, ABS, 0.8),
        vec![motor(); 2],
        vec![SLEW; 2],
        vec![CM; 2],
    )
    .unwrap();
    let x = [0.0, 0.0, 0.0, 0.0, H[0] / 30.0, H[1] / 30.0];
    // the voltage that holds the present currents: no motion
    let hold = [1.6 * x[4], 1.6 * x[5]];
    let mut u = [0.0; 2];
    let b = bounds_at(0.0);
    let st = f
        .filter_voltage(&x[..2], &x[2..4], &x[4..], &b, &M, &H, &hold, &mut u)
        .unwrap();
    assert_eq!(st, Status::Nominal);
    assert_eq!(u, hold);
    let adv = [20.0, 20.0];
    let n = allocations(|| {
        for _ in 0..100 {
            f.filter_voltage(&x[..2], &x[2..4], &x[4..], &b, &M, &H, &adv, &mut u)
                .unwrap();
        }
    });
    assert_eq!(n, 0);
    assert!(u.iter().all(|v| v.is_finite()));
}

#[test]
fn motor_filter_errors_are_typed() {
    let mut other = motor();
    other.inductance = 0.006;
    let e = MotorFilter::new(
        config(0.25, ABS, 0.8),
        vec![motor(), other],
        vec![SLEW; 2],
        vec![CM; 2],
    )
    .unwrap_err();
    assert!(e.to_string().contains("motors[1].inductance"), "{e}");
    let mut cfg = config(0.25, ABS, 0.8);
    cfg.torque_limits = vec![(-1.0, 1.0); 2];
    let e = MotorFilter::new(cfg, vec![motor(); 2], vec![SLEW; 2], vec![CM; 2]).unwrap_err();
    assert!(e.to_string().contains("torque_limits"), "{e}");
    let mut f = MotorFilter::new(
        config(0.25, ABS, 0.8),
        vec![motor(); 2],
        vec![SLEW; 2],
        vec![CM; 2],
    )
    .unwrap();
    let mut u = [0.0; 2];
    let e = f
        .filter_voltage(
            &[0.0; 2],
            &[0.0; 2],
            &[f64::NAN, 0.0],
            &bounds_at(0.0),
            &M,
            &H,
            &[0.0; 2],
            &mut u,
        )
        .unwrap_err();
    assert!(e.to_string().contains("current"), "{e}");
}

/// The first failure, under `f`, of the property the test below checks.
fn first_failure(f: &mut MotorFilter) -> Option<String> {
    let mut rng = shri_core::rng::SplitMix64::new(1616);
    let (mut tried, mut viable) = (0, 0);
    while viable < 3000 && tried < 100_000 {
        tried += 1;
        let t0 = rng.range(0.0, 10.0);
        let b = bounds_at(t0);
        let mut x = [0.0; 6];
        for j in 0..2 {
            let p = b[j].position.unwrap();
            x[j] = rng.range(p.lower, p.upper);
            x[2 + j] = rng.range(-1.5, 1.5);
        }
        // the present acceleration anywhere in the box: I₀ = (M a₀ + h)/K_N
        let a0 = [rng.range(-40.0, 40.0), rng.range(-40.0, 40.0)];
        x[4] = (M[0] * a0[0] + M[1] * a0[1] + H[0]) / 30.0;
        x[5] = (M[2] * a0[0] + M[3] * a0[1] + H[1]) / 30.0;
        if !f.viable(&x[..2], &x[2..4], &x[4..], &b, &M, &H).unwrap() {
            continue;
        }
        viable += 1;
        // the adversary (full voltage toward the nearer bound) in most
        // draws: it puts the filtered command on the edge of the box,
        // where the margins matter; a random voltage in the others
        let nominal = if rng.uniform() < 0.8 {
            adversary(t0, &x)
        } else {
            [rng.range(-20.0, 20.0), rng.range(-20.0, 20.0)]
        };
        let mut u = [0.0; 2];
        let st = f
            .filter_voltage(&x[..2], &x[2..4], &x[4..], &b, &M, &H, &nominal, &mut u)
            .unwrap();
        if matches!(st, Status::NotViable(_) | Status::Saturated(_)) {
            return Some(format!("t0 {t0}: {st:?}"));
        }
        // one period of the plant, its disturbances frozen at a random draw
        let h = T / SUB as f64;
        let d = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        let d_a = [rng.range(-0.1, 0.1), rng.range(-0.1, 0.1)];
        for s in 0..SUB {
            rk4(&mut x, 0.0, h, |_, x| plant(x, &u, d, d_a));
            let bs = bounds_at(t0 + (s + 1) as f64 * h);
            for j in 0..2 {
                let p = bs[j].position.unwrap();
                if !(x[j] <= p.upper && x[j] >= p.lower) {
                    return Some(format!("t0 {t0}: joint {j} left at substep {s}"));
                }
                if let Some(v) = bs[j].velocity
                    && !(x[2 + j] <= v.upper && x[2 + j] >= v.lower)
                {
                    return Some(format!("t0 {t0}: joint {j} speed"));
                }
            }
        }
        if !f
            .viable(&x[..2], &x[2..4], &x[4..], &bounds_at(t0 + T), &M, &H)
            .unwrap()
        {
            return Some(format!("t0 {t0}: the next state is not viable"));
        }
    }
    (viable < 3000).then(|| format!("only {viable} viable states in {tried} draws"))
}

/// Recursive viability behind the lag: from 3000 seeded viable states
/// (positions inside, speeds inside the velocity bound, the present
/// acceleration anywhere in the authority box), the adversary's voltage
/// (or, in a fifth of the draws, a random one) filtered and applied for
/// one period to the heavier, disturbed plant (a constant disturbance
/// drawn within its bound) never leaves the
/// bounds at any of 20 substeps, and the state it reaches is viable again.
/// With `rel = abs = 0` the same draws fail.
#[test]
fn from_random_viable_states_the_next_state_is_viable_and_no_substep_crosses() {
    let mut f = MotorFilter::new(
        config(0.25, ABS, 0.8),
        vec![motor(); 2],
        vec![SLEW; 2],
        vec![CM; 2],
    )
    .unwrap();
    assert_eq!(first_failure(&mut f), None);
    // and the margins are what makes it hold
    let mut bare = MotorFilter::new(
        config(0.0, 0.0, 0.8),
        vec![motor(); 2],
        vec![SLEW; 2],
        vec![0.0; 2],
    )
    .unwrap();
    let failure = first_failure(&mut bare);
    eprintln!("without margins: {failure:?}");
    assert!(failure.is_some());
}

/// The plant of [`deriv`] under disturbances far beyond the margins: 10
/// to 11 N m and −8 N m on the joints (up to [23.5, 30.1] rad/s² through
/// the plant's `M⁻¹`, against [`ABS_ESTIMATED`]), 1 and −0.6 V at the
/// motors (up to [11.4, 12.7] rad/s² of current error a period, against
/// [`CM`]).
fn deriv_large(x: &[f64; 6], u: &[f64; 2], t: f64) -> [f64; 6] {
    plant(x, u, [10.0 + 0.5 * (3.0 * t).sin(), -8.0], [1.0, -0.6])
}

/// The margin of the filter on the time-delay estimates: it covers the
/// residual's change over a period — the model error carried from one
/// period to the next, `2 abs_m + rel·A` (the adversary swings the command
/// across the whole authority box: `|a/6|` of it each period), with
/// `abs_m` the bias error's 1.1 rad/s² — and the disturbances' change, a
/// few per mille.
const ABS_ESTIMATED: f64 = 16.0;

/// The adversary filtered with or without the estimates, on [`deriv_large`].
fn estimated_adversary(estimate: bool) -> (f64, usize) {
    let mut f = MotorFilter::new(
        config(0.25, ABS_ESTIMATED, 0.8),
        vec![motor(); 2],
        vec![SLEW; 2],
        vec![CM; 2],
    )
    .unwrap();
    let mut res = ResidualEstimate::new(2, T).unwrap();
    let mut volt = VoltageEstimate::new(&[motor(); 2], T).unwrap();
    let (a, b) = ResidualEstimate::exponential_weights(f.decay()).unwrap();
    let mut prev_tau = [0.0; 2];
    let mut failed = 0;
    let worst = run_on(5000, deriv_large, |t, x| {
        let tau: [f64; 2] = std::array::from_fn(|j| 30.0 * x[4 + j]);
        let mean: [f64; 2] = std::array::from_fn(|j| a * prev_tau[j] + b * tau[j]);
        prev_tau = tau;
        let mut h = H;
        if estimate {
            let ready = res.update(&x[2..4], &mean, &M, &H).unwrap();
            res.compensate(&M, &H, &mut h).unwrap();
            let mut acc = [tau[0] - h[0], tau[1] - h[1]];
            if ready {
                res.solve(&mut acc).unwrap();
            }
            volt.update(&x[4..], &x[2..4], ready.then_some(&acc[..]))
                .unwrap();
            f.set_voltage_offset(volt.offset()).unwrap();
        }
        let mut u = [0.0; 2];
        let st = f
            .filter_voltage(
                &x[..2],
                &x[2..4],
                &x[4..],
                &bounds_at(t),
                &M,
                &h,
                &adversary(t, x),
                &mut u,
            )
            .unwrap();
        if matches!(st, Status::NotViable(_) | Status::Saturated(_)) {
            failed += 1;
        }
        volt.sent(&u).unwrap();
        u
    });
    (worst, failed)
}

/// Disturbances far beyond the margins: the filter on the time-delay
/// estimates keeps the bounds at every substep; the same filter without
/// them crosses.
#[test]
fn with_the_time_delay_estimates_disturbances_beyond_the_margins_are_kept() {
    let (worst, failed) = estimated_adversary(true);
    let (plain, _) = estimated_adversary(false);
    eprintln!(
        "large disturbances at 1 kHz: smallest gap with the estimates {worst:.3e} ({failed} samples not viable or saturated), without {plain:.3e}"
    );
    assert!(worst > 0.0, "crossed by {worst}");
    assert_eq!(failed, 0);
    assert!(
        plain < 0.0,
        "expected a crossing without the estimates: {plain}"
    );
}
