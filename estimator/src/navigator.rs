//! The secondary navigation filter around the strapdown: alignment, aiding, delayed fusion and
//! the output predictor, health.
//!
//! Time runs on the samples' own clock (board time, or the input file's time scale), never on
//! the host's: the same input sequence gives the same output, bit for bit.
//!
//! **Fixed delay horizon.** A GNSS fix describes an instant before it arrives. The filter
//! therefore runs `horizon` seconds behind the newest IMU sample: samples wait in a queue, and
//! each one is processed once it is older than the horizon, after fusing every fix whose time of
//! validity it has reached (at the first sample at or after that time, the estimate moved back
//! to the fix's instant with the velocity). The output predictor carries the delayed estimate
//! through the queued samples to the newest one; it is recomputed only when an update changed
//! the delayed estimate, and otherwise steps with each new sample. Fixes that arrive after the
//! horizon has passed their time are counted and dropped. Because the order in which samples
//! and fixes are processed depends only on their times, the delayed solution does not depend on
//! when, within the horizon, a fix arrived.
//!
//! **Alignment, with no help from the user.** Position comes from the first GNSS fix (or a saved
//! state). Roll and pitch are levelled from the mean specific force once the standstill detector
//! has seen the vehicle at rest for its window; heading then waits for motion and is set from
//! the GNSS course (or from successive positions) once the speed exceeds
//! [`NavigatorConfig::alignment_speed_mps`]. Started while driving, roll and pitch are levelled
//! from the mean specific force between two fixes with the vehicle's own acceleration (from the
//! GNSS speed change and the turn rate) taken out. With the paper's reduced sensor set there is
//! no lateral accelerometer: roll starts at zero with the configured tilt sigma and is flagged
//! ([`status::ROLL_UNLEVELLED`]).

use std::collections::VecDeque;

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3};

use crate::chi2;
use crate::earth;
use crate::eskf::{
    self, ACCEL_BIAS, ACCEL_SCALE, ATT, Covariance, ErrorStateFilter, GYRO_BIAS, GYRO_SCALE,
    ImuNoise, N, POS, SensorErrors, StepInput, UpdateOutcome, VEL,
};
use crate::strapdown::{NavState, Strapdown};

/// Status bits of a [`Solution`].
pub mod status {
    /// Roll and pitch have been levelled.
    pub const ALIGNED: u32 = 1 << 0;
    /// Heading has been set (GNSS course, motion, or a saved state).
    pub const HEADING_VALID: u32 = 1 << 1;
    /// A position is known.
    pub const POSITION_VALID: u32 = 1 << 2;
    /// A GNSS update was fused within the last [`super::NavigatorConfig::gnss_timeout_s`].
    pub const GNSS_AIDED: u32 = 1 << 3;
    /// Navigating without GNSS (outage): see [`super::Solution::dead_reckoning_s`].
    pub const DEAD_RECKONING: u32 = 1 << 4;
    /// Reduced quality: a reset, a time fault, a saturated sample or rejected updates recently.
    pub const DEGRADED: u32 = 1 << 5;
    /// The standstill detector says the vehicle is at rest.
    pub const STANDSTILL: u32 = 1 << 6;
    /// Roll was not levelled (reduced sensor set): it started at zero with the tilt sigma.
    pub const ROLL_UNLEVELLED: u32 = 1 << 8;
    /// The filter was reset (NaN guard, time fault, or a GNSS receiver that kept disagreeing)
    /// within the last few seconds.
    pub const RESET: u32 = 1 << 9;
    /// A sample was saturated within the last second.
    pub const SATURATED: u32 = 1 << 10;
}

/// How long a transient condition (reset, saturation, time fault) keeps `DEGRADED` set, s.
const DEGRADED_HOLD_S: f64 = 5.0;
/// The GNSS's own down velocity is rarely worth more than this, m/s (NMEA gives none).
const MIN_VELOCITY_SIGMA_MPS: f64 = 0.01;
/// Faster than this, m/s, the solution has diverged (the NaN guard resets it).
const MAX_PLAUSIBLE_SPEED_MPS: f64 = 500.0;
/// A position variance above this, m² (1000 km σ), is a diverged covariance.
const MAX_PLAUSIBLE_POSITION_VAR_M2: f64 = 1e12;
/// Interval of the reduced set's roll-levelling pseudo-measurement, s: successive ones see the
/// same road, so more often would count the same bank again.
pub const ROLL_LEVEL_INTERVAL_S: f64 = 5.0;
/// Capacity of the queue of fixes waiting for their time.
const GNSS_QUEUE: usize = 64;
/// Highest IMU rate the delay queue is sized for, Hz; beyond it the horizon shrinks (counted).
const MAX_IMU_RATE_HZ: f64 = 2_000.0;

/// One IMU sample in physical units, FRD, on the input's time scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Time of validity, s (board time, or the file's own scale). Increasing.
    pub time_s: f64,
    /// The measurement.
    pub data: ImuData,
    /// Bit i (0..3 gyro x, y, z; 3..6 accelerometer x, y, z) set: that axis was at its rail.
    pub saturated_mask: u8,
}

/// An IMU measurement: rates at the instant, or increments over the interval ending at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImuData {
    /// Angular rate ω_ib^b (rad/s) and specific force f^b (m/s²) at the sample instant.
    Rates {
        /// ω_ib^b, FRD, rad/s.
        rate_body_radps: Vector3<f64>,
        /// f^b, FRD, m/s².
        specific_force_body_mps2: Vector3<f64>,
    },
    /// Integrals of ω_ib^b (rad) and f^b (m/s) over the interval since the previous sample.
    Increments {
        /// ∫ω_ib^b dt, FRD, rad.
        dtheta_body_rad: Vector3<f64>,
        /// ∫f^b dt, FRD, m/s.
        dvel_body_mps: Vector3<f64>,
    },
}

/// A GNSS measurement, placed on the IMU's time scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssSample {
    /// Time of validity, s, on the IMU's time scale.
    pub time_s: f64,
    /// Antenna position, if the fix has one.
    pub position: Option<GnssPosition>,
    /// Antenna velocity, if the fix has one.
    pub velocity: Option<GnssVelocity>,
}

/// GNSS antenna position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssPosition {
    /// Geodetic latitude, WGS-84, rad.
    pub lat_rad: f64,
    /// Longitude, rad.
    pub lon_rad: f64,
    /// Height above the ellipsoid, m.
    pub height_m: f64,
    /// Standard deviations north, east, down, m; `None`: the configured default.
    pub sigma_ned_m: Option<Vector3<f64>>,
}

/// GNSS antenna velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssVelocity {
    /// Velocity north, east, down, m/s (down ignored unless `has_down`).
    pub vel_ned_mps: Vector3<f64>,
    /// Whether the down component was measured (NMEA gives speed and course only).
    pub has_down: bool,
    /// Standard deviations north, east, down, m/s; `None`: the configured default.
    pub sigma_ned_mps: Option<Vector3<f64>>,
}

/// Tuning of the standstill detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandstillConfig {
    /// Time constant of the detector's running means and variances, s.
    pub window_s: f64,
    /// Largest standard deviation of each turn rate, rad/s.
    pub max_rate_std_radps: f64,
    /// Largest standard deviation of each specific force, m/s².
    pub max_accel_std_mps2: f64,
    /// Largest mean turn rate (Earth rate removed), rad/s.
    pub max_mean_rate_radps: f64,
    /// Largest mean horizontal specific force, m/s².
    pub max_mean_horizontal_accel_mps2: f64,
    /// Largest GNSS speed when there is a recent fix, m/s.
    pub max_gnss_speed_mps: f64,
    /// Largest speed the filter itself estimates, m/s: without vibration (simulations) steady
    /// cruising in a GNSS outage looks like rest to every other test.
    pub max_estimated_speed_mps: f64,
}

