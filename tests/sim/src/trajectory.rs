//! The true trajectory: from a [`Scenario`]'s motion to the [`TruthState`] at any instant.
//!
//! Vehicle kinematics: the velocity lies along the vehicle's x axis (no sideslip), the speed
//! follows the segments' along-track acceleration and jerk (never negative), heading and pitch
//! follow their yaw and pitch rates and accelerations (polynomials in the time within the
//! segment: angles quadratic, speed cubic), roll is zero. On a turntable the vehicle frame is
//! the table's, turning about the local vertical with the IMU at the radius. Within a segment all of this is
//! in closed form; from it, exactly:
//!
//! - `v^n = s·C_v^n·[1, 0, 0]` and its derivative,
//! - `ω_nv^v = [φ̇ − ψ̇ sin θ, θ̇ cos φ + ψ̇ sin φ cos θ, ψ̇ cos φ cos θ − θ̇ sin φ]` from the ZYX
//!   Euler rates with roll φ = 0, turned into body axes by the (fixed) mounting: `ω_nb^b`,
//! - `ω_ib^b = ω_nb^b + C_n^b·(ω_ie^n + ω_en^n)` (`ω_ib = ω_ie + ω_en + ω_nb`, the rate the
//!   local-navigation-frame attitude update of Groves §5.4.1 takes apart),
//! - `f^b = C_n^b·(v̇^n + (2ω_ie^n + ω_en^n) × v^n − g^n)` (Groves eq. 5.54 rearranged),
//!
//! and the position by integrating the latitude, longitude and height rates (Groves eq. 2.111)
//! with classical Runge–Kutta in sub-steps of at most [`MAX_STEP_S`], never across a segment
//! boundary.
//!
//! Assumptions: the IMU is at the vehicle's reference point (no lever arm between them); the
//! vehicle is rigid (no suspension, no vibration); gravity is normal gravity, down only.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::earth;
use crate::realism::VibrationModel;
use crate::scenario::{Scenario, ScenarioError, Segment};
use crate::truth::TruthState;

/// Longest position-integration sub-step, s.
pub const MAX_STEP_S: f64 = 1e-3;

/// The motion after the last segment is cut into pieces of this length, s, so that the
/// heading (kept in closed form within a piece) never grows large enough to lose precision.
const HOLD_PIECE_S: f64 = 1_000.0;

/// How far the mounting matrix may be from a rotation (any element of `RᵀR − I`).
const ROTATION_TOLERANCE: f64 = 1e-6;

/// Why a [`Trajectory`] could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The scenario does not validate.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The mounting matrix is not a proper rotation.
    #[error("vehicle_from_body is not a rotation matrix: {0}")]
    Mounting(&'static str),
}

/// The segment being driven and the state it was entered with.
#[derive(Debug, Clone, Copy)]
struct Phase {
    /// Index in the scenario's segments; `None` after the last one (without repeat).
    index: Option<usize>,
    segment: Segment,
    start_s: f64,
    end_s: f64,
    speed_mps: f64,
    yaw_rad: f64,
    pitch_rad: f64,
    /// Roll at the start of the phase (the lagged lean in corners), rad.
    roll_rad: f64,
    distance_m: f64,
}

/// Time constant of the body's roll following the lateral acceleration, s: the suspension's
/// lag, which also keeps the roll rate continuous where the yaw acceleration steps.
pub const ROLL_LAG_S: f64 = 0.4;

/// The vehicle's closed-form motion at one instant.
#[derive(Debug, Clone, Copy)]
struct Kinematics {
    /// Speed along the vehicle's x axis, m/s (signed on a turntable).
    speed_mps: f64,
    speed_rate_mps2: f64,
    yaw_rad: f64,
    yaw_rate_radps: f64,
    pitch_rad: f64,
    pitch_rate_radps: f64,
    /// Rate of the along-track acceleration, m/s³ (0 at a standstill).
    speed_jerk_mps3: f64,
    yaw_accel_radps2: f64,
    pitch_accel_radps2: f64,
    distance_m: f64,
    gnss_visible: bool,
}

