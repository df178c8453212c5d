//! Algorithm 1 as a state machine over one simulator: a forward phase driven by the policy
//! (aborted when the state is too novel), then — for methods with a way back — the
//! rule-based agent drives on to the goal (its states feed the reset buffer of the episode's
//! initial state) and back to the next initial state. Every collision, failure to reach the
//! goal and failure to return is a manual reset (a teleport); for teleport methods every
//! episode ends in one. Under LNT the abort rule is the reset agent's Q of the forward action
//! and the way back is driven by the learned reset policy instead (see [`crate::lnt`]).
//! What the learning side does with transitions is the [`Brain`]'s
//! business, so the same machine runs in-process or over a transport.

use crate::error::ActorError;
use crate::method::{AbortRule, Driver, Strategies, WayBack};
use crate::reset_drive::HandOverLearning;
pub use proto::{EpisodeOutcome, Evaluation, LATE_ABORT_STEPS, ManualReset, RunCounters};
use sim::math::{Rng, mix_seed};
use sim::{Action, Command, Env, EnvConfig, Events, POLICY_OBS_LEN, RuleBasedAgent, Task};

/// One forward-phase step as the runner saw it. The BEV of `obs`'s state, when rendered,
/// is in the brain's [`Brain::forward_bev`] buffer.
#[derive(Clone, Copy, Debug)]
pub struct Step<'a> {
    /// Policy vector of `s`.
    pub obs: &'a [f32],
    /// The action taken.
    pub action: Action,
    /// Reward of the step.
    pub reward: f32,
    /// Policy vector of `s'`.
    pub next_obs: &'a [f32],
    /// `s'` is terminal.
    pub done: bool,
    /// The step limit ended the episode at `s'` (not terminal).
    pub truncated: bool,
    /// The ego collided on this step.
    pub collision: bool,
    /// The BEV of `s` was rendered into the brain's buffer.
    pub bev_rendered: bool,
    /// Episode number within this runner.
    pub episode: u64,
    /// Step index within the forward phase.
    pub step: u32,
    /// The episode's initial state.
    pub initial_state: usize,
}

/// The forward state a novelty abort stopped at (no action was taken there). Its BEV is in
/// the brain's [`Brain::forward_bev`] buffer.
#[derive(Clone, Copy, Debug)]
pub struct AbortedState<'a> {
    /// Policy vector of the state.
    pub obs: &'a [f32],
    /// Episode number within this runner.
    pub episode: u64,
    /// Forward steps taken before it.
    pub step: u32,
    /// The episode's initial state.
    pub initial_state: usize,
}

/// One reset-phase step driven by the reset policy (LNT).
#[derive(Clone, Copy, Debug)]
pub struct ResetStep<'a> {
    /// Policy vector of `s`.
    pub obs: &'a [f32],
    /// The reset policy's action.
    pub action: Action,
    /// Policy vector of `s'` (after a switch onto the return route: its first state).
    pub next_obs: &'a [f32],
    /// Metres by which the step brought the car closer, along its route, to where it must
    /// stop (the goal, or the initial state); negative when driving on past it.
    pub progress: f32,
    /// Events of the step.
    pub events: Events,
    /// The car stopped at the next initial state, close enough to start from there.
    pub arrived: bool,
    /// `s'` is terminal for the reset agent (a collision, or the car stopped on arrival).
    pub done: bool,
    /// The phase's step limit ended the drive at `s'` (not terminal).
    pub truncated: bool,
    /// The step was on the way to the goal (false: on the return route).
    pub to_goal: bool,
}

