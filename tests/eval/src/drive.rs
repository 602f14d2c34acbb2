//! A simulated drive as the estimator's library sees it: IMU samples in physical units (the
//! simulator's ADC codes through the nominal calibration, so every sensor error of the
//! configuration is in them) and GNSS fixes (what the receiver reported: the truth plus its
//! errors, at the true time of validity), with the truth at every IMU sample.
//!
//! This skips the bytes on purpose: frames and NMEA are the acquisition's business and are
//! tested there; here the question is what the filters make of the measurements.

use anyhow::Context as _;
use ins_config::Config;
use ins_estimator::eskf::SensorErrors;
use ins_estimator::navigator::{GnssPosition, GnssSample, GnssVelocity, ImuSample, SavedState};
use ins_estimator::setup::nominal_rates;
use ins_estimator::strapdown::NavState;
use ins_messages::MAX_CHANNELS;
use ins_sim::gnss::{GnssParams, GnssReceiver};
use ins_sim::realism::SampleClock;
use ins_sim::scenario::Scenario;
use ins_sim::sensors::{ChannelTruth, SensorArray};
use ins_sim::trajectory::Trajectory;
use ins_sim::truth::TruthState;
use nalgebra::{UnitQuaternion, Vector3};

/// What to simulate.
#[derive(Debug, Clone)]
pub struct DriveSpec {
    /// The scenario (motion, outages, multipath).
    pub scenario: Scenario,
    /// The installation: channels with their error models, board rate, GNSS.
    pub config: Config,
    /// Length, s.
    pub duration_s: f64,
    /// Seed of every random process.
    pub seed: u64,
}

/// One simulated drive.
#[derive(Debug, Clone)]
pub struct Drive {
    /// IMU samples, in time order.
    pub imu: Vec<ImuSample>,
    /// The truth at each IMU sample (same index).
    pub truth: Vec<TruthState>,
    /// The sensor errors in the IMU samples (nominal calibration against the true offsets and
    /// sensitivities), at each IMU sample, in the navigator's terms: body-frame biases and
    /// relative scale-factor errors.
    pub sensor_truth: Vec<SensorErrors>,
    /// Each channel's output at each IMU sample (same index), V; what the primary filters
    /// see. `imu` is these through the nominal calibration.
    pub volts: Vec<[f64; MAX_CHANNELS]>,
    /// Each sample's channel codes (−1 beyond the board's channels): a wheel-pulse channel's
    /// running count.
    pub codes: Vec<[i32; MAX_CHANNELS]>,
    /// Each channel's true offset `b` (V) and sensitivity drift `dk` (V per SI unit) at each
    /// IMU sample.
    pub channel_truth: Vec<[(f64, f64); MAX_CHANNELS]>,
    /// GNSS fixes with a position (outages leave gaps), in time order.
    pub gnss: Vec<GnssSample>,
    /// GNSS outages: gaps between fixes longer than [`OUTAGE_GAP_S`], `(last fix before,
    /// first fix after)` in s (or the drive's end).
    pub outages: Vec<(f64, f64)>,
}

