//! The estimator as one library object: the primary filters ([`crate::cascade`]) in front of
//! the secondary filter ([`crate::navigator`]), in one of the four modes of `filter.mode`.
//!
//! - `fixed`, `offset`, `offset+sensitivity`: the cascade corrects every sample; the
//!   secondary filter estimates position, velocity and attitude, with a six-axis set also
//!   what the primary filters still miss of the gyros (see [`secondary_config`]), and takes
//!   what the primary filters do not know as extra noise.
//! - `joint`: no primary filter (nominal calibration); the secondary filter estimates each
//!   axis's bias and scale factor among its own states.

use ins_config::FilterMode;
use nalgebra::Vector3;

use crate::cascade::{
    Cascade, CascadeChannel, CascadeCounters, CascadeMode, ChannelEstimate, Quantity,
};
use crate::eskf::ErrorDrift;
use crate::navigator::{GnssSample, ImuData, ImuSample, Navigator, NavigatorConfig, Solution};
use crate::odometer::{Odometer, OdometerCounters};

/// The primary and secondary filters together. See the module documentation.
#[derive(Debug, Clone)]
pub struct Estimator {
    mode: FilterMode,
    cascade: Cascade,
    navigator: Navigator,
    /// Wheel pulses to speeds, with an odometer in the configuration.
    odometer: Option<Odometer>,
}

/// The cascade's mode for a filter mode.
fn cascade_mode(mode: FilterMode) -> CascadeMode {
    match mode {
        FilterMode::Fixed => CascadeMode::Fixed,
        FilterMode::Offset => CascadeMode::Offset,
        FilterMode::OffsetAndSensitivity => CascadeMode::OffsetAndSensitivity,
        FilterMode::Joint => CascadeMode::Nominal,
    }
}

/// The secondary filter's configuration for `mode`. With the cascade:
/// - the accelerometers' error states are held (the primary filters own them; released too,
///   the secondary filter became consistent but a multipath jump once took a 45 s outage of
///   the hard drive from 148 to 468 m, docs/decisions.md);
/// - with a six-axis set the gyros' are estimated, as what the primary filters still miss: a
///   prior of their in-run drift's steady sigma (none for a random walk), the drift models as
///   configured. On the hard drive's grid it shortened the 45 s outages on every six-axis
///   profile but two (worst 243 -> 224 m) and lets the zero-rate update at rest run;
/// - with the paper's reduced set all are held (released, its outages grew, 1427 -> 1619 m);
/// - the mounting is held.
pub fn secondary_config(mut config: NavigatorConfig, mode: FilterMode) -> NavigatorConfig {
    if mode != FilterMode::Joint {
        let residual_gyros = !config.reduced_set;
        if residual_gyros {
            let steady = |drift: ErrorDrift| drift.steady_sigma().unwrap_or(0.0);
            config.initial_sensor_sigma = [
                steady(config.noise.gyro_bias),
                0.0,
                steady(config.noise.gyro_scale),
                0.0,
            ];
        } else {
            config.noise.gyro_bias = ErrorDrift::Fixed;
            config.noise.gyro_scale = ErrorDrift::Fixed;
            config.initial_sensor_sigma = [0.0; 4];
        }
        config.noise.accel_bias = ErrorDrift::Fixed;
        config.noise.accel_scale = ErrorDrift::Fixed;
        // The primary filters take their references in the installation's vehicle frame: a
        // mounting the secondary filter alone corrected would make the two disagree (measured
        // with it estimated here too: the worst 45 s outage of `ins-eval suite`'s hard-rest
        // drive 192 -> 358 m, the consumer IMU's heading error 4 -> 18 degrees).
        config.mounting_sigma_rad = 0.0;
    }
    config
}

impl Estimator {
    /// An estimator over `channels` in `mode`. `config` is the secondary filter's
    /// configuration as for the joint mode ([`secondary_config`] is applied here). `None` if
    /// the navigator refuses the configuration.
    pub fn new(
        config: NavigatorConfig,
        channels: &[CascadeChannel],
        mode: FilterMode,
    ) -> Option<Self> {
        let config = secondary_config(config, mode);
        let cascade = Cascade::new(
            channels,
            cascade_mode(mode),
            config.vehicle_from_body,
            config.gnss_velocity_sigma_mps,
        );
        Some(Self {
            mode,
            cascade,
            odometer: config.odometer.map(Odometer::new),
            navigator: Navigator::new(config)?,
        })
    }

    /// The mode.
    pub fn mode(&self) -> FilterMode {
        self.mode
    }

    /// One sample: `values[i]` is channel `i`'s output (V, or physical units), at `time_s`;
    /// with `increment_s` the values are means over the interval of that length ending at
    /// `time_s` (data given as increments). `saturated_mask` as in [`ImuSample`]. `false` if
    /// the sample was refused (a channel missing or not finite, or by the navigator).
    pub fn push_sample(
        &mut self,
        time_s: f64,
        values: &[f64],
        increment_s: Option<f64>,
        saturated_mask: u8,
    ) -> bool {
        let Some(data) = self.cascade.correct(time_s, values, increment_s) else {
            return false;
        };
        let accepted = self.navigator.push_imu(&ImuSample {
            time_s,
            data,
            saturated_mask,
        });
        let filter_time_s = self.navigator.filter_time_s().unwrap_or(f64::NEG_INFINITY);
        if self.cascade.due(filter_time_s) {
            if let Some(solution) = self.navigator.delayed_solution() {
                self.cascade.fuse_due(&solution);
                if self.mode != FilterMode::Joint {
                    let (attitude, velocity) = self.cascade.residual_noise(
                        &solution.rate_body_radps,
                        &solution.specific_force_body_mps2,
                    );
                    self.navigator.set_residual_noise(attitude, velocity);
                }
            }
        }
        accepted
    }

