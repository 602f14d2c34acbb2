//! Faults on the DSP board's line, on demand, with the counters a correct reader must report.
//!
//! A [`DspFaultPlan`] says what goes wrong: garbage bursts, bit errors, dropped, duplicated
//! and malformed frames, frames of another protocol version or with an oversized length, ADC
//! overruns, board resets and clock jumps at given times, a reader joining mid-frame and a
//! truncated final frame. It is written as a compact spec (see [`DspFaultPlan::parse`]).
//!
//! The [`DspFaultInjector`] takes the frames of each conversion as the [`Board`] wrote them
//! and passes them through or spoils them, and applies the board-side faults to the [`Board`].
//! [`DspFaultInjector::expected`] gives the `ins_wire::DecoderCounters` a reader of everything
//! written so far must report. It keeps them by its own bookkeeping, from what it emitted and
//! the reader rules of `docs/protocol.md`, never by running a
//! decoder, so a test that feeds the output to `ins_wire::Decoder` checks one against the
//! other.
//!
//! Every `A5 5A` in bytes a reader cannot take as a frame (garbage, spoiled frames, cut
//! frames) is a candidate a reader checks; the bookkeeping checks its header from the bytes
//! written exactly as a reader does (header CRC, version, length). One assumption is left, and
//! it is probabilistic: a candidate whose header holds (a spoiled frame's own start with its
//! bit errors after the header, or by chance with probability 2⁻¹⁶ a false one) fails its
//! frame CRC, which it passes with probability about 2⁻³². Garbage bytes are never `0xA5`, so
//! garbage alone makes no candidates; frame bytes and spoiled frames can.

use std::fmt;

use ins_wire::frame::HEADER_LEN;

mod injector;
mod model;

pub use injector::DspFaultInjector;
pub use model::{FrameInputError, InjectedFaults};

/// Generator of the faults, apart from the sensors' (see `sensors::component_rng`).
const FAULT_COMPONENT: u64 = 0x4641_554C_5453_2121; // "FAULTS!!"
const STREAM_FRAMES: u64 = 0;
const STREAM_BITS: u64 = 1;
const STREAM_GARBAGE: u64 = 2;
const STREAM_BOARD: u64 = 3;

/// Default shortest garbage burst, bytes.
pub const DEFAULT_GARBAGE_LEN_MIN: usize = 1;
/// Default longest garbage burst, bytes.
pub const DEFAULT_GARBAGE_LEN_MAX: usize = 64;
/// Longest garbage burst a plan may ask for, bytes.
pub const MAX_GARBAGE_LEN: usize = 1 << 20;
/// Bytes a header candidate needs before its CRC can be checked.
const CANDIDATE_HEADER_LEN: u64 = HEADER_LEN as u64;

/// A board clock step at a given true time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockJump {
    /// True time, s: applied before the first conversion at or after it.
    pub at_s: f64,
    /// Step of the board clock, µs (negative: back).
    pub delta_us: i64,
}

/// A garbage burst at a given true time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GarbageBurst {
    /// True time, s: written before the frames of the first conversion at or after it.
    pub at_s: f64,
    /// Length, bytes.
    pub len: usize,
}

