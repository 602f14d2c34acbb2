//! NMEA 0183 output of the fused solution, for gpsd and every program that speaks NMEA: one
//! epoch is GGA, GST, RMC, VTG and HDT. GGA, GST, RMC and VTG are written by
//! `ins_nmea::format` (which checks each line by parsing it back); HDT, which `ins_nmea` does
//! not read, is written and read here.
//!
//! What is written (see `docs/publisher.md`):
//! - GGA quality 1 (GNSS) while GNSS aids the solution, 6 (estimated) when dead reckoning
//!   (`NAV_STATUS_DEAD_RECKONING`, no GNSS aiding, or `dead_reckoning_s` over a limit), 0 with
//!   empty position when there is no position or the pose is stale. RMC and VTG say the same
//!   with their mode letter (A, E, N) and RMC status (A, or V when invalid).
//! - Altitude above the geoid is the ellipsoidal height less the installation's geoid
//!   separation ([`NmeaOptions::geoid_separation_m`], `--geoid-separation-m`), written in the
//!   separation field: `altitude + separation` is always the height the estimator estimated.
//!   The estimator has no geoid model; with the default 0 the altitude is the ellipsoidal
//!   height.
//! - The error estimate: GST carries the north, east and down sigmas of the position (and the
//!   error ellipse: the larger of the two as semi-major axis, north or east), and GGA's HDOP
//!   is chosen so that gpsd's `eph` (HDOP × [`GPSD_UERE_M`]) is the 95 % horizontal radius
//!   ([`horizontal_95_m`]). GGA's satellite count is a nominal [`NOMINAL_SATELLITES_USED`]
//!   while GNSS aids the solution and 0 otherwise: the solution does not carry the receiver's
//!   count, and gpsd needs a count or an HDOP for a 3D fix.
//! - Course over ground from the NED velocity, left empty below [`MIN_COURSE_SPEED_MPS`]
//!   where it is noise; HDT is the yaw, empty until the heading is initialised.
//! - Time and date from `utc_unix_ns`, empty without `NAV_STATUS_UTC_VALID`.

use core::fmt::Write;

use ins_messages::{
    NAV_STATUS_DEAD_RECKONING, NAV_STATUS_GNSS_AIDED, NAV_STATUS_HEADING_VALID,
    NAV_STATUS_POSITION_VALID, NAV_STATUS_UTC_VALID, NavSolution,
};
use ins_nmea::format::{FormatError, NmeaLine, format_sentence};
use ins_nmea::{
    Date, FixQuality, Gga, Gst, LatLon, PosMode, Rmc, RmcStatus, Sentence, SentenceData, Talker,
    UtcTime, Vtg, checksum,
};
use thiserror::Error;

/// Default age of the last GNSS update beyond which the output says dead reckoning, s.
pub const DEFAULT_DEAD_RECKONING_AFTER_S: f64 = 3.0;

/// Below this horizontal speed the course over ground is left empty, m/s.
pub const MIN_COURSE_SPEED_MPS: f64 = 0.2;

/// gpsd's user equivalent range error for a fix without DGPS, m (95 %; `P_UERE_NO_DGPS` of
/// gpsd 3.22): gpsd reports `eph = HDOP × 19 m` for an NMEA receiver.
pub const GPSD_UERE_M: f64 = 19.0;

/// GGA's satellite count while GNSS aids the solution (nominal: the solution does not carry
/// the receiver's count).
pub const NOMINAL_SATELLITES_USED: u8 = 12;

/// Radius of the 95 % circle of a circular two-dimensional normal distribution, in sigmas:
/// `sqrt(−2 ln 0.05)` (the χ² distribution with 2 degrees of freedom).
const HORIZONTAL_95_PER_SIGMA: f64 = 2.447_746_830_680_816;

/// The HDOP written stays in [0.01, 99.99] (two decimals, never 0 with a fix).
const HDOP_RANGE: (f64, f64) = (0.01, 99.99);

/// Talker of every sentence written: `GN`, a combined solution (the parsers of gpsd and of
/// `ins_nmea` accept it).
pub const TALKER: Talker = Talker::Gn;

const NANOS_PER_DAY: i64 = 86_400 * 1_000_000_000;