/// The learning side of an actor. The runner renders BEV masks into buffers the brain owns
/// (for a remote brain: the next transition record in shared memory), so nothing is copied.
pub trait Brain {
    /// The forward policy's action for `obs`.
    fn act(&mut self, obs: &[f32]) -> Result<Action, ActorError>;
    /// Where the runner renders the BEV of the current forward state (`BEV_LEN` bytes).
    fn forward_bev(&mut self) -> Result<&mut [u8], ActorError>;
    /// Whether the state whose BEV is in [`Self::forward_bev`] is novel enough to abort.
    fn should_abort(&mut self) -> Result<bool, ActorError>;
    /// The drive of the forward phase is over: the car reached the goal (itself, or on the
    /// rule-based drive after an abort or a time-out), or it needed a manual reset first
    /// (`manual_reset`). Where the predictor holds forward states back, this decides them.
    fn forward_drive_ended(&mut self, _manual_reset: bool) -> Result<(), ActorError> {
        Ok(())
    }
    /// The state in [`Self::forward_bev`] aborted the episode: the RND predictor learns it
    /// (the car reached it), SAC gets no transition (no action was taken there).
    fn aborted_state(&mut self, s: &AbortedState<'_>) -> Result<(), ActorError>;
    /// A forward-phase transition (SAC, and RND on the rendered BEV).
    fn forward_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError>;
    /// What SAC learns from the rule-based agent's drives: the rule-based drive on to the
    /// goal after an abort or a forward time-out ([`Self::reset_drive_transition`]; the
    /// runner only writes its observations then), an abort's hand-over as one discounted
    /// return ([`Self::aborted_return`]), a failed hand-over's aborted state as terminal
    /// ([`Self::failed_hand_over`]). Nothing (the paper's Algorithm 1) by default.
    fn hand_over_learning(&self) -> HandOverLearning {
        HandOverLearning::default()
    }
    /// A transition of the rule-based drive on to the goal after an abort or a time-out
    /// (`bev_rendered` false: its state is no forward state for the RND predictor).
    fn reset_drive_transition(&mut self, _t: &Step<'_>) -> Result<(), ActorError> {
        Ok(())
    }
    /// The aborted state's transition under [`HandOverLearning::abort_bootstrap`]: `obs` is
    /// the state the abort fired at, `action` the rule-based agent's first action there,
    /// `reward` the discounted return of its drive to the goal (to the collision or the
    /// time-out where it failed), `done` true (`bev_rendered` false: the predictor has
    /// already learnt it).
    fn aborted_return(&mut self, _t: &Step<'_>) -> Result<(), ActorError> {
        Ok(())
    }
    /// One terminal transition per action under [`HandOverLearning::failure_reward`]
    /// (a novelty abort whose hand-over ended in a manual reset stopped at a state worth
    /// that reward whatever the forward policy does there): `obs`
    /// and `next_obs` the state the abort fired at, `reward` that reward, `done` true
    /// (`bev_rendered` false: the predictor has already learnt the state).
    fn failed_hand_over(&mut self, _t: &Step<'_>) -> Result<(), ActorError> {
        Ok(())
    }
    /// Where the runner renders the BEV of a state the rule-based agent passes after an abort.
    fn reset_bev(&mut self) -> Result<&mut [u8], ActorError>;
    /// The state in [`Self::reset_bev`] is one for the reset buffer of `initial_state`.
    fn reset_state(&mut self, initial_state: usize) -> Result<(), ActorError>;
    /// The next initial state (out of `n`) under the method's rule.
    fn next_initial_state(&mut self, n: usize) -> Result<usize, ActorError>;
    /// LNT: whether the reset agent's Q of taking `action` in `obs` is below `q-min`.
    fn reset_q_abort(&mut self, _obs: &[f32], _action: Action) -> Result<bool, ActorError> {
        Err(ActorError::NoResetAgent)
    }
    /// LNT: the reset policy's action for `obs`.
    fn reset_act(&mut self, _obs: &[f32]) -> Result<Action, ActorError> {
        Err(ActorError::NoResetAgent)
    }
    /// LNT: a reset-phase transition for the reset agent.
    fn reset_transition(&mut self, _t: &ResetStep<'_>) -> Result<(), ActorError> {
        Err(ActorError::NoResetAgent)
    }
}

/// One simulator driven through Algorithm 1.
#[derive(Debug)]
pub struct EpisodeRunner {
    env: Env,
    /// The reset policy: drives on to the goal and back.
    rule_based: RuleBasedAgent,
    strategies: Strategies,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    /// The policy vector of the state an abort fired at (for [`Brain::aborted_return`]).
    abort_obs: Vec<f32>,
    rng: Rng,
    seed: u64,
    episode: u64,
    current: usize,
    counters: RunCounters,
    check_handovers: bool,
    spare_goal_m: f32,
    preview_decel: f32,
    preview_traffic: bool,
}

impl EpisodeRunner {
    /// A simulator of `task` running episodes under `strategies` (a method's, or
    /// [`Strategies::INGEST`]); the first initial state comes from `brain` and the car is
    /// placed there (the initial setup, not a manual reset).
    pub fn new(
        task: Task,
        env: EnvConfig,
        strategies: Strategies,
        seed: u64,
        brain: &mut dyn Brain,
    ) -> Result<Self, ActorError> {
        let env = Env::new(task, env);
        let n = env.num_initial_states();
        let rule_based = RuleBasedAgent::new(&env);
        let mut r = Self {
            env,
            rule_based,
            strategies,
            obs: vec![0.0; POLICY_OBS_LEN],
            next_obs: vec![0.0; POLICY_OBS_LEN],
            abort_obs: vec![0.0; POLICY_OBS_LEN],
            rng: Rng::new(mix_seed(&[seed, 0xac70])),
            seed,
            episode: 0,
            current: 0,
            counters: RunCounters::new(n),
            check_handovers: false,
            spare_goal_m: 0.0,
            preview_decel: 0.0,
            preview_traffic: false,
        };
        r.current = brain.next_initial_state(n)?;
        r.env.reset(r.current, r.episode_seed())?;
        Ok(r)
    }

