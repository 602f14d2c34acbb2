//! A simulated drive written in the text formats of the open-source KF-GINS project, so that
//! a reader of those files (`ins-eval kfgins`, KF-GINS itself) can be run on data it did not
//! make: IMU increments, GNSS positions (and velocities), and the truth in KF-GINS's `.nav`
//! layout.
//!
//! - `imu.txt`: `t dθx dθy dθz dvx dvy dvz` (s, rad, m/s, FRD), the increments over the
//!   interval ending at `t` (the first row, at t = 0, has none). The true part is the truth's
//!   ω_ib^b and f^b integrated over the interval by Simpson's rule on four sub-intervals; the
//!   sensor errors (bias, scale, noise, quantisation: the channels' output through their
//!   nominal calibration minus the truth, at the sample) are added times the interval. With
//!   jittering sample times the stamps are the jittered ones and the integrals span them.
//! - `gnss.txt`: `t lat lon h σN σE σD` (s, deg, deg, m, m): KF-GINS's 7 columns, position only.
//! - `gnss-vel.txt`, when the receiver reports velocity: `t lat lon h vN vE vD σN σE σD σvN σvE
//!   σvD`, the 13 columns of KF-GINS's `GnssFileLoader` (velocity in columns 5-7, the position
//!   sigmas in 8-10).
//! - `truth.nav`: `week t lat lon h vN vE vD roll pitch yaw` (deg) of the IMU at every sample,
//!   week 0.
//!
//! Fixes are at their true time of validity (a receiver without latency); the antenna is
//! where the installation's lever arm puts it.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use ins_config::{ChannelRole, Config};

use crate::earth;
use crate::gnss::{GnssFixTruth, GnssParams, GnssReceiver};
use crate::realism::SampleClock;
use crate::scenario::Scenario;
use crate::sensors::SensorArray;
use crate::trajectory::Trajectory;
use crate::truth::TruthState;

/// Sub-intervals of the Simpson integration of each sample interval (even).
const SUB_INTERVALS: usize = 4;

/// What [`write`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The IMU file.
    pub imu: PathBuf,
    /// The 7-column GNSS file.
    pub gnss: PathBuf,
    /// The 13-column GNSS file (only when the receiver reports velocity).
    pub gnss_velocity: Option<PathBuf>,
    /// The truth.
    pub truth: PathBuf,
    /// IMU rows and GNSS rows written.
    pub rows: (u64, u64),
}

