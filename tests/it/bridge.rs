//! End to end across zenoh with the `shri` binary: lockstep identity of the
//! case studies, process faults (controller killed or frozen, plant
//! killed) and access control. Loopback only; every process is bounded in
//! time and killed at the end.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{metrics_json as metrics, scenario, shri};

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shri-bridge-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

pub(crate) fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Kills the child when dropped (so a failing test leaves nothing running).
pub(crate) struct Guard(pub(crate) Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-CONT", &self.0.id().to_string()])
            .status();
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Guard {
    /// Waits for exit within `limit`; output on stdout and stderr.
    pub(crate) fn wait(&mut self, limit: Duration) -> (bool, String, String) {
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = self.0.try_wait() {
                let (mut o, mut e) = (String::new(), String::new());
                if let Some(s) = self.0.stdout.as_mut() {
                    let _ = s.read_to_string(&mut o);
                }
                if let Some(s) = self.0.stderr.as_mut() {
                    let _ = s.read_to_string(&mut e);
                }
                return (status.success(), o, e);
            }
            assert!(
                start.elapsed() < limit,
                "process still running after {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    pub(crate) fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([sig, &self.0.id().to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill {sig}");
    }
}

pub(crate) fn spawn(cmd: &mut Command) -> Guard {
    Guard(
        cmd.stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    )
}

/// A lockstep demo's comparison with the local sampled run: complete on
/// both sides, every remote column compared, identical (≤ 1e-12).
fn assert_identical_to_local(m: &serde_json::Value, rows: f64) {
    assert_eq!(m["completed"], 1.0);
    assert_eq!(m["local_completed"], 1.0);
    assert_eq!(m["rows"], rows);
    assert_eq!(m["rows_local"], rows);
    assert_eq!(m["columns_compared_vs_local"], m["columns"]);
    assert!(m["columns"].as_f64().unwrap() >= 5.0);
    let d = m["max_abs_diff_vs_local"].as_f64().unwrap();
    assert!(d <= 1e-12, "{d}");
}

fn demo(name: &str, rate: &str, extra: &[&str]) -> serde_json::Value {
    demo_with_stderr(name, rate, extra).0
}

/// `shri bridge demo`'s metrics and what it printed on stderr.
fn demo_with_stderr(name: &str, rate: &str, extra: &[&str]) -> (serde_json::Value, String) {
    let out = out_dir(&format!("{name}-{rate}"));
    let mut c = shri();
    c.args(["bridge", "demo"])
        .arg(scenario(name))
        .args(["--rate", rate, "--out"])
        .arg(&out)
        .args(extra);
    let mut g = spawn(&mut c);
    let (ok, _, err) = g.wait(Duration::from_secs(300));
    assert!(ok, "{err}");
    eprintln!("{}", err.trim());
    let m = metrics(&out);
    let _ = std::fs::remove_dir_all(&out);
    (m, err)
}

/// §2.4.1 at 1 kHz with the safety filter on the time-delay estimates
/// (unfiltered it crosses at 1 kHz, whatever the transport): remote
/// lockstep vs local sampled, identical — the estimates' state included —
/// and inside (2.45).
#[test]
fn ch2_case1_filtered_lockstep_at_1khz_is_identical_to_the_local_sampled_run() {
    let _cpu = crate::common::shared();
    let m = demo("ch2-case1-1khz", "1000", &[]);
    assert_identical_to_local(&m, 10001.0);
    // the constraint, from the remote trace and the scenario's bounds
    let xi = m["max_abs_xi"].as_f64().unwrap();
    eprintln!("ch2-case1-1khz over zenoh at 1 kHz: max |ξ| = {xi}");
    assert!(xi < 1.0, "{xi}");
}

/// §3.6.1 at 1 kHz (its sampled run keeps the velocity limit from 500 Hz
/// on with the filtered acceleration): identical, and inside the limit.
#[test]
fn ch3_case1_lockstep_at_1khz_is_identical_and_keeps_the_velocity_limit() {
    let _cpu = crate::common::shared();
    let m = demo("ch3-case1", "1000", &[]);
    assert_identical_to_local(&m, 10001.0);
    let r = m["max_velocity_ratio"].as_f64().unwrap();
    eprintln!("ch3-case1 over zenoh at 1 kHz, lockstep: max |q̇|/k_v = {r}");
    assert!(r < 1.0, "{r}");
}

/// §3.6.1 in real time at 1 kHz with 10 % of the commands dropped at
/// random: the plant holds the last command through each gap (deadline 10
/// periods, since drops come in runs) and the velocity constraint
/// |q̇ᵢ| < k_v holds — measured on the remote trace itself.
///
/// What real time cannot promise: the trajectory depends on when each
/// command arrives, and §3.6.1's design sits 3e-4 inside its feasible set
/// (ERRATA ch. 3), so a burst of late commands can take the controller's
/// own barrier variable z to its bound k_c. Then the controller refuses
/// (its fail-safe: it never commands past its barrier) and the run ends
/// there: in 2 of the 10 runs of issue 15's session (one beside a build,
/// one in a fresh-clone CI run, at t = 6.0 s). The test accepts that stop
/// and nothing else, and the constraint must hold on the trace either way.
/// Keeping the barrier under sampling and jitter is the sampled-data
/// safety filter's job, not the bridge's.
#[test]
fn ch3_case1_real_time_with_ten_percent_dropped_commands_keeps_the_velocity_limit() {
    let _cpu = crate::common::alone();
    let (m, err) = demo_with_stderr(
        "ch3-case1",
        "1000",
        &[
            "--mode",
            "real-time",
            "--deadline",
            "0.01",
            "--drop-rate",
            "0.1",
        ],
    );
    let r = m["max_velocity_ratio"].as_f64().unwrap();
    let dropped = m["controller_dropped"].as_f64().unwrap();
    let rows = m["rows"].as_f64().unwrap();
    eprintln!(
        "ch3-case1 over zenoh in real time at 1 kHz, {dropped} of {rows} commands dropped: \
         max |q̇|/k_v = {r}, {} periods late by more than one, {} faults, completed {}",
        m["plant_late_over_one_period"], m["plant_faults"], m["completed"]
    );
    // the constraint, on every row the plant published
    assert!(r < 1.0, "{r}");
    // about a tenth of the commands withheld, counted (over enough rows
    // for the fraction to mean that)
    if rows > 2000.0 {
        assert!(
            dropped > 0.08 * rows && dropped < 0.12 * rows,
            "{dropped} of {rows}"
        );
    }
    if m["completed"] == 1.0 {
        // the hold through every gap stayed inside the watchdog's deadline
        assert_eq!(m["plant_faults"], 0.0);
        assert!(rows > 9900.0, "{rows}");
    } else {
        // the other ways to end: the controller's own refusal at its
        // barrier, or — on a loaded machine (a CPU hog beside the suite
        // faulted it once at t = 0.27 s) — the plant's watchdog, as its
        // policy says, seen and named by the controller. A crash or a
        // silent link would say neither.
        let watchdog = err.contains("plant faulted") && err.contains("watchdog deadline");
        assert!(err.contains("controller refused") || watchdog, "{err}");
    }
}

/// §6.6 at 1 kHz: identical too.
#[test]
fn ch6_lockstep_at_1khz_is_identical_to_the_local_sampled_run() {
    let _cpu = crate::common::shared();
    let m = demo("ch6", "1000", &[]);
    assert_identical_to_local(&m, 20001.0);
}

/// 10 % of the commands lost at random in lockstep: the plant publishes
/// the state again, the controller repeats its command, and the run
/// completes identical to the local run.
#[test]
fn ch6_lockstep_with_ten_percent_lost_commands_completes_identically() {
    let _cpu = crate::common::shared();
    let m = demo("ch6", "1000", &["--drop-rate", "0.1"]);
    assert_eq!(m["completed"], 1.0);
    assert_eq!(m["plant_faults"], 0.0);
    let repeats = m["controller_repeats"].as_f64().unwrap();
    assert!(repeats > 1000.0, "{repeats}");
    assert!(m["plant_retries"].as_f64().unwrap() >= repeats);
    assert_identical_to_local(&m, 20001.0);
}

fn plant_serve(port: u16, rig: &str, extra: &[&str]) -> Guard {
    let mut c = shri();
    c.args(["plant", "serve"])
        .arg(scenario("ct-pd-two-link"))
        .args(["--listen", &format!("tcp/127.0.0.1:{port}"), "--rig", rig])
        .args(extra);
    spawn(&mut c)
}

fn control(port: u16, rig: &str, extra: &[&str]) -> Guard {
    let mut c = shri();
    c.arg("control")
        .arg(scenario("ct-pd-two-link"))
        .args(["--connect", &format!("tcp/127.0.0.1:{port}"), "--rig", rig])
        .args(extra);
    spawn(&mut c)
}

/// Takes `ctl`'s stderr and blocks until its log says it sent its first
/// command (within 30 s): what the process-fault tests count from, instead
/// of a wall-clock window that includes the process's start-up. The
/// returned thread gives the whole stderr when the process has exited.
fn after_first_command(ctl: &mut Guard) -> std::thread::JoinHandle<String> {
    after_line(ctl, "first command")
}

/// Takes `g`'s stderr and blocks until a line contains `needle` (within
/// 30 s); the returned thread gives the whole stderr once `g` has exited.
fn after_line(g: &mut Guard, needle: &str) -> std::thread::JoinHandle<String> {
    let stderr = g.0.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        use std::io::BufRead;
        let mut all = String::new();
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            let _ = tx.send(line.clone());
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    let started = Instant::now();
    loop {
        let line = rx
            .recv_timeout(Duration::from_secs(30).saturating_sub(started.elapsed()))
            .unwrap_or_else(|_| panic!("'{needle}' on stderr within 30 s"));
        if line.contains(needle) {
            return reader;
        }
    }
}

/// Ends a plant node's run with SIGTERM (at its next period, the final
/// status printed): the tests end on events, not on a run length chosen
/// to outlast a slow start-up. Its status as JSON.
fn stop_plant(plant: &mut Guard) -> serde_json::Value {
    plant.signal("-TERM");
    let (ok, out, err) = plant.wait(Duration::from_secs(20));
    assert!(ok, "{err}");
    let s: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(s["stopped_early"], true, "{s}");
    s
}

/// Real time at 50 Hz with a 100 ms watchdog deadline (five periods; the
/// default is two): clear of the scheduling delays of a loaded 2-core
/// machine (at 250 Hz with the default 8 ms, parallel case runs caused
/// spurious faults; at 50 Hz with 40 ms, a build running beside the tests
/// did once, at t = 0.74 s, before the signal). The default two-period
/// deadline is tested in shri-bridge-zenoh's own fault tests. (20 Hz would
/// widen the default deadline instead, but the computed-torque PD of the
/// scenario is unstable sampled at 20 Hz.)
const RT: [&str; 10] = [
    "--mode",
    "real-time",
    "--rate",
    "50",
    "--duration",
    "3",
    "--deadline",
    "0.1",
    "--safe",
    "damping:5",
];

/// Freezes (SIGSTOP) or kills (SIGKILL) the controller process mid-run,
/// 0.5 s after its first command: the plant applies its safe action within
/// the deadline (here 100 ms) plus two periods and reports the fault.
fn controller_fault(sig: &str) {
    let port = free_port();
    let rig = format!("fault{port}");
    // 60 s, ended by SIGTERM once the plant logged its fault
    let mut rt = RT.to_vec();
    rt[5] = "60";
    let mut plant = plant_serve(port, &rig, &rt);
    let mut ctl = control(port, &rig, &RT[..4]);
    let _log = after_first_command(&mut ctl);
    std::thread::sleep(Duration::from_millis(500));
    ctl.signal(sig);
    let _plant_log = after_line(&mut plant, "plant faulted:");
    let s = stop_plant(&mut plant);
    eprintln!("controller {sig}: plant status {s}");
    assert_eq!(s["fault"]["kind"], "Deadline");
    let ms = s["fault"]["since_last_command_ms"].as_f64().unwrap();
    // the fault follows the signal (not a spurious one before it): at
    // least the 0.5 s (25 periods) after the first command
    let first = s["first_command_step"].as_f64().unwrap();
    assert!(s["fault"]["step"].as_f64().unwrap() >= first + 25.0, "{s}");
    assert_eq!(s["faults"], 1);
    // deadline 100 ms; applied within two more periods (20 ms each)
    assert!((100.0..=140.0).contains(&ms), "{ms} ms");
    // the link ran before the signal: most of its 25 periods commanded
    assert!(s["commands_applied"].as_f64().unwrap() >= 15.0, "{s}");
    drop(ctl);
}

/// The controller process stalls (SIGSTOP) for 0.25 s, 2.5 times the
/// plant's 100 ms deadline (and inside the controller's own 0.5 s plant
/// timeout), and resumes: the plant faulted meanwhile, and
/// the resumed controller learns it from the plant (status or the flag on
/// its states) and exits non-zero naming the plant's fault, instead of
/// commanding a robot that no longer obeys. Nothing here depends on
/// start-up time: the stall follows the first command, the fault is
/// certain, and the plant's run (60 s) is ended by SIGTERM once the second
/// controller has commanded for a while.
#[test]
fn controller_exits_naming_the_plant_fault() {
    let _cpu = crate::common::alone();
    let port = free_port();
    let rig = format!("named{port}");
    let mut rt = RT.to_vec();
    rt[5] = "60";
    let mut plant = plant_serve(port, &rig, &rt);
    let mut ctl = control(port, &rig, &RT[..4]);
    // stall the controller only once it commands
    let reader = after_first_command(&mut ctl);
    // a few periods of running, then the stall
    std::thread::sleep(Duration::from_millis(200));
    ctl.signal("-STOP");
    std::thread::sleep(Duration::from_millis(250));
    ctl.signal("-CONT");
    let (ok, _, _) = ctl.wait(Duration::from_secs(20));
    let err = reader.join().unwrap();
    eprintln!("controller after the stall: {}", err.trim());
    assert!(!ok, "the controller must exit non-zero");
    assert!(err.contains("plant faulted"), "{err}");
    assert!(err.contains("watchdog deadline"), "{err}");
    // and its log says what it did about it
    assert!(
        err.contains("commands stopped, controller state frozen"),
        "{err}"
    );
    // the operator re-arms it, a new controller connects, the run completes
    let mut arm = shri();
    arm.args([
        "plant",
        "arm",
        "--connect",
        &format!("tcp/127.0.0.1:{port}"),
        "--rig",
        &rig,
    ]);
    let (ok, _, err) = spawn(&mut arm).wait(Duration::from_secs(30));
    eprintln!("{}", err.trim());
    assert!(ok && err.contains("re-armed"), "{err}");
    let mut ctl = control(port, &rig, &RT[..4]);
    let ctl_log = after_first_command(&mut ctl);
    // half a second (25 periods) of the second controller's commands
    std::thread::sleep(Duration::from_millis(500));
    let s = stop_plant(&mut plant);
    eprintln!("after the re-arm: plant status {s}");
    assert_eq!(s["faults"], 1, "{s}");
    assert_eq!(s["rearms"], 1, "{s}");
    assert_eq!(s["state"], "Finished", "{s}");
    // the new controller's commands, numbered from 1 again, are taken
    assert_eq!(s["rejected_out_of_order"], 0, "{s}");
    let first = s["first_command_step"].as_f64().unwrap();
    assert!(s["commands_applied"].as_f64().unwrap() >= 15.0, "{s}");
    let (ok, _, _) = ctl.wait(Duration::from_secs(10));
    let err = ctl_log.join().unwrap();
    assert!(ok, "the second controller finishes with the plant: {err}");
    assert!(s["final_step"].as_f64().unwrap() > first, "{s}");
}

#[test]
fn frozen_controller_process_trips_the_plant_watchdog() {
    let _cpu = crate::common::alone();
    controller_fault("-STOP");
}

#[test]
fn killed_controller_process_trips_the_plant_watchdog() {
    let _cpu = crate::common::alone();
    controller_fault("-KILL");
}

/// The plant process is killed: the controller stops and says why.
#[test]
fn killed_plant_stops_the_controller() {
    let _cpu = crate::common::alone();
    let port = free_port();
    let rig = format!("plantkill{port}");
    let mut rt = RT[..6].to_vec();
    rt[5] = "10";
    let plant = plant_serve(port, &rig, &rt);
    let mut ctl = control(port, &rig, &RT[..4]);
    let log = after_first_command(&mut ctl);
    std::thread::sleep(Duration::from_millis(500));
    plant.signal("-KILL");
    let killed = Instant::now();
    let (ok, _, _) = ctl.wait(Duration::from_secs(20));
    let err = log.join().unwrap();
    eprintln!(
        "plant killed: controller exited after {:?}: {}",
        killed.elapsed(),
        err.trim()
    );
    assert!(!ok);
    assert!(err.contains("plant lost"), "{err}");
    drop(plant);
}

/// A user who may connect but not command: 0 commands applied; the
/// authorised user: applied. Passwords from the environment and from a
/// private file, never on the command line; a dictionary or password file
/// others can read is refused.
#[test]
fn only_the_allowed_user_commands_through_the_cli() {
    use std::os::unix::fs::PermissionsExt;
    let _cpu = crate::common::alone();
    let dir = out_dir("acl");
    std::fs::create_dir_all(&dir).unwrap();
    let private = |p: &std::path::Path, text: &str, mode: u32| {
        std::fs::write(p, text).unwrap();
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
    };
    let dict = dir.join("users.txt");
    private(&dict, "ctl:s3cret\nobserver:peek\n", 0o644);
    let dict_s = dict.to_string_lossy().to_string();
    // readable by others: refused, naming the file and the fix
    let mut p = plant_serve(free_port(), "aclmode", &["--dictionary", &dict_s]);
    let (ok, _, err) = p.wait(Duration::from_secs(20));
    assert!(
        !ok && err.contains("0644") && err.contains("chmod 600"),
        "{err}"
    );
    std::fs::set_permissions(&dict, std::fs::Permissions::from_mode(0o600)).unwrap();
    let pw_file = dir.join("ctl.pw");
    private(&pw_file, "s3cret\n", 0o640);
    let pw_s = pw_file.to_string_lossy().to_string();
    let mut c = control(
        free_port(),
        "aclmode",
        &["--user", "ctl", "--password-file", &pw_s],
    );
    let (ok, _, err) = c.wait(Duration::from_secs(20));
    assert!(!ok && err.contains("0640"), "{err}");
    std::fs::set_permissions(&pw_file, std::fs::Permissions::from_mode(0o600)).unwrap();
    // user, and the password from the environment or a file
    let run = |user: &str, pw: Option<&str>| {
        let port = free_port();
        let rig = format!("acl{port}");
        // the plant's watchdog at RT's 100 ms (with RT[..6], the default
        // two periods, 40 ms: a loaded machine tripped it once in a
        // fresh-clone CI run, failing a test that is about access);
        // 60 s, ended by SIGTERM one second after the first command
        let mut extra = RT[..8].to_vec();
        extra[5] = "60";
        extra.extend(["--dictionary", &dict_s, "--allow", "ctl"]);
        let mut plant = plant_serve(port, &rig, &extra);
        let mut c = RT[..4].to_vec();
        c.extend(["--user", user]);
        let mut ctl = match pw {
            Some(pw) => {
                let mut cmd = shri();
                cmd.arg("control")
                    .arg(scenario("ct-pd-two-link"))
                    .args(["--connect", &format!("tcp/127.0.0.1:{port}"), "--rig", &rig])
                    .args(&c)
                    .env("SHRI_PASSWORD", pw);
                spawn(&mut cmd)
            }
            None => {
                c.extend(["--password-file", &pw_s]);
                control(port, &rig, &c)
            }
        };
        // sent (applied or not, as the ACL says) for a second, 50 periods
        let _log = after_first_command(&mut ctl);
        std::thread::sleep(Duration::from_secs(1));
        let s = stop_plant(&mut plant);
        drop(ctl);
        eprintln!("{user}: plant status {s}");
        s
    };
    let obs = run("observer", Some("peek"));
    assert_eq!(obs["commands_received"], 0);
    assert_eq!(obs["commands_applied"], 0);
    let ok = run("ctl", None);
    // counted from its first applied command, not from the plant's
    // start (the run is ended a second after it): what must hold is that
    // what it sent was applied (bar the one state that was already stale
    // when its first command arrived) and nothing was refused
    let (received, applied) = (
        ok["commands_received"].as_f64().unwrap(),
        ok["commands_applied"].as_f64().unwrap(),
    );
    let first = ok["first_command_step"]
        .as_f64()
        .expect("a command applied");
    let periods = ok["final_step"].as_f64().unwrap() - first;
    assert!(periods >= 40.0, "a second of commands: {ok}");
    // late periods (a command that arrived after the next tick) still count
    // as applied; at most a few lost on a loaded machine
    assert!(applied >= 0.9 * periods, "{ok}");
    assert!(applied >= received - 2.0, "{ok}");
    assert!(ok["rejected"].as_f64().unwrap() <= 2.0, "{ok}");
    assert_eq!(ok["faults"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `shri bridge bench --json --cross-process` (few samples: the shape and
/// consistency of the report, not the speed, which the full bench
/// measures): both round trips between two processes with their order
/// statistics, the same in one process (labelled), the sizes, the
/// real-time run.
#[test]
fn bridge_bench_reports_both_round_trips_and_the_real_time_run() {
    let _cpu = crate::common::alone();
    let mut c = shri();
    c.args([
        "bridge",
        "bench",
        "--json",
        "--samples",
        "500",
        "--realtime-seconds",
        "0.5",
        "--cross-process",
    ]);
    let mut g = spawn(&mut c);
    let (ok, out, err) = g.wait(Duration::from_secs(120));
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).expect("one JSON object on stdout");
    assert_eq!(j["cross_process"], true);
    assert_eq!(j["paced_hz"], 1000.0);
    for rt in [&j["round_trip"], &j["in_process"]["round_trip"]] {
        for kind in ["bridge", "raw"] {
            assert_eq!(rt[kind]["samples"], 500, "{kind}");
        }
        assert_eq!(rt["rejected"], 0);
    }
    let rt = &j["round_trip"];
    for kind in ["bridge", "raw"] {
        let s = &rt[kind];
        assert_eq!(s["samples"], 500, "{kind}");
        let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{kind}.{k}"));
        assert!(f("median_us") > 0.0, "{kind}");
        assert!(f("median_us") <= f("p99_us"), "{kind}");
        assert!(f("p99_us") <= f("p999_us"), "{kind}");
        assert!(f("p999_us") <= f("max_us"), "{kind}");
    }
    let ratio = rt["median_ratio"].as_f64().unwrap();
    let expect =
        rt["bridge"]["median_us"].as_f64().unwrap() / rt["raw"]["median_us"].as_f64().unwrap();
    assert!((ratio - expect).abs() < 1e-9, "{ratio} {expect}");
    assert!(rt["state_bytes"].as_u64().unwrap() > rt["command_bytes"].as_u64().unwrap());
    assert_eq!(rt["rejected"], 0);
    // raw zenoh streamed, a ping every period: a fraction, and its pongs
    // matched to their pings (a broken sequence number loses them all)
    let streamed = rt["raw_streamed_over_one_period"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&streamed), "{streamed}");
    assert!(rt["raw_streamed_lost"].as_u64().unwrap() < 500);
    assert!(j["in_process"]["round_trip"]["raw_streamed_over_one_period"].is_null());
    let r = &j["real_time"];
    assert_eq!(r["periods"], 500);
    assert_eq!(r["rate_hz"], 1000.0);
    assert!(r["commands_applied"].as_u64().unwrap() > 0);
    let late = r["late_over_one_period"].as_f64().unwrap();
    assert_eq!(
        r["late_over_one_period_fraction"].as_f64().unwrap(),
        late / 500.0
    );
}