/// How the solution is classed for the NMEA fix fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixKind {
    /// No usable position (none yet, or stale).
    Invalid,
    /// Dead reckoning: inertial only for too long.
    Estimated,
    /// GNSS-aided.
    Gnss,
}

/// Choices of the NMEA output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmeaOptions {
    /// Age of the last GNSS update beyond which the fix is called dead reckoning, s.
    pub dead_reckoning_after_s: f64,
    /// Height of the geoid above the WGS-84 ellipsoid where the vehicle drives, m (GGA's
    /// altitude is the ellipsoidal height less this; 0: the ellipsoidal height).
    pub geoid_separation_m: f64,
}

impl Default for NmeaOptions {
    fn default() -> Self {
        Self {
            dead_reckoning_after_s: DEFAULT_DEAD_RECKONING_AFTER_S,
            geoid_separation_m: 0.0,
        }
    }
}

/// The 95 % horizontal radius of the solution, m: [`HORIZONTAL_95_PER_SIGMA`] times the RMS of
/// the north and east sigmas (exact for equal sigmas).
pub fn horizontal_95_m(nav: &NavSolution) -> f64 {
    let [var_n, var_e, _] = nav.pos_ned_var_m2;
    HORIZONTAL_95_PER_SIGMA * (0.5 * (var_n.max(0.0) + var_e.max(0.0))).sqrt()
}

/// GGA's HDOP for the solution: gpsd's `eph` is then [`horizontal_95_m`] (to 0.01 × 19 m).
pub fn hdop_for_gpsd(nav: &NavSolution) -> f64 {
    let hdop = horizontal_95_m(nav) / GPSD_UERE_M;
    if hdop.is_finite() {
        hdop.clamp(HDOP_RANGE.0, HDOP_RANGE.1)
    } else {
        HDOP_RANGE.1
    }
}

/// GST for the solution: the position sigmas north, east, down and the error ellipse (axes
/// along north and east: the solution carries no north-east correlation); all empty without
/// a position.
fn gst_of(nav: &NavSolution, time: Option<UtcTime>, has_position: bool) -> Gst {
    let [sn, se, sd] = nav.pos_ned_var_m2.map(|v| v.max(0.0).sqrt());
    let (major, minor, orientation) = if sn >= se {
        (sn, se, 0.0)
    } else {
        (se, sn, 90.0)
    };
    let given = |v: f64| (has_position && v.is_finite()).then_some(v);
    Gst {
        time,
        rms_residual_m: None,
        semi_major_sigma_m: given(major),
        semi_minor_sigma_m: given(minor),
        semi_major_orientation_deg: given(orientation),
        lat_sigma_m: given(sn),
        lon_sigma_m: given(se),
        alt_sigma_m: given(sd),
    }
}

/// Classes a (validated) solution; `stale` when the estimator has stopped publishing.
pub fn fix_kind(nav: &NavSolution, stale: bool, options: &NmeaOptions) -> FixKind {
    if stale || !nav.header.has(NAV_STATUS_POSITION_VALID) {
        FixKind::Invalid
    } else if nav.header.has(NAV_STATUS_DEAD_RECKONING)
        || !nav.header.has(NAV_STATUS_GNSS_AIDED)
        || nav.dead_reckoning_s > options.dead_reckoning_after_s
    {
        FixKind::Estimated
    } else {
        FixKind::Gnss
    }
}

/// Why an epoch could not be written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum NmeaOutError {
    /// `ins_nmea` refused a sentence (a value out of its range).
    #[error("cannot write the NMEA sentence: {0}")]
    Format(#[from] FormatError),
}

/// A written HDT line: `$GNHDT,ddd.dd,T*hh` and CR LF.
#[derive(Clone, Copy)]
pub struct HdtLine {
    buf: [u8; HDT_CAPACITY],
    len: usize,
}

/// `$GNHDT,` + `359.99` + `,T*hh\r\n`, with room to spare.
const HDT_CAPACITY: usize = 32;

impl HdtLine {
    /// The bytes to send, CR LF included.
    pub fn as_bytes(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or_default()
    }
}

impl core::fmt::Debug for HdtLine {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_tuple("HdtLine")
            .field(&String::from_utf8_lossy(self.as_bytes()))
            .finish()
    }
}

struct HdtWriter<'a>(&'a mut HdtLine);

