//! The end-to-end tests of shri, one test binary (see the crate docs).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

mod bridge;
mod ch2;
mod ch3;
mod ch4;
mod ch5;
mod ch6;
mod cli;
mod riccati;
mod workspace;
