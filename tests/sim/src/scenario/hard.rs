//! The built-in scenarios that turn the world's unkindness on ([`crate::realism`]): the
//! robustness suite's drives and a drive like the one an independent simulator gave (issue 12).

use std::f64::consts::FRAC_PI_2;

use ins_config::MountingConfig;

use super::route::Route;
use super::{
    Motion, MultipathEvent, Platform, Scenario, StartPoint, TemperatureProfile, TimeWindow,
};
use crate::realism::{
    DEFAULT_ROAD_BAND_HZ, GnssProfile, ImuEffects, Realism, VehicleEffects, Vibration,
};

/// 1 mg in m/s².
const MG: f64 = 9.806_65e-3;

/// A real car with a roof-mounted consumer IMU: body roll 0.4°/(m/s²) out of the turn,
/// sideslip 0.15°/(m/s²), the IMU 1.2 m ahead of the rear axle, 0.3 m right and 1.3 m up;
/// engine vibration at 28 Hz (0.6 m/s², 1.3 °/s at rest) and road vibration growing with speed
/// (0.02 m/s² and 0.03 °/s per m/s); sample intervals of 8 to 11 ms at 100 Hz; turn-on biases
/// up to 1 °/s and 50 mg, scale errors up to 1.4 %; a receiver with correlated errors (1.5 m,
/// 3 m, 60 s) and multipath jumps of 10 to 50 m about every three minutes.
pub fn hard_realism() -> Realism {
    Realism {
        vehicle: VehicleEffects {
            roll_per_lateral_accel_rad: 0.4_f64.to_radians(),
            sideslip_per_lateral_accel_rad: 0.15_f64.to_radians(),
            imu_lever_arm_vehicle_m: [1.2, 0.3, -1.3],
        },
        vibration: Vibration {
            engine_hz: 28.0,
            engine_accel_mps2: 0.6,
            engine_rate_radps: 1.3_f64.to_radians(),
            road_accel_per_mps: 0.02,
            road_rate_per_mps: 0.03_f64.to_radians(),
            road_band_hz: DEFAULT_ROAD_BAND_HZ,
        },
        imu: ImuEffects {
            interval_jitter: [-0.2, 0.1],
            gyro_turn_on_bias_radps: [0.1_f64.to_radians(), 1.0_f64.to_radians()],
            accel_turn_on_bias_mps2: [5.0 * MG, 50.0 * MG],
            gyro_scale_error: [0.002, 0.014],
            accel_scale_error: [0.002, 0.014],
            odometer_scale_error: [0.005, 0.03],
        },
        gnss: GnssProfile {
            multipath_per_hour: 20.0,
            ..GnssProfile::correlated(1.5, 3.0, 60.0)
        },
    }
}

/// A mounting misalignment of a few degrees, unknown to an installation that says 0.
pub fn hard_mounting() -> MountingConfig {
    MountingConfig {
        roll_deg: 2.0,
        pitch_deg: -3.0,
        yaw_deg: 4.0,
    }
}

/// `urban` with every effect of [`hard_realism`] and [`hard_mounting`].
pub(super) fn urban_hard() -> Scenario {
    let urban = super::builtin::urban_scenario();
    Scenario {
        name: "urban-hard".to_owned(),
        description: format!(
            "{} With a real car's roll, sideslip, lever arm and vibration, jittering sample \
             times, turn-on sensor errors, a 2-3-4 degree mounting misalignment and random \
             multipath.",
            urban.description
        ),
        realism: hard_realism(),
        mounting: Some(hard_mounting()),
        ..urban
    }
}

