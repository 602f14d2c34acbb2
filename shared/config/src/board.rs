//! `[board]`: the DSP board's serial link, sample period, channel count and ADC.

use ins_wire::frame::{BOARD_INFO_LEN, SAMPLE_FIXED_LEN, frame_len};
use serde::{Deserialize, Serialize};

use crate::diagnostic::{Allowed, Report};

/// Bytes of a SAMPLE frame besides its codes (docs/protocol.md: 30 + 4·n).
pub const SAMPLE_FRAME_FIXED_BYTES: u64 = frame_len(SAMPLE_FIXED_LEN) as u64;
/// Bytes per channel code in a SAMPLE frame.
pub const SAMPLE_FRAME_BYTES_PER_CHANNEL: u64 = 4;
/// Bytes of a BOARD_INFO frame, sent once a second.
pub const BOARD_INFO_FRAME_BYTES: u64 = frame_len(BOARD_INFO_LEN) as u64;
/// Bits on the line per byte with 8N1 framing (start, 8 data, stop).
pub const LINE_BITS_PER_BYTE: u64 = 10;
/// Most channels a SAMPLE frame carries.
pub const MAX_CHANNELS: u8 = ins_wire::frame::MAX_CHANNELS as u8;
/// Link load (needed / available bit rate) above which a warning is given.
pub const LINK_LOAD_WARNING: f64 = 0.8;

const MIN_BAUD: u32 = 1_200;
const MAX_BAUD: u32 = 3_000_000;
const MIN_PERIOD_US: u32 = 1_000;
const MAX_PERIOD_US: u32 = 1_000_000;
const MAX_PATH_BYTES: usize = 4096;

fn default_baud() -> u32 {
    115_200
}

/// `[board]`: the acquisition board as the vehicle computer sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardConfig {
    /// Serial device of the board, e.g. `/dev/ttyUSB0`.
    pub port: String,
    /// Line rate in baud (bit/s), 8N1; 1200 to 3 000 000, default 115 200.
    #[serde(default = "default_baud")]
    pub baud: u32,
    /// Expected sample period in µs (62 500 for 16 Hz); 1000 to 1 000 000.
    pub period_us: u32,
    /// Channel count `n` of the SAMPLE frames, 1 to 16.
    pub channels: u8,
    /// The ADC's conversion, used until the first BOARD_INFO gives the board's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adc: Option<AdcConfig>,
}

/// `[board.adc]`: how codes map to volts (`volts = zero_volts + code · lsb_volts`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdcConfig {
    /// Resolution in bits, 1 to 31: codes run from 0 to 2^bits − 1.
    pub bits: u8,
    /// Volts per code, > 0 and at most 1.
    pub lsb_volts: f64,
    /// Volts at code 0, between −50 and 50.
    pub zero_volts: f64,
}

impl AdcConfig {
    /// Largest valid code, 2^bits − 1 (bits is at most 31 once validated).
    pub fn max_code(&self) -> u32 {
        1u32.checked_shl(u32::from(self.bits))
            .map_or(u32::MAX, |full| full.wrapping_sub(1))
    }

    /// Voltage of a code in V.
    pub fn volts_from_code(&self, code: i32) -> f64 {
        self.zero_volts + f64::from(code) * self.lsb_volts
    }

    /// Lowest and highest voltage the ADC converts, in V.
    pub fn input_range_v(&self) -> (f64, f64) {
        let top = self.zero_volts + f64::from(self.max_code()) * self.lsb_volts;
        (self.zero_volts.min(top), self.zero_volts.max(top))
    }

    /// Checks every key; returns whether all are valid.
    fn validate(&self, report: &mut Report) -> bool {
        let bits_ok = report.check_int("board.adc.bits", u64::from(self.bits), 1, 31);
        let lsb_ok = report.check(
            "board.adc.lsb_volts",
            self.lsb_volts,
            Allowed::PositiveUpTo(1.0),
        );
        let zero_ok = report.check(
            "board.adc.zero_volts",
            self.zero_volts,
            Allowed::Between(-50.0, 50.0),
        );
        bits_ok && lsb_ok && zero_ok
    }
}

/// Which parts of `[board]` are valid, so later checks neither rely on invalid values nor
/// repeat their errors.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoardChecks {
    /// `channels` is in range: channel indices can be checked against it.
    pub(crate) channels_ok: bool,
    /// `period_us` is in range: checks against the sample period make sense.
    pub(crate) period_ok: bool,
    /// `[board.adc]` is present and valid: offsets can be checked against its range.
    pub(crate) adc_ok: bool,
}

impl BoardConfig {
    /// Sample period in s.
    pub fn period_s(&self) -> f64 {
        f64::from(self.period_us) * 1e-6
    }

    /// Sample rate in Hz (the period is > 0 once validated).
    pub fn sample_rate_hz(&self) -> f64 {
        1e6 / f64::from(self.period_us.max(1))
    }

    /// Bytes of one SAMPLE frame with this channel count.
    pub fn sample_frame_bytes(&self) -> u64 {
        SAMPLE_FRAME_FIXED_BYTES + SAMPLE_FRAME_BYTES_PER_CHANNEL * u64::from(self.channels)
    }

