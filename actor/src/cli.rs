//! Plumbing shared by the crate's binaries: argument errors and failures as one line on
//! stderr with exit status 2, and reading a `LocalConfig` TOML.

use crate::local::LocalConfig;
use std::path::Path;

/// Parses the command line; help and version print and exit 0, anything else prints
/// `name: <first line of the error>` and exits 2.
pub fn parse_or_exit<C: clap::Parser>(name: &str) -> C {
    match C::try_parse() {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            std::process::exit(0);
        }
        Err(e) => {
            let msg = e.to_string();
            let first = msg.lines().next().unwrap_or("invalid arguments");
            eprintln!("{name}: {}", first.trim_start_matches("error: "));
            std::process::exit(2);
        }
    }
}

/// Prints `name: <error chain>` and exits 2 on error.
pub fn exit_on_error(name: &str, result: anyhow::Result<()>) {
    if let Err(e) = result {
        eprintln!("{name}: {e:#}");
        std::process::exit(2);
    }
}

/// Reads a `LocalConfig` from TOML; unknown keys and wrong types are one-line errors.
pub fn load_config(path: &Path) -> anyhow::Result<LocalConfig> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "bad config {}: {}",
            path.display(),
            e.message().replace('\n', " ")
        )
    })
}