/// Configuration of the navigator. Units in the names; angles in rad.
#[derive(Debug, Clone, PartialEq)]
pub struct NavigatorConfig {
    /// IMU noise and residual error processes.
    pub noise: ImuNoise,
    /// Initial standard deviations of the sensor error states (gyro bias rad/s, accelerometer
    /// bias m/s², gyro and accelerometer scale factor).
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
    /// How long the filter runs behind the newest sample, s.
    pub fixed_delay_horizon_s: f64,
    /// GNSS fixes rejected for longer than this while they keep coming reset the position
    /// and velocity to GNSS, s.
    pub gnss_reject_reset_s: f64,
    /// Without a fused fix for this long, the solution is dead reckoning, s.
    pub gnss_timeout_s: f64,
    /// Antenna position in the body frame, FRD, m.
    pub lever_arm_body_m: Vector3<f64>,
    /// Rotation from the IMU's body frame to the vehicle frame (the mounting).
    pub vehicle_from_body: Rotation3<f64>,
    /// Apply the land-vehicle constraint.
    pub vehicle_constraint: bool,
    /// Constraint sigma of the lateral velocity, m/s.
    pub constraint_lateral_sigma_mps: f64,
    /// Constraint sigma of the vertical velocity, m/s.
    pub constraint_vertical_sigma_mps: f64,
    /// With the reduced set, the vehicle's roll is held near level with this sigma, rad, once
    /// every [`ROLL_LEVEL_INTERVAL_S`] while driving: with no lateral accelerometer nothing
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
    /// Odometer speed sigma, m/s.
    pub odometer_speed_sigma_mps: f64,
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
    /// A typical six-axis MEMS IMU (consumer-grade: 0.3 °/√h, 0.1 m/s/√h, 20 °/h and 2 mg
    /// biases with a 1 h correlation time, 0.1 % scale factors) on a car, with the antenna
    /// at the IMU and GNSS sigmas of 2 m and 0.1 m/s when the receiver gives none.
    pub fn typical_mems() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        let hour_s = 3600.0;
        let gm = |sigma: f64| eskf::ErrorProcess::GaussMarkov {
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
            initial_sensor_sigma: [gyro_bias, accel_bias, 1e-3, 1e-3],
            reduced_set: false,
            gnss_gate_probability: 0.999,
            gnss_position_sigma_m: 2.0,
            gnss_velocity_sigma_mps: 0.1,
            gnss_position_correlation_s: 0.0,
            fixed_delay_horizon_s: 0.0,
            gnss_reject_reset_s: 10.0,
            gnss_timeout_s: 2.5,
            lever_arm_body_m: Vector3::zeros(),
            vehicle_from_body: Rotation3::identity(),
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
            odometer_speed_sigma_mps: 0.1,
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

/// A state kept from an earlier run, to start from when the vehicle has not moved since.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SavedState {
    /// The navigation state when it was saved.
    pub nav: NavState,
    /// The sensor errors when it was saved.
    pub sensor: SensorErrors,
    /// Heading sigma to start with, rad.
    pub heading_sigma_rad: f64,
}

/// Counters of everything the navigator did and refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NavigatorCounters {
    /// IMU samples accepted.
    pub samples: u64,
    /// GNSS fixes received.
    pub gnss_fixes: u64,
    /// GNSS position updates fused.
    pub gnss_position_accepted: u64,
    /// GNSS position updates rejected by the gate.
    pub gnss_position_rejected: u64,
    /// GNSS velocity updates fused.
    pub gnss_velocity_accepted: u64,
    /// GNSS velocity updates rejected by the gate.
    pub gnss_velocity_rejected: u64,
    /// Fixes that arrived after the horizon had passed their time, or with absurd content.
    pub gnss_dropped: u64,
    /// Land-vehicle constraint updates fused.
    pub constraint_updates: u64,
    /// Zero-velocity updates fused.
    pub zero_velocity_updates: u64,
    /// Zero-velocity updates rejected by the gate (the detector saw rest, the filter did
    /// not believe it).
    pub zero_velocity_rejected: u64,
    /// Zero-rate updates fused.
    pub zero_rate_updates: u64,
    /// Odometer updates fused.
    pub odometer_updates: u64,
    /// Measurement updates with a singular innovation covariance.
    pub singular_updates: u64,
    /// Filter resets (NaN guard, time fault, GNSS disagreement).
    pub filter_resets: u64,
    /// Resets because something was not finite.
    pub nan_guard_trips: u64,
    /// Covariance repairs.
    pub covariance_repairs: u64,
    /// Gaps between samples beyond the configured limit.
    pub time_gaps: u64,
    /// Samples with the same time as the previous one (dropped).
    pub time_duplicates: u64,
    /// Samples older than the previous one (dropped).
    pub time_backwards: u64,
    /// Samples with a non-finite value (dropped).
    pub invalid_samples: u64,
    /// Samples with a saturated axis.
    pub saturated_samples: u64,
    /// Samples processed before their horizon because the delay queue was full.
    pub queue_overflows: u64,
}

/// The navigation solution at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// Time of validity, s, on the input's time scale.
    pub time_s: f64,
    /// Position, velocity, attitude.
    pub nav: NavState,
    /// Variance of the position error north, east, down, m².
    pub pos_var_ned_m2: Vector3<f64>,
    /// Covariance of the position (m), velocity (m/s) and attitude (rad) errors, in that
    /// order, NED.
    pub nav_covariance: SMatrix<f64, 9, 9>,
    /// Variance of the velocity error north, east, down, m²/s².
    pub vel_var_ned_m2ps2: Vector3<f64>,
    /// Variance of the attitude error about north, east, down, rad².
    pub att_var_rad2: Vector3<f64>,
    /// The sensor errors in use.
    pub sensor: SensorErrors,
    /// Standard deviations of the sensor errors: gyro bias, accelerometer bias, gyro scale,
    /// accelerometer scale.
    pub sensor_sigma: [Vector3<f64>; 4],
    /// Corrected angular rate ω_ib^b, FRD, rad/s.
    pub rate_body_radps: Vector3<f64>,
    /// Corrected specific force f^b, FRD, m/s².
    pub specific_force_body_mps2: Vector3<f64>,
    /// Time since the last fused GNSS fix (since the start when none was), s.
    pub dead_reckoning_s: f64,
    /// [`status`] bits.
    pub status: u32,
}

#[derive(Debug, Clone, Copy)]
struct Prepared {
    time_s: f64,
    dt_s: f64,
    /// Raw (uncorrected) increments over the interval ending at the sample.
    dtheta_rad: Vector3<f64>,
    dvel_mps: Vector3<f64>,
    saturated_mask: u8,
}

/// Running means and variances with time constant `window_s` (exponential weighting, so no
/// buffer is needed at any sample rate).
#[derive(Debug, Clone, Copy, Default)]
struct RunningStats {
    mean: Vector3<f64>,
    var: Vector3<f64>,
    weight_s: f64,
}

impl RunningStats {
    fn push(&mut self, x: &Vector3<f64>, dt_s: f64, window_s: f64) {
        let alpha = if self.weight_s == 0.0 {
            1.0
        } else {
            (dt_s / window_s).min(1.0)
        };
        let delta = x - self.mean;
        self.mean += delta * alpha;
        self.var = (self.var + delta.component_mul(&delta) * alpha) * (1.0 - alpha);
        self.weight_s += dt_s;
    }

    fn full(&self, window_s: f64) -> bool {
        self.weight_s >= window_s
    }

