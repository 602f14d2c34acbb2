//! The board's sensors and ADC: true motion in, ADC codes out, through each channel's error
//! model.
//!
//! Per gyro or accelerometer channel (paper eq. 4.4):
//!
//! ```text
//! U = (k_nom + dk) · x + b + v
//! ```
//!
//! `x` is the true angular rate (gyro, rad/s) or specific force (accelerometer, m/s²) along the
//! channel's signed body axis (FRD), `k_nom` the nominal sensitivity in V per SI unit, `dk` the
//! sensitivity drift, `b` the offset in V and `v` white noise. `b − b_nom` and `dk` start at
//! draws from their initial sigmas and then follow the channel's configured [`DriftModel`]
//! (random walk, random ramp or first-order Gauss–Markov), discretised exactly for whatever
//! time passes between two conversions. The ADC then rounds to the nearest code and clamps to
//! its rails, setting the channel's `saturated` bit at a rail.

use ins_config::{ChannelRole, Config, DriftModel, InertialChannel};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::realism::ImuEffects;
use crate::truth::TruthState;

/// Most channels a board carries (`docs/protocol.md`: `n` is 1 to 16).
pub const MAX_CHANNELS: usize = ins_wire::frame::MAX_CHANNELS;

/// Generator stream of the sensor noise: each channel draws from its own ChaCha stream of a
/// generator seeded from the run's seed and this constant, so enabling GNSS or faults, or adding
/// a channel, leaves every other channel's noise as it was.
const SENSOR_COMPONENT: u64 = 0x5345_4E53_4F52_5321; // "SENSORS!"
/// Generator stream of the turn-on errors.
const TURN_ON_COMPONENT: u64 = 0x5455_524E_5F4F_4E21; // "TURN_ON!"

/// A ChaCha8 generator for one component (`component`, a constant per module) and one of its
/// streams (`stream`, e.g. a channel index), derived from the run's `seed`.
pub(crate) fn component_rng(seed: u64, component: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(seed ^ component));
    rng.set_stream(stream);
    rng
}

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): spreads nearby seeds apart.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

/// The board's ADC: `volts = zero_volts + code · lsb_volts`, codes 0 to 2^bits − 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    /// Resolution in bits, 1 to 31.
    pub bits: u8,
    /// Volts per code, V.
    pub lsb_volts: f64,
    /// Volts at code 0, V.
    pub zero_volts: f64,
}

impl Adc {
    /// The ADC of `docs/protocol.md`'s test vector: 16 bits over 0 to 5 V. Used when the
    /// configuration has no `[board.adc]`.
    pub const DEFAULT: Adc = Adc {
        bits: 16,
        lsb_volts: 5.0 / 65_536.0,
        zero_volts: 0.0,
    };

    /// The configuration's `[board.adc]`, or [`Adc::DEFAULT`] without one. `lsb_volts` and
    /// `zero_volts` are rounded to f32, the precision BOARD_INFO carries them in, so that a
    /// reader converting codes with the board's own figures gets exactly the simulated volts.
    pub fn from_config(config: &Config) -> Self {
        let adc = config
            .board()
            .adc
            .as_ref()
            .map_or(Self::DEFAULT, |adc| Self {
                bits: adc.bits,
                lsb_volts: adc.lsb_volts,
                zero_volts: adc.zero_volts,
            });
        Self {
            bits: adc.bits,
            lsb_volts: f64::from(adc.lsb_volts as f32),
            zero_volts: f64::from(adc.zero_volts as f32),
        }
    }

    /// Largest code, 2^bits − 1 (`i32::MAX` for a resolution outside 1 to 31 bits).
    pub fn max_code(&self) -> i32 {
        ins_wire::frame::max_code(self.bits).unwrap_or(i32::MAX)
    }

    /// Voltage of `code`, V.
    pub fn volts(&self, code: i32) -> f64 {
        self.zero_volts + f64::from(code) * self.lsb_volts
    }

    /// The code of `volts` (rounded to the nearest code, clamped to the rails; NaN reads 0)
    /// and whether it sits at a rail (0 or 2^bits − 1): the board's firmware sees only the
    /// code, so a code at a rail is reported saturated whether or not it was clamped.
    pub fn quantise(&self, volts: f64) -> (i32, bool) {
        let max = self.max_code();
        let x = ((volts - self.zero_volts) / self.lsb_volts).round();
        // `as` saturates; NaN would give 0 anyway, the explicit branch says so.
        let code = if x.is_nan() {
            0
        } else {
            x.clamp(0.0, f64::from(max)) as i32
        };
        (code, code == 0 || code == max)
    }
}

