//! A whole training run in one process: the episode state machine with the learner (SAC,
//! RND predictor) and the curriculum (reset buffers, `e_i`, informative set) in the same
//! address space. The actor keeps inference copies of the policy and of RND and refreshes
//! them from the learner's weight blobs every `sync-every` updates — the same data flow as
//! the distributed runtime, without the transport.

use crate::curves::{
    CurriculumPoint, CurveConfig, Curves, EvalPoint, NoveltyMap, NoveltyState, novelty_map,
};
use crate::episode::{
    AbortedState, Brain, EpisodeRunner, Evaluation, ResetStep, RunCounters, Scenarios, Step,
    evaluate,
};
use crate::error::{ActorError, ConfigFileError};
use crate::lnt::{LntConfig, ResetAgent};
use crate::method::{AbortRule, Driver, Method, MethodStrategies, NextInitialState, Strategies};
use crate::policy::{action_of, sample_action};
use crate::priming::{Primed, Unit};
use crate::reset_drive::{HandOverLearning, ResetDriveLearning};
use learner::{InferencePolicy, RndPredictor, Trainer, TrainerConfig, Transition};
use novelty::{
    CurriculumConfig, InitialStateSampler, InitialStateSet, ResetBuffers, Rnd, RndConfig, Rng64,
    SplitMix64, TrainConfig,
};
pub use proto::LocalSummary;
use serde::{Deserialize, Serialize};
use sim::math::mix_seed;
use sim::{Action, BEV_CHANNELS, EnvConfig, POLICY_OBS_LEN, Task};

/// Everything configurable about a local run (one TOML under `deploy/`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct LocalConfig {
    /// The simulator.
    pub env: EnvConfig,
    /// SAC and its replay (its `sac.net.obs-dim` is forced to the simulator's vector).
    pub learner: TrainerConfig,
    /// RND networks.
    pub rnd: RndConfig,
    /// RND predictor training (its batch size; the schedule is `learner.predictor`).
    pub rnd_train: TrainConfig,
    /// Reset buffers and the informative set.
    pub curriculum: CurriculumConfig,
    /// SAC updates between refreshes of the actor's policy and RND copies.
    pub sync_every: u64,
    /// Evaluation episodes at the end (external resets).
    pub eval_episodes: usize,
    /// Evaluate with the most probable action (true) or by sampling the policy (false).
    pub eval_greedy: bool,
    /// The distributed runtime (`spawn-actors`); ignored by local runs.
    pub runtime: RuntimeConfig,
    /// Periodic evaluation and novelty maps of local runs (learning-curve figures).
    pub curves: CurveConfig,
    /// LNT's reset agent, abort threshold and reset reward (used by `lnt` only).
    pub lnt: LntConfig,
    /// Whether SAC also learns from the rule-based drive that takes the car on to the goal
    /// after an abort or a time-out (its transitions go to the replay, never to the RND
    /// predictor). A deviation from the paper's Algorithm 1, whose forward buffer holds
    /// forward-policy transitions only; off by default (and then left out of the settings
    /// digest).
    #[serde(skip_serializing_if = "ResetDriveLearning::is_off")]
    pub learn_from_reset_drive: ResetDriveLearning,
    /// Whether SAC learns each novelty abort's hand-over as one terminal transition: the
    /// aborted state, the rule-based agent's first action there, and the discounted return
    /// of its drive on to the goal (or to the crash or time-out that ends it) as the reward,
    /// so that driving into the frontier is worth what the hand-over then earns. A
    /// deviation from Algorithm 1 (the novelty issue's "learn from the aborted step"); off
    /// by default and then left out of the settings digest.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub bootstrap_aborts: bool,
    /// When a novelty abort's hand-over ends in a manual reset (the rule-based agent
    /// crashed or ran out of steps on its way to the goal), SAC learns the aborted state as
    /// terminal with this reward, one transition per action: the forward policy learns to
    /// keep out of the states the rule-based agent cannot save the car from. A deviation
    /// from Algorithm 1 (the novelty issue's "learn from the aborted step"); 0 (off) by
    /// default and then left out of the settings digest.
    #[serde(skip_serializing_if = "is_zero")]
    pub hand_over_failure_reward: f32,
    /// With the rule-based agent backing out of standoffs (`env.agent-backs-up`): a novelty
    /// abort's hand-over in which it had to back up is learned as a failed one
    /// (`hand-over-failure-reward`), though it reached the goal without a manual reset —
    /// the abort came too late for any forward driver, as when the agent stood until its
    /// budget ran out. Needs `env.agent-backs-up`; inert while `hand-over-failure-reward` is
    /// 0. `false` (the default) is left out of the settings digest.
    #[serde(skip_serializing_if = "is_false")]
    pub back_up_is_hand_over_failure: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(x: &f32) -> bool {
    *x == 0.0
}

