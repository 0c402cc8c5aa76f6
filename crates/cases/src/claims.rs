//! What `shri repro --all` reports for each case: the thesis's claims, read
//! through ERRATA, as checks on the metrics a run writes.
//!
//! A [`Claim`] names a metric of the case's `metrics.json` and, when the
//! thesis states a property, the threshold it must clear ([`Check`]);
//! claims without a threshold are reported values. [`claims_table`] turns a
//! case's claims and metrics into the markdown table of `REPORT.md` and
//! counts what held.

use std::collections::BTreeMap;

/// How a claim is checked against its metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    /// Holds when the metric is strictly below the value.
    Below(f64),
    /// Holds when the metric is strictly above the value.
    Above(f64),
    /// Holds when the metric is strictly above another metric of the same
    /// run (a threshold the scenario sets, e.g. its margin).
    AboveMetric(&'static str),
    /// A reported value (the thesis states no threshold, or the value is
    /// context for another claim).
    Reported,
    /// A negative control's claim that the run leaves its bound: holds when
    /// the metric, the value that stopped the run included, is strictly
    /// above the value, whether or not the crossing stopped the run (a
    /// barrier controller stops there).
    Crosses(f64),
}

/// One claim of the thesis, checked on one metric.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// What the thesis says (with the ERRATA correction where one applies).
    pub text: &'static str,
    /// The metric of `metrics.json`.
    pub metric: &'static str,
    /// How it is checked.
    pub check: Check,
}

/// What a case is and what it is checked against.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSpec {
    /// The case name (`scenarios/<name>.toml`, or `bridge-<name>` for a run
    /// of `<name>` through the zenoh bridge).
    pub name: &'static str,
    /// One line: the thesis section and what runs.
    pub title: &'static str,
    /// The ERRATA corrections (and our choices) the run depends on.
    pub errata: &'static str,
    /// The claims.
    pub claims: Vec<Claim>,
    /// For a `bridge-` case: the controller rate (Hz) of the lockstep run.
    pub bridge_rate_hz: Option<f64>,
    /// Why a claim is known not to hold, or how to read the results
    /// (empty: nothing to add).
    pub notes: &'static str,
}

impl CaseSpec {
    /// The stem of the case's scenario file: its name, without the
    /// `bridge-` prefix of a run through the zenoh bridge.
    pub fn scenario_stem(&self) -> &'static str {
        self.name.strip_prefix("bridge-").unwrap_or(self.name)
    }
}

/// How a case's claims came out.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Tally {
    /// Checked claims that hold.
    pub held: usize,
    /// Checked claims that do not (their texts).
    pub failed: Vec<String>,
    /// Claims whose metric the run did not write (their metric names).
    pub missing: Vec<String>,
    /// Reported values.
    pub reported: usize,
}

fn claim(text: &'static str, metric: &'static str, check: Check) -> Claim {
    Claim {
        text,
        metric,
        check,
    }
}

fn below(text: &'static str, metric: &'static str, v: f64) -> Claim {
    claim(text, metric, Check::Below(v))
}

fn above(text: &'static str, metric: &'static str, v: f64) -> Claim {
    claim(text, metric, Check::Above(v))
}

fn reported(text: &'static str, metric: &'static str) -> Claim {
    claim(text, metric, Check::Reported)
}

/// A measured value as the report prints it.
pub fn format_value(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        format!("{v:.3e}")
    } else if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.6}")
    }
}

/// The markdown table of a case's claims against its metrics, and the tally.
pub fn claims_table(claims: &[Claim], metrics: &BTreeMap<String, f64>) -> (String, Tally) {
    let mut md = String::from("| claim | metric | measured | holds |\n|---|---|---|---|\n");
    let mut tally = Tally::default();
    // a run that stopped holds no claim: its metrics cover only the rows
    // before the stop, and what it claims was to hold for the whole run
    let stopped = metrics.get("completed") == Some(&0.0);
    for c in claims {
        let v = metrics.get(c.metric).copied();
        let holds = match (v, c.check) {
            (Some(v), Check::Crosses(a)) if v > a => "✓",
            (Some(_), Check::Crosses(_)) => "✗",
            (Some(_), Check::Reported) if stopped => {
                tally.reported += 1;
                "reported"
            }
            (Some(_), _) if stopped => "✗ (the run stopped)",
            (None, _) => {
                tally.missing.push(c.metric.to_string());
                "missing"
            }
            (Some(_), Check::Reported) => {
                tally.reported += 1;
                "reported"
            }
            (Some(v), Check::Below(b)) if v < b => "✓",
            (Some(v), Check::Above(a)) if v > a => "✓",
            (Some(_), Check::AboveMetric(other)) if !metrics.contains_key(other) => {
                tally.missing.push(other.to_string());
                "missing"
            }
            (Some(v), Check::AboveMetric(other)) if metrics.get(other).is_some_and(|a| v > *a) => {
                "✓"
            }
            (Some(_), _) => "✗",
        };
        match holds {
            "✓" => tally.held += 1,
            "✗" | "✗ (the run stopped)" => tally.failed.push(c.text.to_string()),
            _ => {}
        }
        md.push_str(&format!(
            "| {} | `{}` | {} | {holds} |\n",
            c.text.replace('|', "\\|"),
            c.metric,
            v.map(format_value).unwrap_or_else(|| "—".into())
        ));
    }
    (md, tally)
}

