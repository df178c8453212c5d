//! What SAC learns from the rule-based agent's drives: which drives on to the goal
//! (`learn-from-reset-drive`), and what a novelty abort's hand-over teaches
//! (`bootstrap-aborts`, `hand-over-failure-reward`), resolved once per run as a
//! [`HandOverLearning`] that the in-process and the distributed actor both hold.
//!
//! By the paper's Algorithm 1 the forward buffer holds forward-policy transitions only. The
//! probes of docs/RESULTS.md ("Why `ours` falls into the stop trap") also give SAC the
//! rule-based drive that takes the car on to the goal, after every hand-over or only after
//! a forward time-out; its states never train the RND predictor. In a TOML file the setting
//! is `false` (the paper), `true` (after aborts and time-outs, the first probe's spelling) or
//! `"time-outs"`; `"off"` and `"aborts-and-time-outs"` name the other two as well.

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// Which rule-based drives on to the goal reach SAC's replay.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ResetDriveLearning {
    /// None (the paper's Algorithm 1).
    #[default]
    Off,
    /// Only the drive after a forward-phase time-out (the car stood or crawled until the
    /// step limit), never the drive after a novelty abort.
    AfterTimeOuts,
    /// The drive after an abort and after a time-out.
    AfterAbortsAndTimeOuts,
}

impl ResetDriveLearning {
    /// Whether SAC learns from the drive that follows an abort (`after_abort`) or a
    /// time-out (`!after_abort`).
    pub fn learns(self, after_abort: bool) -> bool {
        match self {
            Self::Off => false,
            Self::AfterTimeOuts => !after_abort,
            Self::AfterAbortsAndTimeOuts => true,
        }
    }

    /// Whether SAC learns from any rule-based drive (left out of the settings digest when
    /// not, so that runs of the paper's setting keep their digests).
    pub fn is_off(&self) -> bool {
        *self == Self::Off
    }
}

/// The three hand-over settings of a run, resolved once from its [`LocalConfig`]: what SAC
/// learns from the rule-based agent besides the forward transitions. All off for a run that
/// trains no forward policy, so that both brains (in-process and distributed) decide alike
/// by construction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HandOverLearning {
    reset_drive: ResetDriveLearning,
    abort_bootstrap: Option<f32>,
    failure_reward: Option<f32>,
    back_up_fails: bool,
}

impl HandOverLearning {
    /// The settings of a run whose forward policy is trained (`learns`), else none:
    /// `reset_drive` (`learn-from-reset-drive`), `abort_bootstrap` (`bootstrap-aborts`, with
    /// SAC's discount `gamma`), `failure_reward` (`hand-over-failure-reward`, 0 = off) and
    /// `back_up_fails` (`back-up-is-hand-over-failure`).
    /// [`crate::LocalConfig::hand_over_learning`] reads them from a configuration.
    pub fn new(
        learns: bool,
        reset_drive: ResetDriveLearning,
        bootstrap_aborts: bool,
        gamma: f32,
        failure_reward: f32,
        back_up_fails: bool,
    ) -> Self {
        if !learns {
            return Self::default();
        }
        Self {
            reset_drive,
            abort_bootstrap: bootstrap_aborts.then_some(gamma),
            failure_reward: (failure_reward != 0.0).then_some(failure_reward),
            back_up_fails,
        }
    }

    /// Whether a novelty abort's hand-over is learned as failed
    /// ([`HandOverLearning::failure_reward`]): it ended in a manual reset (`manual_reset`),
    /// or the agent reached the goal only by backing out of a standoff
    /// (`saved_by_backing_up`) and `back-up-is-hand-over-failure` is on.
    pub fn learned_as_failed(&self, manual_reset: bool, saved_by_backing_up: bool) -> bool {
        manual_reset || (saved_by_backing_up && self.back_up_fails)
    }

    /// Whether SAC learns the rule-based drive on to the goal that follows an abort
    /// (`after_abort`) or a time-out (`!after_abort`).
    pub fn learns_from_reset_drive(&self, after_abort: bool) -> bool {
        self.reset_drive.learns(after_abort)
    }

    /// Whether SAC learns any rule-based drive on to the goal.
    pub fn learns_any_reset_drive(&self) -> bool {
        !self.reset_drive.is_off()
    }

    /// `Some(gamma)` (SAC's discount) where SAC learns each abort's hand-over as one
    /// terminal transition rewarded with the drive's discounted return (`bootstrap-aborts`).
    pub fn abort_bootstrap(&self) -> Option<f32> {
        self.abort_bootstrap
    }

    /// `Some(reward)` where SAC learns the aborted state of a failed hand-over as terminal
    /// with that reward, once per action (`hand-over-failure-reward`).
    pub fn failure_reward(&self) -> Option<f32> {
        self.failure_reward
    }
}

