//! The answering callback's step without zenoh: what it allocates, and
//! what a lagging recorder costs.

use std::time::{Duration, Instant};

use super::*;
use crate::bench::{PidController, Sines, UnitMasses};
use crate::config::{LoopMode, PlantConfig};
use crate::msg::MAX_MESSAGE;
use crate::plant::{CommandOutcome, PlantCore, Simulated};

/// Keeps the last command put, in a buffer allocated once.
struct Sink {
    last: Vec<u8>,
    puts: u64,
}

impl CommandSink for Sink {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error> {
        self.last.clear();
        self.last.extend_from_slice(bytes);
        self.puts += 1;
        Ok(())
    }
}

const N: usize = 2;

fn plant(periods: f64) -> PlantCore<Simulated<UnitMasses>> {
    let mut cfg = PlantConfig::new(LoopMode::RealTime, 1e-3, 4);
    cfg.duration = Some(periods * 1e-3);
    PlantCore::new(
        Simulated::new(
            UnitMasses {
                n: N,
                stiffness: 2.0,
            },
            vec![0.1; 2 * N],
            4,
        )
        .unwrap_or_else(|e| panic!("{e}")),
        cfg,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn answering() -> (Answering<PidController, Sines, Sink>, Channels) {
    let pid = PidController {
        n: N,
        kp: 30.0,
        kd: 9.0,
        ki: 5.0,
    };
    let core = ControllerCore::new(pid, Sines { n: N }, vec![0.0; N], 1e-3, 2 * N, 2 * N)
        .unwrap_or_else(|e| panic!("{e}"));
    let opts = ControllerOptions {
        lockstep: false,
        ..ControllerOptions::default()
    };
    let sink = Sink {
        last: Vec::with_capacity(MAX_MESSAGE),
        puts: 0,
    };
    Answering::new(core, &opts, sink, None)
}

/// One period: the plant's state answered as the callback would, the
/// command applied, the tick.
fn period(
    plant: &mut PlantCore<Simulated<UnitMasses>>,
    a: &mut Answering<PidController, Sines, Sink>,
) {
    let state = plant.state_message().unwrap_or_else(|e| panic!("{e}"));
    a.on_state(state, Instant::now());
    let outcome = plant.on_command(&a.pub_cmd.last, Instant::now());
    assert_eq!(outcome, CommandOutcome::Applied);
    plant.record_tick_lateness(Duration::from_micros(3));
    plant.tick(false).unwrap_or_else(|e| panic!("{e}"));
}

/// The callback's step (decode, law, encode, put, the row copied out and
/// handed over) and the supervisor's (the row recorded and returned)
/// allocate nothing after the first command.
#[test]
fn answering_a_state_allocates_nothing() {
    let mut p = plant(1000.0);
    let (mut a, ch) = answering();
    let mut recorded = Vec::with_capacity(200);
    let supervise = |recorded: &mut Vec<u64>| {
        for r in ch.rows.try_iter() {
            recorded.push(r.row().step);
            let _ = ch.free.try_send(r);
        }
    };
    period(&mut p, &mut a);
    supervise(&mut recorded);
    let n_alloc = shri_core::testing::allocations(|| {
        for _ in 0..100 {
            period(&mut p, &mut a);
            supervise(&mut recorded);
        }
    });
    assert_eq!(n_alloc, 0, "{n_alloc} allocations in 100 steps");
    assert_eq!(recorded, (0..=100).collect::<Vec<u64>>());
    assert_eq!(a.pub_cmd.puts, 101);
    assert_eq!(a.compute.count(), 100, "timed from the first command on");
    assert_eq!(a.rows_lost, 0);
}

/// A recorder that stops draining never delays or drops a command: once
/// the pool's rows are all waiting, further steps are answered and their
/// rows lost, counted; the rows kept are the first ones, in order.
#[test]
fn a_lagging_recorder_loses_rows_never_commands() {
    let extra = 5;
    let mut p = plant((ROW_POOL + extra + 1) as f64);
    let (mut a, ch) = answering();
    for _ in 0..ROW_POOL + extra {
        period(&mut p, &mut a);
    }
    assert_eq!(a.pub_cmd.puts, (ROW_POOL + extra) as u64);
    assert_eq!(a.rows_lost, extra as u64);
    let steps: Vec<u64> = ch.rows.try_iter().map(|r| r.step).collect();
    assert_eq!(steps, (0..ROW_POOL as u64).collect::<Vec<u64>>());
}
