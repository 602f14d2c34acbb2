//! The standstill detector: is the vehicle at rest?
//!
//! Rest is decided by what cannot be fooled by a sensor error the filter has not learnt yet:
//!
//! - **the signals' variance** over the detector's window, against limits that come from the
//!   data as well as the configuration: a parked car with its engine running vibrates (0.6 m/s²
//!   and 1 °/s are common on a roof), so the limit is at least [`FLOOR_FACTOR`] times the
//!   quietest window seen lately, and at least twice the sensor's own white noise at its rate;
//! - **the GNSS speed** where there is a recent fix: the receiver's velocity, or without one
//!   the least-squares speed through the recent positions ([`PositionTrack`]), allowing for its
//!   noise (2 m of white position noise makes 3–5 m/s of apparent speed between two 1 Hz fixes,
//!   but a line through five fixes knows the speed to half a metre per second);
//! - what the navigation filter says, *with its own uncertainty*: its speed once aligned (a
//!   stop in a GNSS outage), the mean turn rate against the Earth's only where the gyro offsets
//!   are known (the caller passes the allowance), the horizontal specific force with the tilt
//!   uncertainty allowed for.
//!
//! Nothing allocates; the statistics are exponentially weighted, so no buffer is needed at any
//! sample rate.

use nalgebra::Vector3;

use crate::earth;

/// The data-derived variance limit is this many times the quietest window's standard deviation.
pub const FLOOR_FACTOR: f64 = 2.0;
/// The quietest window is forgotten over this long, s (the floor rises by this time constant),
/// so a change of vehicle or of mounting is learnt within minutes.
const FLOOR_FORGET_S: f64 = 600.0;
/// Fixes the position track keeps.
const TRACK: usize = 6;
/// A position track spans at most this long, s.
const TRACK_SPAN_S: f64 = 5.5;
/// Most the horizontal specific force test allows for the tilt's uncertainty, m/s².
const MAX_TILT_ALLOWANCE_MPS2: f64 = 0.05;
/// A GNSS speed older than this says nothing about now, s.
const GNSS_SPEED_AGE_S: f64 = 2.0;

/// Tuning of the standstill detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandstillConfig {
    /// Time constant of the detector's running means and variances, s.
    pub window_s: f64,
    /// Largest standard deviation of each turn rate, rad/s (raised by the data: see the module
    /// documentation).
    pub max_rate_std_radps: f64,
    /// Largest standard deviation of each specific force, m/s² (raised by the data).
    pub max_accel_std_mps2: f64,
    /// Largest mean turn rate (Earth rate removed), rad/s, beyond the gyro offsets' allowance.
    pub max_mean_rate_radps: f64,
    /// Largest mean horizontal specific force, m/s², beyond the tilt's allowance.
    pub max_mean_horizontal_accel_mps2: f64,
    /// Largest GNSS speed when there is a recent fix, m/s (raised to 3σ of its noise).
    pub max_gnss_speed_mps: f64,
    /// Largest speed the filter itself estimates, m/s: without vibration (simulations) steady
    /// cruising in a GNSS outage looks like rest to every other test.
    pub max_estimated_speed_mps: f64,
}

/// Running means and variances with time constant `window_s` (exponential weighting).
#[derive(Debug, Clone, Copy, Default)]
pub struct RunningStats {
    mean: Vector3<f64>,
    var: Vector3<f64>,
    weight_s: f64,
}

impl RunningStats {
    /// Adds a value held for `dt_s`.
    pub fn push(&mut self, x: &Vector3<f64>, dt_s: f64, window_s: f64) {
        let alpha = if self.weight_s == 0.0 {
            1.0
        } else {
            (dt_s / window_s).min(1.0)
        };
        let delta = x - self.mean;
        self.mean += delta * alpha;
        self.var = (self.var + delta.component_mul(&delta) * alpha) * (1.0 - alpha);
        self.weight_s += dt_s;
    }

    /// Whether a whole window has been seen.
    pub fn full(&self, window_s: f64) -> bool {
        self.weight_s >= window_s
    }

    /// The running mean.
    pub fn mean(&self) -> Vector3<f64> {
        self.mean
    }

    /// Shifts the mean (a correction applied to the samples since).
    pub fn shift_mean(&mut self, by: &Vector3<f64>) {
        self.mean += by;
    }

