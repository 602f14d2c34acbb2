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

use ins_wire::DecoderCounters;
use ins_wire::crc::{crc32c, header_crc};
use ins_wire::frame::{
    BOARD_INFO_LEN, FLAG_CLOCK_RESYNC, FLAG_FIRST_AFTER_RESET, HEADER_LEN, MAX_CHANNELS,
    MAX_FRAME_LEN, MAX_PAYLOAD_LEN, SYNC0, SYNC1, TRAILER_LEN, TYPE_BOARD_INFO, TYPE_SAMPLE,
    VERSION, encode_raw, max_code, sample_payload_len,
};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::board::{Board, plausible_volts};
use crate::sensors::component_rng;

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

/// Why [`DspFaultInjector::process`] refused its input: it must be whole, valid frames as a
/// board writes them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("input byte {offset} does not start a valid board frame: {reason}")]
pub struct FrameInputError {
    /// Offset in the input of the frame concerned.
    pub offset: usize,
    /// What is wrong with it.
    pub reason: &'static str,
}

/// What the injector actually did (the ground truth of the faults), for reports and for tests
/// that must know a fault happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InjectedFaults {
    /// Frames the board wrote.
    pub frames_in: u64,
    /// Frames lost on the line.
    pub dropped: u64,
    /// Frames written with at least one bit error (duplicates included).
    pub corrupted: u64,
    /// Bits flipped.
    pub bit_errors: u64,
    /// Frames sent a second time.
    pub duplicated: u64,
    /// Frames replaced by malformed ones.
    pub malformed: u64,
    /// Frames rewritten with another protocol version.
    pub version: u64,
    /// Frames whose header claims an oversized payload.
    pub oversize: u64,
    /// Garbage bursts written.
    pub garbage_bursts: u64,
    /// Garbage bytes written.
    pub garbage_bytes: u64,
    /// Bytes of the first frame left out because the stream joins mid-frame.
    pub joined_bytes: u64,
    /// Bytes of the truncated final frame written.
    pub truncated_bytes: u64,
    /// Board resets the injector applied.
    pub board_resets: u64,
    /// Board clock steps the injector applied.
    pub clock_jumps: u64,
    /// ADC overruns the injector applied.
    pub overruns: u64,
    /// Board resets seen in the input (SAMPLE flag bit 2 after the input's first SAMPLE),
    /// whoever caused them.
    pub resets_seen: u64,
}

/// What a reader makes of a frame that arrives intact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Content {
    Sample,
    BoardInfo,
    Malformed,
}

/// How a frame is rewritten before it goes on the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Variant {
    AsIs,
    Malformed,
    Version,
    Oversize,
}

/// A frame of the input, checked.
#[derive(Debug, Clone, Copy)]
struct InFrame<'a> {
    bytes: &'a [u8],
    frame_type: u8,
    seq: u32,
    flags: u16,
}

fn le_u16(b: &[u8], at: usize) -> u16 {
    b.get(at..at + 2)
        .and_then(|s| s.try_into().ok())
        .map_or(0, u16::from_le_bytes)
}

fn le_u32(b: &[u8], at: usize) -> u32 {
    b.get(at..at + 4)
        .and_then(|s| s.try_into().ok())
        .map_or(0, u32::from_le_bytes)
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    b.get(at..at + 8)
        .and_then(|s| s.try_into().ok())
        .map_or(0, u64::from_le_bytes)
}

