//! GNSS fixes from a local gpsd: its JSON protocol (`?WATCH={"enable":true,"json":true}`),
//! one report per line. TPV reports become [`GnssFix`]es; SKY reports give the DOPs and the
//! satellites used to the TPVs that follow within [`SKY_VALID_NS`]. Everything else
//! (VERSION, DEVICES, WATCH, ...) is counted and skipped.
//!
//! Lines are collected in a fixed buffer of [`MAX_LINE_BYTES`]; a longer line is discarded
//! and counted, never grown into. Every fix is checked with `GnssFix::validate` before it
//! goes out; a report with out-of-range content is counted as malformed.

use core::f64::consts::TAU;

use ins_messages::{
    FIX_QUALITY_DGPS, FIX_QUALITY_ESTIMATED, FIX_QUALITY_GPS, FIX_QUALITY_INVALID,
    FIX_QUALITY_RTK_FIXED, FIX_QUALITY_RTK_FLOAT, FIX_QUALITY_SIMULATION, FIX_TYPE_2D, FIX_TYPE_3D,
    FIX_TYPE_NONE, FIX_TYPE_UNKNOWN, GNSS_VALID_COURSE, GNSS_VALID_HDOP,
    GNSS_VALID_HEIGHT_ELLIPSOID, GNSS_VALID_HEIGHT_MSL, GNSS_VALID_PDOP_VDOP, GNSS_VALID_POSITION,
    GNSS_VALID_SIGMAS, GNSS_VALID_SPEED, GNSS_VALID_UTC_DATE, GNSS_VALID_UTC_TIME,
    GNSS_VALID_VELOCITY_NED, GnssFix,
};
use serde::Deserialize;

use crate::gnss_fix::days_from_ymd;

/// Longest report line kept, bytes: a SKY report with 40 satellites is about 4 KiB.
pub const MAX_LINE_BYTES: usize = 16 * 1024;
/// A SKY report's DOPs apply to TPV reports that come within this time of it, host ns.
pub const SKY_VALID_NS: u64 = 5_000_000_000;
/// What gpsd is asked for on connecting.
pub const WATCH_COMMAND: &[u8] = b"?WATCH={\"enable\":true,\"json\":true}\n";
/// gpsd's error estimates are 95 % bounds; one standard deviation of a normal error per axis
/// is this much smaller.
const SIGMA_PER_95_PERCENT: f64 = 1.0 / 1.96;
/// Heights outside this range, m, are not a land vehicle's (as for NMEA).
const HEIGHT_RANGE_M: (f64, f64) = (-1_000.0, 20_000.0);
/// Largest plausible speed, m/s (as for NMEA).
const MAX_SPEED_MPS: f64 = 515.0;
/// Largest plausible DOP or error estimate.
const MAX_DOP: f64 = 1_000.0;
const MAX_ERROR_M: f64 = 100_000.0;

/// What the gpsd reader has seen, laid out for the health message's NMEA counters (see
/// [`GpsdCounters::as_nmea`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GpsdCounters {
    /// Bytes received from gpsd.
    pub bytes_received: u64,
    /// Bytes of lines not used (overlong, malformed).
    pub bytes_discarded: u64,
    /// Lines received.
    pub lines: u64,
    /// TPV reports turned into fixes.
    pub tpv: u64,
    /// SKY reports used.
    pub sky: u64,
    /// Other report classes, skipped.
    pub other_classes: u64,
    /// Lines that are not a JSON object with a `class`, or whose content is out of range.
    pub malformed: u64,
    /// Lines longer than [`MAX_LINE_BYTES`].
    pub overlong_lines: u64,
}

impl GpsdCounters {
    /// In the layout of the health message: TPV counts as `gga`, SKY as `gsa`, other classes
    /// as `unsupported_sentence`.
    pub fn as_nmea(&self) -> ins_messages::NmeaCounters {
        ins_messages::NmeaCounters {
            bytes_received: self.bytes_received,
            bytes_discarded: self.bytes_discarded,
            lines: self.lines,
            gga: self.tpv,
            gsa: self.sky,
            malformed: self.malformed,
            unsupported_sentence: self.other_classes,
            overlong_lines: self.overlong_lines,
            ..ins_messages::NmeaCounters::default()
        }
    }
}

