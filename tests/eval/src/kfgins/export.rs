//! A simulated drive written in the KF-GINS formats, for tests and benchmarks of the readers
//! and of `ins-eval kfgins` on data with a known truth.

use std::fmt::Write as _;

use ins_estimator::navigator::ImuData;

use crate::drive::Drive;

/// The figures of the simulator's six-axis MEMS installation (deploy/config/mems-imu6-200hz.toml)
/// in KF-GINS's units, for `ins-eval kfgins --config`: a poor MEMS IMU (3 °/√h, offsets of
/// degrees per second, sensitivities a few per cent off), antenna 0.5 m behind and 1.4 m above
/// it.
pub const SIMULATED_MEMS_CONFIG: &str = "\
lever_arm_body_m = [-0.5, 0.0, -1.4]
[imu]
arw_deg_per_sqrt_h = 3.0
vrw_mps_per_sqrt_h = 0.065
gyro_bias_std_deg_per_h = 14400.0
accel_bias_std_mgal = 49000.0
gyro_scale_std_ppm = 30000.0
accel_scale_std_ppm = 20000.0
correlation_time_h = 1.0
";

/// IMU rows `t dθx dθy dθz dvx dvy dvz`, times offset by `t0_s` (KF-GINS data usually carry GPS
/// seconds of week): trapezoidal increments between samples, the first row with none (it only
/// starts the clock). Samples that are not rates are skipped.
pub fn imu_text(drive: &Drive, t0_s: f64) -> String {
    let mut text = String::with_capacity(drive.imu.len() * 120);
    let mut previous: Option<(f64, [f64; 6])> = None;
    for sample in &drive.imu {
        let ImuData::Rates {
            rate_body_radps: w,
            specific_force_body_mps2: f,
        } = sample.data
        else {
            continue;
        };
        let now = [w.x, w.y, w.z, f.x, f.y, f.z];
        let inc = previous.map_or([0.0; 6], |(t, before)| {
            let dt = sample.time_s - t;
            std::array::from_fn(|i| 0.5 * (before[i] + now[i]) * dt)
        });
        let _ = writeln!(
            text,
            "{:.3} {:.12e} {:.12e} {:.12e} {:.12e} {:.12e} {:.12e}",
            t0_s + sample.time_s,
            inc[0],
            inc[1],
            inc[2],
            inc[3],
            inc[4],
            inc[5]
        );
        previous = Some((sample.time_s, now));
    }
    text
}

/// GNSS rows of the fixes with a position: `t lat lon h σN σE σD`, or with `with_velocity`
/// KF-GINS's 13 columns `t lat lon h vN vE vD σN σE σD σvN σvE σvD`, columns padded with blanks
/// as KF-GINS's data set pads them. The simulated receiver gives speed and course (NMEA), no
/// vertical velocity: 0 down, with sigmas of 0.1 m/s horizontally and 1 m/s down.
pub fn gnss_text(drive: &Drive, t0_s: f64, with_velocity: bool) -> String {
    let mut text = String::new();
    for fix in &drive.gnss {
        let Some(p) = fix.position else {
            continue;
        };
        let s = p.sigma_ned_m.unwrap_or_default();
        let _ = write!(
            text,
            "{:.3}  {:.10}  {:.10}  {:.3}",
            t0_s + fix.time_s,
            p.lat_rad.to_degrees(),
            p.lon_rad.to_degrees(),
            p.height_m,
        );
        let sigmas = format!("  {:.3} {:.3} {:.3}", s.x, s.y, s.z);
        match fix.velocity.filter(|_| with_velocity) {
            Some(v) => {
                let v = v.vel_ned_mps;
                let _ = writeln!(
                    text,
                    "  {:.4} {:.4} 0.0000{sigmas}  0.1000 0.1000 1.0000 ",
                    v.x, v.y
                );
            }
            None => {
                let _ = writeln!(text, "{sigmas} ");
            }
        }
    }
    text
}
