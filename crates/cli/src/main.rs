//! `shri`: the command line of the shri framework.
//!
//! ```text
//! shri sim SCENARIO.toml --out DIR [--monte-carlo N --seed S]
//! shri repro --all [--out DIR] [--jobs N] [--scenarios DIR]
//! shri repro --case NAME [--out DIR] [--scenarios DIR]
//! shri dynamics eval  --urdf R.urdf --inputs IN.json --out OUT.json
//! shri dynamics bench --urdf R.urdf [--calls N] [--ee LINK] --json
//! shri dynamics check --urdf R.urdf [--samples N] [--seed S] [--json]
//! shri dynamics sample --urdf R.urdf [--samples N] [--seed S] --out IN.json
//! shri dynamics info  --urdf R.urdf
//! shri plant serve SCENARIO.toml [--listen EP] [--mode lockstep|real-time] [--rate HZ]
//! shri control SCENARIO.toml [--connect EP] [--user U --password P] [--out DIR]
//! shri bridge demo SCENARIO.toml --out DIR [--rate HZ]
//! shri bridge bench [--samples N] [--realtime-seconds S] [--json]
//! ```
//!
//! Exit status: 0 on success, 1 on any error (printed on stderr as
//! `error: …`, naming the file and the element at fault).

mod bench;
mod bridge;
mod check;
mod eval;
mod feasibility;
mod repro;
mod sim;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "shri",
    version,
    about = "Safe human-robot interaction control: dynamics, simulation, thesis case studies"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
    },
    /// The §3.4 design feasibility check on a file's [feasibility] table:
    /// the optimal design and every constraint's margin.
    Feasibility {
        /// The file (TOML with a [feasibility] table).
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
    /// The assist-as-needed trade-off (chapter 6): run a `runner =
    /// "assist-as-needed"` case file once per forgetting time constant ι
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
        /// The plant's endpoint.
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        /// User name for zenoh's user/password authentication.
        #[arg(long)]
        user: Option<String>,
        /// Password (with --user).
        #[arg(long)]
        password: Option<String>,
        /// Write trace.csv and metrics.json here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Drop this fraction of the commands at random (fault injection).
        #[arg(long, default_value_t = 0.0)]
        drop_rate: f64,
        #[command(flatten)]
        bridge: bridge::BridgeArgs,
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
enum PlantCommand {
    /// Serve a case's simulated plant: publish its state, apply commands,
    /// watchdog and safe action; prints the final status as JSON.
    Serve {
        /// The case file (TOML).
        scenario: PathBuf,
        /// Endpoint to listen on.
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        listen: String,
        /// `user:password` lines: the peers allowed to connect.
        #[arg(long)]
        dictionary: Option<PathBuf>,
        /// Users allowed to command (repeatable; needs --dictionary).
        #[arg(long)]
        allow: Vec<String>,
        #[command(flatten)]
        bridge: bridge::BridgeArgs,
    },
}

#[derive(Subcommand)]
enum BridgeCommand {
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
        bridge: bridge::BridgeArgs,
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
    },
}

#[derive(Subcommand)]
enum RiccatiCommand {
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
enum DynamicsCommand {
    /// Evaluate every quantity of the dynamics JSON schema on the samples of an input document.
    Eval {
        /// The robot's URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// Input document (schema version 1: joint_names, samples with q, qd, qdd, tau).
        #[arg(long)]
        inputs: PathBuf,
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
        /// Where to write the document.
        #[arg(long)]
        out: PathBuf,
    },
    /// Summarise a URDF: joints, types, limits, mass, frames.
    Info {
        /// The robot's URDF file.
        #[arg(long)]
        urdf: PathBuf,
    },
}

/// An error with the context a user needs to fix it.
#[derive(Debug)]
pub struct CliError(pub String);

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl<E: std::error::Error> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError(e.to_string())
    }
}