impl Write for HdtWriter<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.0.len.checked_add(s.len()).ok_or(core::fmt::Error)?;
        let slot = self
            .0
            .buf
            .get_mut(self.0.len..end)
            .ok_or(core::fmt::Error)?;
        slot.copy_from_slice(s.as_bytes());
        self.0.len = end;
        Ok(())
    }
}

/// Writes HDT with `heading_deg` (true, degrees; normalised into [0, 360), 2 decimals), or
/// an empty heading for `None` or a value that is not finite.
pub fn format_hdt(heading_deg: Option<f64>) -> HdtLine {
    let mut line = HdtLine {
        buf: [0; HDT_CAPACITY],
        len: 0,
    };
    let heading = heading_deg.filter(|h| h.is_finite()).map(|h| {
        // Rounded first, so that 359.996 is written as 0.00, not 360.00.
        let centi = (h * 100.0).round().rem_euclid(36_000.0);
        centi / 100.0
    });
    let talker = TALKER.as_str();
    // The text is at most 24 bytes, so the writes cannot fail.
    let mut w = HdtWriter(&mut line);
    let _ = match heading {
        Some(h) => write!(w, "${talker}HDT,{h:.2},T"),
        None => write!(w, "${talker}HDT,,T"),
    };
    let sum = checksum(line.buf.get(1..line.len).unwrap_or_default());
    let _ = write!(HdtWriter(&mut line), "*{sum:02X}\r\n");
    line
}

/// Why a line is not a valid HDT sentence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum HdtParseError {
    /// Not `$`, two talker letters, `HDT`.
    #[error("not an HDT sentence")]
    NotHdt,
    /// No `*hh` or it does not match.
    #[error("missing or wrong checksum")]
    Checksum,
    /// Fields other than `heading,T`, or a heading outside [0, 360).
    #[error("malformed HDT fields")]
    Malformed,
}

/// Reads an HDT line (CR LF optional): the true heading in degrees, `None` when empty.
pub fn parse_hdt(line: &[u8]) -> Result<Option<f64>, HdtParseError> {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    let rest = line.strip_prefix(b"$").ok_or(HdtParseError::NotHdt)?;
    let star = rest
        .iter()
        .rposition(|&b| b == b'*')
        .ok_or(HdtParseError::Checksum)?;
    let (body, sum_text) = rest.split_at(star);
    let sum_text = sum_text.get(1..).unwrap_or_default();
    let sum = core::str::from_utf8(sum_text)
        .ok()
        .filter(|t| t.len() == 2)
        .and_then(|t| u8::from_str_radix(t, 16).ok())
        .ok_or(HdtParseError::Checksum)?;
    if sum != checksum(body) {
        return Err(HdtParseError::Checksum);
    }
    let address = body.get(..5).ok_or(HdtParseError::NotHdt)?;
    let is_hdt =
        address.iter().take(2).all(u8::is_ascii_uppercase) && address.get(2..) == Some(b"HDT");
    if !is_hdt {
        return Err(HdtParseError::NotHdt);
    }
    let fields = body.get(5..).ok_or(HdtParseError::NotHdt)?;
    let fields = fields.strip_prefix(b",").ok_or(HdtParseError::Malformed)?;
    let heading = fields.strip_suffix(b",T").ok_or(HdtParseError::Malformed)?;
    if heading.is_empty() {
        return Ok(None);
    }
    let valid_chars = heading.iter().all(|b| b.is_ascii_digit() || *b == b'.');
    let value = core::str::from_utf8(heading)
        .ok()
        .filter(|_| valid_chars)
        .and_then(|t| t.parse::<f64>().ok())
        .filter(|h| (0.0..360.0).contains(h))
        .ok_or(HdtParseError::Malformed)?;
    Ok(Some(value))
}

/// One epoch of NMEA output.
#[derive(Debug, Clone, Copy)]
pub struct NmeaEpoch {
    /// GGA: position, quality, satellites, HDOP, altitude, geoid separation.
    pub gga: NmeaLine,
    /// GST: position sigmas and error ellipse.
    pub gst: NmeaLine,
    /// RMC: time, status, position, speed, course, date, mode.
    pub rmc: NmeaLine,
    /// VTG: course and speed.
    pub vtg: NmeaLine,
    /// HDT: heading.
    pub hdt: HdtLine,
}

