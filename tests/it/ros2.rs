//! The ROS 2 wire end to end, against an independent peer: this test
//! process speaks rmw_zenoh's wire with zenoh alone — the key expressions
//! with the REP-2016 hashes written out, the 33-byte attachment, CDR
//! encoded and decoded by hand below — and none of shri's ROS 2 code.
//! The `shri` binary runs in another process: a plant as a ros2_control
//! robot (`plant serve --ros2`), or a controller driving this process as
//! a fake robot (`control --ros2`); as a peer, and as a client of a zenoh
//! router (what `rmw_zenohd` is).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use shri_bridge_zenoh::zenoh::{self, Wait};

use crate::bridge::{free_port, spawn};
use crate::common::{scenario, shri};

const JS_KEY: &str = "0/joint_states/sensor_msgs::msg::dds_::JointState_/\
RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e";
const CMD_KEY: &str = "0/effort_controller/commands/std_msgs::msg::dds_::Float64MultiArray_/\
RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f";

/// A hand-rolled little-endian CDR reader (alignment from after the
/// 4-byte header), independent of shri-ros2.
struct Cdr<'a>(&'a [u8], usize);

impl Cdr<'_> {
    fn new(b: &[u8]) -> Cdr<'_> {
        assert_eq!(&b[..4], &[0, 1, 0, 0], "CDR little-endian header");
        Cdr(b, 4)
    }
    fn pad(&mut self, n: usize) {
        while !(self.1 - 4).is_multiple_of(n) {
            self.1 += 1;
        }
    }
    fn u32(&mut self) -> u32 {
        self.pad(4);
        let v = u32::from_le_bytes(self.0[self.1..self.1 + 4].try_into().unwrap());
        self.1 += 4;
        v
    }
    fn f64(&mut self) -> f64 {
        self.pad(8);
        let v = f64::from_le_bytes(self.0[self.1..self.1 + 8].try_into().unwrap());
        self.1 += 8;
        v
    }
    fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let s = std::str::from_utf8(&self.0[self.1..self.1 + n - 1])
            .unwrap()
            .to_owned();
        assert_eq!(self.0[self.1 + n - 1], 0, "NUL");
        self.1 += n;
        s
    }
    fn f64s(&mut self) -> Vec<f64> {
        let n = self.u32() as usize;
        (0..n).map(|_| self.f64()).collect()
    }
}

/// A decoded `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone)]
struct Js {
    stamp_ns: i64,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

fn decode_js(b: &[u8]) -> Js {
    let mut r = Cdr::new(b);
    let sec = r.u32() as i32;
    let nanosec = r.u32();
    let _frame = r.string();
    let n = r.u32() as usize;
    let name = (0..n).map(|_| r.string()).collect();
    Js {
        stamp_ns: i64::from(sec) * 1_000_000_000 + i64::from(nanosec),
        name,
        position: r.f64s(),
        velocity: r.f64s(),
        effort: r.f64s(),
    }
}

/// A hand-rolled CDR writer.
#[derive(Default)]
struct W(Vec<u8>);

impl W {
    fn new() -> W {
        W(vec![0, 1, 0, 0])
    }
    fn pad(&mut self, n: usize) {
        while !(self.0.len() - 4).is_multiple_of(n) {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.pad(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.pad(8);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }
}

/// `std_msgs/msg/Float64MultiArray` with no dimensions.
fn encode_array(data: &[f64]) -> Vec<u8> {
    let mut w = W::new();
    w.u32(0); // layout.dim
    w.u32(0); // layout.data_offset
    w.u32(data.len() as u32);
    for &d in data {
        w.f64(d);
    }
    w.0
}

fn decode_array(b: &[u8]) -> Vec<f64> {
    let mut r = Cdr::new(b);
    let nd = r.u32();
    for _ in 0..nd {
        r.string();
        r.u32();
        r.u32();
    }
    r.u32();
    r.f64s()
}

/// rmw_zenoh's attachment: i64 seq, i64 ns, 0x10, 16-byte GID.
fn attachment(seq: i64) -> Vec<u8> {
    let mut a = Vec::with_capacity(33);
    a.extend_from_slice(&seq.to_le_bytes());
    let ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as i64;
    a.extend_from_slice(&ns.to_le_bytes());
    a.push(16);
    a.extend_from_slice(&[0xAB; 16]);
    a
}

/// The sequence number of an attachment as an rmw_zenoh subscriber reads
/// it (`None`: missing or malformed, a sample it would drop).
fn attachment_seq(s: &zenoh::sample::Sample) -> Option<i64> {
    let a = s.attachment()?.to_bytes();
    (a.len() == 33 && a[16] == 16).then(|| i64::from_le_bytes(a[..8].try_into().unwrap()))
}

fn session(mode: &str, listen: Option<&str>, connect: Option<&str>) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", &format!("\"{mode}\"")).unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    if let Some(l) = listen {
        c.insert_json5("listen/endpoints", &format!("[\"{l}\"]"))
            .unwrap();
    }
    if let Some(e) = connect {
        c.insert_json5("connect/endpoints", &format!("[\"{e}\"]"))
            .unwrap();
    }
    zenoh::open(c).wait().unwrap()
}