    /// The largest standard deviation over the three axes.
    pub fn max_std(&self) -> f64 {
        self.var.max().max(0.0).sqrt()
    }
}

/// Recent GNSS positions, for the speed and course of a receiver that gives no velocity: the
/// least-squares line through them.
#[derive(Debug, Clone, Copy, Default)]
pub struct PositionTrack {
    /// `(time s, north m, east m, sigma m)` relative to `origin`, oldest first.
    fixes: [(f64, f64, f64, f64); TRACK],
    len: usize,
    origin: Option<(f64, f64)>,
}

/// A horizontal velocity from GNSS, with its noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundVelocity {
    /// Time of validity, s.
    pub time_s: f64,
    /// North and east velocity, m/s.
    pub vel_ne_mps: (f64, f64),
    /// Standard deviation of each component, m/s.
    pub sigma_mps: f64,
}

impl GroundVelocity {
    /// Speed over ground, m/s.
    pub fn speed_mps(&self) -> f64 {
        self.vel_ne_mps.0.hypot(self.vel_ne_mps.1)
    }

    /// Course over ground, rad from north towards east.
    pub fn course_rad(&self) -> f64 {
        self.vel_ne_mps.1.atan2(self.vel_ne_mps.0)
    }
}

impl PositionTrack {
    /// Forgets every fix.
    pub fn clear(&mut self) {
        self.len = 0;
        self.origin = None;
    }

    /// Adds a fix (geodetic, rad and m) with its horizontal sigma, m. Fixes older than the
    /// track's span, or out of time order, are dropped.
    pub fn push(&mut self, time_s: f64, lat_rad: f64, lon_rad: f64, height_m: f64, sigma_m: f64) {
        if self.len > 0 && self.fixes[self.len - 1].0 >= time_s {
            self.clear();
        }
        let (lat0, lon0) = *self.origin.get_or_insert((lat_rad, lon_rad));
        let north = (lat_rad - lat0) * (earth::meridian_radius_m(lat0) + height_m);
        let east = crate::navigator::wrap_pi(lon_rad - lon0)
            * (earth::transverse_radius_m(lat0) + height_m)
            * lat0.cos();
        if self.len == TRACK {
            self.fixes.copy_within(1.., 0);
            self.len -= 1;
        }
        self.fixes[self.len] = (time_s, north, east, sigma_m);
        self.len += 1;
        let keep_from = self.fixes[..self.len]
            .iter()
            .position(|f| time_s - f.0 <= TRACK_SPAN_S)
            .unwrap_or(self.len - 1);
        if keep_from > 0 {
            self.fixes.copy_within(keep_from..self.len, 0);
            self.len -= keep_from;
        }
    }

    /// The velocity of the least-squares line through the last `count` fixes (at least two),
    /// if there are that many.
    pub fn velocity(&self, count: usize) -> Option<GroundVelocity> {
        let count = count.max(2);
        if self.len < count {
            return None;
        }
        let fixes = &self.fixes[self.len - count..self.len];
        let n = count as f64;
        let t_mean = fixes.iter().map(|f| f.0).sum::<f64>() / n;
        let stt: f64 = fixes.iter().map(|f| (f.0 - t_mean).powi(2)).sum();
        if stt <= 0.0 {
            return None;
        }
        let slope = |pick: fn(&(f64, f64, f64, f64)) -> f64| {
            fixes.iter().map(|f| (f.0 - t_mean) * pick(f)).sum::<f64>() / stt
        };
        let sigma_pos = fixes.iter().map(|f| f.3).fold(0.0, f64::max);
        // A line is a motion only if the fixes lie on it within their noise: a receiver's
        // jump (multipath) makes a steep line the fixes do not fit.
        let (vn, ve) = (slope(|f| f.1), slope(|f| f.2));
        if count > 2 {
            let mean =
                |pick: fn(&(f64, f64, f64, f64)) -> f64| fixes.iter().map(pick).sum::<f64>() / n;
            let (n0, e0) = (mean(|f| f.1), mean(|f| f.2));
            let squares: f64 = fixes
                .iter()
                .map(|f| {
                    let dt = f.0 - t_mean;
                    (f.1 - n0 - vn * dt).powi(2) + (f.2 - e0 - ve * dt).powi(2)
                })
                .sum();
            let gate = chi2_999(2 * (count - 2));
            if squares > gate * sigma_pos * sigma_pos {
                return None;
            }
        }
        Some(GroundVelocity {
            time_s: fixes[count - 1].0,
            vel_ne_mps: (vn, ve),
            // Var(slope) = σ²/Σ(t − t̄)².
            sigma_mps: sigma_pos / stt.sqrt(),
        })
    }
}

