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

use nalgebra::{Rotation3, UnitQuaternion, Vector3};

use crate::chi2;
use crate::eskf::{
    ACCEL_BIAS, ACCEL_SCALE, ATT, Covariance, ErrorStateFilter, MOUNT, N, ODOMETER_SCALE,
    SensorErrors,
};
use crate::odometer::OdometerSample;
use crate::standstill::{GroundVelocity, PositionTrack, StandstillDetector};
use crate::strapdown::{NavState, Strapdown};

mod aiding;
mod alignment;
mod config;
mod interface;
mod propagation;
mod recovery;
mod solution;

pub use config::{NavigatorConfig, OdometerConfig, StandstillConfig};
pub use interface::*;
use recovery::{NisMonitor, Rejections};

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

#[derive(Debug, Clone, Copy)]
struct Prepared {
    time_s: f64,
    dt_s: f64,
    /// Raw (uncorrected) increments over the interval ending at the sample.
    dtheta_rad: Vector3<f64>,
    dvel_mps: Vector3<f64>,
    saturated_mask: u8,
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
    /// The part of a fix's sigma taken as white.
    white_fraction: aiding::WhiteFraction,
    /// Odometer speeds waiting for the filter to reach their time, oldest first.
    odometer_queue: VecDeque<OdometerSample>,
    /// Time of the newest sample accepted, and of the newest processed by the filter.
    newest_time_s: Option<f64>,
    filter_time_s: Option<f64>,
    /// The last raw rates (for rate-form inputs: the sample before), to form increments.
    last_rates: Option<(Vector3<f64>, Vector3<f64>)>,
    position: Option<GnssPosition>,
    detector: StandstillDetector,
    standstill: bool,
    /// Recent fixes' positions: speed and course for receivers that give no velocity.
    track: PositionTrack,
    /// The newest GNSS ground velocity (the receiver's, or the track's).
    ground_velocity: Option<GroundVelocity>,
    motion: Option<MotionFix>,
    /// Heading candidates from the course that agree with each other so far: their count,
    /// and the newest one's course (rad) and time (s).
    course_streak: (u32, f64, f64),
    /// Turn about the local vertical since the newest course candidate, rad (from the
    /// corrected gyros, once levelled).
    yaw_since_course_rad: f64,
    /// Whether a zero-rate update has measured the gyro offsets yet.
    zero_rate_seen: bool,
    /// Position fixes rejected in a row, for the recovery (see [`recovery`]).
    rejections: Rejections,
    /// Consistency of the GNSS position innovations.
    nis: NisMonitor,
    /// Whether the position is one a fix has confirmed since the last restore: after the NaN
    /// guard put the last good state back, it is not.
    position_confirmed: bool,
    /// Time the strapdown state is valid for, s: a solution at another time is one whose
    /// state has not advanced with its inputs.
    nav_time_s: f64,
    /// NaN-guard trips recently: count and time of the first.
    recent_nan_resets: (u32, f64),
    /// Recoveries recently: count and time of the first.
    recent_recoveries: (u32, f64),
    next_constraint_s: f64,
    next_roll_level_s: f64,
    next_zero_rate_s: f64,
    /// Time of the last position fix fused (or reset to), s: a velocity fused meanwhile does
    /// not end an outage of position.
    last_position_fused_s: Option<f64>,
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
        // With the reduced set the constraint is what holds the attitude (no lateral
        // accelerometer), so the mounting stays as installed there (estimated, the joint
        // filter's heading error on the paper's set went from 13 to 42 degrees).
        if config.mounting_sigma_rad == 0.0 || config.reduced_set {
            filter.freeze(MOUNT);
            filter.freeze(MOUNT + 1);
        }
        if config.odometer.is_none() {
            filter.freeze(ODOMETER_SCALE);
        }
        let white_fraction = aiding::WhiteFraction::new(config.gnss_position_white_fraction);
        let (_, bias_sigma) = white_fraction.split(&Vector3::repeat(config.gnss_position_sigma_m));
        filter.set_gnss_bias_model(config.gnss_position_correlation_s, bias_sigma);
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
            // As many speeds as the horizon holds windows, and room (a window below a
            // hundredth of the horizon has its oldest speeds dropped, counted).
            white_fraction,
            odometer_queue: VecDeque::with_capacity(config.odometer.map_or(0, |o| {
                ((config.fixed_delay_horizon_s / o.window_s).ceil() as usize).min(100) + 4
            })),
            newest_time_s: None,
            filter_time_s: None,
            last_rates: None,
            position: None,
            detector: StandstillDetector::new(config.standstill),
            standstill: false,
            track: PositionTrack::default(),
            ground_velocity: None,
            motion: None,
            course_streak: (0, 0.0, f64::NEG_INFINITY),
            yaw_since_course_rad: 0.0,
            zero_rate_seen: false,
            rejections: Rejections::default(),
            nis: NisMonitor::default(),
            position_confirmed: false,
            nav_time_s: f64::NAN,
            recent_nan_resets: (0, f64::NEG_INFINITY),
            recent_recoveries: (0, f64::NEG_INFINITY),
            next_constraint_s: f64::NEG_INFINITY,
            next_roll_level_s: f64::NEG_INFINITY,
            next_zero_rate_s: f64::NEG_INFINITY,
            last_position_fused_s: None,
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