impl NmeaEpoch {
    /// The five lines in the order sent.
    pub fn lines(&self) -> [&[u8]; 5] {
        [
            self.gga.as_bytes(),
            self.gst.as_bytes(),
            self.rmc.as_bytes(),
            self.vtg.as_bytes(),
            self.hdt.as_bytes(),
        ]
    }
}

/// UTC time of day and date of `utc_unix_ns` (ns since 1970, leap seconds not counted).
pub fn utc_time_and_date(utc_unix_ns: i64) -> Option<(UtcTime, Date)> {
    let days = utc_unix_ns.div_euclid(NANOS_PER_DAY);
    let nanos_of_day = u64::try_from(utc_unix_ns.rem_euclid(NANOS_PER_DAY)).ok()?;
    let time = UtcTime::from_nanos_of_day(nanos_of_day)?;
    // Civil date from days since 1970-01-01 (H. Hinnant, "chrono-compatible low-level date
    // algorithms", civil_from_days).
    let z = days.checked_add(719_468)?;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe.checked_add(era.checked_mul(400)?)? + i64::from(month <= 2);
    let date = Date::new(
        u16::try_from(year).ok()?,
        u8::try_from(month).ok()?,
        u8::try_from(day).ok()?,
    )?;
    Some((time, date))
}

/// Heading in [0, 360) degrees from an angle in radians (clockwise from north).
fn heading_deg(angle_rad: f64) -> f64 {
    angle_rad.to_degrees().rem_euclid(360.0)
}

/// The epoch for a validated solution. `stale`: the estimator stopped publishing, so no
/// position is claimed.
pub fn nmea_epoch(
    nav: &NavSolution,
    stale: bool,
    options: &NmeaOptions,
) -> Result<NmeaEpoch, NmeaOutError> {
    let kind = fix_kind(nav, stale, options);
    let utc = nav
        .header
        .has(NAV_STATUS_UTC_VALID)
        .then(|| utc_time_and_date(nav.utc_unix_ns))
        .flatten();
    let position = match kind {
        FixKind::Invalid => None,
        _ => LatLon::from_deg(nav.lat_rad.to_degrees(), nav.lon_rad.to_degrees()),
    };
    let (quality, mode, status) = match kind {
        FixKind::Invalid => (FixQuality::Invalid, PosMode::NoFix, RmcStatus::Warning),
        FixKind::Estimated => (FixQuality::Estimated, PosMode::Estimated, RmcStatus::Valid),
        FixKind::Gnss => (FixQuality::Gps, PosMode::Autonomous, RmcStatus::Valid),
    };
    let [vn, ve, _] = nav.vel_ned_mps;
    let speed_mps = (kind != FixKind::Invalid).then(|| vn.hypot(ve));
    let course_true_deg = speed_mps
        .filter(|s| *s >= MIN_COURSE_SPEED_MPS)
        .map(|_| heading_deg(ve.atan2(vn)));
    let has_height = kind != FixKind::Invalid;
    let separation_m = options.geoid_separation_m;
    let gga = Gga {
        time: utc.map(|(t, _)| t),
        position,
        quality,
        satellites_used: Some(if kind == FixKind::Gnss {
            NOMINAL_SATELLITES_USED
        } else {
            0
        }),
        hdop: has_height.then(|| hdop_for_gpsd(nav)),
        altitude_msl_m: has_height.then_some(nav.height_m - separation_m),
        geoid_separation_m: has_height.then_some(separation_m),
        dgps_age_s: None,
        dgps_station_id: None,
    };
    let gst = gst_of(nav, utc.map(|(t, _)| t), has_height);
    let rmc = Rmc {
        time: utc.map(|(t, _)| t),
        status,
        position,
        speed_mps,
        course_true_deg,
        date: utc.map(|(_, d)| d),
        magnetic_variation_deg: None,
        mode: Some(mode),
    };
    let vtg = Vtg {
        course_true_deg,
        course_magnetic_deg: None,
        speed_mps,
        mode: Some(mode),
    };
    let heading =
        (!stale && nav.header.has(NAV_STATUS_HEADING_VALID)).then(|| heading_deg(nav.yaw_rad));
    let line = |data| {
        format_sentence(&Sentence {
            talker: TALKER,
            data,
        })
    };
    Ok(NmeaEpoch {
        gga: line(SentenceData::Gga(gga))?,
        gst: line(SentenceData::Gst(gst))?,
        rmc: line(SentenceData::Rmc(rmc))?,
        vtg: line(SentenceData::Vtg(vtg))?,
        hdt: format_hdt(heading),
    })
}

