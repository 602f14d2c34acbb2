//! A GNSS receiver in software: NMEA 0183 (GGA, RMC, VTG, GSA, GST) from the truth, as an
//! ordinary receiver sends it on its serial line.
//!
//! Each epoch the receiver takes the [`TruthState`] at the fix's time of validity, moves it to
//! the antenna through the lever arm, adds its error model, and writes the enabled sentences.
//! They go out as one burst: the first byte `latency_s` (± jitter) after the time of
//! validity, each sentence taking its real transmission time at the baud rate (10 bits per
//! byte, 8N1), one after the other. Faults from an [`NmeaFaultPlan`] spoil the stream on
//! demand, and the receiver knows exactly what an [`ins_nmea::NmeaReader`] will count.
//!
//! Error model (per epoch, NED at the antenna):
//! - position: a first-order Gauss–Markov process per axis (north and east with the
//!   horizontal σ and τ, down with the vertical ones), plus white noise, plus the truth's
//!   multipath offset; the GST sigmas are the model's, √(σ_GM² + σ_white²), and do not see the
//!   multipath (which is what makes it dangerous);
//! - velocity: white noise per axis.
//!
//! Everything random comes from a generator of the receiver's own, derived from the run's
//! seed: the same seed gives the same bytes, and faults (another generator) change nothing
//! else. Per epoch nothing is allocated except what `out` grows by.

mod nmea_faults;

use core::fmt;

use ins_config::{GnssConfig, LINE_BITS_PER_BYTE};
use ins_nmea::format::{FormatError, NmeaLine, format_sentence};
use ins_nmea::{
    Date, FixQuality, Gga, Gsa, GsaFix, GsaSelection, Gst, LatLon, NmeaCounters, PosMode, PrnList,
    Rmc, RmcStatus, Sentence, SentenceData, SentenceKind, Talker, UtcTime, Vtg,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

pub use nmea_faults::{
    FaultSpecError, MAX_FAULT_LINE_LEN, NmeaFault, NmeaFaultCounts, NmeaFaultInjector,
    NmeaFaultPlan,
};

use crate::earth::{earth_rate_ned_radps, meridian_radius_m, transverse_radius_m};
use crate::truth::TruthState;

/// Mixed into the run's seed for the receiver's own generator.
const RECEIVER_STREAM: u64 = 0x474E_5353_5F52_5856; // "GNSS_RXV"

/// HDOP, VDOP and PDOP a receiver sends when it has no fix.
const NO_FIX_DOP: f64 = 99.99;
/// Satellite count at which the HDOP equals [`GnssParams::hdop_nominal`].
const NOMINAL_SATELLITES: f64 = 8.0;
/// VDOP over HDOP, typical of an open sky.
const VDOP_PER_HDOP: f64 = 1.6;
/// Smallest and largest HDOP the model sends with a fix.
const HDOP_RANGE: (f64, f64) = (0.5, 20.0);
/// Mean time between changes of the satellite count (a satellite rising or setting), s.
const SATELLITE_CHANGE_MEAN_S: f64 = 45.0;
/// The slow wobble of the DOPs: relative σ and correlation time, s.
const DOP_WOBBLE: (f64, f64) = (0.1, 300.0);
/// GPS PRNs the model picks its satellites from.
const GPS_PRNS: u16 = 32;
/// How far a truth's time may be from the epoch's time of validity, s.
const EPOCH_TIME_TOLERANCE_S: f64 = 1e-6;
/// Nanoseconds per second and per day.
const NANOS_PER_S: u64 = 1_000_000_000;
const NANOS_PER_DAY: u64 = 86_400 * NANOS_PER_S;

/// Longest chunk of bytes the receiver sends at once: one line, CR LF included.
pub const CHUNK_CAPACITY: usize = MAX_FAULT_LINE_LEN;

/// The order in which a receiver sends its sentences each epoch (u-blox's order).
pub const SENTENCE_ORDER: [SentenceKind; 5] = [
    SentenceKind::Rmc,
    SentenceKind::Vtg,
    SentenceKind::Gga,
    SentenceKind::Gsa,
    SentenceKind::Gst,
];

/// Which sentences the receiver sends each epoch (always in [`SENTENCE_ORDER`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SentenceSet {
    /// GGA: fix data.
    pub gga: bool,
    /// RMC: recommended minimum.
    pub rmc: bool,
    /// VTG: course and speed over ground.
    pub vtg: bool,
    /// GSA: DOPs and satellites used.
    pub gsa: bool,
    /// GST: position error statistics.
    pub gst: bool,
}

impl SentenceSet {
    /// All five sentences.
    pub const ALL: Self = Self {
        gga: true,
        rmc: true,
        vtg: true,
        gsa: true,
        gst: true,
    };

    /// Whether `kind` is sent.
    pub const fn contains(self, kind: SentenceKind) -> bool {
        match kind {
            SentenceKind::Gga => self.gga,
            SentenceKind::Rmc => self.rmc,
            SentenceKind::Vtg => self.vtg,
            SentenceKind::Gsa => self.gsa,
            SentenceKind::Gst => self.gst,
        }
    }

    /// Whether no sentence is sent.
    pub fn is_empty(self) -> bool {
        !SENTENCE_ORDER.into_iter().any(|kind| self.contains(kind))
    }
}

impl Default for SentenceSet {
    fn default() -> Self {
        Self::ALL
    }
}

/// A UTC date and time of day to the second. UTC here has no leap seconds: the receiver's
/// clock runs on without one for the length of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UtcDateTime {
    /// Year, 1980 to 2079 (what NMEA's two-digit year can say).
    pub year: u16,
    /// Month, 1 to 12.
    pub month: u8,
    /// Day of the month, 1 to 31.
    pub day: u8,
    /// Hour, 0 to 23.
    pub hour: u8,
    /// Minute, 0 to 59.
    pub minute: u8,
    /// Second, 0 to 59.
    pub second: u8,
}

impl UtcDateTime {
    /// The date and the nanoseconds since its midnight, if both exist.
    fn split(self) -> Option<(Date, u64)> {
        let date = Date::new(self.year, self.month, self.day)?;
        let time =
            UtcTime::new(self.hour, self.minute, self.second, 0).filter(|_| self.second < 60)?;
        Some((date, time.nanos_of_day()))
    }
}

