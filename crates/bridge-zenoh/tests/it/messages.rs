//! Bad bytes are rejected and counted, never applied, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use shri_bridge_zenoh::bench::UnitMasses;
use shri_bridge_zenoh::msg::{self, Header, Kind, MAX_MESSAGE, MsgError};
use shri_bridge_zenoh::{CommandOutcome, LoopMode, PlantConfig, PlantCore, Rejection, Simulated};
use shri_core::rng::SplitMix64;

fn core(mode: LoopMode) -> PlantCore<Simulated<UnitMasses>> {
    let plant = UnitMasses {
        n: 3,
        stiffness: 1.0,
    };
    PlantCore::new(
        Simulated::new(plant, vec![0.0; 6], 2).unwrap(),
        PlantConfig::new(mode, 1e-3, 2),
    )
    .unwrap()
}

fn command(seq: u64, answers: u64, u: &[f64]) -> Vec<u8> {
    let mut buf = [0u8; MAX_MESSAGE];
    let h = Header::new(Kind::Command, seq, 0, answers, 0.0, 0);
    let n = msg::encode_command(&h, u, &mut buf).unwrap();
    buf[..n].to_vec()
}

#[test]
fn fuzzed_bytes_are_rejected_and_none_applied() {
    let mut c = core(LoopMode::Lockstep);
    let _ = c.state_message().unwrap();
    let answers = c.last_state_seq();
    let good = command(1, answers, &[1.0, 2.0, 3.0]);
    let mut rng = SplitMix64::new(42);
    let trials = 20_000;
    let mut buf = Vec::with_capacity(MAX_MESSAGE + 16);
    let mut unchanged = 0u64;
    for i in 0..trials {
        buf.clear();
        match i % 4 {
            // random bytes of random length (up to beyond the limit)
            0 => {
                let len = (rng.next_u64() % (MAX_MESSAGE as u64 + 16)) as usize;
                buf.extend((0..len).map(|_| rng.next_u64() as u8));
            }
            // a valid command with 1–4 flipped bits
            1 => {
                buf.extend_from_slice(&good);
                for _ in 0..1 + rng.next_u64() % 4 {
                    let bit = (rng.next_u64() % (8 * buf.len() as u64)) as usize;
                    buf[bit / 8] ^= 1 << (bit % 8);
                }
            }
            // truncated
            2 => {
                let len = (rng.next_u64() % good.len() as u64) as usize;
                buf.extend_from_slice(&good[..len]);
            }
            // a random byte overwritten, or bytes appended
            _ => {
                buf.extend_from_slice(&good);
                if rng.next_u64().is_multiple_of(2) {
                    let at = (rng.next_u64() % buf.len() as u64) as usize;
                    let old = buf[at];
                    buf[at] = old.wrapping_add(1 + (rng.next_u64() % 255) as u8);
                } else {
                    buf.extend((0..1 + rng.next_u64() % 8).map(|_| rng.next_u64() as u8));
                }
            }
        }
        // flips that cancel out give back the valid message: not a fuzz case
        if buf == good {
            unchanged += 1;
            continue;
        }
        let out = c.on_command(&buf, Instant::now());
        assert!(
            matches!(out, CommandOutcome::Rejected(Rejection::Message(_))),
            "trial {i}: {out:?}"
        );
    }
    let k = *c.counters();
    assert_eq!(k.commands_applied, 0);
    assert_eq!(k.commands_received, trials - unchanged);
    assert_eq!(k.rejected(), trials - unchanged);
    assert!(unchanged < 100);
    eprintln!(
        "fuzz: {trials} messages, corrupt {} size {} non-finite {}, applied 0",
        k.rejected_corrupt, k.rejected_size, k.rejected_non_finite
    );
    // the good one still passes
    assert_eq!(c.on_command(&good, Instant::now()), CommandOutcome::Applied);
}

