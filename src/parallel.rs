//! The one switch for parallelism: every parallel call takes an optional thread count and runs
//! on a pool of that size (or rayon's global pool, sized by RAYON_NUM_THREADS, when `None`).

use crate::{Error, Result};
use rayon::prelude::*;

/// Below this many items a batch runs on the calling thread: splitting costs more than it saves.
pub const MIN_ITEMS_PER_TASK: usize = 512;

/// Runs `f` on a rayon pool with `threads` threads (`None`: the global pool).
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(Error::invalid("threads", 0, "a thread count >= 1, or None")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Error::invalid("threads", n, &format!("a pool that can start ({e})")))
            .map(|pool| pool.install(f)),
    }
}

/// Maps `f` over `0..n` in parallel, keeping the order; each index is computed independently,
/// so the result does not depend on the thread count.
pub fn map_indices<U: Send>(n: usize, f: impl Fn(usize) -> U + Sync + Send) -> Vec<U> {
    (0..n)
        .into_par_iter()
        .with_min_len(MIN_ITEMS_PER_TASK)
        .map(f)
        .collect()
}
