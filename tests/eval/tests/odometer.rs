//! The wheel-pulse odometer end to end on the simulator's hard drive (the first of its 45 s
//! outages): the counts of a board channel, wrapped at the ADC's range, with a tyre whose
//! distance per pulse is not the configured one, measured at the rear axle 1.8 m from the IMU.
//! With them the outage ends metres off instead of tens, and the scale error is found.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ins_eval::drive::simulate;
use ins_eval::metrics::{self, summarise};
use ins_eval::suite::Profile;

/// The drive's largest error in its outage and the odometer's scale error found and true
/// at the end.
fn run(odometer: bool) -> (f64, Option<(f64, f64)>) {
    let profile = Profile {
        odometer,
        ..Profile::hard_rest_mems6()
    };
    let spec = profile.spec(1, Some(200.0)).unwrap();
    let drive = simulate(&spec).unwrap();
    assert_eq!(drive.outages.len(), 1, "{:?}", drive.outages);
    let config = &spec.config;
    let mut estimator = ins_estimator::setup::estimator(config, config.filter().mode).unwrap();
    let errors = metrics::run(&mut estimator, &drive);
    let summary = summarise(&errors, &drive.outages);
    let scale = estimator.odometer_channel().map(|index| {
        let truth = drive.channel_truth.last().unwrap()[index].1;
        let found = estimator.current_solution().unwrap().sensor.odometer_scale;
        (found, truth)
    });
    if odometer {
        let n = estimator.navigator().counters();
        assert!(n.odometer_updates > 300, "{n:?}");
        assert_eq!(estimator.odometer_counters().unwrap().jumps, 0);
    }
    (summary.outage_max_m[0], scale)
}

#[test]
fn wheel_pulses_hold_the_outage_and_find_the_tyre_scale() {
    let (without_m, none) = run(false);
    assert!(none.is_none());
    let (with_m, scale) = run(true);
    let (found, truth) = scale.unwrap();
    eprintln!(
        "outage max {with_m:.2} m with, {without_m:.2} m without; scale found {found:.5}, truth {truth:.5}"
    );
    // The drive's tyre is 0.5 to 3 % off; it is found to a tenth of that.
    assert!(truth.abs() >= 0.005, "{truth}");
    assert!(
        (found - truth).abs() < 0.1 * truth.abs(),
        "found {found}, truth {truth}"
    );
    assert!(
        with_m < 15.0 && with_m < 0.25 * without_m,
        "outage max with the odometer {with_m:.1} m, without {without_m:.1} m"
    );
}
