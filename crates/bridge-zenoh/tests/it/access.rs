//! Authentication and access control: only the authorised user's commands
//! reach the plant.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use shri_bridge_zenoh::bench::UnitMasses;
use shri_bridge_zenoh::msg::{self, Counters, Header, Kind, MAX_MESSAGE};
use shri_bridge_zenoh::{
    Credentials, Error, Keys, LoopMode, PlantConfig, PlantCore, SessionConfig, Simulated,
    open_session, run_plant, wait_for_token,
};
use zenoh::Wait;

/// A plant requiring authentication, commands only from `ctl`, and a
/// commanding peer with `who`'s credentials that answers every state it
/// sees with a valid command for 0.6 s. Returns the plant's counters, the
/// commands the peer sent and whether it saw the plant's token.
fn attempt(who: Option<(&str, &str)>) -> (Counters, u64, bool) {
    let port = shri_bridge_zenoh::free_local_port().unwrap();
    let keys = Keys::new("shri-test", &format!("acl{port}")).unwrap();
    let dir = std::env::temp_dir().join(format!("shri-bridge-acl-{}-{port}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dict = dir.join("users.txt");
    std::fs::write(&dict, "ctl:ctl-secret\nobserver:obs-secret\n").unwrap();
    let ep = format!("tcp/127.0.0.1:{port}");
    let mut plant_cfg = SessionConfig::listen_on(ep.clone());
    plant_cfg.dictionary_file = Some(dict.clone());
    plant_cfg.authorised_users = Some(vec!["ctl".into()]);
    let sa = open_session(plant_cfg.to_zenoh(&keys).unwrap()).unwrap();
    let mut peer_cfg = SessionConfig::connect_to(ep);
    peer_cfg.credentials = who.map(|(u, p)| Credentials {
        user: u.into(),
        password: p.into(),
    });
    // a session that fails to authenticate still opens
    let sb = open_session(peer_cfg.to_zenoh(&keys).unwrap()).unwrap();

    let mut cfg = PlantConfig::new(LoopMode::RealTime, 0.002, 1);
    cfg.duration = Some(0.8);
    // This test is about who may command, not about timing: a watchdog of
    // 0.25 s and commands up to 50 periods old accepted, so that a loaded
    // machine's scheduling gaps do not latch a fault. With the defaults (a
    // two-period, 4 ms deadline) a fresh-clone CI run tripped the watchdog
    // after 25 applied commands and ignored the other 324. The watchdog
    // and staleness have their own tests (faults.rs, messages.rs).
    cfg.deadline = Some(0.25);
    cfg.max_age = Some(50);
    let mut core = PlantCore::new(
        Simulated::new(
            UnitMasses {
                n: 1,
                stiffness: 1.0,
            },
            vec![0.0; 2],
            1,
        )
        .unwrap(),
        cfg,
    )
    .unwrap();
    let sent = AtomicU64::new(0);
    let stop = Arc::new(AtomicBool::new(false));
    let (counters, connected) = std::thread::scope(|s| {
        let (keys_c, sb, sent, stop_c) = (keys.clone(), &sb, &sent, stop.clone());
        let peer = s.spawn(move || {
            let connected =
                match wait_for_token(sb, &keys_c.alive_plant(), Duration::from_millis(400)) {
                    Ok(()) => true,
                    Err(Error::NotConnected { .. }) => false,
                    Err(e) => panic!("{e}"),
                };
            // publishes valid commands regardless, answering the states it
            // sees (or guessing the seq when it sees none)
            let sub = sb.declare_subscriber(keys_c.state()).wait().unwrap();
            let publ = sb.declare_publisher(keys_c.command()).wait().unwrap();
            let (mut y, mut x) = ([0.0; 2], [0.0; 2]);
            let mut buf = [0u8; MAX_MESSAGE];
            let mut seq = 0;
            let mut answers = 1;
            let start = Instant::now();
            while start.elapsed() < Duration::from_millis(600) && !stop_c.load(Ordering::Relaxed) {
                if let Ok(Some(smp)) = sub.recv_timeout(Duration::from_millis(2))
                    && let Ok(h) = msg::decode_state(&smp.payload().to_bytes(), &mut y, &mut x)
                {
                    answers = h.seq;
                } else {
                    answers += 1;
                }
                seq += 1;
                let h = Header::new(Kind::Command, seq, 0, answers, 0.0, 0);
                let n = msg::encode_command(&h, &[1.0], &mut buf).unwrap();
                publ.put(&buf[..n]).wait().unwrap();
                sent.fetch_add(1, Ordering::Relaxed);
            }
            connected
        });
        let r = run_plant(&sa, &keys, &mut core, None).unwrap();
        stop.store(true, Ordering::Relaxed);
        let connected = peer.join().unwrap();
        (r.status.counters, connected)
    });
    let _ = std::fs::remove_dir_all(&dir);
    (counters, sent.load(Ordering::Relaxed), connected)
}

#[test]
fn only_the_authorised_user_commands_the_plant() {
    // the authorised controller: its commands are applied (the check can fail)
    let (ok, sent_ok, conn_ok) = attempt(Some(("ctl", "ctl-secret")));
    eprintln!("ctl: sent {sent_ok}, plant {ok:?}");
    assert!(conn_ok);
    assert!(ok.commands_applied > 50, "{ok:?}");

    // no credentials: the transport is refused, the token never appears,
    // nothing arrives
    let (none, sent_none, conn_none) = attempt(None);
    eprintln!("no credentials: sent {sent_none}, connected {conn_none}, plant {none:?}");
    assert!(!conn_none);
    assert!(sent_none > 50);
    assert_eq!((none.commands_received, none.commands_applied), (0, 0));

    // a wrong password: the same
    let (bad, sent_bad, conn_bad) = attempt(Some(("ctl", "guess")));
    eprintln!("wrong password: sent {sent_bad}, connected {conn_bad}, plant {bad:?}");
    assert!(!conn_bad);
    assert_eq!((bad.commands_received, bad.commands_applied), (0, 0));

    // authenticated but not allowed to command: connected (it sees the
    // plant), its commands are dropped by the plant's access control
    let (obs, sent_obs, conn_obs) = attempt(Some(("observer", "obs-secret")));
    eprintln!("observer: sent {sent_obs}, connected {conn_obs}, plant {obs:?}");
    assert!(conn_obs);
    assert!(sent_obs > 50);
    assert_eq!((obs.commands_received, obs.commands_applied), (0, 0));
}
