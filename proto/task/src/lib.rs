//! The paper's five urban driving tasks, defined once: the simulator builds them
//! (`sim::TaskSpec::build`), the process contracts and run records name them (`proto`), and
//! both re-export this [`Task`], so a record can never name a task the simulator lacks.
//! This crate depends on nothing of ours, which is what lets the simulator (and its Python
//! package) use it without the shared-memory transport that `proto` brings.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// One of the five urban driving tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Task {
    /// Pass a blocked lane through the oncoming lane.
    Detour,
    /// Unsignalised T-junction, left turn from the stem.
    ThreeWay,
    /// Unsignalised four-way crossing, straight through.
    FourWay,
    /// Unsignalised five-way junction.
    FiveWay,
    /// Single-lane roundabout, third exit.
    Roundabout,
}

impl Task {
    /// Every task, in the paper's order (Table II's columns).
    pub const ALL: [Task; 5] = [
        Task::Detour,
        Task::ThreeWay,
        Task::FourWay,
        Task::FiveWay,
        Task::Roundabout,
    ];

    /// The command-line (and serde) name (`four-way`).
    pub fn name(self) -> &'static str {
        match self {
            Task::Detour => "detour",
            Task::ThreeWay => "three-way",
            Task::FourWay => "four-way",
            Task::FiveWay => "five-way",
            Task::Roundabout => "roundabout",
        }
    }

    /// Step limit of a forward episode on this task (10 Hz steps), part of the task's
    /// definition: training, evaluation and every `sim` command use it unless a
    /// configuration overrides it (`sim::EnvConfig::max_steps`). A change here changes the
    /// simulator's behaviour and so its `DYNAMICS_VERSION`.
    pub fn step_limit(self) -> u32 {
        match self {
            Task::Detour => 390,
            Task::ThreeWay => 390,
            Task::FourWay | Task::FiveWay => 410,
            Task::Roundabout => 750,
        }
    }

    /// Whether the task uses the detour reward (paper eq. 3) rather than eq. 4.
    pub fn is_detour(self) -> bool {
        self == Task::Detour
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown task name.
#[derive(Debug, thiserror::Error)]
#[error("unknown task '{0}' (expected one of: detour, three-way, four-way, five-way, roundabout)")]
pub struct UnknownTask(pub String);

impl FromStr for Task {
    type Err = UnknownTask;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Task::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| UnknownTask(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::Task;

    #[test]
    fn names_round_trip_through_parse_display_and_serde() {
        for t in Task::ALL {
            assert_eq!(t.name().parse::<Task>().unwrap(), t);
            assert_eq!(t.to_string(), t.name());
            assert_eq!(
                serde_json::to_string(&t).unwrap(),
                format!("\"{}\"", t.name())
            );
        }
        let err = "four_way".parse::<Task>().unwrap_err().to_string();
        assert!(
            err.contains("four_way") && err.contains("four-way"),
            "{err}"
        );
    }
}
