//! What makes a simulated drive as unkind as a real one: the car's roll in turns and its
//! sideslip, the IMU away from the vehicle's reference point, engine and road vibration,
//! jittering sample times, turn-on sensor errors and the receiver's error profile.
//!
//! Every effect is off by default ([`Realism::default`]): a scenario without them moves and
//! measures exactly as before. The kinematic effects (roll, sideslip, lever arm, vibration) are
//! part of the truth, so the truth's rates and specific forces stay the exact derivatives of
//! its motion ([`crate::trajectory`]); the others act on the measurements (sample times,
//! sensor errors, GNSS errors). `docs/simulator.md` lists every key with its unit and default.

mod file;
mod gnss_profile;
mod sample_clock;
mod validate;
mod vibration;

pub(crate) use file::{FileGnss, FileImu, FileVehicle, FileVibration, from_file};
pub use gnss_profile::GnssProfile;
pub use sample_clock::SampleClock;
pub use vibration::{DEFAULT_ROAD_BAND_HZ, Vibration, VibrationModel, VibrationState};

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
    /// Scale-factor error of a wheel-pulse channel, magnitude range, relative: the wheel's
    /// true distance per pulse is the configured one divided by `1 + k` (tyre wear and
    /// pressure), so its speed reads `1 + k` times the true one.
    pub odometer_scale_error: [f64; 2],
}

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
}
