//! Monte-Carlo sweeps (feature `parallel`): `n` seeded runs on all cores.
//!
//! Run `i` gets the seed `SplitMix64(seed)`'s `i`-th output, so a sweep is
//! reproducible whatever the number of threads and the order runs finish in;
//! results come back in index order.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use shri_core::rng::SplitMix64;

/// The seed of run `index` of a sweep seeded with `seed`.
pub fn run_seed(seed: u64, index: usize) -> u64 {
    let mut g =
        SplitMix64::new(seed.wrapping_add((index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)));
    g.next_u64()
}

/// Runs `run(index, run_seed)` for `index in 0..n` in parallel; `progress`
/// is called with the number of finished runs after each one.
pub fn monte_carlo<T, E, F, P>(n: usize, seed: u64, run: F, progress: P) -> Vec<Result<T, E>>
where
    T: Send,
    E: Send,
    F: Fn(usize, u64) -> Result<T, E> + Sync,
    P: Fn(usize) + Sync,
{
    let done = AtomicUsize::new(0);
    (0..n)
        .into_par_iter()
        .map(|i| {
            let r = run(i, run_seed(seed, i));
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            r
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_are_reproducible_and_ordered() {
        let f = |i: usize, s: u64| -> Result<(usize, u64), ()> { Ok((i, s)) };
        let a = monte_carlo(64, 7, f, |_| {});
        let b = monte_carlo(64, 7, f, |_| {});
        assert_eq!(a, b);
        for (i, r) in a.iter().enumerate() {
            assert_eq!(r.as_ref().unwrap().0, i);
        }
        let seeds: std::collections::HashSet<u64> =
            a.iter().map(|r| r.as_ref().unwrap().1).collect();
        assert_eq!(seeds.len(), 64);
        let count = AtomicUsize::new(0);
        let _ = monte_carlo(10, 1, f, |k| {
            count.fetch_max(k, Ordering::Relaxed);
        });
        assert_eq!(count.load(Ordering::Relaxed), 10);
    }
}