/// The codes of one conversion, in SAMPLE-frame order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelCodes {
    /// Channel count, 1 to 16.
    pub n: u8,
    /// ADC codes; the first `n` are meaningful, the rest are 0.
    pub codes: [i32; MAX_CHANNELS],
    /// Bit i set: channel i is at an ADC rail.
    pub saturated: u16,
}

/// The truth behind one channel's latest code. "SI" is rad/s for a gyro, m/s² for an
/// accelerometer; the other kinds say below what their fields hold.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelTruth {
    /// True offset `b` in V (nominal plus drift); a temperature channel's output at 0 °C;
    /// 0 for wheel-pulse and unused channels.
    pub offset_v: f64,
    /// True rate of the offset `ḃ` in V/s (random-ramp model only, else 0).
    pub offset_rate_v_per_s: f64,
    /// True sensitivity drift `dk` in V per SI unit; a wheel-pulse counter's relative scale
    /// error `k` (0 for other kinds).
    pub sensitivity_drift_v_per_si: f64,
    /// True rate of `dk` in V per SI unit per s (random-ramp model only, else 0).
    pub sensitivity_drift_rate_v_per_si_per_s: f64,
    /// True physical input: SI along the channel's signed axis; °C for temperature; distance
    /// travelled in m for a wheel-pulse counter; 0 for unused.
    pub input_si: f64,
    /// The channel's voltage before quantisation, V (white noise included); for a wheel-pulse
    /// counter the pulse count before wrapping to the ADC's range.
    pub volts: f64,
}

/// One drift process: `b − b_nom` or `dk`, with the rate state of a random ramp.
#[derive(Debug, Clone, Copy)]
struct Drift {
    model: DriftModel,
    value: f64,
    /// `r` of a random ramp (ẋ = r + w_x), 0 for the other models.
    rate: f64,
}

impl Drift {
    /// Starts at a draw from `initial_sigma` (and the ramp's rate at a draw from its initial
    /// rate sigma).
    fn new(model: DriftModel, initial_sigma: f64, rng: &mut ChaCha8Rng) -> Self {
        let value = initial_sigma * normal(rng);
        let rate_sigma = match model {
            DriftModel::RandomRamp {
                initial_rate_sigma_per_s,
                ..
            } => initial_rate_sigma_per_s,
            DriftModel::RandomWalk { .. } | DriftModel::GaussMarkov { .. } => 0.0,
        };
        let rate = rate_sigma * normal(rng);
        Self { model, value, rate }
    }

    /// Starts in the model's stationary distribution (Gauss–Markov: its σ; random walk and
    /// ramp: 0, the ramp's rate at a draw from its initial rate sigma): the in-run part of an
    /// error whose turn-on part is a separate constant.
    fn stationary(model: DriftModel, rng: &mut ChaCha8Rng) -> Self {
        let sigma = match model {
            DriftModel::GaussMarkov { sigma, .. } => sigma,
            DriftModel::RandomWalk { .. } | DriftModel::RandomRamp { .. } => 0.0,
        };
        Self::new(model, sigma, rng)
    }

