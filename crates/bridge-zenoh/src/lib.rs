//! # shri-bridge-zenoh
//!
//! Plants and controllers of shri across [zenoh](https://zenoh.io): a
//! **plant node** wraps a simulated [`shri_core::Plant`] ([`Simulated`]) or
//! real [`Hardware`] and publishes state samples; a **controller node**
//! runs any [`shri_core::Controller`] in sampled form and publishes
//! commands.
//!
//! * key expressions under a prefix ([`Keys`]): `shri/<rig>/state`,
//!   `…/command`, `…/status`, `…/arm`, liveliness `…/alive/{plant,controller}`;
//! * messages ([`msg`]): versioned header (schema version, sequence
//!   number, step, plant time, wall-clock stamp), postcard payload, CRC-32,
//!   bounded sizes; corrupt, truncated, oversized, out-of-order and stale
//!   messages are rejected and counted;
//! * two loops ([`LoopMode`]): lockstep (one period per command: a remote
//!   simulation bit-identical to `shri_plant::Simulation`'s sampled mode)
//!   and real time;
//! * a plant-side watchdog by wall-clock deadline with a [`SafeAction`]
//!   and explicit re-arm ([`plant`]);
//! * sessions ([`SessionConfig`]): zenoh peer mode, multicast scouting off,
//!   explicit endpoints, optional user/password authentication and access
//!   control so that only named users' commands reach the plant;
//!   [`wait_for_token`] checks connectivity explicitly (a session that fails
//!   to authenticate opens anyway and its puts go nowhere).
//!
//! zenoh is built with `default-features = false` and only
//! `transport_tcp` and `auth_usrpwd`.

pub mod bench;
pub mod config;
pub mod controller;
mod error;
mod fault_watch;
pub mod msg;
pub mod plant;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod rt;
pub mod secret;

pub use config::{Credentials, Keys, LoopMode, PlantConfig, SafeAction, SessionConfig};
pub use controller::{
    ControllerCore, ControllerCounters, ControllerOptions, ControllerReport, DropHook, Row,
    StateOutcome, run_controller, send_arm, wait_for_token,
};
pub use error::{Error, HardwareError};
pub use plant::{
    Backend, CommandOutcome, Hardware, LoopTiming, PlantCore, PlantReport, Real, Rejection,
    STATUS_PERIOD, Simulated, StopFlag, open_session, run_plant,
};

/// The zenoh version of this crate's API (re-exported so that callers use the same one).
pub use zenoh;

/// A free TCP port on 127.0.0.1, chosen by the OS (bound, then released:
/// another process may take it in between, which tests accept).
///
/// # Errors
/// When no socket can be bound.
pub fn free_local_port() -> std::io::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

/// Counts allocations per thread in the unit tests (the answering
/// callback's allocation-free step); forwards to the system allocator.
#[cfg(test)]
#[global_allocator]
static GLOBAL: shri_core::testing::CountingAllocator = shri_core::testing::CountingAllocator;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
