//! `shri`: the command line of the shri framework, a thin layer over the
//! library crates (the case studies, scenarios, the reproduction, the
//! dynamics tools and the bridge nodes are all in `shri-cases`).
//!
//! ```text
//! shri sim SCENARIO.toml --out DIR [--monte-carlo N --seed S] [--rate HZ] [--mcap]
//! shri repro --all [--out DIR] [--jobs N] [--scenarios DIR] [--mcap]
//! shri repro --case NAME [--out DIR] [--scenarios DIR] [--mcap]
//! shri feasibility SCENARIO.toml [--solver slsqp|cobyla] [--check A,B,C1,KC] [--out JSON]
//! shri aan-sweep SCENARIO.toml [--iota inf,100,1,0.1] [--out TABLE.md]
//! shri riccati solve --problem PROBLEM.json --out SOLUTION.json
//! shri plant serve SCENARIO.toml [--listen EP] [--mode lockstep|real-time] [--rate HZ] [--auto-rearm M] [--rt-priority N] [--cpu N] [--lock-memory] [--idle-latency-us N]
//!                  [--ros2 [--domain N] [--namespace NS] [--controller NAME] [--router EP | --listen EP]]
//! shri plant arm [--connect EP] [--rig R] [--user U [--password-file F]]
//! shri control SCENARIO.toml [--connect EP] [--user U [--password-file F]] [--wait-rearm] [--out DIR]
//!              [--ros2 [--domain N] [--namespace NS] [--controller NAME] [--router EP | --connect EP]]
//! shri bridge demo SCENARIO.toml --out DIR [--rate HZ]
//! shri bridge bench [--samples N] [--realtime-seconds S] [--rate HZ] [--cross-process] [--json]
//! shri dynamics eval  --urdf R.urdf --inputs IN.json --out OUT.json [--inertia-tolerance X] [--no-aba]
//! shri dynamics bench --urdf R.urdf [--calls N] [--ee LINK] [--json]
//! shri dynamics check --urdf R.urdf [--samples N] [--seed S] [--json]
//! shri dynamics sample --urdf R.urdf [--samples N] [--seed S] [--mimic independent|coupled] --out IN.json
//! shri dynamics info  --urdf R.urdf [--mimic independent|coupled] [--inertia-tolerance X]
//! ```
//!
//! Exit status: 0 on success, 1 on any error (printed on stderr as
//! `error: …`, naming the file and the element at fault), 2 for a command
//! line clap refuses (with its usage). The binary is
//! `fn main() -> ExitCode { shri::main() }`.

mod args;
mod commands;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use commands::{BridgeCommand, Cli, Command, DynamicsCommand, PlantCommand, RiccatiCommand};
use shri_cases::CaseError;

/// The log filter when `SHRI_LOG` is not set: the bridge nodes' events
/// (connect, first command, faults, re-arms, the final counters) and
/// everyone's warnings.
/// (zenoh's note at every peer session that gossip is off, as configured,
/// is left out).
pub const DEFAULT_LOG: &str = "warn,zenoh::net::routing::hat=error,shri_bridge_zenoh=info";

/// Structured logs on stderr (stdout carries the commands' results),
/// filtered by `SHRI_LOG` (`tracing` filter syntax, e.g.
/// `SHRI_LOG=debug` or `SHRI_LOG=shri_bridge_zenoh=warn`), else
/// [`DEFAULT_LOG`].
fn init_logs() {
    use tracing_subscriber::EnvFilter;
    let filter =
        EnvFilter::try_from_env("SHRI_LOG").unwrap_or_else(|_| EnvFilter::new(DEFAULT_LOG));
    use std::io::IsTerminal;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

/// Runs the command line with the process's arguments.
pub fn main() -> ExitCode {
    init_logs();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A flag set by SIGINT or SIGTERM.
fn stop_on_signals() -> Result<shri_bridge_zenoh::StopFlag, String> {
    let stop = shri_bridge_zenoh::StopFlag::default();
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, stop.clone())
            .map_err(|e| format!("cannot handle signal {sig}: {e}"))?;
    }
    Ok(stop)
}

/// `trace.mcap` beside `dir/trace.csv` (and, `below`, every `trace.csv`
/// in the folders below: a reproduction's cases).
fn write_mcap(dir: &std::path::Path, below: bool) -> Result<(), String> {
    let files = shri_cases::mcap::write_beside(dir, below).map_err(|e| e.0)?;
    eprintln!("{} trace.mcap file(s) under {}", files.len(), dir.display());
    Ok(())
}

