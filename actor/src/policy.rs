//! A policy's output as a simulator action: the one place an action index from a network is
//! checked against the action set.

use learner::InferencePolicy;
use sim::Action;

use crate::error::ActorError;

/// The action index `a` returned by the `which` policy (`forward`, `reset`).
pub fn action_of(which: &'static str, a: usize) -> Result<Action, ActorError> {
    Action::from_index(a).ok_or(ActorError::Action {
        policy: which,
        action: a,
    })
}

/// An action sampled from `policy` for `obs` with the uniform draw `u`.
pub fn sample_action(
    which: &'static str,
    policy: &mut InferencePolicy,
    obs: &[f32],
    u: f32,
) -> Result<Action, ActorError> {
    action_of(which, policy.sample(obs, u)?)
}