/// The fields of gpsd reports used here; all optional, unknown fields ignored.
#[derive(Debug, Deserialize)]
struct Report<'a> {
    class: &'a str,
    #[serde(borrow, default)]
    time: Option<&'a str>,
    #[serde(default)]
    mode: Option<u8>,
    #[serde(default)]
    status: Option<u8>,
    #[serde(default)]
    lat: Option<f64>,
    #[serde(default)]
    lon: Option<f64>,
    #[serde(default, rename = "altHAE")]
    alt_hae: Option<f64>,
    #[serde(default, rename = "altMSL")]
    alt_msl: Option<f64>,
    /// Before gpsd 3.20: MSL altitude.
    #[serde(default)]
    alt: Option<f64>,
    #[serde(default, rename = "geoidSep")]
    geoid_sep: Option<f64>,
    #[serde(default)]
    track: Option<f64>,
    #[serde(default)]
    speed: Option<f64>,
    #[serde(default, rename = "velN")]
    vel_n: Option<f64>,
    #[serde(default, rename = "velE")]
    vel_e: Option<f64>,
    #[serde(default, rename = "velD")]
    vel_d: Option<f64>,
    #[serde(default)]
    epx: Option<f64>,
    #[serde(default)]
    epy: Option<f64>,
    #[serde(default)]
    epv: Option<f64>,
    #[serde(default)]
    hdop: Option<f64>,
    #[serde(default)]
    pdop: Option<f64>,
    #[serde(default)]
    vdop: Option<f64>,
    #[serde(default, rename = "uSat")]
    used_satellites: Option<u32>,
}

/// DOPs and satellites of the last SKY report.
#[derive(Debug, Clone, Copy, Default)]
struct Sky {
    rx_ns: u64,
    hdop: Option<f64>,
    pdop: Option<f64>,
    vdop: Option<f64>,
    used: Option<u32>,
}

/// Turns gpsd's byte stream into fixes. Fixed-size line buffer; no state beyond the last SKY.
pub struct GpsdReader {
    latency_ns: u64,
    line: Box<[u8; MAX_LINE_BYTES]>,
    len: usize,
    overlong: bool,
    sky: Option<Sky>,
    counters: GpsdCounters,
}

impl core::fmt::Debug for GpsdReader {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("GpsdReader")
            .field("counters", &self.counters)
            .finish_non_exhaustive()
    }
}

impl GpsdReader {
    /// A reader for a receiver (behind gpsd) with `latency_ns` from a fix's time of validity
    /// to its report's arrival, host ns.
    pub fn new(latency_ns: u64) -> Self {
        Self {
            latency_ns,
            line: Box::new([0; MAX_LINE_BYTES]),
            len: 0,
            overlong: false,
            sky: None,
            counters: GpsdCounters::default(),
        }
    }

    /// What was seen so far.
    pub fn counters(&self) -> &GpsdCounters {
        &self.counters
    }

    /// The connection was lost: a partial line is dropped (counted as discarded bytes).
    pub fn reset_line(&mut self) {
        self.counters.bytes_discarded += self.len as u64;
        self.len = 0;
        self.overlong = false;
    }

    /// Bytes read at host time `rx_ns`; each TPV report completed goes to `emit` as a fix.
    pub fn push(&mut self, bytes: &[u8], rx_ns: u64, mut emit: impl FnMut(GnssFix)) {
        self.counters.bytes_received += bytes.len() as u64;
        for &byte in bytes {
            if byte == b'\n' {
                self.end_line(rx_ns, &mut emit);
                continue;
            }
            if self.overlong {
                self.counters.bytes_discarded += 1;
                continue;
            }
            match self.line.get_mut(self.len) {
                Some(slot) => {
                    *slot = byte;
                    self.len += 1;
                }
                None => {
                    self.overlong = true;
                    self.counters.overlong_lines += 1;
                    self.counters.bytes_discarded += self.len as u64 + 1;
                    self.len = 0;
                }
            }
        }
    }

