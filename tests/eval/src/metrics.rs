//! Accuracy of a run against the truth: position, velocity and attitude errors, the error at
//! the end and the largest within each GNSS outage, and the filter's consistency (NEES).

use ins_estimator::earth;
use ins_estimator::eskf::SensorErrors;
use ins_estimator::modes::{Estimator, physical_values};
use ins_estimator::navigator::{Solution, status, wrap_pi};
use ins_estimator::strapdown::NavState;
use ins_sim::truth::TruthState;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::drive::Drive;

/// 95 % two-sided bounds of a chi-square with 3 degrees of freedom (NEES of one 3-vector).
pub const NEES3_BOUNDS: (f64, f64) = (0.2158, 9.3484);

/// Errors of one solution against the truth at the same instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochError {
    /// Time, s.
    pub time_s: f64,
    /// Position error (estimate − truth) north, east, down, m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity error, NED, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Attitude error φ (`Ĉ = (I − [φ×])·C`), NED, rad.
    pub att_rad: Vector3<f64>,
    /// Heading error, wrapped, rad.
    pub heading_rad: f64,
    /// Roll and pitch errors, rad.
    pub roll_rad: f64,
    /// Pitch error, rad.
    pub pitch_rad: f64,
    /// Horizontal position sigma the filter claimed, m (√(σ_N² + σ_E²)).
    pub claimed_horizontal_m: f64,
    /// Heading sigma the filter claimed, rad.
    pub claimed_heading_rad: f64,
    /// NEES of position, velocity and attitude (3 degrees of freedom each).
    pub nees: [f64; 3],
    /// Status bits of the solution.
    pub status: u32,
    /// Time since the last fused GNSS update, s (the solution's `dead_reckoning_s`).
    pub dead_reckoning_s: f64,
    /// Estimated minus true sensor errors.
    pub sensor: SensorErrors,
    /// The filter's sigmas of the sensor errors (gyro bias, accelerometer bias, gyro scale,
    /// accelerometer scale).
    pub sensor_sigma: [Vector3<f64>; 4],
}

/// The navigation state of a truth record.
pub fn truth_nav(truth: &TruthState) -> NavState {
    let [w, x, y, z] = truth.q_nav_from_body;
    NavState {
        lat_rad: truth.lat_rad,
        lon_rad: truth.lon_rad,
        height_m: truth.height_m,
        vel_ned_mps: Vector3::from(truth.vel_ned_mps),
        q_nav_from_body: UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    }
}

/// `a − b` as a NED offset at `b`, m.
pub fn position_difference_ned_m(a: &NavState, b: &NavState) -> Vector3<f64> {
    let lat = b.lat_rad;
    Vector3::new(
        (a.lat_rad - lat) * (earth::meridian_radius_m(lat) + b.height_m),
        wrap_pi(a.lon_rad - b.lon_rad) * (earth::transverse_radius_m(lat) + b.height_m) * lat.cos(),
        b.height_m - a.height_m,
    )
}

/// The error of `solution` against `truth`.
pub fn epoch_error(
    solution: &Solution,
    truth: &NavState,
    sensor_truth: &SensorErrors,
) -> EpochError {
    let est = &solution.nav;
    let pos = position_difference_ned_m(est, truth);
    let vel = est.vel_ned_mps - truth.vel_ned_mps;
    // Ĉ·Cᵀ = I − [φ×]: φ is minus the rotation vector of q̂ ⊗ q⁻¹.
    let att = -(est.q_nav_from_body * truth.q_nav_from_body.inverse()).scaled_axis();
    let (r, p, y) = est.roll_pitch_yaw_rad();
    let (rt, pt, yt) = truth.roll_pitch_yaw_rad();
    let cov = &solution.nav_covariance;
    let nees = [0, 3, 6].map(|i| {
        let block: Matrix3<f64> = cov.fixed_view::<3, 3>(i, i).into_owned();
        let e = [pos, vel, att][i / 3];
        block
            .try_inverse()
            .map_or(f64::NAN, |inv| (e.transpose() * inv * e)[(0, 0)])
    });
    EpochError {
        time_s: solution.time_s,
        pos_ned_m: pos,
        vel_ned_mps: vel,
        att_rad: att,
        heading_rad: wrap_pi(y - yt),
        roll_rad: wrap_pi(r - rt),
        pitch_rad: p - pt,
        claimed_horizontal_m: (solution.pos_var_ned_m2.x + solution.pos_var_ned_m2.y).sqrt(),
        claimed_heading_rad: solution.att_var_rad2.z.sqrt(),
        nees,
        status: solution.status,
        dead_reckoning_s: solution.dead_reckoning_s,
        sensor: SensorErrors {
            gyro_bias_radps: solution.sensor.gyro_bias_radps - sensor_truth.gyro_bias_radps,
            accel_bias_mps2: solution.sensor.accel_bias_mps2 - sensor_truth.accel_bias_mps2,
            gyro_scale: solution.sensor.gyro_scale - sensor_truth.gyro_scale,
            accel_scale: solution.sensor.accel_scale - sensor_truth.accel_scale,
            // Not compared with the truth here (the scenario's mounting is not a sensor error).
            ..SensorErrors::default()
        },
        sensor_sigma: solution.sensor_sigma,
    }
}

