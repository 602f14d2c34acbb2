//! The navigator on synthetic input whose truth is known exactly: a vehicle at rest, tilted,
//! at 45° N: levelling, gating, resets, the delay horizon, hostile samples, determinism.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ins_estimator::earth;
use ins_estimator::navigator::{
    GnssPosition, GnssSample, ImuData, ImuSample, Navigator, NavigatorConfig, Solution, status,
};
use nalgebra::{UnitQuaternion, Vector3};

const LAT: f64 = std::f64::consts::FRAC_PI_4; // 45°
const LON: f64 = 0.2;
const HEIGHT: f64 = 120.0;
const RATE_HZ: f64 = 100.0;

/// What an ideal IMU at rest reads: the Earth's rate and the reaction to gravity, in the body
/// frame of `attitude`.
fn at_rest(attitude: &UnitQuaternion<f64>) -> ImuData {
    let body_from_nav = attitude.inverse();
    ImuData::Rates {
        rate_body_radps: body_from_nav * earth::earth_rate_ned_radps(LAT),
        specific_force_body_mps2: body_from_nav * -earth::gravity_ned_mps2(LAT, HEIGHT),
    }
}

fn fix(time_s: f64, north_m: f64) -> GnssSample {
    GnssSample {
        time_s,
        position: Some(GnssPosition {
            lat_rad: LAT + north_m / (earth::meridian_radius_m(LAT) + HEIGHT),
            lon_rad: LON,
            height_m: HEIGHT,
            sigma_ned_m: Some(Vector3::new(1.0, 1.0, 2.0)),
        }),
        velocity: None,
    }
}

/// Runs `seconds` of rest from `start_s` with a fix each second `north_m(t)` north of the
/// true position (None: no fix), and returns the last current solution.
fn run_rest(
    navigator: &mut Navigator,
    attitude: &UnitQuaternion<f64>,
    start_s: f64,
    seconds: f64,
    mut north_m: impl FnMut(f64) -> Option<f64>,
) -> Option<Solution> {
    let data = at_rest(attitude);
    let steps = (seconds * RATE_HZ).round() as u64;
    let mut last = None;
    for k in 0..steps {
        let t = start_s + k as f64 / RATE_HZ;
        if k % (RATE_HZ as u64) == 0 {
            if let Some(n) = north_m(t) {
                navigator.push_gnss(fix(t, n));
            }
        }
        navigator.push_imu(&ImuSample {
            time_s: t,
            data,
            saturated_mask: 0,
        });
        last = navigator.current_solution();
    }
    last
}

fn tilted() -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(2.0_f64.to_radians(), -1.0_f64.to_radians(), 0.6)
}

#[test]
fn levels_at_rest_and_waits_for_motion_for_its_heading() {
    let mut navigator = Navigator::new(NavigatorConfig::typical_mems()).unwrap();
    let attitude = tilted();
    let solution = run_rest(&mut navigator, &attitude, 0.0, 20.0, |_| Some(0.0)).unwrap();
    let (roll, pitch, _) = solution.nav.roll_pitch_yaw_rad();
    let (roll_true, pitch_true, _) = attitude.euler_angles();
    assert!(
        (roll - roll_true).abs() < 1e-3,
        "roll {roll} vs {roll_true}"
    );
    assert!(
        (pitch - pitch_true).abs() < 1e-3,
        "pitch {pitch} vs {pitch_true}"
    );
    assert!(solution.nav.vel_ned_mps.norm() < 0.01);
    let s = solution.status;
    assert!(
        s & status::ALIGNED != 0 && s & status::STANDSTILL != 0,
        "{s:#x}"
    );
    assert_eq!(s & status::HEADING_VALID, 0, "no heading without motion");
    assert_eq!(s & status::ROLL_UNLEVELLED, 0);
    let counters = navigator.counters();
    assert!(counters.zero_velocity_updates > 100, "{counters:?}");
    assert!(counters.gnss_position_accepted >= 15, "{counters:?}");
    // The claimed tilt sigma is honest and has shrunk from the initial 5°.
    assert!(solution.att_var_rad2.x.sqrt() < 5.0_f64.to_radians());
}

#[test]
fn the_reduced_set_starts_roll_at_zero_and_says_so() {
    let mut config = NavigatorConfig::typical_mems();
    config.reduced_set = true;
    let mut navigator = Navigator::new(config).unwrap();
    let attitude = tilted();
    let solution = run_rest(&mut navigator, &attitude, 0.0, 10.0, |_| Some(0.0)).unwrap();
    let (roll, pitch, _) = solution.nav.roll_pitch_yaw_rad();
    assert!(roll.abs() < 1e-3, "roll {roll}");
    assert!(
        (pitch - attitude.euler_angles().1).abs() < 2e-3,
        "pitch {pitch}"
    );
    assert!(solution.status & status::ROLL_UNLEVELLED != 0);
    // Roll is known no better than the configured tilt sigma says.
    assert!(solution.att_var_rad2.x.sqrt() > 1.0_f64.to_radians());
}

