//! What makes a simulated drive as unkind as a real one: the car's roll in turns and its
//! sideslip, the IMU away from the vehicle's reference point, engine and road vibration,
//! jittering sample times, turn-on sensor errors and the receiver's error profile.
//!
//! Every effect is off by default ([`Realism::default`]): a scenario without them moves and
//! measures exactly as before. The kinematic effects (roll, sideslip, lever arm, vibration) are
//! part of the truth, so the truth's rates and specific forces stay the exact derivatives of
//! its motion ([`crate::trajectory`]); the others act on the measurements (sample times,
//! sensor errors, GNSS errors). `docs/simulator.md` lists every key with its unit and default.

use std::f64::consts::TAU;

use rand::RngExt;
use serde::Deserialize;

use crate::gnss::GnssParams;
use crate::scenario::{MultipathEvent, ScenarioError, TimeWindow};
use crate::sensors::component_rng;

/// Generator stream of the vibration's frequencies and phases.
const VIBRATION_COMPONENT: u64 = 0x5649_4252_4154_494F; // "VIBRATIO"
/// Generator stream of the random multipath events.
const MULTIPATH_COMPONENT: u64 = 0x4D55_4C54_4950_4154; // "MULTIPAT"
/// Generator stream of the sample-time jitter.
const JITTER_COMPONENT: u64 = 0x4A49_5454_4552_2121; // "JITTER!!"

/// All the effects of one scenario.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Realism {
    /// The car's body: roll, sideslip, where the IMU sits.
    pub vehicle: VehicleEffects,
    /// Engine and road vibration of the IMU's mount.
    pub vibration: Vibration,
    /// Sample times and turn-on errors of the IMU.
    pub imu: ImuEffects,
    /// The GNSS receiver's errors and outputs.
    pub gnss: GnssProfile,
}

/// The car's body in motion (a vehicle only; all zero by default).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleEffects {
    /// Roll per m/s² of lateral (centripetal) acceleration, rad per m/s²: positive leans the
    /// body out of the turn (suspension roll), negative into it (a banked road).
    pub roll_per_lateral_accel_rad: f64,
    /// Sideslip (course minus heading) per m/s² of lateral acceleration, rad per m/s²:
    /// positive, the velocity points out of the turn.
    pub sideslip_per_lateral_accel_rad: f64,
    /// Position of the IMU relative to the vehicle's reference point (the point whose velocity
    /// follows the track: the rear axle's centre), vehicle frame FRD, m.
    pub imu_lever_arm_vehicle_m: [f64; 3],
}

/// Vibration of the IMU's mount: zero-mean oscillations, a sum of sinusoids (all zero by
/// default). The engine runs whenever the scenario runs (also at a standstill); the road's part
/// grows with speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vibration {
    /// Engine firing frequency, Hz (each seed draws within ±10 % of it; a second harmonic at
    /// twice it). 0 with no engine vibration.
    pub engine_hz: f64,
    /// Peak specific force of the engine's vibration on the vertical axis, m/s² (70 % at the
    /// firing frequency, 30 % at its harmonic; half of it on each horizontal axis).
    pub engine_accel_mps2: f64,
    /// Peak angular rate of the engine's vibration per axis, rad/s.
    pub engine_rate_radps: f64,
    /// Peak specific force of the road's vibration per m/s of speed, vertical axis, (m/s²)
    /// per (m/s) (half on each horizontal axis); narrow-band: four sinusoids per axis with
    /// frequencies drawn in `road_band_hz`.
    pub road_accel_per_mps: f64,
    /// Peak angular rate of the road's vibration per m/s of speed, per axis, (rad/s) per (m/s).
    pub road_rate_per_mps: f64,
    /// Band of the road's vibration, Hz.
    pub road_band_hz: [f64; 2],
}

impl Default for Vibration {
    fn default() -> Self {
        Self {
            engine_hz: 0.0,
            engine_accel_mps2: 0.0,
            engine_rate_radps: 0.0,
            road_accel_per_mps: 0.0,
            road_rate_per_mps: 0.0,
            road_band_hz: DEFAULT_ROAD_BAND_HZ,
        }
    }
}