    fn max_std(&self) -> f64 {
        self.var.max().max(0.0).sqrt()
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// No attitude yet.
    Unaligned,
    /// Roll and pitch levelled, heading unknown (yaw held at its value with zero variance).
    AwaitingHeading,
    /// Navigating.
    Navigating,
}

/// What the alignment in motion remembers of the previous fix.
#[derive(Debug, Clone, Copy)]
struct MotionFix {
    time_s: f64,
    velocity_ne_mps: Option<(f64, f64)>,
    /// Sums of corrected specific force and rate since this fix, and their time.
    force_sum: Vector3<f64>,
    rate_sum: Vector3<f64>,
    sum_s: f64,
}

/// The secondary navigation filter. See the module documentation.
#[derive(Debug, Clone)]
pub struct Navigator {
    config: NavigatorConfig,
    gate_1: f64,
    gate_2: f64,
    gate_3: f64,
    phase: Phase,
    strapdown: Strapdown,
    filter: ErrorStateFilter,
    last_good: (NavState, SensorErrors),
    saved: Option<SavedState>,
    /// Samples waiting for the horizon, and fixes waiting for their time.
    imu_queue: VecDeque<Prepared>,
    gnss_queue: VecDeque<GnssSample>,
    /// Time of the newest sample accepted, and of the newest processed by the filter.
    newest_time_s: Option<f64>,
    filter_time_s: Option<f64>,
    /// The last raw rates (for rate-form inputs: the sample before), to form increments.
    last_rates: Option<(Vector3<f64>, Vector3<f64>)>,
    position: Option<GnssPosition>,
    rate_stats: RunningStats,
    force_stats: RunningStats,
    standstill: bool,
    last_gnss_speed: Option<(f64, f64)>,
    motion: Option<MotionFix>,
    /// Time and position of the previous fix with one, for a course from positions.
    previous_fix: Option<(f64, GnssPosition)>,
    next_constraint_s: f64,
    next_roll_level_s: f64,
    next_zero_rate_s: f64,
    last_gnss_fused_s: Option<f64>,
    last_position_fix_s: Option<f64>,
    gnss_rejected_since_s: Option<f64>,
    degraded_until_s: f64,
    reset_until_s: f64,
    saturated_until_s: f64,
    start_s: Option<f64>,
    last_rate: Vector3<f64>,
    last_force: Vector3<f64>,
    last_test_ratios: (f64, f64),
    /// Attitude (rad²/s) and velocity (m²/s³) noise added for sensor errors the filter does
    /// not estimate itself (the primary filters' residual): [`Navigator::set_residual_noise`].
    residual_psd: (f64, f64),
    counters: NavigatorCounters,
    predictor: Strapdown,
    predictor_time_s: f64,
    predictor_dirty: bool,
}

impl Navigator {
    /// A navigator waiting for its first samples and fix. `None` if the gate probability is
    /// not in (0, 1).
    pub fn new(config: NavigatorConfig) -> Option<Self> {
        let p = config.gnss_gate_probability;
        let (gate_1, gate_2, gate_3) = (
            chi2::quantile(1, p)?,
            chi2::quantile(2, p)?,
            chi2::quantile(3, p)?,
        );
        let nav = NavState {
            lat_rad: 0.0,
            lon_rad: 0.0,
            height_m: 0.0,
            vel_ned_mps: Vector3::zeros(),
            q_nav_from_body: UnitQuaternion::identity(),
        };
        let capacity = ((config.fixed_delay_horizon_s * MAX_IMU_RATE_HZ).ceil() as usize).max(4);
        let mut filter =
            ErrorStateFilter::new(Covariance::zeros(), config.noise, SensorErrors::default());
        if config.reduced_set {
            // No accelerometers across the vehicle: nothing to estimate for them.
            for i in [
                ACCEL_BIAS + 1,
                ACCEL_BIAS + 2,
                ACCEL_SCALE + 1,
                ACCEL_SCALE + 2,
            ] {
                filter.freeze(i);
            }
        }
        Some(Self {
            gate_1,
            gate_2,
            gate_3,
            phase: Phase::Unaligned,
            strapdown: Strapdown::new(nav),
            filter,
            last_good: (nav, SensorErrors::default()),
            saved: None,
            imu_queue: VecDeque::with_capacity(capacity),
            gnss_queue: VecDeque::with_capacity(GNSS_QUEUE),
            newest_time_s: None,
            filter_time_s: None,
            last_rates: None,
            position: None,
            rate_stats: RunningStats::default(),
            force_stats: RunningStats::default(),
            standstill: false,
            last_gnss_speed: None,
            motion: None,
            previous_fix: None,
            next_constraint_s: f64::NEG_INFINITY,
            next_roll_level_s: f64::NEG_INFINITY,
            next_zero_rate_s: f64::NEG_INFINITY,
            last_gnss_fused_s: None,
            last_position_fix_s: None,
            gnss_rejected_since_s: None,
            degraded_until_s: f64::NEG_INFINITY,
            reset_until_s: f64::NEG_INFINITY,
            saturated_until_s: f64::NEG_INFINITY,
            start_s: None,
            last_rate: Vector3::zeros(),
            last_force: Vector3::zeros(),
            last_test_ratios: (0.0, 0.0),
            residual_psd: (0.0, 0.0),
            counters: NavigatorCounters::default(),
            predictor: Strapdown::new(nav),
            predictor_time_s: 0.0,
            predictor_dirty: true,
            config,
        })
    }

    /// Sets the attitude (rad²/s) and velocity (m²/s³) noise densities of sensor errors the
    /// filter does not estimate itself: with the cascade, what the primary filters still do
    /// not know of each channel's offset and sensitivity. Negative or non-finite values are
    /// taken as zero.
    pub fn set_residual_noise(&mut self, attitude_rad2_per_s: f64, velocity_m2_per_s3: f64) {
        let clean = |v: f64| if v.is_finite() && v > 0.0 { v } else { 0.0 };
        self.residual_psd = (clean(attitude_rad2_per_s), clean(velocity_m2_per_s3));
    }

    /// Starts from a state saved by an earlier run: its heading and sensor errors are used
    /// when the vehicle is levelled at rest (its position until a fix comes).
    pub fn with_saved_state(mut self, saved: SavedState) -> Self {
        self.filter.set_sensor_errors(saved.sensor);
        self.position = Some(GnssPosition {
            lat_rad: saved.nav.lat_rad,
            lon_rad: saved.nav.lon_rad,
            height_m: saved.nav.height_m,
            sigma_ned_m: None,
        });
        self.saved = Some(saved);
        self
    }

    /// The configuration.
    pub fn config(&self) -> &NavigatorConfig {
        &self.config
    }

    /// Counters so far.
    pub fn counters(&self) -> NavigatorCounters {
        let mut counters = self.counters;
        counters.covariance_repairs = self.filter.covariance_repairs;
        counters
    }

    /// Test ratios of the last GNSS position and velocity innovations (< 1 passes the gate).
    pub fn last_test_ratios(&self) -> (f64, f64) {
        self.last_test_ratios
    }

    /// Queues a GNSS fix for fusion at its time of validity. Refused (counted) when the
    /// filter has already passed that time or the content is absurd.
    pub fn push_gnss(&mut self, fix: GnssSample) {
        self.counters.gnss_fixes += 1;
        let finite_position = fix.position.is_none_or(|p| {
            p.lat_rad.is_finite()
                && p.lon_rad.is_finite()
                && p.height_m.is_finite()
                && p.lat_rad.abs() < 1.55
                && p.sigma_ned_m
                    .is_none_or(|s| s.iter().all(|x| x.is_finite() && *x > 0.0))
        });
        let finite_velocity = fix.velocity.is_none_or(|v| {
            v.vel_ned_mps.iter().all(|x| x.is_finite())
                && v.sigma_ned_mps
                    .is_none_or(|s| s.iter().all(|x| x.is_finite() && *x > 0.0))
        });
        let late = self.filter_time_s.is_some_and(|t| fix.time_s < t);
        if !fix.time_s.is_finite()
            || !finite_position
            || !finite_velocity
            || late
            || self.gnss_queue.len() >= GNSS_QUEUE
        {
            self.counters.gnss_dropped += 1;
            return;
        }
        // Keep the queue in time order; fixes nearly always arrive in order.
        let at = self
            .gnss_queue
            .iter()
            .rposition(|queued| queued.time_s <= fix.time_s)
            .map_or(0, |i| i + 1);
        self.gnss_queue.insert(at, fix);
    }

    /// Takes one IMU sample: queues it, runs the filter over every sample older than the
    /// horizon, and steps the output predictor. Returns whether the sample was accepted.
    pub fn push_imu(&mut self, sample: &ImuSample) -> bool {
        let Some(prepared) = self.prepare(sample) else {
            return false;
        };
        self.counters.samples += 1;
        if self.imu_queue.len() == self.imu_queue.capacity() {
            self.counters.queue_overflows += 1;
            if let Some(oldest) = self.imu_queue.pop_front() {
                self.process(&oldest);
            }
        }
        self.imu_queue.push_back(prepared);
        let horizon = self.config.fixed_delay_horizon_s;
        while let Some(front) = self.imu_queue.front().copied() {
            if front.time_s > prepared.time_s - horizon {
                break;
            }
            self.imu_queue.pop_front();
            self.process(&front);
        }
        if !self.predictor_dirty && self.phase != Phase::Unaligned {
            if let Some(back) = self.imu_queue.back().copied() {
                self.step_predictor(&back);
            }
        }
        true
    }

    /// Time of the newest sample the filter has processed (the horizon behind the newest
    /// input), s; `None` before the first.
    pub fn filter_time_s(&self) -> Option<f64> {
        self.filter_time_s
    }

    /// The solution at the newest sample processed by the filter (the horizon behind the
    /// newest input). `None` before alignment.
    pub fn delayed_solution(&self) -> Option<Solution> {
        let time_s = self.filter_time_s?;
        self.solution_at(time_s, *self.strapdown.state())
    }

