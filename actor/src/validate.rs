//! The whole run configuration checked before anything starts: every value's range, named by
//! its key, and the memory the learner's buffers would take against what the machine has. A
//! bad value is one error up front, not a child process failing over and over.

use crate::error::ActorError;
use crate::local::LocalConfig;
use crate::method::Strategies;

fn invalid(key: &str, what: &str, got: impl std::fmt::Display) -> ActorError {
    ActorError::Invalid(format!("{key} must be {what}, got {got}"))
}

/// `[rnd] threads must be …`: the section, then the message without the crate's own
/// "invalid configuration" (the error already says "configuration").
fn section(name: &str, e: novelty::Error) -> ActorError {
    match e {
        novelty::Error::Config(m) => ActorError::Invalid(format!("[{name}] {m}")),
        e => ActorError::Invalid(format!("[{name}] {e}")),
    }
}

impl LocalConfig {
    /// Checks every value of the configuration (the learner's and LNT's reset agent's SAC,
    /// the RND and its training, the curriculum, the runtime's batching and intervals).
    pub fn validate(&self) -> Result<(), ActorError> {
        let learner = |e: learner::Error| match e {
            learner::Error::Config(m) => ActorError::Invalid(m),
            e => ActorError::Invalid(e.to_string()),
        };
        self.learner.validate("learner").map_err(learner)?;
        self.lnt.reset.validate("lnt.reset").map_err(learner)?;
        self.rnd.validate().map_err(|e| section("rnd", e))?;
        self.rnd_train
            .validate()
            .map_err(|e| section("rnd-train", e))?;
        self.curriculum
            .validate()
            .map_err(|e| section("curriculum", e))?;
        if self.sync_every == 0 {
            return Err(invalid("sync-every", "at least 1", self.sync_every));
        }
        if self.eval_episodes == 0 {
            return Err(invalid("eval-episodes", "at least 1", self.eval_episodes));
        }
        if !self.hand_over_failure_reward.is_finite() {
            return Err(invalid(
                "hand-over-failure-reward",
                "finite",
                self.hand_over_failure_reward,
            ));
        }
        if self.back_up_is_hand_over_failure && !self.env.agent_backs_up {
            return Err(invalid(
                "back-up-is-hand-over-failure",
                "set only with env.agent-backs-up = true (no agent backs up otherwise)",
                true,
            ));
        }
        if self.env.max_steps == Some(0) {
            return Err(invalid("env.max-steps", "at least 1", 0));
        }
        let decel = self.env.bev_stopping_decel;
        if !(decel.is_finite() && decel >= 0.0) {
            return Err(invalid(
                "env.bev-stopping-decel",
                "finite and at least 0",
                decel,
            ));
        }
        let rt = &self.runtime;
        if rt.batch_records == 0 || rt.batch_records as usize > proto::BATCH_K {
            return Err(invalid(
                "runtime.batch-records",
                &format!("in 1..={}", proto::BATCH_K),
                rt.batch_records,
            ));
        }
        if rt.window_batches == 0 {
            return Err(invalid(
                "runtime.window-batches",
                "at least 1",
                rt.window_batches,
            ));
        }
        for (key, v) in [
            ("runtime.checkpoint-every-s", rt.checkpoint_every_s),
            ("runtime.progress-every-s", rt.progress_every_s),
            ("runtime.startup-timeout-s", rt.startup_timeout_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(key, "finite and positive", v));
            }
        }
        Ok(())
    }

    /// Everything a run under strategies `s` needs checked before it starts: [`Self::validate`],
    /// then the learner's buffers against this machine's available memory.
    pub fn check_run(&self, s: Strategies) -> Result<(), ActorError> {
        self.validate()?;
        self.check_memory(s, available_memory())
    }

    /// Bytes the learner process allocates for its buffers up front under strategies `s`: the
    /// SAC replay, LNT's reset replay (a learned reset agent only) and the RND forward-state
    /// buffer (a trained predictor only), saturating.
    pub fn buffer_bytes(&self, s: Strategies) -> u64 {
        // The learner's replay as `build_trainer` sizes it (policy vectors only; the seed
        // does not change its size).
        let mut b = crate::local::trainer_config(self, 0).replay_bytes();
        if s.uses_reset_agent() {
            b = b.saturating_add(self.lnt.reset.replay_bytes());
        }
        if s.trains_predictor() {
            let per = sim::BEV_LEN as u64 + 4 * novelty::FEATURES as u64;
            b = b.saturating_add(
                (self.rnd_train.forward_buffer_capacity as u64).saturating_mul(per),
            );
        }
        b
    }

    /// Refuses buffers larger than `available` bytes (the machine's free memory; `None`
    /// where it cannot be read, which skips the check).
    pub fn check_memory(&self, s: Strategies, available: Option<u64>) -> Result<(), ActorError> {
        let need = self.buffer_bytes(s);
        match available {
            Some(have) if need > have => Err(ActorError::Invalid(format!(
                "the learner's buffers need {} MiB (learner.replay.capacity, lnt.reset.replay.capacity, rnd-train.forward-buffer-capacity), more than the {} MiB available",
                need >> 20,
                have >> 20
            ))),
            _ => Ok(()),
        }
    }
}