#[cfg(test)]
mod tests {
    use ins_messages::{MESSAGE_KIND_NAV_SOLUTION, MessageHeader};
    use ins_nmea::parse_sentence;
    use proptest::prelude::*;

    use super::*;

    fn nav(status: u32) -> NavSolution {
        NavSolution {
            header: MessageHeader {
                status,
                ..MessageHeader::new(MESSAGE_KIND_NAV_SOLUTION)
            },
            lat_rad: 48.1_f64.to_radians(),
            lon_rad: (-11.5_f64).to_radians(),
            height_m: 512.25,
            vel_ned_mps: [3.0, 4.0, 0.1],
            yaw_rad: (-90.0_f64).to_radians(),
            q_nav_from_body: [1.0, 0.0, 0.0, 0.0],
            channel_count: 1,
            // 2026-12-14T04:42:01.5Z
            utc_unix_ns: 1_797_223_321_500_000_000,
            ..NavSolution::default()
        }
    }

    const AIDED: u32 = NAV_STATUS_POSITION_VALID
        | NAV_STATUS_GNSS_AIDED
        | NAV_STATUS_HEADING_VALID
        | NAV_STATUS_UTC_VALID;

    fn parsed(line: &NmeaLine) -> SentenceData {
        parse_sentence(line.as_bytes()).unwrap().data
    }

    #[test]
    fn an_aided_solution_reads_back() {
        let epoch = nmea_epoch(&nav(AIDED), false, &NmeaOptions::default()).unwrap();
        let SentenceData::Gga(gga) = parsed(&epoch.gga) else {
            panic!("not GGA")
        };
        assert_eq!(gga.quality, FixQuality::Gps);
        let p = gga.position.unwrap();
        assert!((p.lat_deg() - 48.1).abs() < 1e-7 && (p.lon_deg() + 11.5).abs() < 1e-7);
        assert_eq!(gga.altitude_msl_m, Some(512.25));
        assert_eq!(gga.time, UtcTime::new(4, 42, 1, 500_000_000));
        let SentenceData::Rmc(rmc) = parsed(&epoch.rmc) else {
            panic!("not RMC")
        };
        assert_eq!(rmc.status, RmcStatus::Valid);
        assert_eq!(rmc.mode, Some(PosMode::Autonomous));
        assert_eq!(rmc.date, Date::new(2026, 12, 14));
        assert!((rmc.speed_mps.unwrap() - 5.0).abs() < 1e-3);
        // atan2(4, 3) = 53.13°
        assert!((rmc.course_true_deg.unwrap() - 53.13).abs() < 0.006);
        let SentenceData::Vtg(vtg) = parsed(&epoch.vtg) else {
            panic!("not VTG")
        };
        assert_eq!(vtg.mode, Some(PosMode::Autonomous));
        assert_eq!(parse_hdt(epoch.hdt.as_bytes()), Ok(Some(270.0)));
    }