/// Figures of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Time the heading became valid, s (`None`: never).
    pub aligned_at_s: Option<f64>,
    /// Epochs evaluated (heading valid).
    pub epochs: usize,
    /// RMS horizontal position error while GNSS-aided ([`is_aided`]: a fix fused within the
    /// last [`AIDED_WITHIN_S`]), m.
    pub horizontal_rms_aided_m: f64,
    /// RMS of the horizontal sigma the filter claimed while aided, m.
    pub claimed_horizontal_rms_aided_m: f64,
    /// Largest horizontal error within each outage, m.
    pub outage_max_m: Vec<f64>,
    /// Horizontal error at the end of each outage, m.
    pub outage_end_m: Vec<f64>,
    /// Horizontal sigma claimed at the end of each outage, m.
    pub outage_end_claimed_m: Vec<f64>,
    /// Per outage that began while navigating and ended at least [`RECOVERY_SEEN_S`] before
    /// the drive, from its end to the time of validity of the first fix used after it (fused,
    /// or reset to), s (infinite: none was): at 1 Hz, 2 s means the third fix was taken.
    pub outage_recovery_s: Vec<f64>,
    /// RMS velocity error (3-D), m/s.
    pub velocity_rms_mps: f64,
    /// RMS heading error, rad.
    pub heading_rms_rad: f64,
    /// RMS heading sigma claimed, rad.
    pub claimed_heading_rms_rad: f64,
    /// Largest heading error, rad.
    pub heading_max_rad: f64,
    /// RMS roll and pitch errors, rad.
    pub roll_rms_rad: f64,
    /// RMS pitch error, rad.
    pub pitch_rms_rad: f64,
    /// Mean NEES of position, velocity, attitude (3 is consistent).
    pub nees_mean: [f64; 3],
    /// Fraction of epochs whose NEES lies within [`NEES3_BOUNDS`] (0.95 is consistent).
    pub nees_within_95: [f64; 3],
    /// Fraction of epochs whose NEES lies below [`NEES3_BOUNDS`] (the filter pessimistic).
    pub nees_below_95: [f64; 3],
}

/// An outage's recovery is measured when the drive goes on this long after it, s.
pub const RECOVERY_SEEN_S: f64 = 10.0;

/// A solution counts as GNSS-aided when a fix was fused within this, s: a fix that arrived
/// and was rejected does not make it aided.
pub const AIDED_WITHIN_S: f64 = 2.0;

/// Whether an epoch was GNSS-aided: the solution says so (`GNSS_AIDED`) and its last fused
/// fix is at most [`AIDED_WITHIN_S`] old.
pub fn is_aided(e: &EpochError) -> bool {
    e.status & status::GNSS_AIDED != 0 && e.dead_reckoning_s <= AIDED_WITHIN_S
}

/// Counts frozen epochs: a solution whose position, velocity and attitude are identical to the
/// previous one's while the vehicle moves, and whose status still claims a valid position.
#[derive(Debug, Clone, Default)]
pub struct FrozenCounter {
    previous: Option<NavState>,
    /// Frozen epochs so far.
    pub frozen: u64,
}

/// The vehicle moves when its true speed is above this, m/s.
pub const MOVING_MPS: f64 = 0.5;

impl FrozenCounter {
    /// Looks at the next solution, with the true speed at its instant.
    pub fn add(&mut self, solution: &Solution, true_speed_mps: f64) {
        let nav = solution.nav;
        if let Some(prev) = &self.previous {
            let same = prev.lat_rad == nav.lat_rad
                && prev.lon_rad == nav.lon_rad
                && prev.height_m == nav.height_m
                && prev.vel_ned_mps == nav.vel_ned_mps
                && prev.q_nav_from_body == nav.q_nav_from_body;
            if same && true_speed_mps > MOVING_MPS && solution.status & status::POSITION_VALID != 0
            {
                self.frozen += 1;
            }
        }
        self.previous = Some(nav);
    }
}