    fn episode_seed(&self) -> u64 {
        mix_seed(&[self.seed, self.episode])
    }

    /// Whether to check every abort's hand-over state for an escape
    /// ([`EpisodeOutcome::handover_escapable`], `sim::eval::escapable`): twelve drives on
    /// clones of the simulator, so the episode itself is unchanged.
    pub fn check_handovers(&mut self, on: bool) {
        self.check_handovers = on;
    }

    /// No novelty abort check while the car is within `m` metres of the goal on its route
    /// (`rnd.abort-spare-goal-m`; 0, the default, checks every forward state).
    pub fn spare_goal(&mut self, m: f32) {
        self.spare_goal_m = m;
    }

    /// The abort preview (`rnd.abort-preview-decel`; 0, the default, is off): a moving car's
    /// abort check first judges the state at its stopping point at deceleration `a` (m/s²),
    /// [`sim::Env::write_bev_ahead`] by `v² / 2a`, then its own state.
    /// With `traffic`, the preview also moves the other vehicles on for the stopping time
    /// (`rnd.abort-preview-traffic`).
    pub fn abort_preview(&mut self, a: f32, traffic: bool) {
        self.preview_decel = a;
        self.preview_traffic = traffic;
    }

    /// How far ahead the abort preview looks now, and how far on in time it moves the
    /// traffic: the stopping distance and time, or 0 when off or when the car would stop
    /// within a BEV pixel.
    fn preview_ahead(&self) -> (f32, f32) {
        if self.preview_decel <= 0.0 {
            return (0.0, 0.0);
        }
        let v = self.env.ego_speed().max(0.0);
        let d = v * v / (2.0 * self.preview_decel);
        if d <= self.env.config().bev_resolution {
            return (0.0, 0.0);
        }
        let t = if self.preview_traffic {
            v / self.preview_decel
        } else {
            0.0
        };
        (d, t)
    }

    /// Counters so far.
    pub fn counters(&self) -> &RunCounters {
        &self.counters
    }

    /// The simulator.
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// Episodes started so far (the number of the running one).
    pub fn episode(&self) -> u64 {
        self.episode
    }

    fn teleport(&mut self, brain: &mut dyn Brain) -> Result<usize, ActorError> {
        let next = brain.next_initial_state(self.env.num_initial_states())?;
        self.episode += 1;
        self.env.reset(next, self.episode_seed())?;
        Ok(next)
    }

