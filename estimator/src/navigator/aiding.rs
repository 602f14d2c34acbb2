//! Aiding: GNSS position and velocity at their time of validity, the land-vehicle
//! constraint, the reduced set's roll levelling, zero-velocity and zero-rate updates at rest,
//! the odometer.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use super::{
    GnssPosition, GnssSample, GnssVelocity, MIN_VELOCITY_SIGMA_MPS, Navigator, Phase, recovery,
    wrap_pi,
};
use crate::earth;
use crate::eskf::{
    self, ATT, GNSS_BIAS, GYRO_BIAS, MOUNT, N, ODOMETER_SCALE, POS, UpdateOutcome, VEL,
};
use crate::odometer::OdometerSample;
use crate::standstill::GroundVelocity;
use crate::strapdown::NavState;

/// Below this estimated forward speed the vehicle is reversing and the odometer's (unsigned)
/// speed is taken as backwards, m/s.
const REVERSING_MPS: f64 = 0.3;

/// Smoothing of the receiver-noise monitor: weight of each new fix (about 20 fixes).
const WHITE_NIS_WEIGHT: f64 = 0.05;
/// Mean position NIS per degree of freedom beyond which the receiver is taken as whiter than
/// modelled, and below which as more correlated.
const WHITE_NIS_LIMITS: (f64, f64) = (0.5, 1.5);
/// Factor by which the white fraction changes each time.
const WHITE_FRACTION_STEP: f64 = 1.2;
/// Least white fraction learnt.
const MIN_WHITE_FRACTION: f64 = 0.3;

/// How much of a fix's sigma is white, learnt from the innovations: it starts at the
/// configuration's `gnss_position_white_fraction`, grows (towards 1, a white receiver) while
/// the position innovations stay larger than the white part allows, and shrinks (to
/// [`MIN_WHITE_FRACTION`]) while they stay smaller: fixes that agree with each other better
/// than their sigma says share an error (modelled as white, the innovations of a receiver
/// whose error is a fraction `f` white have a NIS per degree of freedom near `f²`). A white
/// receiver under a fixed bias model had one fix in fifteen rejected (the consumer drive: 28
/// resets); learnt, the model follows the receiver.
#[derive(Debug, Clone, Copy)]
pub(super) struct WhiteFraction {
    pub(super) fraction: f64,
    mean_nis: f64,
}

impl WhiteFraction {
    pub(super) fn new(configured: f64) -> Self {
        Self {
            fraction: configured.clamp(0.0, 1.0),
            mean_nis: 1.0,
        }
    }

    /// A fix's sigma split into its white part and the correlated bias's steady sigma:
    /// `(f·σ, √(1 − f²)·σ)`.
    pub(super) fn split(&self, sigma_m: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let f = self.fraction;
        (sigma_m * f, sigma_m * (1.0 - f * f).sqrt())
    }

    /// One fix's NIS per degree of freedom (clipped, so one jump does not count as many);
    /// true when the fraction changed.
    fn push(&mut self, nis_per_dof: f64) -> bool {
        self.mean_nis += WHITE_NIS_WEIGHT * (nis_per_dof.min(4.0) - self.mean_nis);
        let (low, high) = WHITE_NIS_LIMITS;
        let fraction = if self.mean_nis > high {
            (self.fraction * WHITE_FRACTION_STEP).min(1.0)
        } else if self.mean_nis < low {
            (self.fraction / WHITE_FRACTION_STEP).max(MIN_WHITE_FRACTION)
        } else {
            self.fraction
        };
        if fraction == self.fraction {
            return false;
        }
        self.fraction = fraction;
        self.mean_nis = 1.0;
        true
    }
}

/// Most fixes the line for the standstill detector's GNSS speed runs through.
const STANDSTILL_TRACK_FIXES: usize = 6;

impl Navigator {
    /// Fuses the queued fixes whose time of validity the filter has reached.
    pub(super) fn fuse_due_gnss(&mut self, time_s: f64) {
        while let Some(fix) = self.gnss_queue.front().copied() {
            if fix.time_s > time_s {
                break;
            }
            self.gnss_queue.pop_front();
            self.fuse_gnss(&fix, time_s);
        }
    }