impl fmt::Display for UtcDateTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )
    }
}

/// The receiver model's parameters. [`GnssParams::default`] is a typical single-frequency
/// receiver with an open sky; [`GnssParams::from_config`] takes what the installation
/// configuration says about the receiver.
#[derive(Debug, Clone, PartialEq)]
pub struct GnssParams {
    /// Fixes per second, 1 to 10. Fix times of validity are whole multiples of the period.
    pub rate_hz: u32,
    /// Time from a fix's time of validity to the start of its first byte on the line, s,
    /// 0 to 1 (the mean; see `latency_jitter_s`).
    pub latency_s: f64,
    /// Half-width of the uniform jitter added to `latency_s` each epoch, s, 0 to `latency_s`.
    pub latency_jitter_s: f64,
    /// Sentences sent each epoch.
    pub sentences: SentenceSet,
    /// Talker of every sentence: `GP` (GPS only) or `GN` (combined constellations).
    pub talker: Talker,
    /// σ of the Gauss–Markov position error per horizontal axis (north, east), m.
    pub horizontal_gm_sigma_m: f64,
    /// Correlation time of the horizontal Gauss–Markov error, s.
    pub horizontal_gm_tau_s: f64,
    /// σ of the Gauss–Markov position error in the vertical, m.
    pub vertical_gm_sigma_m: f64,
    /// Correlation time of the vertical Gauss–Markov error, s.
    pub vertical_gm_tau_s: f64,
    /// σ of the white position noise per horizontal axis, m.
    pub horizontal_white_sigma_m: f64,
    /// σ of the white position noise in the vertical, m.
    pub vertical_white_sigma_m: f64,
    /// σ of the white velocity noise per NED axis, m/s.
    pub velocity_sigma_mps: f64,
    /// Antenna phase centre relative to the IMU, body frame FRD, m (above the IMU is −z).
    pub lever_arm_body_m: [f64; 3],
    /// UTC at true time 0 (the first fix's time of validity).
    pub start_utc: UtcDateTime,
    /// Fewest satellites used, 4 to `max_satellites`.
    pub min_satellites: u8,
    /// Most satellites used, up to 12 (what one GSA lists).
    pub max_satellites: u8,
    /// HDOP with 8 satellites; it scales as √(8/n) with n satellites, and wobbles slowly.
    pub hdop_nominal: f64,
    /// Geoid height above the ellipsoid N, m: GGA's altitude is the ellipsoidal height − N.
    pub geoid_separation_m: f64,
    /// Line rate, baud, 4800 to 115 200 (8N1: 10 bits per byte).
    pub baud: u32,
    /// Below this reported horizontal speed the course over ground is left empty, m/s (as
    /// receivers do at standstill, where the course is noise).
    pub min_course_speed_mps: f64,
}

impl Default for GnssParams {
    fn default() -> Self {
        Self::from_config(&GnssConfig::default())
    }
}

impl GnssParams {
    /// The defaults, with the configuration's baud rate, latency and lever arm.
    pub fn from_config(config: &GnssConfig) -> Self {
        Self {
            rate_hz: 1,
            latency_s: config.latency_s,
            latency_jitter_s: 0.005_f64.min(config.latency_s),
            sentences: SentenceSet::ALL,
            talker: Talker::Gp,
            horizontal_gm_sigma_m: 1.5,
            horizontal_gm_tau_s: 80.0,
            vertical_gm_sigma_m: 3.0,
            vertical_gm_tau_s: 100.0,
            horizontal_white_sigma_m: 0.3,
            vertical_white_sigma_m: 0.6,
            velocity_sigma_mps: 0.05,
            lever_arm_body_m: config.lever_arm_body_m,
            start_utc: UtcDateTime {
                year: 2026,
                month: 6,
                day: 1,
                hour: 10,
                minute: 0,
                second: 0,
            },
            min_satellites: 7,
            max_satellites: 12,
            hdop_nominal: 0.9,
            geoid_separation_m: 47.0,
            baud: config.baud,
            min_course_speed_mps: 0.1,
        }
    }

    /// Time between fixes, s.
    pub fn period_s(&self) -> f64 {
        1.0 / f64::from(self.rate_hz)
    }

    /// Total σ of the reported position per horizontal axis, m (what GST reports for
    /// latitude and longitude).
    pub fn horizontal_sigma_m(&self) -> f64 {
        self.horizontal_gm_sigma_m
            .hypot(self.horizontal_white_sigma_m)
    }

    /// Total σ of the reported height, m (GST's altitude sigma).
    pub fn vertical_sigma_m(&self) -> f64 {
        self.vertical_gm_sigma_m.hypot(self.vertical_white_sigma_m)
    }

