use crate::errors::{episode_over, value_error};
use crate::functions::{parse_config, parse_task};
use crate::stream::EpisodeStream;
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use sim::{
    BEV_CHANNELS, BEV_SIZE, Command, Env, POLICY_OBS_LEN, Phase, RuleBasedAgent, SimError,
    StepResult,
};

/// Observation arrays of one call: the policy vector and the BEV, each when requested.
type ObsArrays<'py> = (
    Option<Bound<'py, PyArray1<f32>>>,
    Option<Bound<'py, PyArray3<u8>>>,
);

/// What `Sim.step` returns: policy vector, BEV, reward, event bits, terminated, truncated.
type StepOut<'py> = (
    Option<Bound<'py, PyArray1<f32>>>,
    Option<Bound<'py, PyArray3<u8>>>,
    f32,
    u8,
    bool,
    bool,
);

/// One environment of one task: the engine behind `avsim.AvSimEnv`.
///
/// Observations come back as new numpy arrays on every call (callers keep them);
/// the step itself and the observation writes run with the GIL released.
#[pyclass(module = "avsim._avsim")]
#[derive(Debug)]
pub(crate) struct Sim {
    env: Env,
    /// The rule-based agent behind `rule_based_action`.
    rule_based: RuleBasedAgent,
    stream: EpisodeStream,
    /// The current episode (or return drive) has ended; `step` refuses until a restart.
    over: bool,
}

/// An initial-state index from Python, refusing negatives with the simulator's message.
pub(crate) fn index(i: i64, count: usize) -> PyResult<usize> {
    usize::try_from(i).map_err(|_| {
        value_error(format!(
            "initial state {i} does not exist (the task has {count}: 0..{count})"
        ))
    })
}

/// An initial-state index that exists (of `count`), or the simulator's error message.
pub(crate) fn checked_index(i: i64, count: usize) -> PyResult<usize> {
    let u = index(i, count)?;
    if u >= count {
        return Err(value_error(SimError::InitialStateOutOfRange {
            index: u,
            count,
        }));
    }
    Ok(u)
}

/// The command with code `a`: action 0 (go), 1 (crawl) or 2 (stop), or, where the
/// configuration has `agent-backs-up` (`backs_up`), 3: back up, the command the rule-based
/// agent gives in a head-on standoff.
pub(crate) fn action(a: i64, backs_up: bool) -> PyResult<Command> {
    match u8::try_from(a).ok().and_then(Command::from_code) {
        Some(c @ Command::Act(_)) => Ok(c),
        Some(Command::BackUp) if backs_up => Ok(Command::BackUp),
        _ => Err(value_error(format!(
            "action {a} is not one of 0 (go), 1 (crawl), 2 (stop){}",
            if backs_up { ", 3 (back up)" } else { "" }
        ))),
    }
}

/// The phase's name as Python sees it.
pub(crate) fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Forward => "forward",
        Phase::ToGoal => "to-goal",
        Phase::Return => "return",
    }
}

/// Whether a step result ends the phase (terminated or truncated).
#[inline]
pub(crate) fn ends(r: &StepResult) -> bool {
    r.done || r.truncated
}