    fn end_line(&mut self, rx_ns: u64, emit: &mut impl FnMut(GnssFix)) {
        let len = std::mem::take(&mut self.len);
        if std::mem::take(&mut self.overlong) {
            return;
        }
        let line = self.line.get(..len).unwrap_or_default();
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        if line.iter().all(u8::is_ascii_whitespace) {
            return;
        }
        self.counters.lines += 1;
        let Ok(report) = serde_json::from_slice::<Report<'_>>(line) else {
            self.counters.malformed += 1;
            self.counters.bytes_discarded += len as u64;
            return;
        };
        match report.class {
            "TPV" => match tpv_fix(&report, rx_ns, self.latency_ns, self.sky.as_ref()) {
                Some(fix) => {
                    self.counters.tpv += 1;
                    emit(fix);
                }
                None => {
                    self.counters.malformed += 1;
                    self.counters.bytes_discarded += len as u64;
                }
            },
            "SKY" => {
                self.counters.sky += 1;
                self.sky = Some(Sky {
                    rx_ns,
                    hdop: report.hdop,
                    pdop: report.pdop,
                    vdop: report.vdop,
                    used: report.used_satellites,
                });
            }
            _ => self.counters.other_classes += 1,
        }
    }
}

fn in_range(value: Option<f64>, min: f64, max: f64) -> Option<f64> {
    value.filter(|v| v.is_finite() && (min..=max).contains(v))
}

/// The fix of one TPV report received at `rx_ns`; `None` when its content is out of range
/// (a mode, status or time that gpsd never sends).
fn tpv_fix(r: &Report<'_>, rx_ns: u64, latency_ns: u64, sky: Option<&Sky>) -> Option<GnssFix> {
    let mut fix = GnssFix {
        host_receive_time_ns: rx_ns,
        ..GnssFix::default()
    };
    fix.header.host_time_ns = rx_ns.saturating_sub(latency_ns);
    let mut status = 0_u32;
    let mode = r.mode.unwrap_or(0);
    fix.fix_type = match mode {
        0 => FIX_TYPE_UNKNOWN,
        1 => FIX_TYPE_NONE,
        2 => FIX_TYPE_2D,
        3 => FIX_TYPE_3D,
        _ => return None,
    };
    let has_fix = mode >= 2;
    fix.fix_quality = match (has_fix, r.status.unwrap_or(1)) {
        (false, _) => FIX_QUALITY_INVALID,
        (true, 2) => FIX_QUALITY_DGPS,
        (true, 3) => FIX_QUALITY_RTK_FIXED,
        (true, 4) => FIX_QUALITY_RTK_FLOAT,
        (true, 5 | 6) => FIX_QUALITY_ESTIMATED,
        (true, 8) => FIX_QUALITY_SIMULATION,
        (true, 0 | 1 | 7) => FIX_QUALITY_GPS,
        (true, _) => return None,
    };
    if let Some(time) = r.time {
        let (unix_ns, tod_ns) = parse_iso8601_utc(time)?;
        fix.utc_unix_ns = unix_ns;
        fix.utc_time_of_day_ns = tod_ns;
        status |= GNSS_VALID_UTC_TIME | GNSS_VALID_UTC_DATE;
    }
    if has_fix {
        let lat = in_range(r.lat, -90.0, 90.0);
        let lon = in_range(r.lon, -180.0, 180.0);
        if let (Some(lat), Some(lon)) = (lat, lon) {
            fix.lat_rad = lat.to_radians();
            fix.lon_rad = lon.to_radians();
            status |= GNSS_VALID_POSITION;
        }
        let (lo, hi) = HEIGHT_RANGE_M;
        let msl = in_range(r.alt_msl.or(r.alt), lo, hi);
        let hae = in_range(r.alt_hae, lo - 200.0, hi + 200.0);
        let sep = in_range(r.geoid_sep, -200.0, 200.0);
        // A 2D fix's height is held, not measured.
        if mode == 3 {
            if let Some(msl) = msl {
                fix.height_msl_m = msl;
                status |= GNSS_VALID_HEIGHT_MSL;
            }
            let ellipsoid = match (hae, msl, sep) {
                (Some(hae), Some(msl), _) => Some((hae, hae - msl)),
                (Some(hae), None, Some(sep)) => Some((hae, sep)),
                (None, Some(msl), Some(sep)) => Some((msl + sep, sep)),
                _ => None,
            };
            if let Some((hae, sep)) = ellipsoid {
                fix.height_ellipsoid_m = hae;
                fix.geoid_separation_m = sep;
                status |= GNSS_VALID_HEIGHT_ELLIPSOID;
            }
        }
        if let Some(speed) = in_range(r.speed, 0.0, MAX_SPEED_MPS) {
            fix.speed_over_ground_mps = speed;
            status |= GNSS_VALID_SPEED;
        }
        if let Some(track) = in_range(r.track, 0.0, 360.0) {
            fix.course_over_ground_rad = track.to_radians().min(TAU);
            status |= GNSS_VALID_COURSE;
        }
        let v = MAX_SPEED_MPS;
        let vel = (
            in_range(r.vel_n, -v, v),
            in_range(r.vel_e, -v, v),
            in_range(r.vel_d, -v, v),
        );
        if let (Some(n), Some(e), Some(d)) = vel {
            fix.vel_ned_mps = [n, e, d];
            status |= GNSS_VALID_VELOCITY_NED;
        }
        let err = |x| in_range(x, 0.0, MAX_ERROR_M).map(|e| e * SIGMA_PER_95_PERCENT);
        if let (Some(n), Some(e), Some(d)) = (err(r.epy), err(r.epx), err(r.epv)) {
            fix.sigma_ned_m = [n, e, d];
            status |= GNSS_VALID_SIGMAS;
        }
    }
    if let Some(sky) = sky.filter(|s| rx_ns.saturating_sub(s.rx_ns) <= SKY_VALID_NS) {
        let dop = |x| in_range(x, 0.0, MAX_DOP).filter(|&d| !(has_fix && d == 0.0));
        if let Some(hdop) = dop(sky.hdop) {
            fix.hdop = hdop as f32;
            status |= GNSS_VALID_HDOP;
        }
        if let (Some(pdop), Some(vdop)) = (dop(sky.pdop), dop(sky.vdop)) {
            fix.pdop = pdop as f32;
            fix.vdop = vdop as f32;
            status |= GNSS_VALID_PDOP_VDOP;
        }
        fix.satellites_used = sky.used.map_or(0, |n| u8::try_from(n).unwrap_or(u8::MAX));
    }
    fix.header.status = status;
    fix.validate().ok()?;
    Some(fix)
}

