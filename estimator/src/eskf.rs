//! The secondary filter's error-state Kalman filter: 27 error states over position, velocity,
//! attitude, the IMU's residual errors, the odometer's scale factor, the IMU's mounting error
//! and the GNSS receiver's correlated position error, with the covariance propagated from a
//! transition matrix accumulated over several IMU samples.
//!
//! Error states (`x̂ − x` for the navigation states, `x − x̂` owed to the sensors), in this
//! order, all resolved in NED unless said:
//!
//! | index | state | unit |
//! | --- | --- | --- |
//! | 0..3 | position error `δr` north, east, down | m |
//! | 3..6 | velocity error `δv` | m/s |
//! | 6..9 | attitude error `φ` (phi-angle: `Ĉ_b^n = (I − [φ×])·C_b^n`) | rad |
//! | 9..12 | gyro bias still owed, FRD | rad/s |
//! | 12..15 | accelerometer bias still owed, FRD | m/s² |
//! | 15..18 | gyro scale-factor error still owed, FRD | 1 |
//! | 18..21 | accelerometer scale-factor error still owed, FRD | 1 |
//! | 21 | odometer scale-factor error still owed (`s_measured = (1 + k)·s_true`) | 1 |
//! | 22..24 | mounting error still owed: pitch, yaw of the vehicle frame against the body frame (`C_v^b = (I − [δμ×])·Ĉ_v^b`, `δμ = (0, δμ_pitch, δμ_yaw)`) | rad |
//! | 24..27 | GNSS position bias still owed, NED: the receiver's correlated error (`r̃ = r + b + w`) | m |
//!
//! The mounting's roll is not a state: nothing in the vehicle frame observes it (the
//! constraint and the odometer see the forward axis, and a roll about it changes neither).
//!
//! Continuous error dynamics (Shin, *Estimation techniques for low-cost inertial navigation*,
//! 2005, §2.3, the model KF-GINS implements; Groves 2013 §14.2.4 gives the same in its own
//! notation), with `δω = δb_g + diag(ω^b)·δs_g` and `δf = δb_a + diag(f^b)·δs_a`:
//!
//! - `δṙ = δv` (the transport-rate terms of `δṙ` are below a land vehicle's resolution);
//! - `δv̇ = [f^n×]·φ + C_b^n·δf − (2ω_ie^n + ω_en^n) × δv + (2g/R)·δr_D·e_D`;
//! - `φ̇ = −ω_in^n × φ + δω_in^n(δv) − C_b^n·δω`;
//! - each sensor state a first-order Gauss–Markov process `ẋ = −x/T + w`, `q = 2σ²/T`, or a
//!   random walk when its correlation time is infinite;
//! - the mounting error a random constant (`δμ̇ = 0`): no navigation state depends on it, only
//!   the measurements in the vehicle frame (the land-vehicle constraint, the odometer) see it;
//! - the GNSS position bias a first-order Gauss–Markov process per axis (the correlation time
//!   of `filter.gnss_position_correlation_time_s`, the steady sigma the correlated part of the
//!   receiver's), or frozen at zero for a receiver taken as white;
//! - the odometer's scale factor a random walk of [`ODOMETER_SCALE_WALK_PER_SQRT_S`] (tyre
//!   pressure and wear change it slowly), seen only by the odometer.
//!
//! Why the covariance is not propagated at every IMU sample: `Φ·P·Φᵀ` for 27 states costs
//! about 39 000 multiply-adds, two hundred times the strapdown step. Instead each sample adds its
//! `F·dt` to `A = ∫F dt` (the ten non-zero 3×3 blocks and the sensor diagonal: under a
//! hundred additions), and once per covariance interval (by default 50 ms) and always before a
//! measurement `Φ = I + A + A²/2` and `P ← Φ·(P + Q/2)·Φᵀ + Q/2` run, the latter with the
//! block structure of `Φ` (the sensor errors evolve on their own), a third of the dense cost,
//! and `Φ` itself built by blocks (`A²` needs the navigation block's products only).
//! Over such an interval the error dynamics of a land vehicle are nearly constant, so the
//! result differs from per-sample propagation by terms of second order in the interval
//! (measured in the tests; the accuracy figures in docs/estimator.md are with it).

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use crate::earth;
use crate::strapdown::NavState;

