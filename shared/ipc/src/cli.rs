//! The command-line options the daemon's programs share, defined once and flattened into each
//! program's arguments (`#[command(flatten)]`), with one spelling everywhere, and the logging
//! set-up every `main` starts with.
//!
//! | option | programs |
//! | --- | --- |
//! | `--config FILE` (required: [`InstallationArgs`]) | `ins-acquisition`, `ins-estimator`, `ins run` |
//! | `--config FILE` (optional: [`OptionalInstallationArgs`]) | `ins-publisher`, `ins-tap` |
//! | `--prefix P` (alias `--iceoryx2-prefix`: [`PrefixArg`]) | all of them |

use std::path::PathBuf;

/// `--prefix P`: iceoryx2's `global.prefix`, over the configuration's. `--iceoryx2-prefix`, the
/// spelling of earlier releases, is a visible alias.
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct PrefixArg {
    /// iceoryx2 global.prefix, over the configuration's [iceoryx2] prefix: gives a test or a
    /// second installation its own shared-memory namespace (1 to 32 of A-Z a-z 0-9 _ - .).
    #[arg(
        long = "prefix",
        visible_alias = "iceoryx2-prefix",
        value_name = "P",
        value_parser = parse_prefix
    )]
    pub prefix: Option<String>,
}

/// The installation's configuration, required, and the prefix.
#[derive(Debug, Clone, PartialEq, Eq, clap::Args)]
pub struct InstallationArgs {
    /// The installation's configuration (TOML; docs/configuration.md): ports, channels,
    /// filter, [iceoryx2] prefix and service names.
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
    /// The prefix.
    #[command(flatten)]
    pub prefix: PrefixArg,
}

/// The installation's configuration, optional (without it, iceoryx2's defaults and the default
/// service names), and the prefix.
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct OptionalInstallationArgs {
    /// The installation's configuration (TOML; docs/configuration.md), for its [iceoryx2]
    /// settings, service names and board period.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The prefix.
    #[command(flatten)]
    pub prefix: PrefixArg,
}

/// A prefix as [`crate::is_valid_prefix`] accepts it, or why not.
pub fn parse_prefix(text: &str) -> Result<String, String> {
    if crate::is_valid_prefix(text) {
        Ok(text.to_owned())
    } else {
        Err(format!(
            "allowed are 1 to {} of A-Z a-z 0-9 _ - . (not . or ..)",
            crate::MAX_PREFIX_BYTES
        ))
    }
}

/// Command lines for each program's test of the shared options: `program --config c.toml
/// --prefix p rest…` and the same with `--iceoryx2-prefix`.
pub fn example_command_lines(program: &str, rest: &[&str]) -> [Vec<String>; 2] {
    ["--prefix", "--iceoryx2-prefix"].map(|flag| {
        [program, "--config", "c.toml", flag, "p"]
            .iter()
            .chain(rest)
            .map(|s| (*s).to_owned())
            .collect()
    })
}

/// Logs through `tracing` to standard error, at `RUST_LOG`'s levels (`default_level`, e.g.
/// "info", without it), and quiets iceoryx2's own log to its errors.
pub fn init_logging(default_level: &str) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Both {
        #[command(flatten)]
        installation: InstallationArgs,
    }

    #[test]
    fn one_spelling_and_the_old_one_as_an_alias() {
        for argv in example_command_lines("x", &[]) {
            let args = Both::try_parse_from(argv).unwrap();
            assert_eq!(args.installation.config, PathBuf::from("c.toml"));
            assert_eq!(args.installation.prefix.prefix.as_deref(), Some("p"));
        }
        assert!(Both::try_parse_from(["x", "--config", "c.toml", "--prefix", "a/b"]).is_err());
        assert!(Both::try_parse_from(["x", "--config", "c.toml", "--prefix", ".."]).is_err());
        assert!(Both::try_parse_from(["x", "--prefix", "p"]).is_err());
    }
}
