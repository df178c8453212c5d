//! Cross-process integration and fault tests live in this crate's tests/ folder.