mod sensor_errors;

pub use sensor_errors::{ErrorDrift, ImuNoise, SensorErrors};

/// Number of error states.
pub const N: usize = 27;
/// Navigation error states (position, velocity, attitude).
const NAV: usize = 9;
/// Sensor error states.
const SENSOR: usize = N - NAV;
/// Index of the position error block.
pub const POS: usize = 0;
/// Index of the velocity error block.
pub const VEL: usize = 3;
/// Index of the attitude error block.
pub const ATT: usize = 6;
/// Index of the gyro bias block.
pub const GYRO_BIAS: usize = 9;
/// Index of the accelerometer bias block.
pub const ACCEL_BIAS: usize = 12;
/// Index of the gyro scale-factor block.
pub const GYRO_SCALE: usize = 15;
/// Index of the accelerometer scale-factor block.
pub const ACCEL_SCALE: usize = 18;
/// Index of the odometer's scale-factor error (one state).
pub const ODOMETER_SCALE: usize = 21;
/// Index of the mounting-error block: the pitch and yaw of the small rotation `δμ` still owed
/// to the estimated vehicle-from-body rotation, `C_v^b = (I − [δμ×])·Ĉ_v^b` (two states; its
/// roll is unobservable and not estimated).
pub const MOUNT: usize = 22;
/// Index of the GNSS position bias block (north, east, down).
pub const GNSS_BIAS: usize = 24;
/// The odometer scale factor's random walk, 1/√s: 0.06 % after an hour, what a tyre's
/// warming changes its rolling radius by.
pub const ODOMETER_SCALE_WALK_PER_SQRT_S: f64 = 1e-5;

/// Error-state vector.
pub type StateVector = SVector<f64, N>;
/// Error-state covariance.
pub type Covariance = SMatrix<f64, N, N>;

/// Smallest variance a diagonal element may fall to before it counts as a repair.
const MIN_VARIANCE: f64 = 1e-30;

/// What a measurement update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// Fused; the normalised innovation squared over its gate.
    Accepted {
        /// `νᵀ·S⁻¹·ν / gate` (< 1).
        test_ratio: f64,
    },
    /// Rejected by the gate; nothing changed.
    Rejected {
        /// `νᵀ·S⁻¹·ν / gate` (≥ 1).
        test_ratio: f64,
    },
    /// The innovation covariance was not invertible or not finite; nothing changed.
    Singular,
}

/// The error-state filter: covariance, accumulated transition, and the sensor errors fed back.
#[derive(Debug, Clone)]
pub struct ErrorStateFilter {
    p: Covariance,
    /// ∫F dt since the last flush.
    a: Covariance,
    q_diag: StateVector,
    accumulated_s: f64,
    noise: ImuNoise,
    sensor: SensorErrors,
    frozen: [bool; N],
    /// The GNSS position bias's correlation time, s (0: no bias states), and steady sigma
    /// per axis, m.
    gnss_bias_time_constant_s: f64,
    gnss_bias_sigma_m: Vector3<f64>,
    /// Covariance elements repaired (negative or non-finite variances, asymmetry beyond
    /// rounding).
    pub covariance_repairs: u64,
}

/// Inputs of one propagation step: the state and the corrected sensor values over it.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// Navigation state at the end of the step.
    pub nav: &'a NavState,
    /// Corrected angular rate ω_ib^b over the step, FRD, rad/s.
    pub rate_body_radps: Vector3<f64>,
    /// Corrected specific force f^b over the step, FRD, m/s².
    pub specific_force_body_mps2: Vector3<f64>,
    /// Step length, s.
    pub dt_s: f64,
    /// 1 for each body axis whose specific force an accelerometer measures, 0 for one that is
    /// synthesised from the estimated attitude (the reduced set): an attitude error makes a
    /// velocity error only through measured axes, `F_vφ = C·diag(m)·Cᵀ·[f^n×]`.
    pub measured_accel_axes: Vector3<f64>,
    /// Extra attitude and velocity noise variance for this step (saturated samples), rad²
    /// and m²/s².
    pub extra_variance: (f64, f64),
}