/// Summarises epoch errors with the drive's outages.
pub fn summarise(errors: &[EpochError], outages: &[(f64, f64)]) -> Summary {
    let aligned: Vec<&EpochError> = errors
        .iter()
        .filter(|e| e.status & status::HEADING_VALID != 0)
        .collect();
    let horizontal = |e: &EpochError| e.pos_ned_m.x.hypot(e.pos_ned_m.y);
    let aided: Vec<&&EpochError> = aligned.iter().filter(|e| is_aided(e)).collect();
    let rms = |values: &mut dyn Iterator<Item = f64>| {
        let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
        if n == 0 {
            f64::NAN
        } else {
            (sum / n as f64).sqrt()
        }
    };
    let mut outage_max_m = Vec::new();
    let mut outage_end_m = Vec::new();
    let mut outage_end_claimed_m = Vec::new();
    let mut outage_recovery_s = Vec::new();
    for &(a, b) in outages {
        // Outages of a navigating solution that the drive outlasts long enough to tell.
        let navigating_before = aligned.first().is_some_and(|e| e.time_s <= a);
        let seen_after = errors
            .last()
            .is_some_and(|e| e.time_s >= b + RECOVERY_SEEN_S);
        if navigating_before && seen_after {
            let fused_after = errors
                .iter()
                .filter(|e| e.time_s >= b && is_aided(e))
                .map(|e| e.time_s - e.dead_reckoning_s)
                .find(|&fused_s| fused_s >= b - 1e-6);
            outage_recovery_s.push(fused_after.map_or(f64::INFINITY, |t| t - b));
        }
        let within: Vec<&&EpochError> = aligned
            .iter()
            .filter(|e| e.time_s > a && e.time_s < b)
            .collect();
        if let Some(last) = within.last() {
            outage_max_m.push(within.iter().map(|e| horizontal(e)).fold(0.0, f64::max));
            outage_end_m.push(horizontal(last));
            outage_end_claimed_m.push(last.claimed_horizontal_m);
        }
    }
    let n = aligned.len().max(1) as f64;
    let nees_mean = [0, 1, 2].map(|k| aligned.iter().map(|e| e.nees[k]).sum::<f64>() / n);
    let nees_within_95 = [0, 1, 2].map(|k| {
        aligned
            .iter()
            .filter(|e| (NEES3_BOUNDS.0..=NEES3_BOUNDS.1).contains(&e.nees[k]))
            .count() as f64
            / n
    });
    let nees_below_95 = [0, 1, 2].map(|k| {
        aligned
            .iter()
            .filter(|e| e.nees[k] < NEES3_BOUNDS.0)
            .count() as f64
            / n
    });
    Summary {
        aligned_at_s: aligned.first().map(|e| e.time_s),
        epochs: aligned.len(),
        horizontal_rms_aided_m: rms(&mut aided.iter().map(|e| horizontal(e))),
        claimed_horizontal_rms_aided_m: rms(&mut aided.iter().map(|e| e.claimed_horizontal_m)),
        outage_max_m,
        outage_end_m,
        outage_end_claimed_m,
        outage_recovery_s,
        velocity_rms_mps: rms(&mut aligned.iter().map(|e| e.vel_ned_mps.norm())),
        heading_rms_rad: rms(&mut aligned.iter().map(|e| e.heading_rad)),
        claimed_heading_rms_rad: rms(&mut aligned.iter().map(|e| e.claimed_heading_rad)),
        heading_max_rad: aligned
            .iter()
            .map(|e| e.heading_rad.abs())
            .fold(0.0, f64::max),
        roll_rms_rad: rms(&mut aligned.iter().map(|e| e.roll_rad)),
        pitch_rms_rad: rms(&mut aligned.iter().map(|e| e.pitch_rad)),
        nees_mean,
        nees_within_95,
        nees_below_95,
    }
}

/// Runs `estimator` over `drive` (fixes pushed when their time of validity has come, as a
/// receiver with no latency would deliver them) and returns the error at every sample with a
/// solution.
pub fn run(estimator: &mut Estimator, drive: &Drive) -> Vec<EpochError> {
    let mut errors = Vec::with_capacity(drive.imu.len());
    replay(estimator, drive, |k, solution, _| {
        errors.push(epoch_error(
            &solution,
            &truth_nav(&drive.truth[k]),
            &drive.sensor_truth[k],
        ));
    });
    errors
}