    /// The solution at the newest sample: the delayed estimate carried through the queued
    /// samples (the output predictor). `None` before alignment.
    pub fn current_solution(&mut self) -> Option<Solution> {
        if self.phase == Phase::Unaligned {
            return None;
        }
        if self.imu_queue.is_empty() {
            return self.delayed_solution();
        }
        if self.predictor_dirty {
            self.predictor = self.strapdown.clone();
            self.predictor_time_s = self.filter_time_s?;
            self.predictor_dirty = false;
            for i in 0..self.imu_queue.len() {
                if let Some(sample) = self.imu_queue.get(i).copied() {
                    self.step_predictor(&sample);
                }
            }
        }
        self.solution_at(self.predictor_time_s, *self.predictor.state())
    }

    fn step_predictor(&mut self, sample: &Prepared) {
        if sample.time_s <= self.predictor_time_s {
            return;
        }
        let (dtheta, dvel) = self.corrected(sample);
        if self
            .predictor
            .step_increments(dtheta, dvel, sample.dt_s)
            .is_err()
        {
            self.predictor_dirty = true;
            return;
        }
        self.predictor_time_s = sample.time_s;
    }

    fn solution_at(&self, time_s: f64, nav: NavState) -> Option<Solution> {
        if self.phase == Phase::Unaligned {
            return None;
        }
        let p = self.filter.covariance();
        let diag3 = |i: usize| Vector3::new(p[(i, i)], p[(i + 1, i + 1)], p[(i + 2, i + 2)]);
        let sigma3 = |i: usize| diag3(i).map(|v| v.max(0.0).sqrt());
        let mut status = status::POSITION_VALID | status::ALIGNED;
        if self.phase == Phase::Navigating {
            status |= status::HEADING_VALID;
        }
        if self.config.reduced_set {
            status |= status::ROLL_UNLEVELLED;
        }
        let fused_recently = self
            .last_gnss_fused_s
            .is_some_and(|t| time_s - t <= self.config.gnss_timeout_s);
        status |= if fused_recently {
            status::GNSS_AIDED
        } else {
            status::DEAD_RECKONING
        };
        if self.standstill {
            status |= status::STANDSTILL;
        }
        if time_s < self.degraded_until_s || self.gnss_rejected_since_s.is_some() {
            status |= status::DEGRADED;
        }
        if time_s < self.reset_until_s {
            status |= status::RESET | status::DEGRADED;
        }
        if time_s < self.saturated_until_s {
            status |= status::SATURATED | status::DEGRADED;
        }
        let since = self.last_gnss_fused_s.or(self.start_s).unwrap_or(time_s);
        Some(Solution {
            time_s,
            nav,
            pos_var_ned_m2: diag3(POS),
            nav_covariance: p.fixed_view::<9, 9>(0, 0).into_owned(),
            vel_var_ned_m2ps2: diag3(VEL),
            att_var_rad2: diag3(ATT),
            sensor: *self.filter.sensor_errors(),
            sensor_sigma: [
                sigma3(GYRO_BIAS),
                sigma3(ACCEL_BIAS),
                sigma3(GYRO_SCALE),
                sigma3(ACCEL_SCALE),
            ],
            rate_body_radps: self.last_rate,
            specific_force_body_mps2: self.last_force,
            dead_reckoning_s: (time_s - since).max(0.0),
            status,
        })
    }

    /// Checks a sample's time and values and turns it into raw increments.
    fn prepare(&mut self, sample: &ImuSample) -> Option<Prepared> {
        let (a, b) = match sample.data {
            ImuData::Rates {
                rate_body_radps,
                specific_force_body_mps2,
            } => (rate_body_radps, specific_force_body_mps2),
            ImuData::Increments {
                dtheta_body_rad,
                dvel_body_mps,
            } => (dtheta_body_rad, dvel_body_mps),
        };
        let finite = a.iter().chain(b.iter()).all(|x| x.is_finite()) && sample.time_s.is_finite();
        if !finite {
            self.counters.invalid_samples += 1;
            return None;
        }
        let Some(previous) = self.newest_time_s else {
            self.newest_time_s = Some(sample.time_s);
            self.start_s = Some(sample.time_s);
            if let ImuData::Rates { .. } = sample.data {
                self.last_rates = Some((a, b));
            }
            // The first sample of an increment stream has no known interval: it only starts
            // the clock.
            return None;
        };
        let dt_s = sample.time_s - previous;
        if dt_s == 0.0 {
            self.counters.time_duplicates += 1;
            return None;
        }
        if dt_s < 0.0 {
            self.counters.time_backwards += 1;
            return None;
        }
        self.newest_time_s = Some(sample.time_s);
        let (dtheta_rad, dvel_mps) = match sample.data {
            ImuData::Rates { .. } => {
                let (a0, b0) = self.last_rates.unwrap_or((a, b));
                self.last_rates = Some((a, b));
                ((a0 + a) * (0.5 * dt_s), (b0 + b) * (0.5 * dt_s))
            }
            ImuData::Increments { .. } => (a, b),
        };
        if sample.saturated_mask != 0 {
            self.counters.saturated_samples += 1;
        }
        Some(Prepared {
            time_s: sample.time_s,
            dt_s,
            dtheta_rad,
            dvel_mps,
            saturated_mask: sample.saturated_mask,
        })
    }

    /// Corrected increments of a sample, with the reduced set's missing axes synthesised from
    /// the land-vehicle constraint: `f^b ≈ ω × v^b − C_n^b·g^n` across the vehicle.
    fn corrected(&self, sample: &Prepared) -> (Vector3<f64>, Vector3<f64>) {
        let (dtheta, mut dvel) = self.filter.sensor_errors().correct_increments(
            sample.dtheta_rad,
            sample.dvel_mps,
            sample.dt_s,
        );
        if self.config.reduced_set {
            let nav = self.strapdown.state();
            let body_from_nav = nav.q_nav_from_body.inverse();
            let v_body = body_from_nav * nav.vel_ned_mps;
            let g_body = body_from_nav * earth::gravity_ned_mps2(nav.lat_rad, nav.height_m);
            let synthetic = (dtheta / sample.dt_s).cross(&v_body) - g_body;
            dvel.y = synthetic.y * sample.dt_s;
            dvel.z = synthetic.z * sample.dt_s;
        }
        (dtheta, dvel)
    }

    /// One sample through the filter, at the horizon.
    fn process(&mut self, sample: &Prepared) {
        if sample.dt_s > self.config.max_sample_gap_s {
            self.time_fault(sample.time_s);
            return;
        }
        let (dtheta, dvel) = self.corrected(sample);
        let dt = sample.dt_s;
        let rate = dtheta / dt;
        let force = dvel / dt;
        self.last_rate = rate;
        self.last_force = force;
        self.detect_standstill(&rate, &force, dt);
        if let Some(motion) = self.motion.as_mut() {
            motion.force_sum += dvel;
            motion.rate_sum += dtheta;
            motion.sum_s += dt;
        }
        if self.phase == Phase::Unaligned {
            self.filter_time_s = Some(sample.time_s);
            self.fuse_due_gnss(sample.time_s);
            self.try_level_at_rest(sample.time_s);
            return;
        }
        if self.strapdown.step_increments(dtheta, dvel, dt).is_err() {
            self.nan_reset(sample.time_s);
            return;
        }
        self.filter_time_s = Some(sample.time_s);
        let nav = *self.strapdown.state();
        let mut extra = saturation_variance(sample.saturated_mask, &rate, &force, dt);
        if extra != (0.0, 0.0) {
            self.saturated_until_s = sample.time_s + 1.0;
        }
        extra.0 += self.residual_psd.0 * dt;
        extra.1 += self.residual_psd.1 * dt;
        // With the reduced set the synthesised axes follow the estimated attitude: an attitude
        // error makes a velocity error only through the measured axis.
        let measured_accel_axes = if self.config.reduced_set {
            Vector3::x()
        } else {
            Vector3::repeat(1.0)
        };
        self.filter.accumulate(&StepInput {
            nav: &nav,
            rate_body_radps: rate,
            specific_force_body_mps2: force,
            measured_accel_axes,
            dt_s: dt,
            extra_variance: extra,
        });
        if self.filter.pending_s() >= self.config.covariance_interval_s {
            self.filter.flush();
        }
        if sample.time_s >= self.next_constraint_s {
            self.next_constraint_s = sample.time_s + self.config.constraint_interval_s;
            if self.standstill {
                self.zero_velocity_update();
            } else if self.config.vehicle_constraint && self.phase == Phase::Navigating {
                self.constraint_update();
                if self.config.reduced_set && sample.time_s >= self.next_roll_level_s {
                    self.next_roll_level_s = sample.time_s + ROLL_LEVEL_INTERVAL_S;
                    self.roll_level_update();
                }
            }
        }
        self.fuse_due_gnss(sample.time_s);
        if !(self.filter.is_finite() && self.strapdown.state().is_finite() && self.plausible()) {
            self.nan_reset(sample.time_s);
            return;
        }
        self.last_good = (*self.strapdown.state(), *self.filter.sensor_errors());
    }