    /// Runs one episode and whatever way back the method has; the car ends at the next
    /// episode's initial state.
    pub fn run_episode(&mut self, brain: &mut dyn Brain) -> Result<EpisodeOutcome, ActorError> {
        let s = self.strategies;
        let i = self.current;
        let mut out = EpisodeOutcome {
            initial_state: i,
            forward_steps: 0,
            reset_steps: 0,
            reached_goal: false,
            aborted: false,
            manual_reset: None,
            next_initial_state: i,
            handover_escapable: None,
            handover_speed: None,
            preview_abort: false,
            reset_crash_bearing: None,
        };
        // RND needs the BEV of every forward state (abort check and predictor training).
        let novelty = s.abort == AbortRule::Novelty;
        let reset_q = s.abort == AbortRule::ResetQ;
        let needs_bev = s.forward_bev || novelty;
        self.env.write_policy_obs(&mut self.obs)?;
        let mut collided = false;
        loop {
            if needs_bev {
                let spared =
                    self.spare_goal_m > 0.0 && self.env.distance_to_target() <= self.spare_goal_m;
                let check = novelty && !spared;
                // The preview first, so that the mask left in the buffer is the car's own
                // unless the preview fired (then the predictor learns the preview's).
                let (ahead, traffic_s) = if check {
                    self.preview_ahead()
                } else {
                    (0.0, 0.0)
                };
                let mut abort = false;
                if ahead > 0.0 {
                    self.env
                        .write_bev_ahead(brain.forward_bev()?, ahead, traffic_s)?;
                    abort = brain.should_abort()?;
                    out.preview_abort = abort;
                }
                if !abort {
                    self.env.write_bev(brain.forward_bev()?)?;
                    abort = check && brain.should_abort()?;
                }
                if abort {
                    out.aborted = true;
                    self.abort_obs.copy_from_slice(&self.obs);
                    brain.aborted_state(&AbortedState {
                        obs: &self.obs,
                        episode: self.episode,
                        step: out.forward_steps,
                        initial_state: i,
                    })?;
                    break;
                }
            }
            let action = match s.driver {
                Driver::Random => Action::ALL[self.rng.below(Action::COUNT)],
                Driver::Sac => brain.act(&self.obs)?,
            };
            if reset_q && brain.reset_q_abort(&self.obs, action)? {
                out.aborted = true;
                break;
            }
            let r = self.env.step(action);
            self.env.write_policy_obs(&mut self.next_obs)?;
            brain.forward_transition(&Step {
                obs: &self.obs,
                action,
                reward: r.reward,
                next_obs: &self.next_obs,
                done: r.done,
                truncated: r.truncated,
                collision: r.events.contains(Events::COLLISION),
                bev_rendered: needs_bev,
                episode: self.episode,
                step: out.forward_steps,
                initial_state: i,
            })?;
            out.forward_steps += 1;
            std::mem::swap(&mut self.obs, &mut self.next_obs);
            if r.events.contains(Events::COLLISION) {
                collided = true;
                break;
            }
            if r.events.contains(Events::GOAL) {
                out.reached_goal = true;
                break;
            }
            if r.truncated {
                break;
            }
        }
        if out.aborted && self.check_handovers {
            let mut e = self.env.clone();
            e.continue_to_goal();
            out.handover_escapable = Some(sim::eval::escapable(&e));
            out.handover_speed = Some(self.env.ego_speed());
        }
        if collided || s.way_back == WayBack::Teleport {
            brain.forward_drive_ended(collided)?;
            out.manual_reset = Some(if collided {
                ManualReset::Collision
            } else {
                ManualReset::Teleport
            });
            out.next_initial_state = self.teleport(brain)?;
            return Ok(self.finish(out));
        }
        if s.way_back == WayBack::ResetPolicy {
            return self.reset_policy_way_back(brain, out);
        }
        // Rule-based: on to the goal (after an abort or a time-out), collecting reset states.
        if !out.reached_goal {
            self.env.continue_to_goal();
            // Reset states feed e_i and, for every method that aborts on novelty, the
            // calibration anchor (ours-uniform included).
            let collect = s.uses_reset_buffers();
            let hand_over = brain.hand_over_learning();
            let learn = hand_over.learns_from_reset_drive(out.aborted);
            if learn {
                self.env.write_policy_obs(&mut self.obs)?;
            }
            // The hand-over's return, discounted from the aborted state on.
            let bootstrap = hand_over.abort_bootstrap().filter(|_| out.aborted);
            let (mut ret, mut disc, mut first) = (0.0f32, 1.0f32, None);
            let mut backed_up = false;
            loop {
                if collect {
                    self.env.write_bev(brain.reset_bev()?)?;
                    brain.reset_state(i)?;
                }
                let command = self.rule_based.act(&self.env);
                backed_up |= command == Command::BackUp;
                let r = self.env.step(command);
                if let Some(gamma) = bootstrap {
                    if let Some(a) = command.action() {
                        first.get_or_insert(a);
                    }
                    ret += disc * r.reward;
                    disc *= gamma;
                }
                if learn {
                    self.env.write_policy_obs(&mut self.next_obs)?;
                    // Backing up is no action of the policy's: SAC learns the steps around
                    // it, not it.
                    if let Some(action) = command.action() {
                        brain.reset_drive_transition(&Step {
                            obs: &self.obs,
                            action,
                            reward: r.reward,
                            next_obs: &self.next_obs,
                            done: r.done,
                            truncated: r.truncated,
                            collision: r.events.contains(Events::COLLISION),
                            bev_rendered: false,
                            episode: self.episode,
                            step: out.forward_steps + out.reset_steps,
                            initial_state: i,
                        })?;
                    }
                    std::mem::swap(&mut self.obs, &mut self.next_obs);
                }
                // A manual reset (a crash, or the step budget spent) or the goal.
                let failed = r.events.contains(Events::COLLISION) || r.truncated;
                let arrived = r.events.contains(Events::GOAL);
                if let (Some(a0), true) = (first, failed || arrived) {
                    brain.aborted_return(&Step {
                        obs: &self.abort_obs,
                        action: a0,
                        reward: ret,
                        next_obs: &self.abort_obs,
                        done: true,
                        truncated: false,
                        collision: r.events.contains(Events::COLLISION),
                        bev_rendered: false,
                        episode: self.episode,
                        step: out.forward_steps,
                        initial_state: i,
                    })?;
                }
                out.reset_steps += 1;
                // A hand-over that failed, or (if so configured) one the agent only saved by
                // backing out of a standoff.
                let learned_failed = hand_over.learned_as_failed(failed, arrived && backed_up);
                if let (Some(reward), true, true) =
                    (hand_over.failure_reward(), out.aborted, learned_failed)
                {
                    for action in Action::ALL {
                        brain.failed_hand_over(&Step {
                            obs: &self.abort_obs,
                            action,
                            reward,
                            next_obs: &self.abort_obs,
                            done: true,
                            truncated: false,
                            collision: false,
                            bev_rendered: false,
                            episode: self.episode,
                            step: out.forward_steps,
                            initial_state: i,
                        })?;
                    }
                }
                if failed {
                    brain.forward_drive_ended(true)?;
                    out.reset_crash_bearing = self.env.collision_bearing().map(|b| b.to_degrees());
                    out.manual_reset = Some(if r.truncated {
                        ManualReset::GoalFailure
                    } else {
                        ManualReset::Collision
                    });
                    out.next_initial_state = self.teleport(brain)?;
                    return Ok(self.finish(out));
                }
                if arrived {
                    break;
                }
            }
        }
        brain.forward_drive_ended(false)?;
        // Back to the next initial state.
        let next = brain.next_initial_state(self.env.num_initial_states())?;
        out.next_initial_state = next;
        self.env.begin_return(next)?;
        loop {
            let a = self.rule_based.act(&self.env);
            let r = self.env.step(a);
            out.reset_steps += 1;
            if r.events.contains(Events::COLLISION) || r.truncated {
                out.manual_reset = Some(if r.truncated {
                    ManualReset::ReturnFailure
                } else {
                    ManualReset::Collision
                });
                self.episode += 1;
                self.env.reset(next, self.episode_seed())?;
                return Ok(self.finish(out));
            }
            if r.done {
                break;
            }
        }
        self.episode += 1;
        self.env.begin_episode(next, self.episode_seed())?;
        Ok(self.finish(out))
    }

