//! The learner's thread setting: gemm parallelism plus a private rayon pool.

use kernels::linalg::Parallelism;

/// Thread setting of the hot path: the gemm parallelism and, for more than one thread, a
/// private rayon pool (so the learner never competes with a global pool).
#[derive(Debug)]
pub(crate) struct Compute {
    threads: usize,
    pool: Option<rayon::ThreadPool>,
}

impl Compute {
    /// `threads = 0` means every available core.
    pub fn new(threads: usize) -> Result<Self, rayon::ThreadPoolBuildError> {
        let n = if threads == 0 {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        } else {
            threads
        };
        let pool = if n > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .thread_name(|i| format!("learner-{i}"))
                    .build()?,
            )
        } else {
            None
        };
        Ok(Self { threads: n, pool })
    }

    /// Threads used.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Parallelism to pass to gemm (valid inside [`Compute::install`]).
    pub fn par(&self) -> Parallelism {
        if self.threads > 1 {
            Parallelism::Rayon(self.threads)
        } else {
            Parallelism::None
        }
    }

    /// Runs `f` inside the private pool (or on the calling thread for one thread).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }
}