/// Settings of the distributed runtime.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct RuntimeConfig {
    /// Transitions per shared-memory batch.
    pub batch_records: u32,
    /// Batches each actor may have in flight to the learner.
    pub window_batches: u32,
    /// Actors wait for the learner's credit (no drops) instead of letting the transport
    /// drop and count transitions the learner has no room for.
    pub lossless: bool,
    /// Seconds between learner checkpoints.
    pub checkpoint_every_s: f64,
    /// Seconds between lines of `metrics.jsonl` (and terminal progress updates).
    pub progress_every_s: f64,
    /// Seconds a process waits for its peers to come up before giving up.
    pub startup_timeout_s: f64,
}

impl Default for RuntimeConfig {
    fn default() -> Self {
        Self {
            batch_records: 16,
            window_batches: 4,
            lossless: true,
            checkpoint_every_s: 60.0,
            progress_every_s: 1.0,
            startup_timeout_s: 60.0,
        }
    }
}

impl LocalConfig {
    /// Reads a configuration from a TOML file (`deploy/profile-*.toml`); unknown keys and
    /// wrong types are refused, naming the file and the place. A file may start from another
    /// profile with a top-level `extends = "profile-cpu.toml"` (a path relative to the file's
    /// folder): its keys are laid over the base's, table by table, so a variant profile holds
    /// only what it changes.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ConfigFileError> {
        let table = read_profile(path, 0)?;
        table.try_into().map_err(|e| ConfigFileError::Parse {
            path: path.to_owned(),
            source: Box::new(e),
        })
    }

    /// What SAC learns from the rule-based agent's drives under these settings, for a run
    /// whose forward policy is trained (`learns`; nothing otherwise). Both brains, the
    /// in-process and the distributed actor's, hold this one value.
    pub fn hand_over_learning(&self, learns: bool) -> HandOverLearning {
        HandOverLearning::new(
            learns,
            self.learn_from_reset_drive,
            self.bootstrap_aborts,
            self.learner.sac.gamma,
            self.hand_over_failure_reward,
            self.back_up_is_hand_over_failure,
        )
    }
}

/// Base profiles one file may stack (a chain longer than this is taken for a cycle).
const MAX_EXTENDS: usize = 4;

/// `path`'s TOML table with its `extends` chain resolved.
fn read_profile(path: &std::path::Path, depth: usize) -> Result<toml::Table, ConfigFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigFileError::Read {
        path: path.to_owned(),
        source,
    })?;
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| ConfigFileError::Parse {
        path: path.to_owned(),
        source: Box::new(e),
    })?;
    let Some(base) = table.remove("extends") else {
        return Ok(table);
    };
    let bad = |why| ConfigFileError::Extends {
        path: path.to_owned(),
        why,
    };
    let toml::Value::String(base) = base else {
        return Err(bad("must be a file name"));
    };
    if depth >= MAX_EXTENDS {
        return Err(bad("chain is too long (a cycle?)"));
    }
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    let mut merged = read_profile(&dir.join(base), depth + 1)?;
    overlay(&mut merged, table);
    Ok(merged)
}