/// What goes wrong on the board's line. Rates are probabilities, 0 to 1; times are true
/// times in s. [`Default`] is no fault at all.
#[derive(Debug, Clone, PartialEq)]
pub struct DspFaultPlan {
    /// Probability, before each frame, of a burst of garbage bytes.
    pub garbage_rate: f64,
    /// Shortest random garbage burst, bytes (≥ 1).
    pub garbage_len_min: usize,
    /// Longest random garbage burst, bytes (≥ `garbage_len_min`).
    pub garbage_len_max: usize,
    /// Garbage bursts at given times.
    pub garbage_bursts: Vec<GarbageBurst>,
    /// Probability of each bit of each frame being flipped.
    pub bit_error_rate: f64,
    /// Probability of a frame being lost on the line.
    pub drop_rate: f64,
    /// Probability of a frame being sent twice in a row.
    pub duplicate_rate: f64,
    /// Probability of a frame being replaced by a CRC-valid malformed one with the same `seq`
    /// (a reserved type; a SAMPLE with a wrong `n`; a BOARD_INFO with a zero period).
    pub malformed_rate: f64,
    /// Probability of a frame being replaced by the same frame with protocol version 2
    /// (valid CRCs): a reader counts a version error.
    pub version_rate: f64,
    /// Probability of a frame's header claiming a payload over 240 bytes (valid header CRC):
    /// a reader counts a length error.
    pub oversize_rate: f64,
    /// Probability, per conversion, of an ADC overrun inside the board.
    pub overrun_rate: f64,
    /// ADC overruns at given times.
    pub overruns_s: Vec<f64>,
    /// Board resets at given times.
    pub resets_s: Vec<f64>,
    /// Board clock steps at given times.
    pub clock_jumps: Vec<ClockJump>,
    /// The stream ends inside one more frame ([`DspFaultInjector::finish`]).
    pub truncate_final_frame: bool,
    /// The stream starts inside the first frame, as when a reader joins a running board.
    pub join_mid_frame: bool,
}

impl Default for DspFaultPlan {
    fn default() -> Self {
        Self {
            garbage_rate: 0.0,
            garbage_len_min: DEFAULT_GARBAGE_LEN_MIN,
            garbage_len_max: DEFAULT_GARBAGE_LEN_MAX,
            garbage_bursts: Vec::new(),
            bit_error_rate: 0.0,
            drop_rate: 0.0,
            duplicate_rate: 0.0,
            malformed_rate: 0.0,
            version_rate: 0.0,
            oversize_rate: 0.0,
            overrun_rate: 0.0,
            overruns_s: Vec::new(),
            resets_s: Vec::new(),
            clock_jumps: Vec::new(),
            truncate_final_frame: false,
            join_mid_frame: false,
        }
    }
}

/// Why a fault spec or plan was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FaultSpecError {
    /// An item that is none of the known ones.
    #[error(
        "unknown fault {item:?}; known: garbage=P, garbage_len=N or N-M, ber=P, drop=P, dup=P, \
         malformed=P, version=P, oversize=P, overrun=P, garbage@T[:N], reset@T, jump@T:±US, \
         overrun@T, truncate, join"
    )]
    Unknown {
        /// The item (clipped to 64 characters).
        item: String,
    },
    /// A value that does not parse as the number the key needs.
    #[error("fault {item:?}: {value:?} is not {expected}")]
    NotANumber {
        /// The item (clipped).
        item: String,
        /// The value (clipped).
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A value outside its range.
    #[error("fault {key}: {value} is out of range; allowed: {allowed}")]
    OutOfRange {
        /// The key, e.g. `drop` or `reset@`.
        key: &'static str,
        /// The value as given.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
    /// A rate key given twice.
    #[error("fault {key} is given twice")]
    Repeated {
        /// The key.
        key: &'static str,
    },
}

const CLIP_CHARS: usize = 64;

fn clip(text: &str) -> String {
    text.chars().take(CLIP_CHARS).collect()
}

const PROBABILITY: &str = "a probability from 0 to 1";
const TIME: &str = "a true time in s, finite and ≥ 0";

fn check_probability(key: &'static str, p: f64) -> Result<(), FaultSpecError> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(FaultSpecError::OutOfRange {
            key,
            value: p.to_string(),
            allowed: PROBABILITY,
        })
    }
}

fn check_time(key: &'static str, t_s: f64) -> Result<(), FaultSpecError> {
    if t_s.is_finite() && t_s >= 0.0 {
        Ok(())
    } else {
        Err(FaultSpecError::OutOfRange {
            key,
            value: t_s.to_string(),
            allowed: TIME,
        })
    }
}

fn check_len(key: &'static str, len: usize) -> Result<(), FaultSpecError> {
    if (1..=MAX_GARBAGE_LEN).contains(&len) {
        Ok(())
    } else {
        Err(FaultSpecError::OutOfRange {
            key,
            value: len.to_string(),
            allowed: "1 to 1048576 bytes",
        })
    }
}

