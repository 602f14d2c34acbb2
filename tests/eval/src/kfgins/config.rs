//! `ins-eval kfgins --config`: the IMU's error figures in KF-GINS's units, to the navigator's
//! and the primary filters' configuration.

use anyhow::bail;
use ins_config::{DriftModel, FilterMode};
use ins_estimator::eskf::ErrorDrift;
use ins_estimator::modes::Estimator;
use ins_estimator::navigator::NavigatorConfig;
use ins_estimator::setup::{PhysicalFigures, physical_channels};
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// `ins-eval kfgins --config`: the IMU's error figures in the units of KF-GINS's own
/// configuration, the antenna lever arm and the IMU's mounting. Every key is optional; the
/// defaults describe a typical six-axis MEMS IMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KfginsConfig {
    /// IMU error figures: the in-run noise and instability (KF-GINS's `imunoise`).
    pub imu: ImuFigures,
    /// The sensor errors' uncertainty at turn-on (KF-GINS's `initstd`): how far this unit's
    /// biases and scale factors may be from zero before the filter has learnt them.
    pub initial_std: InitialStd,
    /// Antenna position in the IMU's body frame (FRD), m.
    pub lever_arm_body_m: [f64; 3],
    /// Rotation of the IMU in the vehicle: roll, pitch, yaw of the body frame relative to the
    /// vehicle frame, degrees (0 for an IMU aligned with the vehicle).
    pub mounting_rpy_deg: [f64; 3],
    /// Apply the land-vehicle constraint (a wheeled vehicle; false for other platforms).
    pub vehicle_constraint: bool,
    /// Chi-square gate probability of GNSS innovations.
    pub gnss_gate_probability: f64,
}

/// IMU error figures, named and scaled as in KF-GINS's configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuFigures {
    /// Angle random walk, deg/√h.
    pub arw_deg_per_sqrt_h: f64,
    /// Velocity random walk, m/s/√h.
    pub vrw_mps_per_sqrt_h: f64,
    /// Gyro bias standard deviation (Gauss–Markov), deg/h.
    pub gyro_bias_std_deg_per_h: f64,
    /// Accelerometer bias standard deviation, mGal (1 mGal = 1e-5 m/s²).
    pub accel_bias_std_mgal: f64,
    /// Gyro scale-factor standard deviation, ppm.
    pub gyro_scale_std_ppm: f64,
    /// Accelerometer scale-factor standard deviation, ppm.
    pub accel_scale_std_ppm: f64,
    /// Correlation time of the bias and scale-factor processes, h.
    pub correlation_time_h: f64,
}

/// Uncertainty of the sensor errors at turn-on, named and scaled as KF-GINS's `initstd`.
///
/// Apart from the in-run instability ([`ImuFigures`]): a consumer MEMS gyro that drifts 15 °/h
/// in a run may start anywhere within a degree per second of zero. The defaults cover the worst
/// common consumer part (turn-on gyro biases up to 1 °/s and accelerometer biases up to 50 mg
/// at 2σ, scale factors a few per cent): a prior too small is the commonest mistake, and the
/// filter cannot learn what its prior excludes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialStd {
    /// Gyro bias, deg/h.
    pub gyro_bias_deg_per_h: f64,
    /// Accelerometer bias, mGal (1 mGal = 1e-5 m/s²).
    pub accel_bias_mgal: f64,
    /// Gyro scale factor, ppm.
    pub gyro_scale_ppm: f64,
    /// Accelerometer scale factor, ppm.
    pub accel_scale_ppm: f64,
}

impl Default for InitialStd {
    fn default() -> Self {
        Self {
            gyro_bias_deg_per_h: 1800.0,
            accel_bias_mgal: 25_000.0,
            gyro_scale_ppm: 10_000.0,
            accel_scale_ppm: 10_000.0,
        }
    }
}

impl Default for ImuFigures {
    fn default() -> Self {
        Self {
            arw_deg_per_sqrt_h: 0.3,
            vrw_mps_per_sqrt_h: 0.1,
            gyro_bias_std_deg_per_h: 30.0,
            accel_bias_std_mgal: 2000.0,
            gyro_scale_std_ppm: 1000.0,
            accel_scale_std_ppm: 1000.0,
            correlation_time_h: 0.25,
        }
    }
}

impl Default for KfginsConfig {
    fn default() -> Self {
        Self {
            imu: ImuFigures::default(),
            initial_std: InitialStd::default(),
            lever_arm_body_m: [0.0; 3],
            mounting_rpy_deg: [0.0; 3],
            vehicle_constraint: true,
            gnss_gate_probability: 0.999,
        }
    }
}

