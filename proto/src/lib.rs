//! proto crate (placeholder until its issue lands).
