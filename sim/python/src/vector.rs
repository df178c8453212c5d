use crate::errors::value_error;
use crate::functions::{parse_config, parse_task};
use crate::single::{action, checked_index, ends};
use crate::stream::EpisodeStream;
use numpy::{
    PyReadonlyArray1, PyReadwriteArray1, PyReadwriteArray2, PyReadwriteArray4,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use sim::{Action, BEV_LEN, Command, Env, POLICY_OBS_LEN, RuleBasedAgent, SimError, StepResult};

/// `num_envs` environments of one task, stepped in one call with the GIL released, each
/// writing into its row of caller-owned numpy arrays: the Python call is paid once per
/// batch, and a step makes no Python object. An environment whose episode ended is reset
/// on its next step (Gymnasium's next-step autoreset): that step ignores its action and
/// reports reward 0, no events and the new episode's first observation.
#[pyclass(module = "avsim._avsim")]
#[derive(Debug)]
pub(crate) struct VecSim {
    envs: Vec<Env>,
    /// One rule-based agent per environment, behind `rule_based_actions`.
    rule_based: Vec<RuleBasedAgent>,
    streams: Vec<EpisodeStream>,
    /// Environment `j` ended its episode on the last step and resets on the next.
    pending: Vec<bool>,
    actions: Vec<Command>,
}

/// A caller array as one mutable slice of exactly `len` elements.
fn rows<'a, T: numpy::Element>(
    what: &str,
    slice: Result<&'a mut [T], numpy::AsSliceError>,
    len: usize,
) -> PyResult<&'a mut [T]> {
    let s = slice.map_err(|e| value_error(format!("{what} array: {e}")))?;
    if s.len() != len {
        return Err(value_error(format!(
            "{what} array has {} elements, expected {len}",
            s.len()
        )));
    }
    Ok(s)
}

/// The observation outputs of one call.
struct ObsOut<'a> {
    policy: Option<&'a mut [f32]>,
    bev: Option<&'a mut [u8]>,
}

impl ObsOut<'_> {
    fn write(&mut self, j: usize, env: &Env) -> Result<(), SimError> {
        if let Some(p) = self.policy.as_mut() {
            env.write_policy_obs(&mut p[j * POLICY_OBS_LEN..(j + 1) * POLICY_OBS_LEN])?;
        }
        if let Some(b) = self.bev.as_mut() {
            env.write_bev(&mut b[j * BEV_LEN..(j + 1) * BEV_LEN])?;
        }
        Ok(())
    }
}

impl VecSim {
    fn obs_out<'a>(
        &self,
        policy: Option<&'a mut PyReadwriteArray2<'_, f32>>,
        bev: Option<&'a mut PyReadwriteArray4<'_, u8>>,
    ) -> PyResult<ObsOut<'a>> {
        let n = self.envs.len();
        Ok(ObsOut {
            policy: policy
                .map(|a| rows("policy", a.as_slice_mut(), n * POLICY_OBS_LEN))
                .transpose()?,
            bev: bev
                .map(|a| rows("bev", a.as_slice_mut(), n * BEV_LEN))
                .transpose()?,
        })
    }
}