/// The IMU's sampling and turn-on errors (none by default).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuEffects {
    /// Sample-interval jitter as fractions of the nominal period, `[lo, hi]` with lo ≤ 0 ≤ hi:
    /// each interval is `period·(1 + u)`, `u` in `[lo, hi]` with mean 0, so the mean rate is the
    /// nominal one. The samples are taken at the jittered times (a host polling the IMU), and
    /// their stamps say so. `[−0.2, 0.1]` at 100 Hz gives intervals of 8 to 11 ms.
    pub interval_jitter: [f64; 2],
    /// Turn-on gyro bias per channel: magnitude uniform in `[lo, hi]`, random sign, rad/s;
    /// constant through the run, on top of the configured drift.
    pub gyro_turn_on_bias_radps: [f64; 2],
    /// Turn-on accelerometer bias per channel, magnitude range, m/s².
    pub accel_turn_on_bias_mps2: [f64; 2],
    /// Turn-on gyro scale-factor error per channel, magnitude range, relative.
    pub gyro_scale_error: [f64; 2],
    /// Turn-on accelerometer scale-factor error per channel, magnitude range, relative.
    pub accel_scale_error: [f64; 2],
}

/// The GNSS receiver's error profile and outputs; `None` keeps the receiver's default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssProfile {
    /// σ of the white position noise, horizontal (per axis) and vertical, m.
    pub white_sigma_m: Option<[f64; 2]>,
    /// σ of the first-order Gauss–Markov position error, horizontal and vertical, m.
    pub correlated_sigma_m: Option<[f64; 2]>,
    /// Correlation time of the Gauss–Markov error (both), s.
    pub correlation_time_s: Option<f64>,
    /// Random multipath jumps per hour of sky (a Poisson process; 0 for none), on top of the
    /// scenario's own `[[multipath]]` events.
    pub multipath_per_hour: f64,
    /// Size of a random jump, m: uniform in this range, in a random horizontal direction.
    pub multipath_offset_m: [f64; 2],
    /// Length of a random jump, s: uniform in this range.
    pub multipath_duration_s: [f64; 2],
    /// Whether the receiver reports a velocity (false: position only, as the 7-column
    /// KF-GINS files and a GGA-only receiver).
    pub velocity: bool,
}

impl Default for GnssProfile {
    fn default() -> Self {
        Self {
            white_sigma_m: None,
            correlated_sigma_m: None,
            correlation_time_s: None,
            multipath_per_hour: 0.0,
            multipath_offset_m: [10.0, 50.0],
            multipath_duration_s: [2.0, 10.0],
            velocity: true,
        }
    }
}

impl GnssProfile {
    /// White errors only: `horizontal_m` per horizontal axis, `vertical_m` down.
    pub fn white(horizontal_m: f64, vertical_m: f64) -> Self {
        Self {
            white_sigma_m: Some([horizontal_m, vertical_m]),
            correlated_sigma_m: Some([0.0, 0.0]),
            ..Self::default()
        }
    }

    /// Mostly correlated errors: a Gauss–Markov process of `horizontal_m`, `vertical_m` and
    /// `tau_s`, with a tenth of it as white noise.
    pub fn correlated(horizontal_m: f64, vertical_m: f64, tau_s: f64) -> Self {
        Self {
            white_sigma_m: Some([0.1 * horizontal_m, 0.1 * vertical_m]),
            correlated_sigma_m: Some([horizontal_m, vertical_m]),
            correlation_time_s: Some(tau_s),
            ..Self::default()
        }
    }

    /// The receiver's parameters with this profile's errors.
    pub fn apply(&self, params: &mut GnssParams) {
        if let Some([h, v]) = self.white_sigma_m {
            params.horizontal_white_sigma_m = h;
            params.vertical_white_sigma_m = v;
        }
        if let Some([h, v]) = self.correlated_sigma_m {
            params.horizontal_gm_sigma_m = h;
            params.vertical_gm_sigma_m = v;
        }
        if let Some(tau) = self.correlation_time_s {
            params.horizontal_gm_tau_s = tau;
            params.vertical_gm_tau_s = tau;
        }
        if !self.velocity {
            params.sentences.rmc = false;
            params.sentences.vtg = false;
        }
    }