    fn detect_standstill(&mut self, rate: &Vector3<f64>, force: &Vector3<f64>, dt: f64) {
        let cfg = self.config.standstill;
        self.rate_stats.push(rate, dt, cfg.window_s);
        self.force_stats.push(force, dt, cfg.window_s);
        let nav = self.strapdown.state();
        let aligned = self.phase != Phase::Unaligned;
        let earth_body = if aligned {
            nav.q_nav_from_body.inverse() * earth::earth_rate_ned_radps(nav.lat_rad)
        } else {
            Vector3::zeros()
        };
        // The gyro offsets may not be known yet (a MEMS gyro's can be degrees per second, and
        // it takes rest to learn them): the mean rate may differ from the Earth's by what the
        // filter does not know of them, and before alignment only the variances tell rest.
        let p = self.filter.covariance();
        let bias_sigma = (GYRO_BIAS..GYRO_BIAS + 3)
            .map(|i| p[(i, i)])
            .fold(0.0, f64::max)
            .max(0.0)
            .sqrt();
        // Until the heading is known the filter has had only rest to learn the biases from,
        // so the mean rate is only tested once navigating.
        let mean_rate = if self.phase == Phase::Navigating {
            ((self.rate_stats.mean - earth_body).abs().max() - 3.0 * bias_sigma).max(0.0)
        } else {
            0.0
        };
        // Horizontal specific force: the part of the mean not along the mean itself is
        // unknown before levelling, so use the level-frame projection once aligned.
        let horizontal_force = if aligned {
            let f_ned = nav.q_nav_from_body * self.force_stats.mean;
            f_ned.x.hypot(f_ned.y)
        } else {
            0.0
        };
        let gnss_still = self.last_gnss_speed.is_none_or(|(t, speed)| {
            self.filter_time_s.is_some_and(|now| now - t > 2.0) || speed <= cfg.max_gnss_speed_mps
        });
        // The filter's own speed must be near zero as well. Allowing for its uncertainty (a
        // stop in a long outage) was tried and let smooth cruising in an outage pass as a stop,
        // which is far worse than a missed stop.
        let slow = !aligned || nav.vel_ned_mps.norm() <= cfg.max_estimated_speed_mps;
        // A noisy sensor at a high rate is never as quiet as the configured limits: allow
        // twice its own white noise at this rate (density × √(rate/2)).
        let band = (0.5 / dt).sqrt();
        let max_rate_std = cfg
            .max_rate_std_radps
            .max(2.0 * self.config.noise.gyro_arw_rad_per_sqrt_s * band);
        let max_accel_std = cfg
            .max_accel_std_mps2
            .max(2.0 * self.config.noise.accel_vrw_mps_per_sqrt_s * band);
        self.standstill = self.rate_stats.full(cfg.window_s)
            && self.rate_stats.max_std() <= max_rate_std
            && self.force_stats.max_std() <= max_accel_std
            && mean_rate <= cfg.max_mean_rate_radps
            && horizontal_force <= cfg.max_mean_horizontal_accel_mps2
            && gnss_still
            && slow;
    }

    /// Levels roll and pitch from the mean specific force at rest, once a position is known.
    fn try_level_at_rest(&mut self, time_s: f64) {
        if !self.standstill {
            return;
        }
        let Some(position) = self.position else {
            return;
        };
        let f = self.force_stats.mean;
        let roll = if self.config.reduced_set {
            0.0
        } else {
            (-f.y).atan2(-f.z)
        };
        let pitch = if self.config.reduced_set {
            let g = earth::normal_gravity_mps2(position.lat_rad, position.height_m);
            (f.x / g).clamp(-1.0, 1.0).asin()
        } else {
            f.x.atan2(f.y.hypot(f.z))
        };
        let (yaw, heading) = match self.saved {
            Some(saved) => (saved.nav.yaw_rad(), Some(saved.heading_sigma_rad)),
            None => (0.0, None),
        };
        let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        self.start_navigation(time_s, &position, Vector3::zeros(), q, heading);
    }

    /// Starts the filter at an attitude; `heading_sigma` `None` means heading unknown.
    fn start_navigation(
        &mut self,
        time_s: f64,
        position: &GnssPosition,
        vel_ned_mps: Vector3<f64>,
        q: UnitQuaternion<f64>,
        heading_sigma: Option<f64>,
    ) {
        let nav = NavState {
            lat_rad: position.lat_rad,
            lon_rad: position.lon_rad,
            height_m: position.height_m,
            vel_ned_mps,
            q_nav_from_body: q,
        };
        self.strapdown = Strapdown::new(nav);
        self.filter
            .set_covariance(self.initial_covariance(heading_sigma));
        self.phase = if heading_sigma.is_some() {
            Phase::Navigating
        } else {
            Phase::AwaitingHeading
        };
        self.filter_time_s = Some(time_s);
        self.last_good = (nav, *self.filter.sensor_errors());
        self.predictor_dirty = true;
    }

    fn initial_covariance(&self, heading_sigma: Option<f64>) -> Covariance {
        let cfg = &self.config;
        let mut diag = SVector::<f64, N>::zeros();
        let tilt = cfg.initial_tilt_sigma_rad.powi(2);
        let heading = heading_sigma.map_or(0.0, |s| s * s);
        for k in 0..3 {
            diag[POS + k] = cfg.initial_position_sigma_m.powi(2);
            diag[VEL + k] = cfg.initial_velocity_sigma_mps.powi(2);
        }
        diag[ATT] = tilt;
        diag[ATT + 1] = tilt;
        diag[ATT + 2] = heading;
        for (block, sigma) in [GYRO_BIAS, ACCEL_BIAS, GYRO_SCALE, ACCEL_SCALE]
            .into_iter()
            .zip(cfg.initial_sensor_sigma)
        {
            for k in 0..3 {
                diag[block + k] = sigma * sigma;
            }
        }
        Covariance::from_diagonal(&diag)
    }

    /// Fuses the queued fixes whose time of validity the filter has reached.
    fn fuse_due_gnss(&mut self, time_s: f64) {
        while let Some(fix) = self.gnss_queue.front().copied() {
            if fix.time_s > time_s {
                break;
            }
            self.gnss_queue.pop_front();
            self.fuse_gnss(&fix, time_s);
        }
    }

    fn fuse_gnss(&mut self, fix: &GnssSample, time_s: f64) {
        self.use_gnss(fix, time_s);
        if let Some(p) = fix.position {
            self.previous_fix = Some((fix.time_s, p));
        }
    }

    fn use_gnss(&mut self, fix: &GnssSample, time_s: f64) {
        if let Some(v) = fix.velocity {
            self.last_gnss_speed = Some((fix.time_s, v.vel_ned_mps.x.hypot(v.vel_ned_mps.y)));
        }
        match self.phase {
            Phase::Unaligned => {
                if let Some(p) = fix.position {
                    self.position = Some(p);
                }
                self.align_in_motion(fix, time_s);
                return;
            }
            Phase::AwaitingHeading => {
                self.try_heading_from_gnss(fix, time_s);
                // Moving with a placeholder heading held at zero variance, the velocity and
                // position predictions are wrong in a way the covariance does not know:
                // updates then would pour the heading error into tilt and biases.
                if self.phase == Phase::AwaitingHeading && !self.standstill {
                    return;
                }
            }
            Phase::Navigating => {}
        }
        self.filter.flush();
        let lead_s = time_s - fix.time_s;
        let mut fused = false;
        if let Some(position) = fix.position {
            fused |=
                self.gnss_position_update(&position, fix.velocity.as_ref(), lead_s, fix.time_s);
        }
        if let Some(velocity) = fix.velocity {
            fused |= self.gnss_velocity_update(&velocity);
        }
        if fused {
            self.last_gnss_fused_s = Some(fix.time_s);
        }
    }

