//! The tables of a scenario file (see [`super`] for which runner reads
//! which).

use serde::Deserialize;

/// `[mode]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ModeSpec {
    /// Controller every `period` s (zero-order hold), plant by RK4 `substeps`.
    Sampled {
        /// s.
        period: f64,
        /// RK4 steps per period.
        substeps: usize,
    },
    /// Plant and controller integrated together.
    Continuous {
        /// `"rk4"` or `"dormand-prince"`.
        integrator: String,
        /// RK4 step (s).
        #[serde(default)]
        h: Option<f64>,
        /// Dormand–Prince relative tolerance (default 1e-8).
        #[serde(default)]
        rtol: Option<f64>,
        /// Dormand–Prince absolute tolerance (default 1e-8).
        #[serde(default)]
        atol: Option<f64>,
        /// Trace row spacing (s).
        output_period: f64,
    },
}

/// Elbow branch of a two-link arm's inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// `q₂ ≥ 0`.
    Positive,
    /// `q₂ ≤ 0`.
    Negative,
}

impl From<Elbow> for shri_dynamics::ik::Elbow {
    fn from(e: Elbow) -> Self {
        match e {
            Elbow::Positive => shri_dynamics::ik::Elbow::Positive,
            Elbow::Negative => shri_dynamics::ik::Elbow::Negative,
        }
    }
}

/// `[initial]`: in joint space (`q`, `qd`, `current`), in task space
/// (`x`, `x_dot`, `elbow`: the `impedance` runner), or from the plan's
/// start (`offset`: the `idre-position` runner).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Joint positions (rad, m).
    #[serde(default)]
    pub q: Vec<f64>,
    /// Joint velocities.
    #[serde(default)]
    pub qd: Vec<f64>,
    /// Armature currents (A), with motors; zero if absent.
    #[serde(default)]
    pub current: Option<Vec<f64>>,
    /// Task-space position `x(0)` (m).
    #[serde(default)]
    pub x: Option<[f64; 2]>,
    /// Task-space velocity `ẋ(0)` (m/s).
    #[serde(default)]
    pub x_dot: Option<[f64; 2]>,
    /// Elbow branch of the inverse kinematics of `x(0)`.
    #[serde(default)]
    pub elbow: Option<Elbow>,
    /// Start this far from the planned `q_d(0)` (rad).
    #[serde(default)]
    pub offset: Option<Vec<f64>>,
}

/// One `[[reference]]` channel: `constant + Σ A e^{λt} fn(ωt + φ)`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// Constant offset.
    #[serde(default)]
    pub constant: f64,
    /// Terms `A e^{λt} fn(ωt + φ)`.
    #[serde(default)]
    pub terms: Vec<TermSpec>,
}

/// One term.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// `"sin"` or `"cos"`.
    #[serde(rename = "fn")]
    pub function: String,
    /// `A`.
    pub amplitude: f64,
    /// `ω` (rad/s).
    #[serde(default)]
    pub omega: f64,
    /// `φ` (rad).
    #[serde(default)]
    pub phase: f64,
    /// `λ` (1/s).
    #[serde(default)]
    pub rate: f64,
}

/// `[controller]`: `kind` picks the runner.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// The computed-torque PD baseline ([`shri_plant::ComputedTorquePd`]).
    ComputedTorquePd {
        /// `K_p` per joint (1/s²).
        kp: Vec<f64>,
        /// `K_d` per joint (1/s).
        kd: Vec<f64>,
        /// Current-loop gain (Ω), with motors.
        #[serde(default)]
        current_gain: Option<f64>,
    },
    /// Chapter 2 ([`shri_blf::TanBlfController`]).
    TanBlf(shri_blf::TanBlfConfig),
    /// Chapter 3 ([`shri_blf::SecBlfController`]).
    SecBlf(shri_blf::SecBlfConfig),
    /// Chapter 4 ([`shri_impedance::ImpedanceController`]).
    Impedance(ImpedanceSpec),
    /// Chapter 5: the position controller (5.28) tracking the iDRE plan.
    IdrePosition(PositionSpec),
    /// Chapter 6 ([`shri_aan::AanController`]).
    Aan(AanSpec),
}

impl ControllerSpec {
    /// The `kind` in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::ComputedTorquePd { .. } => "computed-torque-pd",
            ControllerSpec::TanBlf(_) => "tan-blf",
            ControllerSpec::SecBlf(_) => "sec-blf",
            ControllerSpec::Impedance(_) => "impedance",
            ControllerSpec::IdrePosition(_) => "idre-position",
            ControllerSpec::Aan(_) => "aan",
        }
    }
}

/// `kind = "impedance"`: [`shri_impedance::ImpedanceConfig`] and the
/// reference model's initial state.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSpec {
    /// The inner loop (4.20)/(4.10), (4.12).
    pub inner: shri_impedance::InnerLoopConfig,
    /// The impedance: Algorithm 4.1 or fixed.
    pub impedance: shri_impedance::ImpedanceLaw,
    /// `x_b(0)` of the reference model (4.2) (m).
    pub xb0: [f64; 2],
    /// `ẋ_b(0)` (m/s).
    pub xb_dot0: [f64; 2],
}

