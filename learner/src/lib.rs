//! learner crate (placeholder until its issue lands).
