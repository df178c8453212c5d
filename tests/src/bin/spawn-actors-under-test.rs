//! `spawn-actors` for the cross-process tests of this crate.

fn main() {
    actor::runtime::cli::main();
}