impl ErrorStateFilter {
    /// A filter with covariance `p0` (symmetrised) and sensor errors `sensor`.
    pub fn new(p0: Covariance, noise: ImuNoise, sensor: SensorErrors) -> Self {
        let mut filter = Self {
            p: p0,
            a: Covariance::zeros(),
            q_diag: StateVector::zeros(),
            accumulated_s: 0.0,
            noise,
            sensor,
            frozen: [false; N],
            gnss_bias_time_constant_s: 0.0,
            gnss_bias_sigma_m: Vector3::zeros(),
            covariance_repairs: 0,
        };
        filter.frozen[GNSS_BIAS..GNSS_BIAS + 3].fill(true);
        filter.freeze_fixed_states();
        filter.symmetrise();
        filter
    }

    /// The covariance, as of the last [`ErrorStateFilter::flush`].
    pub fn covariance(&self) -> &Covariance {
        &self.p
    }

    /// Replaces the covariance (a reset); fixed sensor states keep zero variance.
    pub fn set_covariance(&mut self, p: Covariance) {
        self.p = p;
        self.a = Covariance::zeros();
        self.q_diag = StateVector::zeros();
        self.accumulated_s = 0.0;
        self.freeze_fixed_states();
        self.symmetrise();
    }

    /// Models the receiver's correlated position error as a Gauss–Markov bias of correlation
    /// time `time_constant_s` and steady sigma `sigma_m` per axis (NED); a time constant that
    /// is not positive and finite freezes the bias at zero (a white receiver). Call again with
    /// a new sigma when the receiver reports one: the driving noise follows it.
    pub fn set_gnss_bias_model(&mut self, time_constant_s: f64, sigma_m: Vector3<f64>) {
        let active = time_constant_s.is_finite()
            && time_constant_s > 0.0
            && sigma_m.iter().all(|s| s.is_finite() && *s >= 0.0);
        let states = GNSS_BIAS..GNSS_BIAS + 3;
        if active {
            self.gnss_bias_time_constant_s = time_constant_s;
            self.gnss_bias_sigma_m = sigma_m;
            self.frozen[states].fill(false);
        } else {
            self.gnss_bias_time_constant_s = 0.0;
            self.frozen[states].fill(true);
            self.freeze_fixed_states();
        }
    }

    /// Sets the receiver's bias estimate to zero (the position was just set to a fix, which
    /// holds whatever bias there is); its variance is the caller's.
    pub fn forget_gnss_bias(&mut self) {
        self.sensor.gnss_position_bias_ned_m = Vector3::zeros();
    }

    /// Whether the GNSS position bias is estimated.
    pub fn gnss_bias_active(&self) -> bool {
        self.gnss_bias_time_constant_s > 0.0
    }

    /// The sensor errors fed back so far.
    pub fn sensor_errors(&self) -> &SensorErrors {
        &self.sensor
    }

    /// Replaces the sensor errors (a restart from saved values).
    pub fn set_sensor_errors(&mut self, sensor: SensorErrors) {
        self.sensor = sensor;
    }

    /// Seconds of propagation accumulated but not yet applied to the covariance.
    pub fn pending_s(&self) -> f64 {
        self.accumulated_s
    }

