//! The per-sample paths allocate nothing: a global allocator that counts the calls of each
//! thread (so that tests running beside each other do not see each other's).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ins_estimator::earth;
use ins_estimator::navigator::{
    GnssPosition, GnssSample, GnssVelocity, ImuData, ImuSample, Navigator, NavigatorConfig,
    OdometerConfig,
};
use ins_estimator::odometer::Odometer;
use ins_estimator::strapdown::{NavState, Strapdown};
use ins_testkit::alloc::{CountingAllocator, allocations};
use nalgebra::{UnitQuaternion, Vector3};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn steps_do_not_allocate() {
    let mut strapdown = Strapdown::new(NavState {
        lat_rad: 0.8,
        lon_rad: 0.1,
        height_m: 100.0,
        vel_ned_mps: Vector3::new(10.0, 5.0, 0.1),
        q_nav_from_body: UnitQuaternion::from_euler_angles(0.01, 0.02, 0.5),
    });
    let rate = Vector3::new(0.01, -0.02, 0.1);
    let force = Vector3::new(0.3, 0.5, -9.8);
    let before = allocations();
    for k in 0..1_000 {
        let ok = if k < 500 {
            strapdown.step_rates(rate, force, 0.01)
        } else {
            strapdown.step_increments(rate * 0.01, force * 0.01, 0.01)
        };
        // An error path must not allocate either.
        let refused = strapdown.step_rates(rate, force, f64::NAN);
        assert!(ok.is_ok() && refused.is_err());
    }
    let after = allocations();
    assert_eq!(after - before, 0);
    // The counter counts: an allocation here is seen.
    let boxed = std::hint::black_box(Box::new(1_u64));
    assert!(allocations() > after, "{boxed}");
}

/// Rest, then GNSS claiming motion: levelling, heading from the course, constraint, GNSS,
/// zero-velocity and odometer updates, rejections and resets, the delay queue and the output
/// predictor, all in the measured stretch.
#[test]
fn navigator_samples_and_fixes_do_not_allocate() {
    let lat = 0.8;
    let mut config = NavigatorConfig::typical_mems();
    config.fixed_delay_horizon_s = 0.3;
    let odometer_config = OdometerConfig {
        channel_index: 6,
        metres_per_pulse: 0.05,
        count_modulus: 1 << 16,
        lever_arm_body_m: Vector3::new(-1.2, 0.0, 0.4),
        speed_sigma_mps: 0.1,
        scale_sigma: 0.02,
        window_s: 0.5,
        max_gap_s: 0.5,
    };
    config.odometer = Some(odometer_config);
    let mut navigator = Navigator::new(config).unwrap();
    let mut odometer = Odometer::new(odometer_config);
    let mut distance_m = 0.0;
    let attitude = UnitQuaternion::from_euler_angles(0.01, -0.02, 0.4);
    let body_from_nav = attitude.inverse();
    let data = ImuData::Rates {
        rate_body_radps: body_from_nav * earth::earth_rate_ned_radps(lat),
        specific_force_body_mps2: body_from_nav * -earth::gravity_ned_mps2(lat, 0.0),
    };
    let mut step = |k: u64, speed_mps: f64| {
        let t = k as f64 * 0.01;
        if k % 100 == 0 {
            navigator.push_gnss(GnssSample {
                time_s: t,
                position: Some(GnssPosition {
                    lat_rad: lat,
                    lon_rad: 0.1,
                    height_m: 0.0,
                    sigma_ned_m: None,
                }),
                velocity: Some(GnssVelocity {
                    vel_ned_mps: Vector3::new(speed_mps, 0.0, 0.0),
                    has_down: false,
                    sigma_ned_mps: None,
                }),
            });
        }
        navigator.push_imu(&ImuSample {
            time_s: t,
            data,
            saturated_mask: if k % 500 == 0 { 0b100 } else { 0 },
        });
        distance_m += speed_mps * 0.01;
        if let Some(sample) = odometer.push(t, (distance_m / 0.05) as u64) {
            navigator.push_odometer(sample);
        }
        std::hint::black_box(navigator.current_solution());
    };
    for k in 0..2_000 {
        step(k, 0.0);
    }
    let before = allocations();
    for k in 2_000..8_000 {
        step(k, 10.0);
    }
    assert_eq!(allocations() - before, 0);
    let counters = navigator.counters();
    assert!(counters.gnss_position_accepted > 0 && counters.zero_velocity_updates > 0);
    assert!(counters.odometer_updates > 0, "{counters:?}");
    assert!(
        counters.constraint_updates > 0 || counters.gnss_velocity_rejected > 0,
        "{counters:?}"
    );
}

/// The cascade in front of the navigator, in every mode, on the paper's four channels in
/// volts: standstill references, GNSS references over fix intervals and turn-rate windows, the
/// fixed mode's calibration, the residual noise: nothing allocates once running.
#[test]
fn the_cascade_does_not_allocate_in_any_mode() {
    use ins_config::{Config, FilterMode};
    const PAPER: &str = include_str!("../../deploy/config/paper-adxl05-gyrostar-16hz.toml");
    let config = Config::from_toml_str(PAPER).unwrap();
    let lat = 0.8;
    for mode in FilterMode::ALL {
        let mut estimator = ins_estimator::setup::estimator(&config, mode).unwrap();
        // Channels: 0 accelerometer x (0.2 V/g), 1..3 gyros z, y, x (22.1 mV per °/s).
        let mut step = |k: u64, speed_mps: f64, yaw_rate_dps: f64| {
            let t = k as f64 / 16.0;
            if k % 16 == 0 {
                let course = (yaw_rate_dps * t).to_radians();
                estimator.push_gnss(GnssSample {
                    time_s: t,
                    position: Some(GnssPosition {
                        lat_rad: lat,
                        lon_rad: 0.1,
                        height_m: 0.0,
                        sigma_ned_m: None,
                    }),
                    velocity: Some(GnssVelocity {
                        vel_ned_mps: Vector3::new(
                            speed_mps * course.cos(),
                            speed_mps * course.sin(),
                            0.0,
                        ),
                        has_down: false,
                        sigma_ned_mps: None,
                    }),
                });
            }
            let volts = [2.5, 2.5 + 0.0221 * yaw_rate_dps, 2.5, 2.5];
            estimator.push_sample(t, &volts, None, 0);
            std::hint::black_box(estimator.current_solution());
        };
        for k in 0..800 {
            step(k, 0.0, 0.0);
        }
        for k in 800..1_600 {
            step(k, 10.0, if k % 320 < 160 { 10.0 } else { -10.0 });
        }
        let before = allocations();
        for k in 1_600..3_200 {
            step(
                k,
                if k < 2_400 { 10.0 } else { 0.0 },
                if k % 320 < 160 { 10.0 } else { 0.0 },
            );
        }
        assert_eq!(allocations() - before, 0, "mode {}", mode.name());
        let counters = estimator.cascade_counters();
        if mode != FilterMode::Joint && mode != FilterMode::Fixed {
            assert!(counters.fused > 0, "{mode:?}: {counters:?}");
        }
    }
}