/// Splits the first frame off `input` and checks it is one a board writes: valid sync,
/// version, CRCs and length, a SAMPLE of 1 to 16 channels with `len` = 14 + 4·n or a sane
/// BOARD_INFO.
fn split_frame(input: &[u8], offset: usize) -> Result<(InFrame<'_>, &[u8]), FrameInputError> {
    let fail = |reason| FrameInputError { offset, reason };
    let header = input
        .get(..HEADER_LEN)
        .ok_or(fail("shorter than a header"))?;
    if header[0] != SYNC0 || header[1] != SYNC1 {
        return Err(fail("no sync bytes"));
    }
    if header[2] != VERSION {
        return Err(fail("not protocol version 1"));
    }
    if header_crc(&header[2..10]) != le_u16(header, 10) {
        return Err(fail("header CRC"));
    }
    let len = usize::from(le_u16(header, 4));
    if len > MAX_PAYLOAD_LEN {
        return Err(fail("payload over 240 bytes"));
    }
    let total = HEADER_LEN + len + TRAILER_LEN;
    let bytes = input.get(..total).ok_or(fail("frame cut short"))?;
    if crc32c(&bytes[2..total - TRAILER_LEN]) != le_u32(bytes, total - TRAILER_LEN) {
        return Err(fail("frame CRC"));
    }
    let payload = &bytes[HEADER_LEN..total - TRAILER_LEN];
    let frame_type = header[3];
    let mut flags = 0;
    match frame_type {
        TYPE_SAMPLE => {
            let n = usize::from(payload.get(12).copied().unwrap_or(0));
            if !(1..=MAX_CHANNELS).contains(&n) || len != sample_payload_len(n) {
                return Err(fail("SAMPLE with a bad channel count or length"));
            }
            flags = le_u16(payload, 8);
        }
        TYPE_BOARD_INFO => {
            let volts_ok = |max| {
                let lsb = f32::from_bits(le_u32(payload, 8));
                let zero = f32::from_bits(le_u32(payload, 12));
                plausible_volts(max, lsb, zero) == (true, true)
            };
            let sane = len == BOARD_INFO_LEN
                && max_code(payload[2]).is_some_and(volts_ok)
                && (1..=MAX_CHANNELS).contains(&usize::from(payload[3]))
                && le_u32(payload, 4) != 0;
            if !sane {
                return Err(fail("BOARD_INFO a reader would reject"));
            }
        }
        _ => return Err(fail("reserved frame type")),
    }
    let frame = InFrame {
        bytes,
        frame_type,
        seq: le_u32(header, 6),
        flags,
    };
    Ok((frame, &input[total..]))
}

/// The reader rules of `docs/protocol.md` over the `seq`, `t_us` and flags of the frames that
/// arrive CRC-valid (docs/protocol.md, "Reader rules").
#[derive(Debug, Clone, Copy, Default)]
struct ReaderModel {
    last_seq: Option<u32>,
    /// `t_us` of the last SAMPLE of the current board epoch.
    last_t_us: Option<u64>,
    /// `(n, adc_bits)` of the last well-formed BOARD_INFO.
    board: Option<(u8, u8)>,
}

impl ReaderModel {
    fn deliver(&mut self, frame: &[u8], content: Content, c: &mut DecoderCounters) {
        c.frames += 1;
        let seq = le_u32(frame, 6);
        let payload = frame
            .get(HEADER_LEN..frame.len().saturating_sub(TRAILER_LEN))
            .unwrap_or(&[]);
        let sample_time =
            (content == Content::Sample).then(|| (le_u64(payload, 0), le_u16(payload, 8)));
        if let Some(last) = self.last_seq {
            let forward = seq.wrapping_sub(last);
            if forward == 0 {
                c.duplicate_frames += 1;
                return;
            }
            // Signs of a reset: seq going back, t_us going back without the resync flag,
            // flag bit 2 in an epoch that already had a SAMPLE. Each reset counts once.
            let seq_back = forward >= 1 << 31;
            let (time_back, flagged) = sample_time.map_or((false, false), |(t, flags)| {
                (
                    self.last_t_us.is_some_and(|last_t| t < last_t)
                        && flags & FLAG_CLOCK_RESYNC == 0,
                    flags & FLAG_FIRST_AFTER_RESET != 0 && self.last_t_us.is_some(),
                )
            });
            if seq_back || time_back || flagged {
                c.board_resets += 1;
                // The new epoch's frames 0..seq were sent and never seen.
                c.lost_frames += u64::from(seq);
                self.last_t_us = None;
            } else {
                c.lost_frames += u64::from(forward - 1);
            }
        }
        self.last_seq = Some(seq);
        if let Some((t, _)) = sample_time {
            self.last_t_us = Some(t);
        }
        match content {
            Content::Sample => {
                let n = payload.get(12).copied().unwrap_or(0);
                if let Some((board_n, adc_bits)) = self.board {
                    if n != board_n {
                        c.malformed_frames += 1;
                        return;
                    }
                    let max = max_code(adc_bits).unwrap_or(i32::MAX);
                    let codes = payload.get(14..).unwrap_or(&[]);
                    c.code_range_errors += codes
                        .chunks_exact(4)
                        .take(usize::from(n))
                        .filter(|raw| {
                            let code = i32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]]);
                            !(0..=max).contains(&code)
                        })
                        .count() as u64;
                }
                c.sample_frames += 1;
            }
            Content::BoardInfo => {
                c.board_info_frames += 1;
                self.board = Some((
                    payload.get(3).copied().unwrap_or(0),
                    payload.get(2).copied().unwrap_or(0),
                ));
            }
            Content::Malformed => c.malformed_frames += 1,
        }
    }
}