    #[test]
    fn gga_and_gst_carry_the_error_estimate_and_the_geoid() {
        let mut n = nav(AIDED);
        n.pos_ned_var_m2 = [4.0, 9.0, 16.0];
        let options = NmeaOptions {
            geoid_separation_m: 47.5,
            ..NmeaOptions::default()
        };
        let epoch = nmea_epoch(&n, false, &options).unwrap();
        let SentenceData::Gga(gga) = parsed(&epoch.gga) else {
            panic!("not GGA")
        };
        assert_eq!(gga.satellites_used, Some(NOMINAL_SATELLITES_USED));
        assert_eq!(gga.altitude_msl_m, Some(512.25 - 47.5));
        assert_eq!(gga.geoid_separation_m, Some(47.5));
        // 95 % radius: sqrt(-2 ln 0.05) · sqrt((4 + 9) / 2) = 6.2406 m; / 19 m = 0.328.
        let radius = (-2.0 * 0.05_f64.ln()).sqrt() * 6.5_f64.sqrt();
        assert!((horizontal_95_m(&n) - radius).abs() < 1e-12);
        assert_eq!(gga.hdop, Some(0.33));
        let SentenceData::Gst(gst) = parsed(&epoch.gst) else {
            panic!("not GST")
        };
        assert_eq!(gst.time, gga.time);
        assert_eq!(
            (gst.lat_sigma_m, gst.lon_sigma_m, gst.alt_sigma_m),
            (Some(2.0), Some(3.0), Some(4.0))
        );
        assert_eq!(
            (
                gst.semi_major_sigma_m,
                gst.semi_minor_sigma_m,
                gst.semi_major_orientation_deg
            ),
            (Some(3.0), Some(2.0), Some(90.0)),
            "east is the larger axis"
        );
        assert_eq!(gst.rms_residual_m, None);
        // A tiny or a huge sigma stays a valid HDOP.
        n.pos_ned_var_m2 = [1e-8, 1e-8, 1e-8];
        assert_eq!(hdop_for_gpsd(&n), 0.01);
        n.pos_ned_var_m2 = [1e12, 1e12, 1e12];
        assert_eq!(hdop_for_gpsd(&n), 99.99);
        // Dead reckoning: no satellite; no position: no sigma.
        let dr = nmea_epoch(&nav(AIDED | NAV_STATUS_DEAD_RECKONING), false, &options).unwrap();
        let SentenceData::Gga(gga) = parsed(&dr.gga) else {
            panic!("not GGA")
        };
        assert_eq!(gga.satellites_used, Some(0));
        let none = nmea_epoch(&nav(0), false, &options).unwrap();
        let SentenceData::Gst(gst) = parsed(&none.gst) else {
            panic!("not GST")
        };
        assert_eq!((gst.lat_sigma_m, gst.semi_major_sigma_m), (None, None));
        let SentenceData::Gga(gga) = parsed(&none.gga) else {
            panic!("not GGA")
        };
        assert_eq!((gga.hdop, gga.altitude_msl_m), (None, None));
    }

    #[test]
    fn dead_reckoning_is_quality_6_and_mode_e() {
        let options = NmeaOptions::default();
        let by_bit = nav(AIDED | NAV_STATUS_DEAD_RECKONING);
        let mut by_age = nav(AIDED);
        by_age.dead_reckoning_s = options.dead_reckoning_after_s + 0.1;
        let unaided = nav(AIDED & !NAV_STATUS_GNSS_AIDED);
        for n in [by_bit, by_age, unaided] {
            let epoch = nmea_epoch(&n, false, &options).unwrap();
            let SentenceData::Gga(gga) = parsed(&epoch.gga) else {
                panic!("not GGA")
            };
            assert_eq!(gga.quality, FixQuality::Estimated);
            assert!(gga.position.is_some());
            let SentenceData::Rmc(rmc) = parsed(&epoch.rmc) else {
                panic!("not RMC")
            };
            assert_eq!(rmc.mode, Some(PosMode::Estimated));
            assert_eq!(rmc.status, RmcStatus::Valid);
        }
    }

    #[test]
    fn stale_or_no_position_claims_nothing() {
        for (n, stale) in [(nav(AIDED), true), (nav(0), false)] {
            let epoch = nmea_epoch(&n, stale, &NmeaOptions::default()).unwrap();
            let SentenceData::Gga(gga) = parsed(&epoch.gga) else {
                panic!("not GGA")
            };
            assert_eq!(gga.quality, FixQuality::Invalid);
            assert_eq!(gga.position, None);
            let SentenceData::Rmc(rmc) = parsed(&epoch.rmc) else {
                panic!("not RMC")
            };
            assert_eq!(rmc.status, RmcStatus::Warning);
            assert_eq!(rmc.mode, Some(PosMode::NoFix));
            assert_eq!(parse_hdt(epoch.hdt.as_bytes()), Ok(None));
        }
    }

