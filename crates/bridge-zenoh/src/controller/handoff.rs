//! What the answering callback hands the supervising thread
//! ([`run_controller`](super::run_controller)): steps copied into
//! preallocated rows, and what the supervisor reads without the lock.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender};
use std::time::{Duration, Instant};

use shri_core::{Controller, Reference, ReferenceSource};

use super::{ControllerCore, Row};

/// One step copied out of the callback for `record`.
#[derive(Debug)]
pub(crate) struct RowBuf {
    pub(crate) t: f64,
    pub(crate) step: u64,
    pub(crate) telemetry: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) xi: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) r: Reference,
}

impl RowBuf {
    pub(crate) fn like<C: Controller, R: ReferenceSource>(core: &ControllerCore<C, R>) -> Self {
        Self {
            t: 0.0,
            step: 0,
            telemetry: vec![0.0; core.telemetry.len()],
            y: vec![0.0; core.y.len()],
            xi: vec![0.0; core.xi.len()],
            u: vec![0.0; core.u.len()],
            r: core.r.clone(),
        }
    }

    pub(crate) fn fill(&mut self, row: &Row<'_>) {
        self.t = row.t;
        self.step = row.step;
        self.telemetry.copy_from_slice(row.telemetry);
        self.y.copy_from_slice(row.y);
        self.xi.copy_from_slice(row.xi);
        self.u.copy_from_slice(row.u);
        self.r.t = row.r.t;
        self.r.pos.copy_from_slice(&row.r.pos);
        self.r.vel.copy_from_slice(&row.r.vel);
        self.r.acc.copy_from_slice(&row.r.acc);
        self.r.jerk.copy_from_slice(&row.r.jerk);
    }

    pub(crate) fn row(&self) -> Row<'_> {
        Row {
            t: self.t,
            step: self.step,
            telemetry: &self.telemetry,
            y: &self.y,
            xi: &self.xi,
            u: &self.u,
            r: &self.r,
        }
    }
}

/// The supervisor's ends of the channels from and to the callback.
pub(crate) struct Channels {
    /// Steps for `record` (polled: a step does not wake the supervisor).
    pub(crate) rows: Receiver<RowBuf>,
    /// Rows recorded, back to the pool.
    pub(crate) free: SyncSender<RowBuf>,
    /// Look at the shared state: a fault seen, or the end.
    pub(crate) wake: Receiver<()>,
}

/// What the supervisor reads without taking the lock (so that its polls
/// never make the callback wait).
#[derive(Debug)]
pub(crate) struct Beacon {
    base: Instant,
    /// The last message from the plant, in ns since `base`.
    last_rx_ns: AtomicU64,
    /// The callback has news: a fault seen, or the end.
    pub(crate) attention: AtomicBool,
    /// A state or a status came from the plant.
    pub(crate) heard_plant: AtomicBool,
}

impl Beacon {
    pub(crate) fn new() -> Self {
        Self {
            base: Instant::now(),
            last_rx_ns: AtomicU64::new(0),
            attention: AtomicBool::new(false),
            heard_plant: AtomicBool::new(false),
        }
    }
    /// A message from the plant at `at`.
    pub(crate) fn heard_from_plant(&self, at: Instant) {
        self.heard_plant.store(true, Ordering::Relaxed);
        self.heard(at);
    }
    pub(crate) fn heard(&self, at: Instant) {
        let ns = at.saturating_duration_since(self.base).as_nanos() as u64;
        self.last_rx_ns.fetch_max(ns, Ordering::Relaxed);
    }
    /// Since the last message from the plant, or `since`, whichever is later.
    pub(crate) fn silence(&self, since: Instant) -> Duration {
        let last = self.base + Duration::from_nanos(self.last_rx_ns.load(Ordering::Relaxed));
        last.max(since).elapsed()
    }
}
