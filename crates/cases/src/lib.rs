//! # shri-cases
//!
//! The thesis's case studies on shri, as a library: what `shri sim`,
//! `shri repro`, the bridge nodes and the end-to-end tests all run.
//!
//! * [`scenario`]: the scenario files (TOML, one per case under
//!   `scenarios/`) and their one schema — the controller's `kind` picks the
//!   runner — with [`expr`] for disturbances written as expressions of `t`,
//!   `q`, `q̇`; [`load`] and [`parse`] read a file or a string with its robot;
//! * [`system`]: the system builder, [`build`]: a scenario turned into its
//!   closed loop ([`System`]: plant, controller, reference, initial states,
//!   mode, signal names), written once for every use;
//! * the runners, by controller kind: [`baseline`] (computed-torque PD),
//!   [`ch2`] (the tangent-BLF controller of chapter 2 and its robustness
//!   sweep), [`ch3`] (the secant-BLF controller of chapter 3 and the barrier
//!   comparison; [`feasibility`], the §3.4 design check of a file),
//!   [`ch4`] (neural adaptive impedance and its fixed-impedance twin),
//!   [`ch5`] (plan with the inverse differential Riccati equation, then
//!   track), [`ch6`] (assist-as-needed, the patient cases and the ι sweep),
//!   [`workspace`] (chapter 2 with joint intervals derived from workspace
//!   geometry);
//! * [`run`](mod@run): a finished run ([`CaseRun`]: trace, metrics, figures,
//!   how it ended), [`run()`] and [`run_file`] (any scenario, by its kind),
//!   and [`write()`] (a run's folder: `trace.csv`, `metrics.json`, PNGs);
//! * [`claims`]: what the thesis claims of each case, checked on the
//!   metrics; [`repro`]: the main job (`shri repro --all`, `REPORT.md`);
//! * [`safety`]: `[safety]`, shri-blf's sampled-data safety filter between
//!   a joint-space controller and its plant;
//! * [`substeps`]: constraint metrics over every integrator step of the
//!   plant, not only the trace's rows;
//! * [`sweep`]: seeded Monte-Carlo sweeps on all cores; [`dynamics`]: the
//!   dynamics tools of the command line and the reproduction's dynamics
//!   stage;
//! * `bridge` (feature `bridge`): any case across zenoh, its plant and
//!   controller nodes built by the same [`build`], remote traces judged by
//!   the case's own constraint.

// numerical kernels index several arrays in step; iterators would obscure them
#![allow(clippy::needless_range_loop)]

pub mod baseline;
#[cfg(feature = "bridge")]
pub mod bridge;
pub mod ch2;
pub mod ch3;
pub mod ch4;
pub mod ch5;
pub mod ch6;
pub mod claims;
pub mod dynamics;
pub mod expr;
pub mod feasibility;
mod figures;
#[cfg(feature = "mcap")]
pub mod mcap;
pub mod repro;
pub mod run;
pub mod safety;
pub mod scenario;
pub mod substeps;
pub mod sweep;
pub mod system;
pub mod workspace;

pub use run::{CaseError, CaseRun, run, run_file, write};
pub use scenario::{Scenario, load, parse};
/// The serde_json version of this crate's API (re-exported so that callers use the same one).
pub use serde_json;
pub use system::{System, build};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
