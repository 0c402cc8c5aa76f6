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
    /// lockstep or real-time (default lockstep; with --ros2 real-time, the only one it runs).
    #[arg(long)]
    pub mode: Option<String>,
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

/// The optional real-time setup of a node's loop thread (plant serve,
/// control); each item refused with a warning where the OS does not allow it.
#[derive(clap::Args, Debug, Clone)]
pub struct RtArgs {
    /// Run the loop thread under SCHED_FIFO at this priority (1-99; needs CAP_SYS_NICE or an rtprio limit). zenoh's threads stay as they are.
    #[arg(long)]
    pub rt_priority: Option<u8>,
    /// Pin the loop thread to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Lock the process's memory (mlockall): no page faults in the loop.
    #[arg(long)]
    pub lock_memory: bool,
    /// Keep idle CPUs within this exit latency while the node runs (µs; 0: they poll; Linux PM QoS, system-wide, power-hungry).
    #[arg(long)]
    pub idle_latency_us: Option<u32>,
}

impl RtArgs {
    /// As the bridge takes it.
    pub fn setup(&self) -> shri_bridge_zenoh::rt::RtSetup {
        shri_bridge_zenoh::rt::RtSetup {
            fifo_priority: self.rt_priority,
            cpu: self.cpu,
            lock_memory: self.lock_memory,
            idle_latency_us: self.idle_latency_us,
        }
    }
}

impl BridgeArgs {
    /// The options as shri-cases takes them.
    pub fn options(&self) -> Result<BridgeOptions, String> {
        let mode = match self.mode.as_deref() {
            None | Some("lockstep") => LoopMode::Lockstep,
            Some("real-time" | "realtime") => LoopMode::RealTime,
            Some(m) => return Err(format!("--mode '{m}': expected lockstep or real-time")),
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
            rt: Default::default(),
            auto_rearm: None,
            ros2: None,
        })
    }

    /// The options of a node, on the ROS 2 wire when `ros2.ros2`, as a
    /// client of `router` if given.
    pub fn options_with(
        &self,
        ros2: &Ros2Args,
        router: Option<String>,
    ) -> Result<BridgeOptions, String> {
        let mut o = self.options()?;
        if ros2.ros2 {
            match self.mode.as_deref() {
                None => o.mode = LoopMode::RealTime,
                Some("lockstep") => {
                    return Err(
                        "--ros2 runs in real time (ROS 2 messages carry no step to lock to)".into(),
                    );
                }
                Some(_) => {}
            }
            o.ros2 = Some(shri_cases::bridge::Ros2Options {
                domain: ros2.domain,
                namespace: ros2.namespace.clone(),
                controller: ros2.controller.clone(),
                router,
            });
        }
        Ok(o)
    }
}