    /// Line bit rate the board needs in bit/s: `10·((30 + 4n)·rate + 36)`.
    pub fn needed_bits_per_s(&self) -> f64 {
        let bytes_per_s = self.sample_frame_bytes() as f64 * self.sample_rate_hz()
            + BOARD_INFO_FRAME_BYTES as f64;
        LINE_BITS_PER_BYTE as f64 * bytes_per_s
    }

    /// Needed over available bit rate; above 1 the frames do not fit.
    pub fn link_load(&self) -> f64 {
        self.needed_bits_per_s() / f64::from(self.baud.max(1))
    }

    /// Checks every key and the link budget; returns which parts the channel checks can rely on.
    pub(crate) fn validate(&self, report: &mut Report) -> BoardChecks {
        report.check_text("board.port", &self.port, MAX_PATH_BYTES);
        let baud_ok = report.check_int(
            "board.baud",
            u64::from(self.baud),
            u64::from(MIN_BAUD),
            u64::from(MAX_BAUD),
        );
        let period_ok = report.check_int(
            "board.period_us",
            u64::from(self.period_us),
            u64::from(MIN_PERIOD_US),
            u64::from(MAX_PERIOD_US),
        );
        let channels_ok = report.check_int(
            "board.channels",
            u64::from(self.channels),
            1,
            u64::from(MAX_CHANNELS),
        );
        let adc_ok = self.adc.as_ref().is_some_and(|adc| adc.validate(report));
        if baud_ok && period_ok && channels_ok {
            self.check_link(report);
        }
        BoardChecks {
            channels_ok,
            period_ok,
            adc_ok,
        }
    }

    fn check_link(&self, report: &mut Report) {
        // Exact integer comparison: needed·period_us ≤ baud·period_us, both in bit·µs/s.
        let needed_scaled = LINE_BITS_PER_BYTE
            * (self.sample_frame_bytes() * 1_000_000
                + BOARD_INFO_FRAME_BYTES * u64::from(self.period_us));
        let available_scaled = u64::from(self.baud) * u64::from(self.period_us);
        let needed = self.needed_bits_per_s();
        let rate_hz = self.sample_rate_hz();
        let explain = format!(
            "{n} channels at {rate_hz} Hz need {needed:.0} bit/s (SAMPLE frames of {bytes} bytes \
             {rate_hz} times a second plus a 36-byte BOARD_INFO each second, 10 bits a byte)",
            n = self.channels,
            bytes = self.sample_frame_bytes(),
        );
        if needed_scaled > available_scaled {
            report.error(
                "board.baud",
                format!(
                    "{explain}, but {baud} baud carries only {baud} bit/s; allowed: a baud rate of \
                     at least {min:.0}, fewer channels, or a longer board.period_us",
                    baud = self.baud,
                    min = needed.ceil(),
                ),
            );
        } else if self.link_load() > LINK_LOAD_WARNING {
            report.warn(
                "board.baud",
                format!(
                    "{explain}: {load:.0} % of the {baud} bit/s available, little margin for \
                     a board clock running fast",
                    load = 100.0 * self.link_load(),
                    baud = self.baud,
                ),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn board(channels: u8, period_us: u32, baud: u32) -> BoardConfig {
        BoardConfig {
            port: "/dev/ttyUSB0".to_owned(),
            baud,
            period_us,
            channels,
            adc: None,
        }
    }

    #[test]
    fn link_budget_of_the_paper_board() {
        // 4 channels: 46-byte frames 16 times a second plus 36 bytes: 772 B/s, 7720 bit/s.
        let b = board(4, 62_500, 115_200);
        assert!((b.needed_bits_per_s() - 7_720.0).abs() < 1e-9);
        let mut report = Report::default();
        b.validate(&mut report);
        assert!(!report.has_errors() && report.warnings.is_empty());
    }

    #[test]
    fn link_exactly_full_is_accepted_one_bit_more_is_not() {
        // 1 channel at 1 kHz: 10·(34·1000 + 36) = 340 360 bit/s.
        let mut report = Report::default();
        board(1, 1_000, 340_360).validate(&mut report);
        assert!(!report.has_errors());
        assert_eq!(report.warnings.len(), 1, "100 % load warns");
        let mut report = Report::default();
        board(1, 1_000, 340_359).validate(&mut report);
        assert_eq!(report.errors.len(), 1);
        assert_eq!(report.errors[0].key, "board.baud");
        assert!(report.errors[0].message.contains("340360 bit/s"));
    }

    #[test]
    fn adc_conversion() {
        let adc = AdcConfig {
            bits: 16,
            lsb_volts: 5.0 / 65_536.0,
            zero_volts: 0.0,
        };
        assert_eq!(adc.max_code(), 65_535);
        assert!((adc.volts_from_code(32_768) - 2.5).abs() < 1e-12);
        let (lo, hi) = adc.input_range_v();
        assert_eq!(lo, 0.0);
        assert!((hi - 5.0 * 65_535.0 / 65_536.0).abs() < 1e-12);
        let wide = AdcConfig { bits: 31, ..adc };
        assert_eq!(wide.max_code(), 0x7FFF_FFFF);
    }
}
