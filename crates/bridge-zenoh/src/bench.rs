//! Measurements over loopback (used by `shri bridge bench` and the tests):
//!
//! * [`round_trip`]: the bridge's state → command round trip (plant
//!   encodes and puts a state, the controller node decodes it, runs its
//!   law, encodes and puts the command, the plant decodes and validates it)
//!   beside a raw zenoh ping-pong of the same payload sizes, interleaved in
//!   blocks in the same run, on the same two sessions; its two halves,
//!   [`measure`] and [`echo_side`], also run in two processes (`shri bridge
//!   bench --cross-process`, the path users run), optionally paced at a
//!   loop rate;
//! * [`real_time`]: a real-time run at a given rate, counting late periods.
//!
//! Also the small systems they run: [`UnitMasses`] (a plant) and
//! [`PidController`] (a controller with an integral state).

use std::io::Read;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use shri_core::{ControlError, Controller, Plant, Reference, ReferenceSource};
use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};

use crate::config::{Keys, LoopMode, PlantConfig, SessionConfig};
use crate::controller::{ControllerCore, ControllerOptions, StateOutcome, run_controller};
use crate::error::{Error, zerr};
use crate::msg::Counters;
use crate::plant::{CommandOutcome, PlantCore, Simulated, open_session, run_plant};

/// `n` unit masses with a linear spring to the origin:
/// `x = [q; q̇]`, `q̈ = u − k q`, `y = x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitMasses {
    /// Number of masses.
    pub n: usize,
    /// Spring constant `k` (N/m).
    pub stiffness: f64,
}

impl Plant for UnitMasses {
    fn n_states(&self) -> usize {
        2 * self.n
    }
    fn n_inputs(&self) -> usize {
        self.n
    }
    fn n_outputs(&self) -> usize {
        2 * self.n
    }
    fn derivative(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            dx[i] = x[n + i];
            dx[n + i] = u[i] - self.stiffness * x[i];
        }
    }
    fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
    }
}

/// PID on `y = [q; q̇]`: `u = k_p e + k_d ė + k_i ξ`, `ξ̇ = e`,
/// `e = r − q`, `ė = ṙ − q̇`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidController {
    /// Channels.
    pub n: usize,
    /// `k_p`.
    pub kp: f64,
    /// `k_d`.
    pub kd: f64,
    /// `k_i`.
    pub ki: f64,
}

impl Controller for PidController {
    fn n_states(&self) -> usize {
        self.n
    }
    fn n_outputs(&self) -> usize {
        self.n
    }
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let n = self.n;
        for i in 0..n {
            u[i] = self.kp * (r.pos[i] - y[i]) + self.kd * (r.vel[i] - y[n + i]) + self.ki * xi[i];
        }
        shri_core::check_finite_output(t, u)
    }
    fn derivative(&mut self, _t: f64, _xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        for i in 0..self.n {
            dxi[i] = r.pos[i] - y[i];
        }
    }
}

/// `r_i(t) = sin(t + i)` with exact derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sines {
    /// Channels.
    pub n: usize,
}

impl ReferenceSource for Sines {
    fn n_channels(&self) -> usize {
        self.n
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        r.t = t;
        for i in 0..self.n {
            let (s, c) = (t + i as f64).sin_cos();
            r.pos[i] = s;
            r.vel[i] = c;
            r.acc[i] = -s;
            r.jerk[i] = -c;
        }
    }
}

/// Latency statistics (µs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LatencyStats {
    /// Samples.
    pub samples: usize,
    /// Median.
    pub median_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Maximum.
    pub max_us: f64,
    /// Mean.
    pub mean_us: f64,
}