    /// The random multipath jumps of a run of `duration_s` with `seed`, in time order.
    pub fn random_multipath(&self, seed: u64, duration_s: f64) -> Vec<MultipathEvent> {
        let mut events = Vec::new();
        if self.multipath_per_hour <= 0.0 || !duration_s.is_finite() {
            return events;
        }
        let mut rng = component_rng(seed, MULTIPATH_COMPONENT, 0);
        let mean_gap_s = 3600.0 / self.multipath_per_hour;
        let uniform = |rng: &mut rand_chacha::ChaCha8Rng, [lo, hi]: [f64; 2]| {
            lo + (hi - lo) * rng.random::<f64>()
        };
        let mut t_s = 0.0;
        loop {
            // Exponential gaps: a Poisson process.
            t_s += -mean_gap_s * (1.0 - rng.random::<f64>()).ln();
            if t_s >= duration_s || events.len() >= crate::scenario::MAX_WINDOWS {
                return events;
            }
            let size_m = uniform(&mut rng, self.multipath_offset_m);
            let direction = TAU * rng.random::<f64>();
            let duration = uniform(&mut rng, self.multipath_duration_s);
            events.push(MultipathEvent {
                window: TimeWindow {
                    start_s: t_s,
                    duration_s: duration.max(crate::scenario::MIN_SEGMENT_S),
                },
                offset_ned_m: [
                    size_m * direction.cos(),
                    size_m * direction.sin(),
                    -0.5 * size_m,
                ],
            });
            t_s += duration;
        }
    }
}

/// One sinusoid of the vibration: `x(t) = A(t)·sin(ω t + φ)` on one axis.
#[derive(Debug, Clone, Copy)]
struct Component {
    /// 0..3: translation along vehicle x, y, z; 3..6: rotation about them.
    axis: usize,
    omega_radps: f64,
    phase_rad: f64,
    /// Peak of the second derivative (translation, m/s²) or the first (rotation, rad/s) at
    /// rest, and its growth per m/s of speed.
    peak: f64,
    peak_per_mps: f64,
}

/// The vibration of one run, its frequencies and phases drawn from the seed.
#[derive(Debug, Clone, Default)]
pub struct VibrationModel {
    components: Vec<Component>,
}

/// The mount's vibration at one instant, vehicle frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VibrationState {
    /// Displacement of the IMU, m, and its first and second derivatives.
    pub displacement_m: [f64; 3],
    /// Rate of the displacement, m/s.
    pub velocity_mps: [f64; 3],
    /// Second derivative of the displacement, m/s².
    pub accel_mps2: [f64; 3],
    /// Small rotation angles of the mount (ZYX Euler: roll, pitch, yaw), rad.
    pub angle_rad: [f64; 3],
    /// Their rates, rad/s.
    pub angle_rate_radps: [f64; 3],
}

impl VibrationModel {
    /// The vibration of `v` for a run with `seed`.
    pub fn new(v: &Vibration, seed: u64) -> Self {
        let mut rng = component_rng(seed, VIBRATION_COMPONENT, 0);
        let mut components = Vec::new();
        let axis_weight = |axis: usize| if axis % 3 == 2 || axis >= 3 { 1.0 } else { 0.5 };
        if v.engine_hz > 0.0 {
            let f = v.engine_hz * (0.9 + 0.2 * rng.random::<f64>());
            for axis in 0..6 {
                let peak = if axis < 3 {
                    v.engine_accel_mps2
                } else {
                    v.engine_rate_radps
                };
                for (harmonic, share) in [(1.0, 0.7), (2.0, 0.3)] {
                    components.push(Component {
                        axis,
                        omega_radps: TAU * f * harmonic,
                        phase_rad: TAU * rng.random::<f64>(),
                        peak: peak * share * axis_weight(axis),
                        peak_per_mps: 0.0,
                    });
                }
            }
        }
        let [lo, hi] = v.road_band_hz;
        if (v.road_accel_per_mps > 0.0 || v.road_rate_per_mps > 0.0) && hi > 0.0 {
            for axis in 0..6 {
                let per_mps = if axis < 3 {
                    v.road_accel_per_mps
                } else {
                    v.road_rate_per_mps
                };
                for _ in 0..4 {
                    let f = lo + (hi - lo) * rng.random::<f64>();
                    components.push(Component {
                        axis,
                        omega_radps: TAU * f.max(0.1),
                        phase_rad: TAU * rng.random::<f64>(),
                        peak: 0.0,
                        peak_per_mps: 0.25 * per_mps * axis_weight(axis),
                    });
                }
            }
        }
        Self { components }
    }