#[test]
fn a_multipath_jump_is_rejected_and_a_receiver_that_keeps_disagreeing_wins() {
    let mut navigator = Navigator::new(NavigatorConfig::typical_mems()).unwrap();
    let attitude = tilted();
    run_rest(&mut navigator, &attitude, 0.0, 30.0, |_| Some(0.0)).unwrap();
    let before = navigator.counters();
    // Three seconds of a 50 m jump while the filter's sigma is a few metres.
    let solution = run_rest(&mut navigator, &attitude, 30.0, 3.0, |_| Some(50.0)).unwrap();
    let sigma_n = solution.pos_var_ned_m2.x.sqrt();
    assert!(sigma_n < 10.0, "sigma {sigma_n}");
    let after = navigator.counters();
    assert_eq!(
        after.gnss_position_rejected - before.gnss_position_rejected,
        3
    );
    let north = (solution.nav.lat_rad - LAT) * earth::meridian_radius_m(LAT);
    assert!(north.abs() < 1.0, "moved {north} m");
    assert!(solution.status & status::DEGRADED != 0);
    assert_eq!(after.filter_resets, 0);
    // The jump stays for 15 s: still the receiver's multipath (a streak that began with a
    // jump resets only after four times the 5 s timeout).
    let solution = run_rest(&mut navigator, &attitude, 33.0, 12.0, |_| Some(50.0)).unwrap();
    let north = (solution.nav.lat_rad - LAT) * earth::meridian_radius_m(LAT);
    assert_eq!(navigator.counters().filter_resets, 0);
    assert!(north.abs() < 1.0, "moved {north} m");
    // It stays longer: the filter takes the receiver's word.
    let solution = run_rest(&mut navigator, &attitude, 45.0, 8.0, |_| Some(50.0)).unwrap();
    let north = (solution.nav.lat_rad - LAT) * earth::meridian_radius_m(LAT);
    assert_eq!(navigator.counters().filter_resets, 1);
    assert!((north - 50.0).abs() < 2.0, "at {north} m");
}

#[test]
fn hostile_samples_are_counted_and_change_nothing() {
    let mut navigator = Navigator::new(NavigatorConfig::typical_mems()).unwrap();
    let attitude = tilted();
    run_rest(&mut navigator, &attitude, 0.0, 10.0, |_| Some(0.0)).unwrap();
    let reference = navigator.delayed_solution().unwrap();
    let last_t = reference.time_s;
    let nan = ImuData::Rates {
        rate_body_radps: Vector3::new(f64::NAN, 0.0, 0.0),
        specific_force_body_mps2: Vector3::zeros(),
    };
    let good = at_rest(&attitude);
    let samples = [
        (last_t + 0.01, nan),
        (last_t, good),        // duplicate
        (last_t - 0.5, good),  // backwards
        (f64::INFINITY, good), // absurd time
    ];
    for (time_s, data) in samples {
        assert!(!navigator.push_imu(&ImuSample {
            time_s,
            data,
            saturated_mask: 0
        }));
    }
    // A fix before the filter's time, and one with a NaN, are dropped.
    navigator.push_gnss(fix(last_t - 2.0, 0.0));
    let mut bad = fix(last_t + 0.5, 0.0);
    bad.position.as_mut().unwrap().height_m = f64::NAN;
    navigator.push_gnss(bad);
    let c = navigator.counters();
    assert_eq!(c.invalid_samples, 2, "{c:?}");
    assert_eq!(c.time_duplicates, 1);
    assert_eq!(c.time_backwards, 1);
    assert_eq!(c.gnss_dropped, 2);
    assert_eq!(navigator.delayed_solution().unwrap(), reference);
    // A gap is a time fault: counted, flagged, and navigation goes on after it.
    let solution = run_rest(&mut navigator, &attitude, last_t + 5.0, 2.0, |_| None).unwrap();
    assert_eq!(navigator.counters().time_gaps, 1);
    assert!(solution.status & status::DEGRADED != 0);
    assert!(solution.nav.is_finite());
}