/// The vehicle frame's motion at one instant, with the scenario's roll and sideslip: its
/// attitude, its angular rate relative to NED in vehicle axes and that rate's derivative, and
/// the reference point's NED velocity and acceleration.
#[derive(Debug, Clone, Copy)]
struct VehicleMotion {
    nav_from_vehicle: UnitQuaternion<f64>,
    rate_nv_vehicle: Vector3<f64>,
    rate_nv_vehicle_dot: Vector3<f64>,
    vel_ned: Vector3<f64>,
    accel_ned: Vector3<f64>,
}

/// The true trajectory of one run: advance it through time to get the truth at each instant.
///
/// Deterministic: the same scenario, mounting and sequence of times give the same truth, bit
/// for bit. [`Trajectory::advance_to`] allocates nothing.
#[derive(Debug, Clone)]
pub struct Trajectory {
    scenario: Scenario,
    /// Turntable radius, m; `None` for a vehicle.
    radius_m: Option<f64>,
    vehicle_from_body: UnitQuaternion<f64>,
    phase: Phase,
    t_s: f64,
    /// Latitude and longitude travelled from the start point, rad.
    dlat_rad: f64,
    dlon_rad: f64,
    lat_rad: f64,
    lon_rad: f64,
    height_m: f64,
    state: TruthState,
    /// Whether roll, sideslip, a lever arm or vibration move the truth (else the plain model).
    effects: bool,
    /// The IMU relative to the vehicle's reference point, vehicle frame, m.
    lever_arm_vehicle_m: Vector3<f64>,
    vibration: VibrationModel,
}

impl Trajectory {
    /// A trajectory at t = 0 for `scenario`, with the IMU mounted as `vehicle_from_body`
    /// (row-major rotation matrix, `v_vehicle = R·v_body`: what
    /// `ins_config::MountingConfig::vehicle_from_body_matrix` gives). The scenario's own
    /// mounting, when it has one (the turntable), replaces it.
    pub fn new(
        scenario: &Scenario,
        vehicle_from_body: [[f64; 3]; 3],
    ) -> Result<Self, TrajectoryError> {
        Self::with_seed(scenario, vehicle_from_body, 0)
    }

    /// [`Trajectory::new`] with the scenario's random parts (the vibration's frequencies and
    /// phases) drawn from `seed`. Without vibration the seed changes nothing.
    pub fn with_seed(
        scenario: &Scenario,
        vehicle_from_body: [[f64; 3]; 3],
        seed: u64,
    ) -> Result<Self, TrajectoryError> {
        scenario.validate()?;
        let mut scenario = scenario.clone();
        // The receiver's random multipath jumps, long enough for a run well past the default.
        let horizon_s = 2.0 * scenario.duration_s + 600.0;
        let jumps = scenario.realism.gnss.random_multipath(seed, horizon_s);
        scenario.multipath.extend(jumps);
        let scenario = &scenario;
        let matrix = match &scenario.mounting {
            Some(m) => m.vehicle_from_body_matrix(),
            None => vehicle_from_body,
        };
        let vehicle_from_body = rotation_from_rows(matrix)?;
        let start = scenario.start;
        let radius_m = scenario.turntable_radius_m();
        let index = (!scenario.motion.segments.is_empty()).then_some(0);
        let segment = match scenario.motion.segments.first() {
            Some(seg) => *seg,
            None => hold_after(&Segment::new(0.0)),
        };
        let phase = Phase {
            index,
            segment,
            start_s: 0.0,
            end_s: segment.duration_s,
            speed_mps: if radius_m.is_some() {
                0.0
            } else {
                start.speed_mps
            },
            yaw_rad: wrap_pi(start.heading_rad),
            pitch_rad: 0.0,
            roll_rad: 0.0,
            distance_m: 0.0,
        };
        let mut trajectory = Self {
            scenario: scenario.clone(),
            radius_m,
            vehicle_from_body,
            phase,
            t_s: 0.0,
            dlat_rad: 0.0,
            dlon_rad: 0.0,
            lat_rad: start.lat_rad,
            lon_rad: wrap_pi(start.lon_rad),
            height_m: start.height_m,
            state: blank_state(),
            effects: scenario.realism.moves_the_truth(),
            lever_arm_vehicle_m: Vector3::from(scenario.realism.vehicle.imu_lever_arm_vehicle_m),
            vibration: VibrationModel::new(&scenario.realism.vibration, seed),
        };
        trajectory.state = trajectory.truth_at(0.0);
        Ok(trajectory)
    }