/// Simulates `scenario` on `config`'s sensors for `duration_s` with `seed` and writes the
/// files into `dir` (created if missing); `progress` gets the simulated time now and then.
pub fn write(
    dir: &Path,
    scenario: &Scenario,
    config: &Config,
    duration_s: f64,
    seed: u64,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<Written> {
    anyhow::ensure!(
        duration_s.is_finite() && duration_s > 0.0,
        "the duration must be a positive number of seconds, got {duration_s}"
    );
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let realism = &scenario.realism;
    let mut trajectory =
        Trajectory::with_seed(scenario, config.mounting().vehicle_from_body_matrix(), seed)
            .map_err(|e| anyhow::anyhow!("scenario {}: {e}", scenario.name))?;
    let mut sensors = SensorArray::with_turn_on(config, seed, &realism.imu);
    let adc = sensors.adc();
    let mut params = GnssParams::from_config(config.gnss());
    realism.gnss.apply(&mut params);
    let velocity_sigma_mps = params.velocity_sigma_mps;
    let mut receiver =
        GnssReceiver::new(params, seed).map_err(|e| anyhow::anyhow!("GNSS receiver: {e}"))?;
    let period_s = config.board().period_s();
    let mut clock = SampleClock::new(period_s, realism.imu.interval_jitter, seed);

    let create = |name: &str| -> anyhow::Result<(PathBuf, BufWriter<File>)> {
        let path = dir.join(name);
        let file = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok((path, BufWriter::new(file)))
    };
    let (imu_path, mut imu) = create("imu.txt")?;
    let (gnss_path, mut gnss) = create("gnss.txt")?;
    let (truth_path, mut truth_out) = create("truth.nav")?;
    let mut gnss_vel = if realism.gnss.velocity {
        Some(create("gnss-vel.txt")?)
    } else {
        None
    };
    let mut chunks = Vec::new();
    let mut rows = (0_u64, 0_u64);
    let fix_rows = |fix: &GnssFixTruth,
                    gnss: &mut BufWriter<File>,
                    gnss_vel: &mut Option<(PathBuf, BufWriter<File>)>|
     -> std::io::Result<u64> {
        if !fix.fix_valid || scenario.indoor {
            return Ok(0);
        }
        let (lat, lon, h) = offset(
            fix.antenna_lat_rad,
            fix.antenna_lon_rad,
            fix.antenna_height_m,
            fix.position_error_ned_m,
        );
        let (t, sh, sv) = (fix.t_valid_s, fix.horizontal_sigma_m, fix.vertical_sigma_m);
        let (lat, lon) = (lat.to_degrees(), lon.to_degrees());
        writeln!(gnss, "{t} {lat:.10} {lon:.10} {h:.4} {sh} {sh} {sv}")?;
        if let Some((_, out)) = gnss_vel.as_mut() {
            let v: Vec<f64> = (0..3)
                .map(|i| fix.antenna_vel_ned_mps[i] + fix.velocity_error_ned_mps[i])
                .collect();
            let s = velocity_sigma_mps;
            writeln!(
                out,
                "{t} {lat:.10} {lon:.10} {h:.4} {:.5} {:.5} {:.5} {sh} {sh} {sv} {s} {s} {s}",
                v[0], v[1], v[2]
            )?;
        }
        Ok(1)
    };
    // Advances the trajectory to `t_s`, writing every fix due on the way (the trajectory only
    // goes forward, so fixes are taken in time order with the samples).
    let mut advance = |t_s: f64,
                       trajectory: &mut Trajectory,
                       gnss: &mut BufWriter<File>,
                       gnss_vel: &mut Option<(PathBuf, BufWriter<File>)>|
     -> anyhow::Result<(TruthState, u64)> {
        let mut fixes = 0;
        if !scenario.indoor {
            receiver.epochs_until(t_s, trajectory, &mut chunks, |fix| {
                fixes += fix_rows(fix, gnss, gnss_vel)?;
                Ok(())
            })?;
        }
        Ok((trajectory.advance_to(t_s), fixes))
    };

    let steps = (duration_s / period_s).floor() as u64;
    let mut previous = trajectory.state();
    let mut t_prev = clock.next_time_s();
    sensors.sample(&previous);
    write_nav(&mut truth_out, &previous)?;
    writeln!(imu, "{t_prev} 0 0 0 0 0 0")?;
    rows.0 += 1;
    for step in 1..=steps {
        let t = clock.next_time_s();
        let h = (t - t_prev) / SUB_INTERVALS as f64;
        let (mut dtheta, mut dvel) = ([0.0; 3], [0.0; 3]);
        let mut add = |weight: f64, s: &TruthState| {
            for i in 0..3 {
                dtheta[i] += weight * s.rate_body_radps[i];
                dvel[i] += weight * s.specific_force_body_mps2[i];
            }
        };
        add(1.0, &previous);
        let mut end = previous;
        for j in 1..=SUB_INTERVALS {
            let t_j = if j == SUB_INTERVALS {
                t
            } else {
                t_prev + j as f64 * h
            };
            let (truth, fixes) = advance(t_j, &mut trajectory, &mut gnss, &mut gnss_vel)?;
            end = truth;
            rows.1 += fixes;
            let weight = if j == SUB_INTERVALS {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            add(weight, &end);
        }
        let codes = sensors.sample(&end);
        let (rate, force) = measured(config, &codes.codes[..usize::from(codes.n)], &adc);
        let dt = t - t_prev;
        let row: Vec<f64> = (0..6)
            .map(|i| {
                let (integral, measured, truth) = if i < 3 {
                    (dtheta[i], rate[i], end.rate_body_radps[i])
                } else {
                    (
                        dvel[i - 3],
                        force[i - 3],
                        end.specific_force_body_mps2[i - 3],
                    )
                };
                integral * h / 3.0 + (measured - truth) * dt
            })
            .collect();
        writeln!(
            imu,
            "{t} {} {} {} {} {} {}",
            row[0], row[1], row[2], row[3], row[4], row[5]
        )?;
        write_nav(&mut truth_out, &end)?;
        rows.0 += 1;
        previous = end;
        t_prev = t;
        if step % 10_000 == 0 {
            progress(t);
        }
    }
    imu.flush()?;
    gnss.flush()?;
    truth_out.flush()?;
    if let Some((_, out)) = gnss_vel.as_mut() {
        out.flush()?;
    }
    Ok(Written {
        imu: imu_path,
        gnss: gnss_path,
        gnss_velocity: gnss_vel.map(|(p, _)| p),
        truth: truth_path,
        rows,
    })
}

/// The gyro and accelerometer channels' codes through their nominal calibration, summed along
/// their signed body axes: measured ω_ib^b (rad/s) and f^b (m/s²).
fn measured(config: &Config, codes: &[i32], adc: &crate::sensors::Adc) -> ([f64; 3], [f64; 3]) {
    let (mut rate, mut force) = ([0.0; 3], [0.0; 3]);
    for channel in config.channels() {
        let (inertial, out) = match &channel.role {
            ChannelRole::Gyro(i) => (i, &mut rate),
            ChannelRole::Accelerometer(i) => (i, &mut force),
            _ => continue,
        };
        let Some(&code) = codes.get(channel.index) else {
            continue;
        };
        let value = inertial.nominal_quantity_si(adc.volts(code));
        for (o, a) in out.iter_mut().zip(inertial.axis_unit_body()) {
            *o += a * value;
        }
    }
    (rate, force)
}

/// A `.nav` row of the truth.
fn write_nav(out: &mut impl Write, s: &TruthState) -> std::io::Result<()> {
    let [vn, ve, vd] = s.vel_ned_mps;
    writeln!(
        out,
        "0 {} {:.10} {:.10} {:.4} {vn:.5} {ve:.5} {vd:.5} {:.6} {:.6} {:.6}",
        s.t_s,
        s.lat_rad.to_degrees(),
        s.lon_rad.to_degrees(),
        s.height_m,
        s.roll_rad.to_degrees(),
        s.pitch_rad.to_degrees(),
        s.yaw_rad.to_degrees(),
    )
}

/// A position moved by a small NED offset, through the WGS-84 radii of curvature.
fn offset(lat_rad: f64, lon_rad: f64, height_m: f64, ned_m: [f64; 3]) -> (f64, f64, f64) {
    let [n, e, d] = ned_m;
    (
        lat_rad + n / (earth::meridian_radius_m(lat_rad) + height_m),
        lon_rad + e / ((earth::transverse_radius_m(lat_rad) + height_m) * lat_rad.cos()),
        height_m - d,
    )
}