    /// The board channel whose code counts wheel pulses, with an odometer configured.
    pub fn odometer_channel(&self) -> Option<usize> {
        self.odometer.as_ref().map(|o| o.config().channel_index)
    }

    /// The wheel-pulse count of the sample at `time_s` from its channel codes: the odometer
    /// channel's code, unless it is missing, negative or flagged in `invalid_code_mask` (bit
    /// i: channel i; the odometer restarts after such a gap). Give it before the sample.
    /// Ignored without an odometer.
    pub fn push_wheel_codes(&mut self, time_s: f64, codes: &[i32], invalid_code_mask: u16) {
        let Some(odometer) = self.odometer.as_mut() else {
            return;
        };
        let index = odometer.config().channel_index;
        let valid = u32::try_from(index)
            .ok()
            .and_then(|i| 1_u16.checked_shl(i))
            .is_some_and(|bit| invalid_code_mask & bit == 0);
        let count = codes.get(index).and_then(|&c| u64::try_from(c).ok());
        if let Some(count) = count.filter(|_| valid) {
            if let Some(sample) = odometer.push(time_s, count) {
                self.navigator.push_odometer(sample);
            }
        }
    }

    /// The odometer's counters (pulses to speeds), with one configured.
    pub fn odometer_counters(&self) -> Option<OdometerCounters> {
        self.odometer.as_ref().map(Odometer::counters)
    }

    /// A GNSS fix, to the secondary filter and to the primary filters' references.
    pub fn push_gnss(&mut self, fix: GnssSample) {
        self.cascade.push_gnss(&fix);
        self.navigator.push_gnss(fix);
    }

    /// The secondary filter.
    pub fn navigator(&self) -> &Navigator {
        &self.navigator
    }

    /// The secondary filter, to change.
    pub fn navigator_mut(&mut self) -> &mut Navigator {
        &mut self.navigator
    }

    /// The primary filters.
    pub fn cascade(&self) -> &Cascade {
        &self.cascade
    }

    /// The primary filters' counters.
    pub fn cascade_counters(&self) -> CascadeCounters {
        self.cascade.counters()
    }

    /// The current solution (output predictor), see [`Navigator::current_solution`].
    pub fn current_solution(&mut self) -> Option<Solution> {
        self.navigator.current_solution()
    }

    /// Each channel's estimates, in its units: the primary filters', or in the joint mode
    /// the secondary filter's bias and scale factor (in `solution`) along the channel's axis,
    /// `b = b_nom + k_nom·(a·bias)`, `dk = k_nom·(|a|·scale)`, observable once its sigma is
    /// half the initial one.
    pub fn channel_estimates<'a>(
        &'a self,
        solution: &'a Solution,
    ) -> impl Iterator<Item = ChannelEstimate> + 'a {
        let joint = self.mode == FilterMode::Joint;
        self.cascade
            .channels()
            .zip(self.cascade.estimates())
            .map(move |(c, primary)| {
                if !joint {
                    return primary;
                }
                let s = &solution.sensor;
                let [sbg, sba, ssg, ssa] = solution.sensor_sigma;
                let (bias, bias_sigma, scale, scale_sigma) = match c.quantity {
                    Quantity::Rate => (s.gyro_bias_radps, sbg, s.gyro_scale, ssg),
                    Quantity::Force => (s.accel_bias_mps2, sba, s.accel_scale, ssa),
                };
                let a = c.axis_body;
                let k = c.params.k_nom;
                let b_sigma = k * a.abs().dot(&bias_sigma);
                let dk_sigma = k * a.abs().dot(&scale_sigma);
                ChannelEstimate {
                    index: c.index,
                    offset: (c.params.offset0 + k * a.dot(&bias), b_sigma),
                    sensitivity_drift: (k * a.abs().dot(&scale), dk_sigma),
                    offset_observable: b_sigma <= 0.5 * c.params.offset_sigma0,
                    sensitivity_observable: dk_sigma <= 0.5 * c.params.dk_sigma0,
                }
            })
    }

    /// A new timeline (board reset): the primary filters keep their estimates.
    pub fn restart_timeline(&mut self, navigator: Navigator) {
        self.navigator = navigator;
        self.cascade.restart_timeline();
        if let Some(odometer) = self.odometer.as_mut() {
            odometer.restart();
        }
    }
}

/// Channel values from a sample in physical units (KF-GINS increments or rates): the six
/// values gyro x, y, z (rad/s) and accelerometer x, y, z (m/s²), for the six channels of
/// [`crate::setup::physical_channels`].
pub fn physical_values(data: &ImuData, dt_s: f64) -> [f64; 6] {
    let (rate, force): (Vector3<f64>, Vector3<f64>) = match *data {
        ImuData::Rates {
            rate_body_radps,
            specific_force_body_mps2,
        } => (rate_body_radps, specific_force_body_mps2),
        ImuData::Increments {
            dtheta_body_rad,
            dvel_body_mps,
        } => (dtheta_body_rad / dt_s, dvel_body_mps / dt_s),
    };
    [rate.x, rate.y, rate.z, force.x, force.y, force.z]
}
