//! `cargo xtask soak [--minutes M] [--rate HZ] [--out DIR] [--only RUN,..]
//! [--reference-samples N]`: the bridge across two processes for a long
//! time at a real rig's rate (opt-in, not in CI's default run).
//!
//! First the **reference**, in the same run: `shri bridge bench
//! --cross-process` (`N` round trips, default 20 000, of raw zenoh
//! ping-pong and of the bridge between two processes, paced at `HZ`; 0
//! skips it). Then three runs (or those `--only` names) of `M` minutes
//! each (default 10) at `HZ` (default 1000), plant `shri plant serve` and
//! controller `shri control` on loopback with the default watchdog policy:
//!
//! 1. **idle**: nothing else running; fails on a fault, or on late periods
//!    above max(0.1 %, 2 × raw zenoh's fraction over one period, streamed
//!    a ping every period as the plant streams its states, the mean of the
//!    reference and of a second one taken right after this run); the bound
//!    from the stop-and-wait ping-pong (a stall of several periods counts
//!    once there) is reported beside it;
//! 2. **two-period**: idle, with the tightest watchdog deadline (two
//!    periods) instead of the default policy's; the controller waits for
//!    re-arms (`--wait-rearm`) and an operator loop re-arms the plant
//!    (`shri plant arm`) whenever it faulted: faults per minute reported;
//!    the run fails unless every fault was re-armed, seen by the
//!    controller, and the run completed;
//! 3. **auto-rearm**: as two-period, but the plant re-arms itself
//!    (`--auto-rearm`, after [`AUTO_REARM_MS`] of periods answered in
//!    time) and no operator acts; fails unless every fault was re-armed by
//!    the plant, seen by the controller, and the run completed;
//! 4. **CPU hog**: busy-looping threads of this process beside the nodes
//!    (one per core, at most 4), started after the first command and
//!    stopped at the end; re-armed and judged as the two-period run;
//! 5. **controller killed**: the controller is killed (SIGKILL) half-way;
//!    the plant applies its safe action (measured on its own clock),
//!    is re-armed, a new controller connects and the run completes.
//!
//! For each: the plant's final counters (faults, late periods as a share
//! of the periods commanded, corrupt frames…), its round trip and tick
//! lateness (the idle run's histograms too), both nodes' threads and
//! wake-ups per period, and for the faults the
//! delay between the plant's log line and the controller's (the other
//! side's detection, the n-th fault of one to the n-th of the other, from
//! the two logs' timestamps). Writes `DIR/SOAK.md` and `DIR/soak.json`
//! (default `out/soak`), and fails if a run did not end as it must.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use crate::workspace::Workspace;
use crate::{Result, shri_release};

/// The runs, in order.
const PHASES: [&str; 5] = [
    "idle",
    "two-period",
    "auto-rearm",
    "cpu-hog",
    "controller-killed",
];

/// The auto-rearm run's periods answered in time before the plant re-arms
/// itself, in ms of periods (50 periods at 1 kHz).
const AUTO_REARM_MS: f64 = 50.0;

/// The plant's log line of a fault (`PlantCore::log_fault`).
const PLANT_FAULT: &str = "plant faulted:";
/// The controller's log line of a fault it saw (`FaultWatch::enter`).
const CONTROLLER_FAULT: &str = "plant fault seen";

