//! Alignment: roll and pitch levelled at rest or in motion, the heading from a GNSS course
//! that several fixes agree on, the initial covariance.

use nalgebra::{SVector, UnitQuaternion, Vector3};

use super::{
    GnssPosition, GnssSample, MotionFix, Navigator, Phase, heading_from_course, set_uncorrelated,
    wrap_pi,
};
use crate::earth;
use crate::eskf::{
    ACCEL_BIAS, ACCEL_SCALE, ATT, Covariance, GNSS_BIAS, GYRO_BIAS, GYRO_SCALE, MOUNT, N,
    ODOMETER_SCALE, POS, VEL,
};
use crate::standstill::GroundVelocity;
use crate::strapdown::{NavState, Strapdown};

/// Fixes the line through which gives a receiver without velocity its course.
const COURSE_FIXES: usize = 3;
/// A course candidate's speed must be this many of its sigmas.
const COURSE_SIGMAS: f64 = 4.0;
/// Candidates further apart than this do not make a streak, s.
const COURSE_STREAK_GAP_S: f64 = 2.5;
/// Allowance beyond the noise for two candidates' courses to agree, rad (sideslip, the
/// gyros' offsets before they are known).
const COURSE_TURN_ALLOWANCE_RAD: f64 = 0.087;

impl Navigator {
    /// Levels roll and pitch from the mean specific force at rest, once a position is known.
    pub(super) fn try_level_at_rest(&mut self, time_s: f64) {
        if !self.standstill {
            return;
        }
        let Some(position) = self.position else {
            return;
        };
        let f = self.detector.force().mean();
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
    pub(super) fn start_navigation(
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
        // The position is the fix's: a receiver bias estimated before (a re-alignment) is in it.
        self.filter.forget_gnss_bias();
        self.phase = if heading_sigma.is_some() {
            Phase::Navigating
        } else {
            Phase::AwaitingHeading
        };
        self.filter_time_s = Some(time_s);
        self.nav_time_s = time_s;
        self.position_confirmed = true;
        self.rejections.clear();
        self.course_streak.0 = 0;
        self.last_good = (nav, *self.filter.sensor_errors());
        self.predictor_dirty = true;
    }

    pub(super) fn initial_covariance(&self, heading_sigma: Option<f64>) -> Covariance {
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
        for k in 0..2 {
            diag[MOUNT + k] = cfg.mounting_sigma_rad.powi(2);
        }
        if let Some(odometer) = &cfg.odometer {
            diag[ODOMETER_SCALE] = odometer.scale_sigma.powi(2);
        }
        // The receiver's bias as large as the correlated part of what it last said.
        let receiver_sigma = self
            .position
            .and_then(|p| p.sigma_ned_m)
            .unwrap_or_else(|| Vector3::repeat(cfg.gnss_position_sigma_m));
        let (_, bias) = self.white_fraction.split(&receiver_sigma);
        for k in 0..3 {
            diag[GNSS_BIAS + k] = bias[k].powi(2);
        }
        Covariance::from_diagonal(&diag)
    }

    /// Sets the heading from the GNSS course once the vehicle really moves, keeping roll and
    /// pitch.
    pub(super) fn try_heading_from_gnss(&mut self, fix: &GnssSample, time_s: f64) {
        let Some(ground) = self.agreed_course(fix) else {
            return;
        };
        let (course_rad, speed_mps) = (ground.course_rad(), ground.speed_mps());
        let nav = *self.strapdown.state();
        let (roll, pitch, _) = nav.roll_pitch_yaw_rad();
        let yaw = self.body_yaw_for_course(roll, pitch, course_rad);
        let heading_sigma = self
            .config
            .initial_heading_sigma_rad
            .max((ground.sigma_mps / speed_mps).atan());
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
        heading_from_course(&mut p, heading_sigma * heading_sigma);
        for i in VEL..VEL + 3 {
            let keep = p[(i, i)]
                .max(self.config.initial_velocity_sigma_mps.powi(2))
                .max(ground.sigma_mps.powi(2));
            set_uncorrelated(&mut p, i, keep);
        }
        self.filter.set_covariance(p);
        self.phase = Phase::Navigating;
        self.predictor_dirty = true;
        self.filter_time_s = Some(time_s);
    }

    /// The ground velocity of a fix (the receiver's, or without one the line through the
    /// recent positions) when it can give a heading: fast enough and well above its noise.
    pub(super) fn course_from(&self, fix: &GnssSample) -> Option<GroundVelocity> {
        let ground = match fix.velocity {
            Some(v) => GroundVelocity {
                time_s: fix.time_s,
                vel_ne_mps: (v.vel_ned_mps.x, v.vel_ned_mps.y),
                sigma_mps: v
                    .sigma_ned_mps
                    .map_or(self.config.gnss_velocity_sigma_mps, |s| s.x.max(s.y)),
            },
            None => self
                .track
                .velocity(COURSE_FIXES)
                .filter(|g| g.time_s == fix.time_s)?,
        };
        let speed = ground.speed_mps();
        (speed >= self.config.alignment_speed_mps && speed > COURSE_SIGMAS * ground.sigma_mps)
            .then_some(ground)
    }

    /// A course that can be believed: several candidates in a row, each fast enough and well
    /// above its noise, that agree with each other once the turn the gyros measured between
    /// them is allowed for — never while the IMU says the vehicle stands (a course then is a
    /// jump of the fix, not motion). Two for a receiver's velocity, three for positions.
    pub(super) fn agreed_course(&mut self, fix: &GnssSample) -> Option<GroundVelocity> {
        if self.standstill {
            self.course_streak.0 = 0;
            return None;
        }
        let Some(ground) = self.course_from(fix) else {
            self.course_streak.0 = 0;
            return None;
        };
        let course = ground.course_rad();
        let sigma = (ground.sigma_mps / ground.speed_mps()).atan();
        let (count, previous, previous_s) = self.course_streak;
        let turned = self.yaw_since_course_rad;
        self.yaw_since_course_rad = 0.0;
        let agrees = count > 0
            && fix.time_s - previous_s <= COURSE_STREAK_GAP_S
            && wrap_pi(course - previous - turned).abs()
                <= 3.0 * std::f64::consts::SQRT_2 * sigma + COURSE_TURN_ALLOWANCE_RAD;
        let count = if agrees { count + 1 } else { 1 };
        self.course_streak = (count, course, fix.time_s);
        let needed = if fix.velocity.is_some() { 2 } else { 3 };
        (count >= needed).then_some(ground)
    }

    /// The body yaw at which the vehicle's forward axis points along `course_rad`, given roll
    /// and pitch of the body.
    pub(super) fn body_yaw_for_course(&self, roll: f64, pitch: f64, course_rad: f64) -> f64 {
        let forward_body = self.vehicle_from_body().inverse() * Vector3::x();
        let levelled = UnitQuaternion::from_euler_angles(roll, pitch, 0.0) * forward_body;
        wrap_pi(course_rad - levelled.y.atan2(levelled.x))
    }

    /// Alignment when the filter starts while the vehicle moves: two fixes apart, the mean
    /// specific force between them minus the vehicle's own acceleration gives roll and pitch,
    /// the course the heading (once several fixes agree on it: [`Self::agreed_course`]).
    pub(super) fn align_in_motion(&mut self, fix: &GnssSample, time_s: f64) {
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
        if previous.sum_s <= 0.0 {
            return;
        }
        // The turn since the previous fix about the mean specific force (up, nearly).
        let f = previous.force_sum / previous.sum_s;
        let w = previous.rate_sum / previous.sum_s;
        if f.norm() > 0.0 {
            self.yaw_since_course_rad = previous.rate_sum.dot(&(-f.normalize()));
        }
        let Some(ground) = self.agreed_course(fix) else {
            return;
        };
        let (course_rad, speed, sigma) =
            (ground.course_rad(), ground.speed_mps(), ground.sigma_mps);
        let dt = fix.time_s - previous.time_s;
        let speed_before = previous
            .velocity_ne_mps
            .map_or(speed, |(vn, ve)| vn.hypot(ve));
        let along_accel = if dt > 0.0 {
            (speed - speed_before) / dt
        } else {
            0.0
        };
        // Vehicle acceleration in the body frame: along track, plus ω × v for the turn.
        let forward_body = self.vehicle_from_body().inverse() * Vector3::x();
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
        let mut p = *self.filter.covariance();
        heading_from_course(&mut p, heading_sigma * heading_sigma);
        for i in VEL..VEL + 3 {
            let keep = p[(i, i)].max(sigma * sigma);
            set_uncorrelated(&mut p, i, keep);
        }
        self.filter.set_covariance(p);
        self.last_position_fused_s = Some(fix.time_s);
    }
}
