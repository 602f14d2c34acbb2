//! The pipeline's merge without processes: the solutions do not depend on when, within the
//! delay horizon, a fix arrives, and do beyond it (counted); timelines; UTC and the NED origin.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::path::PathBuf;

use ins_estimator::pipeline::{EstimatorPipeline, MAX_FIX_AHEAD_US};
use ins_messages::{
    GNSS_VALID_BOARD_TIME, NAV_STATUS_UTC_VALID, NavSolution, RAW_STATUS_AFTER_RESET,
};

#[path = "drive_inputs.rs"]
mod drive_inputs;
use drive_inputs::{Input, drive, fixed_config, library_solutions};
use ins_testkit::scratch::TempDir;

fn config() -> (TempDir, PathBuf) {
    let dir = TempDir::new("merge");
    let path = fixed_config("paper-adxl05-gyrostar-16hz.toml", &dir.0);
    (dir, path)
}

fn text(solutions: &[NavSolution]) -> Vec<String> {
    solutions.iter().map(|s| format!("{s:?}")).collect()
}

/// Every fix moved to just after the first raw sample `delay_us` past its time of validity.
fn delayed(inputs: &[Input], delay_us: u64) -> Vec<Input> {
    let mut out = Vec::new();
    let mut waiting: Vec<Input> = Vec::new();
    for input in inputs {
        match input {
            Input::Fix(_) => waiting.push(*input),
            Input::Raw(raw) => {
                out.push(*input);
                let (due, later): (Vec<Input>, Vec<Input>) =
                    waiting.iter().partition(|i| match i {
                        Input::Fix(f) => f.board_time_us + delay_us <= raw.board_time_us,
                        Input::Raw(_) => true,
                    });
                out.extend(due);
                waiting = later;
            }
        }
    }
    out.extend(waiting);
    out
}

#[test]
fn a_fix_may_arrive_anywhere_within_the_horizon_but_not_beyond() {
    let (_scratch, config) = config();
    let inputs = drive(&config, 60.0);
    let (expected, reference) = library_solutions(&config, &inputs);
    assert!(expected.len() > 300);
    assert_eq!(reference.navigator_counters().gnss_dropped, 0);
    // 0.8 s late: inside the 1 s horizon (less the 62.5 ms of a sample); same solutions.
    let (late, pipeline) = library_solutions(&config, &delayed(&inputs, 800_000));
    assert_eq!(text(&late), text(&expected));
    assert_eq!(pipeline.navigator_counters().gnss_dropped, 0);
    // 1.5 s late: the filter has passed them; dropped and counted, and the result differs.
    let (too_late, pipeline) = library_solutions(&config, &delayed(&inputs, 1_500_000));
    assert!(pipeline.navigator_counters().gnss_dropped > 20);
    assert_ne!(text(&too_late), text(&expected));
}

#[test]
fn board_time_going_back_or_a_board_reset_starts_a_new_timeline() {
    let (_scratch, config) = config();
    let inputs = drive(&config, 30.0);
    let (expected, _) = library_solutions(&config, &inputs);
    let mut twice = inputs.clone();
    twice.extend_from_slice(&inputs);
    let (solutions, pipeline) = library_solutions(&config, &twice);
    assert_eq!(pipeline.counters().timeline_restarts, 1);
    assert_eq!(solutions.len(), 2 * expected.len());
    // The second pass starts with a fresh secondary filter but keeps the primary filters'
    // estimates (the same sensors): its first solution carries the first pass's last
    // calibration.
    let (first_end, second_start) = (expected.last().unwrap(), &solutions[expected.len()]);
    assert_eq!(first_end.offset_v, second_start.offset_v);
    // Without primary filters (the joint mode) it is the first pass again, bit for bit (the
    // origin kept is the same first position).
    let joint_text = std::fs::read_to_string(&config).unwrap().replacen(
        "mode = \"fixed\"",
        "mode = \"joint\"",
        1,
    );
    let joint = config.with_file_name("joint.toml");
    std::fs::write(&joint, joint_text).unwrap();
    let (expected, _) = library_solutions(&joint, &inputs);
    let (solutions, _) = library_solutions(&joint, &twice);
    assert_eq!(
        text(&solutions[expected.len()..]),
        text(&expected),
        "second pass"
    );

    // A board reset flag restarts as well, even with time still going forward.
    let mut reset = inputs.clone();
    let half = reset.len() / 2;
    let flagged = reset[half..]
        .iter_mut()
        .find_map(|i| match i {
            Input::Raw(r) => Some(r),
            Input::Fix(_) => None,
        })
        .unwrap();
    flagged.header.status |= RAW_STATUS_AFTER_RESET;
    let (_, pipeline) = library_solutions(&config, &reset);
    assert_eq!(pipeline.counters().timeline_restarts, 1);
    assert!(pipeline.health(&Default::default(), true).filter_resets >= 1);
}