/// Bytes of output remembered for reading a candidate's header, which is read as soon as its
/// twelfth byte is written.
const RECENT_LEN: usize = 16;
/// Most candidates awaiting bytes at once. Those awaiting their header start in the last 11
/// bytes, two apart at least (6); those whose header held are almost always a spoiled frame's
/// own start and resolve when its last byte is written.
const MAX_PENDING: usize = 32;

/// An `A5 5A` in discarded bytes: a reader checks it as a frame start.
#[derive(Debug, Clone, Copy, Default)]
struct Candidate {
    /// Stream offset of its `0xA5`.
    start: u64,
    stage: Stage,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum Stage {
    /// Its header is not complete yet.
    #[default]
    Header,
    /// Its header held; the frame it claims ends before this stream offset.
    Frame { end: u64 },
    /// Rejected and counted.
    Done,
}

/// The counters kept from what was written.
#[derive(Debug, Clone, Copy, Default)]
struct Bookkeeping {
    counters: DecoderCounters,
    reader: ReaderModel,
    /// The last byte written was discarded and is `0xA5`: a `0x5A` next makes a candidate.
    discarded_a5: bool,
    /// The last `RECENT_LEN` bytes written, at `offset % RECENT_LEN`.
    recent: [u8; RECENT_LEN],
    pending: [Candidate; MAX_PENDING],
    pending_len: usize,
    /// Pending candidates still without a complete header.
    headers_pending: usize,
}

impl Bookkeeping {
    /// A frame that arrives intact: the reader rules decide what it counts as.
    fn write_intact(&mut self, frame: &[u8], content: Content, out: &mut Vec<u8>) {
        self.write(frame, false, out);
        self.reader.deliver(frame, content, &mut self.counters);
    }

    /// Bytes no reader can take as a frame (garbage, spoiled frames, cut frames): every
    /// `A5 5A` in them is a candidate that a reader checks and rejects.
    fn write_discarded(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        self.write(bytes, true, out);
        self.counters.bytes_discarded += bytes.len() as u64;
    }

    fn write(&mut self, bytes: &[u8], discarded: bool, out: &mut Vec<u8>) {
        out.extend_from_slice(bytes);
        let base = self.counters.bytes;
        if !discarded {
            // A reader takes an intact frame whole: nothing inside it is a candidate.
            self.discarded_a5 = false;
        }
        for (i, &b) in bytes.iter().enumerate() {
            let offset = base + i as u64;
            if !discarded && self.headers_pending == 0 {
                // Nothing waits for these bytes: keep only the tail for later headers.
                let tail = bytes.len().saturating_sub(RECENT_LEN).max(i);
                for (j, &b) in bytes.iter().enumerate().skip(tail) {
                    self.remember(base + j as u64, b);
                }
                break;
            }
            self.remember(offset, b);
            if discarded {
                if self.discarded_a5 && b == SYNC1 {
                    self.add(offset - 1);
                }
                self.discarded_a5 = b == SYNC0;
            }
            if self.headers_pending > 0 {
                self.read_headers(offset);
            }
        }
        self.counters.bytes += bytes.len() as u64;
        self.resolve_frames();
    }

    fn remember(&mut self, offset: u64, byte: u8) {
        self.recent[(offset % RECENT_LEN as u64) as usize] = byte;
    }

