//! The navigator's configuration: noise, tuning, aiding and alignment parameters.

use nalgebra::{Rotation3, Vector3};

use crate::eskf::{self, ImuNoise};
pub use crate::odometer::OdometerConfig;
pub use crate::standstill::StandstillConfig;

/// Configuration of the navigator. Units in the names; angles in rad.
#[derive(Debug, Clone, PartialEq)]
pub struct NavigatorConfig {
    /// IMU noise and residual error processes.
    pub noise: ImuNoise,
    /// Initial (turn-on) standard deviations of the sensor error states (gyro bias rad/s,
    /// accelerometer bias m/s², gyro and accelerometer scale factor): how far the unit may be
    /// off before anything was learnt, apart from the in-run instability in `noise`.
    pub initial_sensor_sigma: [f64; 4],
    /// The paper's reduced set: only the x accelerometer is real; y and z are synthesised from
    /// the land-vehicle constraint.
    pub reduced_set: bool,
    /// Chi-square gate probability of GNSS innovations.
    pub gnss_gate_probability: f64,
    /// GNSS position sigma when the receiver gives none, m.
    pub gnss_position_sigma_m: f64,
    /// GNSS velocity sigma when the receiver gives none, m/s.
    pub gnss_velocity_sigma_mps: f64,
    /// Correlation time of the receiver's position errors, s (0: white). Successive fixes of
    /// a receiver are not independent (atmosphere, multipath, orbit errors change over
    /// minutes); fusing them as if they were makes the filter claim a position better than
    /// any fix. With a correlation time, each fix's variance is inflated by the AR(1) factor
    /// `(1 + ρ)/(1 − ρ)`, `ρ = e^(−Δt/τ)`, so that the average over a window of fixes has the
    /// variance it really has.
    pub gnss_position_correlation_s: f64,
    /// With a correlation time: the part of a fix's sigma that is white noise, the rest being
    /// the correlated bias the filter estimates (`σ_w = f·σ`, `σ_b = √(1 − f²)·σ`).
    pub gnss_position_white_fraction: f64,
    /// How long the filter runs behind the newest sample, s.
    pub fixed_delay_horizon_s: f64,
    /// GNSS fixes rejected for longer than this while they keep coming reset the position
    /// and velocity to GNSS, s (four times as long when the rejections began with a jump of
    /// the receiver's, docs/estimator.md "Health, recovery and resets").
    pub gnss_reject_reset_s: f64,
    /// Without a fused fix for this long, the solution is dead reckoning, s.
    pub gnss_timeout_s: f64,
    /// Antenna position in the body frame, FRD, m.
    pub lever_arm_body_m: Vector3<f64>,
    /// Rotation from the IMU's body frame to the vehicle frame (the mounting), as installed.
    pub vehicle_from_body: Rotation3<f64>,
    /// Initial sigma of the mounting's pitch and yaw error, rad: how far the IMU may be
    /// turned against what [`NavigatorConfig::vehicle_from_body`] says. The filter estimates
    /// both from the land-vehicle constraint while driving (roll is not observable that way
    /// and stays as installed). 0 holds the mounting as installed.
    pub mounting_sigma_rad: f64,
    /// Apply the land-vehicle constraint.
    pub vehicle_constraint: bool,
    /// Constraint sigma of the lateral velocity, m/s.
    pub constraint_lateral_sigma_mps: f64,
    /// Constraint sigma of the vertical velocity, m/s.
    pub constraint_vertical_sigma_mps: f64,
    /// With the reduced set, the vehicle's roll is held near level with this sigma, rad, once
    /// every [`super::ROLL_LEVEL_INTERVAL_S`] while driving: with no lateral accelerometer nothing
    /// else observes roll, and a road's bank and a car's body roll stay within a few degrees.
    pub reduced_set_roll_sigma_rad: f64,
    /// Interval between constraint and standstill updates, s: more often adds nothing, since
    /// successive ones are not independent.
    pub constraint_interval_s: f64,
    /// Standstill detector.
    pub standstill: StandstillConfig,
    /// Zero-velocity update sigma, m/s.
    pub zero_velocity_sigma_mps: f64,
    /// Zero-rate update sigma, rad/s.
    pub zero_rate_sigma_radps: f64,
    /// The wheel-pulse odometer, if the installation has one.
    pub odometer: Option<OdometerConfig>,
    /// Initial position sigma, m.
    pub initial_position_sigma_m: f64,
    /// Initial velocity sigma, m/s.
    pub initial_velocity_sigma_mps: f64,
    /// Roll and pitch sigma after levelling, rad.
    pub initial_tilt_sigma_rad: f64,
    /// Heading sigma when set from GNSS course, rad (at least the course's own uncertainty).
    pub initial_heading_sigma_rad: f64,
    /// GNSS speed above which the course gives the heading, m/s.
    pub alignment_speed_mps: f64,
    /// A gap between samples longer than this is a time fault, s.
    pub max_sample_gap_s: f64,
    /// Longest covariance propagation interval, s.
    pub covariance_interval_s: f64,
}

