//! The clap definitions of the command line (the usage text of `shri
//! --help`, checked against the crate docs by a test).

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use shri_dynamics::{INERTIA_TOLERANCE, MimicMode, UrdfOptions};

/// How to read a URDF.
#[derive(clap::Args, Clone, Copy)]
pub(crate) struct UrdfArgs {
    /// How to model `<mimic>` joints: `independent` (each its own coordinate, Pinocchio's default) or `coupled` (following the joint it mimics, as Pinocchio's `mimic=True`).
    #[arg(long, default_value = "independent")]
    mimic: MimicMode,
    /// Relative tolerance on negative inertia eigenvalues, of the largest principal inertia of a moving link; `inf` accepts every tensor (with a warning) to reproduce another tool's results on a file whose inertias are wrong.
    #[arg(long, default_value_t = INERTIA_TOLERANCE, value_parser = tolerance)]
    inertia_tolerance: f64,
}

/// A tolerance: a number ≥ 0, or `inf`.
fn tolerance(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v >= 0.0 => Ok(v),
        _ => Err(format!("'{s}': expected a number ≥ 0 (or inf)")),
    }
}

impl UrdfArgs {
    /// The loader's options.
    pub(crate) fn options(self) -> UrdfOptions {
        UrdfOptions::default()
            .with_mimic(self.mimic)
            .with_inertia_tolerance(self.inertia_tolerance)
    }
}

