//! Observations written into caller-provided buffers: the policy vector and the
//! bird's-eye-view segmentation mask.

pub mod bev;
pub mod policy;

pub use bev::{BEV_CHANNELS, BEV_LEN, BEV_SIZE};
pub use policy::{K_NEAREST, POLICY_OBS_LEN};