/// `kind = "idre-position"`: the gains of (5.26), (5.28).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionSpec {
    /// `μ` of (5.26) (1/s).
    pub mu: f64,
    /// `κ_p` of (5.28).
    pub kappa_p: f64,
    /// `κ_i` of (5.28).
    pub kappa_i: f64,
}

/// `law` of `kind = "aan"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LawKind {
    /// (6.19) as corrected, with σ-modification.
    AssistAsNeeded,
    /// (6.14) with σ-modification.
    Plain,
}

/// `kind = "aan"`: the chapter-6 controller (6.10) with scalar gains.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AanSpec {
    /// `k`: `k_p = k²I`, `k_v = 2kI` (§6.6: 3).
    pub k: f64,
    /// `Q = q_weight · I` of (6.14) (§6.6: 50).
    pub q_weight: f64,
    /// The weight law.
    pub law: LawKind,
    /// `γ` of (6.14), (6.19) (§6.6: 10).
    pub gamma: f64,
    /// `ι` of (6.19) (§6.6: 100); read by the assist-as-needed law only.
    pub iota: f64,
    /// σ-modification leakage (ERRATA ch. 6; not in the thesis).
    pub sigma: f64,
    /// The RBF network on `Z = [e; ė]`.
    pub network: shri_nn::NetworkConfig,
}

/// `[constraints]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSpec {
    /// What the laws' offsets are measured from.
    #[serde(default)]
    pub centre: Option<shri_blf::Centre>,
    /// One law per joint ((2.45) or constant; (3.34) on `z` for chapter 3).
    #[serde(default)]
    pub laws: Option<Vec<shri_blf::BoundLaw>>,
    /// The velocity limit `k_v` per joint (§3.6.1: 3 rad/s), for the report.
    #[serde(default)]
    pub velocity_limit: Option<Vec<f64>>,
    /// Joint intervals derived from workspace geometry, intersected with
    /// the laws (chapter 2).
    #[serde(default)]
    pub workspace: Option<WorkspaceSpec>,
}

/// A region of `[constraints.workspace]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")]
pub enum RegionSpec {
    /// A ball.
    Ball {
        /// Name.
        name: String,
        /// Centre (m).
        centre: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// An axis-aligned box.
    Cuboid {
        /// Name.
        name: String,
        /// Centre (m).
        centre: [f64; 3],
        /// Half extents (m).
        half_extents: [f64; 3],
    },
    /// A capsule.
    Capsule {
        /// Name.
        name: String,
        /// One end of the axis (m).
        a: [f64; 3],
        /// The other end (m).
        b: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// The convex hull of points.
    ConvexHull {
        /// Name.
        name: String,
        /// Points (m).
        points: Vec<[f64; 3]>,
    },
}

/// A tracked body of `[constraints.workspace]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackedSpec {
    /// Name.
    pub name: String,
    /// Frame (URDF link).
    pub frame: String,
    /// A point in the frame (m).
    pub a: [f64; 3],
    /// The other end point for a capsule.
    #[serde(default)]
    pub b: Option<[f64; 3]>,
    /// Radius (m).
    pub radius: f64,
}

/// `[constraints.workspace]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// Tracked bodies.
    pub tracked: Vec<TrackedSpec>,
    /// The union of allowed regions.
    pub allowed: Vec<RegionSpec>,
    /// Forbidden regions.
    #[serde(default)]
    pub forbidden: Vec<RegionSpec>,
    /// Clearance kept from every boundary (m).
    pub margin: f64,
    /// Largest room on either side of `q_d` (rad or m).
    pub max_room: f64,
    /// Grid spacing of the tabulated intervals (s).
    pub grid: f64,
    /// Sliding-window half width (cells).
    pub window: usize,
}

/// `[disturbance]`: per joint, expressions of `t`, `q[i]`, `qd[i]`,
/// `norm(q)`, `norm(qd)` ([`crate::expr`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// `d_r(t, q, q̇)` of (2.1) (N m or N), subtracted from the joint torques.
    #[serde(default)]
    pub joint: Option<Vec<String>>,
    /// `f` of (2.1), the environmental force on the joints, subtracted like `d_r`.
    #[serde(default)]
    pub force: Option<Vec<String>>,
    /// `d_a(t)` of (2.2) (V), subtracted from the armature voltages (motors only).
    #[serde(default)]
    pub voltage: Option<Vec<String>>,
}

/// One `[[motors]]` entry.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// L (H).
    pub inductance: f64,
    /// R (Ω).
    pub resistance: f64,
    /// K_e (V s/rad).
    pub back_emf: f64,
    /// K_N (N m/A).
    pub torque_constant: f64,
    /// Smooth voltage limit (V), `T_max tanh(u/T_max)`; none if absent.
    #[serde(default)]
    pub voltage_limit: Option<f64>,
}