/// The rate keys of the spec, in the order [`fmt::Display`] writes them.
const RATE_KEYS: [&str; 8] = [
    "garbage",
    "ber",
    "drop",
    "dup",
    "malformed",
    "version",
    "oversize",
    "overrun",
];

impl DspFaultPlan {
    /// Parses a compact fault spec. Grammar (items separated by commas, blanks around items
    /// ignored, empty items skipped; `""` and `"none"` are no faults):
    ///
    /// ```text
    /// item := RATE_KEY "=" P            P: probability 0..=1, e.g. 0.01 or 1e-6
    ///       | "garbage_len=" N ["-" M]   random burst length in bytes, 1 ≤ N ≤ M ≤ 2^20
    ///       | "garbage@" T [":" N]        a burst of N bytes (default 64) at true time T s
    ///       | "reset@" T                  board reset before the first conversion at/after T
    ///       | "jump@" T ":" ["+"|"-"] US  board clock step of US µs at T
    ///       | "overrun@" T                ADC overrun at the first conversion at/after T
    ///       | "truncate"                  the stream ends inside one more frame
    ///       | "join"                      the stream starts inside the first frame
    /// RATE_KEY := garbage (burst before a frame) | ber (per bit) | drop | dup | malformed
    ///           | version | oversize (per frame) | overrun (per conversion)
    /// ```
    ///
    /// Example: `garbage=0.01,ber=1e-6,drop=0.001,dup=0.001,malformed=0.001,reset@60,jump@120:+5000,truncate`.
    pub fn parse(spec: &str) -> Result<Self, FaultSpecError> {
        Self::parse_items(spec, |_| true)
    }

    /// [`DspFaultPlan::parse`] of a spec shared with the GNSS receiver's faults: items that
    /// start with `nmea-` are theirs and skipped; the rest is parsed as strictly.
    pub fn parse_shared(spec: &str) -> Result<Self, FaultSpecError> {
        Self::parse_items(spec, |item| !item.starts_with("nmea-"))
    }

    fn parse_items(spec: &str, ours: impl Fn(&str) -> bool) -> Result<Self, FaultSpecError> {
        let mut plan = Self::default();
        let mut seen = [false; RATE_KEYS.len() + 1];
        let spec = spec.trim();
        if spec == "none" {
            return Ok(plan);
        }
        for item in spec
            .split(',')
            .map(str::trim)
            .filter(|i| !i.is_empty() && ours(i))
        {
            plan.parse_item(item, &mut seen)?;
        }
        plan.validate()?;
        Ok(plan)
    }

    fn parse_item(&mut self, item: &str, seen: &mut [bool]) -> Result<(), FaultSpecError> {
        let unknown = || FaultSpecError::Unknown { item: clip(item) };
        match item {
            "truncate" => {
                self.truncate_final_frame = true;
                return Ok(());
            }
            "join" => {
                self.join_mid_frame = true;
                return Ok(());
            }
            _ => {}
        }
        if let Some((key, value)) = item.split_once('=') {
            let (key, value) = (key.trim(), value.trim());
            if key == "garbage_len" {
                let slot = seen.last_mut().ok_or_else(unknown)?;
                if std::mem::replace(slot, true) {
                    return Err(FaultSpecError::Repeated { key: "garbage_len" });
                }
                let (min, max) = match value.split_once('-') {
                    Some((a, b)) => (
                        number(item, a, "a byte count")?,
                        number(item, b, "a byte count")?,
                    ),
                    None => {
                        let n = number(item, value, "a byte count")?;
                        (n, n)
                    }
                };
                self.garbage_len_min = min;
                self.garbage_len_max = max;
                return Ok(());
            }
            let index = RATE_KEYS
                .iter()
                .position(|k| *k == key)
                .ok_or_else(unknown)?;
            let rate: f64 = number(item, value, PROBABILITY)?;
            let slot = seen.get_mut(index).ok_or_else(unknown)?;
            if std::mem::replace(slot, true) {
                return Err(FaultSpecError::Repeated {
                    key: RATE_KEYS.get(index).copied().unwrap_or("rate"),
                });
            }
            *self.rate_mut(index).ok_or_else(unknown)? = rate;
            return Ok(());
        }
        let (key, rest) = item.split_once('@').ok_or_else(unknown)?;
        let (time, arg) = match rest.split_once(':') {
            Some((t, a)) => (t.trim(), Some(a.trim())),
            None => (rest.trim(), None),
        };
        let at_s: f64 = number(item, time, TIME)?;
        match (key.trim(), arg) {
            ("reset", None) => self.resets_s.push(at_s),
            ("overrun", None) => self.overruns_s.push(at_s),
            ("jump", Some(delta)) => self.clock_jumps.push(ClockJump {
                at_s,
                delta_us: number(item, delta, "a signed whole number of µs")?,
            }),
            ("garbage", arg) => self.garbage_bursts.push(GarbageBurst {
                at_s,
                len: match arg {
                    Some(n) => number(item, n, "a byte count")?,
                    None => DEFAULT_GARBAGE_LEN_MAX,
                },
            }),
            _ => return Err(unknown()),
        }
        Ok(())
    }

