//! The five tasks by name, as every record and manifest spells them. The simulator has its
//! own `sim::Task` (it depends on nothing of ours); the actor crate converts between the two
//! with exhaustive matches, and a test there checks that both list the same names in the
//! same order.

use serde::{Deserialize, Serialize};

/// One of the paper's five urban driving tasks.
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

    /// Command-line (and serde) name.
    pub fn name(self) -> &'static str {
        match self {
            Task::Detour => "detour",
            Task::ThreeWay => "three-way",
            Task::FourWay => "four-way",
            Task::FiveWay => "five-way",
            Task::Roundabout => "roundabout",
        }
    }
}

impl std::fmt::Display for Task {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown task name.
#[derive(Debug, thiserror::Error)]
#[error("unknown task '{0}' (expected one of: detour, three-way, four-way, five-way, roundabout)")]
pub struct UnknownTask(pub String);

impl std::str::FromStr for Task {
    type Err = UnknownTask;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Task::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| UnknownTask(s.to_owned()))
    }
}