#[test]
fn each_rejection_is_named_and_counted() {
    let mut c = core(LoopMode::Lockstep);
    let _ = c.state_message().unwrap();
    let cur = c.last_state_seq();
    let now = Instant::now();
    // wrong size
    assert!(matches!(
        c.on_command(&command(1, cur, &[1.0, 2.0]), now),
        CommandOutcome::Rejected(Rejection::Message(MsgError::Size {
            field: "u",
            found: 2,
            expected: 3
        }))
    ));
    // non-finite
    assert!(matches!(
        c.on_command(&command(2, cur, &[1.0, f64::NAN, 0.0]), now),
        CommandOutcome::Rejected(Rejection::Message(MsgError::NonFinite {
            field: "u",
            index: 1,
            ..
        }))
    ));
    // oversized
    let big = vec![0u8; MAX_MESSAGE + 1];
    assert!(matches!(
        c.on_command(&big, now),
        CommandOutcome::Rejected(Rejection::Message(MsgError::Oversized { .. }))
    ));
    // another schema version (with a valid CRC)
    let mut h = Header::new(Kind::Command, 3, 0, cur, 0.0, 0);
    h.version = 99;
    let mut buf = [0u8; MAX_MESSAGE];
    let n = msg::encode_command(&h, &[0.0; 3], &mut buf).unwrap();
    assert!(matches!(
        c.on_command(&buf[..n], now),
        CommandOutcome::Rejected(Rejection::Message(MsgError::Version { found: 99, .. }))
    ));
    // a state where a command is due
    let s = c.state_message().unwrap().to_vec();
    assert!(matches!(
        c.on_command(&s, now),
        CommandOutcome::Rejected(Rejection::Message(MsgError::WrongKind { .. }))
    ));
    let cur = c.last_state_seq();
    // stale (answers an older state) in lockstep
    assert!(matches!(
        c.on_command(&command(4, cur - 1, &[0.0; 3]), now),
        CommandOutcome::Rejected(Rejection::Stale { .. })
    ));
    // valid
    assert_eq!(
        c.on_command(&command(5, cur, &[0.5; 3]), now),
        CommandOutcome::Applied
    );
    // replayed / out of order
    assert!(matches!(
        c.on_command(&command(5, cur, &[0.5; 3]), now),
        CommandOutcome::Rejected(Rejection::OutOfOrder { seq: 5, last: 5 })
    ));
    let k = c.counters();
    assert_eq!(
        (
            k.rejected_size,
            k.rejected_non_finite,
            k.rejected_corrupt,
            k.rejected_stale,
            k.rejected_out_of_order
        ),
        (1, 1, 3, 1, 1)
    );
    assert_eq!(k.commands_applied, 1);
}

#[test]
fn real_time_staleness_allows_max_age_periods() {
    let mut c = core(LoopMode::RealTime);
    for _ in 0..5 {
        let _ = c.state_message().unwrap();
    }
    let cur = c.last_state_seq();
    let now = Instant::now();
    assert_eq!(
        c.on_command(&command(1, cur - 2, &[0.0; 3]), now),
        CommandOutcome::Applied
    );
    assert!(matches!(
        c.on_command(&command(2, cur - 3, &[0.0; 3]), now),
        CommandOutcome::Rejected(Rejection::Stale { .. })
    ));
    // answering a state not yet published
    assert!(matches!(
        c.on_command(&command(3, cur + 1, &[0.0; 3]), now),
        CommandOutcome::Rejected(Rejection::Stale { .. })
    ));
}

#[test]
fn status_round_trips() {
    let mut c = core(LoopMode::RealTime);
    let bytes = c.status_message().unwrap().to_vec();
    let (h, s) = msg::decode_status(&bytes).unwrap();
    assert_eq!(h.kind, Kind::Status);
    assert_eq!(s, c.status());
    let mut bad = bytes.clone();
    bad[3] ^= 0x10;
    assert!(msg::decode_status(&bad).is_err());
}

