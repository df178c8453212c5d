//! Methods as combinations of three strategies (DESIGN's method table): when to abort, how
//! the car gets back, and where the next episode starts. Baselines are configuration.

pub use proto::{Method, UnknownMethod};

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

/// The method table: which strategies each [`Method`] combines.
pub trait MethodStrategies {
    /// The method's strategies.
    fn strategies(self) -> Strategies;
}

impl MethodStrategies for Method {
    fn strategies(self) -> Strategies {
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
