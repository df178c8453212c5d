//! One `main` shape and one exit-status convention for every binary of the workspace:
//!
//! | status | meaning |
//! |---|---|
//! | 0 | done (or `--help` / `--version`) |
//! | 1 | a runtime failure ([`FAILURE`]) |
//! | 2 | bad input: the command line, a configuration file, an input folder ([`BAD_INPUT`]) |
//! | 130 | interrupted by Ctrl-C before the work was done ([`INTERRUPTED`], `spawn-actors`) |
//!
//! A command-line error is clap's own message, in full (it names the argument and shows the
//! usage); any other failure is one line on stderr, `name: error: cause: cause …`, and it is
//! bad input exactly when the binary marked it so with [`bad_input`].
//!
//! ```no_run
//! use std::process::ExitCode;
//! #[derive(clap::Parser)]
//! struct Cli {
//!     #[arg(long)]
//!     steps: u64,
//! }
//! fn main() -> ExitCode {
//!     av_cli::main("demo", |cli: Cli| {
//!         if cli.steps == 0 {
//!             return Err(av_cli::bad_input("--steps must be at least 1"));
//!         }
//!         Ok(ExitCode::SUCCESS)
//!     })
//! }
//! ```
//!
//! Benchmarks summarise their repetitions with [`stats::median`].

/// Summary statistics every benchmark reports with.
pub mod stats;

use std::error::Error;
use std::fmt;
use std::process::ExitCode;

/// Exit status of a runtime failure.
pub const FAILURE: u8 = 1;
/// Exit status of bad input (clap uses it for argument errors too).
pub const BAD_INPUT: u8 = 2;
/// Exit status of a run interrupted by Ctrl-C (128 + SIGINT, as a shell reports it).
pub const INTERRUPTED: u8 = 130;

/// An error caused by the caller's input; `main` exits with [`BAD_INPUT`] for it.
#[derive(Debug)]
pub struct BadInput(Box<dyn Error + Send + Sync + 'static>);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl Error for BadInput {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        self.0.source()
    }
}

/// Marks `e` (an error, an `anyhow::Error` or a message) as bad input.
pub fn bad_input(e: impl Into<Box<dyn Error + Send + Sync + 'static>>) -> anyhow::Error {
    anyhow::Error::new(BadInput(e.into()))
}

/// Whether `e` (or an error in its chain) was marked with [`bad_input`].
pub fn is_bad_input(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.is::<BadInput>())
}

/// The error and its causes on one line: `error: cause: cause`, each cause's own line
/// breaks folded into spaces.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for (k, c) in e.chain().enumerate() {
        if k > 0 {
            out.push_str(": ");
        }
        let text = c.to_string();
        let mut first = true;
        for part in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
            if !first {
                out.push(' ');
            }
            out.push_str(part);
            first = false;
        }
    }
    out
}

/// Parses `C` from the command line (clap prints its own errors in full and exits 2; help
/// and version exit 0), runs `run`, and maps its result to the exit status: `run`'s own
/// code, or [`FAILURE`] / [`BAD_INPUT`] after printing the error as `name: ` + [`one_line`].
pub fn main<C: clap::Parser>(
    name: &str,
    run: impl FnOnce(C) -> anyhow::Result<ExitCode>,
) -> ExitCode {
    restore_sigpipe();
    let cli = C::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("{name}: {}", one_line(&e));
            ExitCode::from(if is_bad_input(&e) { BAD_INPUT } else { FAILURE })
        }
    }
}

/// A closed pipe on stdout (`… --json | head -c 100`) ends the process quietly, as it does
/// `cat` or `grep`, instead of making the next `println!` panic: Rust starts every program
/// with SIGPIPE ignored, so writes fail with EPIPE; this restores the default action.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: `signal` with a valid signal number and `SIG_DFL` has no preconditions; it runs
    // first thing in `main`, before this process starts any thread or installs a handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug)]
    struct Multi;
    impl fmt::Display for Multi {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("parse error at line 1\n  |\n1 | x = 1\n  | ^\nunknown field `x`")
        }
    }
    impl Error for Multi {}

    #[test]
    fn bad_input_survives_context_and_the_chain_is_one_line() {
        let e = bad_input(Multi).context("bad config f.toml");
        assert!(is_bad_input(&e));
        assert_eq!(
            one_line(&e),
            "bad config f.toml: parse error at line 1 | 1 | x = 1 | ^ unknown field `x`"
        );
        let plain = anyhow::Error::new(Multi).context("training run");
        assert!(!is_bad_input(&plain));
        assert!(is_bad_input(&bad_input("--steps must be at least 1")));
        assert_eq!(
            one_line(&bad_input("--steps must be at least 1")),
            "--steps must be at least 1"
        );
    }
}