    /// Multiplies one step's `I + F·dt` into the accumulated transition and adds its process
    /// noise. Allocation-free, a fixed amount of arithmetic.
    pub fn accumulate(&mut self, step: &StepInput<'_>) {
        let dt = step.dt_s;
        let nav = step.nav;
        let c = nav.q_nav_from_body.to_rotation_matrix().into_inner();
        let w = step.rate_body_radps;
        let f = step.specific_force_body_mps2;
        let f_ned = c * f;
        let w_ie = earth::earth_rate_ned_radps(nav.lat_rad);
        let w_en = earth::transport_rate_ned_radps(nav.lat_rad, nav.height_m, &nav.vel_ned_mps);
        let w_in = w_ie + w_en;
        let rm_h = earth::meridian_radius_m(nav.lat_rad) + nav.height_m;
        let rn_h = earth::transverse_radius_m(nav.lat_rad) + nav.height_m;
        let gravity = earth::normal_gravity_mps2(nav.lat_rad, nav.height_m);

        let mut f_vr = Matrix3::zeros();
        f_vr[(2, 2)] = 2.0 * gravity / (rm_h * rn_h).sqrt();
        // The reduced set's synthesised axes depend on the estimated velocity too
        // (`δf^b = P·[(ω_ib + ω_ie)×]·C_n^b·δv`, `P` those axes): that term in `F` was measured
        // and not kept (the paper's set on the hard drive: aided RMS worst 3.2 -> 4.4 m, the
        // urban outages within ±4 %; docs/decisions.md).
        let f_vv = -skew(&(2.0 * w_ie + w_en));
        let f_vphi =
            c * Matrix3::from_diagonal(&step.measured_accel_axes) * c.transpose() * skew(&f_ned);
        let f_phiphi = -skew(&w_in);
        let mut f_phiv = Matrix3::zeros();
        f_phiv[(0, 1)] = 1.0 / rn_h;
        f_phiv[(1, 0)] = -1.0 / rm_h;
        f_phiv[(2, 1)] = -nav.lat_rad.tan() / rn_h;
        let c_diag_f = c * Matrix3::from_diagonal(&f);
        let c_diag_w = c * Matrix3::from_diagonal(&w);

        let processes = self.drift_models();
        // ∫F dt over the interval, block by block (the other blocks of F are zero).
        let mut add = |row: usize, col: usize, block: &Matrix3<f64>| {
            let mut view = self.a.fixed_view_mut::<3, 3>(row, col);
            view += block * dt;
        };
        add(POS, VEL, &Matrix3::identity());
        add(VEL, POS, &f_vr);
        add(VEL, VEL, &f_vv);
        add(VEL, ATT, &f_vphi);
        add(VEL, ACCEL_BIAS, &c);
        add(VEL, ACCEL_SCALE, &c_diag_f);
        add(ATT, VEL, &f_phiv);
        add(ATT, ATT, &f_phiphi);
        add(ATT, GYRO_BIAS, &-c);
        add(ATT, GYRO_SCALE, &-c_diag_w);
        for (index, process) in processes {
            add(
                index,
                index,
                &Matrix3::from_diagonal_element(-process.inverse_time_constant()),
            );
        }

        let (extra_att, extra_vel) = step.extra_variance;
        let arw2 = self.noise.gyro_arw_rad_per_sqrt_s.powi(2);
        let vrw2 = self.noise.accel_vrw_mps_per_sqrt_s.powi(2);
        for k in 0..3 {
            self.q_diag[VEL + k] += vrw2 * dt + extra_vel;
            self.q_diag[ATT + k] += arw2 * dt + extra_att;
            for (index, process) in processes {
                if !self.frozen[index + k] {
                    self.q_diag[index + k] += process.noise_density() * dt;
                }
            }
        }
        if !self.frozen[ODOMETER_SCALE] {
            self.q_diag[ODOMETER_SCALE] += ODOMETER_SCALE_WALK_PER_SQRT_S.powi(2) * dt;
        }
        if self.gnss_bias_time_constant_s > 0.0 {
            let tau = self.gnss_bias_time_constant_s;
            for k in 0..3 {
                let i = GNSS_BIAS + k;
                if !self.frozen[i] {
                    self.a[(i, i)] -= dt / tau;
                    self.q_diag[i] += 2.0 * self.gnss_bias_sigma_m[k].powi(2) / tau * dt;
                }
            }
        }
        self.accumulated_s += dt;
    }