    /// Whether there is any vibration.
    pub fn is_still(&self) -> bool {
        self.components.is_empty()
    }

    /// The vibration at `t_s` for a speed `speed_mps` changing at `accel_mps2` and `jerk_mps3`
    /// (the road's amplitude follows the speed, so its derivatives enter the motion's).
    pub fn at(&self, t_s: f64, speed_mps: f64, accel_mps2: f64, jerk_mps3: f64) -> VibrationState {
        let mut out = VibrationState::default();
        for c in &self.components {
            let w = c.omega_radps;
            let (s, co) = (w * t_s + c.phase_rad).sin_cos();
            let peak = c.peak + c.peak_per_mps * speed_mps;
            let peak_rate = c.peak_per_mps * accel_mps2;
            let peak_accel = c.peak_per_mps * jerk_mps3;
            if c.axis < 3 {
                // x = A sin θ with A = −peak/ω², so that ẍ ≈ peak·sin θ; exactly
                // ẋ = Ȧ sin θ + Aω cos θ, ẍ = Ä sin θ + 2Ȧω cos θ − Aω² sin θ.
                let a = -peak / (w * w);
                let a_dot = -peak_rate / (w * w);
                let a_ddot = -peak_accel / (w * w);
                out.displacement_m[c.axis] += a * s;
                out.velocity_mps[c.axis] += a_dot * s + a * w * co;
                out.accel_mps2[c.axis] += a_ddot * s + 2.0 * a_dot * w * co - a * w * w * s;
            } else {
                // α = A sin θ with A = peak/ω, so that α̇ ≈ peak·cos θ.
                let a = peak / w;
                let a_dot = peak_rate / w;
                out.angle_rad[c.axis - 3] += a * s;
                out.angle_rate_radps[c.axis - 3] += a_dot * s + a * w * co;
            }
        }
        out
    }
}

/// The true times of an IMU's samples: regular, or with jittering intervals
/// ([`ImuEffects::interval_jitter`]).
#[derive(Debug, Clone)]
pub struct SampleClock {
    period_s: f64,
    jitter: [f64; 2],
    rng: rand_chacha::ChaCha8Rng,
    k: u64,
    /// Sum of the jitter so far, s.
    offset_s: f64,
}

impl SampleClock {
    /// Samples every `period_s` with `jitter` (fractions of the period), drawn from `seed`.
    pub fn new(period_s: f64, jitter: [f64; 2], seed: u64) -> Self {
        Self {
            period_s,
            jitter,
            rng: component_rng(seed, JITTER_COMPONENT, 0),
            k: 0,
            offset_s: 0.0,
        }
    }

    /// The next sample's true time, s (0 first).
    pub fn next_time_s(&mut self) -> f64 {
        let [lo, hi] = self.jitter;
        if self.k > 0 && hi > lo {
            // Uniform on [lo, 0] with probability hi/(hi − lo), else on [0, hi]: mean zero.
            let u: f64 = self.rng.random();
            let v: f64 = self.rng.random();
            let jitter = if u < hi / (hi - lo) { lo * v } else { hi * v };
            self.offset_s += jitter * self.period_s;
        }
        let t = self.k as f64 * self.period_s + self.offset_s;
        self.k += 1;
        t
    }
}

