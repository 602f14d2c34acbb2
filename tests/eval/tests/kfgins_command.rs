//! `ins-eval kfgins` as a process on files in the KF-GINS formats written from a simulated
//! drive: it aligns by itself (heading from successive positions when the GNSS file has no
//! velocity), writes one `.nav` row per IMU epoch from then on, reads the 13-column GNSS layout
//! as KF-GINS lays it, refuses and counts rows with impossible values, summarises gaps, says
//! when a file is empty, and refuses a corrupt file with its line number, leaving no `.nav`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

use ins_config::Config;
use ins_eval::drive::{Drive, DriveSpec, simulate};
use ins_eval::kfgins::export;
use ins_sim::scenario::Scenario;

const MEMS: &str = include_str!("../../../deploy/config/mems-imu6-200hz.toml");
/// KF-GINS data usually carries GPS seconds of week.
const T0_S: f64 = 456_300.0;

/// The drive, simulated once for all the tests of this file.
fn drive() -> &'static Drive {
    static DRIVE: OnceLock<Drive> = OnceLock::new();
    DRIVE.get_or_init(|| {
        let spec = DriveSpec {
            scenario: Scenario::builtin("urban").unwrap(),
            config: Config::from_toml_str(MEMS).unwrap(),
            duration_s: 120.0,
            seed: 7,
        };
        simulate(&spec).unwrap()
    })
}

fn imu_text(drive: &Drive) -> String {
    export::imu_text(drive, T0_S)
}

fn gnss_text(drive: &Drive) -> String {
    export::gnss_text(drive, T0_S, false)
}

const CONFIG: &str = export::SIMULATED_MEMS_CONFIG;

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

/// The `.nav` rows written, as numbers.
fn nav_rows(dir: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(dir.join("result.nav"))
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// Horizontal error of the last `.nav` row against the drive's end, m.
fn final_error_m(rows: &[Vec<f64>], drive: &Drive) -> f64 {
    let last = rows.last().unwrap();
    let truth = drive.truth.last().unwrap();
    let north_m = (last[2].to_radians() - truth.lat_rad) * 6.37e6;
    let east_m = (last[3].to_radians() - truth.lon_rad) * 6.37e6 * truth.lat_rad.cos();
    north_m.hypot(east_m)
}

/// The file's lines with line `number` (1-based) replaced.
fn replace_line(text: &str, number: usize, with: &str) -> String {
    let mut out = String::new();
    for (k, line) in text.lines().enumerate() {
        out.push_str(if k + 1 == number { with } else { line });
        out.push('\n');
    }
    out
}

/// The file names in `dir`, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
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
    let output = ins_eval(&dir, &imu_text(drive), &gnss_text(drive));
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
fn a_corrupt_file_is_refused_with_its_line_and_leaves_no_nav() {
    let drive = drive();
    let dir = temp_dir("kfgins-corrupt");
    // Well after the alignment (about 12 s in: line 2400), so rows were written already.
    let imu = replace_line(&imu_text(drive), 20_000, "456400.5 0.1 0.2 nonsense 0 0 0");
    std::fs::write(dir.join("result.nav"), "what was there before\n").unwrap();
    let output = ins_eval(&dir, &imu, &gnss_text(drive));
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("line 20000"), "no line number in: {stderr}");
    assert!(stderr.contains("no solution written"), "{stderr}");
    // The file that was there is untouched, and no temporary file is left.
    assert_eq!(
        std::fs::read_to_string(dir.join("result.nav")).unwrap(),
        "what was there before\n"
    );
    assert_eq!(
        files(&dir),
        ["gnss.txt", "imu.toml", "imu.txt", "result.nav"]
    );
    // Without a file there before, none after a failed run.
    std::fs::remove_file(dir.join("result.nav")).unwrap();
    let output = ins_eval(&dir, &imu, &gnss_text(drive));
    assert!(!output.status.success());
    assert_eq!(files(&dir), ["gnss.txt", "imu.toml", "imu.txt"]);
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
    assert!(!dir.join("x.nav").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gnss_with_velocity_laid_out_as_kfgins_lays_it_is_fused() {
    let drive = drive();
    let dir = temp_dir("kfgins-velocity");
    let output = ins_eval(
        &dir,
        &imu_text(drive),
        &export::gnss_text(drive, T0_S, true),
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("(refused 0)"), "{stderr}");
    let fused: u64 = stderr
        .split("velocities fused ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    // Read with the sigmas in place of the velocity, the fixes would be refused or gated.
    assert!(fused > 90, "{stderr}");
    let rows = nav_rows(&dir);
    assert!(final_error_m(&rows, drive) < 10.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rows_with_impossible_values_are_refused_and_counted() {
    let drive = drive();
    let dir = temp_dir("kfgins-refused");
    let imu = imu_text(drive);
    let line = |n: usize| imu.lines().nth(n - 1).unwrap().to_owned();
    let time = |n: usize| line(n).split_whitespace().next().unwrap().to_owned();
    let mut imu = replace_line(&imu, 5000, &format!("{} 0 0 0 1e30 0 0", time(5000)));
    imu = replace_line(&imu, 6000, &format!("{} 0 NaN 0 0 0 0", time(6000)));
    imu = replace_line(&imu, 7000, &format!("{} 0 0 0 0 0 0", time(6990)));
    let gnss = gnss_text(drive);
    let fix = gnss.lines().nth(29).unwrap().to_owned();
    let mut zero_sigma: Vec<&str> = fix.split_whitespace().collect();
    zero_sigma[5] = "0.000";
    let gnss = replace_line(&gnss, 30, &zero_sigma.join(" "));
    let output = ins_eval(&dir, &imu, &gnss);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    for expected in [
        "imu.txt line 5000: increment in column 5 is 1000000000000000000000000000000",
        "imu.txt line 6000: column 3 is not finite",
        "imu.txt line 7000: time",
        "gnss.txt line 30: standard deviation in column 6 is 0",
        "(refused 3)",
        "(refused 1)",
    ] {
        assert!(stderr.contains(expected), "no {expected:?} in {stderr}");
    }
    assert!(final_error_m(&nav_rows(&dir), drive) < 10.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_seventh_of_the_imu_rows_missing_warns_and_is_summarised() {
    let drive = drive();
    let dir = temp_dir("kfgins-gaps");
    let imu: String = imu_text(drive)
        .lines()
        .enumerate()
        .filter(|(k, _)| k % 7 != 3)
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    let removed = drive.imu.len().div_ceil(7);
    let output = ins_eval(&dir, &imu, &gnss_text(drive));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let expected = format!("has {removed} gaps in time: about {removed} rows missing (14.3 %");
    assert!(stderr.contains("WARNING"), "{stderr}");
    assert!(stderr.contains(&expected), "no {expected:?} in {stderr}");
    assert!(stderr.contains("the longest gap 0.010 s"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_empty_file_says_so() {
    let drive = drive();
    let dir = temp_dir("kfgins-empty");
    let gnss = gnss_text(drive);
    for (imu, gnss, expected) in [
        ("", gnss.as_str(), "the IMU file has no data rows"),
        (
            "# only a comment\n\n",
            gnss.as_str(),
            "the IMU file has no data rows",
        ),
        ("1.0 0 0 0 0 0 0\n", "", "the GNSS file has no data rows"),
    ] {
        let output = ins_eval(&dir, imu, gnss);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success());
        assert!(stderr.contains(expected), "no {expected:?} in {stderr}");
        assert!(!dir.join("result.nav").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
