//! Recovery: what the filter does when it finds itself wrong.
//!
//! - **Consistent fixes rejected.** When position fixes are rejected while they agree with
//!   each other (their innovations differ by no more than their own noise and the filter's
//!   drift between them), the filter is wrong, not the receiver: position and velocity are
//!   reset to the fixes at once, attitude and sensor-error uncertainty widened, and it is
//!   counted ([`NavigatorCounters::gnss_recoveries`]). Three such fixes are needed in normal
//!   driving, two after an outage (the first consistent fixes after it). A filter that keeps
//!   needing recoveries re-aligns from scratch ([`NavigatorCounters::realignments`]).
//! - **Innovations persistently too large.** The normalised innovation squared of the
//!   position fixes, averaged over a few fixes, should be near 1 per degree of freedom; far
//!   above it the covariance is too small (a prior that excluded the truth, the commonest
//!   configuration mistake), and it is widened ([`NavigatorCounters::covariance_inflations`]),
//!   never beyond the initial uncertainty.
//! - **Not finite, or not plausible.** The NaN guard puts the last good state back; the
//!   position is then not claimed valid until a fix confirms it; a second trip within
//!   [`NAN_REPEAT_S`] re-aligns instead (restoring the same state again would freeze the
//!   output).
//! - **Time faults** restart the sample history and widen the uncertainty.
//!
//! [`NavigatorCounters::gnss_recoveries`]: super::NavigatorCounters::gnss_recoveries
//! [`NavigatorCounters::realignments`]: super::NavigatorCounters::realignments
//! [`NavigatorCounters::covariance_inflations`]: super::NavigatorCounters::covariance_inflations

use nalgebra::{UnitQuaternion, Vector3};

use super::{
    DEGRADED_HOLD_S, GnssPosition, GnssVelocity, MAX_PLAUSIBLE_POSITION_VAR_M2,
    MAX_PLAUSIBLE_SPEED_MPS, Navigator, Phase, heading_from_course, set_uncorrelated, wrap_pi,
};
use crate::earth;
use crate::eskf::{ATT, GYRO_BIAS, N, POS, SensorErrors, VEL};
use crate::standstill::GroundVelocity;
use crate::strapdown::Strapdown;

/// Rejected fixes remembered.
const REJECTIONS: usize = 3;
/// The filter's own drift between two fixes allowed for in their agreement, m/s.
const DRIFT_ALLOWANCE_MPS: f64 = 3.0;
/// Rejections that began with a receiver's jump reset the filter only after this many times
/// `gnss_reject_reset_s` (multipath lasts seconds; a filter truly wrong for that long has
/// drifted into plausibility by then).
const JUMP_PERSIST_FACTOR: f64 = 4.0;
/// After this long without a fused fix, the first two consistent fixes suffice, s.
pub(super) const OUTAGE_S: f64 = 5.0;
/// Recoveries within [`RECOVERY_WINDOW_S`] after which the filter re-aligns.
const RECOVERIES_TO_REALIGN: u32 = 3;
/// See [`RECOVERIES_TO_REALIGN`], s.
const RECOVERY_WINDOW_S: f64 = 30.0;
/// Smoothing of the innovation monitor: weight of each new fix.
const NIS_WEIGHT: f64 = 0.2;
/// Mean NIS per degree of freedom beyond which the covariance is widened.
const NIS_LIMIT: f64 = 4.0;
/// Fixes between two widenings, so that each can take effect.
const NIS_SPACING: u32 = 5;
/// A second NaN-guard trip within this long re-aligns, s.
pub(super) const NAN_REPEAT_S: f64 = 10.0;
/// Heights a land vehicle navigates at, m.
const PLAUSIBLE_HEIGHT_M: (f64, f64) = (-1_000.0, 10_000.0);
/// Sensor errors beyond these are a diverged filter: gyro bias rad/s (20 °/s), accelerometer
/// bias m/s², scale factors.
const PLAUSIBLE_SENSOR: [f64; 3] = [0.35, 5.0, 0.5];

