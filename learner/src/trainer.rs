//! `Trainer`: one SAC agent with its replay buffer, sampler and update schedule, plus the
//! optional forward-state predictor hook. It knows nothing about transports: the runtime feeds
//! it transitions and asks it for weights.

use crate::Rng;
use crate::config::TrainerConfig;
use crate::error::{Error, TrainError};
use crate::held::HeldStates;
use crate::predictor::{ForwardStateTrainer, PredictorError};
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
    /// Forward states not yet shown to the predictor (`predictor.hold-back`).
    held: HeldStates,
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
            held: HeldStates::new(0, 0),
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
        self.held = HeldStates::new(self.cfg.predictor.hold_back, q);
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
        self.show_predictor(t.bev)?;
        if self.ready() {
            self.credit += self.cfg.updates_per_insert;
        }
        Ok(())
    }

    /// The predictor with its credit, the held states and the halt slot, borrowed apart;
    /// `None` without a predictor.
    fn predictor_parts(&mut self) -> Option<(Learn<'_>, &mut HeldStates, &mut Option<String>)> {
        let Self {
            predictor,
            held,
            predictor_credit,
            halted,
            cfg,
            ..
        } = self;
        let learn = Learn {
            p: predictor.as_mut()?.as_mut(),
            credit: predictor_credit,
            rate: cfg.predictor.updates_per_insert,
        };
        Some((learn, held, halted))
    }

    /// Shows a forward state to the predictor now, or holds it back (`predictor.hold-back`)
    /// and shows the oldest held state instead once the hold is full. The predictor's
    /// schedule runs from its first state on: it does not wait for SAC's warm-up (an RND run
    /// that aborts early has few forward transitions to offer). It is credited per state
    /// shown, so held states cost no updates until they are learned.
    fn show_predictor(&mut self, bev: &[u8]) -> Result<(), Error> {
        let Some((mut learn, held, halted)) = self.predictor_parts() else {
            return Ok(());
        };
        let r = if held.holds() {
            held.hold(bev, |m| learn.state(m))
        } else {
            learn.state(bev)
        };
        r.map_err(|e| halt(halted, e))
    }

    /// The forward drive of an episode is over: `manual_reset` says whether the car then
    /// needed a manual reset before it reached the goal (a collision, in the forward phase
    /// or on the rule-based drive after an abort or a time-out, or a failure to reach the
    /// goal). Under `predictor.hold-back` the states still held are then learned (the drive
    /// was safe) or dropped (they led to the reset); otherwise a no-op.
    pub fn end_forward_drive(&mut self, manual_reset: bool) -> Result<(), Error> {
        if manual_reset {
            self.held.forget();
            return Ok(());
        }
        let Some((mut learn, held, halted)) = self.predictor_parts() else {
            return Ok(());
        };
        held.release_all(|m| learn.state(m))
            .map_err(|e| halt(halted, e))
    }

    /// Forward states held back from the predictor now (`predictor.hold-back`).
    pub fn held_states(&self) -> usize {
        self.held.count()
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
        let Some(p) = self.predictor.as_ref() else {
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
        self.show_predictor(bev)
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

/// The predictor, and the update credit it earns per state it learns.
struct Learn<'a> {
    p: &'a mut dyn ForwardStateTrainer,
    credit: &'a mut f64,
    rate: f64,
}

impl Learn<'_> {
    /// The predictor learns `mask` and is credited `rate` updates for it.
    fn state(&mut self, mask: &[u8]) -> Result<(), PredictorError> {
        self.p.observe(mask)?;
        *self.credit += self.rate;
        Ok(())
    }
}

/// A predictor failure halts the trainer (every later call reports it).
fn halt(halted: &mut Option<String>, e: PredictorError) -> Error {
    *halted = Some(e.to_string());
    TrainError::Predictor(e).into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{NetConfig, ReplayConfig, SacConfig};

    #[derive(Debug, Default)]
    struct Counting {
        observed: usize,
        steps: usize,
        /// The first byte of every mask learned.
        learned: std::sync::Arc<std::sync::Mutex<Vec<u8>>>,
    }
    impl ForwardStateTrainer for Counting {
        fn bev_len(&self) -> usize {
            5
        }
        fn observe(&mut self, bev: &[u8]) -> Result<(), crate::predictor::PredictorError> {
            assert_eq!(bev.len(), 5);
            self.observed += 1;
            self.learned.lock().unwrap().push(bev[0]);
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
                ..Default::default()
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

    /// Under `hold-back` 3 a state is learned three forward steps later, the held states
    /// are learned when the drive ends safely and dropped when it ends in a manual reset,
    /// and the predictor is credited only for the states it learned.
    #[test]
    fn held_states_are_learned_after_a_safe_drive_and_dropped_before_a_reset() -> Result<(), Error>
    {
        let mut c = cfg();
        c.predictor.hold_back = 3;
        c.predictor.updates_per_insert = 1.0;
        let learned = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let mut t = Trainer::new(c)?.with_predictor(Box::new(Counting {
            learned: learned.clone(),
            ..Counting::default()
        }))?;
        let o = [0.1f32, 0.2, 0.3];
        let insert = |t: &mut Trainer, k: u8| {
            let bev = [k; 5];
            t.insert(&Transition {
                obs: &o,
                bev: &bev,
                action: 1,
                reward: 0.0,
                next_obs: &o,
                done: false,
                truncated: false,
            })
        };
        for k in 1..=5 {
            insert(&mut t, k)?;
        }
        assert_eq!(*learned.lock().unwrap(), vec![1, 2]);
        assert_eq!(t.held_states(), 3);
        t.end_forward_drive(true)?; // 3, 4, 5 led to a manual reset
        assert_eq!(t.held_states(), 0);
        for k in 6..=7 {
            insert(&mut t, k)?;
        }
        t.observe_state(&[8; 5])?; // the state an abort stopped at is held too
        assert_eq!(*learned.lock().unwrap(), vec![1, 2]);
        t.end_forward_drive(false)?;
        assert_eq!(*learned.lock().unwrap(), vec![1, 2, 6, 7, 8]);
        t.train_pending()?;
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
