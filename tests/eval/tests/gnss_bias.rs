//! The receiver's correlated error as states (issue 13.4) on the simulator's hard drive, whose
//! receiver errs by a Gauss–Markov 1.5 m (60 s) with a tenth of white noise: against the same
//! filter taking the fixes as white, the filter claims what it achieves (position NEES) and
//! is no further off; and a white receiver under the same configuration is learnt as white
//! (the part of each fix's sigma taken as white grows) instead of having its fixes rejected.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ins_config::FilterMode;
use ins_estimator::modes::Estimator;
use ins_estimator::setup::{cascade_channels, navigator_config};
use ins_eval::drive::simulate;
use ins_eval::metrics::{self, Summary, summarise};
use ins_eval::suite::{Profile, Receiver};

/// The drive of `profile` (200 s, seed 1) in the joint mode, the receiver's correlation
/// time as configured (60 s) or white (`None`): the summary and the navigator's counters.
fn run(
    profile: &Profile,
    correlation_s: Option<f64>,
) -> (Summary, ins_estimator::navigator::NavigatorCounters) {
    let spec = profile.spec(1, Some(200.0)).unwrap();
    let drive = simulate(&spec).unwrap();
    let mut nav = navigator_config(&spec.config);
    assert_eq!(nav.gnss_position_correlation_s, 60.0);
    if let Some(tau_s) = correlation_s {
        nav.gnss_position_correlation_s = tau_s;
    }
    let channels = cascade_channels(&spec.config);
    let mut estimator = Estimator::new(nav, &channels, FilterMode::Joint).unwrap();
    let errors = metrics::run(&mut estimator, &drive);
    (
        summarise(&errors, &drive.outages),
        estimator.navigator().counters(),
    )
}

#[test]
fn a_correlated_receiver_is_tracked_and_a_white_one_learnt() {
    let hard = Profile::hard_rest_mems6();
    let (with_bias, counters) = run(&hard, None);
    let (white, _) = run(&hard, Some(0.0));
    eprintln!(
        "bias states: NEES {:.1}, aided {:.2} m; white: NEES {:.1}, aided {:.2} m",
        with_bias.nees_mean[0],
        with_bias.horizontal_rms_aided_m,
        white.nees_mean[0],
        white.horizontal_rms_aided_m
    );
    let context = format!("bias states {with_bias:?}\nwhite {white:?}");
    assert!(
        with_bias.nees_mean[0] < 0.5 * white.nees_mean[0],
        "NEES: {context}"
    );
    assert!(
        with_bias.horizontal_rms_aided_m < 1.2 * white.horizontal_rms_aided_m,
        "aided RMS: {context}"
    );
    assert!(counters.gnss_position_accepted > 100, "{counters:?}");

    let white_receiver = Profile {
        receiver: Receiver::White,
        ..Profile::hard_rest_mems6()
    };
    let (learnt, counters) = run(&white_receiver, None);
    eprintln!(
        "white receiver: {} adaptations, {} of {} fixes rejected, aided {:.2} m",
        counters.gnss_noise_adaptations,
        counters.gnss_position_rejected,
        counters.gnss_position_accepted + counters.gnss_position_rejected,
        learnt.horizontal_rms_aided_m
    );
    assert!(counters.gnss_noise_adaptations > 0, "{counters:?}");
    let rejected = counters.gnss_position_rejected as f64
        / (counters.gnss_position_accepted + counters.gnss_position_rejected) as f64;
    assert!(rejected < 0.08, "{rejected}: {counters:?}");
    assert!(learnt.horizontal_rms_aided_m < 3.0, "{learnt:?}");
}
