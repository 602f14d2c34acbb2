//! The navigator's configuration from an installation's (`ins_config::Config`), and
//! [`nominal_rates`], a raw sample's voltages in physical units with the nominal calibration.
//! The process does not use the latter: there the volts go to the primary filters
//! ([`crate::cascade`]), which convert them with what they estimate; the tools use it to turn a
//! drive's volts into physical samples.

use ins_config::{Channel, ChannelRole, Config, DriftModel, InertialChannel, SensorSet};
use nalgebra::{Rotation3, Vector3};

use crate::cascade::{CascadeChannel, Quantity};
use crate::eskf::ErrorDrift;
use crate::navigator::{ImuData, NavigatorConfig, OdometerConfig};
use crate::primary::ChannelParams;

/// The navigator's configuration for an installation: noise and error processes from the
/// channels (converted from volts with the nominal sensitivities; the largest over the axes),
/// tuning from `[filter]`, lever arm from `[gnss]`, mounting from `[mounting]`.
///
/// A random-ramp model is passed on as a random walk of the same driving noise: the ramp's
/// rate state belongs to the primary filters.
pub fn navigator_config(config: &Config) -> NavigatorConfig {
    let deg = std::f64::consts::PI / 180.0;
    let mut nav = NavigatorConfig::typical_mems();
    let filter = config.filter();
    let (gyros, accels) = inertial_channels(config.channels());
    if let Some(g) = worst(&gyros) {
        nav.noise.gyro_arw_rad_per_sqrt_s = g.white_noise_si;
        nav.noise.gyro_bias = g.offset;
        nav.noise.gyro_scale = g.scale;
        nav.initial_sensor_sigma[0] = g.offset_initial;
        nav.initial_sensor_sigma[2] = g.scale_initial;
    }
    if let Some(a) = worst(&accels) {
        nav.noise.accel_vrw_mps_per_sqrt_s = a.white_noise_si;
        nav.noise.accel_bias = a.offset;
        nav.noise.accel_scale = a.scale;
        nav.initial_sensor_sigma[1] = a.offset_initial;
        nav.initial_sensor_sigma[3] = a.scale_initial;
    }
    nav.reduced_set = config.sensor_set() == SensorSet::PaperReduced;
    nav.gnss_gate_probability = filter.gnss_gate_probability;
    nav.gnss_position_sigma_m = filter.gnss_position_sigma_m;
    nav.gnss_velocity_sigma_mps = filter.gnss_velocity_sigma_mps;
    nav.gnss_position_correlation_s = filter.gnss_position_correlation_time_s;
    nav.gnss_position_white_fraction = filter.gnss_position_white_fraction;
    nav.fixed_delay_horizon_s = filter.fixed_delay_horizon_s;
    nav.vehicle_constraint = filter.vehicle_constraint;
    nav.constraint_lateral_sigma_mps = filter.constraint_lateral_velocity_sigma_mps;
    nav.constraint_vertical_sigma_mps = filter.constraint_vertical_velocity_sigma_mps;
    nav.standstill.window_s = filter.standstill_window_s;
    nav.standstill.max_rate_std_radps = filter.standstill_max_rate_std_dps * deg;
    nav.standstill.max_accel_std_mps2 = filter.standstill_max_accel_std_mps2;
    nav.standstill.max_mean_rate_radps = filter.standstill_max_mean_rate_dps * deg;
    nav.standstill.max_mean_horizontal_accel_mps2 =
        filter.standstill_max_mean_horizontal_accel_mps2;
    nav.standstill.max_gnss_speed_mps = filter.standstill_max_gnss_speed_mps;
    nav.zero_velocity_sigma_mps = filter.zero_velocity_sigma_mps;
    nav.zero_rate_sigma_radps = filter.zero_rate_sigma_dps * deg;
    nav.odometer = odometer_config(config);
    nav.initial_position_sigma_m = filter.initial_position_sigma_m;
    nav.initial_velocity_sigma_mps = filter.initial_velocity_sigma_mps;
    nav.initial_tilt_sigma_rad = filter.initial_tilt_sigma_deg * deg;
    nav.initial_heading_sigma_rad = filter.initial_heading_sigma_deg * deg;
    nav.max_sample_gap_s = filter.max_sample_gap_s;
    nav.lever_arm_body_m = Vector3::from(config.gnss().lever_arm_body_m);
    let m = config.mounting().vehicle_from_body_matrix();
    nav.vehicle_from_body =
        Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_fn(|i, j| m[i][j]));
    nav
}