    fn add(&mut self, start: u64) {
        if let Some(slot) = self.pending.get_mut(self.pending_len) {
            *slot = Candidate {
                start,
                stage: Stage::Header,
            };
            self.pending_len += 1;
            self.headers_pending += 1;
        } else {
            // Unreachable (see MAX_PENDING); a false header fails its CRC but for 2⁻¹⁶.
            self.counters.header_crc_errors += 1;
        }
    }

    /// Checks, as a reader does, the header of every candidate whose twelfth byte is at
    /// `offset`: header CRC, then version, then length.
    fn read_headers(&mut self, offset: u64) {
        for i in 0..self.pending_len {
            let candidate = self.pending[i];
            if candidate.stage != Stage::Header
                || candidate.start + CANDIDATE_HEADER_LEN != offset + 1
            {
                continue;
            }
            self.headers_pending -= 1;
            let header: [u8; HEADER_LEN] = std::array::from_fn(|k| {
                self.recent[((candidate.start + k as u64) % RECENT_LEN as u64) as usize]
            });
            let c = &mut self.counters;
            let len = usize::from(le_u16(&header, 4));
            self.pending[i].stage = if header_crc(&header[2..10]) != le_u16(&header, 10) {
                c.header_crc_errors += 1;
                Stage::Done
            } else if header[2] != VERSION {
                c.version_errors += 1;
                Stage::Done
            } else if len > MAX_PAYLOAD_LEN {
                c.length_errors += 1;
                Stage::Done
            } else {
                Stage::Frame {
                    end: candidate.start + (HEADER_LEN + len + TRAILER_LEN) as u64,
                }
            };
        }
        self.compact(|candidate| candidate.stage != Stage::Done);
    }

    /// Candidates whose header held and whose claimed frame is now complete fail their frame
    /// CRC: the one assumption, exact but for about 2⁻³² per candidate.
    fn resolve_frames(&mut self) {
        let total = self.counters.bytes;
        let mut failed = 0;
        self.compact(|candidate| match candidate.stage {
            Stage::Frame { end } if end <= total => {
                failed += 1;
                false
            }
            _ => true,
        });
        self.counters.frame_crc_errors += failed;
    }

    fn compact(&mut self, mut keep: impl FnMut(&Candidate) -> bool) {
        let mut kept = 0;
        for i in 0..self.pending_len {
            let candidate = self.pending[i];
            if keep(&candidate) {
                self.pending[kept] = candidate;
                kept += 1;
            }
        }
        self.pending_len = kept;
    }

    /// The counters after the end of the stream: candidates whose header held but whose frame
    /// never completed are truncated frames; those still short of a header are not counted.
    fn at_end(&self) -> DecoderCounters {
        let mut counters = self.counters;
        counters.truncated_frames += self.pending[..self.pending_len]
            .iter()
            .filter(|c| matches!(c.stage, Stage::Frame { .. }))
            .count() as u64;
        counters
    }
}

/// Spoils the board's byte stream as a [`DspFaultPlan`] says, keeping count.
#[derive(Debug, Clone)]
pub struct DspFaultInjector {
    plan: DspFaultPlan,
    frame_rng: ChaCha8Rng,
    bit_rng: ChaCha8Rng,
    garbage_rng: ChaCha8Rng,
    board_rng: ChaCha8Rng,
    next_garbage: usize,
    next_reset: usize,
    next_jump: usize,
    next_overrun: usize,
    /// Error-free bits before the next bit error.
    bits_to_next_error: u64,
    clean: [u8; MAX_FRAME_LEN],
    spoiled: [u8; MAX_FRAME_LEN],
    /// The last input frame, for the truncated one after it.
    last_frame: [u8; MAX_FRAME_LEN],
    last_frame_len: usize,
    input_frames: u64,
    input_samples: u64,
    finished: bool,
    book: Bookkeeping,
    injected: InjectedFaults,
}

impl DspFaultInjector {
    /// An injector for `plan` with its randomness from `seed` (apart from the sensors').
    pub fn new(plan: DspFaultPlan, seed: u64) -> Result<Self, FaultSpecError> {
        plan.validate()?;
        let mut plan = plan;
        plan.garbage_bursts
            .sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        plan.resets_s.sort_by(f64::total_cmp);
        plan.overruns_s.sort_by(f64::total_cmp);
        plan.clock_jumps.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        let mut injector = Self {
            plan,
            frame_rng: component_rng(seed, FAULT_COMPONENT, STREAM_FRAMES),
            bit_rng: component_rng(seed, FAULT_COMPONENT, STREAM_BITS),
            garbage_rng: component_rng(seed, FAULT_COMPONENT, STREAM_GARBAGE),
            board_rng: component_rng(seed, FAULT_COMPONENT, STREAM_BOARD),
            next_garbage: 0,
            next_reset: 0,
            next_jump: 0,
            next_overrun: 0,
            bits_to_next_error: 0,
            clean: [0; MAX_FRAME_LEN],
            spoiled: [0; MAX_FRAME_LEN],
            last_frame: [0; MAX_FRAME_LEN],
            last_frame_len: 0,
            input_frames: 0,
            input_samples: 0,
            finished: false,
            book: Bookkeeping::default(),
            injected: InjectedFaults::default(),
        };
        injector.bits_to_next_error = injector.draw_error_gap();
        Ok(injector)
    }