/// The filter's own error acceleration allowed for when three fixes must lie on a line, m/s²:
/// after a long outage a heading 15° off in a 0.5 g turn, or a tilt of 15°. Over three fixes
/// at 1 Hz it moves the middle one by 1.25 m, far less than a receiver's jumps.
const ERROR_ACCEL_ALLOWANCE_MPS2: f64 = 2.5;

/// One rejected position fix.
#[derive(Debug, Clone, Copy, Default)]
struct Rejected {
    time_s: f64,
    /// Innovation (estimate minus fix), NED, m.
    z: Vector3<f64>,
    /// The fix's horizontal sigma, m.
    sigma_m: f64,
    /// How fast the filter's error may grow by its own account: [`DRIFT_ALLOWANCE_MPS`] plus
    /// three of its horizontal velocity sigmas, m/s.
    drift_mps: f64,
    /// The fix's latitude and longitude, rad.
    lat_lon_rad: (f64, f64),
    /// The receiver's horizontal velocity with its sigma, when it gave one, m/s.
    velocity_ne_mps: Option<(f64, f64, f64)>,
}

impl Rejected {
    /// Whether the receiver agrees with itself between `self` and the later `next`: the
    /// position moved by the mean of its two velocities times the time between, within the
    /// `gate` of the positions' and the velocities' noise (and half the allowance for an
    /// acceleration between them). A filter far off after an outage says nothing about that;
    /// a receiver's jump shows as a move its Doppler velocity does not make.
    fn receiver_agrees(&self, next: &Rejected, gate: f64) -> bool {
        let (Some(v1), Some(v2)) = (self.velocity_ne_mps, next.velocity_ne_mps) else {
            return false;
        };
        let dt_s = next.time_s - self.time_s;
        if !(dt_s > 0.0 && dt_s <= OUTAGE_S) {
            return false;
        }
        let r_m = earth::meridian_radius_m(self.lat_lon_rad.0);
        let moved_n = (next.lat_lon_rad.0 - self.lat_lon_rad.0) * r_m;
        let moved_e = wrap_pi(next.lat_lon_rad.1 - self.lat_lon_rad.1)
            * earth::transverse_radius_m(self.lat_lon_rad.0)
            * self.lat_lon_rad.0.cos();
        let off_m = (moved_n - 0.5 * (v1.0 + v2.0) * dt_s)
            .hypot(moved_e - 0.5 * (v1.1 + v2.1) * dt_s)
            - 0.5 * ERROR_ACCEL_ALLOWANCE_MPS2 * dt_s * dt_s;
        let var = self.sigma_m.powi(2)
            + next.sigma_m.powi(2)
            + (0.5 * dt_s).powi(2) * (v1.2.powi(2) + v2.2.powi(2));
        off_m.max(0.0).powi(2) <= gate * var
    }
}

/// Position fixes rejected in a row.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Rejections {
    items: [Rejected; REJECTIONS],
    len: usize,
    /// Whether the first of them was off by no more than the filter could have drifted since
    /// the last fix it fused. When not, the receiver jumped (multipath): a filter that fused a
    /// fix a second ago cannot be 50 m wrong now, however well the jumped fixes agree.
    onset_plausible: bool,
}

impl Rejections {
    /// Forgets them (a fix was fused, or the filter was reset).
    pub(super) fn clear(&mut self) {
        self.len = 0;
    }

    fn push(&mut self, item: Rejected, drift_allowance_m: f64) {
        // Rejections on both sides of an outage are two streaks: whether the new one began
        // with a jump is judged afresh.
        if self.len > 0 && item.time_s - self.items[self.len - 1].time_s >= OUTAGE_S {
            self.clear();
        }
        if self.len == 0 {
            self.onset_plausible = item.z.xy().norm() <= 4.0 * item.sigma_m + drift_allowance_m;
        }
        if self.len == REJECTIONS {
            self.items.copy_within(1.., 0);
            self.len -= 1;
        }
        self.items[self.len] = item;
        self.len += 1;
    }