/// Reads a URDF file and builds its model, naming the file in any error.
pub fn load_model(path: &std::path::Path) -> Result<shri_dynamics::Model, CliError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    shri_dynamics::Model::from_urdf_str(&text)
        .map_err(|e| CliError(format!("{}: {e}", path.display())))
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Sim {
            scenario,
            out,
            monte_carlo: None,
            ..
        } => sim::run(&scenario, &out).map(|line| println!("{line}")),
        Command::Sim {
            scenario,
            out,
            monte_carlo: Some(n),
            seed,
        } => sim::run_monte_carlo(&scenario, &out, n, seed),
        Command::Repro {
            case: Some(case),
            out,
            scenarios,
            ..
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&case));
            repro::run_one(&case, scenarios.as_deref(), &out)
        }
        Command::Repro {
            case: None,
            out,
            scenarios,
            jobs,
            ..
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("out/repro"));
            repro::run_all(scenarios.as_deref(), &out, jobs)
        }
        Command::Feasibility {
            file,
            solver,
            check,
            out,
        } => feasibility::run(&file, &solver, &check, out.as_deref()),
        Command::AanSweep { file, iota, out } => {
            let iotas = iota
                .split(',')
                .map(|v| match v.trim() {
                    "inf" | "∞" => Ok(f64::INFINITY),
                    v => v.parse::<f64>().ok().filter(|x| *x > 0.0).ok_or_else(|| {
                        CliError(format!("--iota: '{v}' is not a positive number or inf"))
                    }),
                })
                .collect::<Result<Vec<f64>, CliError>>()?;
            let text = std::fs::read_to_string(&file)
                .map_err(|e| CliError(format!("{}: {e}", file.display())))?;
            let rows = shri::cases::ch6::iota_sweep(&text, &iotas)
                .map_err(|e| CliError(format!("{}: {e}", file.display())))?;
            let table = shri::cases::ch6::sweep_table(&rows);
            print!("{table}");
            if let Some(out) = out {
                std::fs::write(&out, &table)
                    .map_err(|e| CliError(format!("{}: {e}", out.display())))?;
            }
            Ok(())
        }
        Command::Riccati {
            command: RiccatiCommand::Solve { problem, out },
        } => {
            let text = std::fs::read_to_string(&problem)
                .map_err(|e| CliError(format!("{}: {e}", problem.display())))?;
            let solution = shri_riccati::json::solve_json(&text)
                .map_err(|e| CliError(format!("{}: {e}", problem.display())))?;
            std::fs::write(&out, solution).map_err(|e| CliError(format!("{}: {e}", out.display())))
        }
        Command::Plant {
            command:
                PlantCommand::Serve {
                    scenario,
                    listen,
                    dictionary,
                    allow,
                    bridge,
                },
        } => bridge::serve(&scenario, &bridge, &listen, dictionary, allow),
        Command::Control {
            scenario,
            connect,
            user,
            password,
            out,
            drop_rate,
            bridge,
        } => {
            let credentials = match (user, password) {
                (Some(u), Some(p)) => Some((u, p)),
                (None, None) => None,
                _ => return Err(CliError("--user and --password go together".into())),
            };
            bridge::control(
                &scenario,
                &bridge,
                &connect,
                credentials,
                out.as_deref(),
                drop_rate,
            )
        }
        Command::Bridge { command } => match command {
            BridgeCommand::Demo {
                scenario,
                out,
                drop_rate,
                bridge,
            } => bridge::demo(&scenario, &bridge, &out, drop_rate),
            BridgeCommand::Bench {
                samples,
                realtime_seconds,
                rate,
                channels,
                json,
            } => bridge::bench(samples, realtime_seconds, rate, channels, json),
        },
        Command::Dynamics { command } => match command {
            DynamicsCommand::Eval { urdf, inputs, out } => eval::run(&urdf, &inputs, &out),
            DynamicsCommand::Bench {
                urdf,
                calls,
                ee,
                seed,
                json,
            } => bench::run(&urdf, calls, ee.as_deref(), seed, json),
            DynamicsCommand::Check {
                urdf,
                samples,
                seed,
                json,
            } => check::run(&urdf, samples, seed, json),
            DynamicsCommand::Sample {
                urdf,
                samples,
                seed,
                out,
            } => eval::sample(&urdf, samples, seed, &out),
            DynamicsCommand::Info { urdf } => info(&urdf),
        },
    }
}

fn info(path: &std::path::Path) -> Result<(), CliError> {
    let model = load_model(path)?;
    println!(
        "robot {} : {} joints, root link '{}', moving mass {:.4} kg",
        model.name(),
        model.nv(),
        model.root_link(),
        model.moving_mass()
    );
    for (k, j) in model.joints().iter().enumerate() {
        let a = j.axis;
        println!(
            "  q[{k}] {:<28} {:<10} axis [{:+.3} {:+.3} {:+.3}] limits [{}, {}] vel {} effort {}{}",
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
                .map(|m| format!(" (mimics {}, independent here)", m.joint))
                .unwrap_or_default()
        );
    }
    let leaves: Vec<&str> = model
        .leaf_links()
        .iter()
        .map(|f| model.frames()[f.0].name.as_str())
        .collect();
    println!(
        "  {} frames; leaf links: {}",
        model.frames().len(),
        leaves.join(", ")
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