/// `YYYY-MM-DDTHH:MM:SS[.fff…]Z` to (ns since 1970 UTC, ns since midnight); `None` for
/// anything else. A leap second (:60) counts as the first second of the next minute.
pub fn parse_iso8601_utc(text: &str) -> Option<(i64, u64)> {
    let b = text.as_bytes();
    let num = |range: core::ops::Range<usize>| -> Option<u32> {
        let digits = b.get(range)?;
        digits.iter().try_fold(0_u32, |acc, &d| {
            d.is_ascii_digit().then(|| acc * 10 + u32::from(d - b'0'))
        })
    };
    let sep = |i: usize, c: u8| b.get(i) == Some(&c);
    if !(sep(4, b'-') && sep(7, b'-') && sep(10, b'T') && sep(13, b':') && sep(16, b':')) {
        return None;
    }
    let (year, month, day) = (num(0..4)?, num(5..7)?, num(8..10)?);
    let (hour, minute, second) = (num(11..13)?, num(14..16)?, num(17..19)?);
    if !(1..=12).contains(&month) || !(1..=31).contains(&day) || hour > 23 || minute > 59 {
        return None;
    }
    if second > 60 {
        return None;
    }
    let rest = b.get(19..)?;
    let (fraction, tail) = match rest.strip_prefix(b".") {
        Some(frac) => {
            let digits = frac.iter().take_while(|d| d.is_ascii_digit()).count();
            if digits == 0 {
                return None;
            }
            (frac.get(..digits)?, frac.get(digits..)?)
        }
        None => (&[][..], rest),
    };
    if tail != b"Z" {
        return None;
    }
    let mut frac_ns = 0_u64;
    let mut scale = 100_000_000_u64;
    for &d in fraction.iter().take(9) {
        frac_ns += u64::from(d - b'0') * scale;
        scale /= 10;
    }
    let tod_ns = (u64::from(hour) * 3600 + u64::from(minute) * 60 + u64::from(second))
        * 1_000_000_000
        + frac_ns;
    let days = days_from_ymd(i64::from(year), i64::from(month), i64::from(day));
    let unix_ns = days
        .checked_mul(86_400_000_000_000)?
        .checked_add(i64::try_from(tod_ns).ok()?)?;
    Some((unix_ns, tod_ns))
}