/// The ROS 2 wire of a node (plant serve, control).
#[derive(clap::Args, Debug, Clone)]
pub struct Ros2Args {
    /// Speak ROS 2 over zenoh as rmw_zenoh does: joint_states and a forward-command controller's commands (ros2_control's topics), real time; a client of the zenoh router (--router) unless a peer endpoint is given.
    #[arg(long)]
    pub ros2: bool,
    /// ROS_DOMAIN_ID (with --ros2).
    #[arg(long, default_value_t = 0, requires = "ros2")]
    pub domain: u32,
    /// ROS namespace, e.g. /robot1 (with --ros2; default: the root).
    #[arg(long, default_value = "", requires = "ros2")]
    pub namespace: String,
    /// The forward-command controller: commands on <namespace>/<controller>/commands (with --ros2).
    #[arg(long, default_value = "effort_controller", requires = "ros2")]
    pub controller: String,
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

/// `shri bridge bench`: the in-process round trip (always), the
/// cross-process one when asked, and the real-time run.
pub fn bench(
    samples: usize,
    realtime_seconds: f64,
    rate: f64,
    channels: usize,
    json: bool,
    cross_process: bool,
) -> Result<(), String> {
    let e = |e: shri_bridge_zenoh::Error| e.to_string();
    let warmup = samples / 20 + 100;
    let rt = shri_bridge_zenoh::bench::round_trip(samples, warmup, channels).map_err(e)?;
    let cross = if cross_process {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(format!("--rate {rate} must be positive"));
        }
        Some(cross_round_trip(samples, warmup, channels, rate)?)
    } else {
        None
    };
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
    let in_process_note =
        "loopback TCP, two zenoh peer sessions in one process, back to back; latency in µs";
    let doc = match &cross {
        Some(x) => serde_json::json!({
            "round_trip": x,
            "cross_process": true,
            "paced_hz": rate,
            "in_process": { "round_trip": rt, "note": in_process_note },
            "real_time": live,
            "cores": cores,
            "note": "round_trip: loopback TCP between two processes (this one, the plant side, and a child `shri bridge echo`, the controller side), one round trip per period at paced_hz; real_time: in one process; latency in µs",
        }),
        None => serde_json::json!({
            "round_trip": rt,
            "cross_process": false,
            "real_time": live,
            "cores": cores,
            "note": in_process_note,
        }),
    };
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    let table = |label: &str, r: &shri_bridge_zenoh::bench::RoundTrip| {
        println!(
            "{label}: state {} B / command {} B, {} samples each (load {:?} → {:?})",
            r.state_bytes, r.command_bytes, r.bridge.samples, r.load_before, r.load_after
        );
        println!("|          | median | p99 | p99.9 | max | mean |");
        println!("|---|---|---|---|---|---|");
        for (name, s) in [("bridge", r.bridge), ("raw zenoh", r.raw)] {
            println!(
                "| {name} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
                s.median_us, s.p99_us, s.p999_us, s.max_us, s.mean_us
            );
        }
        println!("median ratio bridge/raw {:.3}", r.median_ratio);
        if let (Some(b), Some(w)) = (r.bridge_over_one_period, r.raw_over_one_period) {
            println!(
                "over one period: bridge {:.4} %, raw zenoh {:.4} % (stop-and-wait)",
                100.0 * b,
                100.0 * w
            );
        }
        if let (Some(s), Some(l)) = (r.raw_streamed_over_one_period, r.raw_streamed_lost) {
            println!(
                "raw zenoh streamed (a ping every period): {:.4} % answered after the next period or never ({l} never)",
                100.0 * s
            );
        }
    };
    table("in one process, back to back", &rt);
    if let Some(x) = &cross {
        table(&format!("two processes, paced at {rate} Hz"), x);
    }
    if let Some(l) = live {
        println!(
            "real time {} Hz for {} s (one process): {} periods, {} late, {} late by more than one period ({:.4} %), {} tick overruns",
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

/// The round trip between this process (the plant side,
/// [`measure`](shri_bridge_zenoh::bench::measure)) and a child `shri bridge
/// echo` (the controller side), paced at `rate`.
fn cross_round_trip(
    samples: usize,
    warmup: usize,
    channels: usize,
    rate: f64,
) -> Result<shri_bridge_zenoh::bench::RoundTrip, String> {
    use shri_bridge_zenoh::{Keys, SessionConfig, open_session};
    let port = shri_bridge_zenoh::free_local_port().map_err(|e| e.to_string())?;
    let ep = format!("tcp/127.0.0.1:{port}");
    let rig = format!("xbench{port}");
    let keys = Keys::new("shri", &rig).map_err(|e| e.to_string())?;
    let zc = SessionConfig::listen_on(ep.clone())
        .to_zenoh(&keys)
        .map_err(|e| e.to_string())?;
    let session = open_session(zc).map_err(|e| e.to_string())?;
    let exe = std::env::current_exe().map_err(|e| format!("this program's path: {e}"))?;
    let mut child = std::process::Command::new(exe)
        .args(["bridge", "echo", "--connect", &ep, "--rig", &rig])
        .args(["--channels", &channels.to_string()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .map_err(|e| format!("starting the echo process: {e}"))?;
    let r = shri_bridge_zenoh::bench::measure(
        &session,
        &keys,
        samples,
        warmup,
        channels,
        Some(std::time::Duration::from_secs_f64(1.0 / rate)),
    );
    // closing its stdin ends the echo
    drop(child.stdin.take());
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if std::time::Instant::now() < deadline => {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                break;
            }
        }
    }
    r.map_err(|e| e.to_string())
}

/// `shri bridge echo`: the controller side of the cross-process bench,
/// until stdin closes.
pub fn echo(connect: &str, rig: &str, channels: usize) -> Result<(), String> {
    use shri_bridge_zenoh::{Keys, SessionConfig, open_session};
    // the parent closing stdin (or dying) ends this process, whatever it
    // is doing: watched before anything can block
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s2 = stop.clone();
    std::thread::spawn(move || {
        use std::io::Read;
        let mut sink = [0u8; 64];
        let mut stdin = std::io::stdin();
        while matches!(stdin.read(&mut sink), Ok(n) if n > 0) {}
        s2.store(true, std::sync::atomic::Ordering::Relaxed);
        // a session that never opened cannot see the flag
        std::thread::sleep(std::time::Duration::from_secs(2));
        std::process::exit(0);
    });
    let keys = Keys::new("shri", rig).map_err(|e| e.to_string())?;
    let zc = SessionConfig::connect_to(connect)
        .to_zenoh(&keys)
        .map_err(|e| e.to_string())?;
    let session = open_session(zc).map_err(|e| e.to_string())?;
    shri_bridge_zenoh::bench::echo_side(&session, &keys, channels, stop).map_err(|e| e.to_string())
}