    /// Whether the last `n` rejected fixes agree with each other within the 2-degree-of-freedom
    /// `gate` of their noise. Two agree when the receiver agrees with itself
    /// ([`Rejected::receiver_agrees`]), or when their horizontal innovations differ by no more
    /// than the filter may have drifted between them (its velocity error, by its own sigma);
    /// three or more when each inner one lies on the line through its neighbours, allowing
    /// for an error acceleration of [`ERROR_ACCEL_ALLOWANCE_MPS2`]: a filter with a wrong
    /// velocity, however wrong, drifts along a line, a receiver's jumps do not.
    fn consistent(&self, n: usize, gate: f64) -> bool {
        if n < 2 || self.len < n || !self.onset_plausible {
            return false;
        }
        let recent = &self.items[self.len - n..self.len];
        if n == 2 {
            let (a, b) = (&recent[0], &recent[1]);
            if a.receiver_agrees(b, gate) {
                return true;
            }
            let apart_m = (a.z - b.z).xy().norm()
                - a.drift_mps.max(b.drift_mps) * (b.time_s - a.time_s).abs();
            return apart_m.max(0.0).powi(2) <= gate * (a.sigma_m.powi(2) + b.sigma_m.powi(2));
        }
        recent.windows(3).all(|w| {
            let (a, b, c) = (&w[0], &w[1], &w[2]);
            let span_s = c.time_s - a.time_s;
            if span_s <= 0.0 {
                return false;
            }
            // b's innovation against the line through a's and c's, and its variance.
            let f = (b.time_s - a.time_s) / span_s;
            let off_m = (b.z - (a.z + (c.z - a.z) * f)).xy().norm()
                - 0.5 * ERROR_ACCEL_ALLOWANCE_MPS2 * (b.time_s - a.time_s) * (c.time_s - b.time_s);
            let var = b.sigma_m.powi(2) + ((1.0 - f) * a.sigma_m).powi(2) + (f * c.sigma_m).powi(2);
            off_m.max(0.0).powi(2) <= gate * var
        })
    }
}

/// Running mean of the position innovations' NIS per degree of freedom.
#[derive(Debug, Clone, Copy)]
pub(super) struct NisMonitor {
    mean: f64,
    since_widening: u32,
}

impl Default for NisMonitor {
    fn default() -> Self {
        Self {
            mean: 1.0,
            since_widening: 0,
        }
    }
}

impl NisMonitor {
    /// Adds one fix's NIS over `dof` degrees of freedom; true when the covariance should be
    /// widened now.
    fn push(&mut self, nis: f64, dof: f64) -> bool {
        // One wild fix (multipath) must not widen by itself: each is clipped at 3× the limit.
        let x = (nis / dof).min(3.0 * NIS_LIMIT);
        self.mean += NIS_WEIGHT * (x - self.mean);
        self.since_widening += 1;
        if self.mean > NIS_LIMIT && self.since_widening >= NIS_SPACING {
            self.since_widening = 0;
            self.mean = 1.0;
            return true;
        }
        false
    }
}

impl Navigator {
    /// Whether the state is one a land vehicle can be in: a diverged filter's numbers grow
    /// without bound long before they overflow to infinity, and are as useless.
    pub(super) fn plausible(&self) -> bool {
        let p = self.filter.covariance();
        let nav = self.strapdown.state();
        let s = self.filter.sensor_errors();
        nav.vel_ned_mps.norm() < MAX_PLAUSIBLE_SPEED_MPS
            && (PLAUSIBLE_HEIGHT_M.0..PLAUSIBLE_HEIGHT_M.1).contains(&nav.height_m)
            && (POS..POS + 3).all(|i| p[(i, i)] < MAX_PLAUSIBLE_POSITION_VAR_M2)
            && s.gyro_bias_radps.amax() < PLAUSIBLE_SENSOR[0]
            && s.accel_bias_mps2.amax() < PLAUSIBLE_SENSOR[1]
            && s.gyro_scale.amax().max(s.accel_scale.amax()) < PLAUSIBLE_SENSOR[2]
    }