    /// Checks every value, and that one epoch's sentences fit in the period at the baud rate.
    pub fn validate(&self) -> Result<(), GnssParamsError> {
        let ranges: [(&'static str, f64, f64, f64); 15] = [
            ("rate_hz", f64::from(self.rate_hz), 1.0, 10.0),
            ("latency_s", self.latency_s, 0.0, 1.0),
            (
                "latency_jitter_s",
                self.latency_jitter_s,
                0.0,
                self.latency_s,
            ),
            (
                "horizontal_gm_sigma_m",
                self.horizontal_gm_sigma_m,
                0.0,
                100.0,
            ),
            ("horizontal_gm_tau_s", self.horizontal_gm_tau_s, 1e-3, 1e6),
            ("vertical_gm_sigma_m", self.vertical_gm_sigma_m, 0.0, 100.0),
            ("vertical_gm_tau_s", self.vertical_gm_tau_s, 1e-3, 1e6),
            (
                "horizontal_white_sigma_m",
                self.horizontal_white_sigma_m,
                0.0,
                100.0,
            ),
            (
                "vertical_white_sigma_m",
                self.vertical_white_sigma_m,
                0.0,
                100.0,
            ),
            ("velocity_sigma_mps", self.velocity_sigma_mps, 0.0, 10.0),
            (
                "hdop_nominal",
                self.hdop_nominal,
                HDOP_RANGE.0,
                HDOP_RANGE.1,
            ),
            ("geoid_separation_m", self.geoid_separation_m, -150.0, 150.0),
            ("baud", f64::from(self.baud), 4800.0, 115_200.0),
            ("min_course_speed_mps", self.min_course_speed_mps, 0.0, 5.0),
            (
                "lever_arm_body_m",
                max_abs(self.lever_arm_body_m),
                0.0,
                20.0,
            ),
        ];
        for (name, value, min, max) in ranges {
            if !(min..=max).contains(&value) {
                return Err(GnssParamsError::OutOfRange {
                    name,
                    value,
                    min,
                    max,
                });
            }
        }
        if !matches!(self.talker, Talker::Gp | Talker::Gn) {
            return Err(GnssParamsError::Talker(self.talker.as_str()));
        }
        if self.sentences.is_empty() {
            return Err(GnssParamsError::NoSentences);
        }
        if self.start_utc.split().is_none() {
            return Err(GnssParamsError::StartUtc(self.start_utc));
        }
        let satellites_ok = 4 <= self.min_satellites
            && self.min_satellites <= self.max_satellites
            && usize::from(self.max_satellites) <= PrnList::CAPACITY;
        if !satellites_ok {
            return Err(GnssParamsError::Satellites {
                min: self.min_satellites,
                max: self.max_satellites,
            });
        }
        let bytes = self.worst_case_epoch_bytes();
        let needed_s = self.transmission_s(bytes) + 2.0 * self.latency_jitter_s;
        if needed_s > self.period_s() {
            return Err(GnssParamsError::LinkTooSlow {
                bytes,
                baud: self.baud,
                needed_s,
                period_s: self.period_s(),
            });
        }
        Ok(())
    }

    /// Time `bytes` take on the line, s.
    fn transmission_s(&self, bytes: usize) -> f64 {
        bytes as f64 * LINE_BITS_PER_BYTE as f64 / f64::from(self.baud)
    }

    /// Bytes of one epoch's sentences at their longest: a fix with every field at its widest,
    /// for altitudes within ±10 km and speeds below 100 m/s (beyond those a line is a few
    /// bytes longer and the burst simply takes longer; bytes never overlap on the line).
    fn worst_case_epoch_bytes(&self) -> usize {
        // The widest HDOP field (two integer digits) and the largest GST residual (smallest
        // HDOP) do not come together; each sentence is measured with both.
        let reports = [HDOP_RANGE.0, HDOP_RANGE.1 - 0.01].map(|hdop| Report {
            time: UtcTime::new(23, 59, 59, 999_000_000),
            date: Date::new(2000, 12, 31),
            fix: Some(FixReport {
                position: LatLon::from_deg(-89.999_999, -179.999_999),
                altitude_msl_m: -9_999.999,
                speed_mps: 99.999,
                course_deg: Some(359.99),
                sigma_h_m: self.horizontal_sigma_m(),
                sigma_v_m: self.vertical_sigma_m(),
            }),
            dops: Dops {
                hdop,
                vdop: NO_FIX_DOP,
                pdop: NO_FIX_DOP,
            },
            prns: PrnList::from_slice(&[10; PrnList::CAPACITY]).unwrap_or_default(),
        });
        SENTENCE_ORDER
            .into_iter()
            .filter(|&kind| self.sentences.contains(kind))
            .map(|kind| {
                reports
                    .iter()
                    .map(|report| {
                        let sentence = report.sentence(kind, self.talker, self.geoid_separation_m);
                        // An unwritable worst case counts as long as a line can be.
                        format_sentence(&sentence)
                            .map_or(ins_nmea::MAX_LINE_LEN + 2, |line| line.as_bytes().len())
                    })
                    .max()
                    .unwrap_or(0)
            })
            .sum()
    }
}

/// The largest magnitude of the components (NaN if any is NaN, so range checks fail).
fn max_abs(v: [f64; 3]) -> f64 {
    v.into_iter().fold(0.0, |max, x| {
        if x.is_nan() || max.is_nan() {
            f64::NAN
        } else {
            max.max(x.abs())
        }
    })
}

/// Why [`GnssParams`] cannot make a receiver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GnssParamsError {
    /// A value outside its range (or not finite).
    #[error("gnss {name}: must be between {min} and {max}, got {value}")]
    OutOfRange {
        /// The parameter's name (for the lever arm: its largest component's magnitude).
        name: &'static str,
        /// The value given.
        value: f64,
        /// Smallest value allowed.
        min: f64,
        /// Largest value allowed.
        max: f64,
    },
    /// A talker other than GP or GN.
    #[error("gnss talker {0}: the receiver model sends GP or GN")]
    Talker(&'static str),
    /// No sentence enabled.
    #[error("gnss sentences: none selected; choose at least one of GGA, RMC, VTG, GSA, GST")]
    NoSentences,
    /// A start date or time that does not exist or lies outside 1980 to 2079.
    #[error(
        "gnss start_utc {0}: not a valid UTC date and time (years 1980 to 2079, no leap second)"
    )]
    StartUtc(UtcDateTime),
    /// Satellite counts out of order or range.
    #[error(
        "gnss satellites: need 4 <= min_satellites <= max_satellites <= 12, got {min} and {max}"
    )]
    Satellites {
        /// `min_satellites` given.
        min: u8,
        /// `max_satellites` given.
        max: u8,
    },
    /// One epoch's sentences do not fit in the period at this baud rate.
    #[error(
        "gnss link too slow: up to {bytes} bytes per epoch at {baud} baud take {needed_s:.3} s \
         with the latency jitter, more than the {period_s:.3} s between fixes; raise the baud \
         rate, lower rate_hz or send fewer sentences"
    )]
    LinkTooSlow {
        /// Longest epoch, bytes.
        bytes: usize,
        /// Line rate, baud.
        baud: u32,
        /// Transmission time plus twice the jitter, s.
        needed_s: f64,
        /// Time between fixes, s.
        period_s: f64,
    },
    /// The fault plan is not valid.
    #[error("gnss NMEA fault plan: {0}")]
    FaultPlan(#[source] FaultSpecError),
}