/// The 0.999 quantile of the chi-square distribution with `dof` degrees of freedom, by the
/// Wilson–Hilferty approximation (within 3 % from 2 degrees of freedom on, erring high): the gate on the
/// fixes' scatter about their line.
fn chi2_999(dof: usize) -> f64 {
    let k = dof.max(1) as f64;
    let z = 3.090_232; // the standard normal's 0.999 quantile
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

/// What the navigation filter knows, for the detector's filter-dependent tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterView {
    /// The filter's speed, m/s.
    pub speed_mps: f64,
    /// The Earth's rate in the body frame, rad/s.
    pub earth_rate_body_radps: Vector3<f64>,
    /// The mean specific force turned into the navigation frame, m/s².
    pub mean_force_ned_mps2: Vector3<f64>,
    /// Roll and pitch uncertainty (largest), rad.
    pub tilt_sigma_rad: f64,
    /// How far the mean turn rate may be off from the Earth's through offsets not yet known,
    /// rad/s; `None`: the offsets are not known at all (no mean-rate test).
    pub gyro_offset_allowance_radps: Option<f64>,
}

/// What the detector weighs beside the sample itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context {
    /// The sample's time, s.
    pub now_s: f64,
    /// Twice the sensors' own white noise at this rate: (rate rad/s, force m/s²).
    pub white_limits: (f64, f64),
    /// The newest GNSS ground velocity.
    pub gnss: Option<GroundVelocity>,
    /// What the navigation filter knows, once it is aligned.
    pub filter: Option<FilterView>,
}

/// The standstill detector. See the module documentation.
#[derive(Debug, Clone, Copy)]
pub struct StandstillDetector {
    config: StandstillConfig,
    rate: RunningStats,
    force: RunningStats,
    /// Quietest window standard deviations seen (rate rad/s, force m/s²), forgotten slowly.
    floor: Option<(f64, f64)>,
    still: bool,
}