impl LatencyStats {
    /// Statistics of `ns` (sorted in place).
    pub fn of(ns: &mut [u64]) -> Self {
        ns.sort_unstable();
        let n = ns.len();
        let q = |p: f64| {
            if n == 0 {
                return f64::NAN;
            }
            let i = ((p * n as f64).ceil() as usize).clamp(1, n) - 1;
            ns[i] as f64 / 1e3
        };
        Self {
            samples: n,
            median_us: q(0.5),
            p99_us: q(0.99),
            p999_us: q(0.999),
            max_us: ns.last().map_or(f64::NAN, |v| *v as f64 / 1e3),
            mean_us: if n == 0 {
                f64::NAN
            } else {
                ns.iter().sum::<u64>() as f64 / n as f64 / 1e3
            },
        }
    }
}

/// The result of [`round_trip`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RoundTrip {
    /// State message size (bytes).
    pub state_bytes: usize,
    /// Command message size (bytes).
    pub command_bytes: usize,
    /// The bridge's state → command round trip.
    pub bridge: LatencyStats,
    /// Raw zenoh ping-pong with the same sizes.
    pub raw: LatencyStats,
    /// bridge median / raw median.
    pub median_ratio: f64,
    /// Commands the plant core rejected during the run (should be 0).
    pub rejected: u64,
    /// `/proc/loadavg` (1, 5, 15 min) before and after (Linux; NaN elsewhere).
    pub load_before: [f64; 3],
    /// See `load_before`.
    pub load_after: [f64; 3],
    /// Paced runs: the fraction of bridge round trips longer than one
    /// period (their command would be late at that rate); `None` back to
    /// back.
    pub bridge_over_one_period: Option<f64>,
    /// Paced runs: the same for the raw ping-pong — what the transport
    /// itself gives a loop at that rate, stop-and-wait: the next ping waits
    /// for the pong, so a stall of several periods counts once.
    pub raw_over_one_period: Option<f64>,
    /// Paced runs: raw zenoh **streamed** as a loop streams its states — a
    /// ping at every period's deadline whether or not the last pong came —
    /// the fraction of pings whose pong did not arrive before the next
    /// deadline (lost pongs included). A stall of `k` periods counts `k`
    /// times here, as it makes `k` late periods in a real-time run: this is
    /// the transport's own figure for a plant's late periods.
    pub raw_streamed_over_one_period: Option<f64>,
    /// Paced runs: streamed pings whose pong never came (within 100 ms of
    /// the last ping).
    pub raw_streamed_lost: Option<u64>,
}

/// The 1, 5 and 15 minute load averages (NaN where unknown).
fn load_average() -> [f64; 3] {
    let mut out = [f64::NAN; 3];
    if let Ok(s) = std::fs::read_to_string("/proc/loadavg") {
        for (o, v) in out.iter_mut().zip(s.split_whitespace()) {
            *o = v.parse().unwrap_or(f64::NAN);
        }
    }
    out
}

fn pair(tag: &str) -> Result<(zenoh::Session, zenoh::Session, Keys), Error> {
    let port = crate::free_local_port()
        .map_err(|e| Error::Config(shri_core::ConfigError::new("port", e.to_string())))?;
    let keys = Keys::new("shri-bench", &format!("{tag}{port}"))?;
    let ep = format!("tcp/127.0.0.1:{port}");
    let a = open_session(SessionConfig::listen_on(ep.clone()).to_zenoh(&keys)?)?;
    let b = open_session(SessionConfig::connect_to(ep).to_zenoh(&keys)?)?;
    Ok((a, b, keys))
}

fn fast_publisher<'a>(
    s: &'a zenoh::Session,
    key: String,
) -> Result<zenoh::pubsub::Publisher<'a>, Error> {
    s.declare_publisher(key)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(zerr("declare publisher"))
}

/// The sizes of the bench's messages with `n` channels: a state (`2n`
/// outputs, `2n` telemetry) and the command answering it (`n`).
fn message_sizes(n: usize) -> Result<(usize, usize), Error> {
    let mut core = PlantCore::new(
        Simulated::new(UnitMasses { n, stiffness: 1.0 }, vec![0.1; 2 * n], 1)?,
        PlantConfig::new(LoopMode::Lockstep, 1e-3, 1),
    )?;
    let state = core.state_message()?.to_vec();
    let mut probe = bench_controller(n, 0.0)?;
    let command = match probe.on_state(&state, &mut |_| {})? {
        StateOutcome::Command { len, .. } => len,
        StateOutcome::Rejected | StateOutcome::PlantFaulted { .. } => 0,
    };
    Ok((state.len(), command))
}

