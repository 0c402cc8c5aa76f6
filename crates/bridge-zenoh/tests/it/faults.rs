//! Faults over loopback: a frozen controller trips the watchdog (safe action,
//! status, explicit re-arm), a lost plant stops the controller, dropped
//! commands are survived and counted.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use shri_bridge_zenoh::bench::{PidController, Sines, UnitMasses};
use shri_bridge_zenoh::msg::{self, FaultKind, NodeState};
use shri_bridge_zenoh::{
    ControllerCore, ControllerOptions, Error, Hardware, HardwareError, LoopMode, PlantConfig,
    PlantCore, Real, SafeAction, Simulated, run_controller, run_plant, send_arm,
};
use zenoh::Wait;

const N: usize = 2;

/// One test at a time: they measure wall-clock deadlines.
use crate::common::SERIAL;

pub(crate) fn controller(period: f64) -> ControllerCore<PidController, Sines> {
    controller_with_telemetry(period, 2 * N)
}

/// The PID controller for a plant publishing `n_telemetry` telemetry
/// entries (a simulated plant its state, hardware none).
fn controller_with_telemetry(
    period: f64,
    n_telemetry: usize,
) -> ControllerCore<PidController, Sines> {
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
        n_telemetry,
    )
    .unwrap()
}

pub(crate) fn plant(cfg: PlantConfig) -> PlantCore<Simulated<UnitMasses>> {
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

/// Runs a controller node in real time until `stop` or the plant's final
/// sample, withholding the commands for which `withhold` says so; on a
/// plant fault it stops, or waits for the re-arm with `wait_rearm`.
fn real_time<C, R>(
    session: &zenoh::Session,
    keys: &shri_bridge_zenoh::Keys,
    core: ControllerCore<C, R>,
    stop: Arc<AtomicBool>,
    wait_rearm: bool,
    withhold: impl FnMut(u64) -> bool + Send + 'static,
) -> Result<shri_bridge_zenoh::ControllerReport, Error>
where
    C: shri_core::Controller + Send + 'static,
    R: shri_core::ReferenceSource + Send + 'static,
{
    let opts = ControllerOptions {
        lockstep: false,
        wait_rearm,
        ..ControllerOptions::default()
    };
    let hook: shri_bridge_zenoh::DropHook = Box::new(withhold);
    run_controller(
        session,
        keys,
        core,
        opts,
        Some(stop),
        &mut |_| {},
        Some(hook),
    )
    .1
}

/// The controller freezes (stops sending) mid-run: the plant applies its
/// safe action within the deadline (here 100 ms) plus at most one period
/// of detection delay, reports the fault; the controller (told to wait for
/// the re-arm) sees it, stops commanding and freezes its state, and after
/// the re-arm both run again (for half a second: then the plant is
/// stopped).
#[test]
fn frozen_controller_trips_the_watchdog_and_rearm_resumes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.01; // 100 Hz
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    // at most 8 s from the plant's start (a slow connect still leaves the
    // freeze, the fault, the re-arm and a resumed run), stopped 500 ms
    // after the re-arm; a 100 ms deadline (ten periods) keeps a loaded
    // machine's hiccups from faulting outside the freeze (the two-period
    // default is tested by the tests below). With a 50 ms deadline and a
    // fixed 8 s run, two `yes` CPU hogs gave a second Deadline fault 6 s
    // after the re-arm in 1 run of 1 (a 50 ms stall of the controller)
    cfg.duration = Some(8.0);
    cfg.deadline = Some(0.1);
    cfg.safe_action = SafeAction::Damping {
        velocity_offset: N,
        gains: vec![5.0; N],
    };
    let deadline = cfg.deadline();
    let mut core = plant(cfg);
    let (sa, sb, keys, _) = common::pair("freeze");
    // 0: commanding; 1: frozen (from the 41st command on, not from a
    // wall-clock instant that includes start-up); 2: released
    let phase = Arc::new(std::sync::atomic::AtomicU8::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let faults_seen = Arc::new(AtomicU64::new(0));
    let plant_stop = Arc::new(AtomicBool::new(false));
    let (report, rearmed_at) = std::thread::scope(|s| {
        let (keys_c, phase_c, stop_c, sb) = (keys.clone(), phase.clone(), stop.clone(), &sb);
        let ctl = s.spawn(move || {
            let c = controller(period);
            let mut rows: Vec<(u64, Vec<f64>)> = Vec::new();
            let opts = ControllerOptions {
                lockstep: false,
                wait_rearm: true,
                ..ControllerOptions::default()
            };
            let (c, r) = run_controller(
                sb,
                &keys_c,
                c,
                opts,
                Some(stop_c),
                &mut |row| rows.push((row.step, row.xi.to_vec())),
                Some(Box::new(move |seq| {
                    if seq > 40 {
                        let _ =
                            phase_c.compare_exchange(0, 1, Ordering::Relaxed, Ordering::Relaxed);
                    }
                    phase_c.load(Ordering::Relaxed) == 1
                })),
            );
            (r, *c.counters(), rows)
        });
        // the test's own view of the status key
        let (keys_w, phase_w, faults_w, plant_stop_w) = (
            keys.clone(),
            phase.clone(),
            faults_seen.clone(),
            plant_stop.clone(),
        );
        let watcher = s.spawn(move || {
            let sub = sb.declare_subscriber(keys_w.status()).wait().unwrap();
            let t_start = Instant::now();
            // wait for the fault on status (bounded)
            while t_start.elapsed() < Duration::from_secs(10) {
                if let Ok(Some(smp)) = sub.recv_timeout(Duration::from_millis(50))
                    && let Ok((_, st)) = msg::decode_status(&smp.payload().to_bytes())
                    && st.state == NodeState::Faulted
                {
                    faults_w.fetch_add(1, Ordering::Relaxed);
                    break;
                }
            }
            // the controller would command again, but the plant is
            // faulted: it waits for the re-arm
            phase_w.store(2, Ordering::Relaxed);
            std::thread::sleep(Duration::from_millis(200));
            send_arm(sb, &keys_w, 1).unwrap();
            let armed = Instant::now();
            std::thread::sleep(Duration::from_millis(500));
            plant_stop_w.store(true, Ordering::Relaxed);
            armed
        });
        let r = run_plant(&sa, &keys, &mut core, Some(plant_stop.clone()));
        stop.store(true, Ordering::Relaxed);
        let (c, counters, rows) = ctl.join().unwrap();
        (r, (watcher.join().unwrap(), c, counters, rows))
    });
    let (_, ctl_report, ctl, rows) = rearmed_at;
    eprintln!("frozen controller: controller {ctl_report:?}, counters {ctl:?}");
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
        reaction <= deadline + Duration::from_secs_f64(period),
        "safe action {reaction:?} after the last command"
    );
    assert_eq!(st.counters.faults, 1);
    assert_eq!(st.counters.rearms, 1);
    // the controller saw the fault and stopped commanding: in the 200 ms
    // between unfreezing and re-arming it sent (almost) nothing, at most
    // the command in flight when the flag reached it
    assert!(st.counters.ignored_while_faulted <= 2, "{:?}", st.counters);
    assert_eq!(ctl.plant_faults, 1, "{ctl:?}");
    assert_eq!(ctl.plant_rearms, 1, "{ctl:?}");
    assert!(ctl.faulted_states > 10, "{ctl:?}");
    // and commanded again after the re-arm, to the end
    assert!(ctl_report.is_ok(), "{ctl_report:?}");
    // across the fault ξ stood still: the first step after the re-arm
    // starts from the state of the last one before the fault (no update
    // over the gap, none from the faulted plant's states)
    let gap = rows
        .windows(2)
        .max_by_key(|w| w[1].0 - w[0].0)
        .expect("rows on both sides");
    eprintln!("rows {} → {} across the fault", gap[0].0, gap[1].0);
    assert!(gap[1].0 - gap[0].0 > 10, "a gap of the fault's length");
    assert_eq!(gap[0].1, gap[1].1, "ξ frozen across the fault");
    let first = st.counters.first_command_step.expect("commands applied");
    assert!(f.step >= first + 35, "the fault follows the freeze: {f:?}");
    assert_eq!(st.state, NodeState::Finished);
    assert_eq!(st.counters.rejected_corrupt + st.counters.rejected_size, 0);
}