    /// The scenario this trajectory follows.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The mounting in use (the scenario's override or the one given), row-major,
    /// `v_vehicle = R·v_body`.
    pub fn vehicle_from_body_matrix(&self) -> [[f64; 3]; 3] {
        let m = self.vehicle_from_body.to_rotation_matrix().into_inner();
        [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ]
    }

    /// The truth at the last time advanced to (t = 0 at first).
    pub fn state(&self) -> TruthState {
        self.state
    }

    /// Advances to true time `t_s` (s since the start) and returns the truth there.
    ///
    /// Time only goes forward: a `t_s` before (or equal to) the last one, or not finite,
    /// returns the last truth unchanged. The cost grows with the time advanced (one
    /// Runge–Kutta step per millisecond while moving, none at a standstill).
    pub fn advance_to(&mut self, t_s: f64) -> TruthState {
        if !t_s.is_finite() || t_s <= self.t_s {
            return self.state;
        }
        while self.t_s < t_s {
            let until_s = t_s.min(self.phase.end_s);
            self.integrate_position(until_s);
            self.t_s = until_s;
            if until_s >= self.phase.end_s {
                let phase = self.phase;
                self.phase = self.next_phase(&phase);
            }
        }
        self.state = self.truth_at(t_s);
        self.state
    }

    /// The phase that follows `phase` once it has ended.
    fn next_phase(&self, phase: &Phase) -> Phase {
        let segments = &self.scenario.motion.segments;
        let index = match phase.index {
            Some(i) if i + 1 < segments.len() => Some(i + 1),
            Some(_) if self.scenario.motion.repeat => Some(0),
            _ => None,
        };
        let segment = match index.and_then(|i| segments.get(i)) {
            Some(seg) => *seg,
            None => hold_after(&phase.segment),
        };
        let end = self.kinematics(phase, phase.end_s);
        Phase {
            index,
            segment,
            start_s: phase.end_s,
            end_s: phase.end_s + segment.duration_s,
            speed_mps: match self.radius_m {
                Some(_) => 0.0,
                None => phase.segment.vehicle_end_speed_mps(phase.speed_mps),
            },
            yaw_rad: wrap_pi(end.yaw_rad),
            pitch_rad: end.pitch_rad,
            roll_rad: self.roll(phase, &end, phase.end_s).0,
            distance_m: end.distance_m,
        }
    }

    /// Roll, its rate and acceleration at `t_s` in `phase` (kinematics `k` there): a
    /// first-order lag `T·φ̇ + φ = P(t)` of the target `P = −k_r·a_lat`, `a_lat = s·ψ̇`, solved
    /// in closed form within the phase (P is a polynomial there: the particular solution is
    /// `P − T·P' + T²·P'' − T³·P'''`, `P'''' = 0`), from the roll the phase started with.
    /// Exact unless the vehicle comes to rest while turning (the target then kinks inside the
    /// phase).
    fn roll(&self, phase: &Phase, k: &Kinematics, t_s: f64) -> (f64, f64, f64) {
        let kr = self.scenario.realism.vehicle.roll_per_lateral_accel_rad;
        if kr == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let targets = |k: &Kinematics| {
            let (s, a, j) = (k.speed_mps, k.speed_rate_mps2, k.speed_jerk_mps3);
            let (r, rd) = (k.yaw_rate_radps, k.yaw_accel_radps2);
            [s * r, a * r + s * rd, j * r + 2.0 * a * rd, 3.0 * j * rd].map(|x| -kr * x)
        };
        let particular = |p: [f64; 4]| {
            let t = ROLL_LAG_S;
            p[0] - t * p[1] + t * t * p[2] - t * t * t * p[3]
        };
        let p = targets(k);
        let start = self.kinematics(phase, phase.start_s);
        let decay = (-(t_s - phase.start_s).max(0.0) / ROLL_LAG_S).exp();
        let phi = particular(p) + (phase.roll_rad - particular(targets(&start))) * decay;
        let phi_d = (p[0] - phi) / ROLL_LAG_S;
        let phi_dd = (p[1] - phi_d) / ROLL_LAG_S;
        (phi, phi_d, phi_dd)
    }

