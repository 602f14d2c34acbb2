//! `ins`: the launcher. `ins demo` shows the whole daemon on a simulated drive with nothing
//! configured; `ins run --config FILE` keeps the three processes running on an installation's
//! real ports; `ins check-config FILE` says what is wrong with a configuration.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::{Parser, Subcommand};
use ins_config::Config;
#[cfg(feature = "demo")]
use ins_config::FilterMode;
use ins_deploy::binaries::{self, ACQUISITION, ESTIMATOR, PUBLISHER};
use ins_deploy::child::Program;
#[cfg(feature = "demo")]
use ins_deploy::demo::{self, DemoOptions, ViewMode};
use ins_deploy::{check, supervisor};
use ins_ipc::cli::InstallationArgs;

/// The inertial navigation daemon's launcher.
///
/// The daemon is three processes (ins-acquisition, ins-estimator, ins-publisher) that meet on
/// iceoryx2 shared memory; `ins` starts them, for a demonstration with the simulator or on an
/// installation's ports, and checks configurations. The programs are looked for next to `ins`
/// (the same target directory), then on PATH.
#[derive(Debug, Parser)]
#[command(version, about, long_about)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    #[cfg(feature = "demo")]
    /// Runs a simulated drive through the whole daemon and shows what a consumer receives.
    ///
    /// Starts ins-sim on a pseudo-terminal pair (the DSP board and the GNSS receiver), then
    /// ins-acquisition, ins-estimator and ins-publisher on an iceoryx2 prefix of their own with a
    /// temporary configuration (the paper's sensor set unless --config is given, with the
    /// pseudo-terminals as ports). On a terminal it shows a live view (position, speed, heading,
    /// attitude, GNSS state and outage time, each channel's offset and sensitivity estimate with
    /// its sigma and whether it is observable yet, drops and health), redrawn four times a
    /// second; otherwise it prints one plain line a second. At the end of the scenario or on
    /// Ctrl-C it stops everything (SIGTERM, then SIGKILL after 5 s), checks that nothing of its
    /// prefix is left in shared memory, and prints the accuracy against the simulator's truth.
    /// Exit code 0 when all went well, 1 when a process failed or something was left behind.
    Demo {
        /// ins-sim's built-in scenario: static, turntable, scale-train, urban.
        #[arg(long, default_value = "urban")]
        scenario: String,
        /// Simulated seconds.
        #[arg(long, default_value_t = 240.0)]
        duration: f64,
        /// Pace: a factor of real time, or `max`. Live on the pseudo-terminals up to 10 or so
        /// (the urban drive's accuracy is that of real time). `max` has ins-sim write a
        /// recording and ins-acquisition replay it with its simulated receive times, at 4000
        /// board samples a second (the paper's 16 Hz board at 250x): the chain keeps up, and
        /// the times are right whatever the pace.
        #[arg(long, default_value = "2")]
        speed: String,
        /// What the primary filters estimate, written into the configuration's `[filter] mode`:
        /// fixed, offset, offset+sensitivity (the paper), joint (default: the configuration's).
        #[arg(long, value_parser = parse_mode)]
        mode: Option<FilterMode>,
        /// Seed of the simulation (the same seed gives the same drive).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The example configuration to start from, e.g. deploy/config/mems-imu6-200hz.toml
        /// (default: the paper's sensor set, built in). Its ports, GNSS source, iceoryx2 and
        /// storage settings are replaced.
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// Plain lines even on a terminal.
        #[arg(long, conflicts_with = "live")]
        plain: bool,
        /// The live view even when standard output is not a terminal.
        #[arg(long)]
        live: bool,
        /// Keep the scratch directory (configurations, truth, the processes' logs); it is kept
        /// anyway when something failed.
        #[arg(long)]
        keep: bool,
    },
    /// The demonstration: not in this build (the vehicle's `ins` is built without it, with
    /// `--no-default-features`); run it from the repository: `cargo run --release -p
    /// ins-deploy --bin ins -- demo`.
    #[cfg(not(feature = "demo"))]
    Demo {
        /// Whatever was given.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Runs the three processes on the installation's ports and keeps them running.
    ///
    /// Each process that ends is started again after 100 ms, doubling at each failure in a row
    /// up to 10 s, and back to 100 ms after a minute of good running. SIGINT or SIGTERM stops
    /// them all (acquisition first), each with SIGTERM and then SIGKILL after the stop timeout.
    /// The processes log to this program's standard error; `ins` logs through tracing
    /// (RUST_LOG, default info). Under systemd, prefer the units in deploy/systemd, which
    /// restart each process and watch it with the watchdog.
    Run {
        /// --config FILE (checked first; see `ins check-config`) and --prefix P, passed to all
        /// three (the options every program shares).
        #[command(flatten)]
        installation: InstallationArgs,
        /// Seconds each process has to stop after SIGTERM before it is killed.
        #[arg(long, default_value_t = 5.0)]
        stop_timeout_s: f64,
        /// An extra argument for ins-acquisition (repeat for more), e.g. `--acquisition-arg=--record=drive.insrec`.
        #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
        acquisition_arg: Vec<String>,
        /// An extra argument for ins-estimator (repeat for more), e.g. `--estimator-arg=--mlockall`.
        #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
        estimator_arg: Vec<String>,
        /// An extra argument for ins-publisher (repeat for more), e.g. `--publisher-arg=--nmea-port=/dev/ttyS2`.
        #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
        publisher_arg: Vec<String>,
    },
    /// Checks an installation's configuration and says what is wrong, in words.
    ///
    /// Every error is printed with its key path and line; warnings (accepted but doubtful) are
    /// printed too. Exit code 0 when valid, 1 when not, 2 when the file cannot be read.
    CheckConfig {
        /// The configuration file (TOML; docs/configuration.md).
        file: PathBuf,
    },
}

