//! novelty crate (placeholder until its issue lands).