/// `[human]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "kebab-case")]
pub enum HumanSpec {
    /// The limb (4.4) holding the end effector, intending the reference
    /// (the `impedance` runner).
    Limb {
        /// `(c₀, c₁)` of `C_h = c₀ − c₁ sin ẋ` (N·s/m; §4.4: 21, 20).
        damping: [f64; 2],
        /// `(g₀, g₁)` of `G_h = g₀ − g₁ sin ẋ` (N/m; §4.4: 201, 200).
        stiffness: [f64; 2],
        /// `m` of `K_in = 1 − e^{−m²t²}` (1/s; §4.4: 0.3).
        ramp: f64,
        /// Damp `ẋ − ẋ_d` (ERRATA default) instead of the printed `ẋ`.
        relative_damping: bool,
    },
    /// §6.6: `f_h,i = bias + k_e‖e‖ + k_ed‖ė‖` on every joint.
    ErrorNorm {
        /// N·m (§6.6: 2).
        bias: f64,
        /// N·m/rad (§6.6: 4).
        k_e: f64,
        /// N·m·s/rad (§6.6: 3).
        k_ed: f64,
    },
    /// The saturated, lagged PD patient ([`shri_plant::patient::Patient`]).
    Patient {
        /// Stiffness per joint (N·m/rad).
        kp: Vec<f64>,
        /// Damping per joint (N·m·s/rad).
        kd: Vec<f64>,
        /// Torque limit per joint as a fraction of the peak `|τᵢ|` the
        /// movement needs (the plant's inverse dynamics along `q_d`).
        limit_fraction: f64,
        /// Reaction time constant `T_r` (s), 0 for none.
        lag: f64,
    },
}

/// `[task]`: task coordinates.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The end-effector frame.
    pub frame: String,
    /// World axes of the two task coordinates (`[0, 2]`: the x–z plane).
    pub axes: [usize; 2],
}

/// `[plan]`: the interaction of §5.5 planned by the inverse differential
/// Riccati equation on the environment (5.24).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanSpec {
    /// Planning grid intervals over `[0, duration]`.
    pub n_steps: usize,
    /// `X₀ = [x, z, ẋ, ż]` (m, m/s) in the task plane.
    pub x0: Vec<f64>,
    /// `X_f`.
    pub xf: Vec<f64>,
    /// `Q` of (5.25), row-major 4×4.
    pub q: Vec<f64>,
    /// `R` of (5.25), row-major 2×2.
    pub r: Vec<f64>,
    /// The inverse-kinematics branch nearest this configuration is followed
    /// (§5.5: 30°, 60°).
    pub ik_near: Vec<f64>,
}

/// `[noise]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Standard deviation per output.
    pub sigma: Vec<f64>,
    /// Seed.
    pub seed: u64,
}

/// `[monte_carlo]`: how the runs of a sweep differ.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Initial joint positions drawn uniformly in `q(0) ± q0_spread` (rad, m),
    /// clamped to the joint limits.
    #[serde(default)]
    pub q0_spread: f64,
}

/// `[case]`: options of the runners (each refuses the others' options).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseOptions {
    /// `sec-blf`: run the same scenario again with this barrier and
    /// compare (§3.6.3).
    #[serde(default)]
    pub compare_barrier: Option<shri_blf::VelocityBarrier>,
    /// `impedance`: freeze the impedance at the adaptive law's `B̂_r(0)`,
    /// `K̂_r(0)` (the baseline the thesis lacks).
    #[serde(default)]
    pub fixed_impedance: Option<bool>,
    /// `impedance`: also run the fixed-impedance twin and report it
    /// (metrics with the suffix `_fixed`).
    #[serde(default)]
    pub compare_fixed: Option<bool>,
    /// `aan`: also run the plain-law twin (default: yes for the
    /// assist-as-needed law).
    #[serde(default)]
    pub compare_without_aan: Option<bool>,
    /// `aan`: the tracking-error tube reported on, the time after which
    /// `maxᵢ |eᵢ|` stays below it (rad).
    #[serde(default)]
    pub error_bound: Option<f64>,
}

impl CaseOptions {
    /// `Err` naming the first option set that is not in `allowed`.
    ///
    /// # Errors
    /// The option's name.
    pub fn only(&self, allowed: &[&str]) -> Result<(), String> {
        let set = [
            ("compare_barrier", self.compare_barrier.is_some()),
            ("fixed_impedance", self.fixed_impedance.is_some()),
            ("compare_fixed", self.compare_fixed.is_some()),
            ("compare_without_aan", self.compare_without_aan.is_some()),
            ("error_bound", self.error_bound.is_some()),
        ];
        match set
            .iter()
            .find(|(name, here)| *here && !allowed.contains(name))
        {
            Some((name, _)) => Err(format!("case.{name} is not an option of this runner")),
            None => Ok(()),
        }
    }
}
