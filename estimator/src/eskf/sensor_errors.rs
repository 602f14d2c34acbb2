//! The sensor errors the filter estimates and feeds back (biases and scale factors of the
//! gyros and accelerometers, FRD body frame, the odometer's scale factor and the IMU's mounting
//! error), their drift models,
//! and the IMU's white noise.

use nalgebra::Vector3;

/// One sensor error's drift model: `σ` the steady-state standard deviation and `T` the
/// correlation time of a first-order Gauss–Markov process, or a random walk of density `q`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ErrorDrift {
    /// First-order Gauss–Markov: steady-state sigma (state unit) and correlation time (s).
    GaussMarkov {
        /// Steady-state standard deviation, in the state's unit.
        sigma: f64,
        /// Correlation time, s.
        correlation_time_s: f64,
    },
    /// Random walk: driving noise density in state unit per √s.
    RandomWalk {
        /// Driving noise, state unit per √s.
        density_per_sqrt_s: f64,
    },
    /// Not estimated: held at its current value, variance zero.
    Fixed,
}

impl ErrorDrift {
    /// `1/T` of the dynamics (0 for a random walk), 1/s.
    pub(super) fn inverse_time_constant(self) -> f64 {
        match self {
            Self::GaussMarkov {
                correlation_time_s, ..
            } => 1.0 / correlation_time_s,
            _ => 0.0,
        }
    }

    /// Driving noise power spectral density, state unit² per s.
    pub(super) fn noise_density(self) -> f64 {
        match self {
            Self::GaussMarkov {
                sigma,
                correlation_time_s,
            } => 2.0 * sigma * sigma / correlation_time_s,
            Self::RandomWalk { density_per_sqrt_s } => density_per_sqrt_s * density_per_sqrt_s,
            Self::Fixed => 0.0,
        }
    }

    /// Initial standard deviation to use when none is given: the steady state of a
    /// Gauss–Markov process, 0 for a fixed one.
    pub fn steady_sigma(self) -> Option<f64> {
        match self {
            Self::GaussMarkov { sigma, .. } => Some(sigma),
            Self::RandomWalk { .. } => None,
            Self::Fixed => Some(0.0),
        }
    }
}

/// Noise of the IMU as the secondary filter models it, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuNoise {
    /// Gyro angle random walk, rad/√s (deg/√h × π/180 / 60).
    pub gyro_arw_rad_per_sqrt_s: f64,
    /// Accelerometer velocity random walk, m/s/√s (m/s/√h / 60).
    pub accel_vrw_mps_per_sqrt_s: f64,
    /// Gyro bias process, rad/s.
    pub gyro_bias: ErrorDrift,
    /// Accelerometer bias process, m/s².
    pub accel_bias: ErrorDrift,
    /// Gyro scale-factor error process, dimensionless.
    pub gyro_scale: ErrorDrift,
    /// Accelerometer scale-factor error process, dimensionless.
    pub accel_scale: ErrorDrift,
}

/// The IMU's residual errors as currently estimated, FRD; applied to every raw sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorErrors {
    /// Gyro bias, rad/s.
    pub gyro_bias_radps: Vector3<f64>,
    /// Accelerometer bias, m/s².
    pub accel_bias_mps2: Vector3<f64>,
    /// Gyro scale-factor error (measured = (1 + s)·true + b).
    pub gyro_scale: Vector3<f64>,
    /// Accelerometer scale-factor error.
    pub accel_scale: Vector3<f64>,
    /// The mounting error found so far, rad: the vehicle-from-body rotation is
    /// `R(−μ)·C_v^b` of the installation's `C_v^b` (small angles, roll, pitch, yaw; the roll
    /// stays zero).
    pub mounting_rad: Vector3<f64>,
    /// The odometer's scale-factor error: the wheel pulses' speed is `(1 + k)` times the
    /// true one (0 without an odometer).
    pub odometer_scale: f64,
    /// The GNSS receiver's correlated position error now, NED, m: a fix is the antenna's
    /// position plus this (zero for a receiver taken as white).
    pub gnss_position_bias_ned_m: Vector3<f64>,
}

impl SensorErrors {
    /// Corrects increments over `dt_s`: `(Δ − b·dt) / (1 + s)` per axis.
    pub fn correct_increments(
        &self,
        dtheta_body_rad: Vector3<f64>,
        dvel_body_mps: Vector3<f64>,
        dt_s: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let dtheta = (dtheta_body_rad - self.gyro_bias_radps * dt_s)
            .component_div(&self.gyro_scale.add_scalar(1.0));
        let dvel = (dvel_body_mps - self.accel_bias_mps2 * dt_s)
            .component_div(&self.accel_scale.add_scalar(1.0));
        (dtheta, dvel)
    }

    /// Corrects rates: `(x − b) / (1 + s)` per axis.
    pub fn correct_rates(
        &self,
        rate_body_radps: Vector3<f64>,
        specific_force_body_mps2: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        self.correct_increments(rate_body_radps, specific_force_body_mps2, 1.0)
    }

    pub(super) fn is_finite(&self) -> bool {
        [
            self.gyro_bias_radps,
            self.accel_bias_mps2,
            self.gyro_scale,
            self.accel_scale,
            self.mounting_rad,
            self.gnss_position_bias_ned_m,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
            && self.odometer_scale.is_finite()
    }
}