/// Feeds `drive` (the channels' volts) to `estimator`, each fix before the first sample at or
/// after its time of validity, and hands `each` the index of every sample with a (current)
/// solution, the solution and the estimator (for its primary filters).
pub fn replay(
    estimator: &mut Estimator,
    drive: &Drive,
    each: impl FnMut(usize, Solution, &Estimator),
) {
    feed(
        estimator,
        drive,
        |estimator, k| {
            let sample = &drive.imu[k];
            estimator.push_wheel_codes(sample.time_s, &drive.codes[k], 0);
            estimator.push_sample(sample.time_s, &drive.volts[k], None, sample.saturated_mask);
        },
        each,
    );
}

/// [`replay`] of the drive's samples in physical units ([`physical_values`]), for an
/// estimator made for them (`ins-eval kfgins`'s, `KfginsConfig::estimator`).
pub fn replay_physical(
    estimator: &mut Estimator,
    drive: &Drive,
    each: impl FnMut(usize, Solution, &Estimator),
) {
    feed(
        estimator,
        drive,
        |estimator, k| {
            let sample = &drive.imu[k];
            let dt_s = k
                .checked_sub(1)
                .map_or(0.0, |j| sample.time_s - drive.imu[j].time_s);
            let values = physical_values(&sample.data, dt_s);
            estimator.push_sample(sample.time_s, &values, None, sample.saturated_mask);
        },
        each,
    );
}

/// The loop of [`replay`]: `push` gives the estimator sample `k`.
fn feed(
    estimator: &mut Estimator,
    drive: &Drive,
    mut push: impl FnMut(&mut Estimator, usize),
    mut each: impl FnMut(usize, Solution, &Estimator),
) {
    let mut next_fix = 0;
    for (k, sample) in drive.imu.iter().enumerate() {
        while let Some(fix) = drive.gnss.get(next_fix) {
            if fix.time_s > sample.time_s {
                break;
            }
            estimator.push_gnss(*fix);
            next_fix += 1;
        }
        push(estimator, k);
        if let Some(solution) = estimator.current_solution() {
            each(k, solution, estimator);
        }
    }
}

impl Summary {
    /// Column names of [`Summary::table_row`].
    pub fn table_header() -> String {
        format!(
            "{:>5} {:>8} {:>9} {:>9} {:>10} {:>10} {:>10} {:>8} {:>9} {:>9} {:>8} {:>8} {:>17} {:>17}",
            "seed",
            "aligned",
            "hor_rms",
            "(claim)",
            "outage_max",
            "outage_end",
            "(claim)",
            "vel_rms",
            "head_rms",
            "(claim)",
            "roll_rms",
            "ptch_rms",
            "NEES p/v/a",
            "in95% p/v/a",
        )
    }

    /// One line of figures: distances in m, speeds in m/s, angles in degrees; outage figures
    /// are means over the outages.
    pub fn table_row(&self, seed: u64) -> String {
        let mean = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let [n0, n1, n2] = self.nees_mean;
        let [w0, w1, w2] = self.nees_within_95.map(|f| f * 100.0);
        format!(
            "{:>5} {:>8} {:>9.2} {:>9.2} {:>10.2} {:>10.2} {:>10.2} {:>8.3} {:>9.3} {:>9.3} {:>8.3} {:>8.3} {:>17} {:>17}",
            seed,
            self.aligned_at_s
                .map_or("never".to_owned(), |t| format!("{t:.1}")),
            self.horizontal_rms_aided_m,
            self.claimed_horizontal_rms_aided_m,
            mean(&self.outage_max_m),
            mean(&self.outage_end_m),
            mean(&self.outage_end_claimed_m),
            self.velocity_rms_mps,
            self.heading_rms_rad.to_degrees(),
            self.claimed_heading_rms_rad.to_degrees(),
            self.roll_rms_rad.to_degrees(),
            self.pitch_rms_rad.to_degrees(),
            format!("{n0:.1}/{n1:.1}/{n2:.1}"),
            format!("{w0:.0}/{w1:.0}/{w2:.0}"),
        )
    }
}