fn bench_controller(n: usize, ki: f64) -> Result<ControllerCore<PidController, Sines>, Error> {
    ControllerCore::new(
        PidController {
            n,
            kp: 1.0,
            kd: 1.0,
            ki,
        },
        Sines { n },
        vec![0.0; n],
        1e-3,
        2 * n,
        2 * n,
    )
}

fn raw_keys(keys: &Keys) -> (String, String) {
    (
        format!("{}/raw/ping", keys.base()),
        format!("{}/raw/pong", keys.base()),
    )
}

/// The answering side of [`round_trip`]: the controller node's own
/// [`run_controller`] answering each state in zenoh's callback, and a raw
/// echo answering each ping with a pong of the command's size, also in
/// zenoh's callback (as zenoh's `z_pong` does), until `stop`. The
/// controller's liveliness token tells the measuring side (in this process
/// or another: `shri bridge bench --cross-process`) that both are
/// subscribed.
///
/// # Errors
/// zenoh failures, no measuring side within 60 s.
pub fn echo_side(
    session: &zenoh::Session,
    keys: &Keys,
    n: usize,
    stop: crate::StopFlag,
) -> Result<(), Error> {
    let (_, command_bytes) = message_sizes(n)?;
    // the pong carries the ping's first 8 bytes (its sequence number)
    let pong_payload = std::sync::Mutex::new(vec![0x5Au8; command_bytes.max(8)]);
    let (ping_k, pong_k) = raw_keys(keys);
    let pub_pong = session
        .declare_publisher(pong_k)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(zerr("declare publisher"))?;
    let _sub_ping = session
        .declare_subscriber(ping_k)
        .callback(move |ping| {
            let Ok(mut pong) = pong_payload.lock() else {
                return;
            };
            let mut seq = [0u8; 8];
            let n = ping.payload().reader().read(&mut seq).unwrap_or(0);
            pong[..n].copy_from_slice(&seq[..n]);
            let _ = pub_pong.put(&pong[..]).wait();
        })
        .wait()
        .map_err(zerr("declare subscriber"))?;
    let opts = ControllerOptions {
        connect_timeout: Duration::from_secs(60),
        // the measuring side pauses between its blocks of round trips
        plant_timeout: Duration::from_secs(3600),
        lockstep: false,
        ..ControllerOptions::default()
    };
    let core = bench_controller(n, 0.5)?;
    run_controller(session, keys, core, opts, Some(stop), &mut |_| {}, None)
        .1
        .map(|_| ())
}

pub use crate::rt::sleep_until;

