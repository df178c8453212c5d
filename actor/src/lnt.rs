//! Leave No Trace (Eysenbach et al. 2018) as a baseline: a second discrete-SAC agent, the
//! *reset agent*, learns to drive the car back along the reset route (the rest of the forward
//! route to the goal, then the return route to the next initial state) from a reset reward.
//! Before each forward action `a` is executed, the reset agent's `Q(s, a)` — the minimum of
//! its two online critics, the clipped double-Q estimate SAC itself uses — is compared with
//! `q-min`; below it the episode is aborted and `a` is not executed. The reset policy (not
//! the rule-based agent) then chooses {go, crawl, stop} on the whole way back; a collision,
//! a time-out, or stopping away from the initial state is a manual reset.
//!
//! Reset reward of one reset-phase step (weights in [`ResetRewardConfig`]):
//! `r = progress·Δd − collision·1c − unsafe-distance·1u + arrival·1a − step`, with `Δd` the
//! metres by which the step brought the car closer (along its route) to where it must stop —
//! the goal, then the initial state; negative when it drives on past the initial state, so
//! overshooting is not paid for — `1c` a collision, `1u` an unsafe
//! distance without a collision, `1a` the car stopped at the next initial state (close
//! enough for the next episode to start there without a teleport). A collision and an
//! arrival are terminal for the reset agent; a time-out is a truncation (bootstrapped);
//! reaching the goal is not terminal (the return follows, and its first state is `s'`).

use crate::episode::ResetStep;
use crate::error::ActorError;
use learner::{InferenceCritic, InferencePolicy, Trainer, TrainerConfig, Transition};
use novelty::{Rng64, SplitMix64};
pub use proto::LntStats;
use serde::{Deserialize, Serialize};
use sim::math::mix_seed;
use sim::{Action, Events, POLICY_OBS_LEN};

/// Weights of the reset reward (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct ResetRewardConfig {
    /// Per metre of progress towards the goal, then towards the initial state.
    pub progress: f32,
    /// On stopping at the next initial state.
    pub arrival: f32,
    /// On a collision (terminal).
    pub collision: f32,
    /// Per step closer than the safe distance to another vehicle (without a collision).
    pub unsafe_distance: f32,
    /// Per reset step (a time penalty).
    pub step: f32,
}

impl Default for ResetRewardConfig {
    fn default() -> Self {
        Self {
            progress: 0.1,
            arrival: 10.0,
            collision: 10.0,
            unsafe_distance: 0.5,
            step: 0.0,
        }
    }
}

/// The `lnt` section of a local run's config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct LntConfig {
    /// The reset agent and its replay (its `sac.net.obs-dim` is forced to the simulator's
    /// vector and its name to "reset"; seeds are derived from the run seed, apart from the
    /// forward agent's).
    pub reset: TrainerConfig,
    /// Abort when the reset agent's `min(Q1, Q2)(s, a)` of the forward action is below this.
    pub q_min: f32,
    /// The reset reward.
    pub reward: ResetRewardConfig,
}

impl Default for LntConfig {
    fn default() -> Self {
        Self {
            reset: TrainerConfig {
                name: "reset".to_owned(),
                ..TrainerConfig::default()
            },
            q_min: -1.0,
            reward: ResetRewardConfig::default(),
        }
    }
}

/// The reset agent: its learner and the actor's inference copies of its policy and critics.
#[derive(Debug)]
pub struct ResetAgent {
    trainer: Trainer,
    policy: InferencePolicy,
    critic: InferenceCritic,
    blob: Vec<u8>,
    rng: SplitMix64,
    q_min: f32,
    reward: ResetRewardConfig,
    sync_every: u64,
    synced_at: u64,
    stats: LntStats,
    q_sum: f64,
}

impl ResetAgent {
    /// The reset agent of run `seed`; the actor's copies are refreshed every `sync_every`
    /// of its updates.
    pub fn new(cfg: &LntConfig, sync_every: u64, seed: u64) -> Result<Self, ActorError> {
        let mut tcfg = cfg.reset.clone();
        "reset".clone_into(&mut tcfg.name);
        tcfg.sac.net.obs_dim = POLICY_OBS_LEN;
        tcfg.replay.bev_len = 0;
        tcfg.sample_seed = mix_seed(&[seed, 0x1a7, 1]);
        tcfg.sac.init_seed = mix_seed(&[seed, 0x1a7, 2]);
        if cfg.q_min.is_nan() {
            return Err(ActorError::Config {
                key: "lnt.q-min",
                why: "must not be NaN",
            });
        }
        let hidden = tcfg.sac.net.hidden;
        let trainer = Trainer::new(tcfg)?;
        let mut blob = Vec::new();
        trainer.export_policy(0, &mut blob);
        let policy = InferencePolicy::from_blob(POLICY_OBS_LEN, hidden, &blob)?;
        trainer.export_critics(0, &mut blob);
        let critic = InferenceCritic::from_blob(POLICY_OBS_LEN, hidden, &blob)?;
        Ok(Self {
            trainer,
            policy,
            critic,
            blob,
            rng: SplitMix64::new(mix_seed(&[seed, 0x1a7, 3])),
            q_min: cfg.q_min,
            reward: cfg.reward.clone(),
            sync_every: sync_every.max(1),
            synced_at: 0,
            stats: LntStats {
                q_lowest: f64::INFINITY,
                q_highest: f64::NEG_INFINITY,
                ..LntStats::default()
            },
            q_sum: 0.0,
        })
    }

