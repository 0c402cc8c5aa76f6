//! # shri-nn
//!
//! Gaussian radial-basis-function networks and their adaptive laws
//! (work in progress).
