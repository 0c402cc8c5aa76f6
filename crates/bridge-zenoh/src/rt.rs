//! Loop timing and the process's scheduling facts: fixed-bucket latency
//! histograms that allocate nothing ([`Histogram`]), the thread and
//! context-switch counts of this process ([`ProcessStats`], from Linux's
//! `/proc`), and absolute-deadline waiting ([`sleep_until`]).

use std::time::{Duration, Instant};

/// The zenoh runtime a bridge node should run on: every zenoh runtime
/// (`rx`, `tx`, `acc`, `net`) handed over to one `app` worker thread.
/// zenoh reads it from the `ZENOH_RUNTIME` environment variable once, when
/// the first session opens; the `shri` binary sets it at start when the
/// variable is unset, and a program embedding this crate sets it itself
/// (or in its environment).
///
/// Measured on a 2-core VM, `scenarios/ch6.toml` at 1 kHz across two
/// processes (zenoh's default: two `rx` workers and one thread per other
/// runtime): with the channel-based plant loop, three interleaved 20 s
/// pairs, the plant's threads 7 → 2 and the controller's 6–7 → 2, context
/// switches per period 6.0 → 4.0 and 5.1 → 3.0, late periods
/// 0.57 / 0.64 / 0.63 % → 0.35 / 0.51 / 0.36 %; with the plant loop of this
/// crate, two interleaved 60 s pairs, late periods 0.75 / 0.95 % → 0.55 /
/// 0.46 %, wake-ups per period (plant) 5.0 → 3.0.
pub const ZENOH_RUNTIME: &str = "(app: (worker_threads: 1), rx: (handover: app), tx: (handover: app), acc: (handover: app), net: (handover: app))";

/// The upper edges of [`Histogram`]'s buckets (µs); a last bucket holds
/// everything above the last edge. Fine below a 1 ms period, coarse above
/// (what matters there is how many, not how late).
pub const EDGES_US: [u32; 15] = [
    25, 50, 100, 150, 200, 300, 500, 750, 1_000, 1_500, 2_000, 3_000, 5_000, 10_000, 20_000,
];

/// A latency histogram over [`EDGES_US`] (bucket `i` holds
/// `[EDGES_US[i−1], EDGES_US[i])`) with the exact maximum and mean:
/// `record` is a few comparisons and adds, no allocation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Histogram {
    counts: [u64; EDGES_US.len() + 1],
    n: u64,
    sum_ns: u128,
    max_ns: u64,
}

impl Histogram {
    /// Counts one duration.
    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        let us = ns / 1_000;
        let i = EDGES_US.partition_point(|&e| u64::from(e) <= us);
        self.counts[i] += 1;
        self.n += 1;
        self.sum_ns += u128::from(ns);
        self.max_ns = self.max_ns.max(ns);
    }
    /// How many were counted.
    pub fn count(&self) -> u64 {
        self.n
    }
    /// The largest (µs; 0 when empty).
    pub fn max_us(&self) -> f64 {
        self.max_ns as f64 / 1e3
    }
    /// The mean (µs; 0 when empty).
    pub fn mean_us(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum_ns as f64 / self.n as f64 / 1e3
        }
    }
    /// The counts per bucket, with each bucket's upper edge (µs; `None`
    /// for the last, open bucket).
    pub fn buckets(&self) -> impl Iterator<Item = (Option<u32>, u64)> + '_ {
        self.counts
            .iter()
            .enumerate()
            .map(|(i, &c)| (EDGES_US.get(i).copied(), c))
    }
    /// An upper bound of the `q` quantile (µs): the upper edge of the
    /// bucket holding it (the maximum for the open bucket, and never above
    /// the maximum); 0 when empty.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.n as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (edge, c) in self.buckets() {
            seen += c;
            if seen >= rank {
                return edge.map_or(self.max_us(), |e| f64::from(e).min(self.max_us()));
            }
        }
        self.max_us()
    }
    /// How many took at least `us` (µs; exact when `us` is one of
    /// [`EDGES_US`], else those of the buckets from the one holding `us`).
    pub fn count_at_least_us(&self, us: u32) -> u64 {
        let i = EDGES_US.partition_point(|&e| e <= us);
        self.counts[i..].iter().sum()
    }
}

