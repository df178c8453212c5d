use sim::math::{Rng, mix_seed};

/// Salt of the default initial-state draw, so that it is independent of the episode seed.
const INITIAL_STATE_SALT: u64 = 0x1a17_5ea7;

/// The episodes of one environment after `reset(seed=base)`: the `k`-th reset since (the
/// seeded one is `k = 0`) uses seed `mix_seed(&[base, k])` — the seed `sim drive --seed base`
/// gives its episode `k` — and, unless the caller names one, initial state
/// `Rng(mix_seed(&[base, k, salt])).below(n)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EpisodeStream {
    base: u64,
    k: u64,
}

impl EpisodeStream {
    pub(crate) fn new(base: u64) -> Self {
        Self { base, k: 0 }
    }

    /// The next episode's default initial state (of `n`) and its seed.
    pub(crate) fn next(&mut self, n: usize) -> (usize, u64) {
        let seed = mix_seed(&[self.base, self.k]);
        let i = Rng::new(mix_seed(&[self.base, self.k, INITIAL_STATE_SALT])).below(n);
        self.k += 1;
        (i, seed)
    }

    /// The next episode's seed alone (a start without a teleport names its initial state).
    pub(crate) fn next_seed(&mut self) -> u64 {
        let seed = mix_seed(&[self.base, self.k]);
        self.k += 1;
        seed
    }
}
