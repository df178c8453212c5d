//! Service names under a per-run prefix, so two runs on one host never mix.

use std::fmt;
use std::str::FromStr;

use crate::error::RunIdError;

/// Longest accepted run id (service names stay well under iceoryx2's limit).
pub const MAX_RUN_ID_LEN: usize = 64;

/// A validated run id: 1–[`MAX_RUN_ID_LEN`] bytes of `[a-z0-9_-]`, starting with a letter or
/// digit.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct RunId(String);

impl RunId {
    /// Validates `id`.
    pub fn new(id: &str) -> Result<RunId, RunIdError> {
        if id.is_empty() {
            return Err(RunIdError::Empty);
        }
        if id.len() > MAX_RUN_ID_LEN {
            return Err(RunIdError::TooLong {
                len: id.len(),
                max: MAX_RUN_ID_LEN,
            });
        }
        if let Some((at, found)) = id
            .char_indices()
            .find(|&(_, c)| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_'))
        {
            return Err(RunIdError::BadChar { found, at });
        }
        if !id.starts_with(|c: char| c.is_ascii_alphanumeric()) {
            return Err(RunIdError::BadStart);
        }
        Ok(RunId(id.to_owned()))
    }

    /// The id.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl FromStr for RunId {
    type Err = RunIdError;
    fn from_str(s: &str) -> Result<RunId, RunIdError> {
        RunId::new(s)
    }
}

impl fmt::Display for RunId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Every service name of one run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    run_id: RunId,
}

impl ServiceNames {
    /// Names for run `run_id` (validated).
    pub fn new(run_id: &str) -> Result<ServiceNames, RunIdError> {
        Ok(ServiceNames {
            run_id: RunId::new(run_id)?,
        })
    }

    /// Names for an already validated id.
    pub fn for_run(run_id: RunId) -> ServiceNames {
        ServiceNames { run_id }
    }

    /// The run id.
    pub fn run_id(&self) -> &RunId {
        &self.run_id
    }

    fn name(&self, suffix: &str) -> String {
        format!("{}/{suffix}", self.run_id)
    }

    /// `<run-id>/transitions`: transition batches, actors → learner, daemon.
    pub fn transitions(&self) -> String {
        self.name("transitions")
    }

    /// `<run-id>/reset-states`: states the rule-based agent passed after an abort, actors →
    /// curriculum daemon.
    pub fn reset_states(&self) -> String {
        self.name("reset-states")
    }

    /// `<run-id>/predictor-weights`: RND predictor weights, latest value.
    pub fn predictor_weights(&self) -> String {
        self.name("predictor-weights")
    }

    /// `<run-id>/learner-status`: learner progress and flow-control credit, latest value.
    pub fn learner_status(&self) -> String {
        self.name("learner-status")
    }

    /// `<run-id>/weights`: policy weights, latest value.
    pub fn weights(&self) -> String {
        self.name("weights")
    }

    /// `<run-id>/initial-states`: the informative set, latest value.
    pub fn initial_states(&self) -> String {
        self.name("initial-states")
    }

    /// `<run-id>/episodes`: episode summaries.
    pub fn episodes(&self) -> String {
        self.name("episodes")
    }

    /// `<run-id>/status`: actor status.
    pub fn status(&self) -> String {
        self.name("status")
    }

    /// `<run-id>/events/<topic>`: the wake-up event paired with pub/sub service `topic`
    /// (`transitions`, `weights`, ...).
    pub fn events(&self, topic: &str) -> String {
        format!("{}/events/{topic}", self.run_id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_the_prefix() {
        let n = ServiceNames::new("run-7_a").unwrap();
        assert_eq!(n.transitions(), "run-7_a/transitions");
        assert_eq!(n.weights(), "run-7_a/weights");
        assert_eq!(n.initial_states(), "run-7_a/initial-states");
        assert_eq!(n.episodes(), "run-7_a/episodes");
        assert_eq!(n.events("transitions"), "run-7_a/events/transitions");
    }

    #[test]
    fn bad_ids_get_typed_errors() {
        assert_eq!(RunId::new(""), Err(RunIdError::Empty));
        assert!(matches!(
            RunId::new(&"a".repeat(65)),
            Err(RunIdError::TooLong { len: 65, .. })
        ));
        assert!(RunId::new(&"a".repeat(64)).is_ok());
        assert_eq!(
            RunId::new("ab/c"),
            Err(RunIdError::BadChar { found: '/', at: 2 })
        );
        assert_eq!(
            RunId::new("Run"),
            Err(RunIdError::BadChar { found: 'R', at: 0 })
        );
        assert_eq!(RunId::new("-x"), Err(RunIdError::BadStart));
    }
}
