//! The experiment harness behind `reproduce`: one local training run per (task, method,
//! seed), each written to its own file as soon as it finishes (runs already on disk under
//! the same settings are kept), Table II and the per-run tables rebuilt from whatever runs
//! exist, with the paper's numbers beside ours, and the paper's figures as PNGs.

/// The harness's errors.
pub mod error;
/// The results figures (PNG) from the runs on disk.
pub mod figures;
/// Training the missing runs of a plan, and the run files it accepts.
pub mod reproduce;
/// Mean, standard deviation, confidence interval, median.
pub mod stats;
/// The tables of `table.md`.
pub mod tables;

pub use error::HarnessError;
pub use reproduce::{Plan, RunRecord, run_missing, stored_runs};