    /// The plan (timed faults sorted by time).
    pub fn plan(&self) -> &DspFaultPlan {
        &self.plan
    }

    /// Applies the board-side faults due at true time `t_s` to `board`: call it with the time
    /// of the next conversion ([`Board::next_conversion_s`]) before [`Board::convert`]. Several
    /// resets due at once are one reset.
    pub fn apply_board_faults(&mut self, t_s: f64, board: &mut Board) {
        let mut reset = false;
        while self
            .plan
            .resets_s
            .get(self.next_reset)
            .is_some_and(|&t| t <= t_s)
        {
            self.next_reset += 1;
            reset = true;
        }
        if reset {
            board.reset();
            self.injected.board_resets += 1;
        }
        while let Some(jump) = self
            .plan
            .clock_jumps
            .get(self.next_jump)
            .filter(|j| j.at_s <= t_s)
        {
            board.jump_clock(jump.delta_us);
            self.next_jump += 1;
            self.injected.clock_jumps += 1;
        }
        let mut overrun = false;
        while self
            .plan
            .overruns_s
            .get(self.next_overrun)
            .is_some_and(|&t| t <= t_s)
        {
            self.next_overrun += 1;
            overrun = true;
        }
        if self.plan.overrun_rate > 0.0 && self.board_rng.random::<f64>() < self.plan.overrun_rate {
            overrun = true;
        }
        if overrun {
            board.overrun_next();
            self.injected.overruns += 1;
        }
    }

    /// Takes the frames of one conversion at true time `t_s` as the board wrote them and
    /// appends to `out` what goes on the line. Refuses (writing nothing) input that is not
    /// whole valid frames.
    pub fn process(
        &mut self,
        t_s: f64,
        frames: &[u8],
        out: &mut Vec<u8>,
    ) -> Result<(), FrameInputError> {
        let mut rest = frames;
        while !rest.is_empty() {
            let (_, tail) = split_frame(rest, frames.len() - rest.len())?;
            rest = tail;
        }
        while let Some(burst) = self
            .plan
            .garbage_bursts
            .get(self.next_garbage)
            .filter(|b| b.at_s <= t_s)
            .copied()
        {
            self.next_garbage += 1;
            self.write_garbage(burst.len, out);
        }
        let mut rest = frames;
        while let Ok((frame, tail)) = split_frame(rest, 0) {
            self.frame(&frame, out);
            rest = tail;
        }
        Ok(())
    }

    /// The stream ends: with `truncate` in the plan, appends the beginning of one more frame
    /// (the last one's successor, cut at a random byte). Later calls do nothing.
    pub fn finish(&mut self, out: &mut Vec<u8>) {
        if self.finished {
            return;
        }
        self.finished = true;
        let len = self.last_frame_len;
        if !self.plan.truncate_final_frame || len == 0 {
            return;
        }
        let frame = &mut self.last_frame[..len];
        let seq = le_u32(frame, 6).wrapping_add(1);
        frame[6..10].copy_from_slice(&seq.to_le_bytes());
        reseal(frame);
        let cut = self.frame_rng.random_range(1..len);
        self.book.write_discarded(&self.last_frame[..cut], out);
        self.injected.truncated_bytes = cut as u64;
    }