/// The scheduling facts of this process at one instant: its threads and
/// their context switches (voluntary: the thread blocked or slept, i.e. one
/// wake-up each; involuntary: it was preempted), summed over the threads
/// alive then. Read from `/proc/self/task` (Linux); `None` elsewhere or
/// when it cannot be read. Reading allocates: call it at the start and the
/// end of a run, not in its loop.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProcessStats {
    /// Threads of the process.
    pub threads: u64,
    /// Voluntary context switches, all threads.
    pub voluntary: u64,
    /// Involuntary context switches, all threads.
    pub involuntary: u64,
}

impl ProcessStats {
    /// Reads them now.
    pub fn read() -> Option<Self> {
        let mut s = Self::default();
        for task in std::fs::read_dir("/proc/self/task").ok()? {
            let Ok(task) = task else { continue };
            // a thread that ended meanwhile has no status: skip it
            let Ok(text) = std::fs::read_to_string(task.path().join("status")) else {
                continue;
            };
            s.threads += 1;
            for line in text.lines() {
                let field = |name: &str| {
                    line.strip_prefix(name)
                        .and_then(|v| v.trim().parse::<u64>().ok())
                };
                if let Some(v) = field("voluntary_ctxt_switches:") {
                    s.voluntary += v;
                } else if let Some(v) = field("nonvoluntary_ctxt_switches:") {
                    s.involuntary += v;
                }
            }
        }
        Some(s)
    }

    /// Context switches per period between `start` and `self`, over
    /// `periods` periods: (voluntary, involuntary); threads that ended in
    /// between are not counted.
    pub fn per_period_since(&self, start: &Self, periods: u64) -> (f64, f64) {
        let p = periods.max(1) as f64;
        (
            self.voluntary.saturating_sub(start.voluntary) as f64 / p,
            self.involuntary.saturating_sub(start.involuntary) as f64 / p,
        )
    }
}

/// How long before an absolute deadline [`sleep_until`] stops sleeping
/// and spins: above the OS's timer slack and wake-up latency on an idle
/// machine (Linux's default slack is 50 µs), short enough to leave the
/// core to others for the rest of the period.
pub const FINAL_SPIN: Duration = Duration::from_micros(100);