    fn gnss_position_update(
        &mut self,
        position: &GnssPosition,
        velocity: Option<&GnssVelocity>,
        lead_s: f64,
        fix_time_s: f64,
    ) -> bool {
        let nav = *self.strapdown.state();
        let c = nav.q_nav_from_body.to_rotation_matrix().into_inner();
        let lever_ned = c * self.config.lever_arm_body_m;
        let rm_h = earth::meridian_radius_m(nav.lat_rad) + nav.height_m;
        let rn_h = earth::transverse_radius_m(nav.lat_rad) + nav.height_m;
        // Estimated antenna position at the fix's instant minus the measured one, NED, m.
        let z = Vector3::new(
            (nav.lat_rad - position.lat_rad) * rm_h,
            wrap_pi(nav.lon_rad - position.lon_rad) * rn_h * nav.lat_rad.cos(),
            -(nav.height_m - position.height_m),
        ) + lever_ned
            - nav.vel_ned_mps * lead_s;
        let mut h = SMatrix::<f64, 3, N>::zeros();
        h.fixed_view_mut::<3, 3>(0, POS).fill_with_identity();
        h.fixed_view_mut::<3, 3>(0, ATT)
            .copy_from(&eskf::skew(&lever_ned));
        let sigma = position
            .sigma_ned_m
            .unwrap_or_else(|| Vector3::repeat(self.config.gnss_position_sigma_m));
        let tau = self.config.gnss_position_correlation_s;
        let since = self
            .last_position_fix_s
            .replace(fix_time_s)
            .map_or(f64::INFINITY, |t| fix_time_s - t);
        let inflation = if tau > 0.0 && since > 0.0 {
            let rho = (-since / tau).exp();
            (1.0 + rho) / (1.0 - rho)
        } else {
            1.0
        };
        let r = SMatrix::<f64, 3, 3>::from_diagonal(&(sigma.component_mul(&sigma) * inflation));
        let mut nav_mut = nav;
        let outcome = self.filter.update(&mut nav_mut, &z, &h, &r, self.gate_3);
        match outcome {
            UpdateOutcome::Accepted { test_ratio } => {
                self.last_test_ratios.0 = test_ratio;
                self.counters.gnss_position_accepted += 1;
                self.gnss_rejected_since_s = None;
                self.apply(nav_mut);
                true
            }
            UpdateOutcome::Rejected { test_ratio } => {
                self.last_test_ratios.0 = test_ratio;
                self.counters.gnss_position_rejected += 1;
                let since = *self.gnss_rejected_since_s.get_or_insert(fix_time_s);
                if fix_time_s - since >= self.config.gnss_reject_reset_s {
                    self.reset_to_gnss(position, velocity, fix_time_s);
                    return true;
                }
                false
            }
            UpdateOutcome::Singular => {
                self.counters.singular_updates += 1;
                false
            }
        }
    }

    fn gnss_velocity_update(&mut self, velocity: &GnssVelocity) -> bool {
        let nav = *self.strapdown.state();
        let c = nav.q_nav_from_body.to_rotation_matrix().into_inner();
        // Antenna velocity: v + C_b^n·(ω_ib^b × l) (the ω_in^n × C·l term is below mm/s).
        let lever_rate = c * self.last_rate.cross(&self.config.lever_arm_body_m);
        let z3 = nav.vel_ned_mps + lever_rate - velocity.vel_ned_mps;
        let mut h3 = SMatrix::<f64, 3, N>::zeros();
        h3.fixed_view_mut::<3, 3>(0, VEL).fill_with_identity();
        h3.fixed_view_mut::<3, 3>(0, ATT)
            .copy_from(&eskf::skew(&lever_rate));
        h3.fixed_view_mut::<3, 3>(0, GYRO_BIAS)
            .copy_from(&(-c * eskf::skew(&self.config.lever_arm_body_m)));
        let sigma = velocity
            .sigma_ned_mps
            .unwrap_or_else(|| Vector3::repeat(self.config.gnss_velocity_sigma_mps))
            .map(|s| s.max(MIN_VELOCITY_SIGMA_MPS));
        let mut nav_mut = nav;
        let outcome = if velocity.has_down {
            let r = SMatrix::<f64, 3, 3>::from_diagonal(&sigma.component_mul(&sigma));
            self.filter.update(&mut nav_mut, &z3, &h3, &r, self.gate_3)
        } else {
            let z = z3.fixed_rows::<2>(0).into_owned();
            let h: SMatrix<f64, 2, N> = h3.fixed_rows::<2>(0).into_owned();
            let r = SMatrix::<f64, 2, 2>::from_diagonal(&Vector2::new(
                sigma.x * sigma.x,
                sigma.y * sigma.y,
            ));
            self.filter.update(&mut nav_mut, &z, &h, &r, self.gate_2)
        };
        match outcome {
            UpdateOutcome::Accepted { test_ratio } => {
                self.last_test_ratios.1 = test_ratio;
                self.counters.gnss_velocity_accepted += 1;
                self.apply(nav_mut);
                true
            }
            UpdateOutcome::Rejected { test_ratio } => {
                self.last_test_ratios.1 = test_ratio;
                self.counters.gnss_velocity_rejected += 1;
                false
            }
            UpdateOutcome::Singular => {
                self.counters.singular_updates += 1;
                false
            }
        }
    }

    /// The velocity in the vehicle frame `v^v = C_v^b·Ĉ_n^b·v̂` and its Jacobians with respect to
    /// the velocity and attitude errors: `H_v = C_v^b·Ĉ_n^b`, `H_φ = −C_v^b·Ĉ_n^b·[v̂×]`.
    fn vehicle_velocity(&self, nav: &NavState) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
        let vehicle_from_nav = self.config.vehicle_from_body.matrix()
            * nav
                .q_nav_from_body
                .to_rotation_matrix()
                .into_inner()
                .transpose();
        (
            vehicle_from_nav * nav.vel_ned_mps,
            vehicle_from_nav,
            -vehicle_from_nav * eskf::skew(&nav.vel_ned_mps),
        )
    }