    /// The vehicle-from-body rotation as estimated: the installation's, turned by the mounting
    /// error found so far (`R(−μ)·C_v^b`).
    pub fn vehicle_from_body(&self) -> Rotation3<f64> {
        Rotation3::new(-self.filter.sensor_errors().mounting_rad) * self.config.vehicle_from_body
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

    /// Queues an odometer speed for fusion at its time of validity. Refused (counted) without
    /// an odometer in the configuration, when the filter has passed its time, or out of
    /// order; the oldest goes when the queue is full.
    pub fn push_odometer(&mut self, sample: OdometerSample) {
        let late = self.filter_time_s.is_some_and(|t| sample.time_s < t);
        let out_of_order = self
            .odometer_queue
            .back()
            .is_some_and(|newest| sample.time_s <= newest.time_s);
        if self.config.odometer.is_none()
            || late
            || out_of_order
            || !(sample.time_s.is_finite()
                && sample.speed_mps.is_finite()
                && sample.speed_mps >= 0.0
                && sample.sigma_mps.is_finite()
                && sample.sigma_mps > 0.0)
        {
            self.counters.odometer_dropped += 1;
            return;
        }
        if self.odometer_queue.len() == self.odometer_queue.capacity() {
            self.odometer_queue.pop_front();
            self.counters.odometer_dropped += 1;
        }
        self.odometer_queue.push_back(sample);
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
                self.advance(&oldest);
            }
        }
        self.imu_queue.push_back(prepared);
        let horizon = self.config.fixed_delay_horizon_s;
        while let Some(front) = self.imu_queue.front().copied() {
            if front.time_s > prepared.time_s - horizon {
                break;
            }
            self.imu_queue.pop_front();
            self.advance(&front);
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
}

/// The heading's covariance once it is set from the course: the body's yaw is the course plus
/// the mounting's yaw as estimated, so its error is the course's plus the mounting's yaw still
/// owed (`φ_D = δμ_yaw + e`, from `Ĉ_b^n = (I − [φ×])·C_b^n` and `C_v^b = (I − [δμ×])·Ĉ_v^b`):
/// the heading row is the mounting yaw's, and its variance the mounting yaw's plus
/// `course_variance`. With the mounting held it is `course_variance` alone. When the
/// constraint later finds the mounting, the heading moves with it.
fn heading_from_course(p: &mut Covariance, course_variance: f64) {
    let (h, m) = (ATT + 2, MOUNT + 1);
    let mount_var = p[(m, m)];
    if mount_var <= 0.0 {
        set_uncorrelated(p, h, course_variance);
        return;
    }
    for j in 0..N {
        if j != h {
            let c = p[(m, j)];
            p[(h, j)] = c;
            p[(j, h)] = c;
        }
    }
    p[(h, h)] = mount_var + course_variance;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eskf::{GYRO_BIAS, VEL};

    #[test]
    fn a_heading_from_the_course_carries_the_mountings_yaw() {
        let mut p = Covariance::from_diagonal_element(1e-4);
        let (h, m) = (ATT + 2, MOUNT + 1);
        p[(m, GYRO_BIAS)] = 2e-5;
        p[(GYRO_BIAS, m)] = 2e-5;
        p[(h, VEL)] = 3e-5;
        p[(VEL, h)] = 3e-5;
        heading_from_course(&mut p, 4e-4);
        assert_eq!(p[(h, h)], 1e-4 + 4e-4);
        assert_eq!(p[(h, m)], 1e-4);
        assert_eq!(p[(m, h)], 1e-4);
        // The mounting's correlations become the heading's; its old ones are gone.
        assert_eq!(p[(h, GYRO_BIAS)], 2e-5);
        assert_eq!(p[(h, VEL)], 0.0);
        assert_eq!(p, p.transpose());
        // With the mounting held, the course's variance alone.
        let mut held = Covariance::from_diagonal_element(1e-4);
        held[(m, m)] = 0.0;
        heading_from_course(&mut held, 4e-4);
        assert_eq!(held[(h, h)], 4e-4);
        assert_eq!(held[(h, m)], 0.0);
    }
}