/// Waits until `at`: sleeps (the OS wakes the thread) until
/// [`FINAL_SPIN`] before it, then spins to it, so that the wake-up lands on
/// the deadline instead of a timer slack late. Returns at once if `at` has
/// passed.
pub fn sleep_until(at: Instant) {
    loop {
        let now = Instant::now();
        let Some(left) = at.checked_duration_since(now) else {
            return;
        };
        if left.is_zero() {
            return;
        }
        if left > FINAL_SPIN {
            std::thread::sleep(left - FINAL_SPIN);
        } else {
            std::hint::spin_loop();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_quantiles_and_the_tail() {
        let mut h = Histogram::default();
        assert_eq!(
            (h.quantile_us(0.5), h.max_us(), h.mean_us()),
            (0.0, 0.0, 0.0)
        );
        for us in [10, 40, 60, 120, 120, 120, 900, 1_200, 30_000] {
            h.record(Duration::from_micros(us));
        }
        assert_eq!(h.count(), 9);
        // the 5th of 9 is 120 µs, in the [100, 150) bucket
        assert_eq!(h.quantile_us(0.5), 150.0);
        assert_eq!(h.quantile_us(1.0), 30_000.0);
        assert_eq!(h.max_us(), 30_000.0);
        assert_eq!(h.count_at_least_us(1_000), 2);
        assert_eq!(h.count_at_least_us(20_000), 1);
        let counts: Vec<u64> = h.buckets().map(|(_, c)| c).collect();
        assert_eq!(counts.iter().sum::<u64>(), 9);
        assert_eq!(h.buckets().last(), Some((None, 1)));
        // an edge value belongs to the bucket above it
        let mut e = Histogram::default();
        e.record(Duration::from_micros(25));
        assert_eq!(e.buckets().nth(1), Some((Some(50), 1)));
        assert!((h.mean_us() - 32_570.0 / 9.0).abs() < 1e-9);
    }

    #[test]
    fn the_process_is_read_on_linux() {
        if cfg!(target_os = "linux") {
            std::thread::sleep(Duration::from_millis(2));
            let a = ProcessStats::read().expect("/proc/self/task");
            // not compared with a second reading: the sums are over the
            // threads alive, and other tests' threads come and go
            assert!(a.threads >= 1 && a.voluntary >= 1, "{a:?}");
        }
    }

    #[test]
    fn sleeping_to_an_absolute_deadline() {
        let at = Instant::now() + Duration::from_millis(3);
        sleep_until(at);
        assert!(Instant::now() >= at);
        // a passed deadline returns at once
        sleep_until(at);
    }
}

/// The optional real-time setup of a node's loop thread (the thread that
/// calls [`run_plant`](crate::run_plant); for the controller node, the
/// thread that answers the states in zenoh's callback, given its
/// [`thread_part`](Self::thread_part) through
/// [`ControllerOptions::rt`](crate::ControllerOptions::rt)): each item is tried, and
/// refused without failing the run where the OS does not permit it
/// ([`RtSetup::apply`] says which). zenoh's other threads are left as
/// they are (the controller's answering thread is one of zenoh's:
/// the one that delivers its first state): SCHED_FIFO on a whole zenoh
/// process made a raw ping-pong's tail worse on a 2-core machine (p99.9
/// 2.8 → 7.3 ms at 1 kHz).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RtSetup {
    /// SCHED_FIFO at this priority (1–99; Linux needs `CAP_SYS_NICE` or an
    /// `rtprio` limit).
    pub fifo_priority: Option<u8>,
    /// Pin the loop thread to this CPU.
    pub cpu: Option<usize>,
    /// Lock the process's memory, current and future (`mlockall`): no
    /// page faults in the loop.
    pub lock_memory: bool,
    /// Ask the kernel to keep every CPU's idle-state exit latency at most
    /// this many µs while the node runs (Linux PM QoS, `/dev/cpu_dma_latency`;
    /// 0: idle CPUs poll instead of halting). System-wide and power-hungry:
    /// measured on a 2-core VM it cut the state→command round trip's
    /// median about 3× (266 → 90 µs) but not the late periods, and the
    /// worst tick came later (7 ms against 2 ms).
    pub idle_latency_us: Option<u32>,
}

/// What [`RtSetup::apply`] did: per item asked for, `Ok` or the OS's
/// reason for refusing it. Keep it for the run: it holds the idle-latency
/// request, which ends when it is dropped.
#[derive(Debug, Clone, Default)]
pub struct RtApplied {
    /// The idle-latency request (µs).
    pub idle_latency: Option<Result<u32, String>>,
    idle_request: Option<std::sync::Arc<std::fs::File>>,
    /// SCHED_FIFO.
    pub fifo: Option<Result<u8, String>>,
    /// CPU pinning.
    pub cpu: Option<Result<usize, String>>,
    /// Locked memory.
    pub lock_memory: Option<Result<(), String>>,
}

impl RtApplied {
    /// Whether everything asked for was applied.
    pub fn all_applied(&self) -> bool {
        self.fifo.as_ref().is_none_or(Result::is_ok)
            && self.cpu.as_ref().is_none_or(Result::is_ok)
            && self.lock_memory.as_ref().is_none_or(Result::is_ok)
            && self.idle_latency.as_ref().is_none_or(Result::is_ok)
    }
}

impl std::fmt::Display for RtApplied {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        match &self.fifo {
            Some(Ok(p)) => parts.push(format!("SCHED_FIFO {p}: applied")),
            Some(Err(e)) => parts.push(format!("SCHED_FIFO: refused ({e})")),
            None => {}
        }
        match &self.cpu {
            Some(Ok(c)) => parts.push(format!("pinned to CPU {c}")),
            Some(Err(e)) => parts.push(format!("CPU pinning: refused ({e})")),
            None => {}
        }
        match &self.lock_memory {
            Some(Ok(())) => parts.push("memory locked".into()),
            Some(Err(e)) => parts.push(format!("memory locking: refused ({e})")),
            None => {}
        }
        match &self.idle_latency {
            Some(Ok(us)) => parts.push(format!("idle latency ≤ {us} µs")),
            Some(Err(e)) => parts.push(format!("idle latency: refused ({e})")),
            None => {}
        }
        if parts.is_empty() {
            f.write_str("no real-time setup asked for")
        } else {
            f.write_str(&parts.join(", "))
        }
    }
}

impl RtSetup {
    /// The items of one thread (SCHED_FIFO, pinning): what the controller
    /// node applies to the thread that answers states (zenoh's callback
    /// thread, [`ControllerOptions::rt`](crate::ControllerOptions::rt)).
    pub fn thread_part(&self) -> Self {
        Self {
            fifo_priority: self.fifo_priority,
            cpu: self.cpu,
            ..Self::default()
        }
    }