    /// LNT's way back: the reset policy drives on to the goal (unless the forward policy got
    /// there) and then back to the next initial state; every step is a transition for the
    /// reset agent. A collision, a time-out, or a stop too far from the initial state is a
    /// manual reset (a teleport to the next initial state).
    fn reset_policy_way_back(
        &mut self,
        brain: &mut dyn Brain,
        mut out: EpisodeOutcome,
    ) -> Result<EpisodeOutcome, ActorError> {
        let n = self.env.num_initial_states();
        let mut next = None;
        if out.reached_goal {
            let k = brain.next_initial_state(n)?;
            self.env.begin_return(k)?;
            next = Some(k);
        } else {
            self.env.continue_to_goal();
        }
        self.env.write_policy_obs(&mut self.obs)?;
        loop {
            let action = brain.reset_act(&self.obs)?;
            let d0 = self.env.distance_to_target().abs();
            let r = self.env.step(action);
            let progress = d0 - self.env.distance_to_target().abs();
            out.reset_steps += 1;
            self.env.write_policy_obs(&mut self.next_obs)?;
            let collision = r.events.contains(Events::COLLISION);
            let to_goal = next.is_none();
            let (mut arrived, mut failure, mut done, mut placed) = (false, None, collision, false);
            match next {
                None if collision => failure = Some(ManualReset::Collision),
                None if r.events.contains(Events::GOAL) => {
                    let k = brain.next_initial_state(n)?;
                    self.env.begin_return(k)?;
                    self.env.write_policy_obs(&mut self.next_obs)?;
                    next = Some(k);
                }
                None if r.truncated => failure = Some(ManualReset::GoalFailure),
                None => {}
                Some(_) if collision => failure = Some(ManualReset::Collision),
                Some(k) if r.done => {
                    // Stopped at (or past) the initial state: start there if close enough.
                    done = true;
                    placed = true;
                    self.episode += 1;
                    match self.env.begin_episode(k, self.episode_seed()) {
                        Ok(()) => arrived = true,
                        Err(sim::SimError::NotAtInitialState { .. }) => {
                            self.env.reset(k, self.episode_seed())?;
                            failure = Some(ManualReset::ReturnFailure);
                        }
                        Err(e) => return Err(e.into()),
                    }
                }
                Some(_) if r.truncated => failure = Some(ManualReset::ReturnFailure),
                Some(_) => {}
            }
            brain.reset_transition(&ResetStep {
                obs: &self.obs,
                action,
                next_obs: &self.next_obs,
                progress,
                events: r.events,
                arrived,
                done,
                truncated: r.truncated,
                to_goal,
            })?;
            std::mem::swap(&mut self.obs, &mut self.next_obs);
            if arrived || failure.is_some() {
                out.manual_reset = failure;
                out.next_initial_state = match next {
                    // Already placed (arrived, or teleported after stopping too far off).
                    Some(k) if placed => k,
                    Some(k) => {
                        self.episode += 1;
                        self.env.reset(k, self.episode_seed())?;
                        k
                    }
                    None => self.teleport(brain)?,
                };
                return Ok(self.finish(out));
            }
        }
    }