    fn rate(&self, index: usize) -> Option<f64> {
        Some(match index {
            0 => self.garbage_rate,
            1 => self.bit_error_rate,
            2 => self.drop_rate,
            3 => self.duplicate_rate,
            4 => self.malformed_rate,
            5 => self.version_rate,
            6 => self.oversize_rate,
            7 => self.overrun_rate,
            _ => return None,
        })
    }

    fn rate_mut(&mut self, index: usize) -> Option<&mut f64> {
        Some(match index {
            0 => &mut self.garbage_rate,
            1 => &mut self.bit_error_rate,
            2 => &mut self.drop_rate,
            3 => &mut self.duplicate_rate,
            4 => &mut self.malformed_rate,
            5 => &mut self.version_rate,
            6 => &mut self.oversize_rate,
            7 => &mut self.overrun_rate,
            _ => return None,
        })
    }

    /// Checks every value (a plan built in code as well as a parsed one).
    pub fn validate(&self) -> Result<(), FaultSpecError> {
        for (index, key) in RATE_KEYS.iter().enumerate() {
            check_probability(key, self.rate(index).unwrap_or(0.0))?;
        }
        check_len("garbage_len", self.garbage_len_min)?;
        check_len("garbage_len", self.garbage_len_max)?;
        if self.garbage_len_min > self.garbage_len_max {
            return Err(FaultSpecError::OutOfRange {
                key: "garbage_len",
                value: format!("{}-{}", self.garbage_len_min, self.garbage_len_max),
                allowed: "N-M with N ≤ M",
            });
        }
        for burst in &self.garbage_bursts {
            check_time("garbage@", burst.at_s)?;
            check_len("garbage@", burst.len)?;
        }
        for &t in &self.resets_s {
            check_time("reset@", t)?;
        }
        for &t in &self.overruns_s {
            check_time("overrun@", t)?;
        }
        for jump in &self.clock_jumps {
            check_time("jump@", jump.at_s)?;
        }
        Ok(())
    }

    /// Whether the plan injects nothing.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

fn number<T: std::str::FromStr>(
    item: &str,
    value: &str,
    expected: &'static str,
) -> Result<T, FaultSpecError> {
    value
        .trim()
        .parse()
        .map_err(|_| FaultSpecError::NotANumber {
            item: clip(item),
            value: clip(value),
            expected,
        })
}

impl std::str::FromStr for DspFaultPlan {
    type Err = FaultSpecError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        Self::parse(spec)
    }
}

