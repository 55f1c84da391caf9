//! Keeping candle's matmuls on one thread when that is faster. candle runs every matmul
//! above a size threshold through gemm's multi-threaded path, whose threads synchronise by
//! spinning; on a small problem or a loaded machine that costs more than it gains (measured
//! here: the probe's 32x384x256 matmuls trained 5x slower with two threads than with one, on
//! a 2-core machine busy with builds). gemm's threshold is a process-wide setting of this
//! plugin's own copy of gemm, so [`limited`] raises it for the duration of a call and puts it
//! back. Calls from several threads at once may see each other's setting: harmless, since it
//! only changes speed.
//!
//! candle-nn's softmax and layer norm also split every call over rayon's global pool, even
//! for a dozen rows; [`OneThread`] runs such small work inside a one-thread pool instead,
//! where those splits execute inline.

use gemm_common::gemm::{get_threading_threshold, set_threading_threshold};

/// Run `f` with matmuls single-threaded when `threads == 1`; otherwise (0: automatic)
/// unchanged.
pub fn limited<T>(threads: usize, f: impl FnOnce() -> T) -> T {
    if threads != 1 {
        return f();
    }
    let before = get_threading_threshold();
    set_threading_threshold(usize::MAX);
    let out = f();
    set_threading_threshold(before);
    out
}

/// A one-thread rayon pool for small forward passes.
pub struct OneThread {
    pool: rayon::ThreadPool,
}

impl OneThread {
    /// Start the pool's thread.
    pub fn new() -> Result<Self, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(|_| "murmur-encoder".into())
            .build()
            .map_err(|e| format!("cannot start the encoder's thread: {e}"))?;
        Ok(Self { pool })
    }

    /// Run `f` on the pool's thread with single-threaded matmuls.
    pub fn run<T: Send>(&self, f: impl FnOnce() -> T + Send) -> T {
        self.pool.install(|| limited(1, f))
    }
}
