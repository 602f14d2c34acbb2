//! `ins-eval`: runs the estimator over recorded or simulated data and measures it.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use ins_config::{Config, FilterMode};
use ins_eval::drive::{DriveSpec, simulate};
use ins_eval::kfgins::{self, KfginsConfig};
use ins_eval::metrics::{self, Summary};
use ins_eval::output::AtomicFile;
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
    /// GNSS rows `t lat lon h σN σE σD` or `t lat lon h vN vE vD σN σE σD σvN σvE σvD`
    /// (docs/kfgins.md); rows with impossible values are refused and counted, a row not in
    /// the format ends the run with its line number; writes `.nav` rows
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
        /// fixed, offset, offset+sensitivity (the paper's cascade: primary filters per axis
        /// in physical units) or joint (the navigation filter estimates the sensor errors;
        /// the default here: on six-axis data it measures best, docs/decisions.md).
        #[arg(long, default_value = kfgins::DEFAULT_MODE.name(), value_parser = parse_mode)]
        mode: FilterMode,
    },
    /// A recording (`ins-acquisition --record`, `ins-sim --recording`) through the
    /// acquisition's and the estimator's pipelines, as on the vehicle but without processes;
    /// with the simulator's truth file, the error of the solution.
    Recording {
        /// The recording.
        #[arg(long)]
        recording: PathBuf,
        /// Installation configuration (default: the six-axis MEMS example).
        #[arg(long)]
        config: Option<PathBuf>,
        /// The simulator's truth (`ins-sim --truth`), to compare with.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Write the solution as `.nav` rows (board time in s) to this file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The reference paper's primary-filter experiments (§4: fig. 4.1-4.2, 4.5, 4.6) on the
    /// simulated ADXL05 + Gyrostar set: one SVG figure each and a table of figures.
    #[command(
        long_about = "The reference paper's primary-filter experiments (section 4, \
fig. 4.1-4.2, 4.5 and 4.6) on the simulated ADXL05 + Gyrostar sensor set \
(deploy/config/paper-adxl05-gyrostar-16hz.toml), each drawn as an SVG in --out-dir:\n\n\
paper-fig-4-1-4-2.svg: the sensors at rest through their nominal calibration, the offsets \
drifting;\n\
paper-fig-4-5-constant-rate.svg: a gyro at a constant 50 deg/s with Gauss-Markov offset and \
gain, raw against corrected by the primary filter (b and dk not separable);\n\
paper-fig-4-5-alternating-rate.svg: the same gyro alternating +-50 deg/s (dk observable);\n\
paper-fig-4-6.svg: the accelerometer at 1 g with its random-ramp offset model.\n\n\
Prints per experiment: RMS error of the raw and the corrected signal, the raw error's drift \
(max - min), the final offset and sensitivity errors, the fraction of windows with the truth \
inside +-2 sigma for b, dk and the offset rate, the final b-dk correlation, sigma_dk over its \
prior and whether the filter calls dk observable. docs/paper-experiments.md explains them."
    )]
    Paper {
        /// Directory the SVG figures are written to (created if missing).
        #[arg(long)]
        out_dir: PathBuf,
        /// Seed of the simulated sensors.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Length of each experiment, s (the paper's figures span about 4000 s).
        #[arg(long, default_value_t = 4000.0)]
        duration: f64,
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
        /// Write the error at every epoch of the first seed's drive to this CSV file (of the
        /// first mode).
        #[arg(long)]
        errors_csv: Option<PathBuf>,
        /// Modes to run on the same drives, comma-separated: fixed, offset,
        /// offset+sensitivity (the paper), joint (the navigation filter estimates the sensor
        /// errors itself). Default: all four, side by side.
        #[arg(long, value_delimiter = ',', value_parser = parse_mode)]
        mode: Vec<FilterMode>,
        /// Make every GNSS outage of the scenario this long, s (they keep their starts): the
        /// accuracy benchmark's 60 s outages on the urban drive.
        #[arg(long)]
        outage_s: Option<f64>,
        /// Write plots of the first seed's drive here (SVG): trajectory, position error with
        /// the outages shaded, each channel's offset and sensitivity estimate ±2σ against
        /// the truth per mode.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// The robustness suite: simulated drives over a grid of profiles, a markdown table of
    /// the median and worst figures per profile.
    #[command(
        long_about = "The robustness suite: simulated drives (ins-eval sim) over a grid \
of profiles, varied one at a time around the hard 480 s drive (roll, sideslip, lever arm, \
vibration, sample jitter, turn-on errors up to 1 deg/s and 50 mg, a 2-3-4 degree mounting \
misalignment, two 45 s outages, random multipath) with the six-axis MEMS IMU: sensor grade \
(the paper's set, the six-axis MEMS, the consumer MEMS of issue 12), turn-on biases of 0.1 and \
3 times the estimator's default sigmas, GNSS errors (white, correlated, multipath; with and \
without velocity), start at rest or driving, with the installation's configuration or the \
estimator's defaults (what `ins-eval kfgins` does without --config), the configuration in the \
joint mode, a wheel-pulse odometer on the rear axle (rows `odo`: the tyre 0.5 to 3 % off); and \
issue 12's drive.\n\n\
Per profile, median / worst over the seeds: horizontal RMS while GNSS-aided (a fix fused \
within 2 s), largest horizontal error in an outage, heading RMS, mean position NEES (3 is \
consistent), time to align, filter resets, frozen epochs (a solution identical to the previous \
one while the vehicle moves and the status claims a valid position). The worst is the figure \
to improve."
    )]
    Suite {
        /// Seeds per profile.
        #[arg(long, default_value_t = 10)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Drive length, s (default: each scenario's; 480 s, issue 12's drive about 700 s).
        #[arg(long)]
        duration: Option<f64>,
        /// Worker threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Only the profiles whose name contains this.
        #[arg(long)]
        only: Option<String>,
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
            mode,
        } => run_kfgins(&imu, &gnss, &out, csv.as_deref(), config.as_deref(), mode),
        Command::Recording {
            recording,
            config,
            truth,
            out,
        } => run_recording(
            &recording,
            config.as_deref(),
            truth.as_deref(),
            out.as_deref(),
        ),
        Command::Paper {
            out_dir,
            seed,
            duration,
        } => run_paper(&out_dir, seed, duration),
        Command::Sim {
            scenario,
            config,
            duration,
            seed,
            seeds,
            errors_csv,
            mode,
            outage_s,
            plots,
        } => run_sim(
            &scenario,
            (outage_s, plots.as_deref()),
            config.as_deref(),
            duration,
            (seed, seeds),
            &mode,
            errors_csv.as_deref(),
        ),
        Command::Suite {
            seeds,
            seed,
            duration,
            threads,
            only,
        } => run_suite(
            seed..seed.saturating_add(seeds),
            duration,
            threads,
            only.as_deref(),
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
    mode: FilterMode,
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
            .map(|f| BufReader::with_capacity(1 << 16, f))
            .with_context(|| format!("opening {}", path.display()))
    };
    let create = |path: &std::path::Path| {
        AtomicFile::create(path).with_context(|| format!("creating {}", path.display()))
    };
    let (imu_in, gnss_in) = (open(imu)?, open(gnss)?);
    // Written beside the destination and renamed there only once the run succeeded.
    let mut nav_out = create(out)?;
    let mut csv_out = csv.map(create).transpose()?;
    let bar = indicatif::ProgressBar::new_spinner();
    let report = kfgins::run(
        imu_in,
        gnss_in,
        &config,
        mode,
        &mut nav_out,
        csv_out.as_mut().map(|w| w as &mut dyn Write),
        |t_s| bar.set_message(format!("t = {t_s:.1} s")),
    );
    bar.finish_and_clear();
    let report = report.with_context(|| {
        format!(
            "kfgins over {} and {}: no solution written",
            imu.display(),
            gnss.display()
        )
    })?;
    for (file, refused) in [(imu, &report.imu_refused), (gnss, &report.gnss_refused)] {
        for e in &refused.first {
            eprintln!("ins-eval: warning: {} {e}: row refused", file.display());
        }
        let unlisted = refused.count - refused.first.len() as u64;
        if unlisted > 0 {
            eprintln!(
                "ins-eval: warning: {} more rows of {} refused",
                unlisted,
                file.display()
            );
        }
    }
    let gaps = &report.imu_gaps;
    if gaps.gaps > 0 {
        let total = report.imu_rows + report.imu_refused.count + gaps.missing_rows;
        eprintln!(
            "ins-eval: WARNING: {} has {} gaps in time: about {} rows missing ({:.1} % of the \
             drive), the longest gap {:.3} s against a nominal interval of {:.4} s; the \
             solution across the gaps integrates the next row's increments",
            imu.display(),
            gaps.gaps,
            gaps.missing_rows,
            100.0 * gaps.missing_rows as f64 / total.max(1) as f64,
            gaps.longest_s,
            gaps.median_interval_s.unwrap_or(f64::NAN),
        );
    }
    eprintln!(
        "ins-eval: {} IMU rows (refused {}), {} GNSS rows (refused {}), {} solution rows{}; \
         GNSS positions fused {} (rejected {}), velocities fused {} (rejected {}); IMU gaps {}; \
         mounting found (vehicle from body, roll/pitch/yaw) {:.2}/{:.2}/{:.2}°",
        report.imu_rows,
        report.imu_refused.count,
        report.gnss_rows,
        report.gnss_refused.count,
        report.nav_rows,
        report
            .first_nav_s
            .map_or(String::new(), |t| format!(" from t = {t} s")),
        report.counters.gnss_position_accepted,
        report.counters.gnss_position_rejected,
        report.counters.gnss_velocity_accepted,
        report.counters.gnss_velocity_rejected,
        gaps.gaps,
        report.mounting_deg[0],
        report.mounting_deg[1],
        report.mounting_deg[2],
    );
    anyhow::ensure!(
        report.nav_rows > 0,
        "no solution: the estimator never aligned (it needs GNSS positions, and a standstill or \
         a drive above 3 m/s)"
    );
    nav_out
        .commit()
        .with_context(|| format!("writing {}", out.display()))?;
    if let (Some(w), Some(path)) = (csv_out, csv) {
        w.commit()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn load_config(config: Option<&std::path::Path>) -> anyhow::Result<Config> {
    match config {
        Some(path) => Config::load(path).map_err(|e| anyhow::anyhow!("{e}")),
        None => Config::from_toml_str(DEFAULT_SIM_CONFIG).map_err(|e| anyhow::anyhow!("{e}")),
    }
}

fn run_recording(
    recording: &std::path::Path,
    config: Option<&std::path::Path>,
    truth: Option<&std::path::Path>,
    out: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let config = load_config(config)?;
    let truth = truth
        .map(|path| {
            let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
            ins_eval::recording::Truth::read(BufReader::new(file))
                .with_context(|| format!("in {}", path.display()))
        })
        .transpose()?;
    let mut nav_out = out
        .map(|path| {
            File::create(path)
                .map(BufWriter::new)
                .with_context(|| format!("creating {}", path.display()))
        })
        .transpose()?;
    let input = File::open(recording)
        .map(BufReader::new)
        .with_context(|| format!("opening {}", recording.display()))?;
    let mut comparison = ins_eval::recording::Comparison::default();
    let mut write_error = None;
    let report = ins_eval::recording::replay(input, &config, |solution| {
        if let Some(truth) = &truth {
            comparison.add(solution, truth);
        }
        if let Some(w) = nav_out.as_mut() {
            let row = kfgins::NavRow {
                week: 0,
                t_s: solution.board_time_us as f64 * 1e-6,
                lat_deg: solution.lat_rad.to_degrees(),
                lon_deg: solution.lon_rad.to_degrees(),
                h_m: solution.height_m,
                vel_ned_mps: solution.vel_ned_mps,
                roll_deg: solution.roll_rad.to_degrees(),
                pitch_deg: solution.pitch_rad.to_degrees(),
                yaw_deg: solution.yaw_rad.to_degrees(),
            };
            if let Err(e) = kfgins::write_nav_row(w, &row) {
                write_error.get_or_insert(e);
            }
        }
    })
    .with_context(|| format!("in {}", recording.display()))?;
    if let Some(e) = write_error {
        return Err(anyhow::Error::new(e).context("writing the solution"));
    }
    if let Some(mut w) = nav_out {
        w.flush()?;
    }
    println!(
        "chunks DSP {} GNSS {}; raw samples {}, fixes {}, refused {}; solutions {}",
        report.chunks[0],
        report.chunks[1],
        report.raw_samples,
        report.fixes,
        report.refused,
        report.solutions
    );
    if truth.is_some() {
        println!(
            "against the truth, {} epochs with a heading: horizontal RMS {:.2} m, max {:.2} m; \
             heading RMS {:.3}°",
            comparison.epochs,
            comparison.horizontal_rms_m(),
            comparison.horizontal_max_m,
            comparison.heading_rms_rad().to_degrees()
        );
    }
    anyhow::ensure!(
        report.solutions > 0,
        "no solution: the estimator never aligned"
    );
    Ok(())
}

fn parse_mode(text: &str) -> Result<FilterMode, String> {
    FilterMode::from_name(text)
        .ok_or_else(|| format!("unknown mode {text:?}: fixed, offset, offset+sensitivity or joint"))
}

fn run_sim(
    scenario: &str,
    (outage_s, plots): (Option<f64>, Option<&std::path::Path>),
    config: Option<&std::path::Path>,
    duration: Option<f64>,
    (seed, seeds): (u64, u64),
    modes: &[FilterMode],
    errors_csv: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let mut scenario = match Scenario::builtin(scenario) {
        Some(s) => s,
        None => Scenario::load(std::path::Path::new(scenario))
            .map_err(|e| anyhow::anyhow!("scenario {scenario}: {e}"))?,
    };
    if let Some(length_s) = outage_s {
        anyhow::ensure!(
            length_s.is_finite() && length_s > 0.0,
            "--outage-s must be a positive number of seconds"
        );
        for window in &mut scenario.outages {
            window.duration_s = length_s;
        }
    }
    let config = load_config(config)?;
    let modes = if modes.is_empty() {
        FilterMode::ALL.to_vec()
    } else {
        modes.to_vec()
    };
    let duration_s = duration.unwrap_or(scenario.duration_s);
    println!(
        "scenario {} ({} s), {} seeds from {}, modes {}",
        scenario.name,
        duration_s,
        seeds,
        seed,
        modes
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!("{:<19} {}", "mode", Summary::table_header());
    let bar = indicatif::ProgressBar::new(seeds * modes.len() as u64);
    let mut runs: Vec<Vec<ins_eval::modes::ModeRun>> = vec![Vec::new(); modes.len()];
    for s in seed..seed.saturating_add(seeds) {
        let spec = DriveSpec {
            scenario: scenario.clone(),
            config: config.clone(),
            duration_s,
            seed: s,
        };
        let drive = simulate(&spec)?;
        // No GNSS indoors: the lab knows where its track is and which way it points.
        let indoor = scenario.indoor.then_some(&scenario);
        let first = runs.first().map_or(0, Vec::len);
        for (i, &mode) in modes.iter().enumerate() {
            let run = ins_eval::modes::run_mode(&config, mode, &drive, indoor)?;
            if let (Some(path), true, 0) = (errors_csv, s == seed, i) {
                let mut out = BufWriter::new(
                    File::create(path).with_context(|| format!("creating {}", path.display()))?,
                );
                metrics::write_errors_csv(&mut out, &run.errors)?;
                out.flush()?;
            }
            bar.suspend(|| println!("{:<19} {}", mode.name(), run.summary.table_row(s)));
            bar.inc(1);
            if let Some(slot) = runs.get_mut(i) {
                slot.push(run);
            }
        }
        if let (Some(dir), true) = (plots, s == seed) {
            let these: Vec<&ins_eval::modes::ModeRun> =
                runs.iter().filter_map(|r| r.get(first)).collect();
            for path in ins_eval::modes::write_plots(dir, &these, &drive.outages)? {
                bar.suspend(|| println!("wrote {}", path.display()));
            }
        }
    }
    bar.finish_and_clear();
    println!();
    print!("{}", ins_eval::modes::side_by_side(&modes, &runs));
    Ok(())
}

fn run_suite(
    seeds: std::ops::Range<u64>,
    duration_s: Option<f64>,
    threads: usize,
    only: Option<&str>,
) -> anyhow::Result<()> {
    use ins_eval::suite;
    let profiles: Vec<suite::Profile> = suite::default_grid()
        .into_iter()
        .filter(|p| only.is_none_or(|o| p.name().contains(o)))
        .collect();
    anyhow::ensure!(!profiles.is_empty(), "no profile's name contains {only:?}");
    let drives = profiles.len() as u64 * (seeds.end - seeds.start);
    let bar = indicatif::ProgressBar::new(drives).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} drives, {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let outcomes = suite::run(&profiles, seeds.clone(), duration_s, threads, || bar.inc(1))?;
    bar.finish_and_clear();
    println!(
        "{} profiles x seeds {} to {} ({} drives, {:.0} s on {threads} threads)\n",
        profiles.len(),
        seeds.start,
        seeds.end - 1,
        drives,
        started.elapsed().as_secs_f64()
    );
    print!("{}", suite::table(&profiles, &outcomes));
    let failures = suite::failures(&profiles, &outcomes);
    if failures.is_empty() {
        println!(
            "\nIssue 12's criteria hold on every profile (aligned, not frozen, recovered within {} s, defaults within {}x).",
            suite::RECOVERY_LIMIT_S,
            suite::DEFAULTS_RATIO_LIMIT
        );
    } else {
        println!("\nCriteria that fail:");
        for f in &failures {
            println!("- {f}");
        }
    }
    Ok(())
}

fn run_paper(out_dir: &std::path::Path, seed: u64, duration_s: f64) -> anyhow::Result<()> {
    let options = ins_eval::paper::PaperOptions {
        seed,
        duration_s,
        ..ins_eval::paper::PaperOptions::default()
    };
    let outcomes = ins_eval::paper::run_all(&options, Some(out_dir))?;
    print!("{}", ins_eval::paper::table(&outcomes));
    println!("figures written to {}", out_dir.display());
    Ok(())
}
