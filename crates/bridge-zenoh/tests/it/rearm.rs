//! Automatic re-arm (`PlantConfig::auto_rearm`): after a watchdog fault
//! the plant runs again once M periods in a row were answered in time;
//! a controller waiting for the re-arm answers from its frozen state
//! meanwhile. A refusal still needs an explicit re-arm.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use shri_bridge_zenoh::bench::{PidController, Sines, UnitMasses};
use shri_bridge_zenoh::msg::{
    self, FLAG_FAULTED, FLAG_REARMING, FLAG_REFUSE, FaultKind, Header, Kind, MAX_MESSAGE, NodeState,
};
use shri_bridge_zenoh::{
    ControllerCore, ControllerOptions, LoopMode, PlantConfig, PlantCore, Simulated, StateOutcome,
    run_controller, run_plant,
};

use crate::common::{self, SERIAL};
use crate::faults::{controller, plant};

type Plant = PlantCore<Simulated<UnitMasses>>;
type Ctl = ControllerCore<PidController, Sines>;

/// One real-time period without a transport: the state published, answered
/// (a faulted plant's state by a probe) if `answer`, the tick. Returns the
/// state's flags.
fn period(p: &mut Plant, c: &mut Ctl, answer: bool) -> u8 {
    let state = p.state_message().unwrap().to_vec();
    let flags = msg::peek_header(&state).unwrap().flags;
    if answer {
        let len = if flags & FLAG_FAULTED != 0 {
            c.probe(&state).unwrap()
        } else {
            match c.on_state(&state, &mut |_| {}).unwrap() {
                StateOutcome::Command { len, .. } => Some(len),
                other => panic!("{other:?}"),
            }
        };
        let cmd = c.command_bytes(len.expect("answered")).to_vec();
        p.on_command(&cmd, Instant::now());
    }
    p.tick(false).unwrap();
    flags
}

/// A new state, answered by a refusal (the controller's seq far ahead).
fn refuse(p: &mut Plant) -> shri_bridge_zenoh::CommandOutcome {
    let answers = msg::peek_header(p.state_message().unwrap()).unwrap().seq;
    let mut buf = [0u8; MAX_MESSAGE];
    let h = Header::new(
        Kind::Command,
        1_000,
        p.step(),
        answers,
        p.time(),
        FLAG_REFUSE,
    );
    let n = msg::encode_command(&h, &[0.0; 2], &mut buf).unwrap();
    p.on_command(&buf[..n], Instant::now())
}

/// Faulted by the refusal, and no periods answered in time re-arm it.
fn stays_refused(p: &mut Plant, c: &mut Ctl) {
    assert_eq!(
        p.fault().map(|f| f.kind),
        Some(FaultKind::ControllerRefused)
    );
    assert!(!p.rearming());
    for _ in 0..5 {
        let flags = period(p, c, true);
        assert_eq!(flags & (FLAG_FAULTED | FLAG_REARMING), FLAG_FAULTED);
    }
    assert_eq!(p.node_state(), NodeState::Faulted);
}

fn trip_watchdog(p: &mut Plant) {
    assert!(p.check_watchdog(Instant::now() + Duration::from_secs(1)));
    let t = p.time();
    p.apply_now(t).unwrap();
}

#[test]
fn the_plant_re_arms_itself_after_m_periods_answered_in_a_row() {
    let mut cfg = PlantConfig::new(LoopMode::RealTime, 1e-3, 1);
    cfg.duration = Some(1.0);
    cfg.auto_rearm = Some(3);
    let (mut p, mut c) = (plant(cfg), controller(1e-3));
    for _ in 0..5 {
        assert_eq!(period(&mut p, &mut c, true) & FLAG_FAULTED, 0);
    }
    trip_watchdog(&mut p);
    assert!(p.rearming());
    // two answered, one missed: the streak starts again
    for answer in [true, true, false, true, true] {
        let flags = period(&mut p, &mut c, answer);
        assert_eq!(
            flags & (FLAG_FAULTED | FLAG_REARMING),
            FLAG_FAULTED | FLAG_REARMING
        );
        assert_eq!(p.node_state(), NodeState::Faulted);
    }
    // the third in a row re-arms, on the newest command
    period(&mut p, &mut c, true);
    assert_eq!(p.node_state(), NodeState::Running);
    assert_eq!((p.auto_rearms(), p.counters().rearms), (1, 1));
    assert_eq!(period(&mut p, &mut c, true) & FLAG_FAULTED, 0);
    assert_eq!(c.counters().probes, 5);
    // the watchdog counts from that command: a later silence faults again
    trip_watchdog(&mut p);
    assert_eq!(p.counters().faults, 2);
}

