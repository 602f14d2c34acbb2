//! The estimator over files in the KF-GINS formats: an IMU file of increments and a GNSS file
//! in, a `.nav` solution (and optionally CSV) out, aligned by the estimator itself.

use std::io::{BufRead, Write};

use anyhow::{Context as _, bail};
use ins_config::{FilterMode, ProcessModel};
use ins_estimator::eskf::ErrorProcess;
use ins_estimator::estimator::{Estimator, physical_values};
use ins_estimator::kfgins::{GnssReader, GnssRow, ImuReader, NavRow, write_nav_row};
use ins_estimator::navigator::{
    GnssPosition, GnssSample, GnssVelocity, ImuData, NavigatorConfig, NavigatorCounters, Solution,
    status,
};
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

    /// The navigator's configuration for these figures.
    pub fn navigator_config(&self) -> NavigatorConfig {
        let deg = std::f64::consts::PI / 180.0;
        let i = &self.imu;
        let tau_s = i.correlation_time_h * 3600.0;
        let process = |sigma: f64| {
            if sigma > 0.0 {
                ErrorProcess::GaussMarkov {
                    sigma,
                    correlation_time_s: tau_s,
                }
            } else {
                ErrorProcess::Fixed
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
        let gm = |sigma: f64| ProcessModel::GaussMarkov {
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

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// IMU rows read.
    pub imu_rows: u64,
    /// GNSS rows read.
    pub gnss_rows: u64,
    /// Solution rows written.
    pub nav_rows: u64,
    /// Time of the first solution row, on the input's time scale.
    pub first_nav_s: Option<f64>,
    /// Gaps the IMU rate check found.
    pub imu_gaps: u64,
    /// The navigator's counters.
    pub counters: NavigatorCounters,
}

/// Header of the CSV output.
pub const CSV_HEADER: &str = "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg,\
sigma_n_m,sigma_e_m,sigma_d_m,sigma_vn_mps,sigma_ve_mps,sigma_vd_mps,sigma_roll_deg,sigma_pitch_deg,sigma_yaw_deg,\
gyro_bias_x_dph,gyro_bias_y_dph,gyro_bias_z_dph,accel_bias_x_mgal,accel_bias_y_mgal,accel_bias_z_mgal,\
gyro_scale_x_ppm,gyro_scale_y_ppm,gyro_scale_z_ppm,accel_scale_x_ppm,accel_scale_y_ppm,accel_scale_z_ppm,status";

/// Runs the estimator in `mode` over a KF-GINS IMU file and GNSS file, writing a `.nav` row
/// for every IMU epoch once aligned (heading valid), and a CSV row beside it when `csv` is
/// given. In the cascade's modes the primary filters work in physical units (`k_nom = 1`,
/// nominal offset 0) on the increments' mean rates and forces.
pub fn run(
    imu: impl BufRead,
    gnss: impl BufRead,
    config: &KfginsConfig,
    mode: FilterMode,
    nav_out: &mut impl Write,
    mut csv: Option<&mut dyn Write>,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<RunReport> {
    let mut estimator = Estimator::new(
        config.navigator_config(),
        &physical_channels(&config.gyro_figures(), &config.accel_figures()),
        mode,
    )
    .context("the GNSS gate probability must be in (0, 1)")?;
    let mut previous_t_s: Option<f64> = None;
    let mut gnss_rows = GnssReader::new(gnss).peekable();
    let mut imu_rows = ImuReader::new(imu);
    let mut report = RunReport {
        imu_rows: 0,
        gnss_rows: 0,
        nav_rows: 0,
        first_nav_s: None,
        imu_gaps: 0,
        counters: NavigatorCounters::default(),
    };
    if let Some(out) = csv.as_mut() {
        writeln!(out, "{CSV_HEADER}")?;
    }
    for row in imu_rows.by_ref() {
        let row = row.context("IMU file")?;
        report.imu_rows += 1;
        // Every fix up to this row's time goes in first, so it is fused at its instant.
        while let Some(next) = gnss_rows.peek() {
            match next {
                Ok(g) if g.t_s > row.t_s => break,
                Ok(g) => {
                    estimator.push_gnss(gnss_sample(g));
                    report.gnss_rows += 1;
                    gnss_rows.next();
                }
                Err(_) => {
                    if let Some(Err(e)) = gnss_rows.next() {
                        return Err(anyhow::Error::new(e).context("GNSS file"));
                    }
                }
            }
        }
        // The increments over the interval since the previous row, as mean rates and forces
        // for the primary filters (the first row has no interval: it only starts the clock).
        let dt_s = previous_t_s.map(|t| row.t_s - t);
        previous_t_s = Some(row.t_s);
        let Some(dt_s) = dt_s.filter(|dt| *dt > 0.0) else {
            continue;
        };
        let data = ImuData::Increments {
            dtheta_body_rad: Vector3::from(row.dtheta_frd_rad),
            dvel_body_mps: Vector3::from(row.dv_frd_mps),
        };
        estimator.push_sample(row.t_s, &physical_values(&data, dt_s), Some(dt_s), 0);
        let Some(solution) = estimator.navigator().delayed_solution() else {
            continue;
        };
        if solution.status & status::HEADING_VALID == 0 || solution.time_s != row.t_s {
            continue;
        }
        write_nav_row(nav_out, &nav_row(&solution))?;
        if let Some(out) = csv.as_mut() {
            write_csv_row(*out, &solution)?;
        }
        report.first_nav_s.get_or_insert(row.t_s);
        report.nav_rows += 1;
        if report.nav_rows % 10_000 == 0 {
            progress(row.t_s);
        }
    }
    report.imu_gaps = imu_rows.gaps();
    report.counters = estimator.navigator().counters();
    Ok(report)
}

/// A KF-GINS GNSS row as a navigator sample.
pub fn gnss_sample(row: &GnssRow) -> GnssSample {
    let deg = std::f64::consts::PI / 180.0;
    GnssSample {
        time_s: row.t_s,
        position: Some(GnssPosition {
            lat_rad: row.lat_deg * deg,
            lon_rad: row.lon_deg * deg,
            height_m: row.h_m,
            sigma_ned_m: Some(Vector3::from(row.std_ned_m)),
        }),
        velocity: row.velocity.map(|v| GnssVelocity {
            vel_ned_mps: Vector3::from(v.vel_ned_mps),
            has_down: true,
            sigma_ned_mps: Some(Vector3::from(v.std_ned_mps)),
        }),
    }
}

/// The `.nav` row of a solution (GPS week unknown: 0).
pub fn nav_row(solution: &Solution) -> NavRow {
    let nav = &solution.nav;
    let (roll, pitch, yaw) = nav.roll_pitch_yaw_rad();
    NavRow {
        week: 0,
        t_s: solution.time_s,
        lat_deg: nav.lat_rad.to_degrees(),
        lon_deg: nav.lon_rad.to_degrees(),
        h_m: nav.height_m,
        vel_ned_mps: nav.vel_ned_mps.into(),
        roll_deg: roll.to_degrees(),
        pitch_deg: pitch.to_degrees(),
        yaw_deg: yaw.to_degrees(),
    }
}

fn write_csv_row(out: &mut dyn Write, s: &Solution) -> std::io::Result<()> {
    let row = nav_row(s);
    let sd = |v: Vector3<f64>| v.map(|x| x.max(0.0).sqrt());
    let [sn, se, sdn] = sd(s.pos_var_ned_m2).into();
    let [svn, sve, svd] = sd(s.vel_var_ned_m2ps2).into();
    let [sr, sp, sy] = sd(s.att_var_rad2).map(f64::to_degrees).into();
    let [bgx, bgy, bgz] = (s.sensor.gyro_bias_radps.map(f64::to_degrees) * 3600.0).into();
    let [ba_x, ba_y, ba_z] = (s.sensor.accel_bias_mps2 * 1e5).into();
    let [sgx, sgy, sgz] = (s.sensor.gyro_scale * 1e6).into();
    let [sax, say, saz] = (s.sensor.accel_scale * 1e6).into();
    let [vn, ve, vd] = row.vel_ned_mps;
    writeln!(
        out,
        "{},{:.9},{:.9},{:.4},{vn:.4},{ve:.4},{vd:.4},{:.6},{:.6},{:.6},{sn:.4},{se:.4},{sdn:.4},{svn:.5},{sve:.5},{svd:.5},{sr:.5},{sp:.5},{sy:.5},{bgx:.3},{bgy:.3},{bgz:.3},{ba_x:.1},{ba_y:.1},{ba_z:.1},{sgx:.1},{sgy:.1},{sgz:.1},{sax:.1},{say:.1},{saz:.1},{}",
        row.t_s,
        row.lat_deg,
        row.lon_deg,
        row.h_m,
        row.roll_deg,
        row.pitch_deg,
        row.yaw_deg,
        s.status
    )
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
