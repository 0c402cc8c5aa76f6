//! Faults over loopback: a frozen controller trips the watchdog (safe action,
//! status, explicit re-arm), a lost plant stops the controller, dropped
//! commands are survived and counted.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use shri_bridge_zenoh::bench::{PidController, Sines, UnitMasses};
use shri_bridge_zenoh::msg::{self, FaultKind, NodeState};
use shri_bridge_zenoh::{
    ControllerCore, ControllerOptions, Error, LoopMode, PlantConfig, PlantCore, SafeAction,
    Simulated, run_controller, run_plant, send_arm,
};
use zenoh::Wait;

const N: usize = 2;

/// One test at a time: they measure wall-clock deadlines.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn controller(period: f64) -> ControllerCore<PidController, Sines> {
    ControllerCore::new(
        PidController {
            n: N,
            kp: 20.0,
            kd: 8.0,
            ki: 1.0,
        },
        Sines { n: N },
        vec![0.0; N],
        period,
        2 * N,
        2 * N,
    )
    .unwrap()
}

fn plant(cfg: PlantConfig) -> PlantCore<Simulated<UnitMasses>> {
    PlantCore::new(
        Simulated::new(
            UnitMasses {
                n: N,
                stiffness: 1.0,
            },
            vec![0.0; 2 * N],
            1,
        )
        .unwrap(),
        cfg,
    )
    .unwrap()
}

/// The controller freezes (stops sending) mid-run: the plant applies its
/// safe action within the deadline plus scheduling, reports the fault,
/// ignores nothing-but-valid commands until re-armed, then runs again.
#[test]
fn frozen_controller_trips_the_watchdog_and_rearm_resumes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.01; // 100 Hz; deadline two periods = 20 ms
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    cfg.duration = Some(2.5);
    cfg.safe_action = SafeAction::Damping {
        velocity_offset: N,
        gains: vec![5.0; N],
    };
    let deadline = cfg.deadline();
    let mut core = plant(cfg);
    let (sa, sb, keys, _) = common::pair("freeze");
    let frozen = Arc::new(AtomicBool::new(false));
    let stop = Arc::new(AtomicBool::new(false));
    let faults_seen = Arc::new(AtomicU64::new(0));
    let (report, rearmed_at) = std::thread::scope(|s| {
        let (keys_c, frozen_c, stop_c, sb) = (keys.clone(), frozen.clone(), stop.clone(), &sb);
        let ctl = s.spawn(move || {
            let mut c = controller(period);
            let opts = ControllerOptions {
                lockstep: false,
                ..ControllerOptions::default()
            };
            run_controller(
                sb,
                &keys_c,
                &mut c,
                opts,
                Some(stop_c),
                &mut |_| {},
                &mut |_| frozen_c.load(Ordering::Relaxed),
            )
        });
        // the test's own view of the status key
        let (keys_w, frozen_w, faults_w) = (keys.clone(), frozen.clone(), faults_seen.clone());
        let watcher = s.spawn(move || {
            let sub = sb.declare_subscriber(keys_w.status()).wait().unwrap();
            std::thread::sleep(Duration::from_millis(700));
            frozen_w.store(true, Ordering::Relaxed);
            let t_freeze = Instant::now();
            // wait for the fault on status (bounded)
            while t_freeze.elapsed() < Duration::from_secs(1) {
                if let Ok(Some(smp)) = sub.recv_timeout(Duration::from_millis(50))
                    && let Ok((_, st)) = msg::decode_status(&smp.payload().to_bytes())
                    && st.state == NodeState::Faulted
                {
                    faults_w.fetch_add(1, Ordering::Relaxed);
                    break;
                }
            }
            // commands resume, but only a re-arm lets them in
            frozen_w.store(false, Ordering::Relaxed);
            std::thread::sleep(Duration::from_millis(200));
            send_arm(sb, &keys_w, 1).unwrap();
            Instant::now()
        });
        let r = run_plant(&sa, &keys, &mut core, None);
        stop.store(true, Ordering::Relaxed);
        let _ = ctl.join().unwrap();
        (r, watcher.join().unwrap())
    });
    let _ = rearmed_at;
    let st = report.unwrap().status;
    let f = st.fault.expect("a fault was latched");
    let reaction = Duration::from_nanos(f.since_last_command_ns);
    eprintln!(
        "frozen controller: fault {:?} at t = {:.3} s, {:?} after the last valid command \
         (deadline {deadline:?}, period {period} s); counters {:?}",
        f.kind, f.t, reaction, st.counters
    );
    assert_eq!(f.kind, FaultKind::Deadline);
    assert_eq!(
        faults_seen.load(Ordering::Relaxed),
        1,
        "fault published on status"
    );
    assert!(reaction >= deadline, "{reaction:?}");
    assert!(
        reaction <= deadline + Duration::from_secs_f64(2.0 * period),
        "safe action {reaction:?} after the last command"
    );
    assert_eq!(st.counters.faults, 1);
    assert_eq!(st.counters.rearms, 1);
    // commands sent during the 200 ms between unfreezing and re-arming were ignored
    assert!(st.counters.ignored_while_faulted > 5, "{:?}", st.counters);
    assert!(f.t >= 0.69, "the fault follows the freeze: {f:?}");
    assert_eq!(st.state, NodeState::Finished);
    assert_eq!(st.counters.rejected_corrupt + st.counters.rejected_size, 0);
}