/// The measuring side of [`round_trip`] on `session`, against an
/// [`echo_side`] reachable through it (same process or another): `samples`
/// bridge round trips and `samples` raw ping-pongs of the same sizes,
/// interleaved in blocks of 1000 after `warmup` of each; `pace`: one round
/// trip per period, started at absolute deadlines (as a loop at that rate
/// would), instead of back to back.
///
/// # Errors
/// zenoh failures, no echo within 10 s, or one that stops answering for 5 s.
pub fn measure(
    session: &zenoh::Session,
    keys: &Keys,
    samples: usize,
    warmup: usize,
    n: usize,
    pace: Option<Duration>,
) -> Result<RoundTrip, Error> {
    let load_before = load_average();
    let (raw_ping, raw_pong) = raw_keys(keys);
    let plant = UnitMasses { n, stiffness: 1.0 };
    let mut cfg = PlantConfig::new(LoopMode::Lockstep, 1e-3, 1);
    cfg.deadline = Some(5.0);
    let mut core = PlantCore::new(Simulated::new(plant, vec![0.1; 2 * n], 1)?, cfg)?;
    let pub_state = fast_publisher(session, keys.state())?;
    let sub_cmd = session
        .declare_subscriber(keys.command())
        .wait()
        .map_err(zerr("declare subscriber"))?;
    let pub_ping = fast_publisher(session, raw_ping)?;
    let sub_pong = session
        .declare_subscriber(raw_pong.clone())
        .wait()
        .map_err(zerr("declare subscriber"))?;
    let (state_bytes, command_bytes) = message_sizes(n)?;
    let mut ping_payload = vec![0xA5u8; state_bytes.max(8)];
    // the controller node waits for a plant's token
    let _token = session
        .liveliness()
        .declare_token(keys.alive_plant())
        .wait()
        .map_err(zerr("declare liveliness token"))?;
    crate::controller::wait_for_token(session, &keys.alive_controller(), Duration::from_secs(10))?;
    // the echo's token is up; ping until a pong proves the path both ways
    let handshake = Instant::now();
    loop {
        pub_ping
            .put(&ping_payload[..])
            .wait()
            .map_err(zerr("put"))?;
        if let Ok(Some(_)) = sub_pong.recv_timeout(Duration::from_millis(20)) {
            break;
        }
        if handshake.elapsed() > Duration::from_secs(10) {
            return Err(Error::Zenoh {
                what: "round trip",
                reason: "no pong within 10 s".into(),
            });
        }
    }
    while let Ok(Some(_)) = sub_pong.try_recv() {}
    let mut bridge_ns = Vec::with_capacity(samples);
    let mut raw_ns = Vec::with_capacity(samples);
    let timeout = Duration::from_secs(5);
    let lost = |what: &str| Error::Zenoh {
        what: "round trip",
        reason: format!("no {what} within 5 s"),
    };
    let mut next = Instant::now();
    let mut pace_wait = || {
        if let Some(p) = pace {
            next += p;
            let now = Instant::now();
            if now > next + p {
                // more than a period behind: start again from now
                next = now;
            }
            sleep_until(next);
        }
    };
    let block = 1000usize;
    let total = samples + warmup;
    let (mut done_b, mut done_r) = (0usize, 0usize);
    while done_b < total || done_r < total {
        for _ in 0..block.min(total - done_r) {
            pace_wait();
            let t0 = Instant::now();
            pub_ping
                .put(&ping_payload[..])
                .wait()
                .map_err(zerr("put"))?;
            let s = sub_pong
                .recv_timeout(timeout)
                .map_err(zerr("recv"))?
                .ok_or_else(|| lost("pong"))?;
            let _b = s.payload().to_bytes();
            let dt = t0.elapsed().as_nanos() as u64;
            if done_r >= warmup {
                raw_ns.push(dt);
            }
            done_r += 1;
        }
        for _ in 0..block.min(total - done_b) {
            pace_wait();
            let t0 = Instant::now();
            let bytes = core.state_message()?;
            pub_state.put(bytes).wait().map_err(zerr("put"))?;
            loop {
                let s = sub_cmd
                    .recv_timeout(timeout)
                    .map_err(zerr("recv"))?
                    .ok_or_else(|| lost("command"))?;
                if core.on_command(&s.payload().to_bytes(), Instant::now())
                    == CommandOutcome::Applied
                {
                    break;
                }
            }
            let dt = t0.elapsed().as_nanos() as u64;
            core.advance_period()?;
            if done_b >= warmup {
                bridge_ns.push(dt);
            }
            done_b += 1;
        }
    }
    let over = |ns: &[u64]| {
        pace.map(|p| {
            let limit = p.as_nanos() as u64;
            ns.iter().filter(|&&v| v > limit).count() as f64 / ns.len().max(1) as f64
        })
    };
    let (bridge_over_one_period, raw_over_one_period) = (over(&bridge_ns), over(&raw_ns));
    drop(sub_pong);
    let streamed = match pace {
        Some(p) => Some(raw_streamed(
            session,
            &pub_ping,
            &raw_pong,
            samples,
            warmup,
            p,
            &mut ping_payload,
        )?),
        None => None,
    };
    let bridge = LatencyStats::of(&mut bridge_ns);
    let raw = LatencyStats::of(&mut raw_ns);
    Ok(RoundTrip {
        state_bytes,
        command_bytes,
        bridge,
        raw,
        median_ratio: bridge.median_us / raw.median_us,
        rejected: core.counters().rejected(),
        load_before,
        load_after: load_average(),
        bridge_over_one_period,
        raw_over_one_period,
        raw_streamed_over_one_period: streamed.map(|s| s.0),
        raw_streamed_lost: streamed.map(|s| s.1),
    })
}

