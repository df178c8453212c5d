//! Methods as combinations of three strategies (DESIGN's method table): when to abort, how
//! the car gets back, and where the next episode starts. Baselines are configuration.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A training method of the paper's Table II.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Random actions, teleport after every episode.
    Random,
    /// SAC with a teleport after every episode.
    Oracle,
    /// Leave No Trace (Eysenbach et al. 2018): aborts when a learned reset agent's Q of the
    /// forward action falls below `q-min`; the reset policy drives back; uniform initial states.
    Lnt,
    /// No aborts, rule-based way back, uniform initial states.
    OursWoCurr,
    /// Novelty aborts, rule-based way back, informative initial states.
    Ours,
    /// Ablation of `ours` (Figs. 6–7): novelty aborts and the rule-based way back, but
    /// uniform initial states instead of the informative set.
    OursUniform,
}

/// When a forward episode is cut short.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AbortRule {
    /// Never.
    Never,
    /// When the RND novelty of the current state reaches λ0.
    Novelty,
    /// When the reset agent's `Q(s, a)` of the forward action `a` is below `q-min` (LNT;
    /// `a` is then not executed).
    ResetQ,
}

/// How the car gets to the next initial state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WayBack {
    /// A person teleports it: a manual reset after every episode.
    Teleport,
    /// The rule-based agent drives on to the goal and back.
    RuleBased,
    /// The learned reset policy (LNT) drives on to the goal and back.
    ResetPolicy,
}

/// Where the next episode starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NextInitialState {
    /// Uniform over all initial states.
    Uniform,
    /// Uniform over the informative set `{i : λ1 ≤ e_i ≤ λ2}`.
    Informative,
}

/// Which learner drives the forward actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Driver {
    /// Uniformly random actions (no learning).
    Random,
    /// The SAC policy.
    Sac,
}

/// The strategies of one method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Strategies {
    /// Abort rule.
    pub abort: AbortRule,
    /// Way back.
    pub way_back: WayBack,
    /// Next initial state.
    pub next: NextInitialState,
    /// Forward driver.
    pub driver: Driver,
}

impl Method {
    /// Every method implemented, in Table II's order.
    pub const ALL: [Method; 5] = [
        Method::Random,
        Method::Oracle,
        Method::Lnt,
        Method::OursWoCurr,
        Method::Ours,
    ];

    /// Ablations: runnable by name, not rows of Table II.
    pub const ABLATIONS: [Method; 1] = [Method::OursUniform];

    /// The method's strategies.
    pub fn strategies(self) -> Strategies {
        use AbortRule as A;
        use NextInitialState as N;
        use WayBack as W;
        let (abort, way_back, next, driver) = match self {
            Method::Random => (A::Never, W::Teleport, N::Uniform, Driver::Random),
            Method::Oracle => (A::Never, W::Teleport, N::Uniform, Driver::Sac),
            Method::Lnt => (A::ResetQ, W::ResetPolicy, N::Uniform, Driver::Sac),
            Method::OursWoCurr => (A::Never, W::RuleBased, N::Uniform, Driver::Sac),
            Method::Ours => (A::Novelty, W::RuleBased, N::Informative, Driver::Sac),
            Method::OursUniform => (A::Novelty, W::RuleBased, N::Uniform, Driver::Sac),
        };
        Strategies {
            abort,
            way_back,
            next,
            driver,
        }
    }

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Random => "random",
            Method::Oracle => "oracle",
            Method::Lnt => "lnt",
            Method::OursWoCurr => "ours-wo-curr",
            Method::Ours => "ours",
            Method::OursUniform => "ours-uniform",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown method name.
#[derive(Debug, thiserror::Error)]
#[error(
    "unknown method '{0}' (expected one of: random, oracle, lnt, ours-wo-curr, ours, ours-uniform)"
)]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .chain(Method::ABLATIONS)
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod(s.to_owned()))
    }
}

impl From<Method> for proto::Method {
    fn from(m: Method) -> proto::Method {
        match m {
            Method::Random => proto::Method::Random,
            Method::Oracle => proto::Method::Oracle,
            Method::Lnt => proto::Method::Lnt,
            Method::OursWoCurr => proto::Method::OursWoCurr,
            Method::Ours => proto::Method::Ours,
            Method::OursUniform => proto::Method::OursUniform,
        }
    }
}

impl TryFrom<proto::Method> for Method {
    type Error = UnknownMethod;
    fn try_from(m: proto::Method) -> Result<Method, UnknownMethod> {
        match m {
            proto::Method::Random => Ok(Method::Random),
            proto::Method::Oracle => Ok(Method::Oracle),
            proto::Method::OursWoCurr => Ok(Method::OursWoCurr),
            proto::Method::Ours => Ok(Method::Ours),
            proto::Method::OursUniform => Ok(Method::OursUniform),
            proto::Method::Lnt => Ok(Method::Lnt),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_of_strategies() {
        assert_eq!(Method::Oracle.strategies().way_back, WayBack::Teleport);
        assert_eq!(Method::Ours.strategies().abort, AbortRule::Novelty);
        assert_eq!(
            Method::Ours.strategies().next,
            NextInitialState::Informative
        );
        assert_eq!(Method::OursWoCurr.strategies().abort, AbortRule::Never);
        assert_eq!(
            Method::OursWoCurr.strategies().next,
            NextInitialState::Uniform
        );
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().ok(), Some(m));
        }
        let lnt = Method::Lnt.strategies();
        assert_eq!(lnt.abort, AbortRule::ResetQ);
        assert_eq!(lnt.way_back, WayBack::ResetPolicy);
        assert_eq!(lnt.next, NextInitialState::Uniform);
        assert_eq!(lnt.driver, Driver::Sac);
        assert_eq!("lnt".parse::<Method>().ok(), Some(Method::Lnt));
        for m in Method::ALL.into_iter().chain(Method::ABLATIONS) {
            assert_eq!(Method::try_from(proto::Method::from(m)).ok(), Some(m));
            assert_eq!(m.name().parse::<Method>().ok(), Some(m));
        }
        let ab = Method::OursUniform.strategies();
        assert_eq!(
            (ab.abort, ab.way_back, ab.next),
            (
                AbortRule::Novelty,
                WayBack::RuleBased,
                NextInitialState::Uniform
            )
        );
        assert!("leave-no-trace".parse::<Method>().is_err());
    }
}