    /// Applies the accumulated transition: `P ← Φ·(P + Q/2)·Φᵀ + Q/2` (trapezoidal noise),
    /// then starts a new accumulation. Returns whether the covariance needed a repair.
    pub fn flush(&mut self) -> bool {
        if self.accumulated_s == 0.0 {
            return false;
        }
        // With Φ = [[Φnn, Φns], [0, Φss]] (the sensor errors evolve on their own, each
        // decaying by itself, so Φss is diagonal), Φ·P·Φᵀ takes a third of the dense product's
        // multiplications:
        //   P'nn = (Φnn·Pnn + Φns·Psn)·Φnnᵀ + (Φnn·Pns + Φns·Pss)·Φnsᵀ
        //   P'ns = (Φnn·Pns + Φns·Pss)·Φss,   P'ss = Φss·Pss·Φss.
        // Φ = e^A ≈ I + A + A²/2 with A = ∫F dt: F changes little over the interval, and the
        // third-order term is below 1e-6 of the first at 20 ms.
        // Φ's blocks from A's: with A = [[Ann, Ans], [0, D]] (D diagonal),
        //   Φnn = I + Ann + Ann²/2,   Φns = Ans + (Ann·Ans + Ans·D)/2,   Φss = 1 + D + D²/2,
        // a tenth of the multiplications of the dense A² (19 683 for 27 states).
        let a_nn = self.a.fixed_view::<NAV, NAV>(0, 0);
        let a_ns = self.a.fixed_view::<NAV, SENSOR>(0, NAV);
        let d = self.a.fixed_view::<SENSOR, SENSOR>(NAV, NAV).diagonal();
        let phi_nn = SMatrix::<f64, NAV, NAV>::identity() + a_nn + a_nn * a_nn * 0.5;
        let a_ns_d = SMatrix::<f64, NAV, SENSOR>::from_fn(|i, j| a_ns[(i, j)] * d[j]);
        let phi_ns = a_ns + (a_nn * a_ns + a_ns_d) * 0.5;
        let phi_ss = d.map(|x| 1.0 + x + 0.5 * x * x);
        for i in 0..N {
            self.p[(i, i)] += 0.5 * self.q_diag[i];
        }
        let p_nn = self.p.fixed_view::<NAV, NAV>(0, 0);
        let p_ns = self.p.fixed_view::<NAV, SENSOR>(0, NAV);
        let p_ss = self.p.fixed_view::<SENSOR, SENSOR>(NAV, NAV);
        let a = phi_nn * p_nn + phi_ns * p_ns.transpose();
        let b = phi_nn * p_ns + phi_ns * p_ss;
        let new_nn = a * phi_nn.transpose() + b * phi_ns.transpose();
        let new_ns = SMatrix::<f64, NAV, SENSOR>::from_fn(|i, j| b[(i, j)] * phi_ss[j]);
        let new_ss =
            SMatrix::<f64, SENSOR, SENSOR>::from_fn(|i, j| p_ss[(i, j)] * phi_ss[i] * phi_ss[j]);
        self.p.fixed_view_mut::<NAV, NAV>(0, 0).copy_from(&new_nn);
        self.p
            .fixed_view_mut::<NAV, SENSOR>(0, NAV)
            .copy_from(&new_ns);
        self.p
            .fixed_view_mut::<SENSOR, NAV>(NAV, 0)
            .copy_from(&new_ns.transpose());
        self.p
            .fixed_view_mut::<SENSOR, SENSOR>(NAV, NAV)
            .copy_from(&new_ss);
        for i in 0..N {
            self.p[(i, i)] += 0.5 * self.q_diag[i];
        }
        self.a = Covariance::zeros();
        self.q_diag = StateVector::zeros();
        self.accumulated_s = 0.0;
        self.condition(false)
    }

    /// The transition over the pending interval, `Φ = e^A ≈ I + A + A²/2`, `A = ∫F dt`, dense:
    /// what [`ErrorStateFilter::flush`] computes by blocks.
    #[cfg(test)]
    fn transition(&self) -> Covariance {
        Covariance::identity() + self.a + self.a * self.a * 0.5
    }

    /// Measurement update `z = H·x + v`, `v ~ N(0, R)`, gated at `gate` (the chi-square
    /// quantile for `M` degrees of freedom; `f64::INFINITY` for none). On acceptance the
    /// error estimate is fed back into `nav` and the sensor errors, and the error state is
    /// zero again. Flush before calling (the caller knows when it is due).
    pub fn update<const M: usize>(
        &mut self,
        nav: &mut NavState,
        z: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        gate: f64,
    ) -> UpdateOutcome {
        let ph_t = self.p * h.transpose();
        let s = h * ph_t + r;
        let Some(s_inv) = s.try_inverse() else {
            return UpdateOutcome::Singular;
        };
        let nis = (z.transpose() * s_inv * z)[(0, 0)];
        if !nis.is_finite() || nis < 0.0 {
            return UpdateOutcome::Singular;
        }
        let test_ratio = nis / gate;
        if test_ratio >= 1.0 {
            return UpdateOutcome::Rejected { test_ratio };
        }
        let k = ph_t * s_inv;
        let dx = k * z;
        // P − K·S·Kᵀ (= (I − K·H)·P), symmetrised and conditioned after: a tenth of the
        // Joseph form's cost, and the conditioning catches what rounding could break.
        self.p -= k * s * k.transpose();
        self.condition(true);
        self.feed_back(nav, &dx);
        UpdateOutcome::Accepted { test_ratio }
    }

