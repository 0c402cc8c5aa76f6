//! The integration tests of shri-dynamics, one test binary (`tests/it/`): each
//! module a subject, the helpers in `common.rs`.

/// Counts allocations per thread, for the allocation-free tests; every
/// other test runs under it unchanged (it forwards to the system allocator).
#[global_allocator]
static GLOBAL: shri_core::testing::CountingAllocator = shri_core::testing::CountingAllocator;

mod common;

mod bad_input;
mod fuzz_urdf;
mod no_alloc;
mod properties;
mod task_space_ik;
mod urdf_leniency;