/// The reported values of a chapter-6 twin run with the plain law (6.14).
fn plain_law_claims() -> Vec<Claim> {
    vec![
        reported("max |e| over the last 5 s (rad)", "max_abs_e_last_5s"),
        reported("robot's share of the work", "robot_work_share"),
    ]
}

/// The claims of a case run through the zenoh bridge (lockstep).
fn bridge_claims(completes: &'static str) -> Vec<Claim> {
    vec![
        below(
            "the remote lockstep trace equals the local sampled run: max |diff| < 1e-12",
            "max_abs_diff_vs_local",
            1e-12,
        ),
        above(completes, "completed", 0.5),
        below("no watchdog fault on the plant", "plant_faults", 0.5),
        reported(
            "commands the plant dropped as duplicates (the controller re-answers a state the plant re-sent after a retry)",
            "plant_rejected",
        ),
        reported(
            "max |e| of joint 1 over the last 20 % (rad)",
            "max_abs_e_last_20pct_0",
        ),
        reported("wall time of the remote run (s)", "wall_time_s"),
    ]
}

/// The claims of a filtered DC-motor case: (2.45) kept at every
/// substep, no failed assumption in the loop, and — on the time-delay
/// estimate — the estimates' measured changes inside their margins.
fn motor_filter_claims(estimated: bool) -> Vec<Claim> {
    let mut c = vec![
        below(
            "q never leaves (k̲_o, k̄_o) at any integrator substep: max |ξ| < 1",
            "max_abs_xi",
            1.0,
        ),
        below(
            "the filter's assumptions held at every sample: no non-viable state",
            "filter_not_viable",
            0.5,
        ),
        below(
            "every filtered voltage within the motors' reach: no saturated sample",
            "filter_saturated",
            0.5,
        ),
    ];
    if estimated {
        c.push(below(
            "the measured residual changed by less than absolute_margin from one sample to the next (necessary for the margin's assumption, which is pointwise): largest change / margin < 1",
            "filter_residual_change_ratio",
            1.0,
        ));
        c.push(below(
            "the voltage residual's change, as a current error over a period, inside current_margin: largest ratio < 1",
            "filter_current_error_ratio",
            1.0,
        ));
    }
    c.push(reported(
        "share of the samples the filter changed the command",
        "filter_active_fraction",
    ));
    c.push(reported(
        "max |e₁| for t ≥ 2 s (rad)",
        "max_abs_e1_after_2s",
    ));
    c
}

/// A negative control: the same loop unfiltered crosses (2.45).
fn crossing_control(name: &'static str, title: &'static str) -> CaseSpec {
    CaseSpec {
        name,
        title,
        errata: "none",
        claims: vec![claim(
            "without the filter the loop crosses (2.45): max |ξ| > 1, the value that stopped the run included",
            "max_abs_xi",
            Check::Crosses(1.0),
        )],
        bridge_rate_hz: None,
        notes: "",
    }
}