    /// The closed-form motion of `phase` at `t_s`.
    fn kinematics(&self, phase: &Phase, t_s: f64) -> Kinematics {
        let seg = &phase.segment;
        let tau_s = (t_s - phase.start_s).max(0.0);
        let yaw_rate_radps = seg.yaw_rate_radps + seg.yaw_accel_radps2 * tau_s;
        let (speed_mps, speed_rate_mps2, speed_jerk_mps3, travelled_m) = match self.radius_m {
            Some(r) => (
                r * yaw_rate_radps,
                r * seg.yaw_accel_radps2,
                0.0,
                r * abs_linear_integral(seg.yaw_rate_radps, seg.yaw_accel_radps2, tau_s),
            ),
            None => {
                let (v, a) = seg.vehicle_speed(phase.speed_mps, tau_s);
                let stopped = seg
                    .vehicle_stop_s(phase.speed_mps)
                    .is_some_and(|stop_s| stop_s <= tau_s);
                let j = if stopped { 0.0 } else { seg.jerk_mps3 };
                (v, a, j, seg.vehicle_distance_m(phase.speed_mps, tau_s))
            }
        };
        Kinematics {
            speed_mps,
            speed_rate_mps2,
            yaw_rad: phase.yaw_rad + seg.yaw_change_rad(tau_s),
            yaw_rate_radps,
            pitch_rad: phase.pitch_rad + seg.pitch_change_rad(tau_s),
            pitch_rate_radps: seg.pitch_rate_radps + seg.pitch_accel_radps2 * tau_s,
            speed_jerk_mps3,
            yaw_accel_radps2: seg.yaw_accel_radps2,
            pitch_accel_radps2: seg.pitch_accel_radps2,
            distance_m: phase.distance_m + travelled_m,
            gnss_visible: seg.gnss_visible,
        }
    }

    /// Velocity in NED of the current phase at `t_s`, m/s: the IMU's, without the vibration
    /// (whose displacement is added to the position in closed form).
    fn velocity_ned(&self, t_s: f64) -> Vector3<f64> {
        let k = self.kinematics(&self.phase, t_s);
        if self.effects {
            let m = self.vehicle_motion(&self.phase, &k, t_s);
            return m.vel_ned
                + m.nav_from_vehicle * m.rate_nv_vehicle.cross(&self.lever_arm_vehicle_m);
        }
        let (sy, cy) = k.yaw_rad.sin_cos();
        let (sp, cp) = k.pitch_rad.sin_cos();
        k.speed_mps * Vector3::new(cp * cy, cp * sy, -sp)
    }

    /// Whether the current phase keeps the IMU still, so that the position needs no
    /// integration.
    fn phase_is_still(&self) -> bool {
        let seg = &self.phase.segment;
        match self.radius_m {
            Some(r) => r == 0.0 || (seg.yaw_rate_radps == 0.0 && seg.yaw_accel_radps2 == 0.0),
            None => seg.vehicle_stop_s(self.phase.speed_mps) == Some(0.0),
        }
    }