    /// Watches one position innovation: `nis` over 3 degrees of freedom, whether it was
    /// accepted, its horizontal innovation and sigma; recovers (resets to the fix, or
    /// re-aligns) when the rejected fixes say the filter is wrong.
    pub(super) fn watch_position_innovation(
        &mut self,
        nis: f64,
        accepted: bool,
        (time_s, z, sigma_m): (f64, Vector3<f64>, f64),
        position: &GnssPosition,
        velocity: Option<&GnssVelocity>,
    ) {
        if self.nis.push(nis, 3.0) {
            self.widen_covariance(2.0);
            self.counters.covariance_inflations += 1;
        }
        if accepted {
            self.rejections.clear();
            self.last_position_fused_s = Some(time_s);
            return;
        }
        let since_fused_s = self
            .last_position_fused_s
            .map_or(f64::INFINITY, |t| time_s - t);
        let p = self.filter.covariance();
        let velocity_sigma = (p[(VEL, VEL)] + p[(VEL + 1, VEL + 1)]).max(0.0).sqrt();
        let drift_mps = DRIFT_ALLOWANCE_MPS + 3.0 * velocity_sigma;
        // How far the filter may have drifted since its last fix; after an outage any
        // distance (a filter that claimed too small a drift is exactly the one to recover).
        let after_outage = since_fused_s >= OUTAGE_S;
        let drift_m = if after_outage {
            f64::INFINITY
        } else {
            drift_mps * since_fused_s
                + 3.0 * (p[(POS, POS)] + p[(POS + 1, POS + 1)]).max(0.0).sqrt()
        };
        let rejected = Rejected {
            time_s,
            z,
            sigma_m,
            drift_mps,
            lat_lon_rad: (position.lat_rad, position.lon_rad),
            velocity_ne_mps: velocity.map(|v| {
                let sigma = v
                    .sigma_ned_mps
                    .map_or(self.config.gnss_velocity_sigma_mps, |s| s.x.max(s.y));
                (v.vel_ned_mps.x, v.vel_ned_mps.y, sigma)
            }),
        };
        self.rejections.push(rejected, drift_m);
        // After an outage the first two that agree suffice, or three on a line; otherwise
        // three on a line.
        let agree = (after_outage && self.rejections.consistent(2, self.gate_2))
            || self.rejections.consistent(REJECTIONS, self.gate_2);
        // Rejections that persist reset too, but a streak that began with a jump (the filter
        // fused a fix just before and cannot have drifted that far) is the receiver's
        // multipath: it resets only if it lasts JUMP_PERSIST_FACTOR times as long.
        let reset_after_s = if self.rejections.onset_plausible {
            self.config.gnss_reject_reset_s
        } else {
            JUMP_PERSIST_FACTOR * self.config.gnss_reject_reset_s
        };
        let persisting = self
            .gnss_rejected_since_s
            .is_some_and(|since| time_s - since >= reset_after_s);
        if !(agree || persisting) {
            return;
        }
        let (count, first_s) = self.recent_recoveries;
        self.recent_recoveries = if time_s - first_s <= RECOVERY_WINDOW_S {
            (count + 1, first_s)
        } else {
            (1, time_s)
        };
        if self.recent_recoveries.0 >= RECOVERIES_TO_REALIGN {
            self.recent_recoveries = (0, f64::NEG_INFINITY);
            self.realign(time_s, Some(*position));
            return;
        }
        self.reset_to_gnss(position, velocity, time_s);
    }

    /// Multiplies the position, velocity, attitude and sensor-error variances by `factor`,
    /// each kept at most at its initial value (and never made smaller).
    pub(super) fn widen_covariance(&mut self, factor: f64) {
        let heading =
            (self.phase == Phase::Navigating).then_some(self.config.initial_heading_sigma_rad);
        let initial = self.initial_covariance(heading);
        let mut p = *self.filter.covariance();
        for i in 0..N {
            let widened = (p[(i, i)] * factor).min(initial[(i, i)]);
            if widened > p[(i, i)] && p[(i, i)] > 0.0 {
                let scale = (widened / p[(i, i)]).sqrt();
                for j in 0..N {
                    p[(i, j)] *= scale;
                    p[(j, i)] *= scale;
                }
            }
        }
        self.filter.set_covariance(p);
    }

