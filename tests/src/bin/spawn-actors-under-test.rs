//! `spawn-actors` for the cross-process tests of this crate.

fn main() -> std::process::ExitCode {
    runtime::cli::main()
}