/// Why an epoch could not be produced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EpochError {
    /// The truth given is not at the epoch's time of validity ([`GnssReceiver::next_epoch_s`]).
    #[error("truth at t = {got_s} s given for the GNSS epoch at t = {expected_s} s")]
    TimeMismatch {
        /// The epoch's time of validity, s.
        expected_s: f64,
        /// The truth's time, s.
        got_s: f64,
    },
    /// A truth value that is not finite, or a zero attitude quaternion.
    #[error("truth state has an invalid {0}")]
    BadTruth(&'static str),
    /// A sentence could not be written (values far outside any land vehicle's).
    #[error("GNSS {kind} could not be written: {source}")]
    Format {
        /// The sentence.
        kind: SentenceKind,
        /// Why.
        #[source]
        source: FormatError,
    },
}

/// Bytes the receiver puts on its line at one time: one line (a sentence, spoiled or not, or a
/// line a fault added) or the remains of a truncated one.
#[derive(Clone, Copy)]
pub struct GnssChunk {
    /// True time at which the first byte's start bit begins, s.
    pub t_start_s: f64,
    /// True time at which the last byte's stop bit ends, s (`t_start_s` + 10 bits per byte
    /// at the baud rate): when the bytes are all at the host's port.
    pub t_end_s: f64,
    /// The sentence this line is or was made from; `None` for a line a fault added.
    pub sentence: Option<SentenceKind>,
    /// The fault in these bytes, if any.
    pub fault: Option<NmeaFault>,
    bytes: [u8; CHUNK_CAPACITY],
    len: usize,
}

impl GnssChunk {
    /// The bytes, exactly as sent.
    pub fn as_bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or_default()
    }
}

impl fmt::Debug for GnssChunk {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GnssChunk")
            .field("t_start_s", &self.t_start_s)
            .field("t_end_s", &self.t_end_s)
            .field("sentence", &self.sentence)
            .field("fault", &self.fault)
            .field("bytes", &String::from_utf8_lossy(self.as_bytes()))
            .finish()
    }
}

/// The truth about one fix, for evaluation: what the receiver reported and how wrong it was.
/// Errors are reported minus true, before the rounding of the NMEA fields (≤ 2 mm, 1 mm,
/// 0.001 kn).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssFixTruth {
    /// True time of validity of the fix, s.
    pub t_valid_s: f64,
    /// UTC time of validity, as sent.
    pub utc_time: UtcTime,
    /// UTC date, as sent (`None` only beyond 2079).
    pub utc_date: Option<Date>,
    /// Whether the receiver had a fix (false in an outage: the sentences say no fix).
    pub fix_valid: bool,
    /// True geodetic latitude of the antenna (WGS-84), rad.
    pub antenna_lat_rad: f64,
    /// True longitude of the antenna, rad.
    pub antenna_lon_rad: f64,
    /// True ellipsoidal height of the antenna, m.
    pub antenna_height_m: f64,
    /// True velocity of the antenna relative to the Earth, NED, m/s.
    pub antenna_vel_ned_mps: [f64; 3],
    /// Reported minus true antenna position, NED, m: Gauss–Markov + white + multipath. Also
    /// kept during an outage (what the receiver would have said).
    pub position_error_ned_m: [f64; 3],
    /// The multipath part of `position_error_ned_m`, NED, m.
    pub multipath_ned_m: [f64; 3],
    /// Reported minus true antenna velocity, NED, m/s.
    pub velocity_error_ned_mps: [f64; 3],
    /// Satellites used (0 in an outage).
    pub satellites_used: u8,
    /// HDOP sent.
    pub hdop: f64,
    /// σ of the position per horizontal axis that GST reports, m.
    pub horizontal_sigma_m: f64,
    /// σ of the height that GST reports, m.
    pub vertical_sigma_m: f64,
}

/// First-order Gauss–Markov (exponentially correlated) process in discrete time:
/// x_{k+1} = e^{−Δt/τ}·x_k + σ·√(1 − e^{−2Δt/τ})·w_k, w_k ~ N(0, 1), stationary variance σ²
/// (Brown & Hwang, *Introduction to Random Signals and Applied Kalman Filtering*: the
/// first-order Gauss–Markov process sampled at Δt).
#[derive(Debug, Clone, Copy)]
struct GaussMarkov {
    phi: f64,
    drive_sigma: f64,
    value: f64,
}

impl GaussMarkov {
    /// A process started from its stationary distribution (`w0` ~ N(0, 1)).
    fn new(sigma: f64, tau_s: f64, dt_s: f64, w0: f64) -> Self {
        let phi = (-dt_s / tau_s).exp();
        Self {
            phi,
            drive_sigma: sigma * (1.0 - phi * phi).max(0.0).sqrt(),
            value: sigma * w0,
        }
    }

    fn step(&mut self, w: f64) -> f64 {
        self.value = self.phi * self.value + self.drive_sigma * w;
        self.value
    }
}

/// DOPs of one epoch.
#[derive(Debug, Clone, Copy)]
struct Dops {
    hdop: f64,
    vdop: f64,
    pdop: f64,
}

/// The satellites used: a count that changes now and then between the configured limits
/// (satellites rise and set), their PRNs, and DOPs that follow the count.
#[derive(Debug, Clone)]
struct Constellation {
    prns: [u16; PrnList::CAPACITY],
    count: u8,
    min: u8,
    max: u8,
    change_probability: f64,
    hdop_nominal: f64,
    wobble: GaussMarkov,
}

impl Constellation {
    fn new(params: &GnssParams, rng: &mut ChaCha8Rng) -> Self {
        let mut constellation = Self {
            prns: [0; PrnList::CAPACITY],
            count: 0,
            min: params.min_satellites,
            max: params.max_satellites,
            change_probability: params.period_s() / SATELLITE_CHANGE_MEAN_S,
            hdop_nominal: params.hdop_nominal,
            wobble: GaussMarkov::new(
                DOP_WOBBLE.0,
                DOP_WOBBLE.1,
                params.period_s(),
                rng.sample(StandardNormal),
            ),
        };
        for _ in 0..params.min_satellites.midpoint(params.max_satellites) {
            constellation.add(rng);
        }
        constellation
    }

