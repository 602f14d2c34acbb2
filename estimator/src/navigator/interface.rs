//! What goes into the navigator and comes out of it: IMU samples and GNSS fixes, the
//! solution with its status bits, the counters, and the state saved across restarts.

use nalgebra::{SMatrix, Vector3};

use crate::eskf::SensorErrors;
use crate::strapdown::NavState;

/// Status bits of a [`Solution`].
pub mod status {
    /// Roll and pitch have been levelled.
    pub const ALIGNED: u32 = 1 << 0;
    /// Heading has been set (GNSS course, motion, or a saved state).
    pub const HEADING_VALID: u32 = 1 << 1;
    /// A position is known.
    pub const POSITION_VALID: u32 = 1 << 2;
    /// A GNSS position was fused (or reset to) within the last
    /// [`crate::navigator::NavigatorConfig::gnss_timeout_s`]; a fused velocity alone does not count.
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
    /// Times the receiver's errors were found whiter than configured
    /// (`gnss_position_white_fraction` raised).
    pub gnss_noise_adaptations: u64,
    /// Odometer updates fused.
    pub odometer_updates: u64,
    /// Odometer updates rejected by the gate (slip, a wrong scale).
    pub odometer_rejected: u64,
    /// Odometer speeds refused: late, out of order, absurd, no odometer configured, or pushed
    /// out of a full queue.
    pub odometer_dropped: u64,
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
    /// Recoveries: position and velocity reset to GNSS fixes that agreed with each other
    /// while the filter rejected them.
    pub gnss_recoveries: u64,
    /// Alignments started again from scratch (recoveries that did not hold, or the NaN
    /// guard tripping twice in a row).
    pub realignments: u64,
    /// Covariance widenings on persistently too large innovations.
    pub covariance_inflations: u64,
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
    /// Time since the last GNSS position fused or reset to (since the start when none was), s: a
    /// velocity fused while the positions are rejected does not count.
    pub dead_reckoning_s: f64,
    /// [`status`] bits.
    pub status: u32,
}