impl Serialize for ResetDriveLearning {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // The booleans keep the digests of the runs made when the setting was a flag.
        match self {
            Self::Off => s.serialize_bool(false),
            Self::AfterTimeOuts => s.serialize_str("time-outs"),
            Self::AfterAbortsAndTimeOuts => s.serialize_bool(true),
        }
    }
}

struct SettingVisitor;

impl Visitor<'_> for SettingVisitor {
    type Value = ResetDriveLearning;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(r#"false, true, "off", "time-outs" or "aborts-and-time-outs""#)
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
        Ok(if v {
            ResetDriveLearning::AfterAbortsAndTimeOuts
        } else {
            ResetDriveLearning::Off
        })
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        match v {
            "off" => Ok(ResetDriveLearning::Off),
            "time-outs" => Ok(ResetDriveLearning::AfterTimeOuts),
            "aborts-and-time-outs" => Ok(ResetDriveLearning::AfterAbortsAndTimeOuts),
            other => Err(E::invalid_value(de::Unexpected::Str(other), &self)),
        }
    }
}

impl<'de> Deserialize<'de> for ResetDriveLearning {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SettingVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize, Serialize)]
    struct Doc {
        v: ResetDriveLearning,
    }

    fn parse(v: &str) -> Result<ResetDriveLearning, toml::de::Error> {
        toml::from_str::<Doc>(&format!("v = {v}")).map(|d| d.v)
    }

    #[test]
    fn every_spelling_parses_and_round_trips() {
        for (text, want) in [
            ("false", ResetDriveLearning::Off),
            ("true", ResetDriveLearning::AfterAbortsAndTimeOuts),
            ("\"off\"", ResetDriveLearning::Off),
            ("\"time-outs\"", ResetDriveLearning::AfterTimeOuts),
            (
                "\"aborts-and-time-outs\"",
                ResetDriveLearning::AfterAbortsAndTimeOuts,
            ),
        ] {
            let got = parse(text).unwrap();
            assert_eq!(got, want, "{text}");
            let back = toml::to_string(&Doc { v: got }).unwrap();
            assert_eq!(parse(back.trim().trim_start_matches("v = ")).unwrap(), want);
        }
        // The flag's spelling serialises as before (settings digests of earlier probes).
        let flag = toml::to_string(&Doc {
            v: ResetDriveLearning::AfterAbortsAndTimeOuts,
        })
        .unwrap();
        assert_eq!(flag.trim(), "v = true");
    }

    #[test]
    fn a_misspelling_names_the_choices() {
        let e = parse("\"timeouts\"").unwrap_err().to_string();
        assert!(e.contains("time-outs") && e.contains("timeouts"), "{e}");
        assert!(parse("1").is_err());
    }

    #[test]
    fn a_run_that_trains_no_policy_learns_no_hand_over() {
        let (drive, gamma) = (ResetDriveLearning::AfterTimeOuts, 0.99);
        let on = HandOverLearning::new(true, drive, true, gamma, -50.0, true);
        assert!(on.learns_from_reset_drive(false) && !on.learns_from_reset_drive(true));
        assert!(on.learns_any_reset_drive());
        assert_eq!(on.abort_bootstrap(), Some(gamma));
        assert_eq!(on.failure_reward(), Some(-50.0));
        assert!(on.learned_as_failed(false, true));
        let off = HandOverLearning::new(false, drive, true, gamma, -50.0, true);
        assert_eq!(off, HandOverLearning::default());
        assert!(!off.learns_any_reset_drive() && !off.learns_from_reset_drive(false));
        assert_eq!((off.abort_bootstrap(), off.failure_reward()), (None, None));
        assert!(!off.learned_as_failed(false, true));
        // The off values are the paper's Algorithm 1: nothing but forward transitions.
        let paper = HandOverLearning::new(true, ResetDriveLearning::Off, false, gamma, 0.0, false);
        assert_eq!(paper, HandOverLearning::default());
    }

    #[test]
    fn a_hand_over_saved_by_backing_up_is_learned_as_failed_only_when_asked() {
        let drive = ResetDriveLearning::AfterAbortsAndTimeOuts;
        for back_up_fails in [false, true] {
            let h = HandOverLearning::new(true, drive, false, 0.99, -50.0, back_up_fails);
            assert!(h.learned_as_failed(true, false) && h.learned_as_failed(true, true));
            assert!(!h.learned_as_failed(false, false));
            assert_eq!(h.learned_as_failed(false, true), back_up_fails);
        }
    }

    #[test]
    fn only_the_chosen_drives_are_learned() {
        use ResetDriveLearning::*;
        assert!(!Off.learns(true) && !Off.learns(false));
        assert!(!AfterTimeOuts.learns(true) && AfterTimeOuts.learns(false));
        assert!(AfterAbortsAndTimeOuts.learns(true) && AfterAbortsAndTimeOuts.learns(false));
    }
}