    pub(super) fn fuse_gnss(&mut self, fix: &GnssSample, time_s: f64) {
        if let Some(p) = fix.position {
            let sigma = p
                .sigma_ned_m
                .map_or(self.config.gnss_position_sigma_m, |s| s.x.max(s.y));
            self.track
                .push(fix.time_s, p.lat_rad, p.lon_rad, p.height_m, sigma);
        }
        // The ground velocity the standstill detector weighs: the receiver's, or the line
        // through as many recent positions as there are (at least three).
        self.ground_velocity = match fix.velocity {
            Some(v) => Some(GroundVelocity {
                time_s: fix.time_s,
                vel_ne_mps: (v.vel_ned_mps.x, v.vel_ned_mps.y),
                sigma_mps: v
                    .sigma_ned_mps
                    .map_or(self.config.gnss_velocity_sigma_mps, |s| s.x.max(s.y)),
            }),
            None => (3..=STANDSTILL_TRACK_FIXES)
                .rev()
                .find_map(|n| self.track.velocity(n))
                .filter(|g| g.time_s == fix.time_s),
        };
        self.use_gnss(fix, time_s);
    }

    pub(super) fn use_gnss(&mut self, fix: &GnssSample, time_s: f64) {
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
        if let Some(position) = fix.position {
            self.gnss_position_update(&position, fix.velocity.as_ref(), lead_s, fix.time_s);
        }
        if let Some(velocity) = fix.velocity {
            self.gnss_velocity_update(&velocity);
        }
    }

    pub(super) fn gnss_position_update(
        &mut self,
        position: &GnssPosition,
        velocity: Option<&GnssVelocity>,
        lead_s: f64,
        fix_time_s: f64,
    ) {
        let nav = *self.strapdown.state();
        let c = nav.q_nav_from_body.to_rotation_matrix().into_inner();
        let lever_ned = c * self.config.lever_arm_body_m;
        let rm_h = earth::meridian_radius_m(nav.lat_rad) + nav.height_m;
        let rn_h = earth::transverse_radius_m(nav.lat_rad) + nav.height_m;
        // Estimated antenna position at the fix's instant, with the receiver's bias, minus the
        // measured one, NED, m: `z = r̂ + C·l − v̂·Δt + b̂ − r̃`, `H_r = I`, `H_φ = [(C·l)×]`,
        // `H_b = −I` (the bias owed, `δb = b − b̂`).
        let z = Vector3::new(
            (nav.lat_rad - position.lat_rad) * rm_h,
            wrap_pi(nav.lon_rad - position.lon_rad) * rn_h * nav.lat_rad.cos(),
            -(nav.height_m - position.height_m),
        ) + lever_ned
            - nav.vel_ned_mps * lead_s
            + self.filter.sensor_errors().gnss_position_bias_ned_m;
        let mut h = SMatrix::<f64, 3, N>::zeros();
        h.fixed_view_mut::<3, 3>(0, POS).fill_with_identity();
        h.fixed_view_mut::<3, 3>(0, ATT)
            .copy_from(&eskf::skew(&lever_ned));
        let sigma = position
            .sigma_ned_m
            .unwrap_or_else(|| Vector3::repeat(self.config.gnss_position_sigma_m));
        let since_fix_s = self
            .last_position_fix_s
            .replace(fix_time_s)
            .map_or(f64::INFINITY, |t| fix_time_s - t);
        // With the bias estimated, the fix's own noise is its white part; the correlated part
        // drives the bias (its steady sigma follows what the receiver says).
        let white = if self.filter.gnss_bias_active() {
            h.fixed_view_mut::<3, 3>(0, GNSS_BIAS)
                .copy_from(&-Matrix3::identity());
            let (white, correlated) = self.white_fraction.split(&sigma);
            self.filter
                .set_gnss_bias_model(self.config.gnss_position_correlation_s, correlated);
            white
        } else {
            sigma
        };
        let r = SMatrix::<f64, 3, 3>::from_diagonal(&white.component_mul(&white));
        let mut nav_mut = nav;
        let outcome = self.filter.update(&mut nav_mut, &z, &h, &r, self.gate_3);
        let innovation = (fix_time_s, z, sigma.x.max(sigma.y));
        if let UpdateOutcome::Accepted { test_ratio } | UpdateOutcome::Rejected { test_ratio } =
            outcome
        {
            if self.filter.gnss_bias_active()
                && self.white_fraction.push(test_ratio * self.gate_3 / 3.0)
            {
                self.counters.gnss_noise_adaptations += 1;
            }
        }
        match outcome {
            UpdateOutcome::Accepted { test_ratio } => {
                self.last_test_ratios.0 = test_ratio;
                self.counters.gnss_position_accepted += 1;
                self.gnss_rejected_since_s = None;
                self.position_confirmed = true;
                self.apply(nav_mut);
                self.watch_position_innovation(
                    test_ratio * self.gate_3,
                    true,
                    innovation,
                    position,
                    velocity,
                );
            }
            UpdateOutcome::Rejected { test_ratio } => {
                self.last_test_ratios.0 = test_ratio;
                self.counters.gnss_position_rejected += 1;
                // A streak of rejections ends with an outage: the next begins afresh.
                if since_fix_s >= recovery::OUTAGE_S {
                    self.gnss_rejected_since_s = Some(fix_time_s);
                } else {
                    self.gnss_rejected_since_s.get_or_insert(fix_time_s);
                }
                self.watch_position_innovation(
                    test_ratio * self.gate_3,
                    false,
                    innovation,
                    position,
                    velocity,
                );
            }
            UpdateOutcome::Singular => self.counters.singular_updates += 1,
        }
    }

