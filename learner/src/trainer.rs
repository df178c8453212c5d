//! `Trainer`: one SAC agent with its replay buffer, sampler and update schedule, plus the
//! optional forward-state predictor hook. It knows nothing about transports: the runtime feeds
//! it transitions and asks it for weights.

use crate::Rng;
use crate::config::TrainerConfig;
use crate::error::{Error, TrainError};
use crate::predictor::ForwardStateTrainer;
use crate::replay::{Batch, ReplayBuffer, Transition};
use crate::sac::{SacAgent, UpdateStats};

/// The SAC and predictor update counts at a weight refresh ([`Trainer::weights_due`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WeightsMark {
    /// SAC updates.
    pub sac: u64,
    /// Predictor updates.
    pub predictor: u64,
}

/// An agent, its replay buffer and its schedule.
#[derive(Debug)]
pub struct Trainer {
    pub(crate) cfg: TrainerConfig,
    pub(crate) agent: SacAgent,
    pub(crate) replay: ReplayBuffer,
    batch: Batch,
    pub(crate) rng: Rng,
    /// SAC steps owed to the inserted transitions.
    pub(crate) credit: f64,
    pub(crate) predictor: Option<Box<dyn ForwardStateTrainer>>,
    pub(crate) predictor_credit: f64,
    pub(crate) predictor_updates: u64,
    pub(crate) halted: Option<String>,
    last_stats: Option<UpdateStats>,
}

impl Trainer {
    /// Builds the agent and preallocates the replay buffer and the batch.
    pub fn new(cfg: TrainerConfig) -> Result<Self, Error> {
        cfg.validate(&cfg.name)?;
        let agent = SacAgent::new(&cfg.sac)?;
        let d = cfg.sac.net.obs_dim;
        Ok(Self {
            replay: ReplayBuffer::new(&cfg.replay, d),
            batch: Batch::new(cfg.sac.batch_size, d, 0),
            rng: Rng::new(cfg.sample_seed),
            credit: 0.0,
            predictor: None,
            predictor_credit: 0.0,
            predictor_updates: 0,
            halted: None,
            last_stats: None,
            agent,
            cfg,
        })
    }

    /// Attaches the forward-state predictor: it observes the BEV mask of every inserted
    /// transition and is stepped `cfg.predictor.updates-per-insert` times per insert.
    pub fn with_predictor(mut self, p: Box<dyn ForwardStateTrainer>) -> Result<Self, Error> {
        let (r, q) = (self.replay.bev_len(), p.bev_len());
        if r != 0 && r != q {
            return Err(Error::Config(format!(
                "replay.bev-len {r} differs from the predictor's mask length {q}"
            )));
        }
        self.predictor = Some(p);
        Ok(self)
    }

    /// Copies a transition into the replay buffer (its mask only if the buffer stores masks),
    /// shows the mask to the predictor, and credits the update schedule.
    pub fn insert(&mut self, t: &Transition<'_>) -> Result<(), Error> {
        if let Some(p) = &self.predictor
            && t.bev.len() != p.bev_len()
        {
            return Err(crate::error::ReplayError::FieldLength {
                field: "bev",
                expected: p.bev_len(),
                found: t.bev.len(),
            }
            .into());
        }
        self.replay.insert(t)?;
        if let Some(p) = self.predictor.as_mut()
            && let Err(e) = p.observe(t.bev)
        {
            self.halted = Some(e.to_string());
            return Err(TrainError::Predictor(e).into());
        }
        if self.ready() {
            self.credit += self.cfg.updates_per_insert;
        }
        // The predictor's schedule runs from its first state on: it does not wait for SAC's
        // warm-up (an RND run that aborts early has few forward transitions to offer).
        if self.predictor.is_some() {
            self.predictor_credit += self.cfg.predictor.updates_per_insert;
        }
        Ok(())
    }

    /// A transition for SAC's replay only: the predictor neither sees its state nor counts
    /// it towards its schedule (the rule-based drive between an abort and the goal, whose
    /// states must stay out of the predictor's training, as the paper's reset buffers do).
    pub fn insert_replay_only(&mut self, t: &Transition<'_>) -> Result<(), Error> {
        self.replay.insert(t)?;
        if self.ready() {
            self.credit += self.cfg.updates_per_insert;
        }
        Ok(())
    }