// ---------------------------------------------------------------------------------------------
// The scenario file's sections, in the file's units (degrees, mg, percent).

/// `[vehicle]` of a scenario file.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileVehicle {
    roll_deg_per_mps2: f64,
    sideslip_deg_per_mps2: f64,
    imu_lever_arm_m: [f64; 3],
}

/// `[vibration]` of a scenario file.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileVibration {
    engine_hz: f64,
    engine_accel_mps2: f64,
    engine_rate_dps: f64,
    road_accel_mps2_per_mps: f64,
    road_rate_dps_per_mps: f64,
    road_band_hz: Option<[f64; 2]>,
}

/// `[imu]` of a scenario file.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileImu {
    interval_jitter: [f64; 2],
    gyro_turn_on_bias_dps: [f64; 2],
    accel_turn_on_bias_mg: [f64; 2],
    gyro_scale_error_pct: [f64; 2],
    accel_scale_error_pct: [f64; 2],
}

/// `[gnss]` of a scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileGnss {
    white_sigma_m: Option<[f64; 2]>,
    correlated_sigma_m: Option<[f64; 2]>,
    correlation_time_s: Option<f64>,
    multipath_per_hour: f64,
    multipath_offset_m: [f64; 2],
    multipath_duration_s: [f64; 2],
    velocity: bool,
}

impl Default for FileGnss {
    fn default() -> Self {
        let p = GnssProfile::default();
        Self {
            white_sigma_m: p.white_sigma_m,
            correlated_sigma_m: p.correlated_sigma_m,
            correlation_time_s: p.correlation_time_s,
            multipath_per_hour: p.multipath_per_hour,
            multipath_offset_m: p.multipath_offset_m,
            multipath_duration_s: p.multipath_duration_s,
            velocity: p.velocity,
        }
    }
}

/// 1 mg in m/s².
const MG_MPS2: f64 = 9.806_65e-3;

pub(crate) fn from_file(
    vehicle: FileVehicle,
    vibration: FileVibration,
    imu: FileImu,
    gnss: FileGnss,
) -> Realism {
    let rad = |v: [f64; 2]| v.map(f64::to_radians);
    Realism {
        vehicle: VehicleEffects {
            roll_per_lateral_accel_rad: vehicle.roll_deg_per_mps2.to_radians(),
            sideslip_per_lateral_accel_rad: vehicle.sideslip_deg_per_mps2.to_radians(),
            imu_lever_arm_vehicle_m: vehicle.imu_lever_arm_m,
        },
        vibration: Vibration {
            engine_hz: vibration.engine_hz,
            engine_accel_mps2: vibration.engine_accel_mps2,
            engine_rate_radps: vibration.engine_rate_dps.to_radians(),
            road_accel_per_mps: vibration.road_accel_mps2_per_mps,
            road_rate_per_mps: vibration.road_rate_dps_per_mps.to_radians(),
            road_band_hz: vibration.road_band_hz.unwrap_or(DEFAULT_ROAD_BAND_HZ),
        },
        imu: ImuEffects {
            interval_jitter: imu.interval_jitter,
            gyro_turn_on_bias_radps: rad(imu.gyro_turn_on_bias_dps),
            accel_turn_on_bias_mps2: imu.accel_turn_on_bias_mg.map(|x| x * MG_MPS2),
            gyro_scale_error: imu.gyro_scale_error_pct.map(|x| x * 0.01),
            accel_scale_error: imu.accel_scale_error_pct.map(|x| x * 0.01),
        },
        gnss: GnssProfile {
            white_sigma_m: gnss.white_sigma_m,
            correlated_sigma_m: gnss.correlated_sigma_m,
            correlation_time_s: gnss.correlation_time_s,
            multipath_per_hour: gnss.multipath_per_hour,
            multipath_offset_m: gnss.multipath_offset_m,
            multipath_duration_s: gnss.multipath_duration_s,
            velocity: gnss.velocity,
        },
    }
}