    /// The items of the whole process (locked memory, idle latency).
    pub fn process_part(&self) -> Self {
        Self {
            lock_memory: self.lock_memory,
            idle_latency_us: self.idle_latency_us,
            ..Self::default()
        }
    }

    /// Applies the setup to the calling thread (and, for the memory, the
    /// process); logs what was applied and what refused.
    pub fn apply(&self) -> RtApplied {
        let mut done = RtApplied::default();
        if let Some(p) = self.fifo_priority {
            done.fifo = Some(set_fifo(p));
        }
        if let Some(c) = self.cpu {
            done.cpu = Some(pin(c));
        }
        if self.lock_memory {
            done.lock_memory = Some(lock_memory());
        }
        if let Some(us) = self.idle_latency_us {
            match idle_latency(us) {
                Ok(f) => {
                    done.idle_latency = Some(Ok(us));
                    done.idle_request = Some(std::sync::Arc::new(f));
                }
                Err(e) => done.idle_latency = Some(Err(e)),
            }
        }
        if *self != Self::default() {
            if done.all_applied() {
                tracing::info!("real-time setup of the loop thread: {done}");
            } else {
                tracing::warn!("real-time setup of the loop thread: {done}");
            }
        }
        done
    }
}

fn set_fifo(p: u8) -> Result<u8, String> {
    use thread_priority::{
        RealtimeThreadSchedulePolicy, ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
    };
    let v = ThreadPriorityValue::try_from(p).map_err(|e| format!("priority {p}: {e}"))?;
    #[cfg(unix)]
    {
        thread_priority::set_thread_priority_and_policy(
            thread_priority::thread_native_id(),
            ThreadPriority::Crossplatform(v),
            ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
        )
        .map_err(|e| format!("{e:?}"))?;
        Ok(p)
    }
    #[cfg(not(unix))]
    {
        let _ = (v, ThreadPriority::Min);
        Err("SCHED_FIFO exists on Unix only".into())
    }
}

#[cfg(target_os = "linux")]
fn pin(cpu: usize) -> Result<usize, String> {
    use nix::sched::{CpuSet, sched_setaffinity};
    let mut set = CpuSet::new();
    set.set(cpu).map_err(|e| format!("CPU {cpu}: {e}"))?;
    // pid 0: the calling thread
    sched_setaffinity(nix::unistd::Pid::from_raw(0), &set)
        .map_err(|e| format!("CPU {cpu}: {e}"))?;
    Ok(cpu)
}

#[cfg(not(target_os = "linux"))]
fn pin(_cpu: usize) -> Result<usize, String> {
    Err("CPU pinning is implemented on Linux only".into())
}

#[cfg(unix)]
fn lock_memory() -> Result<(), String> {
    use nix::sys::mman::{MlockAllFlags, mlockall};
    mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE).map_err(|e| e.to_string())
}

#[cfg(not(unix))]
fn lock_memory() -> Result<(), String> {
    Err("mlockall exists on Unix only".into())
}

/// Opens the PM QoS request; it holds while the file is open.
fn idle_latency(us: u32) -> Result<std::fs::File, String> {
    use std::io::Write;
    let path = "/dev/cpu_dma_latency";
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| format!("{path}: {e}"))?;
    let v = i32::try_from(us).map_err(|_| format!("{us} µs is too large"))?;
    f.write_all(&v.to_ne_bytes())
        .map_err(|e| format!("{path}: {e}"))?;
    Ok(f)
}

#[cfg(test)]
mod setup_tests {
    use super::*;

    #[test]
    fn an_impossible_setup_is_refused_not_fatal() {
        // priority 0 is outside SCHED_FIFO's 1–99; no machine has CPU 4096
        let done = RtSetup {
            fifo_priority: Some(0),
            cpu: Some(4096),
            lock_memory: false,
            idle_latency_us: None,
        }
        .apply();
        assert!(!done.all_applied(), "{done}");
        assert!(matches!(done.fifo, Some(Err(_))), "{done}");
        assert!(matches!(done.cpu, Some(Err(_))), "{done}");
        let text = done.to_string();
        assert!(
            text.contains("SCHED_FIFO: refused") && text.contains("CPU pinning: refused"),
            "{text}"
        );
        assert_eq!(
            RtSetup::default().apply().to_string(),
            "no real-time setup asked for"
        );
    }
}