/// The memory this machine has available now (`MemAvailable` of `/proc/meminfo`; `None`
/// elsewhere).
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_profiles_pass() {
        assert!(LocalConfig::default().validate().is_ok());
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy");
        let mut files = Vec::new();
        for f in std::fs::read_dir(&dir).unwrap() {
            let p = f.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                files.push(p);
            } else if p.is_dir() && p.file_name().is_some_and(|n| n != "remote") {
                // A `reproduce --config-dir` folder: its profiles are run configurations too.
                for g in std::fs::read_dir(&p).unwrap() {
                    let q = g.unwrap().path();
                    if q.extension().is_some_and(|e| e == "toml") {
                        files.push(q);
                    }
                }
            }
        }
        for p in files {
            let c = LocalConfig::from_file(&p).unwrap();
            assert!(c.validate().is_ok(), "{}", p.display());
        }
    }

    #[test]
    fn a_bad_value_is_named_by_its_key() {
        type Break = fn(&mut LocalConfig);
        let cases: [(&str, Break); 11] = [
            ("learner.sac.net.hidden", |c| c.learner.sac.net.hidden = 0),
            ("learner.sac.lr", |c| c.learner.sac.lr = f32::NAN),
            ("lnt.reset.sac.batch-size", |c| {
                c.lnt.reset.sac.batch_size = 0
            }),
            ("[curriculum]", |c| {
                c.curriculum.lambda1 = c.curriculum.lambda2 + 1.0
            }),
            ("[rnd-train]", |c| c.rnd_train.batch_size = 0),
            ("sync-every", |c| c.sync_every = 0),
            ("hand-over-failure-reward", |c| {
                c.hand_over_failure_reward = f32::INFINITY
            }),
            ("env.bev-stopping-decel", |c| {
                c.env.bev_stopping_decel = -1.0
            }),
            ("back-up-is-hand-over-failure", |c| {
                c.back_up_is_hand_over_failure = true
            }),
            ("runtime.batch-records", |c| c.runtime.batch_records = 0),
            ("runtime.checkpoint-every-s", |c| {
                c.runtime.checkpoint_every_s = f64::NAN
            }),
        ];
        for (key, break_it) in cases {
            let mut c = LocalConfig::default();
            break_it(&mut c);
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(key), "{key}: {e}");
            assert!(!e.contains("invalid config"), "said once: {e}");
        }
    }

    #[test]
    fn buffers_larger_than_the_machine_are_refused() {
        use crate::method::{Method, MethodStrategies};
        let (ours, lnt, oracle) = (
            Method::Ours.strategies(),
            Method::Lnt.strategies(),
            Method::Oracle.strategies(),
        );
        let mut c = LocalConfig::default();
        assert!(c.check_memory(ours, Some(u64::MAX)).is_ok());
        assert!(c.check_memory(lnt, None).is_ok());
        c.learner.replay.capacity = 1_000_000_000_000;
        let e = c.check_memory(oracle, Some(24 << 30)).unwrap_err();
        assert!(e.to_string().contains("learner.replay.capacity"), "{e}");
        let base = LocalConfig::default();
        assert!(base.buffer_bytes(ours) > base.buffer_bytes(oracle));
        assert!(base.buffer_bytes(lnt) > base.buffer_bytes(oracle));
    }
}
