//! The robustness suite, tiny (one profile, one short drive), so that it cannot rot; and
//! `ins-eval kfgins` on files the simulator wrote (`ins-sim --kfgins-out`), not ins-eval.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::process::Command;

use ins_config::Config;
use ins_eval::suite::{self, Profile};
use ins_sim::scenario::Scenario;

#[test]
fn a_tiny_suite_runs_and_tabulates() {
    let profile = Profile::hard_rest_mems6();
    let profiles = [profile];
    let outcomes = suite::run(&profiles, 1..2, Some(60.0), 2, || {}).unwrap();
    assert_eq!(outcomes.len(), 1);
    assert_eq!(outcomes[0].len(), 1);
    let o = outcomes[0][0];
    // It aligned in the 30 s standstill or soon after, and an epoch count is a count.
    assert!(o.align_s < 60.0, "{o:?}");
    assert!(o.aided_rms_m.is_finite() && o.aided_rms_m >= 0.0, "{o:?}");
    assert!(o.heading_rms_deg.is_finite(), "{o:?}");
    let table = suite::table(&profiles, &outcomes);
    assert!(table.starts_with("| profile |"), "{table}");
    let row = table.lines().nth(2).unwrap();
    assert!(row.starts_with("| hard-rest mems6 | 1 |"), "{row}");
    // One seed: median and worst are the same number.
    let cell = row.split('|').nth(3).unwrap();
    let (median, worst) = cell.split_once('/').unwrap();
    assert_eq!(median.trim(), worst.trim(), "{row}");
}

#[test]
fn kfgins_command_reads_the_simulators_files() {
    let dir = std::env::temp_dir().join(format!("ins-eval-suite-{}", std::process::id()));
    let config =
        Config::from_toml_str(include_str!("../../../deploy/config/mems-imu6-200hz.toml")).unwrap();
    // 90 s of the hard drive: parked 30 s, then driving with its grades and corners.
    let scenario = Scenario::builtin("hard-rest").unwrap();
    let written = ins_sim::kfgins_out::write(&dir, &scenario, &config, 90.0, 3, |_| {}).unwrap();
    let out = dir.join("solution.nav");
    let run = Command::new(env!("CARGO_BIN_EXE_ins-eval"))
        .args(["kfgins", "--imu"])
        .arg(&written.imu)
        .arg("--gnss")
        .arg(&written.gnss)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("IMU rows"), "{stderr}");
    let nav = std::fs::read_to_string(&out).unwrap();
    let truth = std::fs::read_to_string(&written.truth).unwrap();
    // Every solution row is a .nav row at one of the truth's (jittered) sample times.
    let times: std::collections::HashSet<String> = truth
        .lines()
        .map(|l| l.split(' ').nth(1).unwrap().to_owned())
        .collect();
    assert!(nav.lines().count() > 1000, "{}", nav.lines().count());
    for line in nav.lines().take(100) {
        let fields: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(fields.len(), 11, "{line}");
        let t: f64 = fields[1].parse().unwrap();
        assert!(
            times
                .iter()
                .any(|s| (s.parse::<f64>().unwrap() - t).abs() < 1e-6),
            "{t}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