/// New zeroed observation arrays, as requested.
fn new_obs(py: Python<'_>, policy: bool, bev: bool) -> ObsArrays<'_> {
    (
        policy.then(|| PyArray1::zeros(py, POLICY_OBS_LEN, false)),
        bev.then(|| PyArray3::zeros(py, [BEV_SIZE, BEV_SIZE, BEV_CHANNELS], false)),
    )
}

/// Writes the requested observations of `env` into freshly made arrays, GIL released.
fn write_obs(
    py: Python<'_>,
    env: &mut Env,
    policy: Option<&Bound<'_, PyArray1<f32>>>,
    bev: Option<&Bound<'_, PyArray3<u8>>>,
    action: Option<Command>,
) -> PyResult<StepResult> {
    // SAFETY: both arrays were created by `new_obs` in this call, are C-contiguous and are
    // not yet visible to Python, so no other reference to their memory exists.
    let p = policy.map(|a| unsafe { a.as_slice_mut() }).transpose();
    let b = bev.map(|a| unsafe { a.as_slice_mut() }).transpose();
    let (p, b) = (p.map_err(value_error)?, b.map_err(value_error)?);
    py.detach(move || -> Result<StepResult, SimError> {
        let r = match action {
            Some(a) => env.step(a),
            None => StepResult::default(),
        };
        if let Some(p) = p {
            env.write_policy_obs(p)?;
        }
        if let Some(b) = b {
            env.write_bev(b)?;
        }
        Ok(r)
    })
    .map_err(value_error)
}

#[pymethods]
impl Sim {
    /// A task's environment (`detour`, `three-way`, `four-way`, `five-way`, `roundabout`);
    /// `config` is a JSON object of `EnvConfig`'s kebab-case keys (unknown keys refused).
    #[new]
    #[pyo3(signature = (task, config = None))]
    fn new(py: Python<'_>, task: &str, config: Option<&str>) -> PyResult<Self> {
        let task = parse_task(task)?;
        let cfg = parse_config(config)?;
        // Building a task's world (conflict zones, map raster) takes tens of ms.
        let env = py.detach(|| Env::new(task, cfg));
        Ok(Self {
            rule_based: RuleBasedAgent::new(&env),
            env,
            stream: EpisodeStream::new(0),
            over: false,
        })
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> &'static str {
        self.env.task().name()
    }

    /// The forward episode's step limit (the task's own unless the config overrides it).
    #[getter]
    fn step_limit(&self) -> u32 {
        self.env.step_limit()
    }

    /// Number of numbered initial states.
    #[getter]
    fn num_initial_states(&self) -> usize {
        self.env.num_initial_states()
    }

    /// `forward`, `to-goal` (after `continue_to_goal`) or `return`.
    #[getter]
    fn phase(&self) -> &'static str {
        phase_name(self.env.phase())
    }

    /// The initial state the episode started from (or a return drive heads for).
    #[getter]
    fn initial_state(&self) -> usize {
        self.env.initial_state()
    }

    /// Steps since the phase began.
    #[getter]
    fn steps_in_phase(&self) -> u32 {
        self.env.steps_in_phase()
    }

    /// Whether the current episode or return drive has ended.
    #[getter]
    fn over(&self) -> bool {
        self.over
    }

    /// Ego speed along its heading (m/s; negative while the rule-based agent backs up).
    #[getter]
    fn ego_speed(&self) -> f32 {
        self.env.ego_speed()
    }

    /// Ego body centre x, y (m) and heading (rad).
    #[getter]
    fn ego_pose(&self) -> (f32, f32, f32) {
        let (p, h) = self.env.ego_pose();
        (p.x, p.y, h)
    }

    /// Teleports to an initial state (a manual reset). `seed` starts a new episode stream
    /// (this reset is its episode 0); without it the stream goes on. `initial_state`
    /// defaults to the stream's draw. Returns `(initial_state, episode_seed)`.
    #[pyo3(signature = (seed = None, initial_state = None))]
    fn reset(&mut self, seed: Option<u64>, initial_state: Option<i64>) -> PyResult<(usize, u64)> {
        let n = self.env.num_initial_states();
        let chosen = initial_state.map(|i| checked_index(i, n)).transpose()?;
        if let Some(s) = seed {
            self.stream = EpisodeStream::new(s);
        }
        let (drawn, ep_seed) = self.stream.next(n);
        let i = chosen.unwrap_or(drawn);
        self.env.reset(i, ep_seed).map_err(value_error)?;
        self.over = false;
        Ok((i, ep_seed))
    }

    /// The current observations as new arrays (`None` for one not requested).
    fn observe<'py>(
        &mut self,
        py: Python<'py>,
        policy: bool,
        bev: bool,
    ) -> PyResult<ObsArrays<'py>> {
        let (p, b) = new_obs(py, policy, bev);
        write_obs(py, &mut self.env, p.as_ref(), b.as_ref(), None)?;
        Ok((p, b))
    }

    /// One step with action 0 (go), 1 (crawl) or 2 (stop) (or 3, back up, with
    /// `agent-backs-up`). Returns the requested
    /// observations, the reward, the event bits, terminated and truncated. Raises
    /// `EpisodeOver` once the episode has ended.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: i64,
        policy: bool,
        bev: bool,
    ) -> PyResult<StepOut<'py>> {
        let a = crate::single::action(action, self.env.config().agent_backs_up)?;
        if self.over {
            return Err(episode_over());
        }
        let (p, b) = new_obs(py, policy, bev);
        let r = write_obs(py, &mut self.env, p.as_ref(), b.as_ref(), Some(a))?;
        self.over = ends(&r);
        Ok((p, b, r.reward, r.events.bits(), r.done, r.truncated))
    }

    /// The rule-based driving agent's command for the current state: action 0, 1 or 2, or
    /// 3 (back up) when the configuration has `agent-backs-up` and it is in a standoff.
    fn rule_based_action(&mut self) -> u8 {
        self.rule_based.act(&self.env).code()
    }

    /// After an abort: drive on to the goal on the same route (the reset step budget).
    fn continue_to_goal(&mut self) {
        self.env.continue_to_goal();
        self.over = false;
    }

    /// From the goal: switch onto the return route towards `initial_state`.
    fn begin_return(&mut self, initial_state: i64) -> PyResult<()> {
        let i = index(initial_state, self.env.num_initial_states())?;
        self.env.begin_return(i).map_err(value_error)?;
        self.over = false;
        Ok(())
    }

    /// Starts a forward episode from `initial_state` where the ego stands (after a return
    /// drive; no teleport). The traffic respawns from `seed`, or the stream's next seed.
    /// Returns the episode seed.
    #[pyo3(signature = (initial_state, seed = None))]
    fn begin_episode(&mut self, initial_state: i64, seed: Option<u64>) -> PyResult<u64> {
        let i = index(initial_state, self.env.num_initial_states())?;
        let s = seed.unwrap_or_else(|| self.stream.next_seed());
        self.env.begin_episode(i, s).map_err(value_error)?;
        self.over = false;
        Ok(s)
    }

    /// The map (routes, initial states, goal, vehicles) with the BEV beside it, as an
    /// `(H, W, 3)` uint8 RGB image; `map_px` is the map panel's width.
    #[pyo3(signature = (map_px = 480, bev_scale = 3))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        map_px: usize,
        bev_scale: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(16..=4096).contains(&map_px) || !(1..=16).contains(&bev_scale) {
            return Err(value_error(format!(
                "render size out of range: map_px {map_px} (16..=4096), bev_scale {bev_scale} (1..=16)"
            )));
        }
        let env = &self.env;
        let img = py.detach(|| sim::render::render(env, map_px, bev_scale));
        PyArray1::from_vec(py, img.rgb)
            .reshape([img.height, img.width, 3])
            .map_err(value_error)
    }

    /// A digest of the whole dynamic state (ego and traffic).
    fn state_digest(&self) -> u64 {
        self.env.state_digest()
    }

    fn __repr__(&self) -> String {
        format!(
            "Sim(task={:?}, phase={:?}, initial_state={}, steps_in_phase={})",
            self.env.task().name(),
            phase_name(self.env.phase()),
            self.env.initial_state(),
            self.env.steps_in_phase()
        )
    }
}