/// Within the horizon, when a fix arrives does not matter: the delayed solution is the same
/// bit for bit, and the current one is ahead of it by the horizon.
#[test]
fn fixes_are_fused_at_their_time_wherever_they_arrive_within_the_horizon() {
    let mut config = NavigatorConfig::typical_mems();
    config.fixed_delay_horizon_s = 0.5;
    let attitude = tilted();
    let data = at_rest(&attitude);
    let run = |lateness_s: f64| {
        let mut navigator = Navigator::new(config.clone()).unwrap();
        let mut pending: Vec<GnssSample> = Vec::new();
        let mut delayed = Vec::new();
        let mut current = None;
        for k in 0..2_000_u64 {
            let t = k as f64 / RATE_HZ;
            if k % 100 == 37 {
                // Valid at t, with a 3 m offset every other second so updates matter.
                pending.push(fix(t, if k % 200 == 37 { 3.0 } else { 0.0 }));
            }
            pending.retain(|f| {
                let due = f.time_s + lateness_s <= t;
                if due {
                    navigator.push_gnss(*f);
                }
                !due
            });
            navigator.push_imu(&ImuSample {
                time_s: t,
                data,
                saturated_mask: 0,
            });
            delayed.push(navigator.delayed_solution());
            current = navigator.current_solution();
        }
        (delayed, current, navigator.counters())
    };
    let (on_time, current, counters) = run(0.0);
    let (late, _, late_counters) = run(0.3);
    assert_eq!(on_time, late);
    assert_eq!(counters, late_counters);
    assert_eq!(counters.gnss_dropped, 0);
    assert!(counters.gnss_position_accepted >= 18);
    let last_delayed = on_time.last().unwrap().unwrap();
    let current = current.unwrap();
    assert!((current.time_s - last_delayed.time_s - 0.5).abs() < 0.011);
    // Too late for the horizon: dropped and counted (and with no position, no solution).
    let (_, current, too_late) = run(0.7);
    assert_eq!(too_late.gnss_dropped, too_late.gnss_fixes, "{too_late:?}");
    assert!(current.is_none());
}

#[test]
fn the_same_input_gives_the_same_output_bit_for_bit() {
    let run = || {
        let mut navigator = Navigator::new(NavigatorConfig::typical_mems()).unwrap();
        let attitude = tilted();
        let mut out = Vec::new();
        let data = at_rest(&attitude);
        for k in 0..3_000_u64 {
            let t = k as f64 / RATE_HZ;
            if k % 100 == 0 {
                navigator.push_gnss(fix(t, (k as f64 * 0.37).sin()));
            }
            navigator.push_imu(&ImuSample {
                time_s: t,
                data,
                saturated_mask: 0,
            });
            out.push(format!("{:?}", navigator.current_solution()));
        }
        out
    };
    assert_eq!(run(), run());
}

/// A sample whose step cannot be finite (an absurd reading) trips the NaN guard: back to the
/// last good state with the initial covariance, flagged; a saturated axis is counted and
/// flagged, and widens the covariance.
#[test]
fn the_nan_guard_and_saturation() {
    let mut navigator = Navigator::new(NavigatorConfig::typical_mems()).unwrap();
    let attitude = tilted();
    let before = run_rest(&mut navigator, &attitude, 0.0, 10.0, |_| Some(0.0)).unwrap();
    let t = before.time_s + 0.01;
    navigator.push_imu(&ImuSample {
        time_s: t,
        data: ImuData::Rates {
            rate_body_radps: Vector3::new(1e300, 0.0, 0.0),
            specific_force_body_mps2: Vector3::new(0.0, 1e300, 0.0),
        },
        saturated_mask: 0,
    });
    let after = navigator.delayed_solution().unwrap();
    let c = navigator.counters();
    assert_eq!(c.nan_guard_trips, 1, "{c:?}");
    assert!(after.nav.is_finite());
    assert!(after.status & status::RESET != 0 && after.status & status::DEGRADED != 0);
    let moved = (after.nav.lat_rad - before.nav.lat_rad).abs() * earth::meridian_radius_m(LAT);
    assert!(moved < 1.0, "moved {moved} m");
    // Saturation: counted, flagged, and the attitude variance grows faster than without.
    let run = |mask: u8| {
        let mut navigator = Navigator::new(NavigatorConfig::typical_mems()).unwrap();
        run_rest(&mut navigator, &attitude, 0.0, 10.0, |_| Some(0.0)).unwrap();
        let mut data = at_rest(&attitude);
        if let ImuData::Rates {
            rate_body_radps, ..
        } = &mut data
        {
            rate_body_radps.z += 2.0; // at a 2 rad/s rail
        }
        for k in 1..=20 {
            navigator.push_imu(&ImuSample {
                time_s: 10.0 + f64::from(k) * 0.01,
                data,
                saturated_mask: mask,
            });
        }
        (navigator.current_solution().unwrap(), navigator.counters())
    };
    let (plain, plain_counters) = run(0);
    let (saturated, counters) = run(0b100);
    assert_eq!(counters.saturated_samples, 20);
    assert_eq!(plain_counters.saturated_samples, 0);
    assert!(saturated.status & status::SATURATED != 0 && plain.status & status::SATURATED == 0);
    assert!(saturated.att_var_rad2.z > plain.att_var_rad2.z);
}