impl NavigatorConfig {
    /// A typical six-axis MEMS IMU on a car (consumer-grade: 0.3 °/√h, 0.1 m/s/√h; in-run
    /// 20 °/h and 2 mg biases with a 1 h correlation time, 0.1 % scale factors; at turn-on
    /// biases up to 1 °/s and 50 mg and scale factors a few per cent off), with the antenna
    /// at the IMU and GNSS sigmas of 2 m and 0.1 m/s when the receiver gives none.
    pub fn typical_mems() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        let hour_s = 3600.0;
        let gm = |sigma: f64| eskf::ErrorDrift::GaussMarkov {
            sigma,
            correlation_time_s: hour_s,
        };
        let gyro_bias = 20.0 * deg / hour_s;
        let accel_bias = 2e-3 * 9.80665;
        Self {
            noise: ImuNoise {
                gyro_arw_rad_per_sqrt_s: 0.3 * deg / 60.0,
                accel_vrw_mps_per_sqrt_s: 0.1 / 60.0,
                gyro_bias: gm(gyro_bias),
                accel_bias: gm(accel_bias),
                gyro_scale: gm(1e-3),
                accel_scale: gm(1e-3),
            },
            // Turn-on: the worst common consumer part reaches 1 °/s and 50 mg (2σ here), a
            // few per cent of scale factor.
            initial_sensor_sigma: [0.5 * deg, 25e-3 * 9.80665, 1e-2, 1e-2],
            reduced_set: false,
            gnss_gate_probability: 0.999,
            gnss_position_sigma_m: 2.0,
            gnss_velocity_sigma_mps: 0.1,
            gnss_position_correlation_s: 0.0,
            gnss_position_white_fraction: 0.3,
            fixed_delay_horizon_s: 0.0,
            gnss_reject_reset_s: 5.0,
            gnss_timeout_s: 2.0,
            lever_arm_body_m: Vector3::zeros(),
            vehicle_from_body: Rotation3::identity(),
            // A bracket or a seat-rail mount is off by a few degrees unless it was measured.
            mounting_sigma_rad: 5.0 * deg,
            vehicle_constraint: true,
            constraint_lateral_sigma_mps: 0.2,
            constraint_vertical_sigma_mps: 0.1,
            reduced_set_roll_sigma_rad: 3.0 * deg,
            constraint_interval_s: 0.1,
            standstill: StandstillConfig {
                window_s: 1.0,
                max_rate_std_radps: 0.5 * deg,
                max_accel_std_mps2: 0.1,
                max_mean_rate_radps: 1.0 * deg,
                max_mean_horizontal_accel_mps2: 0.05,
                max_gnss_speed_mps: 0.3,
                max_estimated_speed_mps: 0.5,
            },
            zero_velocity_sigma_mps: 0.02,
            zero_rate_sigma_radps: 0.1 * deg,
            odometer: None,
            initial_position_sigma_m: 10.0,
            initial_velocity_sigma_mps: 1.0,
            initial_tilt_sigma_rad: 5.0 * deg,
            initial_heading_sigma_rad: 10.0 * deg,
            alignment_speed_mps: 3.0,
            max_sample_gap_s: 0.5,
            covariance_interval_s: 0.05,
        }
    }
}
