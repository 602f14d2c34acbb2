//! `ins-estimator`: raw samples and GNSS fixes from acquisition in, the navigation solution
//! and the estimator's health out, over iceoryx2. See `docs/estimator.md`, "The process".

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use clap::Parser;
use ins_estimator::process::{Options, RealtimeOptions, run};

#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Installation configuration (TOML): channels, filter tuning, iceoryx2 services.
    #[arg(long)]
    config: PathBuf,
    /// iceoryx2 `global.prefix`, overriding the configuration's.
    #[arg(long)]
    iceoryx2_prefix: Option<String>,
    /// Lock all memory (mlockall), as `realtime.lock_memory` does; a refusal is logged and
    /// ignored.
    #[arg(long)]
    mlockall: bool,
    /// Run under SCHED_FIFO at this priority (1 to 99), over `realtime.sched_fifo_priority`;
    /// a refusal is logged and ignored.
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    sched_fifo: Option<i32>,
    /// Pin the process to this CPU, over `realtime.cpu`; a refusal is logged and ignored.
    #[arg(long)]
    cpu: Option<usize>,
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    let args = Args::parse();
    match start(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ins-estimator: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn start(args: &Args) -> anyhow::Result<()> {
    // SIGINT and SIGTERM set a flag the loop looks at on its tick (iceoryx2's own signal
    // handling is off, as in every process of the daemon).
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the signal handler")?;
    let options = Options {
        config: args.config.clone(),
        iceoryx2_prefix: args.iceoryx2_prefix.clone(),
        realtime: RealtimeOptions {
            mlockall: args.mlockall,
            sched_fifo: args.sched_fifo,
            cpu: args.cpu,
        },
    };
    run(&options, &stop)?;
    Ok(())
}
