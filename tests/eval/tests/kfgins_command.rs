//! `ins-eval kfgins` as a process on files in the KF-GINS formats written from a simulated
//! drive: it aligns by itself (heading from successive positions: the GNSS file has no
//! velocity), writes one `.nav` row per IMU epoch from then on, and refuses a corrupt file
//! with its line number.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

use ins_config::Config;
use ins_estimator::navigator::ImuData;
use ins_eval::drive::{Drive, DriveSpec, simulate};
use ins_sim::scenario::Scenario;

const MEMS: &str = include_str!("../../../deploy/config/mems-imu6-200hz.toml");
/// KF-GINS data usually carries GPS seconds of week.
const T0_S: f64 = 456_300.0;

fn drive() -> Drive {
    let spec = DriveSpec {
        scenario: Scenario::builtin("urban").unwrap(),
        config: Config::from_toml_str(MEMS).unwrap(),
        duration_s: 120.0,
        seed: 7,
    };
    simulate(&spec).unwrap()
}

/// IMU rows: trapezoidal increments between samples (the first row has none and only starts
/// the clock).
fn imu_text(drive: &Drive) -> String {
    let mut text = String::new();
    let mut previous: Option<(f64, [f64; 6])> = None;
    for sample in &drive.imu {
        let ImuData::Rates {
            rate_body_radps: w,
            specific_force_body_mps2: f,
        } = sample.data
        else {
            panic!("the simulator gives rates");
        };
        let now = [w.x, w.y, w.z, f.x, f.y, f.z];
        let inc = previous.map_or([0.0; 6], |(t, before)| {
            let dt = sample.time_s - t;
            std::array::from_fn(|i| 0.5 * (before[i] + now[i]) * dt)
        });
        writeln!(
            text,
            "{:.3} {:.12e} {:.12e} {:.12e} {:.12e} {:.12e} {:.12e}",
            T0_S + sample.time_s,
            inc[0],
            inc[1],
            inc[2],
            inc[3],
            inc[4],
            inc[5]
        )
        .unwrap();
        previous = Some((sample.time_s, now));
    }
    text
}

fn gnss_text(drive: &Drive) -> String {
    let mut text = String::new();
    for fix in &drive.gnss {
        let p = fix.position.unwrap();
        let s = p.sigma_ned_m.unwrap();
        writeln!(
            text,
            "{:.3} {:.9} {:.9} {:.3} {:.3} {:.3} {:.3}",
            T0_S + fix.time_s,
            p.lat_rad.to_degrees(),
            p.lon_rad.to_degrees(),
            p.height_m,
            s.x,
            s.y,
            s.z
        )
        .unwrap();
    }
    text
}

/// The simulated installation's figures in KF-GINS's units: a poor MEMS IMU (3 °/√h, offsets
/// of degrees per second, sensitivities a few per cent off), antenna 0.5 m behind and 1.4 m
/// above it.
const CONFIG: &str = "\
lever_arm_body_m = [-0.5, 0.0, -1.4]
[imu]
arw_deg_per_sqrt_h = 3.0
vrw_mps_per_sqrt_h = 0.065
gyro_bias_std_deg_per_h = 14400.0
accel_bias_std_mgal = 49000.0
gyro_scale_std_ppm = 30000.0
accel_scale_std_ppm = 20000.0
correlation_time_h = 1.0
";

fn ins_eval(dir: &Path, imu: &str, gnss: &str) -> std::process::Output {
    std::fs::write(dir.join("imu.txt"), imu).unwrap();
    std::fs::write(dir.join("gnss.txt"), gnss).unwrap();
    std::fs::write(dir.join("imu.toml"), CONFIG).unwrap();
    Command::new(env!("CARGO_BIN_EXE_ins-eval"))
        .arg("kfgins")
        .arg("--config")
        .arg(dir.join("imu.toml"))
        .arg("--imu")
        .arg(dir.join("imu.txt"))
        .arg("--gnss")
        .arg(dir.join("gnss.txt"))
        .arg("--out")
        .arg(dir.join("result.nav"))
        .output()
        .unwrap()
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("ins-eval-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn aligns_by_itself_and_writes_a_row_per_epoch() {
    let drive = drive();
    let dir = temp_dir("kfgins");
    let output = ins_eval(&dir, &imu_text(&drive), &gnss_text(&drive));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let nav = std::fs::read_to_string(dir.join("result.nav")).unwrap();
    let rows: Vec<Vec<f64>> = nav
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.iter().all(|r| r.len() == 11));
    // Heading from successive positions once past 3 m/s (about 12 s in), then every epoch.
    let first_t = rows[0][1] - T0_S;
    assert!(first_t > 10.0 && first_t < 20.0, "first row at {first_t}");
    let epochs_after = drive
        .imu
        .iter()
        .filter(|s| s.time_s >= first_t - 1e-9)
        .count();
    assert_eq!(rows.len(), epochs_after);
    // Times on the input's own scale, unchanged, in order.
    assert!(
        rows.windows(2)
            .all(|w| (w[1][1] - w[0][1] - 0.005).abs() < 1e-6)
    );
    // Against the truth at the end (the drive is GNSS-aided then).
    let last = rows.last().unwrap();
    let truth = drive.truth.last().unwrap();
    let north_m = (last[2].to_radians() - truth.lat_rad) * 6.37e6;
    let east_m = (last[3].to_radians() - truth.lon_rad) * 6.37e6 * truth.lat_rad.cos();
    assert!(north_m.hypot(east_m) < 10.0, "{north_m} {east_m}");
    let yaw_err = (last[10] - truth.yaw_rad.to_degrees() + 540.0).rem_euclid(360.0) - 180.0;
    assert!(yaw_err.abs() < 3.0, "yaw error {yaw_err}");
    assert!(stderr.contains("solution rows"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_corrupt_file_is_refused_with_its_line() {
    let drive = drive();
    let dir = temp_dir("kfgins-corrupt");
    let mut imu = imu_text(&drive);
    let line = imu.lines().nth(99).unwrap().to_owned();
    imu = imu.replacen(&line, "456300.5 0.1 0.2 nonsense 0 0 0", 1);
    let output = ins_eval(&dir, &imu, &gnss_text(&drive));
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("100"), "no line number in: {stderr}");
    // Missing input: a clear error naming the file.
    let missing = Command::new(env!("CARGO_BIN_EXE_ins-eval"))
        .args([
            "kfgins",
            "--imu",
            "/nonexistent/imu.txt",
            "--gnss",
            "/nonexistent/g.txt",
        ])
        .arg("--out")
        .arg(dir.join("x.nav"))
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/imu.txt"));
    std::fs::remove_dir_all(&dir).unwrap();
}