/// Lays `top`'s keys over `base`'s: tables merge key by key, anything else replaces.
fn overlay(base: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => overlay(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

impl Default for LocalConfig {
    fn default() -> Self {
        Self {
            env: EnvConfig::default(),
            learner: TrainerConfig::default(),
            rnd: RndConfig::default(),
            rnd_train: TrainConfig::default(),
            curriculum: CurriculumConfig::default(),
            sync_every: 50,
            eval_episodes: 100,
            eval_greedy: true,
            runtime: RuntimeConfig::default(),
            curves: CurveConfig::default(),
            lnt: LntConfig::default(),
            learn_from_reset_drive: ResetDriveLearning::Off,
            bootstrap_aborts: false,
            hand_over_failure_reward: 0.0,
            back_up_is_hand_over_failure: false,
        }
    }
}

/// The learner's configuration in run `seed`: the profile's, on the simulator's policy vector
/// and with the run's seeds. A resumed learner is built from it too, so a checkpoint of
/// another shape is refused rather than run ([`Trainer::load_latest`]).
pub fn trainer_config(cfg: &LocalConfig, seed: u64) -> learner::TrainerConfig {
    let mut tcfg = cfg.learner.clone();
    tcfg.sac.net.obs_dim = POLICY_OBS_LEN;
    tcfg.replay.bev_len = 0;
    tcfg.sample_seed = mix_seed(&[seed, 1]);
    tcfg.sac.init_seed = mix_seed(&[seed, 2]);
    tcfg
}

/// The learner of run `seed` on `task` under `strategies`: SAC on the simulator's policy
/// vector, with the RND predictor attached where the strategies train one. Every process of
/// a run builds it the same way, so seeds (and the RND target network) agree. Measuring
/// the novelty unit gives up with [`ActorError::Stopped`] once `stop` returns true.
pub fn build_trainer(
    task: Task,
    strategies: Strategies,
    cfg: &LocalConfig,
    seed: u64,
    stop: &dyn Fn() -> bool,
) -> Result<Trainer, ActorError> {
    let trainer = Trainer::new(trainer_config(cfg, seed))?;
    if !strategies.trains_predictor() {
        return Ok(trainer);
    }
    let (predictor, _) = build_predictor(task, cfg, seed, Unit::Measure(stop))?;
    Ok(trainer.with_predictor(Box::new(predictor))?)
}

/// The RND predictor trainer of run `seed` on `task`; under `primed` novelty units its input
/// normaliser is primed and frozen, its unit fixed and the initial states taught
/// ([`crate::priming`]) before training; with what priming measured.
pub fn build_predictor(
    task: Task,
    cfg: &LocalConfig,
    seed: u64,
    unit: Unit<'_>,
) -> Result<(RndPredictor, Option<Primed>), ActorError> {
    let mut p = RndPredictor::new(
        rnd_config(cfg, seed),
        cfg.rnd_train.clone(),
        BEV_CHANNELS,
        mix_seed(&[seed, 4]),
    )?;
    let primed = if cfg.rnd.calibration_source == novelty::Source::Primed {
        crate::priming::prime(p.rnd_mut(), task, &cfg.env, &cfg.rnd_train, seed, unit)?
    } else {
        None
    };
    Ok((p, primed))
}

/// An inference copy of run `seed`'s RND (same target network as the learner's).
pub fn build_rnd(cfg: &LocalConfig, seed: u64) -> Result<Rnd, ActorError> {
    Ok(Rnd::new(rnd_config(cfg, seed), BEV_CHANNELS)?)
}

fn rnd_config(cfg: &LocalConfig, seed: u64) -> RndConfig {
    RndConfig {
        seed: mix_seed(&[seed, 3]),
        ..cfg.rnd.clone()
    }
}

/// The informative set is scored from reset buffers, which only novelty-aborting methods keep.
const INFORMATIVE_WITHOUT_NOVELTY: ActorError = ActorError::Config {
    key: "method",
    why: "draws from the informative set without novelty aborts (no reset buffers to score it)",
};

/// The learning side of a local run.
#[derive(Debug)]
pub struct LocalBrain {
    trainer: Trainer,
    policy: InferencePolicy,
    blob: Vec<u8>,
    rnd: Option<Rnd>,
    resets: Option<ResetBuffers>,
    sampler: Option<Box<dyn InitialStateSampler>>,
    set: InitialStateSet,
    rng: SplitMix64,
    e_samples: usize,
    /// `curriculum.uniform-mix`
    uniform_mix: f32,
    /// `curriculum.units`
    units: novelty::Units,
    bev: Vec<u8>,
    sync_every: u64,
    synced_at: learner::WeightsMark,
    hidden: usize,
    lnt: Option<ResetAgent>,
    /// [`Strategies::trains_policy`]: forward transitions are trained on.
    learns: bool,
    /// What SAC learns from the rule-based agent's drives.
    hand_over: HandOverLearning,
}

impl LocalBrain {
    /// The calibration scale, whether it is anchored, and the informative-set size now.
    pub fn novelty_state(&self) -> NoveltyState {
        NoveltyState {
            scale: self.rnd.as_ref().map_or(0.0, Rnd::calibration_scale),
            anchored: self.rnd.as_ref().is_some_and(Rnd::calibration_anchored),
            set: if self.sampler.is_some() {
                u16::try_from(self.set.len()).unwrap_or(u16::MAX)
            } else {
                0
            },
        }
    }

    /// Builds learner, RND (where the strategies abort on novelty) and curriculum for `task`.
    pub fn new(
        task: Task,
        s: Strategies,
        cfg: &LocalConfig,
        seed: u64,
    ) -> Result<Self, ActorError> {
        let num_initial_states = sim::tasks::TaskSpec::build(task).initial_states.len();
        let trainer = build_trainer(task, s, cfg, seed, &|| false)?;
        let hidden = trainer.config().sac.net.hidden;
        let (mut rnd, mut resets) = (None, None);
        if s.abort == AbortRule::Novelty {
            let mut local = build_rnd(cfg, seed)?;
            // The actor's copy starts from the learner's (primed normaliser, fixed unit).
            let mut blob = Vec::new();
            if trainer.export_predictor(&mut blob) {
                local.import(&blob)?;
            }
            resets = Some(ResetBuffers::new(
                &local,
                num_initial_states,
                cfg.curriculum.reset_buffer_capacity,
            )?);
            rnd = Some(local);
        }
        let lnt = if s.uses_reset_agent() {
            Some(ResetAgent::new(&cfg.lnt, cfg.sync_every, seed)?)
        } else {
            None
        };
        let sampler = if s.next == NextInitialState::Informative {
            if rnd.is_none() {
                return Err(INFORMATIVE_WITHOUT_NOVELTY);
            }
            Some(novelty::sampler(&cfg.curriculum)?)
        } else {
            None
        };
        let mut blob = Vec::new();
        trainer.export_policy(0, &mut blob);
        let policy = InferencePolicy::from_blob(POLICY_OBS_LEN, hidden, &blob)?;
        Ok(Self {
            trainer,
            policy,
            blob,
            rnd,
            resets,
            sampler,
            set: InitialStateSet::new(),
            rng: SplitMix64::new(mix_seed(&[seed, 5])),
            e_samples: cfg.curriculum.e_samples,
            uniform_mix: cfg.curriculum.uniform_mix,
            units: cfg.curriculum.units,
            bev: vec![0; sim::BEV_LEN],
            sync_every: cfg.sync_every.max(1),
            synced_at: learner::WeightsMark::default(),
            hidden,
            lnt,
            learns: s.trains_policy(),
            hand_over: cfg.hand_over_learning(s.trains_policy()),
        })
    }

    /// A rule-based transition for SAC's replay only (never the predictor), then the
    /// updates it is owed.
    fn learn_replay_only(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        self.trainer.insert_replay_only(&transition(t, &[]))?;
        self.trainer.train_pending()?;
        self.sync()
    }

    fn sync(&mut self) -> Result<(), ActorError> {
        if !self.trainer.weights_due(&self.synced_at, self.sync_every) {
            return Ok(());
        }
        self.synced_at = self.trainer.weights_mark();
        let updates = self.synced_at.sac;
        self.trainer.export_policy(updates, &mut self.blob);
        self.policy.load_blob(&self.blob)?;
        if let Some(rnd) = self.rnd.as_mut()
            && self.trainer.export_predictor(&mut self.blob)
        {
            rnd.import(&self.blob)?;
        }
        Ok(())
    }

    /// The learner.
    pub fn trainer(&self) -> &Trainer {
        &self.trainer
    }

    /// The actor's current policy copy.
    pub fn policy_mut(&mut self) -> &mut InferencePolicy {
        &mut self.policy
    }

    /// Hidden width of the policy.
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// The curriculum after `episode` episodes: every initial state's `e_i` of the last
    /// refresh, buffer size and the informative set (`None` without reset buffers).
    pub fn curriculum_point(&self, episode: u64) -> Option<CurriculumPoint> {
        let (resets, rnd) = (self.resets.as_ref()?, self.rnd.as_ref()?);
        let units = self
            .sampler
            .as_ref()
            .map_or(novelty::Units::Calibrated, |_| self.units);
        let e = resets.informativeness();
        let _ = rnd;
        Some(CurriculumPoint {
            episode,
            e_raw: e.iter().map(|x| x.map(|n| n.raw)).collect(),
            e: e.iter().map(|x| x.map(|n| n.get(units))).collect(),
            len: (0..resets.num_initial_states())
                .map(|i| resets.len(i).map_or(0, |l| l as u32))
                .collect(),
            set: self
                .set
                .members()
                .iter()
                .map(|&i| u16::try_from(i).unwrap_or(u16::MAX))
                .collect(),
        })
    }

    /// The actor's RND copy (methods with novelty aborts).
    pub fn rnd(&self) -> Option<&Rnd> {
        self.rnd.as_ref()
    }

    /// LNT's reset agent (`lnt` only).
    pub fn reset_agent(&self) -> Option<&ResetAgent> {
        self.lnt.as_ref()
    }

    fn reset_agent_mut(&mut self) -> Result<&mut ResetAgent, ActorError> {
        self.lnt.as_mut().ok_or(ActorError::NoResetAgent)
    }
}

/// The learner's record of an episode step (`bev` empty where no predictor learns it).
fn transition<'a>(t: &Step<'a>, bev: &'a [u8]) -> Transition<'a> {
    Transition {
        obs: t.obs,
        bev,
        action: t.action.index(),
        reward: t.reward,
        next_obs: t.next_obs,
        done: t.done,
        truncated: t.truncated,
    }
}

impl Brain for LocalBrain {
    fn act(&mut self, obs: &[f32]) -> Result<Action, ActorError> {
        let u = self.rng.next_f32();
        sample_action("forward", &mut self.policy, obs, u)
    }

    fn forward_bev(&mut self) -> Result<&mut [u8], ActorError> {
        Ok(&mut self.bev)
    }

    fn should_abort(&mut self) -> Result<bool, ActorError> {
        match &self.rnd {
            Some(r) => Ok(r.should_abort(&self.bev)?),
            None => Ok(false),
        }
    }

    fn forward_drive_ended(&mut self, manual_reset: bool) -> Result<(), ActorError> {
        if !self.learns {
            return Ok(());
        }
        self.trainer.end_forward_drive(manual_reset)?;
        self.trainer.train_pending()?;
        self.sync()
    }

    fn aborted_state(&mut self, _s: &AbortedState<'_>) -> Result<(), ActorError> {
        self.trainer.observe_state(&self.bev)?;
        self.trainer.train_pending()?;
        self.sync()
    }

    fn forward_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        if !self.learns {
            return Ok(());
        }
        let bev: &[u8] = if t.bev_rendered && self.rnd.is_some() {
            &self.bev
        } else {
            &[]
        };
        self.trainer.insert(&transition(t, bev))?;
        self.trainer.train_pending()?;
        self.sync()
    }

    fn hand_over_learning(&self) -> HandOverLearning {
        self.hand_over
    }

    fn reset_drive_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        // The runner asks `hand_over_learning` per drive; this guards other callers.
        if !self.hand_over.learns_any_reset_drive() {
            return Ok(());
        }
        self.learn_replay_only(t)
    }

    fn aborted_return(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        if self.hand_over.abort_bootstrap().is_none() {
            return Ok(());
        }
        self.learn_replay_only(t)
    }

    fn failed_hand_over(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        if self.hand_over.failure_reward().is_none() {
            return Ok(());
        }
        self.learn_replay_only(t)
    }

    fn reset_bev(&mut self) -> Result<&mut [u8], ActorError> {
        Ok(&mut self.bev)
    }

    fn reset_state(&mut self, initial_state: usize) -> Result<(), ActorError> {
        if let (Some(buf), Some(rnd)) = (self.resets.as_mut(), self.rnd.as_ref()) {
            buf.push(rnd, initial_state, &self.bev)?;
        }
        Ok(())
    }

    fn next_initial_state(&mut self, n: usize) -> Result<usize, ActorError> {
        if let (Some(rnd), Some(resets)) = (self.rnd.as_mut(), self.resets.as_mut()) {
            let rng = &mut self.rng;
            let e = resets.refresh_sampled(rnd, self.e_samples, &mut || rng.next_u64())?;
            let next = match self.sampler.as_ref() {
                Some(sampler) => {
                    sampler.select(e, &mut self.set)?;
                    Some(novelty::draw_initial_state(
                        self.set.members(),
                        n,
                        self.uniform_mix,
                        &mut || rng.next_u64(),
                    ))
                }
                None => None,
            };
            // The abort check shares e_i's scale (ignored under training-state units).
            if let Some(a) = resets.anchor() {
                rnd.set_reset_anchor(a);
            }
            if let Some(next) = next {
                return Ok(next);
            }
        } else if self.sampler.is_some() {
            return Err(INFORMATIVE_WITHOUT_NOVELTY);
        }
        Ok(self.rng.below(n))
    }

    fn reset_q_abort(&mut self, obs: &[f32], action: Action) -> Result<bool, ActorError> {
        self.reset_agent_mut()?.should_abort(obs, action)
    }

    fn reset_act(&mut self, obs: &[f32]) -> Result<Action, ActorError> {
        self.reset_agent_mut()?.act(obs)
    }

    fn reset_transition(&mut self, t: &ResetStep<'_>) -> Result<(), ActorError> {
        self.reset_agent_mut()?.transition(t)
    }
}

