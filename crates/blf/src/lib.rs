//! # shri-blf
//!
//! Barrier Lyapunov functions and the constrained controllers of chapters 2
//! and 3 (work in progress).

pub mod feasibility;