    /// One epoch on: maybe a satellite more or less, and the DOPs.
    fn step(&mut self, rng: &mut ChaCha8Rng) -> Dops {
        let [change, up]: [f64; 2] = rng.random();
        let wobble = self.wobble.step(rng.sample(StandardNormal));
        if change < self.change_probability {
            if (up < 0.5 && self.count < self.max) || self.count <= self.min {
                self.add(rng);
            } else {
                self.remove(rng);
            }
        }
        let satellites = f64::from(self.count.max(1));
        let hdop = (self.hdop_nominal * (NOMINAL_SATELLITES / satellites).sqrt() * wobble.exp())
            .clamp(HDOP_RANGE.0, HDOP_RANGE.1);
        let vdop = VDOP_PER_HDOP * hdop;
        Dops {
            hdop,
            vdop,
            pdop: hdop.hypot(vdop),
        }
    }

    /// Adds a PRN not in use, keeping the list sorted.
    fn add(&mut self, rng: &mut ChaCha8Rng) {
        let used = self.prns.get(..usize::from(self.count)).unwrap_or_default();
        let free = GPS_PRNS.saturating_sub(u16::from(self.count));
        if free == 0 || usize::from(self.count) >= PrnList::CAPACITY {
            return;
        }
        let pick = rng.random_range(0..free);
        let Some(prn) = (1..=GPS_PRNS)
            .filter(|prn| !used.contains(prn))
            .nth(usize::from(pick))
        else {
            return;
        };
        let at = used.partition_point(|&p| p < prn);
        let end = usize::from(self.count);
        if let Some(tail) = self.prns.get_mut(at..=end) {
            tail.rotate_right(1);
            tail[0] = prn;
            self.count += 1;
        }
    }

    /// Drops one PRN.
    fn remove(&mut self, rng: &mut ChaCha8Rng) {
        if self.count == 0 {
            return;
        }
        let at = usize::from(rng.random_range(0..self.count));
        if let Some(tail) = self.prns.get_mut(at..usize::from(self.count)) {
            tail.rotate_left(1);
            self.count -= 1;
        }
    }

    fn prn_list(&self) -> PrnList {
        PrnList::from_slice(self.prns.get(..usize::from(self.count)).unwrap_or_default())
            .unwrap_or_default()
    }
}

/// What a fix reports when there is one.
#[derive(Debug, Clone, Copy)]
struct FixReport {
    position: Option<LatLon>,
    altitude_msl_m: f64,
    speed_mps: f64,
    course_deg: Option<f64>,
    sigma_h_m: f64,
    sigma_v_m: f64,
}

/// Everything the sentences of one epoch say.
#[derive(Debug, Clone, Copy)]
struct Report {
    time: Option<UtcTime>,
    date: Option<Date>,
    /// `None` in an outage.
    fix: Option<FixReport>,
    dops: Dops,
    prns: PrnList,
}

impl Report {
    /// The sentence of type `kind`, as a receiver writes it with and without a fix (u-blox
    /// style: without a fix, empty fields, quality 0, status V, mode N, fix type 1).
    fn sentence(&self, kind: SentenceKind, talker: Talker, geoid_separation_m: f64) -> Sentence {
        let fix = self.fix.as_ref();
        let mode = Some(if fix.is_some() {
            PosMode::Autonomous
        } else {
            PosMode::NoFix
        });
        let data = match kind {
            SentenceKind::Gga => SentenceData::Gga(Gga {
                time: self.time,
                position: fix.and_then(|f| f.position),
                quality: if fix.is_some() {
                    FixQuality::Gps
                } else {
                    FixQuality::Invalid
                },
                satellites_used: Some(if fix.is_some() {
                    u8::try_from(self.prns.as_slice().len()).unwrap_or(0)
                } else {
                    0
                }),
                hdop: Some(fix.map_or(NO_FIX_DOP, |_| self.dops.hdop)),
                altitude_msl_m: fix.map(|f| f.altitude_msl_m),
                geoid_separation_m: fix.map(|_| geoid_separation_m),
                dgps_age_s: None,
                dgps_station_id: None,
            }),
            SentenceKind::Rmc => SentenceData::Rmc(Rmc {
                time: self.time,
                status: if fix.is_some() {
                    RmcStatus::Valid
                } else {
                    RmcStatus::Warning
                },
                position: fix.and_then(|f| f.position),
                speed_mps: fix.map(|f| f.speed_mps),
                course_true_deg: fix.and_then(|f| f.course_deg),
                date: self.date,
                magnetic_variation_deg: None,
                mode,
            }),
            SentenceKind::Vtg => SentenceData::Vtg(Vtg {
                course_true_deg: fix.and_then(|f| f.course_deg),
                course_magnetic_deg: None,
                speed_mps: fix.map(|f| f.speed_mps),
                mode,
            }),
            SentenceKind::Gsa => SentenceData::Gsa(Gsa {
                selection: GsaSelection::Automatic,
                fix: if fix.is_some() {
                    GsaFix::Fix3d
                } else {
                    GsaFix::NoFix
                },
                prns: if fix.is_some() {
                    self.prns
                } else {
                    PrnList::default()
                },
                pdop: Some(fix.map_or(NO_FIX_DOP, |_| self.dops.pdop)),
                hdop: Some(fix.map_or(NO_FIX_DOP, |_| self.dops.hdop)),
                vdop: Some(fix.map_or(NO_FIX_DOP, |_| self.dops.vdop)),
                system_id: None,
            }),
            SentenceKind::Gst => SentenceData::Gst(Gst {
                time: self.time,
                // The residual RMS is the range error σ_UERE that gives the 2-D σ through the
                // HDOP: σ_h,2D = HDOP · σ_UERE.
                rms_residual_m: fix
                    .map(|f| f.sigma_h_m * core::f64::consts::SQRT_2 / self.dops.hdop),
                semi_major_sigma_m: fix.map(|f| f.sigma_h_m),
                semi_minor_sigma_m: fix.map(|f| f.sigma_h_m),
                semi_major_orientation_deg: fix.map(|_| 0.0),
                lat_sigma_m: fix.map(|f| f.sigma_h_m),
                lon_sigma_m: fix.map(|f| f.sigma_h_m),
                alt_sigma_m: fix.map(|f| f.sigma_v_m),
            }),
        };
        Sentence { talker, data }
    }
}