/// Trains `method` on `task` for `episodes` episodes in this process, then evaluates.
/// `progress` is called after every episode.
pub fn train_local(
    task: Task,
    method: Method,
    episodes: u64,
    seed: u64,
    cfg: &LocalConfig,
    mut progress: impl FnMut(&RunCounters),
) -> Result<LocalSummary, ActorError> {
    let s = method.strategies();
    let mut brain = LocalBrain::new(task, s, cfg, seed)?;
    let mut runner = EpisodeRunner::new(task, cfg.env.clone(), s, seed, &mut brain)?;
    runner.check_handovers(cfg.curves.check_handovers);
    runner.spare_goal(cfg.rnd.abort_spare_goal_m);
    runner.abort_preview(cfg.rnd.abort_preview_decel, cfg.rnd.abort_preview_traffic);
    let mut curves = Curves::default();
    let cc = &cfg.curves;
    for _ in 0..episodes {
        let o = runner.run_episode(&mut brain)?;
        curves.episode(&o, brain.novelty_state());
        progress(runner.counters());
        let done = runner.counters().episodes;
        if cc.eval_every > 0 && done % cc.eval_every == 0 && done < episodes {
            let e = evaluate_brain(
                task,
                s,
                cfg,
                cc.eval_episodes,
                seed,
                Scenarios::Periodic,
                &mut brain,
            )?;
            curves.evals.push(EvalPoint::new(done, &e));
        }
        if cc.curriculum_every > 0
            && done % cc.curriculum_every == 0
            && let Some(c) = brain.curriculum_point(done)
        {
            curves.curriculum.push(c);
        }
        if cc.novelty_maps_at.contains(&done)
            && let Some(rnd) = brain.rnd()
        {
            let points = novelty_map(task, &cfg.env, seed, cc.novelty_map_stride, &mut |b| {
                Ok(rnd.novelty(b)?.calibrated)
            })?;
            curves.novelty_maps.push(NoveltyMap {
                episode: done,
                points,
            });
        }
    }
    let counters = runner.counters().clone();
    let eval = evaluate_brain(
        task,
        s,
        cfg,
        cfg.eval_episodes,
        seed,
        Scenarios::Final,
        &mut brain,
    )?;
    curves.evals.push(EvalPoint::new(counters.episodes, &eval));
    Ok(LocalSummary {
        task,
        method,
        seed,
        env_steps: counters.env_steps(),
        updates: brain.trainer().agent().updates(),
        rnd_updates: brain.trainer().predictor_updates(),
        lnt: brain.reset_agent().map(ResetAgent::stats),
        counters,
        success_rate: eval.success_rate(),
        avg_steps: eval.avg_steps,
        eval,
        curves,
        wall_s: None,
    })
}