fn read(path: &std::path::Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn run(cli: Cli) -> Result<(), String> {
    let c = |e: CaseError| e.0;
    match cli.command {
        Command::Sim {
            scenario,
            out,
            monte_carlo: None,
            rate,
            mcap,
            ..
        } => {
            // a run that stopped early exits 1, but its trace is written:
            // its MCAP too
            let r = shri_cases::repro::sim_at(&scenario, &out, rate);
            if mcap {
                write_mcap(&out, false)?;
            }
            println!("{}", r.map_err(c)?);
        }
        Command::Sim {
            scenario,
            out,
            monte_carlo: Some(n),
            seed,
            rate,
            ..
        } => {
            let (sc, model) = shri_cases::load(&scenario).map_err(c)?;
            let sc = match rate {
                Some(hz) => sc.at_rate(hz).map_err(c)?,
                None => sc,
            };
            let bar = indicatif::ProgressBar::new(n as u64);
            let sweep = shri_cases::sweep::scenario_sweep(&sc, &model, n, seed, |done| {
                bar.set_position(done as u64)
            })
            .map_err(c)?;
            bar.finish_and_clear();
            sweep.write(&out).map_err(c)?;
            println!("{} -> {}/runs.csv", sweep.line, out.display());
        }
        Command::Repro {
            case: Some(case),
            out,
            scenarios,
            mcap,
            ..
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&case));
            shri_cases::repro::run_one(&case, scenarios.as_deref(), &out).map_err(c)?;
            if mcap {
                write_mcap(&out, false)?;
            }
        }
        Command::Repro {
            case: None,
            out,
            scenarios,
            jobs,
            mcap,
            ..
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("out/repro"));
            let bar = args::Bar::new();
            let r = shri_cases::repro::run_all(scenarios.as_deref(), &out, jobs, &bar);
            if mcap {
                write_mcap(&out, true)?;
            }
            r.map_err(c)?;
        }
        Command::Feasibility {
            file,
            solver,
            check,
            out,
        } => shri_cases::feasibility::run(&file, &solver, &check, out.as_deref()).map_err(c)?,
        Command::AanSweep { file, iota, out } => {
            let iotas =
                iota.split(',')
                    .map(|v| match v.trim() {
                        "inf" | "∞" => Ok(f64::INFINITY),
                        v => v.parse::<f64>().ok().filter(|x| *x > 0.0).ok_or_else(|| {
                            format!("--iota: '{v}' is not a positive number or inf")
                        }),
                    })
                    .collect::<Result<Vec<f64>, String>>()?;
            let (sc, model) = shri_cases::load(&file).map_err(c)?;
            let rows = shri_cases::ch6::iota_sweep(&sc, &model, &iotas)
                .map_err(|e| format!("{}: {e}", file.display()))?;
            let table = shri_cases::ch6::sweep_table(&rows);
            print!("{table}");
            if let Some(out) = out {
                std::fs::write(&out, &table).map_err(|e| format!("{}: {e}", out.display()))?;
            }
        }
        Command::Riccati {
            command: RiccatiCommand::Solve { problem, out },
        } => {
            let solution = shri_riccati::json::solve_json(&read(&problem)?)
                .map_err(|e| format!("{}: {e}", problem.display()))?;
            std::fs::write(&out, solution).map_err(|e| format!("{}: {e}", out.display()))?;
        }
        Command::Plant {
            command:
                PlantCommand::Serve {
                    scenario,
                    listen,
                    router,
                    ros2,
                    dictionary,
                    allow,
                    auto_rearm,
                    rt,
                    bridge,
                },
        } => {
            let mut opts = bridge.options_with(&ros2, router)?;
            opts.rt = rt.setup();
            opts.auto_rearm = auto_rearm;
            // SIGINT or SIGTERM: the run ends at the next period, with the
            // final status printed (the process is not killed mid-period)
            let stop = stop_on_signals()?;
            let status = shri_cases::bridge::serve(
                &scenario,
                &opts,
                listen.as_deref(),
                dictionary,
                allow,
                Some(stop),
            )
            .map_err(c)?;
            println!("{status}");
        }
        Command::Plant {
            command:
                PlantCommand::Arm {
                    connect,
                    user,
                    password_file,
                    bridge,
                },
        } => {
            let credentials = args::credentials(user, password_file, None)?;
            let line =
                shri_cases::bridge::arm(&bridge.options()?, &connect, credentials).map_err(c)?;
            eprintln!("{line}");
        }
        Command::Control {
            scenario,
            connect,
            router,
            ros2,
            user,
            password_file,
            password,
            wait_rearm,
            out,
            drop_rate,
            rt,
            bridge,
        } => {
            let credentials = args::credentials(user, password_file, password)?;
            let mut opts = bridge.options_with(&ros2, router)?;
            opts.wait_rearm = wait_rearm;
            opts.rt = rt.setup();
            // SIGINT or SIGTERM: the run ends at once, its outputs written
            // (on the ROS 2 wire after the zero effort)
            let stop = stop_on_signals()?;
            let line = shri_cases::bridge::control(
                &scenario,
                &opts,
                connect.as_deref(),
                credentials,
                out.as_deref(),
                drop_rate,
                Some(stop),
            )
            .map_err(c)?;
            eprintln!("{line}");
        }
        Command::Bridge { command } => match command {
            BridgeCommand::Demo {
                scenario,
                out,
                drop_rate,
                bridge,
            } => shri_cases::bridge::demo(&scenario, &bridge.options()?, &out, drop_rate)
                .map_err(c)?,
            BridgeCommand::Bench {
                samples,
                realtime_seconds,
                rate,
                channels,
                json,
                cross_process,
            } => args::bench(
                samples,
                realtime_seconds,
                rate,
                channels,
                json,
                cross_process,
            )?,
            BridgeCommand::Echo {
                connect,
                rig,
                channels,
            } => args::echo(&connect, &rig, channels)?,
        },
        Command::Dynamics { command } => {
            use shri_cases::dynamics::{check, eval, timing};
            match command {
                DynamicsCommand::Eval {
                    urdf,
                    inputs,
                    inertia_tolerance,
                    no_aba,
                    out,
                } => {
                    let options = shri_dynamics::UrdfOptions::default()
                        .with_inertia_tolerance(inertia_tolerance);
                    eval::run(&urdf, &inputs, options, !no_aba, &out).map_err(c)?;
                }
                DynamicsCommand::Bench {
                    urdf,
                    calls,
                    ee,
                    seed,
                    json,
                } => timing::run(&urdf, calls, ee.as_deref(), seed, json).map_err(c)?,
                DynamicsCommand::Check {
                    urdf,
                    samples,
                    seed,
                    json,
                } => check::run(&urdf, samples, seed, json).map_err(c)?,
                DynamicsCommand::Sample {
                    urdf,
                    samples,
                    seed,
                    load,
                    out,
                } => eval::sample(&urdf, samples, seed, load.options(), &out).map_err(c)?,
                DynamicsCommand::Info { urdf, load } => {
                    println!(
                        "{}",
                        shri_cases::dynamics::info(&urdf, load.options()).map_err(c)?
                    );
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::commands::Cli;

    /// The usage block of the crate docs (and of the crate README) names
    /// every subcommand clap knows, and nothing else.
    #[test]
    fn the_usage_text_lists_every_subcommand() {
        let usage: Vec<&str> = include_str!("lib.rs")
            .lines()
            .filter_map(|l| l.strip_prefix("//! shri "))
            .collect();
        let readme = include_str!("../README.md");
        let cli = Cli::command();
        let mut known = Vec::new();
        for sub in cli.get_subcommands() {
            let name = sub.get_name();
            if sub.get_subcommands().next().is_none() {
                known.push(name.to_string());
            } else {
                // hidden ones are internal (bridge echo: bench's child)
                for s in sub.get_subcommands().filter(|s| !s.is_hide_set()) {
                    known.push(format!("{name} {}", s.get_name()));
                }
            }
        }
        for k in &known {
            assert!(
                usage.iter().any(|u| u.starts_with(&format!("{k} "))),
                "`shri {k}` is missing from the usage text of src/lib.rs"
            );
            assert!(
                readme.contains(&format!("shri {k}")),
                "`shri {k}` is missing from crates/cli/README.md"
            );
        }
        for u in &usage {
            assert!(
                known.iter().any(|k| u.starts_with(&format!("{k} "))),
                "the usage text names `shri {u}`, which is not a subcommand"
            );
        }
    }
}

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
