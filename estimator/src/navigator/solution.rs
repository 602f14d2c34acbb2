//! The solution the navigator reports: state, uncertainty and status bits.

use nalgebra::Vector3;

use super::{Navigator, Phase, Solution, status};
use crate::eskf::{ACCEL_BIAS, ACCEL_SCALE, ATT, GYRO_BIAS, GYRO_SCALE, POS, VEL};
use crate::strapdown::NavState;

impl Navigator {
    pub(super) fn solution_at(&self, time_s: f64, nav: NavState) -> Option<Solution> {
        if self.phase == Phase::Unaligned {
            return None;
        }
        let p = self.filter.covariance();
        let diag3 = |i: usize| Vector3::new(p[(i, i)], p[(i + 1, i + 1)], p[(i + 2, i + 2)]);
        let sigma3 = |i: usize| diag3(i).map(|v| v.max(0.0).sqrt());
        // A state that has not advanced to this instant with its inputs (a sample refused at
        // the horizon, a state restored by the NaN guard) is no position of now, and one
        // restored from the last good state is no position until a fix confirms it.
        let advanced = self.filter_time_s == Some(self.nav_time_s);
        let position_valid = advanced && self.position_confirmed;
        let mut status = status::ALIGNED;
        if position_valid {
            status |= status::POSITION_VALID;
        }
        if self.phase == Phase::Navigating {
            status |= status::HEADING_VALID;
        }
        if self.config.reduced_set {
            status |= status::ROLL_UNLEVELLED;
        }
        // Aided means a position fix: a velocity fused while the positions are rejected keeps
        // the position dead-reckoned.
        let fused_recently = position_valid
            && self
                .last_position_fused_s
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
        let since = self
            .last_position_fused_s
            .or(self.start_s)
            .unwrap_or(time_s);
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
}