    /// Integrates latitude, longitude and height from `self.t_s` to `until_s` (both within the
    /// current phase) with classical RK4 in equal sub-steps of at most [`MAX_STEP_S`].
    fn integrate_position(&mut self, until_s: f64) {
        let span_s = until_s - self.t_s;
        if span_s <= 0.0 || self.phase_is_still() {
            return;
        }
        // Bounded: span_s is finite and the caller advances by finite amounts.
        let steps = (span_s / MAX_STEP_S).ceil().max(1.0);
        let h = span_s / steps;
        let t0 = self.t_s;
        // Integrated as offsets from the start point: small numbers keep more digits of the
        // tiny increments than the absolute latitude and longitude would.
        let (lat0, lon0) = (self.scenario.start.lat_rad, self.scenario.start.lon_rad);
        let mut y = Vector3::new(self.dlat_rad, self.dlon_rad, self.height_m);
        let rates = |y: &Vector3<f64>, v: &Vector3<f64>| {
            Vector3::from(earth::position_rates(lat0 + y.x, y.z, (*v).into()))
        };
        let mut v_start = self.velocity_ned(t0);
        let mut i = 0.0;
        while i < steps {
            let t = t0 + i * h;
            let v_mid = self.velocity_ned(t + 0.5 * h);
            let v_end = self.velocity_ned(t + h);
            let k1 = rates(&y, &v_start);
            let k2 = rates(&(y + 0.5 * h * k1), &v_mid);
            let k3 = rates(&(y + 0.5 * h * k2), &v_mid);
            let k4 = rates(&(y + h * k3), &v_end);
            y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            v_start = v_end;
            i += 1.0;
        }
        self.dlat_rad = y.x;
        self.dlon_rad = y.y;
        self.height_m = y.z;
        self.lat_rad = lat0 + y.x;
        self.lon_rad = wrap_pi(lon0 + y.y);
    }

    /// The vehicle frame's motion for `k`, with the roll of [`Trajectory::roll`] and sideslip
    /// `β = −k_β·a_lat` from the lateral acceleration `a_lat = s·ψ̇` (positive coefficients:
    /// out of the turn), the course `χ = ψ + β`:
    /// `v^n = s·[cos θ cos χ, cos θ sin χ, −sin θ]` and its derivative, and
    /// `ω_nv^v = [φ̇ − ψ̇ sin θ, θ̇ cos φ + ψ̇ sin φ cos θ, ψ̇ cos φ cos θ − θ̇ sin φ]` (ZYX Euler
    /// rates) with its derivative, from the closed-form angles' first and second derivatives.
    fn vehicle_motion(&self, phase: &Phase, k: &Kinematics, t_s: f64) -> VehicleMotion {
        let fx = &self.scenario.realism.vehicle;
        let (s, a) = (k.speed_mps, k.speed_rate_mps2);
        let (r, rd) = (k.yaw_rate_radps, k.yaw_accel_radps2);
        // Lateral acceleration and its rate.
        let (lat, lat_d) = (s * r, a * r + s * rd);
        let (phi, phi_d, phi_dd) = self.roll(phase, k, t_s);
        let kb = fx.sideslip_per_lateral_accel_rad;
        let (chi, chi_d) = (k.yaw_rad - kb * lat, r - kb * lat_d);
        let (theta_d, theta_dd) = (k.pitch_rate_radps, k.pitch_accel_radps2);
        let (sc, cc) = chi.sin_cos();
        let (sp, cp) = k.pitch_rad.sin_cos();
        let (sf, cf) = phi.sin_cos();
        let along = Vector3::new(cp * cc, cp * sc, -sp);
        let along_rate = theta_d * Vector3::new(-sp * cc, -sp * sc, -cp)
            + chi_d * Vector3::new(-cp * sc, cp * cc, 0.0);
        let rate = Vector3::new(
            phi_d - r * sp,
            theta_d * cf + r * sf * cp,
            r * cf * cp - theta_d * sf,
        );
        let rate_dot = Vector3::new(
            phi_dd - rd * sp - r * theta_d * cp,
            theta_dd * cf - theta_d * phi_d * sf + rd * sf * cp + r * phi_d * cf * cp
                - r * theta_d * sf * sp,
            rd * cf * cp
                - r * phi_d * sf * cp
                - r * theta_d * cf * sp
                - theta_dd * sf
                - theta_d * phi_d * cf,
        );
        VehicleMotion {
            nav_from_vehicle: UnitQuaternion::from_euler_angles(phi, k.pitch_rad, k.yaw_rad),
            rate_nv_vehicle: rate,
            rate_nv_vehicle_dot: rate_dot,
            vel_ned: s * along,
            accel_ned: a * along + s * along_rate,
        }
    }