    /// The filter was wrong and the receiver right: position and velocity are reset to the
    /// fix (velocity from the receiver, or from the line through the recent fixes), the
    /// heading re-set from the course when moving fast enough, and the attitude and
    /// sensor-error uncertainty widened.
    pub(super) fn reset_to_gnss(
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
        let ground = match velocity {
            Some(v) => {
                if v.has_down {
                    nav.vel_ned_mps.z = v.vel_ned_mps.z;
                }
                Some(GroundVelocity {
                    time_s,
                    vel_ne_mps: (v.vel_ned_mps.x, v.vel_ned_mps.y),
                    sigma_mps: v
                        .sigma_ned_mps
                        .map_or(self.config.gnss_velocity_sigma_mps, |s| s.x.max(s.y)),
                })
            }
            // The line through as many of the recent fixes as there are (after an outage, the
            // two or three since).
            None => (2..=REJECTIONS + 2)
                .rev()
                .find_map(|n| self.track.velocity(n)),
        };
        let mut velocity_var = self.config.initial_velocity_sigma_mps.powi(2);
        let mut heading_reset = false;
        if let Some(g) = ground {
            nav.vel_ned_mps.x = g.vel_ne_mps.0;
            nav.vel_ned_mps.y = g.vel_ne_mps.1;
            velocity_var = velocity_var.max(g.sigma_mps * g.sigma_mps);
            // A solution that drifted this far has most likely lost its heading too: it comes
            // back from the course, and with the reduced set (whose tilt nothing but its
            // gyros kept) roll and pitch from level.
            let speed_mps = g.speed_mps();
            if speed_mps >= self.config.alignment_speed_mps && speed_mps > 4.0 * g.sigma_mps {
                let (mut roll, mut pitch, _) = nav.roll_pitch_yaw_rad();
                if self.config.reduced_set {
                    (roll, pitch) = (0.0, 0.0);
                }
                let yaw = self.body_yaw_for_course(roll, pitch, g.course_rad());
                nav.q_nav_from_body = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
                heading_reset = true;
            }
        }
        let mut p = *self.filter.covariance();
        let heading_sigma = self.config.initial_heading_sigma_rad;
        let initial = self.initial_covariance(Some(heading_sigma));
        let sigma = position
            .sigma_ned_m
            .unwrap_or_else(|| Vector3::repeat(self.config.gnss_position_sigma_m));
        for k in 0..3 {
            set_uncorrelated(&mut p, POS + k, sigma[k] * sigma[k]);
            set_uncorrelated(&mut p, VEL + k, velocity_var);
        }
        // Tilt back to its levelled uncertainty, the heading to the course's (or wider, when
        // it was kept); the sensor errors' uncertainty widened towards their priors.
        for k in 0..2 {
            let i = ATT + k;
            let tilt_var = p[(i, i)].max(initial[(i, i)]);
            set_uncorrelated(&mut p, i, tilt_var);
        }
        let heading_var = if heading_reset {
            initial[(ATT + 2, ATT + 2)]
        } else {
            p[(ATT + 2, ATT + 2)].max(4.0 * initial[(ATT + 2, ATT + 2)])
        };
        set_uncorrelated(&mut p, ATT + 2, heading_var);
        for i in GYRO_BIAS..N {
            let widened = (4.0 * p[(i, i)]).min(initial[(i, i)]).max(p[(i, i)]);
            set_uncorrelated(&mut p, i, widened);
        }
        if heading_reset {
            heading_from_course(&mut p, heading_var);
        }
        self.filter.set_covariance(p);
        // The fix is taken as the truth: whatever bias of the receiver's was estimated is in
        // the position now (its uncertainty was widened above).
        self.filter.forget_gnss_bias();
        self.apply(nav);
        self.nav_time_s = self.filter_time_s.unwrap_or(time_s);
        self.gnss_rejected_since_s = None;
        self.rejections.clear();
        self.position_confirmed = true;
        // The solution now stands on this fix: it is GNSS-aided from here (with RESET set).
        self.last_position_fused_s = Some(time_s);
        self.counters.filter_resets += 1;
        self.counters.gnss_recoveries += 1;
        self.reset_until_s = time_s + DEGRADED_HOLD_S;
    }