    pub(super) fn gnss_velocity_update(&mut self, velocity: &GnssVelocity) {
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
            }
            UpdateOutcome::Rejected { test_ratio } => {
                self.last_test_ratios.1 = test_ratio;
                self.counters.gnss_velocity_rejected += 1;
            }
            UpdateOutcome::Singular => self.counters.singular_updates += 1,
        }
    }

    /// The velocity in the vehicle frame `v^v = Ĉ_v^b·Ĉ_n^b·v̂` and its Jacobians with respect to
    /// the velocity, attitude and mounting errors: `H_v = Ĉ_v^b·Ĉ_n^b`, `H_φ = −Ĉ_v^b·Ĉ_n^b·[v̂×]`,
    /// `H_μ = −[v^v×]` (from `C_v^b = (I − [δμ×])·Ĉ_v^b`: `v̂^v − v^v = δμ × v̂^v`).
    pub(super) fn vehicle_velocity(&self, nav: &NavState) -> VehicleVelocity {
        let vehicle_from_nav = self.vehicle_from_body().matrix()
            * nav
                .q_nav_from_body
                .to_rotation_matrix()
                .into_inner()
                .transpose();
        let v_vehicle = vehicle_from_nav * nav.vel_ned_mps;
        VehicleVelocity {
            v_vehicle_mps: v_vehicle,
            h_vel: vehicle_from_nav,
            h_att: -vehicle_from_nav * eskf::skew(&nav.vel_ned_mps),
            h_mount: -eskf::skew(&v_vehicle),
        }
    }

    /// `H` rows of the vehicle-frame velocity components `axes` (0 forward, 1 right, 2 down).
    fn vehicle_velocity_rows<const M: usize>(
        vv: &VehicleVelocity,
        axes: [usize; M],
    ) -> SMatrix<f64, M, N> {
        let mut h = SMatrix::<f64, M, N>::zeros();
        for (row, axis) in axes.into_iter().enumerate() {
            for k in 0..3 {
                h[(row, VEL + k)] = vv.h_vel[(axis, k)];
                h[(row, ATT + k)] = vv.h_att[(axis, k)];
            }
            // The mounting's pitch and yaw (its roll is no state).
            h[(row, MOUNT)] = vv.h_mount[(axis, 1)];
            h[(row, MOUNT + 1)] = vv.h_mount[(axis, 2)];
        }
        h
    }

    /// The land-vehicle constraint: no lateral or vertical velocity in the vehicle frame,
    /// `z = [C_v^b·C_n^b·v̂]_{y,z}`, `H_v = C_v^b·Ĉ_n^b`, `H_φ = −C_v^b·Ĉ_n^b·[v̂×]`.
    pub(super) fn constraint_update(&mut self) {
        self.filter.flush();
        let nav = *self.strapdown.state();
        let vv = self.vehicle_velocity(&nav);
        let h = Self::vehicle_velocity_rows(&vv, [1, 2]);
        let z = Vector2::new(vv.v_vehicle_mps.y, vv.v_vehicle_mps.z);
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&Vector2::new(
            self.config.constraint_lateral_sigma_mps.powi(2),
            self.config.constraint_vertical_sigma_mps.powi(2),
        ));
        self.fuse_constraint(nav, &z, &h, &r);
    }

    /// Fuses a land-vehicle constraint (not gated: a state that has drifted far from it is
    /// what it is for) and counts it.
    pub(super) fn fuse_constraint<const M: usize>(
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

    /// The reduced set's roll pseudo-measurement: the vehicle's roll is zero with
    /// [`NavigatorConfig::reduced_set_roll_sigma_rad`]. `H` by central differences of the roll
    /// of `(I + [δφ×])·Ĉ` (the truth for an error δφ, `Ĉ = (I − [φ×])·C`).
    pub(super) fn roll_level_update(&mut self) {
        self.filter.flush();
        let nav = *self.strapdown.state();
        let c = nav.q_nav_from_body.to_rotation_matrix().into_inner();
        let body_from_vehicle = self.vehicle_from_body().matrix().transpose();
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
    pub(super) fn zero_velocity_update(&mut self) {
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
        if self.config.noise.gyro_bias == eskf::ErrorDrift::Fixed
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
        let z = self.detector.rate().mean() - earth_body;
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
            self.zero_rate_seen = true;
            // The window's mean was taken with the old correction; shift it by what changed.
            let change = self.filter.sensor_errors().gyro_bias_radps - bias_before;
            self.detector.shift_mean_rate(&-change);
            self.apply(nav_mut);
        }
    }

    /// Fuses the queued odometer speeds whose time of validity the filter has reached.
    pub(super) fn fuse_due_odometer(&mut self, time_s: f64) {
        while let Some(sample) = self.odometer_queue.front().copied() {
            if sample.time_s > time_s {
                break;
            }
            self.odometer_queue.pop_front();
            if self.phase == Phase::Navigating {
                self.odometer_update(&sample);
            }
        }
    }

    /// The odometer's speed: `z = (1 + k̂)·ŝ − s̃` with `ŝ = [Ĉ_v^b·(Ĉ_n^b·v̂ + ω × l)]_x` the
    /// estimated forward speed of the measuring point (Groves 2013 §16.1.7 with a scale
    /// factor), `H = (1 + k̂)·H_s` for the velocity, attitude and mounting and `−ŝ` for the
    /// scale-factor error `δk = k − k̂`. The lever-arm term's Jacobian in the gyro bias is left
    /// out (a 1 °/s bias on a 1.5 m arm is 0.03 m/s, below the speed's sigma). Gated.
    fn odometer_update(&mut self, sample: &OdometerSample) {
        let Some(odometer) = self.config.odometer else {
            return;
        };
        self.filter.flush();
        let nav = *self.strapdown.state();
        let vv = self.vehicle_velocity(&nav);
        let lever_rate =
            self.vehicle_from_body() * self.last_rate.cross(&odometer.lever_arm_body_m);
        let forward_mps = vv.v_vehicle_mps.x + lever_rate.x;
        let speed_mps = if forward_mps < -REVERSING_MPS {
            -sample.speed_mps
        } else {
            sample.speed_mps
        };
        let scale = 1.0 + self.filter.sensor_errors().odometer_scale;
        let mut h = Self::vehicle_velocity_rows(&vv, [0]) * scale;
        h[(0, ODOMETER_SCALE)] = -forward_mps;
        let z = SVector::<f64, 1>::new(scale * forward_mps - speed_mps);
        let r = SMatrix::<f64, 1, 1>::new(sample.sigma_mps.powi(2));
        let mut nav_mut = nav;
        match self.filter.update(&mut nav_mut, &z, &h, &r, self.gate_1) {
            UpdateOutcome::Accepted { .. } => {
                self.counters.odometer_updates += 1;
                self.apply(nav_mut);
            }
            UpdateOutcome::Rejected { .. } => self.counters.odometer_rejected += 1,
            UpdateOutcome::Singular => self.counters.singular_updates += 1,
        }
    }
}

/// The velocity in the vehicle frame and its Jacobians ([`Navigator::vehicle_velocity`]).
pub(super) struct VehicleVelocity {
    /// `v^v`, m/s: forward, right, down.
    pub(super) v_vehicle_mps: Vector3<f64>,
    /// With respect to the velocity error.
    h_vel: Matrix3<f64>,
    /// With respect to the attitude error.
    h_att: Matrix3<f64>,
    /// With respect to the mounting error.
    h_mount: Matrix3<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_white_fraction_follows_the_innovations_within_its_bounds() {
        let mut white = WhiteFraction::new(0.5);
        // Innovations twice what the model allows: whiter, up to 1.
        let grew = (0..200).filter(|_| white.push(2.0)).count();
        assert_eq!(white.fraction, 1.0);
        assert_eq!(grew, 4, "0.5 · 1.2⁴ > 1");
        // Consistent innovations change nothing; one wild fix counts as 4, not 1000.
        assert!((0..200).all(|_| !white.push(1.0)));
        assert!(!white.push(1000.0));
        // Fixes that agree far better than their sigma: more correlated, down to the floor.
        for _ in 0..2000 {
            white.push(0.05);
        }
        assert_eq!(white.fraction, MIN_WHITE_FRACTION);
    }
}