    /// The full truth at `t_s` with the scenario's kinematic effects: the IMU at
    /// `p = l + δr(t)` from the reference point (lever arm and vibration displacement, vehicle
    /// axes), so `v = v_ref + C_v^n·(ω × p + ṗ)` and
    /// `a = a_ref + C_v^n·(ω̇ × p + ω × (ω × p) + 2ω × ṗ + p̈)` (ω = ω_nv^v); the body turned
    /// by the mount's vibration angles α(t): `C_b^n = C_v^n·C_m^v(α)·C_b^v`, so
    /// `ω_nb^b = C_v^b·... = C_m^b·(C_v^m·ω_nv^v + ω_vm^m)`, ω_vm^m the ZYX Euler rates of α.
    fn truth_with_effects(&self, t_s: f64) -> TruthState {
        let k = self.kinematics(&self.phase, t_s);
        let m = self.vehicle_motion(&self.phase, &k, t_s);
        let vib = self
            .vibration
            .at(t_s, k.speed_mps, k.speed_rate_mps2, k.speed_jerk_mps3);
        let dr = Vector3::from(vib.displacement_m);
        let p = self.lever_arm_vehicle_m + dr;
        let p_d = Vector3::from(vib.velocity_mps);
        let p_dd = Vector3::from(vib.accel_mps2);
        let w = m.rate_nv_vehicle;
        let c = m.nav_from_vehicle;
        let vel_ned = m.vel_ned + c * (w.cross(&p) + p_d);
        let accel_ned = m.accel_ned
            + c * (m.rate_nv_vehicle_dot.cross(&p)
                + w.cross(&w.cross(&p))
                + 2.0 * w.cross(&p_d)
                + p_dd);
        let [ax, ay, az] = vib.angle_rad;
        let [axd, ayd, azd] = vib.angle_rate_radps;
        let vehicle_from_mount = UnitQuaternion::from_euler_angles(ax, ay, az);
        let (sx, cx) = ax.sin_cos();
        let (sy, cy) = ay.sin_cos();
        let rate_vm_mount = Vector3::new(
            axd - azd * sy,
            ayd * cx + azd * sx * cy,
            azd * cx * cy - ayd * sx,
        );
        let nav_from_body = c * vehicle_from_mount * self.vehicle_from_body;
        let rate_nb_body =
            self.vehicle_from_body.inverse() * (vehicle_from_mount.inverse() * w + rate_vm_mount);
        // The vibration's displacement, in closed form on top of the integrated position.
        let offset = c * dr;
        let (lat0, h0) = (self.lat_rad, self.height_m);
        let lat = lat0 + offset.x / (earth::meridian_radius_m(lat0) + h0);
        let lon = wrap_pi(
            self.lon_rad + offset.y / ((earth::transverse_radius_m(lat0) + h0) * lat0.cos()),
        );
        let h = h0 - offset.z;
        self.assemble(
            t_s,
            &k,
            (lat, lon, h),
            vel_ned,
            accel_ned,
            nav_from_body,
            rate_nb_body,
        )
    }

