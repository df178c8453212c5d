//! Sizes shared with the simulator. `proto` does not depend on `sim`; the `actor` crate,
//! which depends on both, has a test asserting these equal `sim`'s constants.

/// Length of the policy observation vector (`sim::POLICY_OBS_LEN`).
pub const POLICY_OBS_LEN: usize = 128;
/// Pixels per side of the BEV mask (`sim::BEV_SIZE`).
pub const BEV_SIZE: usize = 84;
/// Channels per BEV pixel (`sim::BEV_CHANNELS`).
pub const BEV_CHANNELS: usize = 4;
/// Bytes of one BEV mask (`sim::BEV_LEN`).
pub const BEV_LEN: usize = BEV_SIZE * BEV_SIZE * BEV_CHANNELS;
/// Number of high-level actions (`sim::Action::COUNT`).
pub const ACTION_COUNT: usize = 3;
/// Most initial states an initial-state set can carry.
pub const MAX_INITIAL_STATES: usize = 64;