    /// Applies an error estimate: `r ← r̂ − δr`, `v ← v̂ − δv`, `q ← q(φ) ⊗ q̂`, sensor errors
    /// plus what is owed.
    fn feed_back(&mut self, nav: &mut NavState, dx: &StateVector) {
        let d_pos = dx.fixed_rows::<3>(POS);
        let rm_h = earth::meridian_radius_m(nav.lat_rad) + nav.height_m;
        let rn_h = earth::transverse_radius_m(nav.lat_rad) + nav.height_m;
        nav.lat_rad -= d_pos[0] / rm_h;
        nav.lon_rad -= d_pos[1] / (rn_h * nav.lat_rad.cos());
        nav.height_m += d_pos[2];
        nav.vel_ned_mps -= dx.fixed_rows::<3>(VEL);
        let phi = Vector3::from(dx.fixed_rows::<3>(ATT));
        nav.q_nav_from_body = UnitQuaternion::from_scaled_axis(phi) * nav.q_nav_from_body;
        nav.q_nav_from_body.renormalize();
        self.sensor.gyro_bias_radps += dx.fixed_rows::<3>(GYRO_BIAS);
        self.sensor.accel_bias_mps2 += dx.fixed_rows::<3>(ACCEL_BIAS);
        self.sensor.gyro_scale += dx.fixed_rows::<3>(GYRO_SCALE);
        self.sensor.accel_scale += dx.fixed_rows::<3>(ACCEL_SCALE);
        self.sensor.odometer_scale += dx[ODOMETER_SCALE];
        self.sensor.mounting_rad.y += dx[MOUNT];
        self.sensor.mounting_rad.z += dx[MOUNT + 1];
        self.sensor.gnss_position_bias_ned_m += dx.fixed_rows::<3>(GNSS_BIAS);
    }

    /// Whether the covariance and sensor errors are all finite.
    pub fn is_finite(&self) -> bool {
        // The diagonal suffices: a non-finite correlation is repaired at the next
        // conditioning, and checking 441 elements at every sample would cost more than the rest
        // of the check.
        self.p.diagonal().iter().all(|x| x.is_finite()) && self.sensor.is_finite()
    }

    /// Each sensor error block's first index and drift model.
    fn drift_models(&self) -> [(usize, ErrorDrift); 4] {
        [
            (GYRO_BIAS, self.noise.gyro_bias),
            (ACCEL_BIAS, self.noise.accel_bias),
            (GYRO_SCALE, self.noise.gyro_scale),
            (ACCEL_SCALE, self.noise.accel_scale),
        ]
    }

    fn freeze_fixed_states(&mut self) {
        let processes = self.drift_models();
        for (index, process) in processes {
            if process == ErrorDrift::Fixed {
                self.frozen[index..index + 3].fill(true);
            }
        }
        for i in 0..N {
            if self.frozen[i] {
                self.p.row_mut(i).fill(0.0);
                self.p.column_mut(i).fill(0.0);
            }
        }
    }

    /// Holds error state `i` at its value from now on (variance and noise zero): for an axis
    /// that has no sensor.
    pub fn freeze(&mut self, i: usize) {
        if let Some(frozen) = self.frozen.get_mut(i) {
            *frozen = true;
        }
        self.freeze_fixed_states();
    }

    fn symmetrise(&mut self) {
        let t = self.p.transpose();
        self.p = (self.p + t) * 0.5;
    }

