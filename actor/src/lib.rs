//! actor crate (placeholder until its issue lands).
