//! `ins-acquisition`: the process that owns the DSP board's and the GNSS receiver's ports and
//! publishes raw samples, GNSS fixes and its health on iceoryx2.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use clap::Parser;
use ins_acquisition::process::{Options, Speed, run};

/// Reads the DSP board (SAMPLE and BOARD_INFO frames) and the GNSS receiver (NMEA, or gpsd's
/// JSON), maps board time to host time, and publishes raw samples, GNSS fixes and its health
/// on iceoryx2, each sample as soon as its frame is read, with an event for the readers'
/// wake-up.
///
/// Ports that are missing or go away are retried with backoff (100 ms doubling to 5 s) and
/// reported in the health message; bad input is counted and summarised once a second. Logs go
/// to standard error (RUST_LOG sets the level, default info). Ctrl-C or SIGTERM stops it
/// cleanly: the recording is flushed and the shared memory released.
#[derive(Debug, Parser)]
#[command(name = "ins-acquisition", version, about, long_about)]
struct Args {
    /// The installation's configuration (TOML): ports, baud rates, ADC, GNSS source,
    /// [iceoryx2] prefix and service names.
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// iceoryx2 global.prefix, over the configuration's: gives a test or a second
    /// installation its own shared-memory namespace.
    #[arg(long, value_name = "P")]
    iceoryx2_prefix: Option<String>,
    /// The DSP board's port, over board.port.
    #[arg(long, value_name = "PATH", conflicts_with = "replay")]
    dsp_port: Option<String>,
    /// The GNSS receiver's port, over gnss.port (implies gnss.source = "serial").
    #[arg(long, value_name = "PATH", conflicts_with = "replay")]
    gnss_port: Option<String>,
    /// Record both raw byte streams, as read, with their host receive times, in the shared
    /// recording format (flushed every second and on exit).
    #[arg(long, value_name = "FILE", conflicts_with = "replay")]
    record: Option<PathBuf>,
    /// Play a recording (from --record or ins-sim --recording) into the services instead of
    /// reading ports; the messages carry the recorded times. Exits at its end.
    #[arg(long, value_name = "FILE")]
    replay: Option<PathBuf>,
    /// Replay speed: a factor of real time (1 = as recorded) or "max" (as fast as possible;
    /// a subscriber slower than that loses the oldest samples, seen as gaps in header.seq).
    #[arg(
        long,
        value_name = "FACTOR|max",
        default_value = "1",
        requires = "replay"
    )]
    speed: Speed,
}

fn main() -> std::process::ExitCode {
    init_logging();
    match main_result() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
}

fn main_result() -> Result<()> {
    let args = Args::parse();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C/SIGTERM handler")?;
    let options = Options {
        config: args.config,
        iceoryx2_prefix: args.iceoryx2_prefix,
        dsp_port: args.dsp_port,
        gnss_port: args.gnss_port,
        record: args.record,
        replay: args.replay,
        speed: args.speed,
    };
    run(&options, &stop)
}
