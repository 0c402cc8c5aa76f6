//! Encoding into and decoding from caller buffers allocates nothing (the
//! `msg` module docs): every message kind, header, payload and CRC-32
//! trailer, counted by a global allocator.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_bridge_zenoh::msg::{
    self, Counters, FaultInfo, FaultKind, Header, Kind, MAX_MESSAGE, NodeState, Status,
};
use shri_core::testing::allocations;

#[test]
fn encoding_and_decoding_allocate_nothing() {
    let mut buf = [0u8; MAX_MESSAGE];
    let y = [1.0, -2.5, 0.125];
    let telemetry = [0.5, 3.0, -0.25, 1e-300, 7.0, -8.0];
    let u = [0.75, -1.5, 2.0];
    let status = Status {
        state: NodeState::Faulted,
        fault: Some(FaultInfo {
            kind: FaultKind::Deadline,
            step: 12,
            t: 0.012,
            since_last_command_ns: 5_000_000,
        }),
        counters: Counters {
            states_published: 13,
            commands_applied: 11,
            ..Counters::default()
        },
    };
    let (mut y2, mut telemetry2, mut u2) = ([0.0; 3], [0.0; 6], [0.0; 3]);
    let n = allocations(|| {
        let h = Header::new(Kind::State, 13, 12, 0, 0.012, 0);
        let len = msg::encode_state(&h, &y, &telemetry, &mut buf).unwrap();
        assert_eq!(msg::peek_header(&buf[..len]).unwrap(), h);
        assert_eq!(
            msg::decode_state(&buf[..len], &mut y2, &mut telemetry2).unwrap(),
            h
        );

        let h = Header::new(Kind::Command, 12, 12, 13, 0.012, 0);
        let len = msg::encode_command(&h, &u, &mut buf).unwrap();
        assert_eq!(msg::decode_command(&buf[..len], &mut u2).unwrap(), h);

        let h = Header::new(Kind::Arm, 14, 0, 0, 0.0, 0);
        let len = msg::encode_arm(&h, &mut buf).unwrap();
        assert_eq!(msg::decode_arm(&buf[..len]).unwrap(), h);

        let h = Header::new(Kind::Status, 3, 12, 0, 0.012, 0);
        let len = msg::encode_status(&h, &status, &mut buf).unwrap();
        assert_eq!(msg::decode_status(&buf[..len]).unwrap(), (h, status));
    });
    assert_eq!(n, 0, "{n} allocations");
    assert_eq!((y2, telemetry2, u2), (y, telemetry, u));
}

/// The real-time plant's per-period work — a command validated (its round
/// trip counted), the tick (hold, latch, late counts, tick lateness), the
/// next state encoded — and the controller's answer allocate nothing after
/// the first period.
#[test]
fn a_real_time_period_allocates_nothing() {
    use shri_bridge_zenoh::bench::{PidController, Sines, UnitMasses};
    use shri_bridge_zenoh::{
        CommandOutcome, ControllerCore, LoopMode, PlantConfig, PlantCore, Simulated, StateOutcome,
    };
    use std::time::{Duration, Instant};

    let n = 2;
    let mut cfg = PlantConfig::new(LoopMode::RealTime, 1e-3, 4);
    cfg.duration = Some(1.0);
    let mut plant = PlantCore::new(
        Simulated::new(UnitMasses { n, stiffness: 2.0 }, vec![0.1; 2 * n], 4).unwrap(),
        cfg,
    )
    .unwrap();
    let pid = PidController {
        n,
        kp: 30.0,
        kd: 9.0,
        ki: 5.0,
    };
    let mut ctrl = ControllerCore::new(pid, Sines { n }, vec![0.0; n], 1e-3, 2 * n, 2 * n).unwrap();
    let mut cmd = [0u8; MAX_MESSAGE];
    let mut period = |plant: &mut PlantCore<_>, ctrl: &mut ControllerCore<_, _>| {
        let state = plant.state_message().unwrap();
        let len = match ctrl.on_state(state, &mut |_| {}).unwrap() {
            StateOutcome::Command { len, .. } => len,
            other => panic!("{other:?}"),
        };
        cmd[..len].copy_from_slice(ctrl.command_bytes(len));
        let outcome = plant.on_command(&cmd[..len], Instant::now());
        assert_eq!(outcome, CommandOutcome::Applied);
        plant.record_tick_lateness(Duration::from_micros(3));
        plant.tick(false).unwrap();
    };
    period(&mut plant, &mut ctrl);
    let n_alloc = allocations(|| {
        for _ in 0..100 {
            period(&mut plant, &mut ctrl);
        }
    });
    assert_eq!(n_alloc, 0, "{n_alloc} allocations in 100 periods");
    let t = plant.timing();
    assert_eq!((t.round_trip.count(), t.tick_lateness.count()), (100, 101));
    assert_eq!(plant.counters().commands_applied, 101);
}
