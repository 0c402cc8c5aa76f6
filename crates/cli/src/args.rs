//! The options shared by the bridge subcommands, the progress bar of
//! `shri repro --all`, and the report of `shri bridge bench`.

use shri_bridge_zenoh::LoopMode;
use shri_cases::bridge::{BridgeOptions, SafeSpec};

/// Bridge options shared by the subcommands.
#[derive(Debug, Clone, clap::Args)]
pub struct BridgeArgs {
    /// Rig name: keys are `<prefix>/<rig>/state|command|status|arm`.
    #[arg(long, default_value = "rig")]
    pub rig: String,
    /// Key prefix.
    #[arg(long, default_value = "shri")]
    pub prefix: String,
    /// lockstep or real-time.
    #[arg(long, default_value = "lockstep")]
    pub mode: String,
    /// Controller rate (Hz); default: the file's sampled period.
    #[arg(long)]
    pub rate: Option<f64>,
    /// RK4 steps per period (default: the file's, else 4).
    #[arg(long)]
    pub substeps: Option<usize>,
    /// Watchdog deadline (s), the longest hold of the last command; default max(10 ms, two periods) in real time, 1 s in lockstep.
    #[arg(long)]
    pub deadline: Option<f64>,
    /// Safe action: zero, damping:GAIN (on the joint velocities), brake:RAMP_S.
    #[arg(long, default_value = "zero")]
    pub safe: String,
    /// Run length (s) instead of the file's.
    #[arg(long)]
    pub duration: Option<f64>,
}

impl BridgeArgs {
    /// The options as shri-cases takes them.
    pub fn options(&self) -> Result<BridgeOptions, String> {
        let mode = match self.mode.as_str() {
            "lockstep" => LoopMode::Lockstep,
            "real-time" | "realtime" => LoopMode::RealTime,
            m => return Err(format!("--mode '{m}': expected lockstep or real-time")),
        };
        Ok(BridgeOptions {
            rig: self.rig.clone(),
            prefix: self.prefix.clone(),
            mode,
            rate: self.rate,
            substeps: self.substeps,
            deadline: self.deadline,
            safe: SafeSpec::parse(&self.safe).map_err(|e| format!("--safe: {e}"))?,
            duration: self.duration,
            wait_rearm: false,
        })
    }
}

/// The controller node's credentials: `--user` with its password from
/// `--password-file`, else `--password` (with a warning: the process list
/// shows it to every local user), else `SHRI_PASSWORD`.
pub fn credentials(
    user: Option<String>,
    password_file: Option<std::path::PathBuf>,
    password: Option<String>,
) -> Result<Option<(String, String)>, String> {
    use shri_bridge_zenoh::secret::{PASSWORD_ENV, read_password_file};
    let Some(user) = user else {
        if password_file.is_some() || password.is_some() {
            return Err("--password-file and --password need --user".into());
        }
        return Ok(None);
    };
    if password_file.is_some() && password.is_some() {
        return Err("--password-file and --password: give one".into());
    }
    let pw = if let Some(f) = password_file {
        read_password_file(&f).map_err(|e| format!("--password-file: {e}"))?
    } else if let Some(p) = password {
        eprintln!(
            "warning: --password is visible to every local user in the process list; \
             use {PASSWORD_ENV} or --password-file"
        );
        p
    } else {
        match std::env::var(PASSWORD_ENV) {
            Ok(p) if !p.is_empty() => p,
            _ => {
                return Err(format!(
                    "--user {user}: no password (set {PASSWORD_ENV} or give --password-file)"
                ));
            }
        }
    };
    Ok(Some((user, pw)))
}

/// The progress of `shri repro --all` as an indicatif bar (lines when
/// stderr is not a terminal).
pub struct Bar {
    bar: indicatif::ProgressBar,
    running: std::sync::Mutex<Vec<String>>,
}

impl Bar {
    /// A hidden bar until [`shri_cases::repro::Progress::start`].
    pub fn new() -> Self {
        Self {
            bar: indicatif::ProgressBar::new(0),
            running: std::sync::Mutex::new(Vec::new()),
        }
    }

    fn set_running(&self, f: &dyn Fn(&mut Vec<String>)) {
        let mut r = self.running.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut r);
        self.bar.set_message(r.join(", "));
    }
}

impl shri_cases::repro::Progress for Bar {
    fn start(&self, total: usize) {
        self.bar.set_length(total as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} cases · running: {msg}",
        ) {
            self.bar.set_style(style.progress_chars("=> "));
        }
    }
    fn started(&self, name: &str) {
        self.set_running(&|r| r.push(name.to_string()));
    }
    fn finished(&self, line: &str, done: usize, total: usize) {
        let name = line.split(':').next().unwrap_or(line).to_string();
        self.set_running(&|r| r.retain(|n| *n != name));
        if self.bar.is_hidden() {
            eprintln!("[{done}/{total}] {line}");
        } else {
            self.bar.println(line);
        }
        self.bar.inc(1);
    }
    fn end(&self) {
        self.bar.finish_and_clear();
    }
}

/// `shri bridge bench`: the state→command round trip beside raw zenoh
/// ping-pong, and a real-time run.
pub fn bench(
    samples: usize,
    realtime_seconds: f64,
    rate: f64,
    channels: usize,
    json: bool,
) -> Result<(), String> {
    let e = |e: shri_bridge_zenoh::Error| e.to_string();
    let rt =
        shri_bridge_zenoh::bench::round_trip(samples, samples / 20 + 100, channels).map_err(e)?;
    let live = if realtime_seconds > 0.0 {
        Some(
            shri_bridge_zenoh::bench::real_time(rate, realtime_seconds, channels)
                .map_err(e)?
                .0,
        )
    } else {
        None
    };
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let doc = serde_json::json!({
        "round_trip": rt,
        "real_time": live,
        "cores": cores,
        "note": "loopback TCP, two zenoh peer sessions in one process; latency in µs",
    });
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "state {} B / command {} B, {} samples each (load {:?} → {:?})",
        rt.state_bytes, rt.command_bytes, rt.bridge.samples, rt.load_before, rt.load_after
    );
    println!("|          | median | p99 | p99.9 | max | mean |");
    println!("|---|---|---|---|---|---|");
    for (name, s) in [("bridge", rt.bridge), ("raw zenoh", rt.raw)] {
        println!(
            "| {name} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
            s.median_us, s.p99_us, s.p999_us, s.max_us, s.mean_us
        );
    }
    println!("median ratio bridge/raw {:.3}", rt.median_ratio);
    if let Some(l) = live {
        println!(
            "real time {} Hz for {} s: {} periods, {} late, {} late by more than one period ({:.4} %), {} tick overruns",
            l.rate_hz,
            l.duration_s,
            l.periods,
            l.late_periods,
            l.late_over_one_period,
            100.0 * l.late_over_one_period_fraction,
            l.tick_overruns
        );
    }
    Ok(())
}