/// Simulates `spec`.
pub fn simulate(spec: &DriveSpec) -> anyhow::Result<Drive> {
    let config = &spec.config;
    let realism = &spec.scenario.realism;
    let mut trajectory = Trajectory::with_seed(
        &spec.scenario,
        config.mounting().vehicle_from_body_matrix(),
        spec.seed,
    )
    .map_err(|e| anyhow::anyhow!("scenario {}: {e}", spec.scenario.name))?;
    let mut sensors = SensorArray::with_turn_on(config, spec.seed, &realism.imu);
    let adc = sensors.adc();
    let mut params = GnssParams::from_config(config.gnss());
    realism.gnss.apply(&mut params);
    let with_velocity = realism.gnss.velocity;
    let mut receiver =
        GnssReceiver::new(params, spec.seed).map_err(|e| anyhow::anyhow!("GNSS receiver: {e}"))?;
    let period_s = config.board().period_s();
    let steps = (spec.duration_s / period_s).floor() as usize;
    let mut clock = SampleClock::new(period_s, realism.imu.interval_jitter, spec.seed);
    let mut drive = Drive {
        imu: Vec::with_capacity(steps + 1),
        truth: Vec::with_capacity(steps + 1),
        sensor_truth: Vec::with_capacity(steps + 1),
        volts: Vec::with_capacity(steps + 1),
        codes: Vec::with_capacity(steps + 1),
        channel_truth: Vec::with_capacity(steps + 1),
        gnss: Vec::new(),
        outages: Vec::new(),
    };
    let mut chunks = Vec::new();
    let gyro_or_accel: Vec<(usize, u8)> = axis_bits(config);
    for _ in 0..=steps {
        let t_s = clock.next_time_s();
        // Indoors there is no sky, as in the simulator's own command.
        if !spec.scenario.indoor {
            let gnss = &mut drive.gnss;
            receiver.epochs_until(t_s, &mut trajectory, &mut chunks, |fix| {
                if fix.fix_valid {
                    let e = fix.position_error_ned_m;
                    let (lat, lon, h) = offset_position(
                        fix.antenna_lat_rad,
                        fix.antenna_lon_rad,
                        fix.antenna_height_m,
                        e,
                    );
                    let v = Vector3::from(fix.antenna_vel_ned_mps)
                        + Vector3::from(fix.velocity_error_ned_mps);
                    gnss.push(GnssSample {
                        time_s: fix.t_valid_s,
                        position: Some(GnssPosition {
                            lat_rad: lat,
                            lon_rad: lon,
                            height_m: h,
                            sigma_ned_m: Some(Vector3::new(
                                fix.horizontal_sigma_m,
                                fix.horizontal_sigma_m,
                                fix.vertical_sigma_m,
                            )),
                        }),
                        // NMEA gives speed and course: no vertical velocity.
                        velocity: with_velocity.then_some(GnssVelocity {
                            vel_ned_mps: Vector3::new(v.x, v.y, 0.0),
                            has_down: false,
                            sigma_ned_mps: None,
                        }),
                    });
                }
                Ok(())
            })?;
        }
        let truth = trajectory.advance_to(t_s);
        let codes = sensors.sample(&truth);
        let volts: Vec<f64> = codes.codes[..usize::from(codes.n)]
            .iter()
            .map(|&c| adc.volts(c))
            .collect();
        let data = nominal_rates(config.channels(), &volts)
            .context("a simulated voltage was not finite")?;
        let saturated_mask = gyro_or_accel
            .iter()
            .filter(|(index, _)| codes.saturated & (1 << index) != 0)
            .fold(0_u8, |mask, (_, bit)| mask | bit);
        drive.imu.push(ImuSample {
            time_s: t_s,
            data,
            saturated_mask,
        });
        drive.truth.push(truth);
        drive
            .sensor_truth
            .push(sensor_errors(config, sensors.channel_truth()));
        let mut channel_volts = [f64::NAN; MAX_CHANNELS];
        let mut channel_truth = [(0.0, 0.0); MAX_CHANNELS];
        for (i, v) in volts.iter().enumerate().take(MAX_CHANNELS) {
            channel_volts[i] = *v;
        }
        for (i, t) in sensors
            .channel_truth()
            .iter()
            .enumerate()
            .take(MAX_CHANNELS)
        {
            channel_truth[i] = (t.offset_v, t.sensitivity_drift_v_per_si);
        }
        drive.volts.push(channel_volts);
        let mut channel_codes = [-1; MAX_CHANNELS];
        for (slot, code) in channel_codes
            .iter_mut()
            .zip(&codes.codes[..usize::from(codes.n)])
        {
            *slot = *code;
        }
        drive.codes.push(channel_codes);
        drive.channel_truth.push(channel_truth);
    }
    drive.outages = outages(&drive.gnss, spec.duration_s);
    Ok(drive)
}