    /// The counters a reader must report after reading everything written so far and then
    /// the end of the stream (`ins_wire::Decoder::finish`).
    pub fn expected(&self) -> DecoderCounters {
        self.book.at_end()
    }

    /// What was injected so far.
    pub fn injected(&self) -> InjectedFaults {
        self.injected
    }

    fn draw(&mut self, rate: f64) -> bool {
        rate > 0.0 && self.frame_rng.random::<f64>() < rate
    }

    fn frame(&mut self, frame: &InFrame<'_>, out: &mut Vec<u8>) {
        let len = frame.bytes.len();
        self.injected.frames_in += 1;
        if frame.frame_type == TYPE_SAMPLE {
            // The power-up SAMPLE carries the flag too: only later ones are resets.
            if frame.flags & FLAG_FIRST_AFTER_RESET != 0 && self.input_samples > 0 {
                self.injected.resets_seen += 1;
            }
            self.input_samples += 1;
        }
        self.input_frames += 1;
        if self.plan.truncate_final_frame {
            self.last_frame[..len].copy_from_slice(frame.bytes);
            self.last_frame_len = len;
        }
        if self.plan.join_mid_frame && self.input_frames == 1 {
            let cut = self.frame_rng.random_range(1..len);
            self.book.write_discarded(&frame.bytes[cut..], out);
            self.injected.joined_bytes = (len - cut) as u64;
            return;
        }
        if self.draw(self.plan.garbage_rate) {
            let burst_len = self
                .garbage_rng
                .random_range(self.plan.garbage_len_min..=self.plan.garbage_len_max);
            self.write_garbage(burst_len, out);
        }
        if self.draw(self.plan.drop_rate) {
            self.injected.dropped += 1;
            return;
        }
        let variant = if self.draw(self.plan.malformed_rate) {
            self.injected.malformed += 1;
            Variant::Malformed
        } else if self.draw(self.plan.version_rate) {
            self.injected.version += 1;
            Variant::Version
        } else if self.draw(self.plan.oversize_rate) {
            self.injected.oversize += 1;
            Variant::Oversize
        } else {
            Variant::AsIs
        };
        let clean_len = self.rewrite(frame, variant);
        let content = match (variant, frame.frame_type) {
            (Variant::Malformed, _) => Content::Malformed,
            (_, TYPE_SAMPLE) => Content::Sample,
            _ => Content::BoardInfo,
        };
        self.send(clean_len, variant, content, out);
        if self.draw(self.plan.duplicate_rate) {
            self.injected.duplicated += 1;
            self.send(clean_len, variant, content, out);
        }
    }

    /// Writes the frame as `variant` into `self.clean` and returns its length.
    fn rewrite(&mut self, frame: &InFrame<'_>, variant: Variant) -> usize {
        let len = frame.bytes.len();
        self.clean[..len].copy_from_slice(frame.bytes);
        match variant {
            Variant::AsIs => len,
            Variant::Malformed => self.malformed(frame),
            Variant::Version => {
                // A later firmware's frame: version 2, CRCs valid.
                self.clean[2] = VERSION + 1;
                reseal(&mut self.clean[..len]);
                len
            }
            Variant::Oversize => {
                let claimed = self
                    .frame_rng
                    .random_range(MAX_PAYLOAD_LEN as u16 + 1..=u16::MAX);
                self.clean[4..6].copy_from_slice(&claimed.to_le_bytes());
                let hcrc = header_crc(&self.clean[2..10]);
                self.clean[10..12].copy_from_slice(&hcrc.to_le_bytes());
                len
            }
        }
    }