    /// A forward-phase state without a transition — the state a novelty abort stopped at,
    /// where no action was taken: the predictor learns it (the car got there) and is
    /// credited as for an inserted transition; SAC and the replay are untouched. A no-op
    /// without a predictor.
    pub fn observe_state(&mut self, bev: &[u8]) -> Result<(), Error> {
        self.check_halted()?;
        let Some(p) = self.predictor.as_mut() else {
            return Ok(());
        };
        if bev.len() != p.bev_len() {
            return Err(crate::error::ReplayError::FieldLength {
                field: "bev",
                expected: p.bev_len(),
                found: bev.len(),
            }
            .into());
        }
        if let Err(e) = p.observe(bev) {
            self.halted = Some(e.to_string());
            return Err(TrainError::Predictor(e).into());
        }
        self.predictor_credit += self.cfg.predictor.updates_per_insert;
        Ok(())
    }

    /// True once the buffer holds `warmup` transitions.
    pub fn ready(&self) -> bool {
        self.replay.len() >= self.cfg.warmup.max(1)
    }

    /// Runs the SAC and predictor steps owed by the inserts so far; returns the SAC steps.
    pub fn train_pending(&mut self) -> Result<usize, Error> {
        let mut n = 0;
        while self.credit >= 1.0 {
            self.train_step()?;
            self.credit -= 1.0;
            n += 1;
        }
        while self.predictor_credit >= 1.0 {
            self.train_predictor()?;
            self.predictor_credit -= 1.0;
        }
        Ok(n)
    }

    fn check_halted(&self) -> Result<(), TrainError> {
        match &self.halted {
            Some(msg) => Err(TrainError::Halted(msg.clone())),
            None => Ok(()),
        }
    }

    /// One SAC gradient step on a freshly sampled batch. A failure halts the trainer: every
    /// later step and checkpoint is refused, so the last good checkpoint stays the last one.
    pub fn train_step(&mut self) -> Result<UpdateStats, Error> {
        self.check_halted()?;
        self.replay.sample(&mut self.rng, &mut self.batch)?;
        match self.agent.update(&self.batch) {
            Ok(s) => {
                self.last_stats = Some(s);
                Ok(s)
            }
            Err(e) => {
                self.halted = Some(e.to_string());
                Err(e.into())
            }
        }
    }

    /// One predictor step (no-op without a predictor).
    pub fn train_predictor(&mut self) -> Result<Option<f32>, Error> {
        self.check_halted()?;
        let Some(p) = self.predictor.as_mut() else {
            return Ok(None);
        };
        match p.step() {
            Ok(loss) if loss.is_finite() => {
                self.predictor_updates += 1;
                Ok(Some(loss))
            }
            Ok(loss) => {
                let e = TrainError::NonFiniteLoss {
                    loss: "predictor",
                    value: loss,
                    update: self.predictor_updates,
                };
                self.halted = Some(e.to_string());
                Err(e.into())
            }
            Err(e) => {
                self.halted = Some(e.to_string());
                Err(TrainError::Predictor(e).into())
            }
        }
    }

    /// Where the weights stood when they were last given to the actors.
    pub fn weights_mark(&self) -> WeightsMark {
        WeightsMark {
            sac: self.agent.updates(),
            predictor: self.predictor_updates,
        }
    }

    /// Whether the actors' copies are due a refresh since `mark`: `sync_every` SAC updates,
    /// or — for the predictor, which trains when no SAC update does (an RND run that aborts
    /// every episode early inserts few transitions) — as many predictor updates as its
    /// schedule takes over the same inserted states (at least one).
    pub fn weights_due(&self, mark: &WeightsMark, sync_every: u64) -> bool {
        if self.agent.updates() >= mark.sac + sync_every {
            return true;
        }
        if self.predictor.is_none() {
            return false;
        }
        let ratio = self.cfg.predictor.updates_per_insert / self.cfg.updates_per_insert.max(1e-9);
        let every = ((sync_every as f64 * ratio).round() as u64).max(1);
        self.predictor_updates >= mark.predictor + every
    }

    /// Writes the current policy blob (see [`crate::blob`]).
    pub fn export_policy(&self, version: u64, out: &mut Vec<u8>) {
        self.agent.export_policy(version, out);
    }

    /// Writes the current critic pair blob (see [`SacAgent::export_critics`]).
    pub fn export_critics(&self, version: u64, out: &mut Vec<u8>) {
        self.agent.export_critics(version, out);
    }