/// Raw zenoh streamed at period `p`: `warmup + samples` pings, each at its
/// period's absolute deadline (late ones sent at once, as a loop catching
/// up ticks), answered by [`echo_side`]'s pong carrying the sequence
/// number; an arrival stamped in zenoh's callback. Returns the fraction of
/// the `samples` counted pings whose pong came after the next deadline or
/// never, and the number that never came.
fn raw_streamed(
    session: &zenoh::Session,
    pub_ping: &zenoh::pubsub::Publisher<'_>,
    pong_key: &str,
    samples: usize,
    warmup: usize,
    p: Duration,
    payload: &mut [u8],
) -> Result<(f64, u64), Error> {
    use std::sync::atomic::AtomicU64;
    let total = samples + warmup;
    let arrivals: Arc<Vec<AtomicU64>> =
        Arc::new((0..total).map(|_| AtomicU64::new(u64::MAX)).collect());
    let epoch = Instant::now();
    let stamps = arrivals.clone();
    let sub = session
        .declare_subscriber(pong_key.to_owned())
        .callback(move |pong| {
            let at = epoch.elapsed().as_nanos() as u64;
            let mut seq = [0u8; 8];
            if pong.payload().reader().read(&mut seq).unwrap_or(0) == 8
                && let Some(a) = stamps.get(u64::from_le_bytes(seq) as usize)
            {
                a.store(at, Ordering::Relaxed);
            }
        })
        .wait()
        .map_err(zerr("declare subscriber"))?;
    let start = Instant::now() + p;
    for i in 0..total {
        sleep_until(start + p * i as u32);
        payload[..8].copy_from_slice(&(i as u64).to_le_bytes());
        pub_ping.put(&payload[..]).wait().map_err(zerr("put"))?;
    }
    std::thread::sleep(Duration::from_millis(100));
    drop(sub);
    let (mut late, mut lost) = (0u64, 0u64);
    for (i, a) in arrivals.iter().enumerate().skip(warmup) {
        let at = a.load(Ordering::Relaxed);
        // the deadline: the next ping's
        let due = (start + p * (i as u32 + 1)).saturating_duration_since(epoch);
        if at == u64::MAX {
            lost += 1;
            late += 1;
        } else if u128::from(at) > due.as_nanos() {
            late += 1;
        }
    }
    Ok((late as f64 / samples.max(1) as f64, lost))
}

/// `samples` bridge round trips and `samples` raw ping-pongs of the same
/// sizes, interleaved in blocks of 1000 after `warmup` of each, over a
/// loopback TCP pair of peer sessions **in this process** ([`measure`]
/// against [`echo_side`] on its own threads); `n` channels (a state carries
/// `2n` outputs and `2n` telemetry, a command `n`).
///
/// # Errors
/// zenoh failures, or a peer that stops answering for 5 s.
pub fn round_trip(samples: usize, warmup: usize, n: usize) -> Result<RoundTrip, Error> {
    let (sa, sb, keys) = pair("rt")?;
    let stop = Arc::new(AtomicBool::new(false));
    std::thread::scope(|scope| {
        let echo = scope.spawn(|| echo_side(&sb, &keys, n, stop.clone()));
        let r = measure(&sa, &keys, samples, warmup, n, None);
        stop.store(true, Ordering::Relaxed);
        let e = echo.join();
        let r = r?;
        match e {
            Ok(e) => e?,
            Err(_) => {
                return Err(Error::Zenoh {
                    what: "round trip",
                    reason: "the echo panicked".into(),
                });
            }
        }
        Ok(r)
    })
}

