//! sim
pub mod math;
pub mod road;
pub mod tasks;
