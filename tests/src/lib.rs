//! Cross-process integration and fault tests of the runtime live in this crate's `tests/`
//! folder; they start `spawn-actors-under-test` (the `spawn-actors` entry point) as a child
//! process with a timeout, each in its own run folder (so its own service prefix).