/// The plan as a spec that [`DspFaultPlan::parse`] reads back to an equal plan (`none` for no
/// faults).
impl fmt::Display for DspFaultPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut items = 0_usize;
        let mut sep = |f: &mut fmt::Formatter<'_>| {
            items += 1;
            if items > 1 { f.write_str(",") } else { Ok(()) }
        };
        for (index, key) in RATE_KEYS.iter().enumerate() {
            let rate = self.rate(index).unwrap_or(0.0);
            if rate != 0.0 {
                sep(f)?;
                write!(f, "{key}={rate}")?;
            }
            if index == 0
                && (self.garbage_len_min, self.garbage_len_max)
                    != (DEFAULT_GARBAGE_LEN_MIN, DEFAULT_GARBAGE_LEN_MAX)
            {
                sep(f)?;
                write!(
                    f,
                    "garbage_len={}-{}",
                    self.garbage_len_min, self.garbage_len_max
                )?;
            }
        }
        for burst in &self.garbage_bursts {
            sep(f)?;
            write!(f, "garbage@{}:{}", burst.at_s, burst.len)?;
        }
        for t in &self.resets_s {
            sep(f)?;
            write!(f, "reset@{t}")?;
        }
        for jump in &self.clock_jumps {
            sep(f)?;
            write!(f, "jump@{}:{:+}", jump.at_s, jump.delta_us)?;
        }
        for t in &self.overruns_s {
            sep(f)?;
            write!(f, "overrun@{t}")?;
        }
        if self.truncate_final_frame {
            sep(f)?;
            f.write_str("truncate")?;
        }
        if self.join_mid_frame {
            sep(f)?;
            f.write_str("join")?;
        }
        if items == 0 {
            f.write_str("none")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use ins_wire::DecoderCounters;
    use ins_wire::crc::header_crc;
    use ins_wire::frame::{MAX_CHANNELS, SYNC0, SYNC1};

    use super::model::{Bookkeeping, Content};
    use super::*;

    /// A SAMPLE frame with `seq`, as a board writes it.
    fn sample_frame(seq: u32) -> Vec<u8> {
        let mut codes = [0; MAX_CHANNELS];
        codes[..2].copy_from_slice(&[1_000, 2_000]);
        ins_wire::frame::encode_to_vec(&ins_wire::Frame::Sample(ins_wire::Sample {
            seq,
            t_us: u64::from(seq) * 1_000,
            flags: 0,
            saturated: 0,
            invalid: 0,
            n: 2,
            codes,
        }))
        .unwrap()
    }

    /// A false candidate whose header holds by construction: version `version`, `len`.
    fn false_header(version: u8, len: u16) -> Vec<u8> {
        let mut h = vec![SYNC0, SYNC1, version, 0x07];
        h.extend_from_slice(&len.to_le_bytes());
        h.extend_from_slice(&[0x11; 4]);
        let hcrc = header_crc(&h[2..10]);
        h.extend_from_slice(&hcrc.to_le_bytes());
        h
    }

    fn decoded(bytes: &[u8]) -> DecoderCounters {
        let mut decoder = ins_wire::Decoder::new();
        decoder.feed(bytes, |_| {});
        decoder.finish(|_| {});
        *decoder.counters()
    }

    /// Writes `parts` (bytes, intact?) and checks the bookkeeping against a decoder.
    fn check(parts: &[(&[u8], bool)]) -> DecoderCounters {
        let mut book = Bookkeeping::default();
        let mut out = Vec::new();
        for &(bytes, intact) in parts {
            if intact {
                book.write_intact(bytes, Content::Sample, &mut out);
            } else {
                book.write_discarded(bytes, &mut out);
            }
        }
        let expected = book.at_end();
        assert_eq!(expected, decoded(&out));
        expected
    }

    #[test]
    fn candidates_spanning_writes_and_frames_are_read_as_a_reader_does() {
        let frame = sample_frame(1);
        let next = sample_frame(2);
        // A pair split across two discarded writes, its header running into an intact frame.
        let c = check(&[
            (&[0x11, SYNC0], false),
            (&[SYNC1, 0x01], false),
            (&frame, true),
        ]);
        assert_eq!((c.header_crc_errors, c.frames), (1, 1));
        // Too close to the end for a header: not counted.
        let c = check(&[(&frame, true), (&[SYNC0, SYNC1, 0, 0, 0], false)]);
        assert_eq!(c.header_crc_errors, 0);
        // Headers that hold: another version, an oversized length, a frame that never
        // completes (truncated) and one that does (frame CRC error).
        let c = check(&[(&false_header(2, 10), false), (&frame, true)]);
        assert_eq!(c.version_errors, 1);
        let c = check(&[(&false_header(1, 300), false), (&frame, true)]);
        assert_eq!(c.length_errors, 1);
        let c = check(&[
            (&frame, true),
            (&false_header(1, 200), false),
            (&next, true),
        ]);
        assert_eq!((c.truncated_frames, c.frames), (1, 2));
        let c = check(&[(&false_header(1, 20), false), (&frame, true), (&next, true)]);
        assert_eq!((c.frame_crc_errors, c.frames), (1, 2));
        // A spoiled frame: a payload bit flipped.
        let mut spoiled = frame.clone();
        spoiled[20] ^= 0x10;
        let c = check(&[(&spoiled, false), (&next, true)]);
        assert_eq!(
            (c.frame_crc_errors, c.bytes_discarded),
            (1, frame.len() as u64)
        );
    }

    #[test]
    fn parses_the_example_spec() {
        let plan = DspFaultPlan::parse(
            "garbage=0.01,ber=1e-6,drop=0.001,dup=0.001,malformed=0.001,reset@60,jump@120:+5000,truncate",
        )
        .unwrap();
        assert_eq!(plan.garbage_rate, 0.01);
        assert_eq!(plan.bit_error_rate, 1e-6);
        assert_eq!(plan.drop_rate, 0.001);
        assert_eq!(plan.duplicate_rate, 0.001);
        assert_eq!(plan.malformed_rate, 0.001);
        assert_eq!(plan.resets_s, [60.0]);
        assert_eq!(
            plan.clock_jumps,
            [ClockJump {
                at_s: 120.0,
                delta_us: 5000
            }]
        );
        assert!(plan.truncate_final_frame);
        assert!(!plan.join_mid_frame);
        assert_eq!(DspFaultPlan::parse(&plan.to_string()).unwrap(), plan);
    }

    #[test]
    fn a_shared_spec_leaves_the_nmea_faults_to_the_receiver() {
        let plan = DspFaultPlan::parse_shared("nmea-checksum=0.01, drop=0.1,nmea-x=2").unwrap();
        assert_eq!(plan.drop_rate, 0.1);
        assert_eq!(plan.to_string(), "drop=0.1");
        assert!(DspFaultPlan::parse("nmea-checksum=0.01").is_err());
        assert!(DspFaultPlan::parse_shared("nmea-checksum=0.01,dorp=1").is_err());
    }

    #[test]
    fn empty_and_none_are_no_faults() {
        assert!(DspFaultPlan::parse("").unwrap().is_empty());
        assert!(DspFaultPlan::parse(" none ").unwrap().is_empty());
        assert_eq!(DspFaultPlan::default().to_string(), "none");
    }

    #[test]
    fn refuses_bad_specs_with_the_reason() {
        let err = |s| DspFaultPlan::parse(s).unwrap_err();
        assert!(matches!(err("dorp=0.1"), FaultSpecError::Unknown { .. }));
        assert!(matches!(err("drop=x"), FaultSpecError::NotANumber { .. }));
        assert!(matches!(
            err("drop=1.5"),
            FaultSpecError::OutOfRange { key: "drop", .. }
        ));
        assert!(matches!(
            err("drop=NaN"),
            FaultSpecError::OutOfRange { key: "drop", .. }
        ));
        assert_eq!(
            err("drop=0.1,drop=0.2"),
            FaultSpecError::Repeated { key: "drop" }
        );
        assert!(matches!(err("reset@-1"), FaultSpecError::OutOfRange { .. }));
        assert!(matches!(err("jump@5"), FaultSpecError::Unknown { .. }));
        assert!(matches!(
            err("jump@5:1.5"),
            FaultSpecError::NotANumber { .. }
        ));
        assert!(matches!(
            err("garbage_len=10-2"),
            FaultSpecError::OutOfRange { .. }
        ));
        assert!(matches!(
            err("garbage_len=0"),
            FaultSpecError::OutOfRange { .. }
        ));
        let message = err("ber=2").to_string();
        assert!(
            message.contains("ber") && message.contains("0 to 1"),
            "{message}"
        );
    }
}