    fn finish(&mut self, out: EpisodeOutcome) -> EpisodeOutcome {
        self.current = out.next_initial_state;
        self.counters.record(&out);
        out
    }
}

/// Which scenarios an evaluation drives: the final evaluation and the periodic ones draw
/// their scenario seeds from namespaces of their own, apart from each other and from every
/// training episode's (`mix_seed(&[seed, episode])`), so the final success rate is measured
/// on scenarios the policy never trained on nor was checked on during training.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scenarios {
    /// The final evaluation of a run.
    Final,
    /// The periodic evaluations during training (the learning curves).
    Periodic,
}

impl Scenarios {
    fn namespace(self) -> u64 {
        match self {
            Scenarios::Final => 0xe7a1,
            Scenarios::Periodic => 0x9e71,
        }
    }
}

/// Counts one evaluation episode from initial state `initial_state` that ended with the
/// events `end` after `steps` steps: a success is [`Events::is_success`] (the goal without a
/// collision).
pub fn record_evaluation(e: &mut Evaluation, initial_state: usize, end: Events, steps: u32) {
    e.record(
        initial_state,
        end.is_success(),
        end.contains(Events::COLLISION),
        steps,
    );
}

/// Evaluates `act` over `episodes` episodes with external resets, initial states in turn,
/// on the scenarios of `seed` in the namespace of `scenarios`.
pub fn evaluate(
    task: Task,
    cfg: EnvConfig,
    episodes: usize,
    seed: u64,
    scenarios: Scenarios,
    mut act: impl FnMut(&[f32]) -> Result<Action, ActorError>,
) -> Result<Evaluation, ActorError> {
    let mut env = Env::new(task, cfg);
    let mut obs = vec![0.0f32; POLICY_OBS_LEN];
    let mut e = Evaluation::default();
    for ep in 0..episodes {
        let i = ep % env.num_initial_states();
        env.reset(i, mix_seed(&[seed, scenarios.namespace(), ep as u64]))?;
        let (end, n) = evaluation_episode(&mut env, &mut obs, &mut act)?;
        record_evaluation(&mut e, i, end, n);
    }
    Ok(e)
}

/// Drives one evaluation episode from the environment's current state to its end: the
/// events of its last step (a success is [`Events::is_success`]: the goal without a
/// collision) and its steps.
pub fn evaluation_episode(
    env: &mut Env,
    obs: &mut [f32],
    act: &mut impl FnMut(&[f32]) -> Result<Action, ActorError>,
) -> Result<(Events, u32), ActorError> {
    let mut steps = 0u32;
    loop {
        env.write_policy_obs(obs)?;
        let r = env.step(act(obs)?);
        steps += 1;
        if r.done || r.truncated {
            return Ok((r.events, steps));
        }
    }
}