/// The plant faults while the controller runs (its commands withheld from
/// the 31st on, counted from the first, not from a wall-clock instant):
/// without `wait_rearm` the controller stops with `PlantFaulted`, naming
/// the plant's cause and step.
#[test]
fn controller_stops_and_names_the_plant_fault() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.01;
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    cfg.duration = Some(5.0);
    let mut core = plant(cfg);
    let (sa, sb, keys, _) = common::pair("named");
    let stop = Arc::new(AtomicBool::new(false));
    let (p, (c, stopped_at), fault_seen_at) = std::thread::scope(|s| {
        let (keys_c, sb, stop_c) = (keys.clone(), &sb, stop.clone());
        let ctl = s.spawn(move || {
            let c = controller(period);
            let opts = ControllerOptions {
                lockstep: false,
                ..ControllerOptions::default()
            };
            let hook: shri_bridge_zenoh::DropHook = Box::new(|seq| seq > 30);
            let (_, r) = run_controller(sb, &keys_c, c, opts, None, &mut |_| {}, Some(hook));
            // the plant has nothing more to show once the controller stopped
            stop_c.store(true, Ordering::Relaxed);
            (r, Instant::now())
        });
        let keys_w = keys.clone();
        let watcher = s.spawn(move || {
            let sub = sb.declare_subscriber(keys_w.status()).wait().unwrap();
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(10) {
                if let Ok(Some(smp)) = sub.recv_timeout(Duration::from_millis(50))
                    && let Ok((_, st)) = msg::decode_status(&smp.payload().to_bytes())
                    && st.state == NodeState::Faulted
                {
                    return Some(Instant::now());
                }
            }
            None
        });
        let p = run_plant(&sa, &keys, &mut core, Some(stop.clone()));
        (p, ctl.join().unwrap(), watcher.join().unwrap())
    });
    let st = p.unwrap().status;
    let f = st.fault.expect("the plant faulted");
    match c {
        Err(Error::PlantFaulted { step, fault }) => {
            let msg = Error::PlantFaulted { step, fault }.to_string();
            let seen = fault_seen_at.expect("the fault on status");
            eprintln!(
                "controller stopped {:?} after a status subscriber saw the fault: {msg}",
                stopped_at.saturating_duration_since(seen)
            );
            assert_eq!(fault, Some(f), "the plant's own fault");
            // seen on status or on the flag of a later state
            assert!(step >= f.step && step <= f.step + 10, "{step} {f:?}");
            assert!(msg.contains("watchdog deadline"), "{msg}");
        }
        other => panic!("expected PlantFaulted, got {other:?}"),
    }
}