    /// A CRC-valid frame with the same `seq` that every reader rejects as malformed, whatever
    /// it knows of the board: a reserved type, or (half the time) a SAMPLE whose `n` does not
    /// match its length, or a BOARD_INFO with a zero period.
    fn malformed(&mut self, frame: &InFrame<'_>) -> usize {
        let len = frame.bytes.len();
        let mut payload = [0_u8; MAX_PAYLOAD_LEN];
        let payload_len = len - HEADER_LEN - TRAILER_LEN;
        payload[..payload_len].copy_from_slice(&frame.bytes[HEADER_LEN..len - TRAILER_LEN]);
        let frame_type = if self.frame_rng.random::<bool>() {
            self.frame_rng.random_range(TYPE_BOARD_INFO + 1..=u8::MAX)
        } else if frame.frame_type == TYPE_SAMPLE {
            let n = payload[12];
            payload[12] = if n < MAX_CHANNELS as u8 { n + 1 } else { 0 };
            TYPE_SAMPLE
        } else {
            payload[4..8].copy_from_slice(&0_u32.to_le_bytes());
            TYPE_BOARD_INFO
        };
        // Cannot fail: the payload is a board frame's (≤ 240 bytes) and `clean` holds any frame.
        encode_raw(
            frame_type,
            frame.seq,
            &payload[..payload_len],
            &mut self.clean,
        )
        .unwrap_or(len)
    }

    /// Puts `self.clean[..len]` on the line through the bit-error channel.
    fn send(&mut self, len: usize, variant: Variant, content: Content, out: &mut Vec<u8>) {
        self.spoiled[..len].copy_from_slice(&self.clean[..len]);
        let mut any = false;
        let total_bits = 8 * len as u64;
        let mut bit = 0_u64;
        while total_bits - bit > self.bits_to_next_error {
            bit += self.bits_to_next_error;
            let byte = (bit / 8) as usize;
            self.spoiled[byte] ^= 1 << (bit % 8);
            any = true;
            self.injected.bit_errors += 1;
            bit += 1;
            self.bits_to_next_error = self.draw_error_gap();
        }
        self.bits_to_next_error -= total_bits - bit;
        if any {
            self.injected.corrupted += 1;
        }
        let crc_valid = matches!(variant, Variant::AsIs | Variant::Malformed);
        if !any && crc_valid {
            self.book.write_intact(&self.spoiled[..len], content, out);
            return;
        }
        self.book.write_discarded(&self.spoiled[..len], out);
    }

    /// Error-free bits before the next bit error: geometric with the plan's bit error rate,
    /// drawn by inversion so the cost is per error, not per bit.
    fn draw_error_gap(&mut self) -> u64 {
        let p = self.plan.bit_error_rate;
        if p <= 0.0 {
            return u64::MAX;
        }
        if p >= 1.0 {
            return 0;
        }
        let u = 1.0 - self.bit_rng.random::<f64>(); // (0, 1]
        // `as` saturates at u64::MAX for the far tail.
        (u.ln() / (-p).ln_1p()).floor() as u64
    }

    fn write_garbage(&mut self, len: usize, out: &mut Vec<u8>) {
        let mut chunk = [0_u8; 256];
        let mut left = len;
        while left > 0 {
            let take = left.min(chunk.len());
            for byte in &mut chunk[..take] {
                // Every value but 0xA5, so garbage never starts a candidate by itself.
                let x: u8 = self.garbage_rng.random_range(0..u8::MAX);
                *byte = if x >= SYNC0 { x + 1 } else { x };
            }
            self.book.write_discarded(&chunk[..take], out);
            left -= take;
        }
        self.injected.garbage_bursts += 1;
        self.injected.garbage_bytes += len as u64;
    }
}

/// Recomputes both CRCs of a whole frame in place.
fn reseal(frame: &mut [u8]) {
    let len = frame.len();
    if len < HEADER_LEN + TRAILER_LEN {
        return;
    }
    let hcrc = header_crc(&frame[2..10]);
    frame[10..12].copy_from_slice(&hcrc.to_le_bytes());
    let fcrc = crc32c(&frame[2..len - TRAILER_LEN]);
    frame[len - TRAILER_LEN..].copy_from_slice(&fcrc.to_le_bytes());
}

#[cfg(test)]
mod tests {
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