    /// The full truth at `t_s`, which lies in the current phase, at the current position.
    fn truth_at(&self, t_s: f64) -> TruthState {
        if self.effects {
            return self.truth_with_effects(t_s);
        }
        let k = self.kinematics(&self.phase, t_s);
        let (sy, cy) = k.yaw_rad.sin_cos();
        let (sp, cp) = k.pitch_rad.sin_cos();
        // Unit vector along the vehicle's x axis in NED and its rate.
        let along = Vector3::new(cp * cy, cp * sy, -sp);
        let along_rate = k.pitch_rate_radps * Vector3::new(-sp * cy, -sp * sy, -cp)
            + k.yaw_rate_radps * Vector3::new(-cp * sy, cp * cy, 0.0);
        let vel_ned = k.speed_mps * along;
        let accel_ned = k.speed_rate_mps2 * along + k.speed_mps * along_rate;

        let nav_from_vehicle = UnitQuaternion::from_euler_angles(0.0, k.pitch_rad, k.yaw_rad);
        let nav_from_body = nav_from_vehicle * self.vehicle_from_body;
        // Euler rates to vehicle-frame rates with roll zero (see the module doc).
        let rate_nv_vehicle = Vector3::new(
            -k.yaw_rate_radps * sp,
            k.pitch_rate_radps,
            k.yaw_rate_radps * cp,
        );
        let rate_nb_body = self.vehicle_from_body.inverse() * rate_nv_vehicle;
        let position = (self.lat_rad, self.lon_rad, self.height_m);
        self.assemble(
            t_s,
            &k,
            position,
            vel_ned,
            accel_ned,
            nav_from_body,
            rate_nb_body,
        )
    }

    /// The truth from the IMU's position (lat, lon rad, h m), NED velocity and acceleration,
    /// attitude and body rate relative to NED: ω_ib^b and f^b follow (module doc).
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        &self,
        t_s: f64,
        k: &Kinematics,
        (lat, lon, h): (f64, f64, f64),
        vel_ned: Vector3<f64>,
        accel_ned: Vector3<f64>,
        nav_from_body: UnitQuaternion<f64>,
        rate_nb_body: Vector3<f64>,
    ) -> TruthState {
        let body_from_nav = nav_from_body.inverse();
        let earth_rate = Vector3::from(earth::earth_rate_ned_radps(lat));
        let transport = Vector3::from(earth::transport_rate_ned_radps(lat, h, vel_ned.into()));
        let gravity = Vector3::from(earth::gravity_ned_mps2(lat, h));
        let rate_ib_body = rate_nb_body + body_from_nav * (earth_rate + transport);
        let coriolis = (2.0 * earth_rate + transport).cross(&vel_ned);
        let specific_force_body = body_from_nav * (accel_ned + coriolis - gravity);

        let (roll, pitch, yaw) = nav_from_body.euler_angles();
        let q = nav_from_body.into_inner();
        let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
        TruthState {
            t_s,
            lat_rad: lat,
            lon_rad: lon,
            height_m: h,
            vel_ned_mps: vel_ned.into(),
            q_nav_from_body: [sign * q.w, sign * q.i, sign * q.j, sign * q.k],
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
            rate_body_radps: rate_ib_body.into(),
            specific_force_body_mps2: specific_force_body.into(),
            distance_m: k.distance_m,
            temperature_c: self.scenario.temperature.at(t_s),
            gnss_visible: k.gnss_visible && !self.scenario.in_outage(t_s),
            multipath_ned_m: self.scenario.multipath_ned_m(t_s),
        }
    }
}

/// What follows the last segment (without repeat): no accelerations and no pitch rate; the
/// yaw rate and the sky stay as they were at the end of `last`.
fn hold_after(last: &Segment) -> Segment {
    Segment {
        yaw_rate_radps: last.end_yaw_rate_radps(),
        gnss_visible: last.gnss_visible,
        ..Segment::new(HOLD_PIECE_S)
    }
}

/// A unit quaternion from a row-major matrix that must be a proper rotation.
fn rotation_from_rows(m: [[f64; 3]; 3]) -> Result<UnitQuaternion<f64>, TrajectoryError> {
    if m.iter().flatten().any(|x| !x.is_finite()) {
        return Err(TrajectoryError::Mounting("an element is not finite"));
    }
    let r = Matrix3::from_fn(|i, j| m[i][j]);
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if off > ROTATION_TOLERANCE {
        return Err(TrajectoryError::Mounting("its columns are not orthonormal"));
    }
    if r.determinant() <= 0.0 {
        return Err(TrajectoryError::Mounting(
            "it is a reflection (determinant < 0)",
        ));
    }
    Ok(UnitQuaternion::from_matrix(&r))
}

