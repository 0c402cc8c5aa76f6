//! The end-to-end tests of shri, one test binary (see the crate docs).
#![allow(clippy::unwrap_used, clippy::expect_used)]

/// Counts allocations per thread, for the allocation-free test of the
/// filtered loop (`safety`); every other test runs under it unchanged (it
/// forwards to the system allocator).
#[global_allocator]
static GLOBAL: shri_core::testing::CountingAllocator = shri_core::testing::CountingAllocator;

mod common;

mod bridge;
mod ch2;
mod ch3;
mod ch4;
mod ch5;
mod ch6;
mod cli;
mod riccati;
mod ros2;
mod safety;
mod safety_ch2;
mod workspace;
