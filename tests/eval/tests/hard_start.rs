//! The estimator on data it was not tuned for (issue 12), through `ins-eval kfgins`'s own path
//! with no configuration: a consumer MEMS IMU at 100 Hz whose turn-on biases reach 0.75 °/s and
//! 30 mg (the defaults must cover them), a 200 s standstill at the start, then hard urban
//! driving (turns up to 40 °/s, 20 m/s), GNSS positions only with white errors of 2 m north and
//! east and 4 m down at 1 Hz, and 60 s outages. Every epoch written must either advance with
//! its inputs or say it is not valid; the filter must align, fuse the fixes, and come back
//! after each outage within a few fixes.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::fmt::Write as _;

use ins_config::{Config, FilterMode};
use ins_estimator::navigator::status;
use ins_eval::drive::{Drive, DriveSpec, simulate};
use ins_eval::kfgins::{self, KfginsConfig};
use ins_eval::metrics::{position_difference_ned_m, truth_nav};
use ins_sim::scenario::Scenario;

const CONSUMER: &str = include_str!("data/consumer-mems-100hz.toml");
const T0_S: f64 = 345_600.0;
const PERIOD_S: f64 = 0.01;
const DURATION_S: f64 = 750.0;
/// GNSS outages `(from, to)`, s: no fix inside.
const OUTAGES: [(f64, f64); 2] = [(380.0, 440.0), (560.0, 620.0)];

/// 200 s standing, then blocks of hard town driving.
fn scenario() -> Scenario {
    let mut text = String::from(
        "name = \"hard-start\"\nindoor = false\n[start]\nlat_deg = 30.52\nlon_deg = 114.35\n\
         height_m = 25.0\nheading_deg = 37.0\nspeed_mps = 0.0\n[[segment]]\nduration_s = 200.0\n",
    );
    let block = [
        (10.0, 2.0, 0.0, 0.0),   // 0 -> 20 m/s
        (20.0, 0.0, 0.0, 0.0),   // cruise
        (4.0, -3.0, 0.0, 0.0),   // 20 -> 8 m/s
        (1.0, 0.0, 0.0, 40.0),   // right turn: 0 -> 40 °/s
        (1.25, 0.0, 40.0, 0.0),  // 50°
        (1.0, 0.0, 40.0, -40.0), // 40 -> 0 °/s: 90° in all
        (3.5, 2.0, 0.0, 0.0),    // 8 -> 15 m/s
        (15.0, 0.0, 0.0, 0.0),
        (1.0, 0.0, 0.0, -20.0), // left turn at 15 m/s
        (3.5, 0.0, -20.0, 0.0),
        (1.0, 0.0, -20.0, 20.0),
        (10.0, 0.0, 0.0, 0.0),
        (5.0, -3.0, 0.0, 0.0), // stop at a light
        (10.0, 0.0, 0.0, 0.0),
    ];
    for _ in 0..7 {
        for (duration, accel, rate, yaw_accel) in block {
            writeln!(
                text,
                "[[segment]]\nduration_s = {duration}\naccel_mps2 = {accel}\n\
                 yaw_rate_dps = {rate}\nyaw_accel_dps2 = {yaw_accel}"
            )
            .unwrap();
        }
    }
    Scenario::from_toml_str(&text).unwrap()
}

fn drive(seed: u64) -> Drive {
    let spec = DriveSpec {
        scenario: scenario(),
        config: Config::from_toml_str(CONSUMER).unwrap(),
        duration_s: DURATION_S,
        seed,
    };
    simulate(&spec).unwrap()
}

/// SplitMix64 and Box–Muller: the GNSS errors of the test, apart from the simulator's.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Position-only fixes at 1 Hz from the truth, white errors 2 m N/E, 4 m D, none in outages.
fn gnss_text(drive: &Drive, seed: u64) -> String {
    let mut noise = Noise(seed ^ 0x474E_5353);
    let mut text = String::new();
    let per_second = (1.0 / PERIOD_S).round() as usize;
    for k in (per_second..drive.truth.len()).step_by(per_second) {
        let t = drive.imu[k].time_s;
        if OUTAGES.iter().any(|&(a, b)| t > a && t < b) {
            continue;
        }
        let truth = &drive.truth[k];
        let rm = 6_335_439.0 + truth.height_m;
        let rn = 6_378_137.0 + truth.height_m;
        let (dn, de, dd) = (
            2.0 * noise.normal(),
            2.0 * noise.normal(),
            4.0 * noise.normal(),
        );
        writeln!(
            text,
            "{:.3} {:.10} {:.10} {:.4} 2.000 2.000 4.000",
            T0_S + t,
            (truth.lat_rad + dn / rm).to_degrees(),
            (truth.lon_rad + de / (rn * truth.lat_rad.cos())).to_degrees(),
            truth.height_m - dd,
        )
        .unwrap();
    }
    text
}

/// What a run did, seen as a user of its output would.
#[derive(Debug)]
struct Figures {
    aligned_s: Option<f64>,
    accepted: u64,
    rejected: u64,
    /// Epochs written that repeat the previous epoch's pose while the vehicle moves and claim
    /// a valid position.
    frozen: u64,
    /// Epochs claiming a GNSS-aided position that is more than 30 m off.
    false_aided: u64,
    /// Horizontal RMS over the epochs claiming GNSS aiding, m.
    aided_rms_m: f64,
    /// Largest horizontal error within 10 s after each outage's end (3 fixes + a margin), m.
    after_outage_m: f64,
    /// Largest horizontal error at the end of an outage (the last epoch before the first fix
    /// after it), m.
    outage_end_m: f64,
}

