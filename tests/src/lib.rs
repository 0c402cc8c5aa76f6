//! # shri-tests
//!
//! The end-to-end tests of shri, as one test binary (`tests/it`): every
//! case study of the thesis against its claims (`it/ch2.rs` … `it/ch6.rs`,
//! `it/workspace.rs`), the command line as a process (`it/cli.rs`,
//! `it/riccati.rs`: exit statuses, error messages, the Pinocchio reference
//! in `data/`), and the bridge across processes (`it/bridge.rs`: lockstep
//! identity, faults, access). Shared helpers are in `it/common.rs`.
//!
//! This library holds no code of its own: it compiles the repository
//! README's per-crate examples as doctests.

/// The repository README's examples (one per crate), run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct RootReadme;

/// This crate's README example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct Readme;