impl KfginsConfig {
    /// Reads and checks a configuration file's text.
    pub fn from_toml_str(text: &str) -> anyhow::Result<Self> {
        let config: Self = toml::from_str(text)?;
        config.check()?;
        Ok(config)
    }

    fn check(&self) -> anyhow::Result<()> {
        let i = &self.imu;
        let positive = [
            ("imu.arw_deg_per_sqrt_h", i.arw_deg_per_sqrt_h),
            ("imu.vrw_mps_per_sqrt_h", i.vrw_mps_per_sqrt_h),
            ("imu.correlation_time_h", i.correlation_time_h),
        ];
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                bail!("{key} must be a positive number, got {value}");
            }
        }
        let non_negative = [
            ("imu.gyro_bias_std_deg_per_h", i.gyro_bias_std_deg_per_h),
            ("imu.accel_bias_std_mgal", i.accel_bias_std_mgal),
            ("imu.gyro_scale_std_ppm", i.gyro_scale_std_ppm),
            ("imu.accel_scale_std_ppm", i.accel_scale_std_ppm),
            (
                "initial_std.gyro_bias_deg_per_h",
                self.initial_std.gyro_bias_deg_per_h,
            ),
            (
                "initial_std.accel_bias_mgal",
                self.initial_std.accel_bias_mgal,
            ),
            (
                "initial_std.gyro_scale_ppm",
                self.initial_std.gyro_scale_ppm,
            ),
            (
                "initial_std.accel_scale_ppm",
                self.initial_std.accel_scale_ppm,
            ),
        ];
        for (key, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                bail!("{key} must be zero or more, got {value}");
            }
        }
        for (key, values) in [
            ("lever_arm_body_m", self.lever_arm_body_m),
            ("mounting_rpy_deg", self.mounting_rpy_deg),
        ] {
            if values.iter().any(|v| !v.is_finite() || v.abs() > 1000.0) {
                bail!("{key} must hold three numbers within ±1000, got {values:?}");
            }
        }
        let p = self.gnss_gate_probability;
        if !(0.5..1.0).contains(&p) {
            bail!("gnss_gate_probability must be in [0.5, 1), got {p}");
        }
        Ok(())
    }

    /// The estimator `ins-eval kfgins` runs in `mode`: the navigator of
    /// [`KfginsConfig::navigator_config`], the primary filters on samples in physical units.
    pub fn estimator(&self, mode: FilterMode) -> anyhow::Result<Estimator> {
        Estimator::new(
            self.navigator_config(),
            &physical_channels(&self.gyro_figures(), &self.accel_figures()),
            mode,
        )
        .ok_or_else(|| anyhow::anyhow!("the GNSS gate probability must be in (0, 1)"))
    }

    /// The navigator's configuration for these figures.
    pub fn navigator_config(&self) -> NavigatorConfig {
        let deg = std::f64::consts::PI / 180.0;
        let i = &self.imu;
        let tau_s = i.correlation_time_h * 3600.0;
        let process = |sigma: f64| {
            if sigma > 0.0 {
                ErrorDrift::GaussMarkov {
                    sigma,
                    correlation_time_s: tau_s,
                }
            } else {
                ErrorDrift::Fixed
            }
        };
        let gyro_bias = i.gyro_bias_std_deg_per_h * deg / 3600.0;
        let accel_bias = i.accel_bias_std_mgal * 1e-5;
        let gyro_scale = i.gyro_scale_std_ppm * 1e-6;
        let accel_scale = i.accel_scale_std_ppm * 1e-6;
        let mut nav = NavigatorConfig::typical_mems();
        nav.noise.gyro_arw_rad_per_sqrt_s = i.arw_deg_per_sqrt_h * deg / 60.0;
        nav.noise.accel_vrw_mps_per_sqrt_s = i.vrw_mps_per_sqrt_h / 60.0;
        nav.noise.gyro_bias = process(gyro_bias);
        nav.noise.accel_bias = process(accel_bias);
        nav.noise.gyro_scale = process(gyro_scale);
        nav.noise.accel_scale = process(accel_scale);
        // A Gauss–Markov error is never known better than its steady sigma.
        let initial = self.initial_sensor_sigma();
        let in_run = [gyro_bias, accel_bias, gyro_scale, accel_scale];
        nav.initial_sensor_sigma = std::array::from_fn(|k| initial[k].max(in_run[k]));
        nav.lever_arm_body_m = Vector3::from(self.lever_arm_body_m);
        let [r, p, y] = self.mounting_rpy_deg.map(|a| a * deg);
        // The configuration gives the body's attitude in the vehicle frame: C_b^v.
        nav.vehicle_from_body = Rotation3::from_euler_angles(r, p, y);
        nav.vehicle_constraint = self.vehicle_constraint;
        nav.gnss_gate_probability = self.gnss_gate_probability;
        // Files carry exact times of validity and are read in time order: no horizon needed.
        nav.fixed_delay_horizon_s = 0.0;
        // The receiver taken as white, as KF-GINS takes it. Learning a correlated part from the
        // innovations (a minute's correlation, starting white) was measured: NEES 50 -> 16 on
        // the hard drives, but the worst KF-GINS file's largest error 139 -> 153 m
        // (docs/decisions.md).
        nav
    }
}