/// Hardware whose measurement blocks while `frozen`: a plant node that
/// hangs (no state, no status) as a dead or stuck process does.
struct Freezable {
    frozen: Arc<AtomicBool>,
}

impl Hardware for Freezable {
    fn n_outputs(&self) -> usize {
        2 * N
    }
    fn n_inputs(&self) -> usize {
        N
    }
    fn read(&mut self, y: &mut [f64]) -> Result<(), HardwareError> {
        while self.frozen.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(5));
        }
        y.fill(0.0);
        Ok(())
    }
    fn write(&mut self, _u: &[f64]) -> Result<(), HardwareError> {
        Ok(())
    }
}

/// The plant node hangs 0.5 s after the controller's first command (not at
/// a wall-clock instant from its own start): the controller stops within
/// its timeout and says the plant is lost. (A plant that ends its run
/// says so on its status, and the controller ends finished.)
#[test]
fn controller_stops_when_the_plant_is_lost() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.002;
    let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
    // this tests a lost plant, not the watchdog: a loaded machine's late
    // commands must not fault it first
    cfg.deadline = Some(1.0);
    let frozen = Arc::new(AtomicBool::new(false));
    let mut core = PlantCore::new(
        Real(Freezable {
            frozen: frozen.clone(),
        }),
        cfg,
    )
    .unwrap();
    let (sa, sb, keys, _) = common::pair("lost");
    let timeout = Duration::from_millis(200);
    let stop = Arc::new(AtomicBool::new(false));
    let commanding = Arc::new(AtomicBool::new(false));
    let (p, c, lost_after) = std::thread::scope(|s| {
        let (keys_c, sb, commanding_c) = (keys.clone(), &sb, commanding.clone());
        let ctl = s.spawn(move || {
            let c = controller_with_telemetry(period, 0);
            let opts = ControllerOptions {
                lockstep: false,
                plant_timeout: timeout,
                ..ControllerOptions::default()
            };
            let (_, r) = run_controller(
                sb,
                &keys_c,
                c,
                opts,
                None,
                &mut |_| commanding_c.store(true, Ordering::Relaxed),
                None,
            );
            (r, Instant::now())
        });
        let (stop_p, frozen_p) = (stop.clone(), frozen.clone());
        let hang = s.spawn(move || {
            let t0 = Instant::now();
            while !commanding.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(30) {
                std::thread::sleep(Duration::from_millis(10));
            }
            std::thread::sleep(Duration::from_millis(500));
            frozen_p.store(true, Ordering::Relaxed);
            let hung = Instant::now();
            let c = ctl.join().unwrap();
            // let the plant go and end
            stop_p.store(true, Ordering::Relaxed);
            frozen_p.store(false, Ordering::Relaxed);
            (c, hung)
        });
        let p = run_plant(&sa, &keys, &mut core, Some(stop.clone()));
        let ((c, at), hung) = hang.join().unwrap();
        (p, c, at.duration_since(hung))
    });
    let p = p.unwrap();
    // the loop ran for its 0.5 s (250 periods) after the first command
    assert!(
        p.status.counters.commands_applied > 100,
        "{:?}",
        p.status.counters
    );
    match c {
        Err(Error::PlantLost { last_step, .. }) => {
            eprintln!(
                "plant hung: controller stopped {lost_after:?} after it, last step {last_step:?}"
            );
            assert!(last_step.is_some());
            // (no lower bound: its last state may have come a period or
            // more before the hang, and the timeout counts from there)
            assert!(
                lost_after < timeout + Duration::from_millis(300),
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
    let dropped = Arc::new(AtomicU64::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let p = std::thread::scope(|s| {
        let (keys_c, sb, stop_c, dropped) = (keys.clone(), &sb, stop.clone(), dropped.clone());
        let ctl = s.spawn(move || {
            let c = controller(period);
            let mut rng = shri_core::rng::SplitMix64::new(3);
            real_time(sb, &keys_c, c, stop_c, false, move |_| {
                let d = rng.uniform() < 0.1;
                if d {
                    dropped.fetch_add(1, Ordering::Relaxed);
                }
                d
            })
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
                let c = controller(period);
                let mut rng = shri_core::rng::SplitMix64::new(11);
                let (_, r) = run_controller(
                    sb,
                    &keys_c,
                    c,
                    ControllerOptions::default(),
                    None,
                    &mut |r| rows.push((r.t, r.telemetry.to_vec(), r.u.to_vec())),
                    Some(Box::new(move |_| rng.uniform() < drop_rate)),
                );
                if let Ok(r) = &r {
                    *dropped = r.dropped;
                }
                r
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

/// Every command written to the hardware, with the wall-clock instant.
type Writes = Arc<std::sync::Mutex<Vec<(Instant, Vec<f64>)>>>;

/// Hardware that measures a fixed state and records what is written to it.
struct Recorder {
    y: Vec<f64>,
    writes: Writes,
}

impl Hardware for Recorder {
    fn n_outputs(&self) -> usize {
        self.y.len()
    }
    fn n_inputs(&self) -> usize {
        N
    }
    fn read(&mut self, y: &mut [f64]) -> Result<(), HardwareError> {
        y.copy_from_slice(&self.y);
        Ok(())
    }
    fn write(&mut self, u: &[f64]) -> Result<(), HardwareError> {
        self.writes
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((Instant::now(), u.to_vec()));
        Ok(())
    }
}

/// Real hardware behind the plant node (the `Real` backend), controller
/// frozen mid-run, for each safe action: what reaches the actuators after
/// the freeze is the controller's commands until the watchdog fires (within the
/// deadline, here ten periods, plus one period of the last valid command
/// on the plant's clock), then exactly the safe action — zero; `−g·q̇` from the measured velocities; a linear ramp
/// from the last command down to zero, and zero after it.
#[test]
fn hardware_gets_the_safe_action_written_when_the_controller_freezes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 0.01;
    let y = vec![0.1, -0.2, 0.4, -0.6]; // q, q̇
    let ramp = 0.05;
    for action in [
        SafeAction::Zero,
        SafeAction::Damping {
            velocity_offset: N,
            gains: vec![5.0; N],
        },
        SafeAction::Brake { ramp },
    ] {
        let mut cfg = PlantConfig::new(LoopMode::RealTime, period, 1);
        // a bound: the run is stopped half a second after the freeze
        cfg.duration = Some(30.0);
        // ten periods: with the two-period default a 20 ms stall before the
        // freeze, under two `yes` CPU hogs, faulted the plant early (its
        // safe action was the last write before the freeze; 1 run in 2 of
        // the hogged suite). The default deadline's own timing is the
        // named-fault test's and the soak's
        cfg.deadline = Some(10.0 * period);
        cfg.safe_action = action.clone();
        let deadline = cfg.deadline();
        let writes: Writes = Arc::default();
        let hw = Recorder {
            y: y.clone(),
            writes: writes.clone(),
        };
        let mut core = PlantCore::new(Real(hw), cfg).unwrap();
        let (sa, sb, keys, _) = common::pair("hw");
        let frozen = Arc::new(AtomicBool::new(false));
        let stop = Arc::new(AtomicBool::new(false));
        let plant_stop = Arc::new(AtomicBool::new(false));
        let sent = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let (report, t_freeze) = std::thread::scope(|s| {
            let (keys_c, frozen_c, stop_c, sb) = (keys.clone(), frozen.clone(), stop.clone(), &sb);
            let sent_c = sent.clone();
            let ctl = s.spawn(move || {
                let c = controller_with_telemetry(period, 0);
                real_time(sb, &keys_c, c, stop_c, false, move |_| {
                    sent_c.fetch_add(1, Ordering::Relaxed);
                    frozen_c.load(Ordering::Relaxed)
                })
            });
            let (frozen_f, plant_stop_f) = (frozen.clone(), plant_stop.clone());
            let freezer = s.spawn(move || {
                // counted from the first command, not from a start-up that
                // a loaded machine can make slow
                let t0 = Instant::now();
                while sent.load(Ordering::Relaxed) == 0 && t0.elapsed() < Duration::from_secs(30) {
                    std::thread::sleep(Duration::from_millis(5));
                }
                std::thread::sleep(Duration::from_millis(300));
                frozen_f.store(true, Ordering::Relaxed);
                let t = Instant::now();
                std::thread::sleep(Duration::from_millis(500));
                plant_stop_f.store(true, Ordering::Relaxed);
                t
            });
            let r = run_plant(&sa, &keys, &mut core, Some(plant_stop.clone()));
            stop.store(true, Ordering::Relaxed);
            let _ = ctl.join().unwrap();
            (r, freezer.join().unwrap())
        });
        let st = report.unwrap().status;
        let f = st.fault.expect("a fault was latched");
        assert_eq!(f.kind, FaultKind::Deadline, "{action:?}");
        let writes = writes.lock().unwrap().clone();
        let (before, after): (Vec<_>, Vec<_>) =
            writes.into_iter().partition(|(at, _)| *at < t_freeze);
        let last_cmd = before.last().expect("commands before the freeze").1.clone();
        assert!(last_cmd.iter().all(|u| u.abs() > 1e-3), "{last_cmd:?}");
        // where the safe action starts: the first write of its value (zero,
        // damping); for the brake, the write just before the first one that
        // scales the previous write down (the ramp starts at the command)
        let scaled_down = |a: &[f64], b: &[f64]| {
            let s = a[0] / b[0];
            (0.0..1.0).contains(&s) && a.iter().zip(b).all(|(x, y)| (x - s * y).abs() <= 1e-12)
        };
        let j = match &action {
            SafeAction::Zero => after.iter().position(|(_, u)| u.iter().all(|v| *v == 0.0)),
            SafeAction::Damping { gains, .. } => after.iter().position(|(_, u)| {
                u.iter()
                    .enumerate()
                    .all(|(i, v)| *v == -gains[i] * y[N + i])
            }),
            SafeAction::Brake { .. } => (1..after.len())
                .find(|&k| scaled_down(&after[k].1, &after[k - 1].1))
                .map(|k| k - 1),
        }
        .expect("the safe action reached the hardware");
        let u_before = after[j].1.clone();
        let reaction = after[j].0.duration_since(t_freeze);
        let since_last = Duration::from_nanos(f.since_last_command_ns);
        eprintln!(
            "hardware, {action:?}: safe action written {reaction:?} after the freeze, \
             {since_last:?} after the last valid command (deadline {deadline:?}); \
             {} writes after it",
            after.len() - j
        );
        assert!(since_last >= deadline, "{since_last:?}");
        assert!(
            since_last <= deadline + Duration::from_secs_f64(period),
            "{since_last:?}"
        );
        // measured from the freeze, the reaction also holds the time the
        // last valid command (one computed just before the freeze) was
        // still on its way: 10.7 ms once under two CPU hogs, so the bound
        // on the plant's clock above is the watchdog's; this one is the
        // transport's, generous
        let in_flight = reaction.saturating_sub(since_last);
        assert!(
            in_flight <= Duration::from_secs_f64(5.0 * period),
            "the last command arrived {in_flight:?} after the freeze (reaction {reaction:?})"
        );
        assert!(after.len() - j > 20, "the safe action is held to the end");
        let t0 = after[j].0;
        let mut s_prev = 1.0f64;
        for (at, u) in &after[j..] {
            match &action {
                SafeAction::Zero => assert!(u.iter().all(|v| *v == 0.0), "{u:?}"),
                SafeAction::Damping { gains, .. } => {
                    for i in 0..N {
                        assert_eq!(u[i], -gains[i] * y[N + i], "{u:?}");
                    }
                }
                SafeAction::Brake { ramp } => {
                    // u = s · the command it started from, s non-increasing
                    // from 1 to 0
                    let s = u[0] / u_before[0];
                    assert!(
                        (0.0..=1.0).contains(&s) && s <= s_prev + 1e-12,
                        "{s} {s_prev}"
                    );
                    assert!((u[1] - s * u_before[1]).abs() <= 1e-12 * u_before[1].abs());
                    if at.duration_since(t0) > Duration::from_secs_f64(ramp + 2.0 * period) {
                        assert!(u.iter().all(|v| *v == 0.0), "{u:?}");
                    }
                    s_prev = s;
                }
            }
        }
    }
}

/// Lockstep: the controller's commands are lost for longer than the
/// plant's deadline (from its 100th on), the plant faults and waits for a
/// re-arm publishing no states — the controller learns it from the status
/// alone, waits (`wait_rearm`), and after the re-arm answers the state
/// again: the run completes and is exactly the run without the fault (in
/// lockstep the pending update is kept, as the plant held still).
#[test]
fn lockstep_fault_and_rearm_keep_the_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let period = 1e-3;
    let run = |fault: bool| {
        let mut cfg = PlantConfig::new(LoopMode::Lockstep, period, 1);
        cfg.duration = Some(0.3);
        cfg.retry = Some(0.002);
        cfg.deadline = Some(0.2);
        let mut core = plant(cfg);
        let (sa, sb, keys, _) = common::pair("lsfault");
        let mut rows = Vec::new();
        // 0: commanding; 1: losing every command; 2: released
        let phase = Arc::new(std::sync::atomic::AtomicU8::new(0));
        let (p, c, ctl) = std::thread::scope(|s| {
            let (keys_c, sb, rows, phase_c) = (keys.clone(), &sb, &mut rows, phase.clone());
            let ctl = s.spawn(move || {
                let c = controller(period);
                let opts = ControllerOptions {
                    wait_rearm: true,
                    ..ControllerOptions::default()
                };
                let (c, r) = run_controller(
                    sb,
                    &keys_c,
                    c,
                    opts,
                    None,
                    &mut |r| rows.push((r.t, r.telemetry.to_vec(), r.u.to_vec())),
                    Some(Box::new(move |seq| {
                        if fault && seq == 100 {
                            let _ = phase_c.compare_exchange(
                                0,
                                1,
                                Ordering::Relaxed,
                                Ordering::Relaxed,
                            );
                        }
                        phase_c.load(Ordering::Relaxed) == 1
                    })),
                );
                (r, *c.counters())
            });
            let (keys_w, phase_w) = (keys.clone(), phase.clone());
            let watcher = s.spawn(move || {
                if !fault {
                    return;
                }
                let sub = sb.declare_subscriber(keys_w.status()).wait().unwrap();
                let t0 = Instant::now();
                while t0.elapsed() < Duration::from_secs(20) {
                    if let Ok(Some(smp)) = sub.recv_timeout(Duration::from_millis(50))
                        && let Ok((_, st)) = msg::decode_status(&smp.payload().to_bytes())
                        && st.state == NodeState::Faulted
                    {
                        phase_w.store(2, Ordering::Relaxed);
                        std::thread::sleep(Duration::from_millis(150));
                        send_arm(sb, &keys_w, 1).unwrap();
                        return;
                    }
                }
            });
            let p = run_plant(&sa, &keys, &mut core, None);
            let (c, counters) = ctl.join().unwrap();
            watcher.join().unwrap();
            (p.unwrap(), c, counters)
        });
        (rows, p.status.counters, c, ctl)
    };
    let (clean, _, ok, _) = run(false);
    assert!(ok.is_ok(), "{ok:?}");
    let (faulted, plant, r, ctl) = run(true);
    eprintln!("lockstep fault and re-arm: plant {plant:?}, controller {ctl:?}");
    assert!(r.as_ref().is_ok_and(|r| r.finished), "{r:?}");
    assert_eq!((plant.faults, plant.rearms), (1, 1), "{plant:?}");
    assert_eq!((ctl.plant_faults, ctl.plant_rearms), (1, 1), "{ctl:?}");
    assert_eq!(
        clean, faulted,
        "the run across the fault is the run without it"
    );
}