/// A child process killed when dropped.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Waits for `p` to exit within `limit`.
fn wait(p: &mut Proc, limit: Duration) -> Result<std::process::ExitStatus> {
    let t0 = Instant::now();
    loop {
        if let Some(s) = p.0.try_wait().map_err(|e| e.to_string())? {
            return Ok(s);
        }
        if t0.elapsed() > limit {
            return Err(format!("a process still runs after {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn free_port() -> Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_err(|e| e.to_string())?
        .port())
}

/// The seconds of the day of a log line's RFC 3339 timestamp
/// (`2026-12-24T16:06:55.082124Z  WARN …`).
fn log_time(line: &str) -> Option<f64> {
    let t = line.split_whitespace().next()?.split('T').nth(1)?;
    let t = t.trim_end_matches('Z');
    let mut it = t.split(':');
    let (h, m, s) = (it.next()?, it.next()?, it.next()?);
    Some(h.parse::<f64>().ok()? * 3600.0 + m.parse::<f64>().ok()? * 60.0 + s.parse::<f64>().ok()?)
}

struct Rig {
    shri: PathBuf,
    scenario: PathBuf,
    rate: f64,
    port: u16,
    rig: String,
    logs: PathBuf,
}

impl Rig {
    fn node(&self, args: &[&str], log: &str) -> Result<Proc> {
        let err = std::fs::File::create(self.logs.join(log)).map_err(|e| e.to_string())?;
        let out = std::fs::File::create(self.logs.join(format!("{log}.out")))
            .map_err(|e| e.to_string())?;
        Command::new(&self.shri)
            .args(args)
            .stdout(out)
            .stderr(err)
            .env(
                "SHRI_LOG",
                "warn,zenoh::net::routing::hat=error,shri_bridge_zenoh=info",
            )
            .spawn()
            .map(Proc)
            .map_err(|e| format!("{}: {e}", self.shri.display()))
    }

    fn ep(&self) -> String {
        format!("tcp/127.0.0.1:{}", self.port)
    }

    /// The plant node; `deadline` (s) instead of the default policy's;
    /// `auto_rearm` periods answered in time to re-arm by itself.
    fn plant(
        &self,
        seconds: f64,
        deadline: Option<f64>,
        auto_rearm: Option<u32>,
        log: &str,
    ) -> Result<Proc> {
        let (rate, dur, ep) = (self.rate.to_string(), seconds.to_string(), self.ep());
        let sc = self.scenario.to_string_lossy().to_string();
        let mut a = vec![
            "plant".to_string(),
            "serve".into(),
            sc,
            "--mode".into(),
            "real-time".into(),
            "--rate".into(),
            rate,
            "--duration".into(),
            dur,
            "--listen".into(),
            ep,
            "--rig".into(),
            self.rig.clone(),
        ];
        if let Some(d) = deadline {
            a.extend(["--deadline".into(), d.to_string()]);
        }
        if let Some(m) = auto_rearm {
            a.extend(["--auto-rearm".into(), m.to_string()]);
        }
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        self.node(&a, log)
    }

    fn control(&self, wait_rearm: bool, log: &str) -> Result<Proc> {
        let (rate, ep) = (self.rate.to_string(), self.ep());
        let sc = self.scenario.to_string_lossy().to_string();
        let mut a = vec![
            "control",
            &sc,
            "--mode",
            "real-time",
            "--rate",
            &rate,
            "--connect",
            &ep,
            "--rig",
            &self.rig,
        ];
        if wait_rearm {
            a.push("--wait-rearm");
        }
        self.node(&a, log)
    }

    /// `shri plant arm`: whether the plant said it was re-armed.
    fn arm(&self) -> Result<bool> {
        let out = Command::new(&self.shri)
            .args(["plant", "arm", "--connect", &self.ep(), "--rig", &self.rig])
            .output()
            .map_err(|e| e.to_string())?;
        Ok(out.status.success() && String::from_utf8_lossy(&out.stderr).contains("re-armed"))
    }

    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.logs.join(name)).unwrap_or_default()
    }

    /// Waits until the controller's log says it commanded.
    fn wait_first_command(&self, log: &str, limit: Duration) -> Result<()> {
        let t0 = Instant::now();
        while !self.log(log).contains("first command") {
            if t0.elapsed() > limit {
                return Err(format!("no first command in {log} after {limit:?}"));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Ok(())
    }

    /// The plant's final status (its stdout).
    fn status(&self, log: &str) -> Result<serde_json::Value> {
        let text = self.log(&format!("{log}.out"));
        serde_json::from_str(text.trim()).map_err(|e| format!("{log}: status: {e}: {text}"))
    }
}

/// Busy-looping threads until dropped.
struct Hog {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl Hog {
    fn new(n: usize) -> Self {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let threads = (0..n)
            .map(|_| {
                let s = stop.clone();
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !s.load(std::sync::atomic::Ordering::Relaxed) {
                        x = std::hint::black_box(
                            x.wrapping_mul(6364136223846793005).wrapping_add(1),
                        );
                    }
                })
            })
            .collect();
        Self { stop, threads }
    }
}

impl Drop for Hog {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// The times (s of the day) of the lines of `log` containing `needle`.
fn times(log: &str, needle: &str) -> Vec<f64> {
    BufReader::new(log.as_bytes())
        .lines()
        .map_while(std::io::Result::ok)
        .filter(|l| l.contains(needle))
        .filter_map(|l| log_time(&l))
        .collect()
}

/// `cargo xtask soak`.
pub fn soak(ws: &Workspace, args: &[String]) -> Result<()> {
    let mut minutes = 10.0f64;
    let mut rate = 1000.0f64;
    let mut out = ws.root.join("out/soak");
    let mut phases: Vec<String> = PHASES.iter().map(|p| p.to_string()).collect();
    let mut reference_samples = 20_000u64;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = |what: &str| it.next().cloned().ok_or(format!("{what} needs a value"));
        match a.as_str() {
            "--minutes" => {
                minutes = val("--minutes")?
                    .parse()
                    .map_err(|e| format!("--minutes: {e}"))?
            }
            "--rate" => rate = val("--rate")?.parse().map_err(|e| format!("--rate: {e}"))?,
            "--out" => out = PathBuf::from(val("--out")?),
            "--only" => {
                phases = val("--only")?.split(',').map(str::to_string).collect();
                if let Some(p) = phases.iter().find(|p| !PHASES.contains(&p.as_str())) {
                    return Err(format!("soak --only: unknown run '{p}' (runs: {PHASES:?})"));
                }
            }
            "--reference-samples" => {
                reference_samples = val("--reference-samples")?
                    .parse()
                    .map_err(|e| format!("--reference-samples: {e}"))?
            }
            other => return Err(format!("soak: unknown argument {other}")),
        }
    }
    if !(minutes > 0.0 && rate > 0.0) {
        return Err("soak: --minutes and --rate must be positive".into());
    }
    let shri = shri_release(ws)?;
    std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
    let seconds = minutes * 60.0;
    let rig = |name: &str| -> Result<Rig> {
        let port = free_port()?;
        Ok(Rig {
            shri: shri.clone(),
            scenario: ws.root.join("scenarios/ch6.toml"),
            rate,
            port,
            rig: format!("soak{name}{port}"),
            logs: out.clone(),
        })
    };
    let mut rows = Vec::new();
    let mut timing_rows = Vec::new();
    let mut histograms = String::new();
    let mut failures: Vec<String> = Vec::new();
    let mut json = serde_json::Map::new();
    // the reference, in the same run: raw zenoh ping-pong and the bridge's
    // round trip between two processes, paced at the rate
    let reference = if reference_samples > 0 {
        eprintln!("soak reference: {reference_samples} round trips of each kind at {rate} Hz …");
        Some(reference_bench(&shri, rate, reference_samples)?)
    } else {
        None
    };
    if let Some(r) = &reference {
        json.insert("reference".into(), r.clone());
    }
    // measured again right after the idle run: the bound is judged on the
    // mean of the two (this machine's tail drifts from minute to minute)
    let mut reference_after = None;
    let mut idle_late = None;
    for phase in phases.iter().map(String::as_str) {
        let r = rig(phase)?;
        let (plog, clog) = (
            format!("{phase}-plant.log"),
            format!("{phase}-controller.log"),
        );
        eprintln!("soak {phase}: {minutes} min at {rate} Hz …");
        // the two-period run: the tightest deadline, re-armed after each fault
        let auto = phase == "auto-rearm";
        let deadline = (phase == "two-period" || auto).then_some(2.0 / rate);
        let operated = phase == "cpu-hog" || phase == "two-period";
        let auto_rearm = auto.then_some(((AUTO_REARM_MS * 1e-3 * rate).round() as u32).max(1));
        let mut plant = r.plant(seconds + 1.0, deadline, auto_rearm, &plog)?;
        std::thread::sleep(Duration::from_millis(300));
        let mut ctl = r.control(operated || auto, &clog)?;
        r.wait_first_command(&clog, Duration::from_secs(30))?;
        let t_start = Instant::now();
        let mut rearm_calls = 0u32;
        let mut rearm_failed = 0u32;
        let mut killed_at = None;
        match phase {
            "cpu-hog" | "two-period" => {
                let cores = std::thread::available_parallelism()
                    .map_or(2, |n| n.get())
                    .min(4);
                let _hog = (phase == "cpu-hog").then(|| Hog::new(cores));
                // the operator: re-arm whenever the plant faulted
                let mut seen = 0;
                while plant.0.try_wait().map_err(|e| e.to_string())?.is_none() {
                    std::thread::sleep(Duration::from_millis(200));
                    let faults = times(&r.log(&plog), PLANT_FAULT).len();
                    if faults > seen {
                        seen = faults;
                        rearm_calls += 1;
                        if !r.arm()? {
                            rearm_failed += 1;
                        }
                    }
                }
            }
            "controller-killed" => {
                std::thread::sleep(Duration::from_secs_f64(seconds / 2.0));
                let _ = ctl.0.kill();
                let _ = ctl.0.wait();
                killed_at = Some(t_start.elapsed().as_secs_f64());
                std::thread::sleep(Duration::from_secs(1));
                rearm_calls += 1;
                if !r.arm()? {
                    rearm_failed += 1;
                }
                ctl = r.control(false, &format!("{phase}-controller2.log"))?;
            }
            _ => {}
        }
        let ps = wait(&mut plant, Duration::from_secs_f64(seconds + 120.0))?;
        let cs = wait(&mut ctl, Duration::from_secs(30))?;
        let st = r.status(&plog)?;
        let plant_log = r.log(&plog);
        // the other side's detection: the n-th plant fault to the n-th
        // fault the (one, living) controller saw (times of the day, mod 24 h)
        let pf = times(&plant_log, PLANT_FAULT);
        let cf = times(&r.log(&clog), CONTROLLER_FAULT);
        let mut delays: Vec<f64> = if operated || auto {
            pf.iter()
                .zip(&cf)
                // across midnight the difference wraps; a negative one is
                // real: the controller saw the status before the plant's
                // log line (written after its status is published)
                .map(|(p, c)| ((c - p + 43_200.0).rem_euclid(86_400.0) - 43_200.0) * 1e3)
                .collect()
        } else {
            Vec::new()
        };
        delays.sort_by(f64::total_cmp);
        let g = |k: &str| st[k].as_f64().unwrap_or(f64::NAN);
        let periods = g("final_step") - g("first_command_step");
        // late periods are counted while running: their share of those
        let pct = |k: &str| 100.0 * g(k) / g("commands_applied");
        let mut problems: Vec<String> = Vec::new();
        // a fault too close to the end to be re-armed (by the operator's
        // poll, or by the plant after its periods in a row) ends the run
        // faulted: the controller then exits non-zero naming it, as it must
        let window = auto_rearm.map_or(1.0, |m| f64::from(m) / rate + 0.2);
        let last_fault_t = st["fault"]["t"].as_f64();
        let ended_faulted = (operated || auto)
            && g("faults") == g("rearms") + 1.0
            && last_fault_t.is_some_and(|t| g("final_step") / rate - t <= window)
            && r.log(&clog).contains("error: plant faulted");
        let end_note = if ended_faulted {
            format!(
                " (the last fault {:.0} ms before the end: ended faulted, the controller exited naming it)",
                1e3 * (g("final_step") / rate - last_fault_t.unwrap_or(f64::NAN))
            )
        } else {
            String::new()
        };
        let unrearmed = f64::from(u8::from(ended_faulted));
        if !ps.success() {
            problems.push(format!("plant exited {ps}"));
        }
        if !cs.success() && !ended_faulted {
            problems.push(format!("controller exited {cs}"));
        }
        if st["state"] != "Finished" {
            problems.push(format!("plant ended {}", st["state"]));
        }
        if g("rejected_corrupt") != 0.0 {
            problems.push("corrupt frames".into());
        }
        if rearm_failed > u32::from(ended_faulted && operated) {
            problems.push(format!("{rearm_failed} re-arms failed"));
        }
        // the late-period criterion against the transport measured now
        if phase == "idle" && reference_samples > 0 {
            eprintln!("soak reference, again after the idle run …");
            // a failure here loses nothing: the bound is then the first's
            match reference_bench(&shri, rate, reference_samples) {
                Ok(after) => {
                    json.insert("reference_after_idle".into(), after.clone());
                    reference_after = Some(after);
                }
                Err(e) => eprintln!("soak: the second reference failed ({e}): judged on the first"),
            }
        }
        if phase == "idle" {
            idle_late = Some(pct("late_periods"));
        }
        let bounds = Bounds::of(&[reference.as_ref(), reference_after.as_ref()]);
        let late_bound = bounds.streamed;
        if phase == "idle"
            && let Some(b) = late_bound
            && (pct("late_periods").is_nan() || pct("late_periods") > b)
        {
            problems.push(format!(
                "late periods {:.3} % above max(0.1 %, 2 × raw zenoh streamed's mean over one period) = {b:.3} %",
                pct("late_periods"),
            ));
        }
        let ctl_process = controller_process(&r.log(&clog));
        timing_rows.push(timing_row(phase, &st, &ctl_process));
        if phase == "idle" {
            histograms = histogram_table(&st);
        }
        match phase {
            "idle" if g("faults") != 0.0 => problems.push("faults when idle".into()),
            "cpu-hog" | "two-period"
                if g("faults") != g("rearms") + unrearmed || cf.len() != pf.len() =>
            {
                problems.push(format!(
                    "{} faults, {} re-arms, {} seen by the controller",
                    pf.len(),
                    g("rearms"),
                    cf.len()
                ))
            }
            "auto-rearm"
                if g("faults") != g("auto_rearms") + unrearmed
                    || g("auto_rearms") != g("rearms")
                    || cf.len() != pf.len() =>
            {
                problems.push(format!(
                    "{} faults, {} re-armed by the plant, {} seen by the controller",
                    pf.len(),
                    g("auto_rearms"),
                    cf.len()
                ))
            }
            "controller-killed" if g("faults") != 1.0 || g("rearms") != 1.0 => {
                problems.push("not exactly one fault and one re-arm".into())
            }
            _ => {}
        }
        failures.extend(problems.iter().map(|p| format!("{phase}: {p}")));
        rows.push(format!(
            "| {phase} | {:.0} | {} ({:.1} / min) | {} | {} | {:.3} % | {:.3} % | {} | {} | {} | {} |",
            periods,
            g("faults"),
            g("faults") / (periods / rate / 60.0),
            g("rearms"),
            g("rejected_corrupt"),
            pct("late_periods"),
            pct("late_over_one_period"),
            g("tick_overruns"),
            if delays.is_empty() {
                "–".to_string()
            } else {
                format!(
                    "{} faults: median {:.1} ms, max {:.1} ms",
                    delays.len(),
                    delays[delays.len() / 2],
                    delays[delays.len() - 1]
                )
            },
            st["fault"]["since_last_command_ms"]
                .as_f64()
                .map_or("–".into(), |v| format!("{v:.2} ms")),
            if problems.is_empty() {
                format!("ok{end_note}")
            } else {
                format!("**FAILED**: {}", problems.join("; "))
            },
        ));
        json.insert(
            phase.into(),
            serde_json::json!({
                "status": st, "periods_from_first_command": periods,
                "controller_detection_delay_ms": delays, "rearm_calls": rearm_calls,
                "controller_killed_at_s": killed_at,
                "plant_exit_ok": ps.success(), "controller_exit_ok": cs.success(),
                "controller_process": ctl_process,
                "late_bound_pct": late_bound,
                "problems": problems,
            }),
        );
    }
    let md = format!(
        "# Bridge soak\n\n`cargo xtask soak --minutes {minutes} --rate {rate}`: `scenarios/ch6.toml` \
         across two processes on loopback, default watchdog policy; counts from the first command. \
         Logs beside this file.\n\n\
         | run | periods | faults | re-arms | corrupt | late | late > 1 period | tick overruns | \
         controller saw the fault after the plant | plant's reaction (last fault) | result |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n{}\n\n\
         ## Timing (µs) and scheduling, from the first command\n\n\
         Round trip: from the plant encoding a state to its callback receiving the command \
         answering it. Tick lateness: how late the plant's tick started. Quantiles are bucket \
         upper bounds. Wake-ups: voluntary context switches of all the node's threads per period.\n\n\
         | run | round trip p50 / p99 / p99.9 / max | tick lateness p50 / p99 / max | \
         plant threads, wake-ups / period | controller threads, wake-ups / period |\n\
         |---|---|---|---|---|\n{}\n\n{}{}",
        rows.join("\n"),
        timing_rows.join("\n"),
        [
            ("before the runs", &reference),
            ("after the idle run", &reference_after)
        ]
        .iter()
        .filter_map(|(when, r)| r.as_ref().map(|r| reference_text(when, r)))
        .collect::<String>()
            + &Bounds::of(&[reference.as_ref(), reference_after.as_ref()]).text(idle_late),
        histograms,
    );
    std::fs::write(out.join("SOAK.md"), &md).map_err(|e| e.to_string())?;
    std::fs::write(
        out.join("soak.json"),
        serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?,
    )
    .map_err(|e| e.to_string())?;
    println!("{md}");
    if failures.is_empty() {
        Ok(())
    } else {
        Err(format!("soak: {}", failures.join("; ")))
    }
}

/// `shri bridge bench --cross-process --json` paced at `rate`, `samples`
/// round trips of each kind (raw zenoh, the bridge).
fn reference_bench(shri: &PathBuf, rate: f64, samples: u64) -> Result<serde_json::Value> {
    let out = Command::new(shri)
        .args([
            "bridge",
            "bench",
            "--cross-process",
            "--json",
            "--realtime-seconds",
            "0",
        ])
        .args([
            "--rate",
            &rate.to_string(),
            "--samples",
            &samples.to_string(),
        ])
        .output()
        .map_err(|e| e.to_string())?;
    if !out.status.success() {
        return Err(format!(
            "bridge bench: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("bridge bench: {e}"))
}

/// The idle run's late-period bounds from the references: max(0.1 %,
/// 2 × the mean over the references of raw zenoh's fraction over one
/// period), streamed (judged: a ping every period, as the plant streams
/// its states) and stop-and-wait (reported: the next ping waits for the
/// pong, so a stall of several periods counts once), in %.
struct Bounds {
    streamed: Option<f64>,
    stop_and_wait: Option<f64>,
}

impl Bounds {
    fn of(refs: &[Option<&serde_json::Value>]) -> Self {
        let bound = |key: &str| {
            let v: Vec<f64> = refs
                .iter()
                .flatten()
                .filter_map(|r| r["round_trip"][key].as_f64())
                .collect();
            (!v.is_empty()).then(|| (200.0 * v.iter().sum::<f64>() / v.len() as f64).max(0.1))
        };
        Self {
            streamed: bound("raw_streamed_over_one_period"),
            stop_and_wait: bound("raw_over_one_period"),
        }
    }

    fn text(&self, idle_late: Option<f64>) -> String {
        let (Some(s), Some(w)) = (self.streamed, self.stop_and_wait) else {
            return String::new();
        };
        let held = |b: f64| match idle_late {
            Some(l) if l <= b => format!("held ({l:.3} %)"),
            Some(l) => format!("**not held** ({l:.3} %)"),
            None => "no idle run".into(),
        };
        format!(
            "Idle run's late periods: bound max(0.1 %, 2 × the references' mean over one \
             period) against raw zenoh **streamed** (judged) = {s:.3} %: {}; against raw \
             zenoh stop-and-wait (reported, not judged: a stall of several periods counts \
             once there, k times in a loop) = {w:.3} %: {}.\n\n",
            held(s),
            held(w)
        )
    }
}

/// The reference's lines for SOAK.md.
fn reference_text(when: &str, r: &serde_json::Value) -> String {
    let rt = &r["round_trip"];
    let q = |k: &str, f: &str| rt[k][f].as_f64().unwrap_or(f64::NAN);
    let row = |k: &str| {
        format!(
            "| {k} | {:.0} | {:.0} | {:.0} | {:.0} | {:.3} % |",
            q(k, "median_us"),
            q(k, "p99_us"),
            q(k, "p999_us"),
            q(k, "max_us"),
            100.0
                * rt[format!("{k}_over_one_period")]
                    .as_f64()
                    .unwrap_or(f64::NAN)
        )
    };
    format!(
        "## Reference, measured {when}\n\n`shri bridge bench --cross-process`: {} round trips \
         of each kind between two processes, paced at {} Hz (µs); then raw zenoh streamed, a ping \
         every period: {:.3} % of its pings answered after the next period or never.\n\n\
         | kind | median | p99 | p99.9 | max | over one period |\n|---|---|---|---|---|---|\n{}\n{}\n\n\
         bridge / raw median: {:.3}\n\n",
        q("raw", "samples"),
        r["paced_hz"],
        100.0
            * rt["raw_streamed_over_one_period"]
                .as_f64()
                .unwrap_or(f64::NAN),
        row("raw"),
        row("bridge"),
        rt["median_ratio"].as_f64().unwrap_or(f64::NAN)
    )
}

/// The controller's threads and wake-ups per period, from its last line
/// (`…; process: 2 threads, 3.00 wake-ups and 0.01 preemptions per period; …`).
fn controller_process(log: &str) -> serde_json::Value {
    let Some(p) = log.lines().rev().find_map(|l| l.split("process: ").nth(1)) else {
        return serde_json::Value::Null;
    };
    let words: Vec<&str> = p.split_whitespace().collect();
    let num = |i: usize| {
        words
            .get(i)
            .and_then(|w| w.trim_end_matches(',').parse::<f64>().ok())
    };
    serde_json::json!({"threads": num(0), "wakeups_per_period": num(2)})
}

fn timing_row(phase: &str, st: &serde_json::Value, ctl: &serde_json::Value) -> String {
    let t = &st["timing_us"];
    let f = |v: &serde_json::Value| v.as_f64().map_or("–".into(), |x| format!("{x:.0}"));
    let h = |k: &str, qs: &[&str]| {
        qs.iter()
            .map(|q| f(&t[k][*q]))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let pr = &st["process"];
    let wk = |v: &serde_json::Value| v.as_f64().map_or("–".into(), |x| format!("{x:.2}"));
    format!(
        "| {phase} | {} | {} | {}, {} | {}, {} |",
        h(
            "round_trip",
            &["p50_at_most", "p99_at_most", "p999_at_most", "max"]
        ),
        h("tick_lateness", &["p50_at_most", "p99_at_most", "max"]),
        pr["threads_at_end"],
        wk(&pr["wakeups_per_period"]),
        ctl["threads"],
        wk(&ctl["wakeups_per_period"]),
    )
}

/// The idle run's histograms of round trip and tick lateness.
fn histogram_table(st: &serde_json::Value) -> String {
    let t = &st["timing_us"];
    let b = |k: &str| t[k]["buckets"].as_array().cloned().unwrap_or_default();
    let (rt, tl) = (b("round_trip"), b("tick_lateness"));
    let mut s = String::from(
        "## Idle run: histograms\n\n| below (µs) | round trips | ticks |\n|---|---|---|\n",
    );
    for (a, c) in rt.iter().zip(&tl) {
        let edge = a[0].as_u64().map_or("above".into(), |e| e.to_string());
        s += &format!("| {edge} | {} | {} |\n", a[1], c[1]);
    }
    s
}