    /// The reset reward of one reset-phase step.
    pub fn reward(&self, t: &ResetStep<'_>) -> f32 {
        let w = &self.reward;
        let collision = t.events.contains(Events::COLLISION);
        let unsafe_d = !collision && t.events.contains(Events::UNSAFE_DISTANCE);
        w.progress * t.progress
            - w.collision * f32::from(u8::from(collision))
            - w.unsafe_distance * f32::from(u8::from(unsafe_d))
            + w.arrival * f32::from(u8::from(t.arrived))
            - w.step
    }

    /// LNT's abort rule: the reset agent's `min(Q1, Q2)(obs, action)` is below `q-min`.
    pub fn should_abort(&mut self, obs: &[f32], action: Action) -> Result<bool, ActorError> {
        let q = self.critic.q(obs, action.index())?;
        let s = &mut self.stats;
        s.q_checks += 1;
        self.q_sum += f64::from(q);
        s.q_lowest = s.q_lowest.min(f64::from(q));
        s.q_highest = s.q_highest.max(f64::from(q));
        let abort = q < self.q_min;
        s.q_below += u64::from(abort);
        Ok(abort)
    }

    /// The reset policy's action (sampled, as SAC explores).
    pub fn act(&mut self, obs: &[f32]) -> Result<Action, ActorError> {
        let u = self.rng.next_f32();
        crate::policy::sample_action("reset", &mut self.policy, obs, u)
    }

    /// Learns from one reset-phase transition (reward from [`Self::reward`]).
    pub fn transition(&mut self, t: &ResetStep<'_>) -> Result<(), ActorError> {
        let reward = self.reward(t);
        self.trainer.insert(&Transition {
            obs: t.obs,
            bev: &[],
            action: t.action.index(),
            reward,
            next_obs: t.next_obs,
            done: t.done,
            truncated: t.truncated,
        })?;
        self.stats.reset_transitions += 1;
        self.stats.arrivals += u64::from(t.arrived);
        self.trainer.train_pending()?;
        let updates = self.trainer.agent().updates();
        if updates >= self.synced_at + self.sync_every {
            self.synced_at = updates;
            self.trainer.export_policy(updates, &mut self.blob);
            self.policy.load_blob(&self.blob)?;
            self.trainer.export_critics(updates, &mut self.blob);
            self.critic.load_blob(&self.blob)?;
        }
        Ok(())
    }

    /// The reset agent's learner.
    pub fn trainer(&self) -> &Trainer {
        &self.trainer
    }

    /// Counters so far.
    pub fn stats(&self) -> LntStats {
        let mut s = self.stats.clone();
        s.reset_updates = self.trainer.agent().updates();
        if s.q_checks > 0 {
            s.q_mean = self.q_sum / s.q_checks as f64;
        } else {
            s.q_lowest = 0.0;
            s.q_highest = 0.0;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reset_reward_terms() {
        let agent = ResetAgent::new(
            &LntConfig {
                reset: TrainerConfig {
                    sac: learner::SacConfig {
                        net: learner::NetConfig {
                            obs_dim: 1,
                            hidden: 8,
                        },
                        batch_size: 4,
                        threads: 1,
                        ..learner::SacConfig::default()
                    },
                    ..TrainerConfig::default()
                },
                ..LntConfig::default()
            },
            1,
            3,
        )
        .unwrap();
        let obs = [0.0f32; POLICY_OBS_LEN];
        let step = |progress, events, arrived| ResetStep {
            obs: &obs,
            action: Action::Go,
            next_obs: &obs,
            progress,
            events,
            arrived,
            done: false,
            truncated: false,
            to_goal: false,
        };
        let w = ResetRewardConfig::default();
        assert_eq!(agent.reward(&step(2.0, Events::empty(), false)), 0.2);
        assert_eq!(
            agent.reward(&step(
                0.0,
                Events::COLLISION | Events::UNSAFE_DISTANCE,
                false
            )),
            -w.collision
        );
        assert_eq!(
            agent.reward(&step(0.0, Events::UNSAFE_DISTANCE, false)),
            -w.unsafe_distance
        );
        assert_eq!(agent.reward(&step(0.0, Events::ARRIVED, true)), w.arrival);
        assert!(
            toml::from_str::<LntConfig>("q-min = -1.5\n[reward]\narrival = 3.0\n")
                .is_ok_and(|c| c.q_min == -1.5 && c.reward.arrival == 3.0)
        );
        assert!(toml::from_str::<LntConfig>("qmin = 1.0").is_err());
    }
}