/// The errors the nominal calibration leaves: for `x_nom = (U − b_nom)/k_nom` with
/// `U = (k_nom + dk)·x + b`, a bias `(b − b_nom)/k_nom` and a scale-factor error `dk/k_nom`
/// along the channel's signed axis.
fn sensor_errors(config: &Config, truths: &[ChannelTruth]) -> SensorErrors {
    let mut errors = SensorErrors::default();
    for channel in config.channels() {
        let (inertial, bias, scale) = match &channel.role {
            ins_config::ChannelRole::Gyro(i) => {
                (i, &mut errors.gyro_bias_radps, &mut errors.gyro_scale)
            }
            ins_config::ChannelRole::Accelerometer(i) => {
                (i, &mut errors.accel_bias_mps2, &mut errors.accel_scale)
            }
            _ => continue,
        };
        let Some(truth) = truths.get(channel.index) else {
            continue;
        };
        let k = inertial.sensitivity_v_per_si;
        let axis = Vector3::from(inertial.axis_unit_body());
        *bias += axis * ((truth.offset_v - inertial.offset_v) / k);
        *scale += axis.abs() * (truth.sensitivity_drift_v_per_si / k);
    }
    errors
}

/// `(channel index, saturation bit of the navigator)` of each gyro and accelerometer channel.
fn axis_bits(config: &Config) -> Vec<(usize, u8)> {
    config
        .channels()
        .iter()
        .filter_map(|c| {
            let (inertial, base) = match &c.role {
                ins_config::ChannelRole::Gyro(i) => (i, 0),
                ins_config::ChannelRole::Accelerometer(i) => (i, 3),
                _ => return None,
            };
            let axis = inertial.axis_unit_body().iter().position(|x| *x != 0.0)?;
            Some((c.index, 1 << (base + axis)))
        })
        .collect()
}

/// The scenario's start as a surveyed initial state (position and heading known to 1°), for
/// runs without GNSS.
pub fn surveyed_start(scenario: &Scenario) -> SavedState {
    let start = &scenario.start;
    SavedState {
        nav: NavState {
            lat_rad: start.lat_rad,
            lon_rad: start.lon_rad,
            height_m: start.height_m,
            vel_ned_mps: Vector3::zeros(),
            q_nav_from_body: UnitQuaternion::from_euler_angles(0.0, 0.0, start.heading_rad),
        },
        sensor: SensorErrors::default(),
        heading_sigma_rad: 1.0_f64.to_radians(),
    }
}

/// A gap between fixes longer than this is an outage, s.
pub const OUTAGE_GAP_S: f64 = 2.5;

/// Gaps between successive fixes (and before the first and after the last one) longer than
/// [`OUTAGE_GAP_S`]; a drive without fixes is one outage.
pub fn outages(gnss: &[GnssSample], end_s: f64) -> Vec<(f64, f64)> {
    let times: Vec<f64> = [0.0]
        .into_iter()
        .chain(gnss.iter().map(|g| g.time_s))
        .chain([end_s])
        .collect();
    times
        .windows(2)
        .filter(|w| w[1] - w[0] > OUTAGE_GAP_S)
        .map(|w| (w[0], w[1]))
        .collect()
}

/// A position moved by `offset_ned_m`.
pub fn offset_position(
    lat_rad: f64,
    lon_rad: f64,
    height_m: f64,
    offset_ned_m: [f64; 3],
) -> (f64, f64, f64) {
    use ins_estimator::earth::{meridian_radius_m, transverse_radius_m};
    let [n, e, d] = offset_ned_m;
    (
        lat_rad + n / (meridian_radius_m(lat_rad) + height_m),
        lon_rad + e / ((transverse_radius_m(lat_rad) + height_m) * lat_rad.cos()),
        height_m - d,
    )
}