impl KfginsConfig {
    /// The turn-on sigmas in SI: gyro bias rad/s, accelerometer bias m/s², scale factors.
    fn initial_sensor_sigma(&self) -> [f64; 4] {
        let deg = std::f64::consts::PI / 180.0;
        let s = &self.initial_std;
        [
            s.gyro_bias_deg_per_h * deg / 3600.0,
            s.accel_bias_mgal * 1e-5,
            s.gyro_scale_ppm * 1e-6,
            s.accel_scale_ppm * 1e-6,
        ]
    }

    fn figures(
        &self,
        white: f64,
        (bias, bias_initial): (f64, f64),
        (scale, scale_initial): (f64, f64),
    ) -> PhysicalFigures {
        let tau_s = self.imu.correlation_time_h * 3600.0;
        let gm = |sigma: f64| DriftModel::GaussMarkov {
            sigma,
            correlation_time_s: tau_s,
        };
        PhysicalFigures {
            // A random walk of density `w` per √s is a white noise whose window mean over T
            // has variance w²/T, the one-sided density √2·w of [`PhysicalFigures`].
            white_noise_per_sqrt_hz: white * std::f64::consts::SQRT_2,
            offset_sigma: bias_initial.max(bias),
            offset_model: gm(bias),
            sensitivity_sigma: scale_initial.max(scale),
            sensitivity_model: gm(scale),
        }
    }

    /// The gyros' figures for the primary filters, SI.
    pub fn gyro_figures(&self) -> PhysicalFigures {
        let deg = std::f64::consts::PI / 180.0;
        let i = &self.imu;
        let [bias0, _, scale0, _] = self.initial_sensor_sigma();
        self.figures(
            i.arw_deg_per_sqrt_h * deg / 60.0,
            (i.gyro_bias_std_deg_per_h * deg / 3600.0, bias0),
            (i.gyro_scale_std_ppm * 1e-6, scale0),
        )
    }

    /// The accelerometers' figures for the primary filters, SI.
    pub fn accel_figures(&self) -> PhysicalFigures {
        let i = &self.imu;
        let [_, bias0, _, scale0] = self.initial_sensor_sigma();
        self.figures(
            i.vrw_mps_per_sqrt_h / 60.0,
            (i.accel_bias_std_mgal * 1e-5, bias0),
            (i.accel_scale_std_ppm * 1e-6, scale0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configuration_is_checked() {
        let ok = KfginsConfig::from_toml_str(
            "lever_arm_body_m = [0.1, 0.0, -1.0]\n[imu]\narw_deg_per_sqrt_h = 0.2\n",
        )
        .unwrap();
        assert_eq!(ok.imu.arw_deg_per_sqrt_h, 0.2);
        assert_eq!(
            ok.imu.vrw_mps_per_sqrt_h,
            ImuFigures::default().vrw_mps_per_sqrt_h
        );
        let nav = ok.navigator_config();
        assert!((nav.noise.gyro_arw_rad_per_sqrt_s - 0.2_f64.to_radians() / 60.0).abs() < 1e-15);
        assert_eq!(nav.fixed_delay_horizon_s, 0.0);
        for bad in [
            "unknown_key = 1\n",
            "[imu]\narw_deg_per_sqrt_h = -1.0\n",
            "[imu]\ncorrelation_time_h = 0.0\n",
            "gnss_gate_probability = 1.0\n",
            "lever_arm_body_m = [0.0, 1e9, 0.0]\n",
            "[imu]\ngyro_scale_std_ppm = nan\n",
        ] {
            assert!(
                KfginsConfig::from_toml_str(bad).is_err(),
                "accepted {bad:?}"
            );
        }
    }
}