    /// Starts again from nothing but the position (`position`, or the next fix): the filter
    /// is levelled again at rest or aligned in motion. The sensor errors learnt so far are
    /// kept when plausible.
    pub(super) fn realign(&mut self, time_s: f64, position: Option<GnssPosition>) {
        self.counters.realignments += 1;
        self.counters.filter_resets += 1;
        self.phase = Phase::Unaligned;
        if !self.sensor_errors_plausible() {
            self.filter.set_sensor_errors(SensorErrors::default());
        }
        self.strapdown.reset_history();
        self.position = position;
        self.position_confirmed = false;
        self.motion = None;
        self.course_streak.0 = 0;
        self.rejections.clear();
        self.gnss_rejected_since_s = None;
        self.last_position_fused_s = None;
        self.track.clear();
        self.detector.restart();
        self.standstill = false;
        self.reset_until_s = time_s + DEGRADED_HOLD_S;
        self.predictor_dirty = true;
    }

    pub(super) fn sensor_errors_plausible(&self) -> bool {
        let s = self.filter.sensor_errors();
        [
            s.gyro_bias_radps,
            s.accel_bias_mps2,
            s.gyro_scale,
            s.accel_scale,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
            && s.gyro_bias_radps.amax() < PLAUSIBLE_SENSOR[0]
            && s.accel_bias_mps2.amax() < PLAUSIBLE_SENSOR[1]
            && s.gyro_scale.amax().max(s.accel_scale.amax()) < PLAUSIBLE_SENSOR[2]
    }

    /// Something was not finite, or not plausible: back to the last good state with the
    /// initial covariance, its position unconfirmed until the next fix; a second trip soon
    /// after re-aligns, so that the same state is never restored over and over (a frozen
    /// output).
    pub(super) fn nan_reset(&mut self, time_s: f64) {
        self.counters.nan_guard_trips += 1;
        let (count, first_s) = self.recent_nan_resets;
        self.recent_nan_resets = if time_s - first_s <= NAN_REPEAT_S {
            (count + 1, first_s)
        } else {
            (1, time_s)
        };
        if self.recent_nan_resets.0 >= 2 {
            self.recent_nan_resets = (0, f64::NEG_INFINITY);
            self.realign(time_s, None);
            self.filter_time_s = Some(time_s);
            return;
        }
        self.counters.filter_resets += 1;
        let (nav, sensor) = self.last_good;
        self.strapdown = Strapdown::new(nav);
        self.filter.set_sensor_errors(sensor);
        let heading =
            (self.phase == Phase::Navigating).then_some(self.config.initial_heading_sigma_rad);
        self.filter.set_covariance(self.initial_covariance(heading));
        self.filter_time_s = Some(time_s);
        // The restored state is the last good one's, not this instant's.
        self.position_confirmed = false;
        self.last_position_fused_s = None;
        self.rejections.clear();
        self.reset_until_s = time_s + DEGRADED_HOLD_S;
        self.predictor_dirty = true;
    }

    /// A gap in the samples: the filter does not predict across it; it restarts the sample
    /// history and the position, velocity and attitude uncertainty.
    pub(super) fn time_fault(&mut self, time_s: f64) {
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
        self.detector.restart();
        self.standstill = false;
        self.filter_time_s = Some(time_s);
        self.degraded_until_s = time_s + DEGRADED_HOLD_S;
        self.predictor_dirty = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rejected(time_s: f64, north_m: f64, drift_mps: f64) -> Rejected {
        Rejected {
            time_s,
            z: Vector3::new(north_m, -3.0, 0.0),
            sigma_m: 2.0,
            drift_mps,
            lat_lon_rad: (0.8, 0.2),
            velocity_ne_mps: None,
        }
    }

    #[test]
    pub(super) fn a_receiver_agrees_with_itself_when_it_moves_as_its_velocity_says() {
        let gate = 13.8;
        let r_m = earth::meridian_radius_m(0.8);
        // 15 m/s north for a second, the second fix 15.5 m further: it agrees.
        let at = |t: f64, north_m: f64| Rejected {
            lat_lon_rad: (0.8 + north_m / r_m, 0.2),
            velocity_ne_mps: Some((15.0, 0.0, 0.3)),
            ..rejected(t, 500.0, 3.0)
        };
        assert!(at(0.0, 0.0).receiver_agrees(&at(1.0, 15.5), gate));
        // A jump of 30 m against what its velocity says: no.
        assert!(!at(0.0, 0.0).receiver_agrees(&at(1.0, 45.0), gate));
        // Without velocity it cannot tell.
        let plain = rejected(1.0, 500.0, 3.0);
        assert!(!at(0.0, 0.0).receiver_agrees(&plain, gate));
        // Two such fixes after an outage are consistent however far the filter drifted.
        let mut r = Rejections::default();
        r.push(at(0.0, 0.0), 1000.0);
        r.push(
            Rejected {
                z: Vector3::new(900.0, 0.0, 0.0),
                ..at(1.0, 15.5)
            },
            1000.0,
        );
        assert!(r.consistent(2, gate));
    }

    #[test]
    pub(super) fn fixes_that_agree_are_consistent_and_jumps_are_not() {
        let gate = 13.8; // χ²(2) at 0.999
        let mut r = Rejections::default();
        // The filter 40 m off, drifting 1 m/s: three fixes with 2 m of noise agree
        // (after an outage: it could have drifted 100 m).
        for (k, noise) in [(0.0, 1.5), (1.0, -2.0), (2.0, 0.5)] {
            r.push(rejected(k, 40.0 + k + noise, 3.0), 100.0);
        }
        assert!(r.consistent(3, gate));
        assert!(r.consistent(2, gate));
        // Drifting 25 m/s (a velocity far wrong after an outage) while claiming 1 m/s: the
        // pair does not agree by the filter's claim, the line of three does.
        let mut fast = Rejections::default();
        for k in 0..3 {
            let t = f64::from(k);
            fast.push(rejected(t, 60.0 + 25.0 * t, 3.0 + 3.0), 1000.0);
            if k == 1 {
                assert!(!fast.consistent(2, gate));
            }
        }
        assert!(fast.consistent(3, gate));
        // A receiver jumping by 50 m and back (multipath) does not.
        let mut jumps = Rejections::default();
        for (k, north) in [(0.0, 50.0), (1.0, 0.0), (2.0, 50.0)] {
            jumps.push(rejected(k, north, 3.0), 100.0);
        }
        assert!(!jumps.consistent(3, gate));
        assert!(!jumps.consistent(2, gate));
        assert!(!Rejections::default().consistent(2, gate));
        // A jump that stays, a second after a fused fix: the fixes agree, but the filter
        // cannot have drifted 50 m in a second; the receiver jumped.
        let mut stays = Rejections::default();
        for k in 0..3 {
            stays.push(rejected(f64::from(k), 50.0, 3.0), 10.0);
        }
        assert!(!stays.consistent(3, gate));
    }

    #[test]
    pub(super) fn the_monitor_widens_only_on_persistent_excess() {
        let mut m = NisMonitor::default();
        // One wild fix among good ones: no widening.
        let wild = [1.0, 1.2, 300.0, 0.8, 1.1, 0.9, 1.0, 1.3, 0.7, 1.0];
        assert!(!wild.iter().any(|&nis| m.push(nis * 3.0, 3.0)));
        // Every fix five times too large: widened, then not again before the spacing.
        let mut widened = Vec::new();
        for _ in 0..12 {
            widened.push(m.push(15.0, 3.0));
        }
        let first = widened.iter().position(|w| *w).unwrap_or(usize::MAX);
        assert!(first < 8, "{widened:?}");
        assert!(!widened[first + 1..first + 1 + 4].iter().any(|w| *w));
    }
}