    /// Advances by `dt_s` > 0 with the exact discrete-time equivalent of the continuous model.
    fn advance(&mut self, dt_s: f64, rng: &mut ChaCha8Rng) {
        match self.model {
            DriftModel::RandomWalk {
                driving_noise_per_sqrt_s: q,
            } => {
                // x_{k+1} = x_k + w_k, E[w²] = q²·dt.
                self.value += q * dt_s.sqrt() * normal(rng);
            }
            DriftModel::RandomRamp {
                driving_noise_per_sqrt_s: q_x,
                rate_driving_noise_per_s_per_sqrt_s: q_r,
                ..
            } => {
                // Φ = [[1, dt], [0, 1]] and
                // Q = [[q_x²dt + q_r²dt³/3, q_r²dt²/2], [q_r²dt²/2, q_r²dt]]
                // (Brown & Hwang, the integrated random walk; van Loan's method), drawn through
                // Q's Cholesky factor so the two noises keep their correlation.
                let (qx2, qr2) = (q_x * q_x, q_r * q_r);
                let q11 = qx2 * dt_s + qr2 * dt_s.powi(3) / 3.0;
                let q21 = qr2 * dt_s * dt_s / 2.0;
                let q22 = qr2 * dt_s;
                let l11 = q11.sqrt();
                let l21 = if l11 > 0.0 { q21 / l11 } else { 0.0 };
                let l22 = (q22 - l21 * l21).max(0.0).sqrt();
                let (n1, n2) = (normal(rng), normal(rng));
                self.value += self.rate * dt_s + l11 * n1;
                self.rate += l21 * n1 + l22 * n2;
            }
            DriftModel::GaussMarkov {
                sigma,
                correlation_time_s,
            } => {
                // x_{k+1} = e^{−dt/τ}·x_k + σ·√(1 − e^{−2dt/τ})·N(0, 1) (Groves, first-order
                // Gauss–Markov); expm1 keeps 1 − e^{−2dt/τ} exact when dt ≪ τ.
                let phi = (-dt_s / correlation_time_s).exp();
                let spread = sigma * (-(-2.0 * dt_s / correlation_time_s).exp_m1()).sqrt();
                let n = normal(rng);
                if phi.is_finite() && spread.is_finite() {
                    self.value = phi * self.value + spread * n;
                }
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    AngularRate,
    SpecificForce,
}

#[derive(Debug, Clone)]
enum Model {
    Inertial {
        quantity: Quantity,
        axis_unit_body: [f64; 3],
        offset_nominal_v: f64,
        sensitivity_nominal_v_per_si: f64,
        white_noise_sigma_v: f64,
        offset: Drift,
        sensitivity: Drift,
        /// Constant turn-on offset (V) and sensitivity error (V per SI unit), on top of the
        /// drifts ([`crate::realism::ImuEffects`]).
        turn_on: (f64, f64),
    },
    Temperature {
        offset_v: f64,
        sensitivity_v_per_degc: f64,
    },
    WheelPulse {
        metres_per_pulse: f64,
        /// Relative scale error `k`: the count is `distance·(1 + k)/metres_per_pulse`.
        scale_error: f64,
    },
    Unused,
}

#[derive(Debug, Clone)]
struct ChannelSim {
    model: Model,
    rng: ChaCha8Rng,
}

impl ChannelSim {
    fn new(
        role: &ChannelRole,
        sample_rate_hz: f64,
        mut rng: ChaCha8Rng,
        turn_on: (Option<f64>, Option<f64>),
    ) -> Self {
        // A turn-on constant replaces the initial draw: the drift then starts stationary.
        let drift =
            |model, initial_sigma, constant: Option<f64>, rng: &mut ChaCha8Rng| match constant {
                Some(_) => Drift::stationary(model, rng),
                None => Drift::new(model, initial_sigma, rng),
            };
        let inertial = |quantity, c: &InertialChannel, rng: &mut ChaCha8Rng| Model::Inertial {
            quantity,
            axis_unit_body: c.axis_unit_body(),
            offset_nominal_v: c.offset_v,
            sensitivity_nominal_v_per_si: c.sensitivity_v_per_si,
            white_noise_sigma_v: c.white_noise_sigma_v(sample_rate_hz),
            offset: drift(c.offset_model_v, c.offset_initial_sigma_v, turn_on.0, rng),
            sensitivity: drift(
                c.sensitivity_model_v_per_si,
                c.sensitivity_initial_sigma_v_per_si,
                turn_on.1,
                rng,
            ),
            turn_on: (turn_on.0.unwrap_or(0.0), turn_on.1.unwrap_or(0.0)),
        };
        let model = match role {
            ChannelRole::Gyro(c) => inertial(Quantity::AngularRate, c, &mut rng),
            ChannelRole::Accelerometer(c) => inertial(Quantity::SpecificForce, c, &mut rng),
            ChannelRole::Temperature(c) => Model::Temperature {
                offset_v: c.offset_v,
                sensitivity_v_per_degc: c.sensitivity_v_per_degc,
            },
            ChannelRole::WheelPulse(c) => Model::WheelPulse {
                metres_per_pulse: c.metres_per_pulse,
                scale_error: turn_on.1.unwrap_or(0.0),
            },
            ChannelRole::Unused => Model::Unused,
        };
        Self { model, rng }
    }

    fn advance(&mut self, dt_s: f64) {
        if let Model::Inertial {
            offset,
            sensitivity,
            ..
        } = &mut self.model
        {
            offset.advance(dt_s, &mut self.rng);
            sensitivity.advance(dt_s, &mut self.rng);
        }
    }

    /// One conversion: the code, whether it is at a rail, and the truth behind it.
    fn convert(&mut self, truth: &TruthState, adc: &Adc) -> (i32, bool, ChannelTruth) {
        match &self.model {
            Model::Inertial {
                quantity,
                axis_unit_body,
                offset_nominal_v,
                sensitivity_nominal_v_per_si,
                white_noise_sigma_v,
                offset,
                sensitivity,
                turn_on,
            } => {
                let body = match quantity {
                    Quantity::AngularRate => &truth.rate_body_radps,
                    Quantity::SpecificForce => &truth.specific_force_body_mps2,
                };
                let x = dot(axis_unit_body, body);
                let b = offset_nominal_v + turn_on.0 + offset.value;
                let dk = turn_on.1 + sensitivity.value;
                // Paper eq. 4.4.
                let volts = (sensitivity_nominal_v_per_si + dk) * x
                    + b
                    + white_noise_sigma_v * normal(&mut self.rng);
                let (code, at_rail) = adc.quantise(volts);
                let channel_truth = ChannelTruth {
                    offset_v: b,
                    offset_rate_v_per_s: offset.rate,
                    sensitivity_drift_v_per_si: dk,
                    sensitivity_drift_rate_v_per_si_per_s: sensitivity.rate,
                    input_si: x,
                    volts,
                };
                (code, at_rail, channel_truth)
            }
            Model::Temperature {
                offset_v,
                sensitivity_v_per_degc,
            } => {
                let volts = offset_v + sensitivity_v_per_degc * truth.temperature_c;
                let (code, at_rail) = adc.quantise(volts);
                let channel_truth = ChannelTruth {
                    offset_v: *offset_v,
                    input_si: truth.temperature_c,
                    volts,
                    ..ChannelTruth::default()
                };
                (code, at_rail, channel_truth)
            }
            Model::WheelPulse {
                metres_per_pulse,
                scale_error,
            } => {
                let pulses = (truth.distance_m * (1.0 + scale_error) / metres_per_pulse).floor();
                let code = wrap_count(pulses, adc.bits);
                let channel_truth = ChannelTruth {
                    sensitivity_drift_v_per_si: *scale_error,
                    input_si: truth.distance_m,
                    volts: pulses,
                    ..ChannelTruth::default()
                };
                (code, false, channel_truth)
            }
            Model::Unused => {
                // A floating input held at mid-scale by the board's bias network: a constant.
                let code = mid_scale(adc.bits);
                let volts = adc.volts(code);
                let (_, at_rail) = adc.quantise(volts);
                let channel_truth = ChannelTruth {
                    volts,
                    ..ChannelTruth::default()
                };
                (code, at_rail, channel_truth)
            }
        }
    }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A running pulse count as the ADC's code: modulo 2^bits (a counter register wraps). A
/// non-finite count reads 0.
fn wrap_count(pulses: f64, bits: u8) -> i32 {
    let modulus = 1_i64 << bits.clamp(1, 31);
    let count = if pulses.is_finite() { pulses as i64 } else { 0 };
    // In 0..2^31 after rem_euclid, so it fits an i32.
    i32::try_from(count.rem_euclid(modulus)).unwrap_or(0)
}

fn mid_scale(bits: u8) -> i32 {
    1_i32 << (bits.clamp(1, 31) - 1)
}

/// Every channel of the board: drift processes, noise and ADC.
#[derive(Debug, Clone)]
pub struct SensorArray {
    channels: Vec<ChannelSim>,
    truths: Vec<ChannelTruth>,
    adc: Adc,
    /// True time the drift processes were last advanced to, s.
    t_s: f64,
}

impl SensorArray {
    /// The channels of `config` (in SAMPLE-frame order) with their initial offsets and
    /// sensitivity drifts drawn from `seed`; the drift processes start at true time 0 s. The ADC
    /// is [`Adc::from_config`].
    pub fn new(config: &Config, seed: u64) -> Self {
        Self::with_turn_on(config, seed, &ImuEffects::default())
    }

    /// [`SensorArray::new`] with constant turn-on biases and scale-factor errors per gyro and
    /// accelerometer channel, their magnitudes uniform in `effects`' ranges and their signs
    /// random, drawn from a stream of their own. Where a range is given (its upper end above
    /// 0) the constant replaces the configured initial sigma's draw, and the drift starts in
    /// its stationary distribution: the configuration's initial sigma is then the prior a
    /// filter is given, the turn-on range what the part really does.
    pub fn with_turn_on(config: &Config, seed: u64, effects: &ImuEffects) -> Self {
        let sample_rate_hz = config.board().sample_rate_hz();
        let mut draws = component_rng(seed, TURN_ON_COMPONENT, 0);
        let mut signed = |[lo, hi]: [f64; 2], k_nom: f64| {
            let magnitude = lo + (hi - lo) * draws.random::<f64>();
            let sign = if draws.random::<bool>() { 1.0 } else { -1.0 };
            (hi > 0.0).then_some(sign * magnitude * k_nom)
        };
        let channels: Vec<ChannelSim> = config
            .channels()
            .iter()
            .take(MAX_CHANNELS)
            .zip(0_u64..)
            .map(|(channel, stream)| {
                let (bias, scale) = match &channel.role {
                    ChannelRole::Gyro(_) => {
                        (effects.gyro_turn_on_bias_radps, effects.gyro_scale_error)
                    }
                    ChannelRole::Accelerometer(_) => {
                        (effects.accel_turn_on_bias_mps2, effects.accel_scale_error)
                    }
                    ChannelRole::WheelPulse(_) => ([0.0; 2], effects.odometer_scale_error),
                    _ => ([0.0; 2], [0.0; 2]),
                };
                let k_nom = match &channel.role {
                    ChannelRole::Gyro(c) | ChannelRole::Accelerometer(c) => c.sensitivity_v_per_si,
                    ChannelRole::WheelPulse(_) => 1.0,
                    _ => 0.0,
                };
                let turn_on = (signed(bias, k_nom), signed(scale, k_nom));
                ChannelSim::new(
                    &channel.role,
                    sample_rate_hz,
                    component_rng(seed, SENSOR_COMPONENT, stream),
                    turn_on,
                )
            })
            .collect();
        let truths = vec![ChannelTruth::default(); channels.len()];
        Self {
            channels,
            truths,
            adc: Adc::from_config(config),
            t_s: 0.0,
        }
    }

    /// The ADC the codes are converted with.
    pub fn adc(&self) -> Adc {
        self.adc
    }

    /// Channel count `n`.
    pub fn channel_count(&self) -> u8 {
        // At most MAX_CHANNELS (16) by construction.
        u8::try_from(self.channels.len()).unwrap_or(u8::MAX)
    }

    /// One ADC conversion at `truth.t_s`: advances every drift process from the previous
    /// call's time (0 s before the first call) to `truth.t_s`, then converts. A time that does
    /// not move forward (or is not finite) leaves the processes where they are.
    pub fn sample(&mut self, truth: &TruthState) -> ChannelCodes {
        let dt_s = truth.t_s - self.t_s;
        if dt_s > 0.0 && dt_s.is_finite() {
            for channel in &mut self.channels {
                channel.advance(dt_s);
            }
            self.t_s = truth.t_s;
        }
        let mut out = ChannelCodes {
            n: self.channel_count(),
            codes: [0; MAX_CHANNELS],
            saturated: 0,
        };
        for (i, ((channel, slot), code)) in self
            .channels
            .iter_mut()
            .zip(self.truths.iter_mut())
            .zip(out.codes.iter_mut())
            .enumerate()
        {
            let (value, at_rail, channel_truth) = channel.convert(truth, &self.adc);
            *code = value;
            *slot = channel_truth;
            if at_rail {
                out.saturated |= 1 << i;
            }
        }
        out
    }

    /// Per channel, the truth behind the latest [`SensorArray::sample`] (before the first one:
    /// zeros).
    pub fn channel_truth(&self) -> &[ChannelTruth] {
        &self.truths
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantise_rounds_and_clamps() {
        let adc = Adc::DEFAULT;
        assert_eq!(adc.quantise(2.5), (32_768, false));
        assert_eq!(adc.quantise(2.5 + 0.49 * adc.lsb_volts), (32_768, false));
        assert_eq!(adc.quantise(2.5 + 0.51 * adc.lsb_volts), (32_769, false));
        assert_eq!(adc.quantise(-1.0), (0, true));
        assert_eq!(adc.quantise(7.0), (65_535, true));
        assert_eq!(adc.quantise(f64::NAN), (0, true));
        assert_eq!(adc.quantise(f64::INFINITY), (65_535, true));
    }

    #[test]
    fn pulse_counts_wrap_at_the_adc_width() {
        assert_eq!(wrap_count(65_537.0, 16), 1);
        assert_eq!(wrap_count(-1.0, 16), 65_535);
        assert_eq!(wrap_count(f64::NAN, 16), 0);
        assert_eq!(wrap_count(1e300, 31), i32::MAX);
        assert_eq!(mid_scale(16), 32_768);
    }

    #[test]
    fn component_streams_differ() {
        let mut a = component_rng(1, SENSOR_COMPONENT, 0);
        let mut b = component_rng(1, SENSOR_COMPONENT, 1);
        let mut c = component_rng(2, SENSOR_COMPONENT, 0);
        let (x, y, z): (u64, u64, u64) = (a.random(), b.random(), c.random());
        assert!(x != y && x != z && y != z);
    }
}