/// Writes epoch errors as CSV: time, position, velocity and attitude errors (m, m/s, deg),
/// heading error and claimed sigmas, NEES, status.
pub fn write_errors_csv(
    out: &mut impl std::io::Write,
    errors: &[EpochError],
) -> std::io::Result<()> {
    writeln!(
        out,
        "t_s,err_n_m,err_e_m,err_d_m,err_vn_mps,err_ve_mps,err_vd_mps,err_roll_deg,err_pitch_deg,err_heading_deg,claimed_horizontal_m,claimed_heading_deg,nees_pos,nees_vel,nees_att,status,\
err_bg_x_dph,err_bg_y_dph,err_bg_z_dph,sigma_bg_z_dph,err_ba_x_mg,err_ba_y_mg,err_ba_z_mg,sigma_ba_x_mg,\
err_sg_x_pct,err_sg_y_pct,err_sg_z_pct,sigma_sg_z_pct,err_sa_x_pct,err_sa_y_pct,err_sa_z_pct,sigma_sa_x_pct"
    )?;
    for e in errors {
        write!(
            out,
            "{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.3},{:.4},{:.2},{:.2},{:.2},{}",
            e.time_s,
            e.pos_ned_m.x,
            e.pos_ned_m.y,
            e.pos_ned_m.z,
            e.vel_ned_mps.x,
            e.vel_ned_mps.y,
            e.vel_ned_mps.z,
            e.roll_rad.to_degrees(),
            e.pitch_rad.to_degrees(),
            e.heading_rad.to_degrees(),
            e.claimed_horizontal_m,
            e.claimed_heading_rad.to_degrees(),
            e.nees[0],
            e.nees[1],
            e.nees[2],
            e.status
        )?;
        let dph = |v: f64| v.to_degrees() * 3600.0;
        let mg = |v: f64| v / 9.80665e-3;
        let pct = |v: f64| v * 100.0;
        let s = &e.sensor;
        let [sbg, sba, ssg, ssa] = e.sensor_sigma;
        writeln!(
            out,
            ",{:.2},{:.2},{:.2},{:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}",
            dph(s.gyro_bias_radps.x),
            dph(s.gyro_bias_radps.y),
            dph(s.gyro_bias_radps.z),
            dph(sbg.z),
            mg(s.accel_bias_mps2.x),
            mg(s.accel_bias_mps2.y),
            mg(s.accel_bias_mps2.z),
            mg(sba.x),
            pct(s.gyro_scale.x),
            pct(s.gyro_scale.y),
            pct(s.gyro_scale.z),
            pct(ssg.z),
            pct(s.accel_scale.x),
            pct(s.accel_scale.y),
            pct(s.accel_scale.z),
            pct(ssa.x),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An aligned epoch at `time_s` whose last fused fix is `fused_s` (None: GNSS not aided).
    fn epoch(time_s: f64, fused_s: Option<f64>) -> EpochError {
        let aided = fused_s.map_or(0, |_| status::GNSS_AIDED);
        EpochError {
            time_s,
            pos_ned_m: Vector3::new(3.0, 4.0, 0.0),
            vel_ned_mps: Vector3::zeros(),
            att_rad: Vector3::zeros(),
            heading_rad: 0.0,
            roll_rad: 0.0,
            pitch_rad: 0.0,
            claimed_horizontal_m: 5.0,
            claimed_heading_rad: 0.01,
            nees: [3.0; 3],
            status: status::HEADING_VALID | status::POSITION_VALID | aided,
            dead_reckoning_s: fused_s.map_or(100.0, |f| time_s - f),
            sensor: SensorErrors::default(),
            sensor_sigma: [Vector3::zeros(); 4],
        }
    }

    #[test]
    fn recovery_is_the_first_fix_fused_after_the_outage() {
        // Outage 10..20 s; fixes at 20 and 21 rejected, the one at 22 fused.
        let mut errors: Vec<EpochError> = (0..10)
            .map(|t| epoch(f64::from(t), Some(f64::from(t))))
            .collect();
        errors.extend((10..22).map(|t| epoch(f64::from(t), None)));
        errors.extend((22..35).map(|t| epoch(f64::from(t), Some(22.0))));
        let s = summarise(&errors, &[(10.0, 20.0)]);
        assert_eq!(s.outage_recovery_s, vec![2.0]);
        // Still aided at the outage's end from a fix before it: that is no recovery.
        let mut stale: Vec<EpochError> = (0..21).map(|t| epoch(f64::from(t), Some(9.5))).collect();
        stale.extend((21..35).map(|t| epoch(f64::from(t), Some(21.0))));
        let s = summarise(&stale, &[(10.0, 20.0)]);
        assert_eq!(s.outage_recovery_s, vec![1.0]);
        // Never recovered.
        let never: Vec<EpochError> = (0..35).map(|t| epoch(f64::from(t), None)).collect();
        let s = summarise(&never, &[(10.0, 20.0)]);
        assert_eq!(s.outage_recovery_s, vec![f64::INFINITY]);
        assert!((s.outage_max_m[0] - 5.0).abs() < 1e-12);
        // Not measured: before alignment (the receiver's first fix), and at the drive's end.
        let s = summarise(&never[5..], &[(0.0, 4.0), (27.0, 30.0)]);
        assert!(s.outage_recovery_s.is_empty());
    }
}
