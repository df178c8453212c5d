//! What an evaluation measured: episodes with external resets (never manual resets of
//! training), their successes (the goal without a collision), collisions, and the average
//! steps over every episode and over the successful ones.

use serde::{Deserialize, Serialize};

/// The outcome of an evaluation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Episodes driven.
    pub episodes: u32,
    /// Episodes that reached the goal without a collision.
    pub successes: u32,
    /// Episodes that ended in a collision.
    pub collisions: u32,
    /// Mean steps over every episode (the paper's AS: failures count with their steps).
    pub avg_steps: f64,
    /// Mean steps over the successful episodes only (`None` without any).
    pub avg_steps_success: Option<f64>,
    /// Per initial state: `[episodes, successes]` (the ablation reads its informative starts
    /// apart from the rest; empty in run files written before it was recorded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub by_initial_state: Vec<[u32; 2]>,
    /// Per initial state: the steps of its episodes, summed (the AS of a set of starts;
    /// empty in run files written before it was recorded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub steps_by_initial_state: Vec<u64>,
}

impl Evaluation {
    /// Share of successful episodes (0 for an empty evaluation).
    pub fn success_rate(&self) -> f64 {
        f64::from(self.successes) / f64::from(self.episodes.max(1))
    }

    /// Success rate over the episodes that started from the initial states `keep` selects
    /// (`None` when none did).
    pub fn success_rate_of(&self, keep: impl Fn(usize) -> bool) -> Option<f64> {
        let (n, ok) = self
            .by_initial_state
            .iter()
            .enumerate()
            .filter(|(i, _)| keep(*i))
            .fold((0, 0), |(n, ok), (_, c)| (n + c[0], ok + c[1]));
        (n > 0).then(|| f64::from(ok) / f64::from(n))
    }

    /// Average steps (the paper's AS, failures counted with their steps) over the episodes
    /// that started from the initial states `keep` selects (`None` when none did, or for a
    /// run file written before the per-start steps were recorded).
    pub fn avg_steps_of(&self, keep: impl Fn(usize) -> bool) -> Option<f64> {
        if self.steps_by_initial_state.len() != self.by_initial_state.len() {
            return None;
        }
        let (n, steps) = self
            .by_initial_state
            .iter()
            .zip(&self.steps_by_initial_state)
            .enumerate()
            .filter(|(i, _)| keep(*i))
            .fold((0u64, 0u64), |(n, t), (_, (c, s))| {
                (n + u64::from(c[0]), t + s)
            });
        (n > 0).then(|| steps as f64 / n as f64)
    }

    /// Counts one episode from initial state `initial_state` of `steps` steps that ended in a
    /// success (the goal without a collision), or else possibly in a collision.
    pub fn record(&mut self, initial_state: usize, success: bool, collision: bool, steps: u32) {
        if self.by_initial_state.len() <= initial_state {
            self.by_initial_state.resize(initial_state + 1, [0, 0]);
        }
        let c = &mut self.by_initial_state[initial_state];
        c[0] += 1;
        c[1] += u32::from(success);
        if self.steps_by_initial_state.len() <= initial_state {
            self.steps_by_initial_state.resize(initial_state + 1, 0);
        }
        self.steps_by_initial_state[initial_state] += u64::from(steps);
        let n = f64::from(steps);
        self.episodes += 1;
        self.avg_steps += (n - self.avg_steps) / f64::from(self.episodes);
        if success {
            self.successes += 1;
            let m = self.avg_steps_success.unwrap_or(0.0);
            self.avg_steps_success = Some(m + (n - m) / f64::from(self.successes));
        } else if collision {
            self.collisions += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_over_all_and_over_successes() {
        let mut e = Evaluation::default();
        e.record(0, true, false, 100);
        e.record(1, false, true, 10);
        e.record(1, true, false, 200);
        e.record(0, false, false, 1000);
        assert_eq!((e.episodes, e.successes, e.collisions), (4, 2, 1));
        assert_eq!(e.avg_steps, 327.5);
        assert_eq!(e.avg_steps_success, Some(150.0));
        assert_eq!(e.success_rate(), 0.5);
        assert_eq!(Evaluation::default().success_rate(), 0.0);
        assert_eq!(e.by_initial_state, [[2, 1], [2, 1]]);
        assert_eq!(e.success_rate_of(|i| i == 1), Some(0.5));
        assert_eq!(e.success_rate_of(|i| i > 1), None);
        assert_eq!(e.steps_by_initial_state, [1100, 210]);
        assert_eq!(e.avg_steps_of(|i| i == 1), Some(105.0));
        assert_eq!(e.avg_steps_of(|_| true), Some(e.avg_steps));
        assert_eq!(e.avg_steps_of(|i| i > 1), None);
        // A run file from before the per-start steps: no AS of a set of starts.
        let old = Evaluation {
            steps_by_initial_state: Vec::new(),
            ..e.clone()
        };
        assert_eq!(old.avg_steps_of(|i| i == 1), None);
    }
}
