//! The library half of the `shri` command line: the case-study runners that
//! the binary (`shri sim`, `shri repro`) and the end-to-end tests share.
//!
//! A run of a scenario file gives a [`cases::CaseRun`]: the trace (with the
//! controller's internal signals as extra columns), the scalar metrics, the
//! figures to draw and how the run ended. [`cases::write`] writes
//! `trace.csv`, `metrics.json` and the PNGs. [`report`] holds what
//! `shri repro --all` checks each case against: the thesis's claims.

pub mod cases;
pub mod report;

/// The repository README's examples (one per crate), run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct RootReadme;