/// The odometer of an installation with a wheel-pulse channel. The count wraps at the ADC's
/// range when `[board.adc]` gives it, else at 2³¹ (a wrap then restarts the count, counted as a
/// jump).
pub fn odometer_config(config: &Config) -> Option<OdometerConfig> {
    let filter = config.filter();
    config.channels().iter().find_map(|c| match &c.role {
        ChannelRole::WheelPulse(w) => Some(OdometerConfig {
            channel_index: c.index,
            metres_per_pulse: w.metres_per_pulse,
            count_modulus: config
                .board()
                .adc
                .as_ref()
                .map_or(1 << 31, |adc| u64::from(adc.max_code()) + 1),
            lever_arm_body_m: Vector3::from(filter.odometer_lever_arm_body_m),
            speed_sigma_mps: filter.odometer_speed_sigma_mps,
            scale_sigma: filter.odometer_scale_sigma,
            window_s: filter.odometer_window_s,
            max_gap_s: filter.max_sample_gap_s,
        }),
        _ => None,
    })
}

/// One inertial channel's figures in SI units.
#[derive(Debug, Clone, Copy)]
struct AxisFigures {
    white_noise_si: f64,
    offset: ErrorDrift,
    scale: ErrorDrift,
    offset_initial: f64,
    scale_initial: f64,
}

fn inertial_channels(channels: &[Channel]) -> (Vec<AxisFigures>, Vec<AxisFigures>) {
    let mut gyros = Vec::new();
    let mut accels = Vec::new();
    for channel in channels {
        match &channel.role {
            ChannelRole::Gyro(c) => gyros.push(figures(c)),
            ChannelRole::Accelerometer(c) => accels.push(figures(c)),
            _ => {}
        }
    }
    (gyros, accels)
}

fn figures(c: &InertialChannel) -> AxisFigures {
    let k = c.sensitivity_v_per_si.abs();
    AxisFigures {
        white_noise_si: c.white_noise_v_per_sqrt_hz / k,
        offset: error_drift(&c.offset_model_v, k),
        scale: error_drift(&c.sensitivity_model_v_per_si, k),
        offset_initial: c.offset_initial_sigma_v / k,
        scale_initial: c.sensitivity_initial_sigma_v_per_si / k,
    }
}

/// A drift model in volts (or V per SI unit) scaled by `1/k` into SI units (or relative).
fn error_drift(model: &DriftModel, k: f64) -> ErrorDrift {
    match *model {
        DriftModel::RandomWalk {
            driving_noise_per_sqrt_s,
        }
        | DriftModel::RandomRamp {
            driving_noise_per_sqrt_s,
            ..
        } => ErrorDrift::RandomWalk {
            density_per_sqrt_s: driving_noise_per_sqrt_s / k,
        },
        DriftModel::GaussMarkov {
            sigma,
            correlation_time_s,
        } => ErrorDrift::GaussMarkov {
            sigma: sigma / k,
            correlation_time_s,
        },
    }
}

/// The channel with the largest white noise, whose figures the filter then assumes for every
/// axis (the filter's noise is per sensor type, not per axis).
fn worst(axes: &[AxisFigures]) -> Option<AxisFigures> {
    axes.iter()
        .copied()
        .max_by(|a, b| a.white_noise_si.total_cmp(&b.white_noise_si))
}