    /// Symmetrises and repairs the covariance: a non-finite or negative variance is set to
    /// its floor with its correlations removed, a correlation beyond ±1 is clipped. Returns
    /// whether anything needed repair.
    fn condition(&mut self, check_definite: bool) -> bool {
        self.symmetrise();
        let mut repaired = false;
        for i in 0..N {
            let v = self.p[(i, i)];
            if !v.is_finite() || v < 0.0 {
                self.p.row_mut(i).fill(0.0);
                self.p.column_mut(i).fill(0.0);
                self.p[(i, i)] = MIN_VARIANCE;
                repaired = true;
            }
        }
        for i in 0..N {
            for j in (i + 1)..N {
                let limit = (self.p[(i, i)] * self.p[(j, j)]).sqrt();
                let pij = self.p[(i, j)];
                if !pij.is_finite() || pij.abs() > limit {
                    let clipped = if pij.is_finite() {
                        pij.clamp(-limit, limit)
                    } else {
                        0.0
                    };
                    self.p[(i, j)] = clipped;
                    self.p[(j, i)] = clipped;
                    repaired = true;
                }
            }
        }
        // Positive definite, not only plausible element by element: after an update (where
        // the subtraction can break it; `Φ·P·Φᵀ + Q` cannot, up to what the element checks
        // catch) a Cholesky factorisation (static, no allocation) must exist; if rounding broke
        // it, the diagonal is raised a little at a time, and as a last resort the correlations
        // are dropped. States held at
        // zero variance (frozen, or a heading not known yet) have zero rows after the clipping
        // above and take no part: they stand in as 1 for the factorisation.
        let held = self.p.diagonal().map(|v| if v == 0.0 { 1.0 } else { 0.0 });
        let factorisable =
            |p: &Covariance| (p + Covariance::from_diagonal(&held)).cholesky().is_some();
        if check_definite && !factorisable(&self.p) {
            repaired = true;
            let diagonal = self.p.diagonal();
            let mut fixed = false;
            for k in 0..8 {
                let trial =
                    self.p + Covariance::from_diagonal(&(diagonal * (1e-9 * 10f64.powi(k))));
                if factorisable(&trial) {
                    self.p = trial;
                    fixed = true;
                    break;
                }
            }
            if !fixed {
                self.p = Covariance::from_diagonal(&diagonal);
            }
        }
        if repaired {
            self.covariance_repairs += 1;
        }
        repaired
    }
}

