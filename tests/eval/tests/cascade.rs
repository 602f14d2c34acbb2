//! The cascade (primary filters per channel in front of the secondary filter) on the paper's
//! reduced sensor set (ADXL05 + three Gyrostars at 16 Hz) on the simulator's urban drive: it
//! navigates where the secondary filter alone (the joint mode) diverges, it says which
//! sensitivities the drive made observable, and it is deterministic. Bounds are about twice
//! what these seeds measured (`ins-eval sim --scenario urban --duration 300 --seeds 10
//! --config deploy/config/paper-adxl05-gyrostar-16hz.toml`; BENCHMARKS.md "Accuracy").

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ins_config::{Config, FilterMode};
use ins_eval::drive::{DriveSpec, simulate};
use ins_eval::modes::run_mode;
use ins_sim::scenario::Scenario;

const PAPER: &str = include_str!("../../../deploy/config/paper-adxl05-gyrostar-16hz.toml");

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

#[test]
fn the_cascade_navigates_the_reduced_set_where_the_joint_filter_diverges() {
    let config = Config::from_toml_str(PAPER).unwrap();
    for seed in [1, 2, 6] {
        let drive = simulate(&DriveSpec {
            scenario: Scenario::builtin("urban").unwrap(),
            config: config.clone(),
            duration_s: 300.0,
            seed,
        })
        .unwrap();
        let paper = run_mode(&config, FilterMode::OffsetAndSensitivity, &drive, None).unwrap();
        let offset = run_mode(&config, FilterMode::Offset, &drive, None).unwrap();
        let joint = run_mode(&config, FilterMode::Joint, &drive, None).unwrap();
        let s = &paper.summary;
        let context = format!("seed {seed}: {s:?}");
        assert!(s.horizontal_rms_aided_m < 15.0, "{context}");
        assert!(mean(&s.outage_max_m) < 200.0, "{context}");
        assert!(s.heading_rms_rad.to_degrees() < 6.0, "{context}");
        // The joint filter's recoveries bound its outages, but with GNSS it stays further off
        // (1.8 to 2.1 times on these seeds) and claims far better than it is (position NEES
        // 6 to 110 times the cascade's).
        assert!(
            joint.summary.horizontal_rms_aided_m > 1.5 * s.horizontal_rms_aided_m
                && joint.summary.nees_mean[0] > 4.0 * s.nees_mean[0],
            "seed {seed}: joint {:?} against {context}",
            joint.summary
        );
        // The yaw gyro's sensitivity: observable once the drive has turned, inside its band,
        // and never estimated in the offset mode.
        let yaw = |run: &ins_eval::modes::ModeRun| {
            run.channels
                .iter()
                .find(|c| c.label.contains("yaw"))
                .unwrap()
                .figures()
        };
        let f = yaw(&paper);
        assert!(f.observable_at_s.is_some(), "seed {seed}: {f:?}");
        assert!(f.within_2sigma > 0.9, "seed {seed}: {f:?}");
        assert!(yaw(&offset).observable_at_s.is_none());
        assert!(
            offset
                .channels
                .iter()
                .all(|c| c.points.iter().all(|p| p.dk.0 == 0.0 && p.dk.1 == 0.0))
        );
    }
}

#[test]
fn the_same_drive_gives_bit_identical_results_in_every_mode() {
    let config = Config::from_toml_str(PAPER).unwrap();
    let drive = simulate(&DriveSpec {
        scenario: Scenario::builtin("urban").unwrap(),
        config: config.clone(),
        duration_s: 120.0,
        seed: 3,
    })
    .unwrap();
    for mode in FilterMode::ALL {
        let a = run_mode(&config, mode, &drive, None).unwrap();
        let b = run_mode(&config, mode, &drive, None).unwrap();
        assert_eq!(a.errors.len(), b.errors.len());
        for (x, y) in a.errors.iter().zip(&b.errors) {
            let bits = |e: &ins_eval::metrics::EpochError| {
                [e.pos_ned_m, e.vel_ned_mps, e.att_rad].map(|v| v.map(f64::to_bits))
            };
            assert_eq!(bits(x), bits(y), "{} at {} s", mode.name(), x.time_s);
        }
        assert_eq!(a.channels, b.channels, "{}", mode.name());
    }
}

/// With a six-axis set the cascade's secondary filter estimates what the primary filters
/// still miss of the gyros, so the zero-rate update at rest runs there (issue 13.3); with the
/// paper's reduced set its sensor states stay held.
#[test]
fn the_six_axis_cascade_measures_its_gyros_at_rest_and_the_reduced_set_does_not() {
    use ins_eval::suite::{Grade, Profile};
    for (grade, runs) in [(Grade::Mems, true), (Grade::Paper, false)] {
        let profile = Profile {
            grade,
            ..Profile::hard_rest_mems6()
        };
        let spec = profile.spec(1, Some(60.0)).unwrap();
        let drive = simulate(&spec).unwrap();
        let config = &spec.config;
        assert_eq!(config.filter().mode, FilterMode::OffsetAndSensitivity);
        let mut estimator = ins_estimator::setup::estimator(config, config.filter().mode).unwrap();
        ins_eval::metrics::run(&mut estimator, &drive);
        let n = estimator.navigator().counters();
        assert!(n.zero_velocity_updates > 0, "{grade:?}: {n:?}");
        assert_eq!(n.zero_rate_updates > 0, runs, "{grade:?}: {n:?}");
    }
}
