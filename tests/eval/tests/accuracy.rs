//! The estimator on the simulator's urban drive with the six-axis MEMS installation: aligned by
//! itself, metres with GNSS, tens of metres after a 30 s outage, and consistent with its own
//! sigmas. The bounds are about twice what five seeds measured (docs/estimator.md).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ins_config::Config;
use ins_estimator::navigator::Navigator;
use ins_estimator::setup::navigator_config;
use ins_eval::drive::{DriveSpec, simulate};
use ins_eval::metrics::{run, summarise};
use ins_sim::scenario::Scenario;

const MEMS: &str = include_str!("../../../deploy/config/mems-imu6-200hz.toml");

#[test]
fn urban_with_a_30_s_outage() {
    let config = Config::from_toml_str(MEMS).unwrap();
    for seed in [1, 4] {
        let spec = DriveSpec {
            scenario: Scenario::builtin("urban").unwrap(),
            config: config.clone(),
            duration_s: 300.0,
            seed,
        };
        let drive = simulate(&spec).unwrap();
        assert_eq!(drive.outages.len(), 1, "{:?}", drive.outages);
        let mut navigator = Navigator::new(navigator_config(&config)).unwrap();
        let errors = run(&mut navigator, &drive);
        let s = summarise(&errors, &drive.outages);
        let context = format!("seed {seed}: {s:?}");
        // Levelled at the start's standstill, heading once past 3 m/s.
        assert!(s.aligned_at_s.unwrap() < 20.0, "{context}");
        assert!(s.horizontal_rms_aided_m < 5.0, "{context}");
        assert!(s.outage_end_m[0] < 60.0, "{context}");
        assert!(s.heading_rms_rad.to_degrees() < 2.0, "{context}");
        assert!(
            s.nees_mean[0] < 10.0 && s.nees_within_95[0] > 0.8,
            "{context}"
        );
        let c = navigator.counters();
        assert!(
            c.gnss_position_accepted > 250 && c.constraint_updates > 2000,
            "{c:?}"
        );
        assert_eq!(c.nan_guard_trips + c.filter_resets, 0, "{c:?}");
    }
}
