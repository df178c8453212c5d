//! Surrounding traffic: IDM car-following along fixed routes, ignoring right of way.

pub mod idm;
pub mod npc;

pub use idm::Idm;
pub use npc::Npc;