/// Every case of the reproduction, in report order.
pub fn case_specs() -> Vec<CaseSpec> {
    vec![
        CaseSpec {
            name: "ct-pd-two-link",
            title: "baseline: computed-torque PD on the chapter-4 two-link arm (no constraint, exact model)",
            errata: "none (a baseline of the simulation core; the controller is sampled at 1 kHz)",
            claims: vec![
                reported(
                    "max |e| of joint 1 over the last 20 % (rad)",
                    "max_abs_e_last_20pct_0",
                ),
                reported(
                    "max |e| of joint 2 over the last 20 % (rad)",
                    "max_abs_e_last_20pct_1",
                ),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ct-pd-rrp-motors",
            title: "baseline: computed-torque PD on the §2.4 RRP arm driven through DC motors",
            errata: "ERRATA ch. 2 robot: two revolute joints in a vertical plane, a prismatic joint along link 2 (0.2 m rod), I = mL²/12",
            claims: vec![
                reported(
                    "max |e| of joint 1 over the last 20 % (rad)",
                    "max_abs_e_last_20pct_0",
                ),
                reported(
                    "max |e| of joint 3 over the last 20 % (m)",
                    "max_abs_e_last_20pct_2",
                ),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "safety-arm7-1khz",
            title: "sampled-data safety filter (issue 16): computed-torque PD on the 7-DoF arm7 at 1 kHz told to track past its URDF limits, plant 15 % heavier than the model",
            errata: "not from the thesis: its guarantees are continuous-time; shri_blf::sampled keeps the limits between samples (margins from shri_cases::safety::check_assumptions)",
            claims: vec![
                below(
                    "every joint inside its URDF position limits at every integrator substep: max |q − c|/w < 1",
                    "max_joint_limit_ratio",
                    1.0,
                ),
                below(
                    "the filter's assumptions held at every sample: no non-viable state",
                    "filter_not_viable",
                    0.5,
                ),
                reported(
                    "share of the samples the filter changed the command",
                    "filter_active_fraction",
                ),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "safety-arm7-1khz-unfiltered",
            title: "the negative control of safety-arm7-1khz: the same loop without the filter",
            errata: "none",
            claims: vec![above(
                "without the filter the loop leaves the limits: max |q − c|/w > 1",
                "max_joint_limit_ratio",
                1.0,
            )],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch2-case1-1khz",
            title: "§2.4.1 sampled at 1 kHz with the safety filter behind the motors' current lag (issue 16): the thesis's own loop, its disturbances in full, the filter on the time-delay estimates",
            errata: "not from the thesis: its guarantees are continuous-time; shri_blf::MotorFilter commands volts through the motors' L/R lag, its model corrected each sample by the last period's measured residuals (ResidualEstimate, VoltageEstimate): the margins cover their change over a period (residual_change_margin), not §2.4's disturbances, which need [225, 794, 234] rad/s² of absolute margin and [122, 373, 46] of current margin",
            claims: motor_filter_claims(true),
            bridge_rate_hz: None,
            notes: "Plant = model, as in the thesis; with model error the estimate carries the last period's error into the next, and the sweep counts such runs within its assumptions only when the margins cover that too.",
        },
        crossing_control(
            "ch2-case1-1khz-unfiltered",
            "the negative control of ch2-case1-1khz: §2.4.1 sampled at 1 kHz, unfiltered",
        ),
        CaseSpec {
            name: "ch2-case2-1khz",
            title: "§2.4.2 sampled at 1 kHz with the safety filter on the time-delay estimates: the thesis's tight (2.45) tube (a_o = 5–10 mrad), its disturbances in full",
            errata: "not from the thesis: as ch2-case1-1khz; §2.4.2 has no voltage limit",
            claims: motor_filter_claims(true),
            bridge_rate_hz: None,
            notes: "",
        },
        crossing_control(
            "ch2-case2-1khz-unfiltered",
            "the negative control of ch2-case2-1khz: §2.4.2 sampled at 1 kHz, unfiltered",
        ),
        CaseSpec {
            name: "safety-rrp-motors-1khz",
            title: "sampled-data safety filter behind a current lag (issue 16): §2.4.1's tan-BLF loop on the DC-motor RRP arm at 1 kHz, its constraint (2.45), plant 15 % heavier, 3 % of §2.4's disturbances, no estimate",
            errata: "not from the thesis: its guarantees are continuous-time; shri_blf::MotorFilter commands volts through the motors' L/R lag, its margins covering the model error and the disturbances themselves (shri_cases::safety::disturbance_margin and motor_authority_slack)",
            claims: motor_filter_claims(false),
            bridge_rate_hz: None,
            notes: "",
        },
        crossing_control(
            "safety-rrp-motors-1khz-unfiltered",
            "the negative control of safety-rrp-motors-1khz: the same loop without the filter",
        ),
        CaseSpec {
            name: "safety-rrp-motors-case2-1khz",
            title: "sampled-data safety filter behind a current lag (issue 16): §2.4.2's tan-BLF loop, its tight (2.45) tube (a_o = 5–10 mrad), at 1 kHz, plant 15 % heavier, 3 % of §2.4's disturbances, no estimate",
            errata: "not from the thesis: its guarantees are continuous-time; as safety-rrp-motors-1khz",
            claims: motor_filter_claims(false),
            bridge_rate_hz: None,
            notes: "",
        },
        crossing_control(
            "safety-rrp-motors-case2-1khz-unfiltered",
            "the negative control of safety-rrp-motors-case2-1khz: the same loop without the filter",
        ),
        CaseSpec {
            name: "ch2-case1",
            title: "§2.4.1: RRP arm with DC motors, (2.45) constraints, saturated inputs (continuous time)",
            errata: "two positive distances k_hi = k̄_o − x_d, k_lo = x_d − k̲_o (Asm 2.3); removable (2.10) with sinc; τ_d, T_d, τ_M as current references; Ŵ ∈ ℝ^{l×n}, Z₁ ∈ ℝ³ⁿ, Z₂ ∈ ℝ⁵ⁿ; L Ṫ_d in (2.19); Λᵢ = 1; diagonal NN centres in [−3, 3]",
            claims: vec![
                below("q never leaves (k̲_o, k̄_o): max |ξ| < 1", "max_abs_xi", 1.0),
                below(
                    "errors converge to near zero within 2 s: max |e₁| for t ≥ 2 s < 0.05 rad (ERRATA's independent run: 0.030)",
                    "max_abs_e1_after_2s",
                    0.05,
                ),
                reported("NN weights bounded: max ‖Ŵ‖", "max_weight_norm"),
                reported("estimates bounded: max D̂_r", "max_dr_hat"),
                reported(
                    "peak commanded voltage |u| (V; the plant limits it to u_M; ERRATA ≈ 261 V)",
                    "peak_input",
                ),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch2-case2",
            title: "§2.4.2: tight constraints a_o = [0.005, 0.01, 0.008], no saturation, 25 s",
            errata: "as ch2-case1; |e₁| < a_o cannot hold at t = 0 (|e₁(0)| = 0.1, admitted by the decaying term of (2.45)): reported as the time after which it holds",
            claims: vec![
                below(
                    "errors never violate the constraints: max |ξ| < 1 (ERRATA ≈ 0.9968)",
                    "max_abs_xi",
                    1.0,
                ),
                reported(
                    "joint 1: |e₁| < a_o for good after (s; ERRATA ≈ 8.6)",
                    "settle_time_0",
                ),
                reported(
                    "joint 2: |e₁| < a_o for good after (s; ERRATA ≈ 0.5)",
                    "settle_time_1",
                ),
                reported(
                    "joint 3: |e₁| < a_o for good after (s; ERRATA ≈ 4.8)",
                    "settle_time_2",
                ),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch3-case1",
            title: "§3.6.1: two-link arm, |q̇| < k_v = 3 rad/s, c₁, k_c from the corrected feasibility check",
            errata: "component-wise (3.20); f̂ estimates the bound f_M; §3.4 re-solved (Ω₀ the interval of initial errors): c₁ ≈ 1.075, k_c ≈ 0.925 instead of the printed optimum that violates k_v > c₁ + x̄_d1 + k_c; acceleration option (a), the previous sample",
            claims: vec![
                below(
                    "velocity never violates the constraint: max |q̇|/k_v < 1",
                    "max_velocity_ratio",
                    1.0,
                ),
                below(
                    "z stays inside ±k_c: max |z|/k_c < 1",
                    "max_abs_z_ratio",
                    1.0,
                ),
                reported(
                    "tracking error over the last 2 s (rad)",
                    "max_abs_e_last_20pct",
                ),
                reported("NN weights bounded: max ‖ω̂‖", "max_weight_norm"),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch3-case2",
            title: "§3.6.2: asymmetric time-varying velocity bounds (3.34), control (3.33)",
            errata: "k_w switched on sign(z), the constraint on z: k̄_z = a_u e^{−t} + a_o, k̲_z = −(a_l e^{−t} + a_o)",
            claims: vec![below(
                "q̇ stays inside [k̲_v, k̄_v]: max |z|/k_w < 1",
                "max_velocity_ratio",
                1.0,
            )],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch3-case3",
            title: "§3.6.3: secant vs log barrier, k_c = 2.5, c₁ = 2",
            errata: "k_v = 3 is incompatible with k_c = 2.5 for any c₁ > 0; \"sBLF needs less effort\" holds only while |z| < 0.486 k_c (D): the ratio is reported with that condition",
            claims: vec![
                below(
                    "sBLF needs less control than the log-BLF: peak barrier-term ratio sBLF/log < 1 (ERRATA: holds only while |z| < 0.486 k_c)",
                    "barrier_term_peak_ratio",
                    1.0,
                ),
                below(
                    "max |z|/k_c of the sBLF run (the ERRATA condition)",
                    "max_abs_z_ratio",
                    0.486,
                ),
                below(
                    "both runs keep |q̇| < k_v: sBLF max |q̇|/k_v",
                    "max_velocity_ratio",
                    1.0,
                ),
                below("log-BLF max |q̇|/k_v", "cmp_max_velocity_ratio", 1.0),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch4",
            title: "§4.4: neural adaptive impedance (Theorem 4.2, Algorithm 4.1 with B̂ ≥ B_min), human limb (4.4) with relative damping, against a fixed impedance",
            errata: "(4.1) M = J⁻ᵀM̄J⁻¹ (symmetric); (4.4) damping on ẋ − ẋ_d; ½e_sᵀ(2K_s − I)e_s; B̂ projected ≥ B_min = 0.5 in (4.29)–(4.30); κ_e = 0.8 > ‖e₁(0)‖ = 0.566",
            claims: vec![
                below(
                    "‖e₁(t)‖ < κ_e throughout: max ‖e₁‖/κ_e < 1 (the maximum is ‖e₁(0)‖ = 0.566 m)",
                    "max_e1_over_kappa",
                    1.0,
                ),
                reported(
                    "e₁ ultimately bounded: max ‖e₁‖ over the last quarter (m)",
                    "max_e1_norm_last_quarter",
                ),
                reported("NN weights bounded: max ‖Ŵ₁‖", "max_w1_norm"),
                reported(
                    "impedance stays positive: min B̂_r (N s/m; the projection keeps it ≥ B_min = 0.5 by construction, so this is not a check)",
                    "min_damping",
                ),
                reported("max B̂_r (N s/m)", "max_damping"),
                reported(
                    "human force RMS, first quarter (N; K_in ramps it up from 0)",
                    "human_force_rms_first_quarter",
                ),
                reported(
                    "human force RMS, last quarter (N)",
                    "human_force_rms_last_quarter",
                ),
                below(
                    "the human's force falls over the run: last/first quarter RMS < 1",
                    "human_force_rms_last_over_first_quarter",
                    1.0,
                ),
                reported(
                    "fixed impedance B̂_r(0), K̂_r(0): human force RMS, last quarter (N)",
                    "human_force_rms_last_quarter_fixed",
                ),
                below(
                    "adapting the impedance lowers the human's force: adaptive/fixed last-quarter RMS < 1",
                    "human_force_rms_last_quarter_adaptive_over_fixed",
                    1.0,
                ),
                reported(
                    "max |x − x_d| over the last quarter (m)",
                    "max_tracking_error_last_quarter",
                ),
            ],
            bridge_rate_hz: None,
            notes: "The human's force does not fall over the run: (4.4)'s human stiffness K_in ramps up from 0 over the first quarter, so the first quarter's force is small by construction, and a vertical force remains because the inner loop's NN learns slowly and little of the gravity, so the arm sags and the human holds it up: with the printed Γ = 1, σ = 0.02 the σ-modification's time constant 1/(Γσ) is 50 s, and its leakage holds ‖Ŵ₁‖ at 8.3 (settled after about 200 s of a 300 s run) with the NN's error against Mẍ_r + Cẋ_r + G still ≈ 40 N RMS. Run for 300 s, the human force RMS per 30 s falls only from 2.49 to 2.35 N with the printed σ; with σ = 0.002 (not the thesis's) it falls from 2.37 to 1.64 N between the first and last quarter as the NN error falls from 41.5 to 29.1 N (ARCHITECTURE.md, chapter 4). Against the fixed impedance with the same inner loop the adapted impedance does lower the human's force. The barrier κ_e is never approached: the maximum of ‖e₁‖ is at t = 0.",
        },
        CaseSpec {
            name: "ch4-fixed-impedance",
            title: "baseline the thesis lacks: §4.4 with the same inner loop and B_r, K_r fixed at the adaptive law's initial values",
            errata: "as ch4",
            claims: vec![
                below(
                    "‖e₁(t)‖ < κ_e throughout: max ‖e₁‖/κ_e < 1",
                    "max_e1_over_kappa",
                    1.0,
                ),
                reported("B_r (N s/m)", "min_damping"),
                reported("K_r (N/m)", "min_stiffness"),
                reported(
                    "human force RMS, last quarter (N)",
                    "human_force_rms_last_quarter",
                ),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch5",
            title: "§5.5: iDRE plan on the environment (5.33), IK, position control (5.28)",
            errata: "(5.24) A = [[0, I], [−M_e⁻¹G_e, −M_e⁻¹C_e]], B = [0; −M_e⁻¹]; (5.20) integrated backward from Ξ(t_f) = 0, Ψ(t_f) = X_f, λ(t₀) = Ξ(t₀)⁻¹(X₀ − Ψ(t₀)); (5.28) −Jᵀf_e with q̈_y = q̈_d + μė; Alg. 5.1 by inverse kinematics; start at the IK of X₀",
            claims: vec![
                reported("λ(t₀)₁ (ERRATA: −8.80217)", "lambda0_0"),
                reported("λ(t₀)₂ (ERRATA: −139.40772)", "lambda0_1"),
                reported("λ(t₀)₃ (ERRATA: −1.30107)", "lambda0_2"),
                reported("λ(t₀)₄ (ERRATA: −50.85129)", "lambda0_3"),
                reported("cost (5.25) (ERRATA: ≈ 252.0)", "cost"),
                reported("largest |f_e| component (ERRATA: ≈ 3.81 N)", "max_fe"),
                below(
                    "the plan reaches X_f: ‖X(t_f) − X_f‖ < 1e-8",
                    "endpoint_error",
                    1e-8,
                ),
                below(
                    "tracking error → 0: max |e| over the last 1 s < 1e-6 rad",
                    "max_abs_tracking_error_last_1s",
                    1e-6,
                ),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch6",
            title: "§6.6 as printed (f_h = 2 + 4‖e‖ + 3‖ė‖, ι = 100), AAN law (6.19) corrected, against the plain law (6.14)",
            errata: "robot: M₀ of the classic two-link arm (v = 13.33, q01 = 8.98, q02 = 8.75), true plant with ΔM = 0.2 M₀; M₀ ≥ m₀I; Γ = [0; −I]; (6.19) ω̂̇ = γhEᵀPΓ − (γ/ι)‖E‖Ωω̂ with Ωω̂ = h(hᵀω̂)/(hᵀh), plus σ-modification",
            claims: vec![
                below(
                    "the tracking error enters the 0.01 rad bound and stays: exits after entry = 0",
                    "error_bound_exits_after_entry",
                    0.5,
                ),
                reported("entered the bound at (s)", "error_bound_entered_at"),
                reported(
                    "max |e| over the last 5 s (rad; ERRATA's independent run ≈ 1e-3)",
                    "max_abs_e_last_5s",
                ),
                reported(
                    "‖E‖ over the last 5 s inside Theorem 6.1's residual radius ζ‖ε*‖: max ‖E‖ (rad, rad/s)",
                    "max_norm_E_last_5s",
                ),
                reported(
                    "Theorem 6.1's radius ζ‖ε*‖ with ε* measured over the last 5 s",
                    "theory_radius_last_5s",
                ),
                reported(
                    "estimated uncertainty f̂ tracks the true f of (6.8): correlation over the last 5 s (ERRATA ≈ 0.9998)",
                    "uncertainty_correlation_last_5s",
                ),
                reported("robot's share of the work, AAN", "robot_work_share"),
                reported(
                    "robot's share of the work, plain law (6.14)",
                    "robot_work_share_no_aan",
                ),
                reported(
                    "change of the robot's share due to the AAN term (ERRATA: +2e-7, no effect)",
                    "robot_work_share_change",
                ),
            ],
            bridge_rate_hz: None,
            notes: "With the thesis's human torque, a fixed function of the error, there is nothing for the patient to take over: the AAN term changes the robot's share by a negligible amount (the forgetting rate (1/ι)‖E‖ is tiny once tracking is good). The ch6-patient cases show the trade-off.",
        },
        CaseSpec {
            name: "ch6-no-aan",
            title: "baseline the thesis lacks: §6.6 with the plain law (6.14) (+σ), no AAN term",
            errata: "as ch6",
            claims: plain_law_claims(),
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "ch6-patient",
            title: "§6.6's robot and controller with a simulated patient (saturated, lagged PD toward q_d; our model), AAN with ι = 0.1, against the plain law",
            errata: "as ch6; the patient is ours (the thesis's f_h leaves nothing to take over)",
            claims: vec![
                below(
                    "the AAN term lowers the robot's share of the work: share(AAN) − share(plain) < 0",
                    "robot_work_share_change",
                    0.0,
                ),
                above(
                    "at the cost of a larger error: max |e| last 5 s, AAN − plain > 0 (rad)",
                    "max_abs_e_last_5s_change",
                    0.0,
                ),
                reported("robot's share of the work, AAN", "robot_work_share"),
                reported(
                    "robot's share of the work, plain law",
                    "robot_work_share_no_aan",
                ),
                reported(
                    "change of the robot's own work W_r (J; the share falls mostly because the patient works more)",
                    "robot_work_change",
                ),
                reported("change of the patient's work W_h (J)", "human_work_change"),
                reported("max |e| over the last 5 s, AAN (rad)", "max_abs_e_last_5s"),
                reported(
                    "fraction of the run the patient's torque is at its limit",
                    "patient_near_limit_fraction",
                ),
            ],
            bridge_rate_hz: None,
            notes: "The robot's share falls mostly because the patient works more, not because the robot works less: (6.19)'s forgetting pulls f̂ toward 0, back to the nominal computed torque, which over-lifts (M₀ = 1.25·M), and the patient's PD works against that offset.",
        },
        CaseSpec {
            name: "ch6-patient-no-aan",
            title: "the simulated patient with the plain law (6.14): the robot does almost everything",
            errata: "as ch6-patient",
            claims: plain_law_claims(),
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "workspace-limits",
            title: "the §2.4 arm and chapter-2 controller with joint intervals derived from a capsule workspace and a forbidden torso box (certified, shri_blf::workspace), ∩ (2.45) funnel",
            errata: "as ch2-case1; the intervals are ours (issue 7), sound by construction",
            claims: vec![
                below(
                    "the joint constraints are never violated: max |ξ| < 1",
                    "max_abs_xi",
                    1.0,
                ),
                claim(
                    "every tracked body stays inside the workspace by the margin: min signed clearance > `margin` (m)",
                    "min_allowed_clearance",
                    Check::AboveMetric("margin"),
                ),
                claim(
                    "… and out of the torso by the margin: min signed clearance > `margin` (m)",
                    "min_forbidden_clearance",
                    Check::AboveMetric("margin"),
                ),
                reported("the margin of the scenario (m)", "margin"),
                reported(
                    "narrowest derived interval along q_d (rad or m)",
                    "min_interval_width",
                ),
                reported(
                    "largest ratio of the two sides of a derived interval (asymmetry near the torso)",
                    "max_asymmetry",
                ),
                reported("max |e₁| for t ≥ 2 s", "max_abs_e1_after_2s"),
            ],
            bridge_rate_hz: None,
            notes: "",
        },
        CaseSpec {
            name: "bridge-ch2-case1-1khz",
            title: "ch2-case1-1khz through the zenoh bridge: the filtered tan-BLF controller node (on the time-delay estimates) drives the DC-motor plant node on loopback TCP, lockstep at 1 kHz",
            errata: "as ch2-case1-1khz; the remote trace is judged at its rows (1 ms), the local case at every substep. Unfiltered, §2.4.1 crosses at 1 kHz whatever the transport: the bridge case ran at 5 kHz before the filter",
            claims: {
                let mut c = bridge_claims(
                    "the run completes (the controller stops if q leaves its constraint)",
                );
                c.push(below(
                    "the remote trace keeps (2.45): max |ξ| < 1 (from the scenario's bounds and reference)",
                    "max_abs_xi",
                    1.0,
                ));
                c
            },
            bridge_rate_hz: Some(1000.0),
            notes: "",
        },
        CaseSpec {
            name: "bridge-ch6",
            title: "ch6 through the zenoh bridge: lockstep at 1 kHz on loopback TCP",
            errata: "as ch6",
            claims: bridge_claims("the run completes"),
            bridge_rate_hz: Some(1000.0),
            notes: "",
        },
    ]
}

#[cfg(test)]
#[path = "claims_tests.rs"]
mod tests;