/// Band of the road's vibration when a file gives none, Hz (body and suspension modes).
pub const DEFAULT_ROAD_BAND_HZ: [f64; 2] = [8.0, 20.0];

impl Realism {
    /// Whether any kinematic effect (roll, sideslip, lever arm, vibration) is on.
    pub fn moves_the_truth(&self) -> bool {
        let v = &self.vehicle;
        let b = &self.vibration;
        v.roll_per_lateral_accel_rad != 0.0
            || v.sideslip_per_lateral_accel_rad != 0.0
            || v.imu_lever_arm_vehicle_m != [0.0; 3]
            || (b.engine_hz > 0.0 && (b.engine_accel_mps2 > 0.0 || b.engine_rate_radps > 0.0))
            || b.road_accel_per_mps > 0.0
            || b.road_rate_per_mps > 0.0
    }

    /// Checks every value against its range; errors use the scenario file's keys and units.
    pub fn validate(&self, vehicle_platform: bool) -> Result<(), ScenarioError> {
        let v = &self.vehicle;
        if !vehicle_platform && self.moves_the_truth() {
            return Err(ScenarioError::invalid(
                "vehicle",
                "roll, sideslip, lever arm and vibration apply to a vehicle, not a [turntable]",
            ));
        }
        check_deg(
            "vehicle.roll_deg_per_mps2",
            v.roll_per_lateral_accel_rad,
            5.0,
        )?;
        check_deg(
            "vehicle.sideslip_deg_per_mps2",
            v.sideslip_per_lateral_accel_rad,
            5.0,
        )?;
        for x in v.imu_lever_arm_vehicle_m {
            within("vehicle.imu_lever_arm_m", x, -10.0, 10.0)?;
        }
        let b = &self.vibration;
        within("vibration.engine_hz", b.engine_hz, 0.0, 500.0)?;
        within(
            "vibration.engine_accel_mps2",
            b.engine_accel_mps2,
            0.0,
            50.0,
        )?;
        within(
            "vibration.engine_rate_dps",
            b.engine_rate_radps.to_degrees(),
            0.0,
            100.0,
        )?;
        within(
            "vibration.road_accel_mps2_per_mps",
            b.road_accel_per_mps,
            0.0,
            1.0,
        )?;
        within(
            "vibration.road_rate_dps_per_mps",
            b.road_rate_per_mps.to_degrees(),
            0.0,
            5.0,
        )?;
        range("vibration.road_band_hz", b.road_band_hz, 0.1, 500.0)?;
        let i = &self.imu;
        let [lo, hi] = i.interval_jitter;
        within("imu.interval_jitter", lo, -0.5, 0.0)?;
        within("imu.interval_jitter", hi, 0.0, 0.5)?;
        range(
            "imu.gyro_turn_on_bias_dps",
            i.gyro_turn_on_bias_radps.map(f64::to_degrees),
            0.0,
            100.0,
        )?;
        range(
            "imu.accel_turn_on_bias_mg",
            i.accel_turn_on_bias_mps2.map(|x| x / MG_MPS2),
            0.0,
            1000.0,
        )?;
        range(
            "imu.gyro_scale_error_pct",
            i.gyro_scale_error.map(|x| x * 100.0),
            0.0,
            50.0,
        )?;
        range(
            "imu.accel_scale_error_pct",
            i.accel_scale_error.map(|x| x * 100.0),
            0.0,
            50.0,
        )?;
        let g = &self.gnss;
        if let Some(s) = g.white_sigma_m {
            for x in s {
                within("gnss.white_sigma_m", x, 0.0, 100.0)?;
            }
        }
        if let Some(s) = g.correlated_sigma_m {
            for x in s {
                within("gnss.correlated_sigma_m", x, 0.0, 100.0)?;
            }
        }
        if let Some(tau) = g.correlation_time_s {
            within("gnss.correlation_time_s", tau, 0.001, 1e6)?;
        }
        within("gnss.multipath_per_hour", g.multipath_per_hour, 0.0, 3600.0)?;
        range("gnss.multipath_offset_m", g.multipath_offset_m, 0.0, 1000.0)?;
        range(
            "gnss.multipath_duration_s",
            g.multipath_duration_s,
            0.001,
            3600.0,
        )
    }
}