impl StandstillDetector {
    /// A detector that has seen nothing.
    pub fn new(config: StandstillConfig) -> Self {
        Self {
            config,
            rate: RunningStats::default(),
            force: RunningStats::default(),
            floor: None,
            still: false,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &StandstillConfig {
        &self.config
    }

    /// Forgets the window (a gap in the samples); the learnt floor stays.
    pub fn restart(&mut self) {
        self.rate = RunningStats::default();
        self.force = RunningStats::default();
        self.still = false;
    }

    /// The running statistics of the turn rate, rad/s.
    pub fn rate(&self) -> &RunningStats {
        &self.rate
    }

    /// The running statistics of the specific force, m/s².
    pub fn force(&self) -> &RunningStats {
        &self.force
    }

    /// Shifts the window's mean rate (the offsets were corrected by `by`).
    pub fn shift_mean_rate(&mut self, by: &Vector3<f64>) {
        self.rate.shift_mean(by);
    }

    /// The last decision.
    pub fn is_still(&self) -> bool {
        self.still
    }

    /// Adds one sample's corrected rate (rad/s) and force (m/s²) over `dt_s`, and decides
    /// with what else is known at that instant.
    pub fn push(
        &mut self,
        rate: &Vector3<f64>,
        force: &Vector3<f64>,
        dt_s: f64,
        context: &Context,
    ) -> bool {
        let Context {
            now_s,
            white_limits,
            gnss,
            filter,
        } = *context;
        let cfg = self.config;
        self.rate.push(rate, dt_s, cfg.window_s);
        self.force.push(force, dt_s, cfg.window_s);
        if !self.rate.full(cfg.window_s) {
            self.still = false;
            return false;
        }
        let (rate_std, force_std) = (self.rate.max_std(), self.force.max_std());
        let gnss = gnss.filter(|g| now_s - g.time_s <= GNSS_SPEED_AGE_S);
        let gnss_still =
            gnss.is_none_or(|g| g.speed_mps() <= cfg.max_gnss_speed_mps.max(3.0 * g.sigma_mps));
        let filter_still = filter.is_none_or(|f| {
            let gravity_mps2 = 9.8;
            let mean_rate_ok = f.gyro_offset_allowance_radps.is_none_or(|allowance| {
                (self.rate.mean - f.earth_rate_body_radps).abs().max()
                    <= cfg.max_mean_rate_radps + 3.0 * allowance
            });
            // The tilt's uncertainty is allowed for up to a limit: more would take a gentle
            // start from rest for rest, and the zero-velocity updates would then pour the
            // acceleration into the tilt.
            let tilt_allowance =
                (3.0 * gravity_mps2 * f.tilt_sigma_rad.sin()).min(MAX_TILT_ALLOWANCE_MPS2);
            let horizontal = f.mean_force_ned_mps2.xy().norm();
            mean_rate_ok
                && horizontal <= cfg.max_mean_horizontal_accel_mps2 + tilt_allowance
                && f.speed_mps <= cfg.max_estimated_speed_mps
        });
        // The floor is learnt only from windows that something other than the variance says
        // are at rest (a GNSS speed, or the filter's): otherwise a drive that starts moving
        // would take its own vibration for the floor.
        let confirmed_rest = gnss_still && (gnss.is_some() || filter.is_some()) && filter_still;
        let grow = 1.0 + dt_s / FLOOR_FORGET_S;
        if let Some((r, f)) = self.floor.as_mut() {
            *r *= grow;
            *f *= grow;
        }
        if confirmed_rest {
            let (r, f) = self.floor.get_or_insert((rate_std, force_std));
            *r = r.min(rate_std);
            *f = f.min(force_std);
        }
        let (floor_rate, floor_force) = self.floor.unwrap_or((0.0, 0.0));
        let max_rate_std = cfg
            .max_rate_std_radps
            .max(white_limits.0)
            .max(FLOOR_FACTOR * floor_rate);
        let max_force_std = cfg
            .max_accel_std_mps2
            .max(white_limits.1)
            .max(FLOOR_FACTOR * floor_force);
        let quiet = rate_std <= max_rate_std && force_std <= max_force_std;
        self.still = quiet && gnss_still && filter_still;
        self.still
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn ctx(now_s: f64, gnss: Option<GroundVelocity>, filter: Option<FilterView>) -> Context {
        Context {
            now_s,
            white_limits: (0.0, 0.0),
            gnss,
            filter,
        }
    }

    fn config() -> StandstillConfig {
        StandstillConfig {
            window_s: 1.0,
            max_rate_std_radps: 0.5_f64.to_radians(),
            max_accel_std_mps2: 0.1,
            max_mean_rate_radps: 1.0_f64.to_radians(),
            max_mean_horizontal_accel_mps2: 0.05,
            max_gnss_speed_mps: 0.3,
            max_estimated_speed_mps: 0.5,
        }
    }

    /// Engine vibration: a 25 Hz shake of `accel` m/s² and `rate` rad/s on every axis.
    fn shake(
        detector: &mut StandstillDetector,
        seconds: f64,
        (accel, rate): (f64, f64),
        gnss_speed: Option<f64>,
    ) -> bool {
        let dt = 0.01;
        let mut still = false;
        for k in 0..(seconds / dt) as usize {
            let phase = (k as f64 * dt * 25.0 * std::f64::consts::TAU).sin();
            let w = Vector3::repeat(rate * phase) + Vector3::new(0.01, -0.01, 0.005);
            let f = Vector3::new(0.0, 0.0, -9.81) + Vector3::repeat(accel * phase);
            let t = k as f64 * dt;
            let gnss = gnss_speed.map(|speed| GroundVelocity {
                time_s: t,
                vel_ne_mps: (speed, 0.0),
                sigma_mps: 0.05,
            });
            still = detector.push(&w, &f, dt, &ctx(t, gnss, None));
        }
        still
    }

    #[test]
    fn a_vibrating_parked_car_is_at_rest_and_driving_vibration_is_not() {
        let idle = (0.6, 1.3_f64.to_radians());
        let mut detector = StandstillDetector::new(config());
        // Without anything else saying rest, the vibration is over the limits configured for
        // a quiet bench: a drive could be starting.
        assert!(!shake(&mut detector, 5.0, idle, None));
        // Parked with the engine running, a receiver saying 0 m/s: learnt as rest.
        assert!(shake(&mut detector, 5.0, idle, Some(0.0)));
        // Then without GNSS (a garage) the same vibration is still rest ...
        assert!(shake(&mut detector, 5.0, idle, None));
        // ... and driving, which shakes several times harder, is not.
        assert!(!shake(
            &mut detector,
            5.0,
            (2.5, 5.0_f64.to_radians()),
            None
        ));
    }

    #[test]
    fn gnss_speed_decides_against_a_quiet_imu() {
        let mut detector = StandstillDetector::new(config());
        let dt = 0.01;
        let f = Vector3::new(0.0, 0.0, -9.81);
        let moving = GroundVelocity {
            time_s: 0.0,
            vel_ne_mps: (8.0, 3.0),
            sigma_mps: 1.4,
        };
        let mut still = true;
        for k in 0..200 {
            let t = f64::from(k) * dt;
            still = detector.push(&Vector3::zeros(), &f, dt, &ctx(t, Some(moving), None));
        }
        assert!(!still, "8.5 m/s of GNSS speed known to 1.4 m/s is not rest");
        // 7.6 m/s between two fixes of a 2 m receiver is within 3σ of its noise.
        let noise = GroundVelocity {
            vel_ne_mps: (7.0, 3.0),
            sigma_mps: 2.83,
            ..moving
        };
        assert!(detector.push(&Vector3::zeros(), &f, dt, &ctx(2.0, Some(noise), None)));
    }

    #[test]
    fn a_line_through_noisy_fixes_knows_the_speed() {
        let mut track = PositionTrack::default();
        let lat0 = 0.5_f64;
        let rm = earth::meridian_radius_m(lat0);
        // 10 m/s north, with ±2 m alternating errors.
        for k in 0..6 {
            let north = 10.0 * f64::from(k) + if k % 2 == 0 { 2.0 } else { -2.0 };
            track.push(f64::from(k), lat0 + north / rm, 0.2, 0.0, 2.0);
        }
        let v = track.velocity(6).unwrap();
        assert!((v.vel_ne_mps.0 - 10.0).abs() < 1.0, "{v:?}");
        assert!(v.vel_ne_mps.1.abs() < 1e-6);
        assert!(v.sigma_mps < 0.5, "{v:?}");
        assert!(track.velocity(7).is_none());
        // A fix out of order starts a new track.
        track.push(2.0, lat0, 0.2, 0.0, 2.0);
        assert!(track.velocity(2).is_none());
    }

    #[test]
    fn the_gate_matches_the_chi_square_table() {
        for (dof, table) in [(2, 13.816), (4, 18.467), (6, 22.458), (8, 26.124)] {
            let ratio = chi2_999(dof) / table;
            assert!((1.0..1.03).contains(&ratio), "{dof}: {ratio}");
        }
    }

    #[test]
    fn a_jump_of_the_fixes_is_no_motion() {
        let mut track = PositionTrack::default();
        let lat0 = 0.5_f64;
        let rm = earth::meridian_radius_m(lat0);
        for (k, north) in [0.0, 0.5, -0.3, 50.0, 50.2].into_iter().enumerate() {
            track.push(k as f64, lat0 + north / rm, 0.2, 0.0, 2.0);
        }
        for n in 3..=5 {
            assert!(
                track.velocity(n).is_none(),
                "{n} fixes: {:?}",
                track.velocity(n)
            );
        }
    }

    #[test]
    fn an_unknown_gyro_offset_does_not_hide_rest() {
        let mut detector = StandstillDetector::new(config());
        let dt = 0.01;
        let w = Vector3::new(0.0, 0.0, 1.5_f64.to_radians());
        let f = Vector3::new(0.0, 0.0, -9.81);
        let view = |allowance| FilterView {
            speed_mps: 0.0,
            earth_rate_body_radps: Vector3::zeros(),
            mean_force_ned_mps2: Vector3::new(0.0, 0.0, -9.81),
            tilt_sigma_rad: 0.01,
            gyro_offset_allowance_radps: allowance,
        };
        let mut still = false;
        for k in 0..200 {
            let t = f64::from(k) * dt;
            still = detector.push(&w, &f, dt, &ctx(t, None, Some(view(None))));
        }
        assert!(still);
        // Once the offsets are known to 0.01 °/s, 1.5 °/s of mean rate is a turn.
        let known = Some(0.01_f64.to_radians());
        let f2 = f;
        assert!(!detector.push(&w, &f2, dt, &ctx(2.0, None, Some(view(known)))));
    }
}