/// The simulated receiver. Call [`GnssReceiver::epoch`] with the truth at
/// [`GnssReceiver::next_epoch_s`], again and again.
#[derive(Debug, Clone)]
pub struct GnssReceiver {
    params: GnssParams,
    rng: ChaCha8Rng,
    /// Index of the next epoch; its time of validity is `index / rate_hz`.
    epoch_index: u64,
    start_nanos_of_day: u64,
    /// The date of day number `day_index` after the start date.
    date: Option<Date>,
    day_index: u64,
    position_error: [GaussMarkov; 3],
    constellation: Constellation,
    /// When the line is free again, true time, s.
    line_free_at_s: f64,
    injector: NmeaFaultInjector,
}

impl GnssReceiver {
    /// A receiver without NMEA faults.
    pub fn new(params: GnssParams, seed: u64) -> Result<Self, GnssParamsError> {
        Self::with_faults(params, NmeaFaultPlan::NONE, seed)
    }

    /// A receiver whose stream is spoiled by `faults` (its own generator, also from `seed`).
    pub fn with_faults(
        params: GnssParams,
        faults: NmeaFaultPlan,
        seed: u64,
    ) -> Result<Self, GnssParamsError> {
        params.validate()?;
        let injector = NmeaFaultInjector::new(faults, seed).map_err(GnssParamsError::FaultPlan)?;
        let (start_date, start_nanos_of_day) = params
            .start_utc
            .split()
            .ok_or(GnssParamsError::StartUtc(params.start_utc))?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ RECEIVER_STREAM);
        let dt_s = params.period_s();
        let [w_n, w_e, w_d]: [f64; 3] = [
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        ];
        let position_error = [
            GaussMarkov::new(
                params.horizontal_gm_sigma_m,
                params.horizontal_gm_tau_s,
                dt_s,
                w_n,
            ),
            GaussMarkov::new(
                params.horizontal_gm_sigma_m,
                params.horizontal_gm_tau_s,
                dt_s,
                w_e,
            ),
            GaussMarkov::new(
                params.vertical_gm_sigma_m,
                params.vertical_gm_tau_s,
                dt_s,
                w_d,
            ),
        ];
        let constellation = Constellation::new(&params, &mut rng);
        Ok(Self {
            params,
            rng,
            epoch_index: 0,
            start_nanos_of_day,
            date: Some(start_date),
            day_index: 0,
            position_error,
            constellation,
            line_free_at_s: f64::NEG_INFINITY,
            injector,
        })
    }

    /// The parameters in force.
    pub const fn params(&self) -> &GnssParams {
        &self.params
    }

    /// True time of validity of the next fix, s: the epoch index over the rate (0, 1/rate,
    /// 2/rate, ...).
    pub fn next_epoch_s(&self) -> f64 {
        self.epoch_index as f64 / f64::from(self.params.rate_hz)
    }

    /// What an [`ins_nmea::NmeaReader`] fed every byte sent so far counts, exactly.
    pub const fn expected_counters(&self) -> &NmeaCounters {
        self.injector.expected_counters()
    }

    /// Bytes such a reader holds in an unfinished line ([`ins_nmea::NmeaReader::pending_len`]).
    pub const fn expected_pending_len(&self) -> usize {
        self.injector.expected_pending_len()
    }

    /// NMEA faults sent so far, by kind.
    pub const fn injected_faults(&self) -> &NmeaFaultCounts {
        self.injector.injected()
    }

    /// Every epoch due at or before `t_s`, in order: advances `trajectory` to each fix's time
    /// of validity, runs [`GnssReceiver::epoch`] (its sentences into `chunks`, cleared first)
    /// and hands the fix to `each`.
    pub fn epochs_until(
        &mut self,
        t_s: f64,
        trajectory: &mut crate::trajectory::Trajectory,
        chunks: &mut Vec<GnssChunk>,
        mut each: impl FnMut(&GnssFixTruth) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        while self.next_epoch_s() <= t_s {
            let epoch_s = self.next_epoch_s();
            let truth = trajectory.advance_to(epoch_s);
            chunks.clear();
            let fix = self
                .epoch(&truth, chunks)
                .map_err(|e| anyhow::anyhow!("GNSS epoch at {epoch_s} s: {e}"))?;
            each(&fix)?;
        }
        Ok(())
    }

    /// Produces the fix valid at `truth.t_s`, which must be [`GnssReceiver::next_epoch_s`]
    /// (within 1 µs): appends its chunks to `out`, in the order and at the times they go out
    /// on the line, and returns the truth about the fix.
    ///
    /// On [`EpochError::TimeMismatch`] or [`EpochError::BadTruth`] nothing changes and the
    /// epoch can be given again; on [`EpochError::Format`] the epoch is spent and nothing is
    /// sent for it.
    pub fn epoch(
        &mut self,
        truth: &TruthState,
        out: &mut Vec<GnssChunk>,
    ) -> Result<GnssFixTruth, EpochError> {
        let t_valid_s = self.next_epoch_s();
        let on_time = (truth.t_s - t_valid_s).abs() <= EPOCH_TIME_TOLERANCE_S;
        if !on_time {
            return Err(EpochError::TimeMismatch {
                expected_s: t_valid_s,
                got_s: truth.t_s,
            });
        }
        let antenna = Antenna::from_truth(truth, self.params.lever_arm_body_m)?;
        let (utc_time, utc_date) = self.utc_of_epoch();
        self.epoch_index += 1;

        // The same draws every epoch, outage or not, whatever the sentences: the noise of a
        // run does not depend on them.
        let p = &self.params;
        let rng = &mut self.rng;
        let gm = [0, 1, 2].map(|axis| self.position_error[axis].step(rng.sample(StandardNormal)));
        let white_sigma = [
            p.horizontal_white_sigma_m,
            p.horizontal_white_sigma_m,
            p.vertical_white_sigma_m,
        ];
        let white = white_sigma.map(|sigma| sigma * rng.sample::<f64, _>(StandardNormal));
        let velocity_noise =
            [(); 3].map(|()| p.velocity_sigma_mps * rng.sample::<f64, _>(StandardNormal));
        let jitter_s = p.latency_jitter_s * (2.0 * rng.random::<f64>() - 1.0);
        let dops = self.constellation.step(rng);

        let multipath = truth.multipath_ned_m;
        let position_error_ned_m = [0, 1, 2].map(|i| gm[i] + white[i] + multipath[i]);
        let velocity_ned_mps = [0, 1, 2].map(|i| antenna.vel_ned_mps[i] + velocity_noise[i]);
        let (reported_lat_rad, reported_lon_rad, reported_height_m) =
            antenna.offset_by(position_error_ned_m);
        let speed_mps = velocity_ned_mps[0].hypot(velocity_ned_mps[1]);
        let course_deg = (speed_mps >= p.min_course_speed_mps).then(|| {
            velocity_ned_mps[1]
                .atan2(velocity_ned_mps[0])
                .to_degrees()
                .rem_euclid(360.0)
        });
        let fix = truth.gnss_visible.then(|| FixReport {
            position: LatLon::from_deg(
                reported_lat_rad.to_degrees().clamp(-90.0, 90.0),
                wrap_deg(reported_lon_rad.to_degrees()),
            ),
            altitude_msl_m: reported_height_m - p.geoid_separation_m,
            speed_mps,
            course_deg,
            sigma_h_m: p.horizontal_sigma_m(),
            sigma_v_m: p.vertical_sigma_m(),
        });
        let report = Report {
            time: Some(utc_time),
            date: utc_date,
            fix,
            dops,
            prns: self.constellation.prn_list(),
        };

        let mut lines: [Option<(SentenceKind, NmeaLine)>; SENTENCE_ORDER.len()] =
            [None; SENTENCE_ORDER.len()];
        for (slot, kind) in lines.iter_mut().zip(SENTENCE_ORDER) {
            if p.sentences.contains(kind) {
                let sentence = report.sentence(kind, p.talker, p.geoid_separation_m);
                let line = format_sentence(&sentence)
                    .map_err(|source| EpochError::Format { kind, source })?;
                *slot = Some((kind, line));
            }
        }

        let t_first_s = t_valid_s + p.latency_s + jitter_s;
        let (horizontal_sigma_m, vertical_sigma_m) = (p.horizontal_sigma_m(), p.vertical_sigma_m());
        self.send_burst(t_first_s, &lines, out);

        Ok(GnssFixTruth {
            t_valid_s,
            utc_time,
            utc_date,
            fix_valid: truth.gnss_visible,
            antenna_lat_rad: antenna.lat_rad,
            antenna_lon_rad: antenna.lon_rad,
            antenna_height_m: antenna.height_m,
            antenna_vel_ned_mps: antenna.vel_ned_mps,
            position_error_ned_m,
            multipath_ned_m: multipath,
            velocity_error_ned_mps: velocity_noise,
            satellites_used: if truth.gnss_visible {
                self.constellation.count
            } else {
                0
            },
            hdop: if truth.gnss_visible {
                dops.hdop
            } else {
                NO_FIX_DOP
            },
            horizontal_sigma_m,
            vertical_sigma_m,
        })
    }

    /// Sends one epoch's lines through the fault injector as one burst: the first byte at
    /// `t_first_s`, the rest back to back at the baud rate. The line is never driven twice at
    /// once, even if a burst (with lines the faults added) overruns into the next epoch's.
    fn send_burst(
        &mut self,
        t_first_s: f64,
        lines: &[Option<(SentenceKind, NmeaLine)>],
        out: &mut Vec<GnssChunk>,
    ) {
        let bit_s = 1.0 / f64::from(self.params.baud);
        let mut cursor_s = t_first_s.max(self.line_free_at_s);
        for (kind, line) in lines.iter().flatten() {
            self.injector.process(*kind, line, |bytes, fault| {
                let mut chunk = GnssChunk {
                    t_start_s: cursor_s,
                    t_end_s: cursor_s,
                    sentence: (!is_added(fault)).then_some(*kind),
                    fault,
                    bytes: [0; CHUNK_CAPACITY],
                    len: 0,
                };
                // Every piece fits: sentences are at most 130 bytes, fault lines at most
                // MAX_FAULT_LINE_LEN.
                if let Some(slot) = chunk.bytes.get_mut(..bytes.len()) {
                    slot.copy_from_slice(bytes);
                    chunk.len = bytes.len();
                }
                cursor_s += (chunk.len as u64 * LINE_BITS_PER_BYTE) as f64 * bit_s;
                chunk.t_end_s = cursor_s;
                out.push(chunk);
            });
        }
        self.line_free_at_s = cursor_s;
    }

    /// UTC time and date of the next epoch, moving the date on at midnight.
    fn utc_of_epoch(&mut self) -> (UtcTime, Option<Date>) {
        // Integer nanoseconds, so that fix times stay exact over any run length.
        let since_start_ns = u128::from(self.epoch_index) * u128::from(NANOS_PER_S)
            / u128::from(self.params.rate_hz);
        let total_ns = since_start_ns + u128::from(self.start_nanos_of_day);
        let day = u64::try_from(total_ns / u128::from(NANOS_PER_DAY)).unwrap_or(u64::MAX);
        let nanos_of_day = u64::try_from(total_ns % u128::from(NANOS_PER_DAY)).unwrap_or(0);
        while self.day_index < day {
            self.day_index += 1;
            self.date = self.date.and_then(next_day);
        }
        // Below a day's nanoseconds, so always a time of day.
        let time = UtcTime::from_nanos_of_day(nanos_of_day).unwrap_or(MIDNIGHT);
        (time, self.date)
    }
}