#[pymethods]
impl VecSim {
    /// `num_envs` (≥ 1) environments of `task`; `config` as for `Sim`.
    #[new]
    #[pyo3(signature = (task, num_envs, config = None))]
    fn new(py: Python<'_>, task: &str, num_envs: usize, config: Option<&str>) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(value_error("num_envs must be at least 1"));
        }
        let task = parse_task(task)?;
        let cfg = parse_config(config)?;
        let envs: Vec<Env> =
            py.detach(|| (0..num_envs).map(|_| Env::new(task, cfg.clone())).collect());
        Ok(Self {
            rule_based: envs.iter().map(RuleBasedAgent::new).collect(),
            envs,
            streams: (0..num_envs as u64).map(EpisodeStream::new).collect(),
            pending: vec![false; num_envs],
            actions: vec![Action::Stop.into(); num_envs],
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> &'static str {
        self.envs[0].task().name()
    }

    /// The forward episode's step limit.
    #[getter]
    fn step_limit(&self) -> u32 {
        self.envs[0].step_limit()
    }

    /// Number of numbered initial states.
    #[getter]
    fn num_initial_states(&self) -> usize {
        self.envs[0].num_initial_states()
    }

    /// Resets every environment. `seeds` (one per environment) start new episode streams;
    /// without them the streams go on. `initial_states` (one per environment) default to
    /// the streams' draws. Writes the observations and the initial states chosen.
    #[pyo3(signature = (seeds, initial_states, initial_out, policy = None, bev = None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: Option<Vec<u64>>,
        initial_states: Option<Vec<i64>>,
        mut initial_out: PyReadwriteArray1<'_, i64>,
        mut policy: Option<PyReadwriteArray2<'_, f32>>,
        mut bev: Option<PyReadwriteArray4<'_, u8>>,
    ) -> PyResult<()> {
        let n = self.envs.len();
        let count = self.envs[0].num_initial_states();
        let check = |what: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(value_error(format!(
                    "{what} has {len} entries, expected one per environment ({n})"
                )))
            }
        };
        let chosen: Option<Vec<usize>> = match initial_states {
            Some(v) => {
                check("initial_states", v.len())?;
                Some(
                    v.into_iter()
                        .map(|i| checked_index(i, count))
                        .collect::<PyResult<_>>()?,
                )
            }
            None => None,
        };
        if let Some(s) = &seeds {
            check("seeds", s.len())?;
        }
        let mut out = self.obs_out(policy.as_mut(), bev.as_mut())?;
        let init = rows("initial_out", initial_out.as_slice_mut(), n)?;
        if let Some(s) = seeds {
            self.streams = s.into_iter().map(EpisodeStream::new).collect();
        }
        let (envs, streams, pending) = (&mut self.envs, &mut self.streams, &mut self.pending);
        py.detach(move || -> Result<(), SimError> {
            for j in 0..n {
                let (drawn, seed) = streams[j].next(count);
                let i = chosen.as_ref().map_or(drawn, |c| c[j]);
                envs[j].reset(i, seed)?;
                pending[j] = false;
                init[j] = i as i64;
                out.write(j, &envs[j])?;
            }
            Ok(())
        })
        .map_err(value_error)
    }

    /// Steps every environment with its action (0 go, 1 crawl, 2 stop), resetting those
    /// that ended on the previous step instead, and writes observations, rewards, end flags
    /// and event bits into the given arrays (row `j` for environment `j`).
    #[pyo3(signature = (actions, rewards, terminated, truncated, events, policy = None, bev = None))]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray1<'_, i64>,
        mut rewards: PyReadwriteArray1<'_, f64>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut events: PyReadwriteArray1<'_, u8>,
        mut policy: Option<PyReadwriteArray2<'_, f32>>,
        mut bev: Option<PyReadwriteArray4<'_, u8>>,
    ) -> PyResult<()> {
        let n = self.envs.len();
        if actions.len() != n {
            return Err(value_error(format!(
                "actions has {} entries, expected one per environment ({n})",
                actions.len()
            )));
        }
        let backs_up = self.envs.first().is_some_and(|e| e.config().agent_backs_up);
        for (slot, &a) in self.actions.iter_mut().zip(actions.as_array().iter()) {
            *slot = action(a, backs_up)?;
        }
        let mut out = self.obs_out(policy.as_mut(), bev.as_mut())?;
        let rew = rows("rewards", rewards.as_slice_mut(), n)?;
        let term = rows("terminated", terminated.as_slice_mut(), n)?;
        let trunc = rows("truncated", truncated.as_slice_mut(), n)?;
        let ev = rows("events", events.as_slice_mut(), n)?;
        let count = self.envs[0].num_initial_states();
        let (envs, streams, pending, acts) = (
            &mut self.envs,
            &mut self.streams,
            &mut self.pending,
            &self.actions,
        );
        py.detach(move || -> Result<(), SimError> {
            for j in 0..n {
                let r = if pending[j] {
                    let (i, seed) = streams[j].next(count);
                    envs[j].reset(i, seed)?;
                    pending[j] = false;
                    StepResult::default()
                } else {
                    let r = envs[j].step(acts[j]);
                    pending[j] = ends(&r);
                    r
                };
                rew[j] = f64::from(r.reward);
                term[j] = r.done;
                trunc[j] = r.truncated;
                ev[j] = r.events.bits();
                out.write(j, &envs[j])?;
            }
            Ok(())
        })
        .map_err(value_error)
    }

    /// The rule-based agent's action for every environment, into `out` (int64, one per
    /// environment). An environment waiting for its autoreset gets 2 (stop, ignored).
    fn rule_based_actions(&mut self, mut out: PyReadwriteArray1<'_, i64>) -> PyResult<()> {
        let n = self.envs.len();
        let o = rows("out", out.as_slice_mut(), n)?;
        let agents = self.rule_based.iter_mut();
        for (((env, agent), slot), &p) in self
            .envs
            .iter()
            .zip(agents)
            .zip(o.iter_mut())
            .zip(&self.pending)
        {
            *slot = if p {
                Action::Stop as i64
            } else {
                i64::from(agent.act(env).code())
            };
        }
        Ok(())
    }

    /// State digest of each environment (ego and traffic), for determinism checks.
    fn state_digests(&self) -> Vec<u64> {
        self.envs.iter().map(Env::state_digest).collect()
    }
}