/// Angular rate and specific force in the body frame from one sample's channel voltages
/// (`volts[i]` for channel `i`) with the nominal calibration `x = (U − b_nom)/k_nom`, summed
/// along each channel's signed axis. A missing axis (the reduced set) reads 0. `None` if a
/// used voltage is not finite.
pub fn nominal_rates(channels: &[Channel], volts: &[f64]) -> Option<ImuData> {
    let mut rate = Vector3::zeros();
    let mut force = Vector3::zeros();
    for channel in channels {
        let (c, target) = match &channel.role {
            ChannelRole::Gyro(c) => (c, &mut rate),
            ChannelRole::Accelerometer(c) => (c, &mut force),
            _ => continue,
        };
        let u = *volts.get(channel.index)?;
        if !u.is_finite() {
            return None;
        }
        let x = c.nominal_quantity_si(u);
        *target += Vector3::from(c.axis_unit_body()) * x;
    }
    Some(ImuData::Rates {
        rate_body_radps: rate,
        specific_force_body_mps2: force,
    })
}

/// The cascade's channels for an installation: every gyro and accelerometer channel with its
/// nominal calibration, initial sigmas and drift models from the configuration (volts).
pub fn cascade_channels(config: &Config) -> Vec<CascadeChannel> {
    let mut out = Vec::new();
    for channel in config.channels() {
        let (c, quantity) = match &channel.role {
            ChannelRole::Gyro(c) => (c, Quantity::Rate),
            ChannelRole::Accelerometer(c) => (c, Quantity::Force),
            _ => continue,
        };
        out.push(CascadeChannel {
            index: channel.index,
            quantity,
            axis_body: Vector3::from(c.axis_unit_body()),
            params: ChannelParams {
                k_nom: c.sensitivity_v_per_si,
                offset0: c.offset_v,
                offset_sigma0: c.offset_initial_sigma_v,
                dk0: 0.0,
                dk_sigma0: c.sensitivity_initial_sigma_v_per_si,
                offset_model: c.offset_model_v,
                dk_model: c.sensitivity_model_v_per_si,
            },
            white_noise_per_sqrt_hz: c.white_noise_v_per_sqrt_hz,
        });
    }
    out
}

/// One sensor type's figures in physical units, for data that comes already calibrated
/// (KF-GINS files): `k_nom = 1`, nominal offset 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicalFigures {
    /// White noise density, SI/√Hz (rad/s/√Hz, m/s²/√Hz).
    pub white_noise_per_sqrt_hz: f64,
    /// Initial sigma of the offset, SI.
    pub offset_sigma: f64,
    /// Process model of the offset, SI.
    pub offset_model: DriftModel,
    /// Initial sigma of the sensitivity drift, relative.
    pub sensitivity_sigma: f64,
    /// Process model of the sensitivity drift, relative.
    pub sensitivity_model: DriftModel,
}

/// Six channels in physical units: 0..3 gyro x, y, z, 3..6 accelerometer x, y, z (FRD),
/// matching [`crate::modes::physical_values`].
pub fn physical_channels(gyro: &PhysicalFigures, accel: &PhysicalFigures) -> Vec<CascadeChannel> {
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let mut out = Vec::with_capacity(6);
    for (base, quantity, f) in [(0, Quantity::Rate, gyro), (3, Quantity::Force, accel)] {
        for (k, axis) in axes.iter().enumerate() {
            out.push(CascadeChannel {
                index: base + k,
                quantity,
                axis_body: *axis,
                params: ChannelParams {
                    k_nom: 1.0,
                    offset0: 0.0,
                    offset_sigma0: f.offset_sigma,
                    dk0: 0.0,
                    dk_sigma0: f.sensitivity_sigma,
                    offset_model: f.offset_model,
                    dk_model: f.sensitivity_model,
                },
                white_noise_per_sqrt_hz: f.white_noise_per_sqrt_hz,
            });
        }
    }
    out
}

/// The estimator (primary and secondary filters) for an installation in `mode`; `None` if
/// the navigator refuses the configuration.
pub fn estimator(config: &Config, mode: ins_config::FilterMode) -> Option<crate::modes::Estimator> {
    crate::modes::Estimator::new(navigator_config(config), &cascade_channels(config), mode)
}
