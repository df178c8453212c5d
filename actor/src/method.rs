//! Methods as combinations of strategies (DESIGN's method table): when to abort, how the car
//! gets back, where the next episode starts, and who drives forward. Baselines are
//! configuration: everything downstream (the episode loop, the brains, the runtime's
//! processes, the harness's figures) asks the [`Strategies`], never the method's name.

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

/// The strategies of one method (or of the ingest benchmark, [`Strategies::INGEST`]).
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
    /// Render the BEV of every forward state into the brain's buffer (novelty aborts read
    /// it; the ingest benchmark sends it with every record).
    pub forward_bev: bool,
}

impl Strategies {
    /// The ingest benchmark's episodes (not a method): random actions, a teleport after
    /// every episode, uniform initial states, and every forward BEV rendered, so that each
    /// step is a full record.
    pub const INGEST: Strategies = Strategies {
        abort: AbortRule::Never,
        way_back: WayBack::Teleport,
        next: NextInitialState::Uniform,
        driver: Driver::Random,
        forward_bev: true,
    };

    /// The ingest benchmark with the actor's per-step inference: as [`Strategies::INGEST`],
    /// but the policy chooses every action (the runtime's actors also compute every rendered
    /// state's novelty; they never abort).
    pub const INGEST_INFERENCE: Strategies = Strategies {
        driver: Driver::Sac,
        ..Strategies::INGEST
    };

    /// Whether the states the rule-based agent passes after an abort go into per-initial-
    /// state reset buffers: they score `e_i` for an informative curriculum and anchor the
    /// novelty scale of every method that aborts on novelty.
    pub fn uses_reset_buffers(self) -> bool {
        self.next == NextInitialState::Informative || self.abort == AbortRule::Novelty
    }

    /// Whether the learner trains an RND predictor (and publishes its weights).
    pub fn trains_predictor(self) -> bool {
        self.abort == AbortRule::Novelty
    }

    /// Whether the forward policy is learned (SAC trains on the forward transitions); a
    /// random driver never reads a policy, so nothing is trained for it.
    pub fn trains_policy(self) -> bool {
        self.driver == Driver::Sac
    }

    /// Whether a learned reset agent (LNT) judges forward actions or drives back.
    pub fn uses_reset_agent(self) -> bool {
        self.abort == AbortRule::ResetQ || self.way_back == WayBack::ResetPolicy
    }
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
            forward_bev: abort == A::Novelty,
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
        let uses = |m: Method| m.strategies().uses_reset_buffers();
        assert!(uses(Method::Ours) && uses(Method::OursUniform));
        assert!(!uses(Method::OursWoCurr) && !uses(Method::Oracle) && !uses(Method::Lnt));
        assert!(Method::Lnt.strategies().uses_reset_agent());
        assert!(
            Method::ALL
                .iter()
                .all(|&m| m.strategies().forward_bev == m.strategies().trains_predictor())
        );
        let ingest = Strategies::INGEST;
        assert!(ingest.forward_bev && !ingest.uses_reset_buffers() && !ingest.trains_predictor());
    }
}