/// A fault shows on every state published while faulted (FLAG_FAULTED),
/// the first applied command's step is recorded, and a re-arm starts a new
/// command stream: a restarted controller's seq 1 is taken.
#[test]
fn faulted_states_are_flagged_and_a_rearm_takes_a_new_controller() {
    let mut c = core(LoopMode::RealTime);
    let flags = |c: &mut PlantCore<Simulated<UnitMasses>>| {
        msg::peek_header(c.state_message().unwrap()).unwrap().flags
    };
    assert_eq!(flags(&mut c) & msg::FLAG_FAULTED, 0);
    let now = Instant::now();
    let cur = c.last_state_seq();
    assert_eq!(
        c.on_command(&command(40, cur, &[0.1; 3]), now),
        CommandOutcome::Applied
    );
    assert_eq!(c.counters().first_command_step, Some(0));
    c.trip(msg::FaultKind::Deadline, now);
    for _ in 0..3 {
        assert_ne!(flags(&mut c) & msg::FLAG_FAULTED, 0);
    }
    let (_, st) = msg::decode_status(c.status_message().unwrap()).unwrap();
    assert_eq!(st.state, msg::NodeState::Faulted);
    assert_eq!(st.fault.unwrap().kind, msg::FaultKind::Deadline);
    let mut buf = [0u8; 64];
    let n = msg::encode_arm(&Header::new(Kind::Arm, 1, 0, 0, 0.0, 0), &mut buf).unwrap();
    assert!(c.on_arm(&buf[..n]).unwrap());
    assert_eq!(flags(&mut c) & msg::FLAG_FAULTED, 0);
    let cur = c.last_state_seq();
    assert_eq!(
        c.on_command(&command(1, cur, &[0.2; 3]), now),
        CommandOutcome::Applied
    );
    assert_eq!(c.counters().rejected_out_of_order, 0);
}

/// A controller whose state goes non-finite (`nan_state`) or whose law
/// returns a non-finite command: its refusal is a valid command message
/// with the refuse flag, which the plant takes as a refusal — not an empty
/// message counted as corrupt (issue 18's `rejected_corrupt: 1` on
/// loopback), not a non-finite one rejected before the flag is read.
#[test]
fn a_failing_controller_refuses_with_a_valid_message() {
    use shri_core::{ControlError, Controller, Reference};
    struct Failing {
        nan_state: bool,
    }
    impl Controller for Failing {
        fn n_states(&self) -> usize {
            1
        }
        fn n_outputs(&self) -> usize {
            3
        }
        fn output(
            &mut self,
            _t: f64,
            xi: &[f64],
            _y: &[f64],
            _r: &Reference,
            u: &mut [f64],
        ) -> Result<(), ControlError> {
            u.fill(if self.nan_state { xi[0] } else { f64::NAN });
            Ok(())
        }
        fn derivative(&mut self, _: f64, _: &[f64], _: &[f64], _: &Reference, dxi: &mut [f64]) {
            dxi[0] = if self.nan_state { f64::NAN } else { 0.0 };
        }
    }
    for nan_state in [true, false] {
        let mut plant = core(LoopMode::RealTime);
        let mut ctl = shri_bridge_zenoh::ControllerCore::new(
            Failing { nan_state },
            shri_bridge_zenoh::bench::Sines { n: 3 },
            vec![0.0],
            1e-3,
            6,
            6,
        )
        .unwrap();
        let now = Instant::now();
        let mut outcome = None;
        for _ in 0..2 {
            let state = plant.state_message().unwrap().to_vec();
            match ctl.on_state(&state, &mut |_| {}) {
                Ok(shri_bridge_zenoh::StateOutcome::Command { len, .. }) => {
                    let bytes = ctl.command_bytes(len).to_vec();
                    assert_eq!(plant.on_command(&bytes, now), CommandOutcome::Applied);
                    plant.advance_period().unwrap();
                }
                Ok(other) => panic!("{other:?}"),
                Err(e) => {
                    let bytes = ctl.command_bytes(ctl.refusal()).to_vec();
                    outcome = Some((e.to_string(), plant.on_command(&bytes, now)));
                    break;
                }
            }
        }
        let (err, o) = outcome.expect("the controller refused");
        assert!(
            err.contains("not finite") || err.contains("non-finite"),
            "{err}"
        );
        assert_eq!(o, CommandOutcome::Refused, "nan_state {nan_state}: {err}");
        let k = plant.counters();
        assert_eq!((k.rejected(), k.refusals, k.faults), (0, 1, 1), "{k:?}");
    }
}