/// `[a×]`, the cross-product matrix: `[a×]·b = a × b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise() -> ImuNoise {
        ImuNoise {
            gyro_arw_rad_per_sqrt_s: 1e-3,
            accel_vrw_mps_per_sqrt_s: 1e-2,
            gyro_bias: ErrorDrift::GaussMarkov {
                sigma: 1e-4,
                correlation_time_s: 3600.0,
            },
            accel_bias: ErrorDrift::RandomWalk {
                density_per_sqrt_s: 1e-4,
            },
            gyro_scale: ErrorDrift::Fixed,
            accel_scale: ErrorDrift::Fixed,
        }
    }

    fn nav() -> NavState {
        NavState {
            lat_rad: 0.5,
            lon_rad: 0.2,
            height_m: 100.0,
            vel_ned_mps: Vector3::new(10.0, 3.0, 0.0),
            q_nav_from_body: UnitQuaternion::from_euler_angles(0.02, -0.01, 0.7),
        }
    }

    #[test]
    fn skew_is_the_cross_product() {
        let a = Vector3::new(1.0, -2.0, 3.0);
        let b = Vector3::new(0.5, 4.0, -1.0);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }

    /// Accumulating `I + F·dt` over ten steps and flushing once equals flushing after each
    /// step up to terms of second order in the interval.
    #[test]
    fn accumulated_transition_matches_per_step_propagation() {
        let p0 = Covariance::from_diagonal_element(1e-2);
        let mut once = ErrorStateFilter::new(p0, noise(), SensorErrors::default());
        let mut each = once.clone();
        let nav = nav();
        let step = StepInput {
            nav: &nav,
            rate_body_radps: Vector3::new(0.01, -0.02, 0.3),
            specific_force_body_mps2: Vector3::new(1.0, 0.5, -9.8),
            dt_s: 0.005,
            measured_accel_axes: Vector3::repeat(1.0),
            extra_variance: (0.0, 0.0),
        };
        for _ in 0..10 {
            once.accumulate(&step);
            each.accumulate(&step);
            each.flush();
        }
        once.flush();
        let diff = (once.covariance() - each.covariance()).abs().max();
        let scale = each.covariance().abs().max();
        assert!(diff / scale < 1e-3, "relative difference {}", diff / scale);
        assert!(diff > 0.0, "the two schedules cannot agree exactly");
        // Fixed states stay at zero variance.
        assert_eq!(once.covariance()[(GYRO_SCALE, GYRO_SCALE)], 0.0);
    }

    /// The block-structured flush equals the dense `Φ·(P + Q/2)·Φᵀ + Q/2`.
    #[test]
    fn block_flush_equals_the_dense_product() {
        let mut p0 = Covariance::from_fn(|i, j| 0.01 * ((i * 7 + j * 3) % 11) as f64);
        p0 = p0 * p0.transpose() + Covariance::from_diagonal_element(0.1);
        let mut filter = ErrorStateFilter::new(p0, noise(), SensorErrors::default());
        let nav = nav();
        for _ in 0..5 {
            filter.accumulate(&StepInput {
                nav: &nav,
                rate_body_radps: Vector3::new(0.1, -0.2, 0.3),
                specific_force_body_mps2: Vector3::new(1.0, 0.5, -9.8),
                dt_s: 0.01,
                measured_accel_axes: Vector3::repeat(1.0),
                extra_variance: (1e-6, 1e-5),
            });
        }
        let half_q = Covariance::from_diagonal(&(filter.q_diag * 0.5));
        let phi = filter.transition();
        let dense = phi * (filter.p + half_q) * phi.transpose() + half_q;
        filter.flush();
        let diff = (filter.covariance() - dense).abs().max();
        assert!(diff < 1e-12 * dense.abs().max(), "{diff}");
    }

    #[test]
    fn update_pulls_towards_the_measurement_and_shrinks_the_variance() {
        let p0 = Covariance::from_diagonal_element(25.0);
        let mut filter = ErrorStateFilter::new(p0, noise(), SensorErrors::default());
        let mut state = nav();
        let lat0 = state.lat_rad;
        // Estimate 4 m north of the measurement.
        let z = SVector::<f64, 3>::new(4.0, 0.0, 0.0);
        let mut h = SMatrix::<f64, 3, N>::zeros();
        h.fixed_view_mut::<3, 3>(0, POS).fill_with_identity();
        let r = SMatrix::<f64, 3, 3>::from_diagonal_element(1.0);
        let outcome = filter.update(&mut state, &z, &h, &r, 16.0);
        assert!(
            matches!(outcome, UpdateOutcome::Accepted { .. }),
            "{outcome:?}"
        );
        let moved_m = (lat0 - state.lat_rad) * earth::meridian_radius_m(lat0);
        assert!((moved_m - 4.0 * 25.0 / 26.0).abs() < 1e-3, "{moved_m}");
        assert!((filter.covariance()[(0, 0)] - 25.0 / 26.0).abs() < 1e-9);
        // A 50 m jump against 1 m of innovation sigma is rejected and changes nothing.
        let before = state;
        let far = SVector::<f64, 3>::new(50.0, 0.0, 0.0);
        let outcome = filter.update(&mut state, &far, &h, &r, 16.0);
        assert!(
            matches!(outcome, UpdateOutcome::Rejected { .. }),
            "{outcome:?}"
        );
        assert_eq!(state, before);
    }

    /// A symmetric matrix with plausible elements that is not positive definite is repaired
    /// into one that is.
    #[test]
    fn conditioning_restores_positive_definiteness() {
        let mut p0 = Covariance::from_diagonal_element(1.0);
        // Three states pairwise correlated at -0.9: no covariance can be that.
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            p0[(i, j)] = -0.9;
            p0[(j, i)] = -0.9;
        }
        assert!(p0.cholesky().is_none());
        let mut filter = ErrorStateFilter::new(p0, noise(), SensorErrors::default());
        assert!(filter.condition(true));
        let block = filter.covariance().fixed_view::<3, 3>(0, 0).into_owned();
        assert!(block.cholesky().is_some(), "{block}");
        assert!(
            !filter.condition(true),
            "a repaired covariance needs no repair"
        );
    }

    #[test]
    fn conditioning_repairs_negative_and_non_finite_variances() {
        let mut p0 = Covariance::from_diagonal_element(1.0);
        p0[(3, 3)] = -1.0;
        p0[(4, 5)] = f64::NAN;
        let mut filter = ErrorStateFilter::new(p0, noise(), SensorErrors::default());
        assert!(filter.condition(true));
        assert!(filter.covariance().iter().all(|x| x.is_finite()));
        assert!(filter.covariance()[(3, 3)] > 0.0);
        assert_eq!(filter.covariance_repairs, 1);
        assert!(!filter.condition(true));
    }
}