/// What the fake ros2_control controller saw of the plant.
#[derive(Default)]
struct Seen {
    states: Vec<Js>,
    seqs: Vec<i64>,
    without_attachment: usize,
}

/// The plant as a ros2_control robot, driven by this process (at
/// `endpoint`, as `mode`): joint_states as rmw_zenoh publishes them, the
/// efforts applied (its effort field echoes them), a command of the wrong
/// length rejected and counted, the node and topic on the ROS 2 graph.
fn plant_is_a_ros2_control_robot(mode: &str, plant_args: &[&str], ours: zenoh::Session) {
    let mut plant = {
        let mut c = shri();
        c.args(["plant", "serve"])
            .arg(scenario("ct-pd-two-link"))
            .args([
                "--ros2",
                "--rate",
                "500",
                "--duration",
                "60",
                "--deadline",
                "5",
            ])
            .args(["--rig", &format!("ros2{mode}{}", free_port())])
            .args(plant_args);
        spawn(&mut c)
    };
    let seen = Arc::new(Mutex::new(Seen::default()));
    let s2 = seen.clone();
    // exactly as rmw_zenoh subscribes: the hash in the key, the
    // attachment required
    let _sub = ours
        .declare_subscriber(JS_KEY)
        .callback(move |s| {
            let mut g = s2.lock().unwrap();
            match attachment_seq(&s) {
                Some(q) => {
                    g.seqs.push(q);
                    g.states.push(decode_js(&s.payload().to_bytes()));
                }
                None => g.without_attachment += 1,
            }
        })
        .wait()
        .unwrap();
    let publisher = ours.declare_publisher(CMD_KEY).wait().unwrap();
    // the first state, within 30 s of a start
    let start = Instant::now();
    while seen.lock().unwrap().states.is_empty() {
        assert!(start.elapsed() < Duration::from_secs(30), "no joint_states");
        std::thread::sleep(Duration::from_millis(10));
    }
    // the graph, as `ros2 node list` / `ros2 topic list` build it
    let tokens: Vec<String> = ours
        .liveliness()
        .get("@ros2_lv/0/**")
        .timeout(Duration::from_secs(5))
        .wait()
        .unwrap()
        .iter()
        .filter_map(|r| r.result().ok().map(|s| s.key_expr().as_str().to_owned()))
        .collect();
    assert!(
        tokens.iter().any(|t| t.contains("/NN/%/%/shri_plant")),
        "{tokens:?}"
    );
    assert!(
        tokens.iter().any(|t| t.contains(
            "/MP/%/%/shri_plant/%joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_a13ee3"
        )),
        "{tokens:?}"
    );
    assert!(
        tokens.iter().any(|t| t.contains(
            "/MS/%/%/shri_plant/%effort_controller%commands/std_msgs::msg::dds_::Float64MultiArray_/RIHS01_1025dd"
        )),
        "{tokens:?}"
    );
    // 150 efforts at 100 Hz; bad ones among them: the 20th of the wrong
    // length, the 40th truncated, the 60th oversized (100 kB), the 80th
    // not finite, the 100th of another type's hash; then the run is
    // stopped (SIGTERM: the plant prints its final status)
    let wrong_type = ours
        .declare_publisher(
            "0/effort_controller/commands/std_msgs::msg::dds_::Float64MultiArray_/RIHS01_00",
        )
        .wait()
        .unwrap();
    let effort = [1.5, -2.5];
    let mut applied_at = None;
    for seq in 1..=150 {
        let payload = match seq {
            20 => encode_array(&[1.0, 2.0, 3.0]),
            40 => encode_array(&effort)[..14].to_vec(),
            60 => {
                let mut w = W::new();
                w.u32(0);
                w.u32(0);
                w.u32(12_500);
                for _ in 0..12_500 {
                    w.f64(1.0);
                }
                w.0
            }
            80 => encode_array(&[f64::NAN, 1.0]),
            _ => encode_array(&effort),
        };
        let p = if seq == 100 { &wrong_type } else { &publisher };
        p.put(payload).attachment(attachment(seq)).wait().unwrap();
        if applied_at.is_none()
            && seen
                .lock()
                .unwrap()
                .states
                .last()
                .is_some_and(|s| s.effort == effort)
        {
            applied_at = Some(seq);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    // the last efforts reach the plant before it stops
    std::thread::sleep(Duration::from_millis(200));
    plant.signal("-TERM");
    let (ok, out, err) = plant.wait(Duration::from_secs(30));
    assert!(ok, "{err}");
    let st: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(
        applied_at.is_some(),
        "the efforts never showed in joint_states"
    );
    let g = seen.lock().unwrap();
    assert_eq!(g.without_attachment, 0);
    // sequence numbers from 1, increasing (a peer that connects late sees
    // the first from the middle of the run)
    assert!(g.seqs[0] >= 1);
    assert!(
        g.seqs.windows(2).all(|w| w[1] > w[0]),
        "seqs not increasing"
    );
    let first = &g.states[0];
    assert_eq!(first.name, ["joint1", "joint2"]);
    for s in g.states.iter() {
        assert_eq!(
            (s.position.len(), s.velocity.len(), s.effort.len()),
            (2, 2, 2)
        );
        assert!(s.position.iter().chain(&s.velocity).all(|v| v.is_finite()));
    }
    // stamps: the plant's periods of 2 ms on the wall clock
    let dt = (g.states[10].stamp_ns - g.states[9].stamp_ns) as f64 * 1e-9;
    assert!((dt - 0.002).abs() < 1e-6, "{dt}");
    // the bad ones rejected and counted, every other applied, the plant
    // running on
    assert_eq!(st["rejected_size"], 2, "{st}");
    assert_eq!(st["rejected_corrupt"], 2, "{st}");
    assert_eq!(st["rejected_non_finite"], 1, "{st}");
    assert_eq!(st["commands_applied"], 145, "{st}");
    assert_eq!(st["faults"], 0, "{st}");
    assert_eq!(st["stopped_early"], true, "{st}");
}

#[test]
fn plant_serves_ros2_control_topics_to_an_independent_peer() {
    let _cpu = crate::common::alone();
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    // the plant listens, this process connects (a peer retries until the
    // plant's listener is up)
    let ours = session("peer", None, Some(&ep));
    plant_is_a_ros2_control_robot("peer", &["--listen", &ep], ours);
}

#[test]
fn plant_as_a_client_of_a_zenoh_router() {
    let _cpu = crate::common::alone();
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    // this process is the router (as rmw_zenohd) and the fake controller
    let router = session("router", Some(&ep), None);
    plant_is_a_ros2_control_robot("client", &["--router", &ep], router);
}

/// Each command the fake robot got: its attachment's seq, its efforts.
type Commands = Arc<Mutex<Vec<(Option<i64>, Vec<f64>)>>>;

/// A fake ros2_control robot in this process driven by `shri control
/// --ros2 ARGS`: joint_states at 500 Hz, its joints in another order with
/// an extra one, a unit mass per joint integrating the latest effort,
/// stamped on its own clock from 100 s; `signal_after`: SIGINT to the
/// controller once it has sent that many commands. The commands and the
/// controller's stderr once it exited.
fn fake_robot(args: &[&str], signal_after: Option<usize>) -> (Commands, bool, String) {
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let robot = session("peer", Some(&ep), None);
    let got: Commands = Arc::default();
    let g2 = got.clone();
    let _sub = robot
        .declare_subscriber(CMD_KEY)
        .callback(move |s| {
            g2.lock()
                .unwrap()
                .push((attachment_seq(&s), decode_array(&s.payload().to_bytes())));
        })
        .wait()
        .unwrap();
    let pub_js = robot.declare_publisher(JS_KEY).wait().unwrap();
    let mut ctl = {
        let mut c = shri();
        c.arg("control")
            .arg(scenario("ct-pd-two-link"))
            .args(["--ros2", "--connect", &ep, "--rate", "500"])
            .args(["--rig", &format!("ros2ctl{}", free_port())])
            .args(args);
        spawn(&mut c)
    };
    let (mut q, mut qd) = ([0.0f64; 2], [0.0f64; 2]);
    let t0 = 100_000_000_000i64;
    let start = Instant::now();
    let mut k = 0i64;
    let mut signalled = false;
    while ctl.0.try_wait().unwrap().is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "controller still running"
        );
        let (u, n) = {
            let g = got.lock().unwrap();
            (g.last().map_or(vec![0.0, 0.0], |c| c.1.clone()), g.len())
        };
        if !signalled && signal_after.is_some_and(|m| n >= m) {
            ctl.signal("-INT");
            signalled = true;
        }
        if u.len() == 2 {
            for i in 0..2 {
                qd[i] += 0.002 * u[i];
                q[i] += 0.002 * qd[i];
            }
        }
        let ns = t0 + k * 2_000_000;
        let mut w = W::new();
        w.u32((ns / 1_000_000_000) as u32);
        w.u32((ns % 1_000_000_000) as u32);
        w.string("");
        w.u32(3);
        for n in ["gripper", "joint2", "joint1"] {
            w.string(n);
        }
        for vals in [[0.0, q[1], q[0]], [0.0, qd[1], qd[0]], [0.0, 0.0, 0.0]] {
            w.u32(3);
            for v in vals {
                w.f64(v);
            }
        }
        k += 1;
        pub_js.put(w.0).attachment(attachment(k)).wait().unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    let (ok, _, err) = ctl.wait(Duration::from_secs(10));
    // the last command on its way
    std::thread::sleep(Duration::from_millis(200));
    (got, ok, err)
}

/// The controller against a fake ros2_control robot: its commands answer
/// by name, carry the attachment, and the last one is zero effort.
#[test]
fn controller_drives_a_fake_ros2_control_robot() {
    let _cpu = crate::common::alone();
    let (got, ok, err) = fake_robot(&["--duration", "2"], None);
    assert!(ok, "{err}");
    let g = got.lock().unwrap();
    // a command per state, until the robot's 2 s
    assert!(g.len() >= 500, "{} commands", g.len());
    assert!(g.iter().all(|(a, u)| a.is_some() && u.len() == 2));
    assert!(g.iter().all(|(_, u)| u.iter().all(|v| v.is_finite())));
    let seqs: Vec<i64> = g.iter().map(|(a, _)| a.unwrap()).collect();
    // from 1 (this subscriber was there before the controller started)
    assert_eq!(seqs[0], 1);
    assert!(seqs.windows(2).all(|w| w[1] > w[0]));
    // the controller computed something (its law drives the joints)
    assert!(g.iter().any(|(_, u)| u.iter().any(|v| v.abs() > 1e-6)));
    // and its last word is zero effort (a forward-command controller
    // holds the last command)
    assert_eq!(g.last().unwrap().1, [0.0, 0.0]);
    assert!(err.contains("zero effort sent"), "{err}");
}

/// Ctrl-C on the controller: it ends at once, and still says zero effort
/// last.
#[test]
fn a_controller_stopped_by_a_signal_sends_zero_effort_last() {
    let _cpu = crate::common::alone();
    let (got, ok, err) = fake_robot(&["--duration", "60"], Some(200));
    assert!(ok, "{err}");
    let g = got.lock().unwrap();
    assert!(g.len() >= 200 && g.len() < 20_000, "{} commands", g.len());
    assert!(
        g[..g.len() - 1]
            .iter()
            .any(|(_, u)| u.iter().any(|v| v.abs() > 1e-6))
    );
    assert_eq!(g.last().unwrap().1, [0.0, 0.0]);
    assert!(err.contains("zero effort sent"), "{err}");
}

/// `shri sim --mcap`: trace.mcap beside trace.csv, read back with the
/// `mcap` crate's reader and the hand-rolled CDR decoder above — the ros2
/// profile's encodings, and every `/joint_states` equal to the CSV's row
/// bit for bit (positions, velocities, efforts, the time).
#[test]
fn sim_writes_a_ros2_mcap_equal_to_the_csv() {
    let _cpu = crate::common::shared();
    let out = crate::common::out_dir("mcap");
    let st = shri()
        .arg("sim")
        .arg(scenario("ct-pd-two-link"))
        .arg("--out")
        .arg(&out)
        .arg("--mcap")
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.starts_with(&format!("{name} [")))
            .unwrap_or_else(|| panic!("{name}"))
    };
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let bytes = std::fs::read(out.join("trace.mcap")).unwrap();
    let mut k = 0;
    let mut topics = std::collections::BTreeSet::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "cdr");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "ros2msg");
        topics.insert(m.channel.topic.clone());
        if m.channel.topic == "/joint_states" {
            assert_eq!(schema.name, "sensor_msgs/msg/JointState");
            let js = decode_js(&m.data);
            let r = &rows[k];
            assert_eq!(m.log_time, (r[0] * 1e9).round() as u64, "row {k}");
            assert_eq!(js.name, ["joint1", "joint2"]);
            assert_eq!(js.position, [r[col("q[joint1]")], r[col("q[joint2]")]]);
            assert_eq!(js.velocity, [r[col("qd[joint1]")], r[col("qd[joint2]")]]);
            assert_eq!(js.effort, [r[col("u[joint1]")], r[col("u[joint2]")]]);
            k += 1;
        } else if m.channel.topic == "/commands" {
            assert_eq!(schema.name, "std_msgs/msg/Float64MultiArray");
            assert_eq!(decode_array(&m.data).len(), 2);
        }
    }
    assert_eq!(k, rows.len());
    for t in ["/joint_states", "/commands", "/reference"] {
        assert!(topics.contains(t), "{topics:?}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