fn within(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be between {lo} and {hi}, got {value}"),
        ))
    }
}

fn check_deg(key: &str, value_rad: f64, limit_deg: f64) -> Result<(), ScenarioError> {
    within(key, value_rad.to_degrees(), -limit_deg, limit_deg)
}

/// `[lo, hi]` within `min..=max` and in order.
fn range(key: &str, [lo, hi]: [f64; 2], min: f64, max: f64) -> Result<(), ScenarioError> {
    within(key, lo, min, max)?;
    within(key, hi, min, max)?;
    if lo > hi {
        return Err(ScenarioError::invalid(
            key,
            format!("must be [low, high] with low ≤ high, got [{lo}, {hi}]"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jittered_intervals_stay_in_their_band_and_keep_the_rate() {
        let mut clock = SampleClock::new(0.01, [-0.2, 0.1], 3);
        let mut last = clock.next_time_s();
        assert_eq!(last, 0.0);
        let (mut lo, mut hi) = (f64::MAX, 0.0_f64);
        for _ in 0..100_000 {
            let t = clock.next_time_s();
            lo = lo.min(t - last);
            hi = hi.max(t - last);
            last = t;
        }
        assert!((0.008 - 1e-12..0.0081).contains(&lo), "{lo}");
        assert!((0.0109..=0.011 + 1e-12).contains(&hi), "{hi}");
        // Mean interval 10 ms: the clock wanders like a random walk, √N·σ ≈ 0.3 s here.
        assert!((last - 1000.0).abs() < 2.0, "{last}");
        let mut regular = SampleClock::new(0.005, [0.0, 0.0], 3);
        for k in 0..10 {
            assert_eq!(regular.next_time_s(), f64::from(k) * 0.005);
        }
    }

    #[test]
    fn vibration_is_a_zero_mean_oscillation() {
        let v = Vibration {
            engine_hz: 28.0,
            engine_accel_mps2: 0.6,
            engine_rate_radps: 1.3_f64.to_radians(),
            road_accel_per_mps: 0.02,
            road_rate_per_mps: 0.03_f64.to_radians(),
            road_band_hz: DEFAULT_ROAD_BAND_HZ,
        };
        let model = VibrationModel::new(&v, 5);
        let n = 100_000;
        let mut sum = [0.0; 6];
        let mut peak = [0.0_f64; 6];
        for i in 0..n {
            let s = model.at(f64::from(i) * 1e-4, 0.0, 0.0, 0.0);
            for k in 0..3 {
                sum[k] += s.accel_mps2[k];
                sum[k + 3] += s.angle_rate_radps[k];
                peak[k] = peak[k].max(s.accel_mps2[k].abs());
                peak[k + 3] = peak[k + 3].max(s.angle_rate_radps[k].abs());
            }
        }
        // Over 10 s the mean is tiny against the peak: an oscillation, not a bias.
        for k in 0..6 {
            assert!((sum[k] / f64::from(n)).abs() < 0.01 * peak[k], "axis {k}");
        }
        assert!(peak[2] <= 0.6 + 1e-9 && peak[2] > 0.4, "{}", peak[2]);
        assert!(peak[5] <= 1.3_f64.to_radians() + 1e-9);
        // The derivatives are those of the displacement (central differences).
        // The derivatives are those of the displacement and angles (central differences),
        // with the speed 12 m/s at t = 1 s growing at 1 m/s².
        let h = 1e-5;
        let at = |t: f64| model.at(t, 12.0 + (t - 1.0), 1.0, 0.0);
        let (before, now, after) = (at(1.0 - h), at(1.0), at(1.0 + h));
        for k in 0..3 {
            let d = |f: fn(&VibrationState) -> [f64; 3]| (f(&after)[k] - f(&before)[k]) / (2.0 * h);
            let close = |a: f64, b: f64| (a - b).abs() < 1e-6 * (1.0 + b.abs());
            assert!(close(d(|s| s.displacement_m), now.velocity_mps[k]), "{k}");
            assert!(close(d(|s| s.velocity_mps), now.accel_mps2[k]), "{k}");
            assert!(close(d(|s| s.angle_rad), now.angle_rate_radps[k]), "{k}");
        }
    }

    #[test]
    fn profiles_set_the_receiver() {
        let mut p = GnssParams::default();
        GnssProfile {
            velocity: false,
            ..GnssProfile::white(2.0, 4.0)
        }
        .apply(&mut p);
        assert_eq!(p.horizontal_white_sigma_m, 2.0);
        assert_eq!(p.vertical_white_sigma_m, 4.0);
        assert_eq!(p.horizontal_gm_sigma_m, 0.0);
        assert!(!p.sentences.rmc && !p.sentences.vtg && p.sentences.gga);
        let jumps = GnssProfile {
            multipath_per_hour: 60.0,
            ..GnssProfile::default()
        }
        .random_multipath(1, 3600.0);
        assert!(jumps.len() > 30 && jumps.len() < 100, "{}", jumps.len());
        for j in &jumps {
            let h = j.offset_ned_m[0].hypot(j.offset_ned_m[1]);
            assert!((10.0..=50.0).contains(&h));
        }
    }
}

#[cfg(test)]
mod file_tests {
    use crate::scenario::Scenario;

    #[test]
    fn file_sections_parse_and_errors_name_their_key() {
        let text = "name = \"x\"\nduration_s = 10\n[vehicle]\nroll_deg_per_mps2 = 0.4\n\
                    imu_lever_arm_m = [1.2, 0.0, -1.3]\n[vibration]\nengine_hz = 28\n\
                    engine_accel_mps2 = 0.6\n[imu]\ninterval_jitter = [-0.2, 0.1]\n\
                    gyro_turn_on_bias_dps = [0.25, 0.75]\naccel_turn_on_bias_mg = [10, 30]\n\
                    [gnss]\nwhite_sigma_m = [2, 4]\nvelocity = false\n";
        let s = Scenario::from_toml_str(text).unwrap();
        let r = s.realism;
        assert!((r.vehicle.roll_per_lateral_accel_rad - 0.4_f64.to_radians()).abs() < 1e-15);
        assert_eq!(r.vehicle.imu_lever_arm_vehicle_m, [1.2, 0.0, -1.3]);
        assert_eq!(r.vibration.road_band_hz, super::DEFAULT_ROAD_BAND_HZ);
        assert!((r.imu.accel_turn_on_bias_mps2[1] - 30.0 * super::MG_MPS2).abs() < 1e-12);
        assert_eq!(r.gnss.white_sigma_m, Some([2.0, 4.0]));
        assert!(!r.gnss.velocity && r.moves_the_truth());
        for (bad, key) in [
            (
                "[imu]\ninterval_jitter = [0.1, 0.2]\n",
                "imu.interval_jitter",
            ),
            (
                "[vehicle]\nroll_deg_per_mps2 = 90\n",
                "vehicle.roll_deg_per_mps2",
            ),
            (
                "[imu]\ngyro_turn_on_bias_dps = [2, 1]\n",
                "imu.gyro_turn_on_bias_dps",
            ),
            (
                "[gnss]\nmultipath_per_hour = -1\n",
                "gnss.multipath_per_hour",
            ),
            ("[vibration]\nbogus = 1\n", "vibration.bogus"),
        ] {
            let e = Scenario::from_toml_str(&format!("name = \"x\"\nduration_s = 10\n{bad}"))
                .unwrap_err();
            assert_eq!(e.key(), key, "{bad}: {e}");
        }
        let turntable = "name = \"t\"\nduration_s = 10\n[turntable]\nradius_m = 0.2\n\
                         [vehicle]\nroll_deg_per_mps2 = 0.4\n";
        assert_eq!(
            Scenario::from_toml_str(turntable).unwrap_err().key(),
            "vehicle"
        );
    }
}
