//! `spawn-actors`: see [`actor::runtime::cli`].

fn main() {
    actor::runtime::cli::main();
}
