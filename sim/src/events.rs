//! Per-step episode events and the result of a step.

use std::fmt;

/// A set of events of one step (bit flags).
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Events(pub u8);

impl Events {
    /// The ego reached the goal (forward route).
    pub const GOAL: Events = Events(1);
    /// The ego's footprint intersects another vehicle or an obstacle.
    pub const COLLISION: Events = Events(2);
    /// The ego came closer than the safe distance to another vehicle.
    pub const UNSAFE_DISTANCE: Events = Events(4);
    /// The ego is over a centre line, on the oncoming side.
    pub const CENTRE_LINE: Events = Events(8);
    /// The phase's step limit was reached.
    pub const TIMEOUT: Events = Events(16);
    /// The ego arrived (stopped) at the initial state a return drive was heading for.
    pub const ARRIVED: Events = Events(32);

    /// No events.
    pub const fn empty() -> Events {
        Events(0)
    }

    /// Whether every flag of `other` is set.
    #[inline]
    pub const fn contains(self, other: Events) -> bool {
        self.0 & other.0 == other.0
    }

    /// Sets the flags of `other`.
    #[inline]
    pub fn insert(&mut self, other: Events) {
        self.0 |= other.0;
    }

    /// Raw bits.
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// Whether these events end a forward episode in a success: the goal reached without a
    /// collision (the paper's definition). A step can carry both flags, when the ego touches
    /// another vehicle on the step it reaches the goal; that episode failed.
    #[inline]
    pub const fn is_success(self) -> bool {
        self.contains(Events::GOAL) && !self.contains(Events::COLLISION)
    }
}

impl std::ops::BitOr for Events {
    type Output = Events;
    fn bitor(self, o: Events) -> Events {
        Events(self.0 | o.0)
    }
}

impl fmt::Debug for Events {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names = [
            (Events::GOAL, "GOAL"),
            (Events::COLLISION, "COLLISION"),
            (Events::UNSAFE_DISTANCE, "UNSAFE_DISTANCE"),
            (Events::CENTRE_LINE, "CENTRE_LINE"),
            (Events::TIMEOUT, "TIMEOUT"),
            (Events::ARRIVED, "ARRIVED"),
        ];
        let set: Vec<&str> = names
            .iter()
            .filter(|(e, _)| self.contains(*e))
            .map(|(_, n)| *n)
            .collect();
        write!(f, "Events({})", set.join("|"))
    }
}

/// What one step produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepResult {
    /// Reward of the step (paper eq. 3 or 4).
    pub reward: f32,
    /// Events of the step.
    pub events: Events,
    /// The episode (or return drive) ended: goal, arrival or collision.
    pub done: bool,
    /// The phase's step limit ended it (a time limit, not a terminal state).
    pub truncated: bool,
}

/// The ego's high-level command.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Action {
    /// Drive at the route's speed.
    Go = 0,
    /// Creep forward slowly.
    Crawl = 1,
    /// Brake to a standstill.
    Stop = 2,
}

impl Action {
    /// Number of actions.
    pub const COUNT: usize = 3;
    /// All actions by index.
    pub const ALL: [Action; 3] = [Action::Go, Action::Crawl, Action::Stop];

    /// The action with index `i`.
    pub fn from_index(i: usize) -> Option<Action> {
        Self::ALL.get(i).copied()
    }

    /// Index of the action.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// What the ego is told to do for one step: a high-level action (the policy's whole choice),
/// or backing up along its route at a walking pace — the rule-based agent's way out of a
/// head-on standoff (`EnvConfig::agent_backs_up`), never a policy's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Command {
    /// Drive forward at the action's target speed.
    Act(Action),
    /// Brake to a standstill if moving forward, then reverse along the route.
    BackUp,
}

impl Command {
    /// The high-level action, or `None` for backing up (no policy could have chosen it).
    #[inline]
    pub fn action(self) -> Option<Action> {
        match self {
            Command::Act(a) => Some(a),
            Command::BackUp => None,
        }
    }

    /// Its code: the action's index (0, 1, 2), or 3 for backing up.
    #[inline]
    pub fn code(self) -> u8 {
        match self {
            Command::Act(a) => a as u8,
            Command::BackUp => Action::COUNT as u8,
        }
    }

    /// The command with code `c` ([`Command::code`]).
    pub fn from_code(c: u8) -> Option<Command> {
        if usize::from(c) == Action::COUNT {
            Some(Command::BackUp)
        } else {
            Action::from_index(c.into()).map(Command::Act)
        }
    }
}

impl From<Action> for Command {
    #[inline]
    fn from(a: Action) -> Self {
        Command::Act(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_compose() {
        let mut e = Events::empty();
        e.insert(Events::GOAL);
        e.insert(Events::CENTRE_LINE);
        assert!(
            e.contains(Events::GOAL)
                && e.contains(Events::CENTRE_LINE)
                && !e.contains(Events::COLLISION)
        );
        assert_eq!(format!("{e:?}"), "Events(GOAL|CENTRE_LINE)");
        assert!(e.is_success());
        assert!(!(e | Events::COLLISION).is_success());
        assert!(!Events::TIMEOUT.is_success());
        assert_eq!(Action::from_index(2), Some(Action::Stop));
        assert_eq!(Action::from_index(3), None);
    }
}
