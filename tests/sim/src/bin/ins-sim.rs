//! `ins-sim`: a DSP board and a GNSS receiver in software.

use std::io::{self, IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use ins_sim::engine::{RunSpec, Simulation};
use ins_sim::faults::DspFaultPlan;
use ins_sim::gnss::{GnssParams, NmeaFaultPlan};
use ins_sim::output::{Emission, Outputs, PatientWriter};
use ins_sim::scenario::Scenario;

/// The paper's installation, used when no `--config` is given.
const DEFAULT_CONFIG: &str =
    include_str!("../../../../deploy/config/paper-adxl05-gyrostar-16hz.toml");

/// Simulates the DSP board (docs/protocol.md frames of ADC codes) and a GNSS receiver (NMEA 0183)
/// on a vehicle or test bench whose true motion it knows, and writes the byte streams, a
/// recording and the truth.
///
/// Files are written as fast as possible (with a progress bar on a terminal); `--pty` and
/// `--port` stream live, paced by `--speed`, with both lines consistent in time. The same
/// `--seed` gives the same bytes.
#[derive(Parser)]
#[command(
    version,
    after_help = "\
Scenarios:
  static       the paper's immobile sensors (default 4000 s, no GNSS)
  turntable    the gyro test bench: 50 deg/s at a radius (no GNSS)
  scale-train  laps of a closed model-railway track (no GNSS)
  urban        a drive through town: stops, turns, hills, GNSS outages, multipath
  urban-hard   urban with a real car's roll, sideslip, lever arm, vibration, sample jitter,
               turn-on sensor errors, a misaligned mounting and random multipath
  hard-rest    the robustness suite's 480 s drive (all of the above), starting at rest
  hard-moving  the same, starting at 12 m/s
  consumer-drive  issue 12's drive: 200 s standstill, 7 km of planar roads, turn-on biases,
               position-only GNSS with 2 m / 4 m white errors (use with
               deploy/config/consumer-mems-imu6-100hz.toml)

Examples:
  ins-sim --scenario urban --duration 600 --seed 7 --out frames.bin --gnss-out gnss.nmea --truth truth.csv
  ins-sim --scenario urban --recording drive.insrec --faults ber=1e-6,drop=0.001,reset@300
  ins-sim --scenario static --pty --speed 10
  ins-sim --scenario consumer-drive --config deploy/config/consumer-mems-imu6-100hz.toml --kfgins-out drive/
  ins-dump --json frames.bin | tail -1"
)]
struct Args {
    /// A built-in scenario (see below).
    #[arg(long, default_value = "urban", conflicts_with = "motion")]
    scenario: String,
    /// A motion-definition file (TOML segments), instead of a built-in scenario.
    #[arg(long)]
    motion: Option<PathBuf>,
    /// The installation's configuration (channel map, sensor models, board, GNSS); default: the
    /// paper's sensor set (deploy/config/paper-adxl05-gyrostar-16hz.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Simulated time in seconds; default: the scenario's.
    #[arg(long)]
    duration: Option<f64>,
    /// Seed of every random generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the DSP board's raw byte stream here.
    #[arg(long, value_name = "FRAMES.bin")]
    out: Option<PathBuf>,
    /// Write the GNSS receiver's raw NMEA here.
    #[arg(long, value_name = "GNSS.nmea")]
    gnss_out: Option<PathBuf>,
    /// Write the truth here (CSV, one row per ADC conversion).
    #[arg(long, value_name = "TRUTH.csv")]
    truth: Option<PathBuf>,
    /// Write both streams with simulated receive times, in the recording format.
    #[arg(long, value_name = "FILE")]
    recording: Option<PathBuf>,
    /// Write the counters a correct reader must report (JSON: "dsp" and "nmea").
    #[arg(long, value_name = "FILE")]
    expected: Option<PathBuf>,
    /// Stream live on two pseudo-terminals this command creates, printing the paths to open.
    #[arg(long)]
    pty: bool,
    /// Stream the DSP board live on this serial device.
    #[arg(long, value_name = "PATH")]
    port: Option<String>,
    /// Stream the GNSS receiver live on this serial device.
    #[arg(long, value_name = "PATH")]
    gnss_port: Option<String>,
    /// Pace of a live stream: a factor of real time, or `max`.
    #[arg(long, default_value = "1")]
    speed: String,
    /// Simulate a GNSS receiver even in an indoor scenario.
    #[arg(long, conflicts_with = "no_gnss")]
    gnss: bool,
    /// No GNSS receiver, even outdoors.
    #[arg(long)]
    no_gnss: bool,
    /// GNSS fix rate, Hz (1 to 10). All five sentences at 5 or 10 Hz need more than the
    /// paper configuration's 9600 baud: add --gnss-baud 115200.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=10))]
    gnss_rate: Option<u8>,
    /// GNSS receiver baud rate, instead of the configuration's (4800 to 115200).
    #[arg(long, value_parser = clap::value_parser!(u32).range(4800..=115_200))]
    gnss_baud: Option<u32>,
    /// Faults on the DSP line, e.g. `garbage=0.01,ber=1e-6,drop=0.001,reset@60` (grammar in
    /// docs/simulator.md).
    #[arg(long, value_name = "SPEC")]
    faults: Option<String>,
    /// Faults on the GNSS line, e.g. `nmea-checksum=0.01,nmea-malformed=0.005`.
    #[arg(long, value_name = "SPEC")]
    nmea_faults: Option<String>,
    /// Turntable rate, °/s (turntable scenario).
    #[arg(long)]
    turntable_rate: Option<f64>,
    /// Turntable radius of the sensor block, m (turntable scenario).
    #[arg(long)]
    turntable_radius: Option<f64>,
    /// Write the drive in KF-GINS's text formats into this directory instead of the byte
    /// streams: imu.txt (t dθx dθy dθz dvx dvy dvz, rad, m/s, FRD), gnss.txt (t lat lon h σN σE
    /// σD), gnss-vel.txt when the receiver reports velocity (13 columns: t lat lon h vN vE vD
    /// σN σE σD σvN σvE σvD) and truth.nav (week t lat lon h vN vE vD roll pitch yaw, degrees).
    #[arg(long, value_name = "DIR")]
    kfgins_out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ins-sim: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<()> {
    tracing_subscriber::fmt()
        .with_writer(io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    let args = Args::parse();
    let speed = parse_speed(&args.speed)?;
    let config = match &args.config {
        Some(path) => ins_config::Config::load(path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?,
        None => ins_config::Config::from_toml_str(DEFAULT_CONFIG)
            .map_err(|e| anyhow::anyhow!("the built-in configuration: {e}"))?,
    };
    let scenario = scenario(&args)?;
    let duration_s = args.duration.unwrap_or(scenario.duration_s);
    if let Some(dir) = &args.kfgins_out {
        let bar = progress_bar(&args, false, duration_s);
        let written =
            ins_sim::kfgins_out::write(dir, &scenario, &config, duration_s, args.seed, |t_s| {
                bar.set_position(t_s as u64);
            })?;
        bar.finish_and_clear();
        tracing::info!(
            imu_rows = written.rows.0,
            gnss_rows = written.rows.1,
            dir = %dir.display(),
            "KF-GINS files written"
        );
        return Ok(());
    }
    let gnss_wanted = if args.no_gnss {
        false
    } else {
        args.gnss || !scenario.indoor
    };
    let gnss = if gnss_wanted {
        let mut params = GnssParams::from_config(config.gnss());
        if let Some(rate) = args.gnss_rate {
            params.rate_hz = u32::from(rate);
        }
        if let Some(baud) = args.gnss_baud {
            params.baud = baud;
        }
        Some(params)
    } else {
        None
    };
    let dsp_faults = match &args.faults {
        Some(spec) => DspFaultPlan::parse(spec).context("--faults")?,
        None => DspFaultPlan::default(),
    };
    let nmea_faults = match &args.nmea_faults {
        Some(spec) => NmeaFaultPlan::parse(spec).context("--nmea-faults")?,
        None => NmeaFaultPlan::default(),
    };
    let channels = config.channels().len();
    let metadata = serde_json_metadata(&args, &scenario.name, duration_s);
    let live = args.pty || args.port.is_some() || args.gnss_port.is_some();

    let mut outputs = Outputs::default();
    if let Some(p) = &args.out {
        outputs.open_dsp_file(p)?;
    }
    if let Some(p) = &args.gnss_out {
        outputs.open_gnss_file(p)?;
    }
    if let Some(p) = &args.recording {
        outputs.open_recording(p, metadata)?;
    }
    if let Some(p) = &args.truth {
        outputs.open_truth(p, channels)?;
    }
    // Keep the pseudo-terminals' slave ends open, so that the line stays up between the
    // reader's opens and closes.
    let mut _slaves = Vec::new();
    if args.pty {
        let (dsp, dsp_slave, dsp_path) = open_pty()?;
        let (gnss_line, gnss_slave, gnss_path) = open_pty()?;
        println!("DSP board:     {dsp_path}");
        println!("GNSS receiver: {gnss_path}");
        io::stdout().flush()?;
        outputs.dsp_port = Some(Box::new(PatientWriter(dsp)));
        outputs.gnss_port = Some(Box::new(PatientWriter(gnss_line)));
        _slaves.push(dsp_slave);
        _slaves.push(gnss_slave);
    }
    if (args.port.is_some() || args.gnss_port.is_some()) && speed.is_none_or(|s| s > 1.0) {
        // A pseudo-terminal has no baud rate, a real line does.
        tracing::warn!(
            speed = %args.speed,
            "faster than real time on a serial device: the line must carry that many times \
             the board's data rate, or bytes back up in the port"
        );
    }
    if let Some(path) = &args.port {
        outputs.dsp_port = Some(open_port(path, config.board().baud)?);
    }
    if let Some(path) = &args.gnss_port {
        let baud = args.gnss_baud.unwrap_or(config.gnss().baud);
        outputs.gnss_port = Some(open_port(path, baud)?);
    }

    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;

    let mut sim = Simulation::new(RunSpec {
        scenario,
        config,
        duration_s,
        seed: args.seed,
        gnss,
        dsp_faults,
        nmea_faults,
    })?;
    let bar = progress_bar(&args, live, duration_s);
    let start = Instant::now();
    let pace = if live { speed } else { None };
    let mut deliver = |e: &Emission, outputs: &mut Outputs| -> io::Result<()> {
        if let Some(speed) = pace {
            let due = Duration::from_secs_f64(e.rx_time_s.max(0.0) / speed);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        outputs.emit(e)
    };
    let mut steps = 0_u64;
    while !stop.load(Ordering::Relaxed) && sim.step(&mut outputs, &mut deliver)? {
        steps += 1;
        if steps % 512 == 0 {
            bar.set_position(sim.progress().t_s as u64);
        }
    }
    outputs.flush()?;
    bar.finish_and_clear();
    drain(&_slaves);
    if let Some(path) = &args.expected {
        let expected = serde_json::json!({
            "dsp": sim.expected_dsp(),
            "nmea": sim.expected_nmea(),
        });
        std::fs::write(path, format!("{expected:#}\n"))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let dsp = sim.expected_dsp();
    tracing::info!(
        simulated_s = sim.progress().t_s,
        frames = dsp.frames,
        lost = dsp.lost_frames,
        "done"
    );
    Ok(())
}

fn scenario(args: &Args) -> Result<Scenario> {
    let mut scenario = match &args.motion {
        Some(path) => {
            Scenario::load(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?
        }
        None => match Scenario::builtin(&args.scenario) {
            Some(s) => s,
            None => bail!(
                "unknown scenario {:?}; the built-in ones are: {}",
                args.scenario,
                Scenario::names().join(", ")
            ),
        },
    };
    if args.turntable_rate.is_some() || args.turntable_radius.is_some() {
        if scenario.name != "turntable" {
            bail!("--turntable-rate and --turntable-radius apply to the turntable scenario");
        }
        let rate = args.turntable_rate.unwrap_or(50.0);
        let radius = args.turntable_radius.unwrap_or(0.2);
        scenario = Scenario::turntable(rate, radius).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    Ok(scenario)
}

fn parse_speed(text: &str) -> Result<Option<f64>> {
    if text == "max" {
        return Ok(None);
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Some(v)),
        _ => bail!("--speed takes a positive factor of real time or `max`, not {text:?}"),
    }
}

fn serde_json_metadata(args: &Args, scenario: &str, duration_s: f64) -> String {
    serde_json::json!({
        "source": "ins-sim",
        "version": env!("CARGO_PKG_VERSION"),
        "scenario": scenario,
        "motion": args.motion,
        "config": args.config,
        "duration_s": duration_s,
        "seed": args.seed,
        "faults": args.faults,
        "nmea_faults": args.nmea_faults,
    })
    .to_string()
}

fn progress_bar(args: &Args, live: bool, duration_s: f64) -> ProgressBar {
    if args.quiet || live || !io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(duration_s.ceil() as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "{bar:40} {pos}/{len} s simulated  {elapsed} elapsed, {eta} left",
    ) {
        bar.set_style(style);
    }
    bar
}

/// Waits until the readers of the pseudo-terminals have taken everything (their input queues
/// stay empty for 200 ms, or 5 s have passed): closing the master hangs the line up, and a
/// reader loses what it had not read yet.
fn drain(slaves: &[serialport::TTYPort]) {
    use serialport::SerialPort;
    if slaves.is_empty() {
        return;
    }
    let give_up = Instant::now() + Duration::from_secs(5);
    let mut quiet_since = Instant::now();
    while Instant::now() < give_up {
        let queued: u32 = slaves.iter().map(|s| s.bytes_to_read().unwrap_or(0)).sum();
        if queued > 0 {
            quiet_since = Instant::now();
        } else if quiet_since.elapsed() >= Duration::from_millis(200) {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn open_pty() -> Result<(serialport::TTYPort, serialport::TTYPort, String)> {
    use serialport::SerialPort;
    let (master, slave) = serialport::TTYPort::pair().context("cannot create a pseudo-terminal")?;
    let name = slave.name().context("the pseudo-terminal has no name")?;
    Ok((master, slave, name))
}

fn open_port(path: &str, baud: u32) -> Result<Box<dyn Write + Send>> {
    let port = serialport::new(path, baud)
        .timeout(Duration::from_secs(1))
        .open()
        .with_context(|| format!("cannot open the serial port {path} at {baud} baud"))?;
    Ok(Box::new(PatientWriter(port)))
}