/// 00:00:00 UTC.
#[allow(
    clippy::panic,
    reason = "evaluated at compile time: a wrong constant fails the build"
)]
const MIDNIGHT: UtcTime = match UtcTime::new(0, 0, 0, 0) {
    Some(time) => time,
    None => panic!("midnight is a valid time of day"),
};

/// Whether a fault adds a line of its own rather than spoiling a sentence.
fn is_added(fault: Option<NmeaFault>) -> bool {
    matches!(
        fault,
        Some(NmeaFault::Garbage | NmeaFault::Unsupported | NmeaFault::Overlong)
    )
}

/// The day after `date`, or `None` after 2079-12-31.
fn next_day(date: Date) -> Option<Date> {
    let (y, m, d) = (date.year(), date.month(), date.day());
    Date::new(y, m, d + 1)
        .or_else(|| Date::new(y, m + 1, 1))
        .or_else(|| Date::new(y + 1, 1, 1))
}

/// An angle in degrees wrapped to −180 to 180.
fn wrap_deg(deg: f64) -> f64 {
    let wrapped = (deg + 180.0).rem_euclid(360.0) - 180.0;
    wrapped.clamp(-180.0, 180.0)
}

/// The antenna's true position and velocity.
#[derive(Debug, Clone, Copy)]
struct Antenna {
    lat_rad: f64,
    lon_rad: f64,
    height_m: f64,
    vel_ned_mps: [f64; 3],
    /// Meridian and transverse radii of curvature at the IMU, m.
    radii_m: (f64, f64),
}