/// A `[filter] mode` as the configuration writes it.
#[cfg(feature = "demo")]
fn parse_mode(text: &str) -> Result<FilterMode, String> {
    FilterMode::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = FilterMode::ALL.iter().map(|m| m.name()).collect();
        format!("not a filter mode; the modes are {}", names.join(", "))
    })
}

fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .map_err(|e| anyhow::anyhow!("cannot install the SIGINT/SIGTERM handler: {e}"))?;
    Ok(stop)
}

fn main() -> ExitCode {
    let args = Args::parse();
    let code = match args.command {
        Command::CheckConfig { file } => {
            ins_ipc::cli::init_logging("warn");
            let (report, code) = check::check(&file);
            print!("{report}");
            code
        }
        #[cfg(feature = "demo")]
        Command::Demo {
            scenario,
            duration,
            speed,
            mode,
            seed,
            config,
            plain,
            live,
            keep,
        } => {
            ins_ipc::cli::init_logging("warn");
            let options = DemoOptions {
                scenario,
                duration_s: duration,
                speed,
                mode,
                seed,
                config,
                keep,
                view: if plain {
                    ViewMode::Plain
                } else if live {
                    ViewMode::Live
                } else {
                    ViewMode::Auto
                },
            };
            match stop_flag().and_then(|stop| demo::run(&options, &stop)) {
                Ok(outcome) => {
                    println!("{}", demo::report(&outcome));
                    outcome.exit_code()
                }
                Err(e) => {
                    eprintln!("ins demo: {e:#}");
                    1
                }
            }
        }
        #[cfg(not(feature = "demo"))]
        Command::Demo { .. } => {
            eprintln!(
                "ins demo: this ins was built without the demonstration (the vehicle's \
                 launcher); run it from the repository: cargo run --release -p ins-deploy \
                 --bin ins -- demo"
            );
            2
        }
        Command::Run {
            installation,
            stop_timeout_s,
            acquisition_arg,
            estimator_arg,
            publisher_arg,
        } => {
            ins_ipc::cli::init_logging("info");
            match run(
                &installation.config,
                installation.prefix.prefix.as_deref(),
                stop_timeout_s,
                [acquisition_arg, estimator_arg, publisher_arg],
            ) {
                Ok(()) => 0,
                Err(e) => {
                    eprintln!("ins run: {e:#}");
                    1
                }
            }
        }
    };
    ExitCode::from(u8::try_from(code).unwrap_or(1))
}

fn run(
    config_path: &std::path::Path,
    prefix: Option<&str>,
    stop_timeout_s: f64,
    extra: [Vec<String>; 3],
) -> anyhow::Result<()> {
    let config = Config::load(config_path).map_err(|e| anyhow::anyhow!("{e}"))?;
    for w in config.warnings() {
        tracing::warn!("configuration: {w}");
    }
    if !(stop_timeout_s.is_finite() && stop_timeout_s > 0.0 && stop_timeout_s <= 600.0) {
        anyhow::bail!("--stop-timeout-s takes a number of seconds above 0 and up to 600");
    }
    let names = [ACQUISITION, ESTIMATOR, PUBLISHER];
    let exes = binaries::find_all(&names)?;
    let programs: Vec<Program> = names
        .iter()
        .zip(exes)
        .zip(extra)
        .map(|((name, exe), extra)| {
            let mut args: Vec<String> = vec!["--config".into(), config_path.display().to_string()];
            if let Some(p) = prefix {
                args.push("--prefix".into());
                args.push(p.into());
            }
            args.extend(extra);
            Program::new(*name, exe, args)
        })
        .collect();
    let stop = stop_flag()?;
    tracing::info!(
        "supervising {} with {}",
        names.join(", "),
        config_path.display()
    );
    let summary = supervisor::supervise(programs, &stop, Duration::from_secs_f64(stop_timeout_s));
    for (name, restarts) in summary.restarts {
        if restarts > 0 {
            tracing::info!("{name} was started again {restarts} time(s)");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_takes_the_shared_options() {
        for mut argv in ins_ipc::cli::example_command_lines("ins", &[]) {
            argv.insert(1, "run".to_owned());
            let args = Args::try_parse_from(&argv);
            let Ok(Args {
                command: Command::Run { installation, .. },
            }) = args
            else {
                panic!("{argv:?} refused: {args:?}");
            };
            assert_eq!(installation.config, PathBuf::from("c.toml"));
            assert_eq!(installation.prefix.prefix.as_deref(), Some("p"));
        }
        // A prefix iceoryx2 cannot take is refused by the parser, before anything starts.
        assert!(Args::try_parse_from(["ins", "run", "--config", "c", "--prefix", "a/b"]).is_err());
    }
}