    /// Appends the predictor's weight blob to `out`; false without a predictor.
    pub fn export_predictor(&self, out: &mut Vec<u8>) -> bool {
        match &self.predictor {
            Some(p) => {
                p.export(out);
                true
            }
            None => false,
        }
    }

    /// The agent.
    pub fn agent(&self) -> &SacAgent {
        &self.agent
    }

    /// The replay buffer.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// The configuration.
    pub fn config(&self) -> &TrainerConfig {
        &self.cfg
    }

    /// Stats of the last successful SAC step.
    pub fn last_stats(&self) -> Option<UpdateStats> {
        self.last_stats
    }

    /// Predictor steps taken.
    pub fn predictor_updates(&self) -> u64 {
        self.predictor_updates
    }

    /// Why the trainer halted, if it did.
    pub fn halted(&self) -> Option<&str> {
        self.halted.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{NetConfig, ReplayConfig, SacConfig};

    #[derive(Debug, Default)]
    struct Counting {
        observed: usize,
        steps: usize,
    }
    impl ForwardStateTrainer for Counting {
        fn bev_len(&self) -> usize {
            5
        }
        fn observe(&mut self, bev: &[u8]) -> Result<(), crate::predictor::PredictorError> {
            assert_eq!(bev.len(), 5);
            self.observed += 1;
            Ok(())
        }
        fn step(&mut self) -> Result<f32, crate::predictor::PredictorError> {
            self.steps += 1;
            Ok(0.5)
        }
        fn export(&self, _out: &mut Vec<u8>) {}
        fn save(&self, _dir: &std::path::Path) -> Result<(), crate::predictor::PredictorError> {
            Ok(())
        }
        fn load(&mut self, _dir: &std::path::Path) -> Result<(), crate::predictor::PredictorError> {
            Ok(())
        }
    }

    fn cfg() -> TrainerConfig {
        TrainerConfig {
            sac: SacConfig {
                net: NetConfig {
                    obs_dim: 3,
                    hidden: 8,
                },
                batch_size: 4,
                threads: 1,
                ..SacConfig::default()
            },
            replay: ReplayConfig {
                capacity: 64,
                bev_len: 5,
            },
            warmup: 4,
            predictor: crate::config::PredictorSchedule {
                updates_per_insert: 0.5,
            },
            ..TrainerConfig::default()
        }
    }

    #[test]
    fn schedule_follows_the_ratios_after_warmup() -> Result<(), Error> {
        let mut t = Trainer::new(cfg())?.with_predictor(Box::new(Counting::default()))?;
        let o = [0.1f32, 0.2, 0.3];
        let bev = [1u8; 5];
        let tr = Transition {
            obs: &o,
            bev: &bev,
            action: 1,
            reward: 0.0,
            next_obs: &o,
            done: false,
            truncated: false,
        };
        let mut steps = 0;
        for _ in 0..10 {
            t.insert(&tr)?;
            steps += t.train_pending()?;
        }
        // SAC is ready from the 4th insert on: 7 credited inserts. The predictor's credit
        // (0.5 per insert) runs from the first insert: it does not wait for SAC's warm-up.
        assert_eq!(steps, 7);
        assert_eq!(t.agent().updates(), 7);
        assert_eq!(t.predictor_updates(), 5);
        Ok(())
    }

    #[test]
    fn non_finite_loss_halts() -> Result<(), Error> {
        let mut t = Trainer::new(TrainerConfig { warmup: 1, ..cfg() })?;
        let o = [0.1f32, 0.2, 0.3];
        let bev = [1u8; 5];
        let tr = Transition {
            obs: &o,
            bev: &bev,
            action: 0,
            reward: 3e38,
            next_obs: &o,
            done: true,
            truncated: false,
        };
        t.insert(&tr)?;
        let before: Vec<f32> = t
            .agent()
            .named_parameters()
            .iter()
            .flat_map(|n| n.data.to_vec())
            .collect();
        let err = t.train_step();
        assert!(
            matches!(
                err,
                Err(Error::Train(TrainError::NonFiniteLoss {
                    loss: "critic",
                    ..
                }))
            ),
            "{err:?}"
        );
        let after: Vec<f32> = t
            .agent()
            .named_parameters()
            .iter()
            .flat_map(|n| n.data.to_vec())
            .collect();
        assert_eq!(before, after, "parameters untouched");
        assert!(matches!(
            t.train_step(),
            Err(Error::Train(TrainError::Halted(_)))
        ));
        Ok(())
    }
}