/// The result of [`real_time`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RealTimeRun {
    /// Rate (Hz).
    pub rate_hz: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// The plant node's counters at the end.
    pub periods: u64,
    /// Commands applied.
    pub commands_applied: u64,
    /// States whose command had not arrived by the next tick.
    pub late_periods: u64,
    /// States whose command had not arrived two ticks later.
    pub late_over_one_period: u64,
    /// Ticks that started more than one period late.
    pub tick_overruns: u64,
    /// `late_over_one_period / periods`.
    pub late_over_one_period_fraction: f64,
    /// Rejected commands (stale: answering a state more than two periods old).
    pub rejected: u64,
    /// Watchdog faults (deadline 1 s here: lateness is counted, not guarded).
    pub faults: u64,
    /// Load averages before and after.
    pub load_before: [f64; 3],
    /// See `load_before`.
    pub load_after: [f64; 3],
}

/// A real-time run at `rate_hz` for `duration_s` over a loopback pair:
/// the plant node ([`run_plant`], [`UnitMasses`]) and the controller node
/// ([`run_controller`], [`PidController`]) on their own threads.
///
/// # Errors
/// zenoh failures, a node's error.
pub fn real_time(
    rate_hz: f64,
    duration_s: f64,
    n: usize,
) -> Result<(RealTimeRun, Counters), Error> {
    let (sa, sb, keys) = pair("rt1k")?;
    let load_before = load_average();
    let period = 1.0 / rate_hz;
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    cfg.duration = Some(duration_s);
    // lateness is measured, not guarded: a latched fault would stop the
    // counting (faults are reported if the deadline still passes)
    cfg.deadline = Some(1.0);
    let mut core = PlantCore::new(
        Simulated::new(UnitMasses { n, stiffness: 1.0 }, vec![0.0; 2 * n], 1)?,
        cfg,
    )?;
    let stop = Arc::new(AtomicBool::new(false));
    std::thread::scope(|scope| -> Result<(RealTimeRun, Counters), Error> {
        let keys_c = keys.clone();
        let stop_c = stop.clone();
        let sb_ref = &sb;
        let ctrl = scope.spawn(move || {
            let c = ControllerCore::new(
                PidController {
                    n,
                    kp: 20.0,
                    kd: 8.0,
                    ki: 1.0,
                },
                Sines { n },
                vec![0.0; n],
                period,
                2 * n,
                2 * n,
            )?;
            let opts = ControllerOptions {
                lockstep: false,
                plant_timeout: Duration::from_secs(1),
                ..ControllerOptions::default()
            };
            run_controller(sb_ref, &keys_c, c, opts, Some(stop_c), &mut |_| {}, None).1
        });
        // give the controller time to subscribe before the clock starts
        std::thread::sleep(Duration::from_millis(500));
        let report = run_plant(&sa, &keys, &mut core, None);
        stop.store(true, Ordering::Relaxed);
        let _ = ctrl.join();
        let report = report?;
        let c = report.status.counters;
        Ok((
            RealTimeRun {
                rate_hz,
                duration_s,
                periods: report.step,
                commands_applied: c.commands_applied,
                late_periods: c.late_periods,
                late_over_one_period: c.late_over_one_period,
                tick_overruns: c.tick_overruns,
                late_over_one_period_fraction: c.late_over_one_period as f64
                    / report.step.max(1) as f64,
                rejected: c.rejected(),
                faults: c.faults,
                load_before,
                load_after: load_average(),
            },
            c,
        ))
    })
}