impl Antenna {
    /// Lever arm l (body FRD) from the IMU to the antenna:
    /// r_a = r_b + C_b^n·l, v_a = v_b + C_b^n·(ω_eb^b × l) with ω_eb^b = ω_ib^b − C_n^b·ω_ie^n
    /// (Groves, 2nd ed., the lever-arm transformation of INS/GNSS integration). The Earth rate
    /// is taken out exactly; the transport rate needs no term in an Earth-referenced velocity.
    /// The NED offset becomes latitude and longitude through the radii of curvature at the
    /// IMU; the curvature over a lever arm of at most 20 m is below 0.1 mm.
    fn from_truth(truth: &TruthState, lever_arm_body_m: [f64; 3]) -> Result<Self, EpochError> {
        let finite = |values: &[f64]| values.iter().all(|v| v.is_finite());
        if !finite(&[truth.lat_rad, truth.lon_rad, truth.height_m]) {
            return Err(EpochError::BadTruth("position"));
        }
        if !finite(&truth.vel_ned_mps) {
            return Err(EpochError::BadTruth("velocity"));
        }
        if !finite(&truth.rate_body_radps) {
            return Err(EpochError::BadTruth("angular rate"));
        }
        if !finite(&truth.multipath_ned_m) {
            return Err(EpochError::BadTruth("multipath offset"));
        }
        let [w, x, y, z] = truth.q_nav_from_body;
        let q = Quaternion::new(w, x, y, z);
        let usable = finite(&truth.q_nav_from_body) && q.norm() > 1e-9;
        if !usable {
            return Err(EpochError::BadTruth("attitude quaternion"));
        }
        let nav_from_body = UnitQuaternion::from_quaternion(q);
        let lever_body = Vector3::from(lever_arm_body_m);
        let lever_ned = nav_from_body * lever_body;
        let earth_rate_ned = Vector3::from(earth_rate_ned_radps(truth.lat_rad));
        let rate_eb_body =
            Vector3::from(truth.rate_body_radps) - nav_from_body.inverse() * earth_rate_ned;
        let vel_ned =
            Vector3::from(truth.vel_ned_mps) + nav_from_body * rate_eb_body.cross(&lever_body);
        let radii_m = (
            meridian_radius_m(truth.lat_rad),
            transverse_radius_m(truth.lat_rad),
        );
        let imu = Self {
            lat_rad: truth.lat_rad,
            lon_rad: truth.lon_rad,
            height_m: truth.height_m,
            vel_ned_mps: vel_ned.into(),
            radii_m,
        };
        let (lat_rad, lon_rad, height_m) = imu.offset_by(lever_ned.into());
        Ok(Self {
            lat_rad,
            lon_rad,
            height_m,
            ..imu
        })
    }

    /// The position `offset_ned_m` away, for offsets small against the Earth's radius:
    /// δL = δN/(R_N + h), δλ = δE/((R_E + h)·cos L), δh = −δD (Groves, 2nd ed., eq. 2.111
    /// integrated over a small step).
    fn offset_by(&self, offset_ned_m: [f64; 3]) -> (f64, f64, f64) {
        let (r_n, r_e) = self.radii_m;
        let [north, east, down] = offset_ned_m;
        let cos_lat = self.lat_rad.cos().abs().max(1e-9);
        (
            self.lat_rad + north / (r_n + self.height_m),
            self.lon_rad + east / ((r_e + self.height_m) * cos_lat),
            self.height_m - down,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_day_rolls_months_years_and_leap_days() {
        let day = |y, m, d| Date::new(y, m, d).unwrap();
        assert_eq!(next_day(day(2026, 6, 1)), Some(day(2026, 6, 2)));
        assert_eq!(next_day(day(2026, 6, 30)), Some(day(2026, 7, 1)));
        assert_eq!(next_day(day(2026, 12, 31)), Some(day(2027, 1, 1)));
        assert_eq!(next_day(day(2028, 2, 28)), Some(day(2028, 2, 29)));
        assert_eq!(next_day(day(2027, 2, 28)), Some(day(2027, 3, 1)));
        assert_eq!(next_day(day(2079, 12, 31)), None);
    }

    #[test]
    fn gauss_markov_is_stationary() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut gm = GaussMarkov::new(2.0, 10.0, 1.0, rng.sample(StandardNormal));
        let n = 200_000;
        let var = (0..n)
            .map(|_| gm.step(rng.sample(StandardNormal)).powi(2))
            .sum::<f64>()
            / f64::from(n);
        assert!((var.sqrt() - 2.0).abs() < 0.1, "σ = {}", var.sqrt());
    }

    #[test]
    fn constellation_stays_sorted_unique_and_in_range() {
        let params = GnssParams {
            min_satellites: 4,
            max_satellites: 12,
            ..GnssParams::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut c = Constellation::new(&params, &mut rng);
        let mut counts = std::collections::BTreeSet::new();
        for _ in 0..20_000 {
            let dops = c.step(&mut rng);
            assert!((HDOP_RANGE.0..=HDOP_RANGE.1).contains(&dops.hdop));
            let prns = c.prn_list();
            let list = prns.as_slice();
            assert!((4..=12).contains(&list.len()));
            assert!(list.windows(2).all(|w| w[0] < w[1]), "{list:?}");
            assert!(list.iter().all(|&p| (1..=32).contains(&p)));
            counts.insert(list.len());
        }
        assert!(counts.len() >= 5, "satellite count varies: {counts:?}");
    }

    #[test]
    fn wraps_longitudes() {
        assert_eq!(wrap_deg(181.0), -179.0);
        assert_eq!(wrap_deg(-181.0), 179.0);
        assert_eq!(wrap_deg(12.5), 12.5);
    }
}
