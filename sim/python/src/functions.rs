use crate::errors::value_error;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim::eval::{AgentKind, drive as sim_drive};
use sim::{BEV_CHANNELS, BEV_SIZE, EnvConfig, Events, POLICY_OBS_LEN, Task};

/// A task from its command-line name (`four-way`), or `ValueError` with the Rust message.
pub(crate) fn parse_task(name: &str) -> PyResult<Task> {
    name.parse::<Task>().map_err(value_error)
}

/// An [`EnvConfig`] from a JSON object with the TOML files' kebab-case keys; `None` or `""`
/// is the default. Unknown keys are refused.
pub(crate) fn parse_config(json: Option<&str>) -> PyResult<EnvConfig> {
    match json {
        None => Ok(EnvConfig::default()),
        Some(s) if s.trim().is_empty() => Ok(EnvConfig::default()),
        Some(s) => serde_json::from_str(s)
            .map_err(|e| value_error(format!("invalid environment config: {e}"))),
    }
}

/// The five task names, in the paper's order.
#[pyfunction]
fn tasks() -> Vec<&'static str> {
    Task::ALL.iter().map(|t| t.name()).collect()
}

/// Mixes integers (each taken as a u64) into one seed, as the simulator derives its
/// per-episode seeds (`mix_seed([base, k])` is episode `k` of `reset(seed=base)`).
#[pyfunction]
fn mix_seed(parts: Vec<u64>) -> u64 {
    sim::math::mix_seed(&parts)
}

/// Runs `sim drive`'s loop in Rust: `episodes` episodes of a fixed agent (`rule-based`,
/// `always-go`, `always-stop`, `random`), episode `k` from initial state `k % n` with seed
/// `mix_seed([seed, k])`. Returns the outcome counts and the trajectory digest.
#[pyfunction]
#[pyo3(signature = (task, agent = "rule-based", episodes = 1, seed = 0, config = None))]
fn drive<'py>(
    py: Python<'py>,
    task: &str,
    agent: &str,
    episodes: usize,
    seed: u64,
    config: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let task = parse_task(task)?;
    let agent: AgentKind = agent.parse().map_err(value_error)?;
    let cfg = parse_config(config)?;
    let r = py
        .detach(|| sim_drive(task, agent, episodes, seed, cfg))
        .map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("task", r.task)?;
    d.set_item("agent", r.agent)?;
    d.set_item("episodes", r.episodes)?;
    d.set_item("step_limit", r.step_limit)?;
    d.set_item("successes", r.successes)?;
    d.set_item("collisions", r.collisions)?;
    d.set_item("timeouts", r.timeouts)?;
    d.set_item("steps", r.steps)?;
    d.set_item("digest", r.digest)?;
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(tasks, m)?)?;
    m.add_function(wrap_pyfunction!(mix_seed, m)?)?;
    m.add_function(wrap_pyfunction!(drive, m)?)?;
    m.add("POLICY_OBS_LEN", POLICY_OBS_LEN)?;
    m.add("BEV_SIZE", BEV_SIZE)?;
    m.add("BEV_CHANNELS", BEV_CHANNELS)?;
    m.add("DYNAMICS_VERSION", sim::DYNAMICS_VERSION)?;
    m.add("GOAL", Events::GOAL.bits())?;
    m.add("COLLISION", Events::COLLISION.bits())?;
    m.add("UNSAFE_DISTANCE", Events::UNSAFE_DISTANCE.bits())?;
    m.add("CENTRE_LINE", Events::CENTRE_LINE.bits())?;
    m.add("TIMEOUT", Events::TIMEOUT.bits())?;
    m.add("ARRIVED", Events::ARRIVED.bits())?;
    Ok(())
}
