//! Test support (feature `testing`): a global allocator that counts, per
//! thread, the allocations and reallocations made through it, so that a
//! test can prove a hot path allocates nothing.
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: shri_core::testing::CountingAllocator = shri_core::testing::CountingAllocator;
//!
//! let n = shri_core::testing::allocations(|| { /* the control step */ });
//! assert_eq!(n, 0);
//! ```
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! { static ALLOCS: Cell<usize> = const { Cell::new(0) }; }

/// Forwards to the system allocator and counts `alloc` and `realloc` calls
/// of the current thread. Install it with `#[global_allocator]` in a test
/// binary.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAllocator;

// SAFETY: every call forwards to `System` with the caller's arguments; the
// counter is a thread-local `Cell` that never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: the caller's contract.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract.
        unsafe { System.realloc(p, l, n) }
    }
}

/// The allocations `f` makes on this thread (with [`CountingAllocator`]
/// installed; 0 otherwise).
pub fn allocations(f: impl FnOnce()) -> usize {
    allocations_with(f).0
}

/// As [`allocations`], also returning `f`'s result.
pub fn allocations_with<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCS.with(Cell::get);
    let r = f();
    (ALLOCS.with(Cell::get) - before, r)
}