    /// The land-vehicle constraint: no lateral or vertical velocity in the vehicle frame,
    /// `z = [C_v^b·C_n^b·v̂]_{y,z}`, `H_v = C_v^b·Ĉ_n^b`, `H_φ = −C_v^b·Ĉ_n^b·[v̂×]`.
    fn constraint_update(&mut self) {
        self.filter.flush();
        let nav = *self.strapdown.state();
        let (v_vehicle, h_v, h_phi) = self.vehicle_velocity(&nav);
        let mut h = SMatrix::<f64, 2, N>::zeros();
        for (row, axis) in [1, 2].into_iter().enumerate() {
            for k in 0..3 {
                h[(row, VEL + k)] = h_v[(axis, k)];
                h[(row, ATT + k)] = h_phi[(axis, k)];
            }
        }
        let z = Vector2::new(v_vehicle.y, v_vehicle.z);
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&Vector2::new(
            self.config.constraint_lateral_sigma_mps.powi(2),
            self.config.constraint_vertical_sigma_mps.powi(2),
        ));
        self.fuse_constraint(nav, &z, &h, &r);
    }

    /// Fuses a land-vehicle constraint (not gated: a state that has drifted far from it is
    /// what it is for) and counts it.
    fn fuse_constraint<const M: usize>(
        &mut self,
        nav: NavState,
        z: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
    ) {
        let mut nav_mut = nav;
        match self.filter.update(&mut nav_mut, z, h, r, f64::INFINITY) {
            UpdateOutcome::Accepted { .. } => {
                self.counters.constraint_updates += 1;
                self.apply(nav_mut);
            }
            _ => self.counters.singular_updates += 1,
        }
    }

    /// Whether the state is one a land vehicle can be in: a diverged filter's numbers grow
    /// without bound long before they overflow to infinity, and are as useless.
    fn plausible(&self) -> bool {
        let p = self.filter.covariance();
        self.strapdown.state().vel_ned_mps.norm() < MAX_PLAUSIBLE_SPEED_MPS
            && (POS..POS + 3).all(|i| p[(i, i)] < MAX_PLAUSIBLE_POSITION_VAR_M2)
    }

    /// The reduced set's roll pseudo-measurement: the vehicle's roll is zero with
    /// [`NavigatorConfig::reduced_set_roll_sigma_rad`]. `H` by central differences of the roll
    /// of `(I + [δφ×])·Ĉ` (the truth for an error δφ, `Ĉ = (I − [φ×])·C`).
    fn roll_level_update(&mut self) {
        self.filter.flush();
        let nav = *self.strapdown.state();
        let c = nav.q_nav_from_body.to_rotation_matrix().into_inner();
        let body_from_vehicle = self.config.vehicle_from_body.matrix().transpose();
        let roll_of = |m: &Matrix3<f64>| {
            let nv = m * body_from_vehicle;
            nv[(2, 1)].atan2(nv[(2, 2)])
        };
        let roll = roll_of(&c);
        let eps = 1e-6;
        let mut h = SMatrix::<f64, 1, N>::zeros();
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = eps;
            let plus = (Matrix3::identity() + e.cross_matrix()) * c;
            let minus = (Matrix3::identity() - e.cross_matrix()) * c;
            h[(0, ATT + k)] = -wrap_pi(roll_of(&plus) - roll_of(&minus)) / (2.0 * eps);
        }
        let z = SVector::<f64, 1>::new(roll);
        let r = SMatrix::<f64, 1, 1>::new(self.config.reduced_set_roll_sigma_rad.powi(2));
        self.fuse_constraint(nav, &z, &h, &r);
    }

    /// At rest: zero velocity, and the gyros read only the Earth's rate (so what is left is
    /// their bias).
    fn zero_velocity_update(&mut self) {
        self.filter.flush();
        let nav = *self.strapdown.state();
        let mut h = SMatrix::<f64, 3, N>::zeros();
        h.fixed_view_mut::<3, 3>(0, VEL).fill_with_identity();
        let r = SMatrix::<f64, 3, 3>::from_diagonal_element(
            self.config.zero_velocity_sigma_mps.powi(2),
        );
        let mut nav_mut = nav;
        // Gated: a detector fooled by smooth cruising must not stop the vehicle.
        match self
            .filter
            .update(&mut nav_mut, &nav.vel_ned_mps, &h, &r, self.gate_3)
        {
            UpdateOutcome::Accepted { .. } => {
                self.counters.zero_velocity_updates += 1;
                self.apply(nav_mut);
            }
            UpdateOutcome::Rejected { .. } => {
                self.counters.zero_velocity_rejected += 1;
                return;
            }
            UpdateOutcome::Singular => {
                self.counters.singular_updates += 1;
                return;
            }
        }
        // One zero-rate update per detector window: the window's mean is what is measured,
        // and updates within one window would count the same samples again.
        if self.config.noise.gyro_bias == eskf::ErrorProcess::Fixed
            || self
                .filter_time_s
                .is_some_and(|t| t < self.next_zero_rate_s)
        {
            return;
        }
        self.next_zero_rate_s = self.filter_time_s.unwrap_or(0.0) + self.config.standstill.window_s;
        let nav = *self.strapdown.state();
        let earth_body = nav.q_nav_from_body.inverse() * earth::earth_rate_ned_radps(nav.lat_rad);
        // The mean corrected rate over the window: its residual is the bias still owed.
        let z = self.rate_stats.mean - earth_body;
        let mut h = SMatrix::<f64, 3, N>::zeros();
        h.fixed_view_mut::<3, 3>(0, GYRO_BIAS).fill_with_identity();
        let r =
            SMatrix::<f64, 3, 3>::from_diagonal_element(self.config.zero_rate_sigma_radps.powi(2));
        let mut nav_mut = nav;
        let bias_before = self.filter.sensor_errors().gyro_bias_radps;
        if let UpdateOutcome::Accepted { .. } =
            self.filter.update(&mut nav_mut, &z, &h, &r, f64::INFINITY)
        {
            self.counters.zero_rate_updates += 1;
            // The window's mean was taken with the old correction; shift it by what changed.
            self.rate_stats.mean -= self.filter.sensor_errors().gyro_bias_radps - bias_before;
            self.apply(nav_mut);
        }
    }

    /// A wheel-pulse odometer's speed along the vehicle's forward axis, m/s, at the filter's
    /// current instant (call between samples; it is applied to the delayed state).
    pub fn push_odometer_speed(&mut self, speed_mps: f64) {
        if self.phase != Phase::Navigating || !speed_mps.is_finite() {
            return;
        }
        self.filter.flush();
        let nav = *self.strapdown.state();
        let (v_vehicle, h_v, h_phi) = self.vehicle_velocity(&nav);
        let mut h = SMatrix::<f64, 1, N>::zeros();
        for k in 0..3 {
            h[(0, VEL + k)] = h_v[(0, k)];
            h[(0, ATT + k)] = h_phi[(0, k)];
        }
        let z = SVector::<f64, 1>::new(v_vehicle.x - speed_mps);
        let r = SMatrix::<f64, 1, 1>::new(self.config.odometer_speed_sigma_mps.powi(2));
        let mut nav_mut = nav;
        if let UpdateOutcome::Accepted { .. } =
            self.filter.update(&mut nav_mut, &z, &h, &r, self.gate_1)
        {
            self.counters.odometer_updates += 1;
            self.apply(nav_mut);
        }
    }

    /// Sets the heading from the GNSS course once moving fast enough, keeping roll and pitch.
    fn try_heading_from_gnss(&mut self, fix: &GnssSample, time_s: f64) {
        // A course while the IMU says the vehicle stands is a jump of the fix (multipath),
        // not motion.
        if self.standstill {
            return;
        }
        let Some(course) = self.course_from(fix) else {
            return;
        };
        let (course_rad, speed_mps, sigma_mps) = course;
        let nav = *self.strapdown.state();
        let (roll, pitch, _) = nav.roll_pitch_yaw_rad();
        let yaw = self.body_yaw_for_course(roll, pitch, course_rad);
        let heading_sigma = self
            .config
            .initial_heading_sigma_rad
            .max((sigma_mps / speed_mps).atan());
        let mut new_nav = nav;
        new_nav.q_nav_from_body = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        // Velocity along the new heading: at rest until now, it was near zero anyway.
        new_nav.vel_ned_mps = Vector3::new(
            speed_mps * course_rad.cos(),
            speed_mps * course_rad.sin(),
            nav.vel_ned_mps.z,
        );
        self.strapdown.set_state(new_nav);
        let mut p = *self.filter.covariance();
        set_uncorrelated(&mut p, ATT + 2, heading_sigma * heading_sigma);
        for i in VEL..VEL + 3 {
            let keep = p[(i, i)].max(self.config.initial_velocity_sigma_mps.powi(2));
            set_uncorrelated(&mut p, i, keep);
        }
        self.filter.set_covariance(p);
        self.phase = Phase::Navigating;
        self.predictor_dirty = true;
        self.filter_time_s = Some(time_s);
    }

    /// Course over ground, speed and velocity sigma from a fix (or from the previous fix's
    /// position when the receiver gives no velocity), when the speed suffices.
    fn course_from(&self, fix: &GnssSample) -> Option<(f64, f64, f64)> {
        let (vn, ve, sigma) = match (fix.velocity, self.previous_fix) {
            (Some(v), _) => (
                v.vel_ned_mps.x,
                v.vel_ned_mps.y,
                v.sigma_ned_mps
                    .map_or(self.config.gnss_velocity_sigma_mps, |s| s.x.max(s.y)),
            ),
            (None, Some((previous_s, p0))) => {
                let p1 = fix.position?;
                let dt = fix.time_s - previous_s;
                if !(dt > 0.0 && dt <= 2.0) {
                    return None;
                }
                let rm = earth::meridian_radius_m(p1.lat_rad) + p1.height_m;
                let rn = earth::transverse_radius_m(p1.lat_rad) + p1.height_m;
                let sigma_pos = p1
                    .sigma_ned_m
                    .map_or(self.config.gnss_position_sigma_m, |s| s.x.max(s.y));
                (
                    (p1.lat_rad - p0.lat_rad) * rm / dt,
                    wrap_pi(p1.lon_rad - p0.lon_rad) * rn * p1.lat_rad.cos() / dt,
                    std::f64::consts::SQRT_2 * sigma_pos / dt,
                )
            }
            (None, None) => return None,
        };
        let speed = vn.hypot(ve);
        (speed >= self.config.alignment_speed_mps && speed > 3.0 * sigma)
            .then(|| (ve.atan2(vn), speed, sigma))
    }

    /// The body yaw at which the vehicle's forward axis points along `course_rad`, given roll
    /// and pitch of the body.
    fn body_yaw_for_course(&self, roll: f64, pitch: f64, course_rad: f64) -> f64 {
        let forward_body = self.config.vehicle_from_body.inverse() * Vector3::x();
        let levelled = UnitQuaternion::from_euler_angles(roll, pitch, 0.0) * forward_body;
        wrap_pi(course_rad - levelled.y.atan2(levelled.x))
    }

    /// Alignment when the filter starts while the vehicle moves: two fixes apart, the mean
    /// specific force between them minus the vehicle's own acceleration gives roll and pitch,
    /// the course the heading.
    fn align_in_motion(&mut self, fix: &GnssSample, time_s: f64) {
        let velocity_ne = fix.velocity.map(|v| (v.vel_ned_mps.x, v.vel_ned_mps.y));
        let previous = self.motion.replace(MotionFix {
            time_s: fix.time_s,
            velocity_ne_mps: velocity_ne,
            force_sum: Vector3::zeros(),
            rate_sum: Vector3::zeros(),
            sum_s: 0.0,
        });
        let (Some(previous), Some(position)) = (previous, self.position) else {
            return;
        };
        if previous.sum_s <= 0.0 || self.standstill {
            return;
        }
        let Some((course_rad, speed, sigma)) = self.course_from(fix) else {
            return;
        };
        let dt = fix.time_s - previous.time_s;
        let speed_before = previous
            .velocity_ne_mps
            .map_or(speed, |(vn, ve)| vn.hypot(ve));
        let along_accel = if dt > 0.0 {
            (speed - speed_before) / dt
        } else {
            0.0
        };
        let f = previous.force_sum / previous.sum_s;
        let w = previous.rate_sum / previous.sum_s;
        // Vehicle acceleration in the body frame: along track, plus ω × v for the turn.
        let forward_body = self.config.vehicle_from_body.inverse() * Vector3::x();
        let v_body = forward_body * speed;
        let a_body = forward_body * along_accel + w.cross(&v_body);
        let g = f - a_body; // −(gravity in body) = the specific force of gravity
        let (roll, pitch) = if self.config.reduced_set {
            let gravity = earth::normal_gravity_mps2(position.lat_rad, position.height_m);
            (0.0, (g.x / gravity).clamp(-1.0, 1.0).asin())
        } else {
            ((-g.y).atan2(-g.z), g.x.atan2(g.y.hypot(g.z)))
        };
        let yaw = self.body_yaw_for_course(roll, pitch, course_rad);
        let heading_sigma = self
            .config
            .initial_heading_sigma_rad
            .max((sigma / speed).atan());
        let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let vel = Vector3::new(speed * course_rad.cos(), speed * course_rad.sin(), 0.0);
        // The fix is the antenna's position; the lever arm is applied from here on.
        self.start_navigation(time_s, &position, vel, q, Some(heading_sigma));
        self.last_gnss_fused_s = Some(fix.time_s);
    }

    fn apply(&mut self, nav: NavState) {
        self.strapdown.set_state(nav);
        self.predictor_dirty = true;
    }

    /// A receiver that has disagreed for too long is believed: position and velocity are
    /// reset to it with the initial uncertainty.
    fn reset_to_gnss(
        &mut self,
        position: &GnssPosition,
        velocity: Option<&GnssVelocity>,
        time_s: f64,
    ) {
        let mut nav = *self.strapdown.state();
        let lever = nav.q_nav_from_body * self.config.lever_arm_body_m;
        let rm_h = earth::meridian_radius_m(position.lat_rad) + position.height_m;
        let rn_h = earth::transverse_radius_m(position.lat_rad) + position.height_m;
        nav.lat_rad = position.lat_rad - lever.x / rm_h;
        nav.lon_rad = position.lon_rad - lever.y / (rn_h * position.lat_rad.cos());
        nav.height_m = position.height_m + lever.z;
        let mut attitude_reset = false;
        if let Some(v) = velocity {
            nav.vel_ned_mps.x = v.vel_ned_mps.x;
            nav.vel_ned_mps.y = v.vel_ned_mps.y;
            if v.has_down {
                nav.vel_ned_mps.z = v.vel_ned_mps.z;
            }
            // A solution that drifted this far has most likely lost its attitude too: the
            // heading comes back from the course, and with the reduced set (whose tilt nothing
            // but its gyros kept) roll and pitch from level.
            let speed_mps = v.vel_ned_mps.x.hypot(v.vel_ned_mps.y);
            if speed_mps >= self.config.alignment_speed_mps {
                let (mut roll, mut pitch, _) = nav.roll_pitch_yaw_rad();
                if self.config.reduced_set {
                    (roll, pitch) = (0.0, 0.0);
                }
                let course = v.vel_ned_mps.y.atan2(v.vel_ned_mps.x);
                let yaw = self.body_yaw_for_course(roll, pitch, course);
                nav.q_nav_from_body = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
                attitude_reset = true;
            }
        }
        let mut p = *self.filter.covariance();
        let initial = self.initial_covariance(Some(self.config.initial_heading_sigma_rad));
        let last = if attitude_reset { ATT + 3 } else { VEL + 3 };
        for i in POS..last {
            set_uncorrelated(&mut p, i, initial[(i, i)]);
        }
        self.filter.set_covariance(p);
        self.apply(nav);
        self.gnss_rejected_since_s = None;
        self.counters.filter_resets += 1;
        self.reset_until_s = time_s + DEGRADED_HOLD_S;
    }

    /// Something was not finite: back to the last good state with the initial covariance.
    fn nan_reset(&mut self, time_s: f64) {
        self.counters.nan_guard_trips += 1;
        self.counters.filter_resets += 1;
        let (nav, sensor) = self.last_good;
        self.strapdown = Strapdown::new(nav);
        self.filter.set_sensor_errors(sensor);
        let heading =
            (self.phase == Phase::Navigating).then_some(self.config.initial_heading_sigma_rad);
        self.filter.set_covariance(self.initial_covariance(heading));
        self.filter_time_s = Some(time_s);
        self.reset_until_s = time_s + DEGRADED_HOLD_S;
        self.predictor_dirty = true;
    }

    /// A gap in the samples: the filter does not predict across it; it restarts the sample
    /// history and the position, velocity and attitude uncertainty.
    fn time_fault(&mut self, time_s: f64) {
        self.counters.time_gaps += 1;
        self.strapdown.reset_history();
        if self.phase != Phase::Unaligned {
            let heading =
                (self.phase == Phase::Navigating).then_some(self.config.initial_heading_sigma_rad);
            let initial = self.initial_covariance(heading);
            let mut p = *self.filter.covariance();
            for i in POS..ATT + 3 {
                let variance = initial[(i, i)].max(p[(i, i)]);
                set_uncorrelated(&mut p, i, variance);
            }
            self.filter.set_covariance(p);
        }
        self.rate_stats = RunningStats::default();
        self.force_stats = RunningStats::default();
        self.standstill = false;
        self.filter_time_s = Some(time_s);
        self.degraded_until_s = time_s + DEGRADED_HOLD_S;
        self.predictor_dirty = true;
    }
}

/// Extra attitude and velocity variance of a step with saturated axes: the true value lies
/// beyond the rail by an unknown amount, taken as up to the rail value itself.
fn saturation_variance(mask: u8, rate: &Vector3<f64>, force: &Vector3<f64>, dt: f64) -> (f64, f64) {
    let mut extra = (0.0, 0.0);
    for k in 0..3 {
        if mask & (1 << k) != 0 {
            extra.0 += (rate[k] * dt).powi(2);
        }
        if mask & (1 << (k + 3)) != 0 {
            extra.1 += (force[k] * dt).powi(2);
        }
    }
    extra
}

/// Gives state `i` the variance `variance` and no correlation with the others.
fn set_uncorrelated(p: &mut Covariance, i: usize, variance: f64) {
    p.row_mut(i).fill(0.0);
    p.column_mut(i).fill(0.0);
    p[(i, i)] = variance;
}

/// An angle wrapped into (−π, π].
pub fn wrap_pi(angle: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let wrapped = angle - two_pi * (angle / two_pi).round();
    if wrapped <= -std::f64::consts::PI {
        wrapped + two_pi
    } else {
        wrapped
    }
}