/// The simulated unit's own figures, as a user who knows them would write them.
const KNOWN_FIGURES: &str = "\
[imu]
arw_deg_per_sqrt_h = 0.3
vrw_mps_per_sqrt_h = 0.1
gyro_bias_std_deg_per_h = 15.0
accel_bias_std_mgal = 98.0
gyro_scale_std_ppm = 500.0
accel_scale_std_ppm = 500.0
correlation_time_h = 0.0556
[initial_std]
gyro_bias_deg_per_h = 1800.0
accel_bias_mgal = 19600.0
gyro_scale_ppm = 2000.0
accel_scale_ppm = 2000.0
";

fn run(seed: u64, mode: FilterMode) -> Figures {
    run_with(seed, mode, &KfginsConfig::default())
}

fn run_with(seed: u64, mode: FilterMode, config: &KfginsConfig) -> Figures {
    let drive = drive(seed);
    let imu = kfgins::export::imu_text(&drive, T0_S);
    let gnss = gnss_text(&drive, seed);
    let mut nav = Vec::new();
    let mut csv = Vec::new();
    let report = kfgins::run(
        imu.as_bytes(),
        gnss.as_bytes(),
        config,
        mode,
        &mut nav,
        Some(&mut csv),
        |_| {},
    )
    .unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let mut figures = Figures {
        aligned_s: report.first_nav_s.map(|t| t - T0_S),
        accepted: report.counters.gnss_position_accepted,
        rejected: report.counters.gnss_position_rejected,
        frozen: 0,
        false_aided: 0,
        aided_rms_m: 0.0,
        after_outage_m: 0.0,
        outage_end_m: 0.0,
    };
    let mut previous_pose: Option<String> = None;
    let (mut sum2, mut n) = (0.0, 0usize);
    for line in csv.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        let t_s: f64 = fields[0].parse::<f64>().unwrap() - T0_S;
        let status: u32 = fields.last().unwrap().parse().unwrap();
        let k = (t_s / PERIOD_S).round() as usize;
        let truth = &drive.truth[k];
        let mut estimate = truth_nav(truth);
        estimate.lat_rad = fields[1].parse::<f64>().unwrap().to_radians();
        estimate.lon_rad = fields[2].parse::<f64>().unwrap().to_radians();
        let error_m = position_difference_ned_m(&estimate, &truth_nav(truth))
            .xy()
            .norm();
        let pose = fields[1..10].join(",");
        let moving = nalgebra::Vector3::from(truth.vel_ned_mps).norm() > 1.0;
        if status & status::POSITION_VALID != 0
            && moving
            && previous_pose.as_deref() == Some(pose.as_str())
        {
            figures.frozen += 1;
        }
        previous_pose = Some(pose);
        if status & status::GNSS_AIDED != 0 {
            sum2 += error_m * error_m;
            n += 1;
            if error_m > 30.0 {
                figures.false_aided += 1;
            }
        }
        for (_, end) in OUTAGES {
            if t_s < end && t_s > end - 1.5 * PERIOD_S {
                figures.outage_end_m = figures.outage_end_m.max(error_m);
            }
            if t_s > end + 5.0 && t_s < end + 10.0 {
                figures.after_outage_m = figures.after_outage_m.max(error_m);
            }
        }
    }
    figures.aided_rms_m = (sum2 / n.max(1) as f64).sqrt();
    println!("seed {seed} {mode:?}: {figures:?}");
    figures
}

fn check(figures: &Figures) {
    let aligned = figures.aligned_s.expect("never aligned");
    assert!(aligned < 260.0, "aligned only at {aligned} s");
    assert_eq!(figures.frozen, 0, "frozen epochs claiming a valid position");
    assert_eq!(figures.false_aided, 0, "GNSS-aided epochs far off");
    let fused = figures.accepted as f64 / (figures.accepted + figures.rejected) as f64;
    assert!(
        fused > 0.9,
        "fused only {:.0} % of the fixes",
        fused * 100.0
    );
    assert!(
        figures.aided_rms_m < 4.0,
        "aided RMS {} m",
        figures.aided_rms_m
    );
    assert!(
        figures.after_outage_m < 10.0,
        "still {} m off 5 s after an outage",
        figures.after_outage_m
    );
}

#[test]
fn no_configuration_the_papers_cascade() {
    check(&run(1, FilterMode::OffsetAndSensitivity));
}

#[test]
fn no_configuration_joint_mode() {
    check(&run(2, FilterMode::Joint));
}

#[test]
fn no_configuration_is_within_half_again_of_the_configured_run() {
    // `ins-eval kfgins`'s default mode on six-axis files.
    let mode = FilterMode::Joint;
    let known = KfginsConfig::from_toml_str(KNOWN_FIGURES).unwrap();
    let configured = run_with(3, mode, &known);
    let unconfigured = run(3, mode);
    check(&configured);
    check(&unconfigured);
    assert!(
        unconfigured.aided_rms_m <= 1.5 * configured.aided_rms_m,
        "without configuration {} m, configured {} m",
        unconfigured.aided_rms_m,
        configured.aided_rms_m
    );
}
