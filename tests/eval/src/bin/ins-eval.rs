//! `ins-eval`: runs the estimator over recorded or simulated data and measures it.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use ins_config::Config;
use ins_estimator::navigator::Navigator;
use ins_estimator::setup::navigator_config;
use ins_eval::drive::{DriveSpec, simulate};
use ins_eval::kfgins::{self, KfginsConfig};
use ins_eval::metrics::{self, Summary};
use ins_sim::scenario::Scenario;

/// The six-axis MEMS installation the simulated drives use unless `--config` says otherwise.
const DEFAULT_SIM_CONFIG: &str = include_str!("../../../../deploy/config/mems-imu6-200hz.toml");

#[derive(Debug, Parser)]
#[command(
    name = "ins-eval",
    version,
    about = "Runs the inertial navigation estimator over recorded or simulated data and measures it",
    long_about = "Runs the inertial navigation estimator over recorded or simulated data and \
measures it.\n\n`kfgins` reads the text formats of the open-source KF-GINS project (IMU \
increments and GNSS positions) and writes the solution in KF-GINS's .nav format; `sim` \
simulates drives with the project's simulator and compares the solution with the truth."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Estimator over KF-GINS files: IMU rows `t dθx dθy dθz dvx dvy dvz` (rad, m/s, FRD),
    /// GNSS rows `t lat lon h σN σE σD [vN vE vD σvN σvE σvD]`; writes `.nav` rows
    /// `week t lat lon h vN vE vD roll pitch yaw` (degrees) from the first aligned epoch on.
    Kfgins {
        /// IMU file (KF-GINS format, constant rate).
        #[arg(long)]
        imu: PathBuf,
        /// GNSS file (KF-GINS format, 7 or 13 columns).
        #[arg(long)]
        gnss: PathBuf,
        /// Solution file to write (.nav format).
        #[arg(long)]
        out: PathBuf,
        /// Also write every solution with its sigmas and sensor errors as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// IMU error figures, lever arm and mounting (TOML; see docs/estimator.md). Without
        /// it: a typical six-axis MEMS IMU, antenna at the IMU, IMU aligned with the vehicle.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Simulated drives against their truth: one line of figures per seed.
    Sim {
        /// Scenario: a built-in name (urban, scale-train, static, turntable) or a TOML file.
        #[arg(long, default_value = "urban")]
        scenario: String,
        /// Installation configuration (default: the six-axis MEMS example,
        /// deploy/config/mems-imu6-200hz.toml).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Length of each drive, s (default: the scenario's).
        #[arg(long)]
        duration: Option<f64>,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Number of seeds (drives).
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// Write the error at every epoch of the first seed's drive to this CSV file.
        #[arg(long)]
        errors_csv: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Kfgins {
            imu,
            gnss,
            out,
            csv,
            config,
        } => run_kfgins(&imu, &gnss, &out, csv.as_deref(), config.as_deref()),
        Command::Sim {
            scenario,
            config,
            duration,
            seed,
            seeds,
            errors_csv,
        } => run_sim(
            &scenario,
            config.as_deref(),
            duration,
            seed,
            seeds,
            errors_csv.as_deref(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ins-eval: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run_kfgins(
    imu: &std::path::Path,
    gnss: &std::path::Path,
    out: &std::path::Path,
    csv: Option<&std::path::Path>,
    config: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let config = match config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            KfginsConfig::from_toml_str(&text).with_context(|| format!("in {}", path.display()))?
        }
        None => KfginsConfig::default(),
    };
    let open = |path: &std::path::Path| {
        File::open(path)
            .map(BufReader::new)
            .with_context(|| format!("opening {}", path.display()))
    };
    let create = |path: &std::path::Path| {
        File::create(path)
            .map(BufWriter::new)
            .with_context(|| format!("creating {}", path.display()))
    };
    let mut nav_out = create(out)?;
    let mut csv_out = csv.map(create).transpose()?;
    let bar = indicatif::ProgressBar::new_spinner();
    let report = kfgins::run(
        open(imu)?,
        open(gnss)?,
        &config,
        &mut nav_out,
        csv_out.as_mut().map(|w| w as &mut dyn Write),
        |t_s| bar.set_message(format!("t = {t_s:.1} s")),
    )?;
    bar.finish_and_clear();
    nav_out.flush()?;
    if let Some(mut w) = csv_out {
        w.flush()?;
    }
    eprintln!(
        "ins-eval: {} IMU rows, {} GNSS rows, {} solution rows{}; GNSS positions fused {} \
         (rejected {}), velocities fused {} (rejected {}); IMU gaps {}",
        report.imu_rows,
        report.gnss_rows,
        report.nav_rows,
        report
            .first_nav_s
            .map_or(String::new(), |t| format!(" from t = {t} s")),
        report.counters.gnss_position_accepted,
        report.counters.gnss_position_rejected,
        report.counters.gnss_velocity_accepted,
        report.counters.gnss_velocity_rejected,
        report.imu_gaps,
    );
    anyhow::ensure!(
        report.nav_rows > 0,
        "no solution: the estimator never aligned (it needs GNSS positions, and a standstill or \
         a drive above 3 m/s)"
    );
    Ok(())
}

fn run_sim(
    scenario: &str,
    config: Option<&std::path::Path>,
    duration: Option<f64>,
    seed: u64,
    seeds: u64,
    errors_csv: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let scenario = match Scenario::builtin(scenario) {
        Some(s) => s,
        None => Scenario::load(std::path::Path::new(scenario))
            .map_err(|e| anyhow::anyhow!("scenario {scenario}: {e}"))?,
    };
    let config = match config {
        Some(path) => Config::load(path).map_err(|e| anyhow::anyhow!("{e}"))?,
        None => Config::from_toml_str(DEFAULT_SIM_CONFIG).map_err(|e| anyhow::anyhow!("{e}"))?,
    };
    let duration_s = duration.unwrap_or(scenario.duration_s);
    println!(
        "scenario {} ({} s), {} seeds from {}",
        scenario.name, duration_s, seeds, seed
    );
    println!("{}", Summary::table_header());
    let bar = indicatif::ProgressBar::new(seeds);
    for s in seed..seed.saturating_add(seeds) {
        let spec = DriveSpec {
            scenario: scenario.clone(),
            config: config.clone(),
            duration_s,
            seed: s,
        };
        let drive = simulate(&spec)?;
        let mut navigator = Navigator::new(navigator_config(&config))
            .context("the GNSS gate probability must be in (0, 1)")?;
        if scenario.indoor {
            // No GNSS indoors: the lab knows where its track is and which way it points.
            navigator = navigator.with_saved_state(ins_eval::drive::surveyed_start(&scenario));
        }
        let errors = metrics::run(&mut navigator, &drive);
        if let (Some(path), true) = (errors_csv, s == seed) {
            let mut out = BufWriter::new(
                File::create(path).with_context(|| format!("creating {}", path.display()))?,
            );
            metrics::write_errors_csv(&mut out, &errors)?;
            out.flush()?;
        }
        let summary = metrics::summarise(&errors, &drive.outages);
        bar.suspend(|| println!("{}", summary.table_row(s)));
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(())
}