#[test]
fn a_refusal_is_not_re_armed_automatically() {
    let mut cfg = PlantConfig::new(LoopMode::RealTime, 1e-3, 1);
    cfg.duration = Some(1.0);
    cfg.auto_rearm = Some(1);
    let (mut p, mut c) = (plant(cfg), controller(1e-3));
    period(&mut p, &mut c, true);
    refuse(&mut p);
    stays_refused(&mut p, &mut c);
    assert_eq!(p.auto_rearms(), 0);
}

/// A refusal while the plant re-arms itself: the fault becomes the
/// refusal, the states lose FLAG_REARMING at once, and no number of
/// periods answered in time re-arms it.
#[test]
fn a_refusal_while_re_arming_needs_an_explicit_re_arm() {
    let mut cfg = PlantConfig::new(LoopMode::RealTime, 1e-3, 1);
    cfg.duration = Some(1.0);
    cfg.auto_rearm = Some(3);
    let (mut p, mut c) = (plant(cfg), controller(1e-3));
    period(&mut p, &mut c, true);
    trip_watchdog(&mut p);
    period(&mut p, &mut c, true);
    assert!(p.rearming());
    assert_eq!(refuse(&mut p), shri_bridge_zenoh::CommandOutcome::Ignored);
    stays_refused(&mut p, &mut c);
    assert_eq!((p.auto_rearms(), p.counters().faults), (0, 1));
}

#[test]
fn auto_rearm_is_checked() {
    let base = |mode, m| {
        let mut cfg = PlantConfig::new(mode, 1e-3, 1);
        cfg.auto_rearm = Some(m);
        cfg.validate(4, 2)
    };
    assert!(base(LoopMode::RealTime, 10).is_ok());
    for (mode, m) in [
        (LoopMode::RealTime, 0),
        (LoopMode::RealTime, 2_000_000),
        (LoopMode::Lockstep, 10),
    ] {
        let e = base(mode, m).unwrap_err().to_string();
        assert!(e.contains("auto_rearm"), "{e}");
    }
}

/// Over zenoh: commands withheld (20 in a row, from the 41st) fault the
/// plant after its 50 ms deadline; the controller, waiting for the re-arm,
/// answers the faulted states from its frozen ξ; once commands get through
/// again the plant re-arms itself after 5 periods answered in time, tells
/// it on the status key, and the run completes. ξ stood still across the
/// fault.
#[test]
fn a_transient_loss_of_commands_faults_and_re_arms_by_itself() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.01; // 100 Hz
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    cfg.duration = Some(6.0);
    cfg.deadline = Some(0.05);
    cfg.auto_rearm = Some(5);
    let mut core = plant(cfg);
    let (sa, sb, keys, _) = common::pair("autorearm");
    let stop = Arc::new(AtomicBool::new(false));
    let (report, (ctl_report, ctl, rows)) = std::thread::scope(|s| {
        let (keys_c, sb) = (keys.clone(), &sb);
        let ctl = s.spawn(move || {
            let opts = ControllerOptions {
                lockstep: false,
                wait_rearm: true,
                ..ControllerOptions::default()
            };
            let mut rows: Vec<(u64, Vec<f64>)> = Vec::new();
            let (c, r) = run_controller(
                sb,
                &keys_c,
                controller(period),
                opts,
                None,
                &mut |row| rows.push((row.step, row.xi.to_vec())),
                Some(Box::new(|seq| (41..=60).contains(&seq))),
            );
            (r, *c.counters(), rows)
        });
        let r = run_plant(&sa, &keys, &mut core, Some(stop.clone()));
        (r, ctl.join().unwrap())
    });
    let report = report.unwrap();
    let st = report.status;
    eprintln!(
        "auto re-arm: plant {:?}, auto re-arms {}; controller {ctl:?}",
        st.counters, report.auto_rearms
    );
    let f = st.fault.expect("a fault was latched");
    assert_eq!(f.kind, FaultKind::Deadline);
    // the withheld commands' fault, and any a stall of a loaded machine
    // adds: each re-armed by the plant itself, each seen by the controller
    let c = st.counters;
    assert!(c.faults >= 1, "{c:?}");
    assert_eq!(
        (c.rearms, report.auto_rearms),
        (c.faults, c.faults),
        "{c:?}"
    );
    assert_eq!(st.state, NodeState::Finished);
    let r = ctl_report.expect("the controller carried on to the end");
    assert!(r.finished);
    assert_eq!(
        (ctl.plant_faults, ctl.plant_rearms),
        (c.faults, c.rearms),
        "{ctl:?}"
    );
    assert!(ctl.probes >= 5, "{ctl:?}");
    let gap = rows
        .windows(2)
        .max_by_key(|w| w[1].0 - w[0].0)
        .expect("rows on both sides");
    assert!(gap[1].0 - gap[0].0 >= 5, "a gap of the fault's length");
    assert_eq!(gap[0].1, gap[1].1, "ξ frozen across the fault");
}
