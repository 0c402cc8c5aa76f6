//! Loopback helpers shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used)]

use shri_bridge_zenoh::{Keys, SessionConfig, open_session};

/// A listening (plant) session and a connecting (controller) session on
/// a free loopback port, with the keys of a rig named after the port.
pub fn pair(tag: &str) -> (zenoh::Session, zenoh::Session, Keys, String) {
    let port = shri_bridge_zenoh::free_local_port().expect("a free port");
    let keys = Keys::new("shri-test", &format!("{tag}{port}")).unwrap();
    let ep = format!("tcp/127.0.0.1:{port}");
    let a = open_session(
        SessionConfig::listen_on(ep.clone())
            .to_zenoh(&keys)
            .unwrap(),
    )
    .unwrap();
    let b = open_session(
        SessionConfig::connect_to(ep.clone())
            .to_zenoh(&keys)
            .unwrap(),
    )
    .unwrap();
    (a, b, keys, ep)
}

/// The tests that time a real-time run take turns (one at a time, so that
/// they do not load each other's loops).
pub static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