/// Success rate and average steps of `episodes` evaluation episodes of the brain's current
/// policy (random actions where the forward driver is random), greedy or sampled as
/// configured.
fn evaluate_brain(
    task: Task,
    s: Strategies,
    cfg: &LocalConfig,
    episodes: usize,
    seed: u64,
    scenarios: Scenarios,
    brain: &mut LocalBrain,
) -> Result<Evaluation, ActorError> {
    let policy = (s.driver == Driver::Sac).then(|| brain.policy_mut());
    evaluate_policy(task, cfg, episodes, seed, scenarios, policy)
}

/// `episodes` evaluation episodes (external resets, the scenarios of `seed` and
/// `scenarios`) of `policy` — greedy or sampled as `cfg.eval-greedy` says — or of uniformly
/// random actions when `policy` is `None`.
pub fn evaluate_policy(
    task: Task,
    cfg: &LocalConfig,
    episodes: usize,
    seed: u64,
    scenarios: Scenarios,
    policy: Option<&mut InferencePolicy>,
) -> Result<Evaluation, ActorError> {
    let Some(policy) = policy else {
        let mut rng = SplitMix64::new(mix_seed(&[seed, 6]));
        return evaluate(task, cfg.env.clone(), episodes, seed, scenarios, |_| {
            Ok(Action::ALL[rng.below(Action::COUNT)])
        });
    };
    let greedy = cfg.eval_greedy;
    let mut rng = SplitMix64::new(mix_seed(&[seed, 7]));
    evaluate(task, cfg.env.clone(), episodes, seed, scenarios, |obs| {
        let a = if greedy {
            policy.greedy(obs)?
        } else {
            policy.sample(obs, rng.next_f32())?
        };
        action_of("forward", a)
    })
}
