//! The integration tests of shri-blf, one test binary (`tests/it/`): each
//! module a subject, the helpers in `common.rs`.

/// Counts allocations per thread, for the allocation-free tests; every
/// other test runs under it unchanged (it forwards to the system allocator).
#[global_allocator]
static GLOBAL: shri_core::testing::CountingAllocator = shri_core::testing::CountingAllocator;

mod barriers;
mod controllers;
mod feasibility;
mod motor;
mod residual;
mod sampled;
#[cfg(feature = "workspace-limits")]
mod workspace;