#[test]
fn utc_follows_board_time_and_the_origin_is_the_first_position() {
    let (_scratch, config) = config();
    let inputs = drive(&config, 40.0);
    let (solutions, _) = library_solutions(&config, &inputs);
    let first = solutions.first().unwrap();
    assert_eq!(first.pos_ned_m, [0.0, 0.0, 0.0]);
    assert_eq!(
        (
            first.origin_lat_rad,
            first.origin_lon_rad,
            first.origin_height_m
        ),
        (first.lat_rad, first.lon_rad, first.height_m)
    );
    let with_utc: Vec<&NavSolution> = solutions
        .iter()
        .filter(|s| s.header.has(NAV_STATUS_UTC_VALID))
        .collect();
    assert!(with_utc.len() > solutions.len() / 2);
    // Not before the filter has passed a fix with UTC: a horizon after the first one.
    let first_utc_fix_us = inputs
        .iter()
        .find_map(|i| match i {
            Input::Fix(f) if f.header.has(GNSS_VALID_BOARD_TIME) && f.utc_unix_ns != 0 => {
                Some(f.board_time_us)
            }
            _ => None,
        })
        .unwrap();
    assert!(with_utc[0].board_time_us >= first_utc_fix_us + 1_000_000);
    for pair in with_utc.windows(2) {
        let board_ns = (pair[1].board_time_us - pair[0].board_time_us) as i64 * 1000;
        let utc_ns = pair[1].utc_unix_ns - pair[0].utc_unix_ns;
        // The anchor moves with each fix, whose place on the board's timeline carries the
        // receiver's latency jitter (5 ms in the simulator): within 10 ms of board time.
        assert!(
            (utc_ns - board_ns).abs() < 10_000_000,
            "{utc_ns} {board_ns}"
        );
    }
}

#[test]
fn a_fix_far_ahead_of_the_samples_is_refused() {
    let (_scratch, config) = config();
    let inputs = drive(&config, 10.0);
    let cfg = ins_config::Config::load(&config).unwrap();
    let mut pipeline = EstimatorPipeline::new(&cfg).unwrap();
    let mut fix = None;
    for input in &inputs {
        match input {
            Input::Raw(raw) => {
                let _ = pipeline.push_raw(raw);
            }
            Input::Fix(f) if f.header.has(GNSS_VALID_BOARD_TIME) => fix = Some(*f),
            Input::Fix(_) => {}
        }
    }
    let mut fix = fix.unwrap();
    fix.board_time_us += MAX_FIX_AHEAD_US + 20_000_000;
    assert!(pipeline.push_fix(&fix).is_err());
    assert_eq!(pipeline.counters().fixes_ahead, 1);
}

/// A wheel-pulse channel through the real path (the simulator's bytes, acquisition's ingest,
/// the pipeline): its codes become speeds the navigator fuses, and the count's wraps at the
/// 16-bit ADC's range (every 328 m at 5 mm a pulse) are no jumps.
#[test]
fn wheel_pulse_codes_reach_the_navigator_across_the_counters_wraps() {
    let dir = TempDir::new("merge-odometer");
    let plain = fixed_config("mems-imu6-200hz.toml", &dir.0);
    let text = std::fs::read_to_string(&plain).unwrap();
    let text = text.replacen("channels = 7", "channels = 8", 1)
        + "\n[[channel]]\nindex = 7\nkind = \"wheel-pulse\"\nmetres_per_pulse = 0.005\n";
    let path = dir.0.join("odometer.toml");
    std::fs::write(&path, text).unwrap();
    let inputs = drive(&path, 90.0);
    let (solutions, pipeline) = library_solutions(&path, &inputs);
    assert!(!solutions.is_empty());
    let estimator = pipeline.estimator();
    assert_eq!(estimator.odometer_channel(), Some(7));
    let odometer = estimator.odometer_counters().unwrap();
    let navigator = pipeline.navigator_counters();
    // Two a second once aligned and moving; the urban drive covers more than 328 m.
    assert!(odometer.speeds > 100 && odometer.jumps == 0, "{odometer:?}");
    assert!(navigator.odometer_updates > 50, "{navigator:?}");
    assert_eq!(navigator.odometer_dropped, 0, "{navigator:?}");
    let travelled_m = solutions
        .windows(2)
        .map(|w| {
            let d = |s: &NavSolution| nalgebra::Vector3::from(s.vel_ned_mps).norm();
            d(&w[0]) * 1e-6 * (w[1].board_time_us - w[0].board_time_us) as f64
        })
        .sum::<f64>();
    assert!(travelled_m > 400.0, "{travelled_m} m");
}