    #[test]
    fn writes_hdt_exactly() {
        let line = format_hdt(Some(-0.5));
        let text = String::from_utf8(line.as_bytes().to_vec()).unwrap();
        let body = "GNHDT,359.50,T";
        let sum = body.bytes().fold(0_u8, |a, b| a ^ b);
        assert_eq!(text, format!("${body}*{sum:02X}\r\n"));
        assert_eq!(
            String::from_utf8(format_hdt(Some(359.996)).as_bytes().to_vec()).unwrap(),
            format!(
                "$GNHDT,0.00,T*{:02X}\r\n",
                "GNHDT,0.00,T".bytes().fold(0_u8, |a, b| a ^ b)
            )
        );
        assert_eq!(parse_hdt(b"$GNHDT,10.0,T*00"), Err(HdtParseError::Checksum));
        let sum = "GNHDX,,T".bytes().fold(0_u8, |a, b| a ^ b);
        let not_hdt = format!("$GNHDX,,T*{sum:02X}");
        assert_eq!(parse_hdt(not_hdt.as_bytes()), Err(HdtParseError::NotHdt));
        let sum = "GNHDT,400.00,T".bytes().fold(0_u8, |a, b| a ^ b);
        let out_of_range = format!("$GNHDT,400.00,T*{sum:02X}");
        assert_eq!(
            parse_hdt(out_of_range.as_bytes()),
            Err(HdtParseError::Malformed)
        );
    }

    #[test]
    fn utc_dates_over_leap_days_and_before_1970() {
        let day = NANOS_PER_DAY;
        assert_eq!(utc_time_and_date(0).map(|x| x.1), Date::new(1970, 1, 1));
        // 2024-02-29 is day 19782.
        assert_eq!(
            utc_time_and_date(19_782 * day).map(|x| x.1),
            Date::new(2024, 2, 29)
        );
        assert_eq!(utc_time_and_date(-1).map(|x| x.1), Date::new(1969, 12, 31));
        assert_eq!(utc_time_and_date(i64::MIN), None);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn hdt_reads_back(heading in -1000.0_f64..1000.0) {
            let value = parse_hdt(format_hdt(Some(heading)).as_bytes()).unwrap().unwrap();
            let expected = heading.rem_euclid(360.0);
            let diff = (value - expected).abs();
            prop_assert!(diff <= 0.005 + 1e-9 || (360.0 - diff) <= 0.005 + 1e-9);
        }

        #[test]
        fn hdt_parser_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..64)) {
            let _ = parse_hdt(&bytes);
        }

        /// Any valid solution gives an epoch that `ins_nmea` reads back, with the position
        /// to its resolution.
        #[test]
        fn every_valid_solution_reads_back(
            lat_deg in -90.0_f64..=90.0,
            lon_deg in -180.0_f64..=180.0,
            height_m in -500.0_f64..10_000.0,
            vn in -80.0_f64..80.0,
            ve in -80.0_f64..80.0,
            yaw_deg in -180.0_f64..=180.0,
            utc_s in 0_i64..4_000_000_000,
            status in 0_u32..256,
            dr_s in 0.0_f64..100.0,
            var_m2 in proptest::array::uniform3(0.0_f64..1e7),
        ) {
            let mut n = nav(status);
            n.lat_rad = lat_deg.to_radians();
            n.lon_rad = lon_deg.to_radians();
            n.height_m = height_m;
            n.vel_ned_mps = [vn, ve, 0.0];
            n.yaw_rad = yaw_deg.to_radians();
            n.utc_unix_ns = utc_s * 1_000_000_000;
            n.dead_reckoning_s = dr_s;
            n.pos_ned_var_m2 = var_m2;
            let epoch = nmea_epoch(&n, false, &NmeaOptions::default()).unwrap();
            for line in [&epoch.gga, &epoch.gst, &epoch.rmc, &epoch.vtg] {
                prop_assert!(parse_sentence(line.as_bytes()).is_ok());
            }
            prop_assert!(parse_hdt(epoch.hdt.as_bytes()).is_ok());
            if let SentenceData::Gga(gga) = parsed(&epoch.gga) {
                if let Some(p) = gga.position {
                    prop_assert!((p.lat_deg() - lat_deg).abs() < 1e-7);
                    prop_assert!((p.lon_deg() - lon_deg).abs() < 1e-7 || (p.lon_deg().abs() - 180.0).abs() < 1e-7);
                } else {
                    prop_assert_eq!(gga.quality, FixQuality::Invalid);
                }
            }
        }
    }
}