/// The plant goes away: the controller stops within its timeout and says so.
#[test]
fn controller_stops_when_the_plant_is_lost() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.002;
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    cfg.duration = Some(1.0);
    let mut core = plant(cfg);
    let (sa, sb, keys, _) = common::pair("lost");
    let timeout = Duration::from_millis(200);
    let (p, c, lost_after) = std::thread::scope(|s| {
        let (keys_c, sb) = (keys.clone(), &sb);
        let ctl = s.spawn(move || {
            let mut c = controller(period);
            let opts = ControllerOptions {
                lockstep: false,
                plant_timeout: timeout,
                ..ControllerOptions::default()
            };
            let r = run_controller(sb, &keys_c, &mut c, opts, None, &mut |_| {}, &mut |_| false);
            (r, Instant::now())
        });
        let p = run_plant(&sa, &keys, &mut core, None);
        let ended = Instant::now();
        drop(sa);
        let (c, at) = ctl.join().unwrap();
        (p, c, at.duration_since(ended))
    });
    let p = p.unwrap();
    // the loop ran (how many of the 500 periods got a command depends on how
    // long the sessions take to connect on a loaded machine, so only > 0)
    assert!(p.status.counters.commands_applied > 0);
    match c {
        Err(Error::PlantLost { last_step, .. }) => {
            eprintln!(
                "plant lost: controller stopped {lost_after:?} after the plant, last step {last_step:?}"
            );
            assert!(last_step.is_some());
            assert!(
                lost_after < timeout + Duration::from_millis(200),
                "{lost_after:?}"
            );
        }
        other => panic!("expected PlantLost, got {other:?}"),
    }
}

/// 10 % of the commands dropped at random in real time: the loop goes on
/// holding the last command (deadline 10 periods here, since two drops in a
/// row already leave a three-period gap), and the drops show up as late
/// periods.
#[test]
fn random_command_drops_are_survived_and_counted() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.002;
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    cfg.duration = Some(2.0);
    cfg.deadline = Some(10.0 * period);
    let mut core = plant(cfg);
    let (sa, sb, keys, _) = common::pair("drops");
    let dropped = AtomicU64::new(0);
    let stop = Arc::new(AtomicBool::new(false));
    let p = std::thread::scope(|s| {
        let (keys_c, sb, stop_c, dropped) = (keys.clone(), &sb, stop.clone(), &dropped);
        let ctl = s.spawn(move || {
            let mut c = controller(period);
            let mut rng = shri_core::rng::SplitMix64::new(3);
            let opts = ControllerOptions {
                lockstep: false,
                ..ControllerOptions::default()
            };
            run_controller(
                sb,
                &keys_c,
                &mut c,
                opts,
                Some(stop_c),
                &mut |_| {},
                &mut |_| {
                    let d = rng.uniform() < 0.1;
                    if d {
                        dropped.fetch_add(1, Ordering::Relaxed);
                    }
                    d
                },
            )
        });
        let p = run_plant(&sa, &keys, &mut core, None);
        stop.store(true, Ordering::Relaxed);
        let _ = ctl.join().unwrap();
        p
    });
    let st = p.unwrap().status;
    let d = dropped.load(Ordering::Relaxed);
    eprintln!(
        "drops: {d} of {} commands dropped; plant {:?}",
        d + st.counters.commands_applied,
        st.counters
    );
    assert_eq!(st.counters.faults, 0, "{:?}", st.fault);
    assert!(d > 50, "{d}");
    assert!(
        st.counters.late_periods >= d / 2,
        "drops appear as late periods"
    );
    assert!(st.counters.commands_applied > 700);
}

/// Lockstep with 10 % of the commands lost: the plant publishes the state
/// again, the controller answers with the same command, and the trace is
/// exactly that of the run without losses.
#[test]
fn lockstep_with_lost_commands_gives_the_same_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 1e-3;
    let run = |drop_rate: f64| {
        let mut cfg = PlantConfig::new(LoopMode::Lockstep, period, 1);
        cfg.duration = Some(0.5);
        cfg.retry = Some(0.002);
        let mut core = plant(cfg);
        let (sa, sb, keys, _) = common::pair("lslost");
        let mut rows = Vec::new();
        let mut dropped = 0u64;
        let p = std::thread::scope(|s| {
            let (keys_c, sb, rows, dropped) = (keys.clone(), &sb, &mut rows, &mut dropped);
            let ctl = s.spawn(move || {
                let mut c = controller(period);
                let mut rng = shri_core::rng::SplitMix64::new(11);
                run_controller(
                    sb,
                    &keys_c,
                    &mut c,
                    ControllerOptions::default(),
                    None,
                    &mut |r| rows.push((r.t, r.telemetry.to_vec(), r.u.to_vec())),
                    &mut |_| {
                        let d = rng.uniform() < drop_rate;
                        *dropped += u64::from(d);
                        d
                    },
                )
            });
            let p = run_plant(&sa, &keys, &mut core, None);
            ctl.join().unwrap().unwrap();
            p.unwrap()
        });
        (rows, dropped, p.status.counters)
    };
    let (clean, _, _) = run(0.0);
    let (lossy, dropped, counters) = run(0.1);
    eprintln!(
        "lockstep with losses: {dropped} commands dropped, {} retries",
        counters.retries
    );
    assert!(dropped > 20);
    assert!(counters.retries >= dropped);
    assert_eq!(counters.faults, 0);
    assert_eq!(clean, lossy);
}
