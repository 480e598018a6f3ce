//! Thread pools for the parallel loops (the batch engine, stacked eigen-solves).
//!
//! A run asks for `threads` workers or for rayon's default (all cores). More threads
//! than cores only add overhead (and 1e5 OS threads exhaust the machine), so a count is
//! capped at the cores this process may use. Pools are built on first use and kept:
//! building one per call (threads spawned, their allocator arenas and stacks faulted
//! in) cost about 1 ms, a fifth of a 256-sample batch on two threads.

use std::sync::{Arc, Mutex, OnceLock};

use crate::error::SolveError;

/// Runs `f` on `threads` workers (capped at the machine's cores), or on rayon's global
/// pool when `threads` is None.
pub(crate) fn install<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, SolveError> {
    match threads {
        Some(t) => {
            let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
            Ok(pool(t.clamp(1, cores))?.install(f))
        }
        None => Ok(f()),
    }
}

/// The kept rayon pool of `threads` threads.
fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, SolveError> {
    type Pools = Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>>;
    static POOLS: OnceLock<Pools> = OnceLock::new();
    let mut pools = POOLS.get_or_init(|| Mutex::new(Vec::new())).lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(t, _)| *t == threads) {
        return Ok(p.clone());
    }
    let p = Arc::new(rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| SolveError::InvalidInput(format!("threads: {e}")))?);
    pools.push((threads, p.clone()));
    Ok(p)
}