#[derive(Parser)]
#[command(
    name = "shri",
    version,
    about = "Safe human-robot interaction control: dynamics, simulation, thesis case studies"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Run a scenario file; writes DIR/trace.csv and DIR/metrics.json.
    Sim {
        /// The scenario (TOML).
        scenario: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Run N seeded variations in parallel instead (writes runs.csv).
        #[arg(long)]
        monte_carlo: Option<usize>,
        /// Seed of the sweep.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Sample the controller at HZ instead of the file's period (a
        /// sampled scenario).
        #[arg(long)]
        rate: Option<f64>,
        /// Also write trace.mcap (ROS 2 topics in MCAP, for Foxglove, ros2 bag, Rerun).
        #[arg(long, conflicts_with = "monte_carlo")]
        mcap: bool,
    },
    /// The thesis's case studies: `--all` runs every one (in parallel) and
    /// writes DIR/REPORT.md with the claims against the measured values;
    /// `--case NAME` runs one (scenarios/NAME.toml; `bridge-NAME` through
    /// the zenoh bridge) and prints its claims.
    Repro {
        /// One case.
        #[arg(long, conflicts_with = "all", required_unless_present = "all")]
        case: Option<String>,
        /// Every case; the report.
        #[arg(long)]
        all: bool,
        /// Output folder (default: out/repro with --all, out/NAME with --case).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Folder of scenario files (default: ./scenarios, then the repository's).
        #[arg(long)]
        scenarios: Option<PathBuf>,
        /// Worker threads for --all (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Also write each case's trace.mcap (ROS 2 topics in MCAP).
        #[arg(long)]
        mcap: bool,
    },
    /// The §3.4 design feasibility check on a scenario's [feasibility]
    /// table: the optimal design and every constraint's margin.
    Feasibility {
        /// The scenario (TOML with a [feasibility] table).
        file: PathBuf,
        /// slsqp (default) or cobyla.
        #[arg(long, default_value = "slsqp")]
        solver: String,
        /// Also check a design A,B,C1,KC (the same for every joint), e.g. the
        /// thesis's printed optimum -1.2931,1.2931,1.0704,1.0820; repeatable.
        #[arg(long, allow_hyphen_values = true)]
        check: Vec<String>,
        /// Write the report as JSON.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The assist-as-needed trade-off (chapter 6): run a `kind = "aan"`
    /// scenario once per forgetting time constant ι
    /// (`inf` = the plain law (6.14)) and print a markdown table of the
    /// robot's share of the work against the tracking error.
    AanSweep {
        /// The case file (TOML).
        file: PathBuf,
        /// Comma-separated ι values, e.g. inf,100,1,0.3,0.1,0.03,0.01.
        #[arg(long, default_value = "inf,100,1,0.3,0.1,0.03,0.01")]
        iota: String,
        /// Also write the table to this file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Riccati tools (chapter 5).
    Riccati {
        #[command(subcommand)]
        command: RiccatiCommand,
    },
    /// The plant node of a case across zenoh (shri-bridge-zenoh).
    Plant {
        #[command(subcommand)]
        command: PlantCommand,
    },
    /// The controller node of a case across zenoh: connects to a plant
    /// node, runs the case's controller sampled at --rate.
    Control {
        /// The case file (TOML).
        scenario: PathBuf,
        /// The plant's endpoint (default tcp/127.0.0.1:7447; with --ros2, a
        /// peer endpoint instead of the router).
        #[arg(long)]
        connect: Option<String>,
        /// With --ros2: the zenoh router to be a client of (rmw_zenohd;
        /// default tcp/127.0.0.1:7447).
        #[arg(long, requires = "ros2", conflicts_with = "connect")]
        router: Option<String>,
        #[command(flatten)]
        ros2: crate::args::Ros2Args,
        /// User name for zenoh's user/password authentication.
        #[arg(long)]
        user: Option<String>,
        /// A file holding the password (with --user; first line; mode 0600
        /// or stricter). Or set SHRI_PASSWORD.
        #[arg(long)]
        password_file: Option<PathBuf>,
        /// The password itself (with --user). Discouraged: every local user
        /// can read it in the process list; use SHRI_PASSWORD or
        /// --password-file.
        #[arg(long)]
        password: Option<String>,
        /// On a plant fault, wait for the plant to be re-armed (no commands,
        /// the controller's state frozen) instead of exiting with the fault.
        #[arg(long)]
        wait_rearm: bool,
        /// Write trace.csv and metrics.json here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Drop this fraction of the commands at random (fault injection).
        #[arg(long, default_value_t = 0.0)]
        drop_rate: f64,
        #[command(flatten)]
        rt: crate::args::RtArgs,
        #[command(flatten)]
        bridge: crate::args::BridgeArgs,
    },
    /// Bridge tools: a one-process demo, benchmarks.
    Bridge {
        #[command(subcommand)]
        command: BridgeCommand,
    },
    /// Rigid-body dynamics of a URDF robot.
    Dynamics {
        #[command(subcommand)]
        command: DynamicsCommand,
    },
}

#[derive(Subcommand)]
pub(crate) enum PlantCommand {
    /// Serve a case's simulated plant: publish its state, apply commands,
    /// watchdog and safe action; prints the final status as JSON.
    Serve {
        /// The case file (TOML).
        scenario: PathBuf,
        /// Endpoint to listen on (default tcp/127.0.0.1:7447; with --ros2, a
        /// peer on it instead of a client of the router).
        #[arg(long)]
        listen: Option<String>,
        /// With --ros2: the zenoh router to be a client of (rmw_zenohd;
        /// default tcp/127.0.0.1:7447).
        #[arg(long, requires = "ros2", conflicts_with = "listen")]
        router: Option<String>,
        #[command(flatten)]
        ros2: crate::args::Ros2Args,
        /// `user:password` lines: the peers allowed to connect.
        #[arg(long)]
        dictionary: Option<PathBuf>,
        /// Users allowed to command (repeatable; needs --dictionary).
        #[arg(long)]
        allow: Vec<String>,
        /// Real time: after a watchdog fault, re-arm by itself once M periods
        /// in a row were answered in time (a controller with --wait-rearm
        /// answers meanwhile, its state frozen); default: only `plant arm`.
        #[arg(long, value_name = "M")]
        auto_rearm: Option<u32>,
        #[command(flatten)]
        rt: crate::args::RtArgs,
        #[command(flatten)]
        bridge: crate::args::BridgeArgs,
    },
    /// Re-arm a faulted plant node (an operator's decision after a fault):
    /// it waits for a first command again. Uses --rig and --prefix.
    Arm {
        /// The plant's endpoint.
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        /// User name for zenoh's user/password authentication.
        #[arg(long)]
        user: Option<String>,
        /// A file holding the password (first line; mode 0600). Or set SHRI_PASSWORD.
        #[arg(long)]
        password_file: Option<PathBuf>,
        #[command(flatten)]
        bridge: crate::args::BridgeArgs,
    },
}

#[derive(Subcommand)]
pub(crate) enum BridgeCommand {
    /// Plant and controller nodes in one process over loopback TCP, then
    /// the local sampled run for comparison; writes DIR/trace.csv and
    /// DIR/metrics.json (with max_abs_diff_vs_local in lockstep).
    Demo {
        /// The case file (TOML).
        scenario: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Drop this fraction of the commands at random (fault injection).
        #[arg(long, default_value_t = 0.0)]
        drop_rate: f64,
        #[command(flatten)]
        bridge: crate::args::BridgeArgs,
    },
    /// State→command round trip beside raw zenoh ping-pong, and a real-time run.
    Bench {
        /// Round trips of each kind.
        #[arg(long, default_value_t = 100_000)]
        samples: usize,
        /// Length of the real-time run (s; 0 to skip).
        #[arg(long, default_value_t = 60.0)]
        realtime_seconds: f64,
        /// Rate of the real-time run (Hz).
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        /// Channels (a state carries 2N outputs and 2N telemetry, a command N).
        #[arg(long, default_value_t = 3)]
        channels: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Also measure the round trip between two processes (this one and
        /// a child `shri bridge echo`), both kinds paced at --rate: the path
        /// users run. The in-process numbers are kept, labelled as such.
        #[arg(long)]
        cross_process: bool,
    },
    /// The answering side of `bridge bench --cross-process` (run by it):
    /// the controller core and the raw echo, until stdin closes.
    #[command(hide = true)]
    Echo {
        /// The measuring side's endpoint.
        #[arg(long)]
        connect: String,
        /// Rig name.
        #[arg(long)]
        rig: String,
        /// Channels.
        #[arg(long, default_value_t = 3)]
        channels: usize,
    },
}

#[derive(Subcommand)]
pub(crate) enum RiccatiCommand {
    /// Fixed end-point LQ by the inverse differential Riccati equation:
    /// {"t0","tf","n_steps","A","B","Q","R","S"?,"x0","xf"} in, the optimal
    /// {"t","x","u","lambda0","cost","endpoint_error"} out.
    Solve {
        /// The problem (JSON).
        #[arg(long)]
        problem: PathBuf,
        /// Where to write the solution (JSON).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
pub(crate) enum DynamicsCommand {
    /// Evaluate every quantity of the dynamics JSON schema on the samples of an input document.
    Eval {
        /// The robot's URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// Input document (schema version 1 or 2: joint_names, samples with q, qd, qdd, tau; version 2's `mimic` says how to load the URDF).
        #[arg(long)]
        inputs: PathBuf,
        /// Relative tolerance on negative inertia eigenvalues, as for `dynamics info`.
        #[arg(long, default_value_t = INERTIA_TOLERANCE, value_parser = tolerance)]
        inertia_tolerance: f64,
        /// Leave `qdd_aba` out of every sample: for a robot whose M(q) is singular (a massless subtree), where forward dynamics is undefined and every other field still is.
        #[arg(long)]
        no_aba: bool,
        /// Where to write the output document.
        #[arg(long)]
        out: PathBuf,
    },
    /// Mean time per call of each algorithm on seeded random inputs, in one process.
    Bench {
        /// The robot's URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// Calls per algorithm (after a warm-up of a tenth as many).
        #[arg(long, default_value_t = 100_000)]
        calls: usize,
        /// End-effector link for the Jacobian (default: the leaf link moved by the most joints).
        #[arg(long)]
        ee: Option<String>,
        /// Seed of the random inputs.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Print one JSON object (otherwise a table).
        #[arg(long)]
        json: bool,
    },
    /// Self-consistency checks on seeded random states (M SPD, RNEA∘ABA, Ṁ − 2C skew, power balance).
    Check {
        /// The robot's URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// Number of random states.
        #[arg(long, default_value_t = 20)]
        samples: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON line.
        #[arg(long)]
        json: bool,
    },
    /// Write a seeded input document (schema version 1) for `dynamics eval`.
    Sample {
        /// The robot's URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// Number of samples.
        #[arg(long, default_value_t = 20)]
        samples: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// How to read the URDF (`--mimic coupled`: a schema version 2 document, one coordinate per degree of freedom).
        #[command(flatten)]
        load: UrdfArgs,
        /// Where to write the document.
        #[arg(long)]
        out: PathBuf,
    },
    /// Summarise a URDF: joints, types, limits, mass, frames; its warnings (what was ignored or accepted within a tolerance) on stderr.
    Info {
        /// The robot's URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// How to read the URDF.
        #[command(flatten)]
        load: UrdfArgs,
    },
}
