//! One IMU sample through the navigator: its increments prepared (gaps, saturation, the
//! reduced set's synthesised axes), corrected with the estimated sensor errors, mechanised by
//! the strapdown, the error covariance propagated, and the standstill detector fed; and the
//! output predictor stepped over the samples still in the delay queue.

use nalgebra::Vector3;

use super::{ImuData, ImuSample, Navigator, Phase, Prepared, ROLL_LEVEL_INTERVAL_S};
use crate::earth;
use crate::eskf::{self, ATT, GYRO_BIAS, StepInput};
use crate::standstill::{Context, FilterView};
use crate::strapdown::NavState;

impl Navigator {
    pub(super) fn step_predictor(&mut self, sample: &Prepared) {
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

    /// Checks a sample's time and values and turns it into raw increments.
    pub(super) fn prepare(&mut self, sample: &ImuSample) -> Option<Prepared> {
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
    /// the land-vehicle constraint: no lateral or vertical velocity change in the body frame,
    /// `v̇^b = f^b − (ω_ib + ω_ie) × v^b + g^b = 0` across the vehicle, so
    /// `f^b = (ω_ib + ω_ie) × v^b − C_n^b·g^n` there (from `v̇^n = C·f − (2ω_ie + ω_en) × v + g`
    /// and `Ċ_n^b = −[ω_nb×]·C_n^b`).
    pub(super) fn corrected(&self, sample: &Prepared) -> (Vector3<f64>, Vector3<f64>) {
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
            let earth_body = body_from_nav * earth::earth_rate_ned_radps(nav.lat_rad);
            let synthetic = (dtheta / sample.dt_s + earth_body).cross(&v_body) - g_body;
            dvel.y = synthetic.y * sample.dt_s;
            dvel.z = synthetic.z * sample.dt_s;
        }
        (dtheta, dvel)
    }

    /// One sample through the filter, at the horizon.
    pub(super) fn advance(&mut self, sample: &Prepared) {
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
        self.detect_standstill(&rate, &force, dt, sample.time_s);
        if let Some(motion) = self.motion.as_mut() {
            motion.force_sum += dvel;
            motion.rate_sum += dtheta;
            motion.sum_s += dt;
        }
        if self.phase == Phase::Unaligned {
            self.filter_time_s = Some(sample.time_s);
            self.fuse_due_gnss(sample.time_s);
            self.fuse_due_odometer(sample.time_s);
            self.try_level_at_rest(sample.time_s);
            return;
        }
        if self.strapdown.step_increments(dtheta, dvel, dt).is_err() {
            self.nan_reset(sample.time_s);
            return;
        }
        self.filter_time_s = Some(sample.time_s);
        self.nav_time_s = sample.time_s;
        let nav = *self.strapdown.state();
        self.yaw_since_course_rad += (nav.q_nav_from_body * dtheta).z;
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
        self.fuse_due_odometer(sample.time_s);
        self.fuse_due_gnss(sample.time_s);
        if !(self.filter.is_finite() && self.strapdown.state().is_finite() && self.plausible()) {
            self.nan_reset(sample.time_s);
            return;
        }
        self.last_good = (*self.strapdown.state(), *self.filter.sensor_errors());
    }

    pub(super) fn detect_standstill(
        &mut self,
        rate: &Vector3<f64>,
        force: &Vector3<f64>,
        dt: f64,
        now_s: f64,
    ) {
        // A noisy sensor at a high rate is never as quiet as the configured limits: allow
        // twice its own white noise at this rate (density × √(rate/2)).
        let band = (0.5 / dt).sqrt();
        let white = (
            2.0 * self.config.noise.gyro_arw_rad_per_sqrt_s * band,
            2.0 * self.config.noise.accel_vrw_mps_per_sqrt_s * band,
        );
        let filter = (self.phase != Phase::Unaligned).then(|| {
            let nav = self.strapdown.state();
            let p = self.filter.covariance();
            let bias_var = (GYRO_BIAS..GYRO_BIAS + 3)
                .map(|i| p[(i, i)])
                .fold(0.0, f64::max)
                .max(0.0);
            // Offsets the filter does not estimate (the cascade's modes) or has not measured
            // at rest yet may be anything up to the turn-on figures: no mean-rate test then.
            let estimated = self.config.noise.gyro_bias != eskf::ErrorDrift::Fixed;
            FilterView {
                speed_mps: nav.vel_ned_mps.norm(),
                earth_rate_body_radps: nav.q_nav_from_body.inverse()
                    * earth::earth_rate_ned_radps(nav.lat_rad),
                mean_force_ned_mps2: nav.q_nav_from_body * self.detector.force().mean(),
                tilt_sigma_rad: p[(ATT, ATT)].max(p[(ATT + 1, ATT + 1)]).max(0.0).sqrt(),
                gyro_offset_allowance_radps: (estimated && self.zero_rate_seen)
                    .then(|| bias_var.sqrt()),
            }
        });
        let context = Context {
            now_s,
            white_limits: white,
            gnss: self.ground_velocity,
            filter,
        };
        self.standstill = self.detector.push(rate, force, dt, &context);
    }

    pub(super) fn apply(&mut self, nav: NavState) {
        self.strapdown.set_state(nav);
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