/// The robustness suite's drive, 480 s: a standstill of 30 s first (`moving == false`) or
/// already at 12 m/s; 4 to 5 % grades, corners of 60 to 120° at 20 to 35 °/s, a traffic light,
/// two GNSS outages of 45 s (from 150 s and 330 s), with [`hard_realism`] and
/// [`hard_mounting`].
pub(super) fn hard_drive(moving: bool) -> Scenario {
    let mut r = Route::new(1.0, 2.0);
    let deg = |d: f64| d.to_radians();
    if moving {
        r.speed_mps = 12.0;
    } else {
        r.stand(30.0);
    }
    let grade = |percent: f64| (percent / 100.0_f64).atan();
    r.speed_to(14.0, 1.5);
    r.cruise_m(200.0);
    r.hill(grade(4.0), deg(0.5), 15.0);
    r.finish_leg(900.0, 6.0, 2.0);
    r.corner(FRAC_PI_2, deg(25.0), 1.5);
    r.speed_to(12.0, 1.5);
    r.cruise_m(150.0);
    r.speed_to(0.0, 2.0);
    r.stand(10.0);
    r.speed_to(16.0, 1.5);
    r.finish_leg(1_000.0, 6.0, 2.0);
    r.corner(-FRAC_PI_2, deg(30.0), 1.5);
    r.speed_to(18.0, 1.5);
    r.cruise_m(100.0);
    r.hill(-grade(5.0), deg(0.5), 20.0);
    r.finish_leg(1_200.0, 8.0, 2.0);
    r.corner(deg(120.0), deg(20.0), 1.5);
    r.speed_to(15.0, 1.5);
    r.finish_leg(900.0, 5.0, 2.0);
    r.corner(-FRAC_PI_2, deg(35.0), 1.0);
    r.speed_to(13.0, 1.5);
    r.cruise_m(2_000.0);
    let window = |start_s: f64| TimeWindow {
        start_s,
        duration_s: 45.0,
    };
    Scenario {
        name: if moving { "hard-moving" } else { "hard-rest" }.to_owned(),
        description: "The robustness suite's drive (480 s): grades, corners at up to 35 deg/s, \
                      a traffic light, two 45 s GNSS outages, with a real car's roll, sideslip, \
                      lever arm and vibration, jittering samples, turn-on sensor errors, a \
                      mounting misalignment and random multipath."
            .to_owned(),
        start: StartPoint {
            speed_mps: if moving { 12.0 } else { 0.0 },
            ..StartPoint::lab(deg(60.0))
        },
        duration_s: 480.0,
        indoor: false,
        motion: Motion {
            platform: Platform::Vehicle,
            segments: r.segments,
            repeat: false,
        },
        outages: vec![window(150.0), window(330.0)],
        multipath: Vec::<MultipathEvent>::new(),
        temperature: TemperatureProfile::default(),
        mounting: Some(hard_mounting()),
        realism: hard_realism(),
    }
}

/// The drive of issue 12's independent simulator: a 200 s standstill, then about 7 km of
/// planar roads (yaw rates up to 40 °/s, speeds up to 20 m/s) and a stop; gyro turn-on biases
/// of 0.25 to 0.75 °/s and accelerometer ones of 10 to 30 mg, random signs; GNSS white errors
/// of 2 m north and east, 4 m down, position only. No roll, vibration or jitter: that
/// simulator had none. The sensors' noise and drift are the installation's
/// (`deploy/config/consumer-mems-imu6-100hz.toml`).
pub(super) fn consumer_drive() -> Scenario {
    let mut r = Route::new(1.0, 2.0);
    let deg = |d: f64| d.to_radians();
    r.stand(200.0);
    // (cruise speed m/s, straight m, corner speed m/s, corner angle deg, corner rate deg/s)
    let legs = [
        (20.0, 900.0, 5.0, 90.0, 40.0),
        (15.0, 600.0, 8.0, -90.0, 25.0),
        (20.0, 1_000.0, 5.0, 120.0, 40.0),
        (12.0, 500.0, 6.0, -60.0, 30.0),
        (18.0, 800.0, 5.0, 90.0, 40.0),
        (20.0, 1_000.0, 10.0, -45.0, 15.0),
        (15.0, 700.0, 5.0, 150.0, 40.0),
    ];
    for (cruise, straight, corner, angle, rate) in legs {
        r.speed_to(cruise, 2.0);
        r.finish_leg(straight, corner, 2.5);
        r.corner(deg(angle), deg(rate), 1.0);
    }
    r.speed_to(20.0, 2.0);
    r.finish_leg(900.0, 0.0, 2.5);
    r.stand(10.0);
    let duration_s = r.t_s;
    Scenario {
        name: "consumer-drive".to_owned(),
        description: "Issue 12's drive from an independent simulator: a 200 s standstill, then \
                      about 7 km of planar roads (yaw rates up to 40 deg/s, speeds up to 20 m/s), \
                      gyro turn-on biases of 0.25-0.75 deg/s and accelerometer ones of 10-30 mg \
                      of random sign, GNSS white errors (2 m N/E, 4 m D), position only."
            .to_owned(),
        start: StartPoint::lab(deg(30.0)),
        duration_s,
        indoor: false,
        motion: Motion {
            platform: Platform::Vehicle,
            segments: r.segments,
            repeat: false,
        },
        outages: Vec::new(),
        multipath: Vec::new(),
        temperature: TemperatureProfile::default(),
        mounting: None,
        realism: Realism {
            imu: ImuEffects {
                gyro_turn_on_bias_radps: [deg(0.25), deg(0.75)],
                accel_turn_on_bias_mps2: [10.0 * MG, 30.0 * MG],
                ..ImuEffects::default()
            },
            gnss: GnssProfile {
                velocity: false,
                ..GnssProfile::white(2.0, 4.0)
            },
            ..Realism::default()
        },
    }
}