/// `∫₀^τ |w₀ + a·u| du`, for the distance a turntable's rim covers while its rate changes sign.
fn abs_linear_integral(w0: f64, a: f64, tau_s: f64) -> f64 {
    let integral = |u: f64| w0 * u + 0.5 * a * u * u;
    if a != 0.0 {
        let zero_s = -w0 / a;
        if zero_s > 0.0 && zero_s < tau_s {
            let first = integral(zero_s);
            return first.abs() + (integral(tau_s) - first).abs();
        }
    }
    integral(tau_s).abs()
}

/// `angle_rad` wrapped into `[−π, π)`.
fn wrap_pi(angle_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..PI).contains(&angle_rad) {
        angle_rad
    } else {
        (angle_rad + PI).rem_euclid(TAU) - PI
    }
}

fn blank_state() -> TruthState {
    TruthState {
        t_s: 0.0,
        lat_rad: 0.0,
        lon_rad: 0.0,
        height_m: 0.0,
        vel_ned_mps: [0.0; 3],
        q_nav_from_body: [1.0, 0.0, 0.0, 0.0],
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: 0.0,
        rate_body_radps: [0.0; 3],
        specific_force_body_mps2: [0.0; 3],
        distance_m: 0.0,
        temperature_c: 0.0,
        gnss_visible: false,
        multipath_ned_m: [0.0; 3],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn mounting_must_be_a_rotation() {
        let s = Scenario::builtin("static").unwrap();
        assert!(Trajectory::new(&s, IDENTITY).is_ok());
        let mirror = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(matches!(
            Trajectory::new(&s, mirror),
            Err(TrajectoryError::Mounting(_))
        ));
        let scaled = [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(Trajectory::new(&s, scaled).is_err());
        let nan = [[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(Trajectory::new(&s, nan).is_err());
    }

    #[test]
    fn time_only_goes_forward() {
        let s = Scenario::builtin("urban").unwrap();
        let mut t = Trajectory::new(&s, IDENTITY).unwrap();
        let at_30 = t.advance_to(30.0);
        assert_eq!(t.advance_to(10.0), at_30);
        assert_eq!(t.advance_to(f64::NAN), at_30);
        assert_eq!(t.advance_to(f64::INFINITY), at_30);
        assert_eq!(t.state(), at_30);
        assert!(t.advance_to(31.0).t_s == 31.0);
    }

    #[test]
    fn wrap_and_abs_integral() {
        use std::f64::consts::PI;
        assert_eq!(wrap_pi(0.5), 0.5);
        assert!((wrap_pi(3.0 * PI) + PI).abs() < 1e-12);
        assert!((wrap_pi(-3.5 * PI) - 0.5 * PI).abs() < 1e-12);
        // Rate from +1 to −1 over 2 s: covers 1 rad of rim angle, not 0.
        assert!((abs_linear_integral(1.0, -1.0, 2.0) - 1.0).abs() < 1e-15);
        assert_eq!(abs_linear_integral(-2.0, 0.0, 3.0), 6.0);
    }

    #[test]
    fn speed_never_negative_and_distance_grows() {
        let text = "name = \"brake\"\nduration_s = 20\n[start]\nspeed_mps = 5\n\
                    [[segment]]\nduration_s = 10\naccel_mps2 = -1\n";
        let s = Scenario::from_toml_str(text).unwrap();
        let mut t = Trajectory::new(&s, IDENTITY).unwrap();
        let mut last_m = 0.0;
        for i in 1..=200 {
            let truth = t.advance_to(f64::from(i) * 0.1);
            assert!(truth.vel_ned_mps[0] >= 0.0);
            assert!(truth.distance_m >= last_m);
            last_m = truth.distance_m;
        }
        assert_eq!(t.state().vel_ned_mps, [0.0; 3]);
        assert!((last_m - 12.5).abs() < 1e-12, "{last_m}");
    }
}
