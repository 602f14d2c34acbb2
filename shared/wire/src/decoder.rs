//! Streaming frame decoder: bytes in chunks of any size in, checked frames and counted faults out.
//!
//! It follows `docs/protocol.md`'s reader rules: a frame is valid only when sync, version, `hcrc`,
//! `len` ≤ 240 and `fcrc` all hold; an invalid candidate is abandoned one byte past its `sync0`
//! (never skipping the length a bad header claims, since good frames may lie inside it);
//! CRC-valid frames whose content breaks the spec are malformed but still count for `seq`
//! accounting. The buffer is fixed (`BUFFER_LEN`) and nothing allocates after construction.

use memchr::memchr;
use serde::{Deserialize, Serialize};

use crate::crc::{crc32c, header_crc};
use crate::frame::{
    BOARD_INFO_LEN, BoardInfo, FLAG_CLOCK_RESYNC, FLAG_FIRST_AFTER_RESET, Frame, HEADER_LEN,
    MAX_CHANNELS, MAX_FRAME_LEN, MAX_PAYLOAD_LEN, SAMPLE_FIXED_LEN, SYNC0, SYNC1, Sample,
    TRAILER_LEN, TYPE_BOARD_INFO, TYPE_SAMPLE, VERSION, frame_len, max_code, sample_payload_len,
};

/// Bytes the decoder buffers at most. Any incomplete frame fits (`MAX_FRAME_LEN` = 256).
pub const BUFFER_LEN: usize = 4096;

/// Largest ADC full-scale range (`lsb_volts · 2^adc_bits`) and `|zero_volts|` a BOARD_INFO may
/// claim, V. The board's ADC sits on a few-volt supply; beyond this the frame is absurd.
pub const MAX_PLAUSIBLE_VOLTS: f64 = 1000.0;

/// What the decoder has seen since it was created. Every byte fed ends up in exactly one of:
/// a delivered or rejected CRC-valid frame, `bytes_discarded`, or the buffer.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct DecoderCounters {
    /// Bytes fed to the decoder.
    pub bytes: u64,
    /// Frames whose sync, version, header CRC, length and frame CRC held (the spec's valid
    /// frames): `sample_frames + board_info_frames + malformed_frames + duplicate_frames`.
    pub frames: u64,
    /// Well-formed SAMPLE frames delivered.
    pub sample_frames: u64,
    /// Well-formed BOARD_INFO frames delivered.
    pub board_info_frames: u64,
    /// Candidates (`A5 5A` seen) whose header CRC failed.
    pub header_crc_errors: u64,
    /// Candidates whose header held but whose frame CRC failed.
    pub frame_crc_errors: u64,
    /// Headers that held but claimed a payload over 240 bytes.
    pub length_errors: u64,
    /// Headers that held but carried a protocol version other than 1.
    pub version_errors: u64,
    /// Bytes that were not part of any valid frame.
    pub bytes_discarded: u64,
    /// Frames the board sent that never arrived, from `seq` gaps (including the frames of a new
    /// epoch missed before the first one seen after a reset).
    pub lost_frames: u64,
    /// Frames dropped because their `seq` repeated the one before.
    pub duplicate_frames: u64,
    /// Board resets seen, each counted once however many signs of it appear.
    pub board_resets: u64,
    /// CRC-valid frames whose content breaks the spec (unknown type, bad length, bad channel
    /// count, absurd BOARD_INFO); not used, but their `seq` counted.
    pub malformed_frames: u64,
    /// Channel codes outside `0..2^adc_bits`; the channel is marked invalid in that sample.
    pub code_range_errors: u64,
    /// Candidates whose header held but whose stream ended before the frame did.
    pub truncated_frames: u64,
}

/// Why a CRC-valid frame was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MalformedReason {
    /// A `type` this reader does not know (reserved in version 1).
    UnknownType(u8),
    /// A SAMPLE whose `len` is not 14 + 4·n.
    SampleLength {
        /// The claimed payload length.
        len: u16,
    },
    /// A SAMPLE or BOARD_INFO whose channel count is outside 1 to 16.
    ChannelCount(u8),
    /// A SAMPLE whose `n` differs from the last BOARD_INFO's.
    ChannelsDifferFromBoardInfo {
        /// The SAMPLE's `n`.
        n: u8,
        /// The last BOARD_INFO's `n`.
        board_n: u8,
    },
    /// A BOARD_INFO whose `len` is not 20.
    BoardInfoLength(u16),
    /// A BOARD_INFO whose ADC resolution is outside 1 to 31 bits.
    AdcBits(u8),
    /// A BOARD_INFO with a sample period of 0 µs.
    ZeroPeriod,
    /// A BOARD_INFO whose `lsb_volts` is not finite and positive, or whose full scale exceeds
    /// `MAX_PLAUSIBLE_VOLTS`.
    LsbVolts,
    /// A BOARD_INFO whose `zero_volts` is not finite or exceeds `MAX_PLAUSIBLE_VOLTS`.
    ZeroVolts,
}

/// Why a candidate or frame was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// Header CRC failed.
    HeaderCrc,
    /// Frame CRC failed.
    FrameCrc,
    /// The header claimed a payload over 240 bytes.
    Length(u16),
    /// The header carried an unsupported protocol version.
    Version(u8),
    /// The stream ended inside a frame whose header held.
    Truncated,
    /// Same `seq` as the frame before.
    Duplicate {
        /// The repeated `seq`.
        seq: u32,
    },
    /// CRC-valid, but the content breaks the spec.
    Malformed {
        /// The frame's `seq`.
        seq: u32,
        /// The frame's `type` byte.
        frame_type: u8,
        /// What was wrong.
        reason: MalformedReason,
    },
}

/// What the decoder reports, in stream order. `offset` is the byte offset in the stream (since
/// the decoder was created) of the frame or candidate concerned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A well-formed frame.
    Frame {
        /// Stream offset of the frame's `sync0`.
        offset: u64,
        /// The frame.
        frame: Frame,
    },
    /// `count` frames were lost before the frame at `offset`.
    Lost {
        /// Stream offset of the frame after the gap.
        offset: u64,
        /// Frames lost.
        count: u64,
    },
    /// The board was reset; the frame at `offset` (with `seq`) is the first seen after it.
    Reset {
        /// Stream offset of the first frame after the reset.
        offset: u64,
        /// Its `seq`.
        seq: u32,
    },
    /// A candidate or frame was rejected.
    Rejected {
        /// Stream offset of the candidate's `sync0`.
        offset: u64,
        /// Why.
        rejection: Rejection,
    },
}

/// The streaming decoder. Feed it bytes as they come; it calls back with each event.
pub struct Decoder {
    buf: Box<[u8; BUFFER_LEN]>,
    start: usize,
    end: usize,
    /// Stream offset of `buf[start]`.
    offset: u64,
    state: State,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// A decoder that learns the channel count and ADC resolution from the first BOARD_INFO.
    pub fn new() -> Self {
        Self {
            buf: Box::new([0; BUFFER_LEN]),
            start: 0,
            end: 0,
            offset: 0,
            state: State::default(),
        }
    }

    /// A decoder that checks SAMPLE frames against a channel count and ADC resolution known
    /// from the configuration, until a BOARD_INFO says otherwise.
    pub fn with_board_params(n: u8, adc_bits: u8) -> Self {
        let mut decoder = Self::new();
        decoder.state.board = Some(BoardParams { n, adc_bits });
        decoder
    }

    /// Counters since creation.
    pub fn counters(&self) -> &DecoderCounters {
        &self.state.counters
    }

    /// The last well-formed BOARD_INFO, if any.
    pub fn board_info(&self) -> Option<&BoardInfo> {
        self.state.board_info.as_ref()
    }

    /// Bytes held back waiting for the rest of a frame.
    pub fn buffered(&self) -> usize {
        self.end - self.start
    }

    /// Decodes `input`, calling `emit` for every event, and keeps an incomplete frame for later.
    pub fn feed(&mut self, mut input: &[u8], mut emit: impl FnMut(Event)) {
        self.state.counters.bytes += input.len() as u64;
        while !input.is_empty() {
            if self.start == self.end {
                // Nothing buffered: scan the caller's bytes in place and keep only the tail,
                // which is shorter than one frame.
                let used = self.state.scan(input, self.offset, false, &mut emit);
                self.offset += used as u64;
                let tail = &input[used..];
                debug_assert!(tail.len() < MAX_FRAME_LEN);
                let keep = tail.len().min(BUFFER_LEN);
                self.buf[..keep].copy_from_slice(&tail[..keep]);
                self.start = 0;
                self.end = keep;
                return;
            }
            if self.start > 0 {
                self.buf.copy_within(self.start..self.end, 0);
                self.end -= self.start;
                self.start = 0;
            }
            // After a scan fewer than MAX_FRAME_LEN bytes remain, so there is always room.
            let take = (BUFFER_LEN - self.end).min(input.len());
            self.buf[self.end..self.end + take].copy_from_slice(&input[..take]);
            self.end += take;
            input = &input[take..];
            let used = self.state.scan(
                &self.buf[self.start..self.end],
                self.offset,
                false,
                &mut emit,
            );
            self.start += used;
            self.offset += used as u64;
        }
    }

    /// The stream has ended (end of file, or the port was closed): whatever is buffered can
    /// never become a frame. Scans it to the end, so that frames inside a bad candidate's
    /// claimed length are still found, and discards the rest. Sequence tracking carries on.
    pub fn finish(&mut self, mut emit: impl FnMut(Event)) {
        let used = self.state.scan(
            &self.buf[self.start..self.end],
            self.offset,
            true,
            &mut emit,
        );
        debug_assert_eq!(used, self.end - self.start);
        self.offset += (self.end - self.start) as u64;
        self.start = 0;
        self.end = 0;
    }
}

/// What SAMPLE frames are checked against: the last BOARD_INFO, or the configuration.
#[derive(Debug, Clone, Copy)]
struct BoardParams {
    n: u8,
    adc_bits: u8,
}

#[derive(Default)]
struct State {
    counters: DecoderCounters,
    seq: SeqTracker,
    board: Option<BoardParams>,
    board_info: Option<BoardInfo>,
}

/// What the bytes at a `sync0` turned out to be.
enum Candidate {
    /// Not enough bytes yet; `header_ok` once the header has been checked.
    NeedMore { header_ok: bool },
    /// `sync1` did not follow: plain noise, counted only as discarded bytes.
    NotSync,
    /// The header or frame failed a check.
    Invalid(Rejection),
    /// A valid frame of this many bytes.
    Valid(usize),
}

fn candidate(rest: &[u8]) -> Candidate {
    match rest.get(1) {
        None => return Candidate::NeedMore { header_ok: false },
        Some(&SYNC1) => {}
        Some(_) => return Candidate::NotSync,
    }
    let Some(header) = rest.get(..HEADER_LEN) else {
        return Candidate::NeedMore { header_ok: false };
    };
    if header_crc(&header[2..10]) != u16::from_le_bytes([header[10], header[11]]) {
        return Candidate::Invalid(Rejection::HeaderCrc);
    }
    if header[2] != VERSION {
        return Candidate::Invalid(Rejection::Version(header[2]));
    }
    let len = u16::from_le_bytes([header[4], header[5]]);
    if usize::from(len) > MAX_PAYLOAD_LEN {
        return Candidate::Invalid(Rejection::Length(len));
    }
    let total = frame_len(usize::from(len));
    let Some(frame) = rest.get(..total) else {
        return Candidate::NeedMore { header_ok: true };
    };
    let (body, fcrc) = frame.split_at(total - TRAILER_LEN);
    if crc32c(&body[2..]) != u32::from_le_bytes([fcrc[0], fcrc[1], fcrc[2], fcrc[3]]) {
        return Candidate::Invalid(Rejection::FrameCrc);
    }
    Candidate::Valid(total)
}

impl State {
    /// Scans `bytes` (stream offset `base`) and returns how many were used; the rest is an
    /// incomplete candidate. With `flushing`, incomplete candidates are abandoned too.
    fn scan(
        &mut self,
        bytes: &[u8],
        base: u64,
        flushing: bool,
        emit: &mut impl FnMut(Event),
    ) -> usize {
        let mut pos = 0;
        loop {
            let Some(skip) = memchr(SYNC0, &bytes[pos..]) else {
                self.counters.bytes_discarded += (bytes.len() - pos) as u64;
                return bytes.len();
            };
            self.counters.bytes_discarded += skip as u64;
            pos += skip;
            let rest = &bytes[pos..];
            let offset = base + pos as u64;
            match candidate(rest) {
                Candidate::Valid(len) => {
                    self.frame(&rest[..len], offset, emit);
                    pos += len;
                    continue;
                }
                Candidate::NeedMore { header_ok } => {
                    if !flushing {
                        return pos;
                    }
                    if header_ok {
                        self.counters.truncated_frames += 1;
                        emit(Event::Rejected {
                            offset,
                            rejection: Rejection::Truncated,
                        });
                    }
                }
                Candidate::NotSync => {}
                Candidate::Invalid(rejection) => {
                    let counter = match rejection {
                        Rejection::HeaderCrc => &mut self.counters.header_crc_errors,
                        Rejection::Version(_) => &mut self.counters.version_errors,
                        Rejection::Length(_) => &mut self.counters.length_errors,
                        _ => &mut self.counters.frame_crc_errors,
                    };
                    *counter += 1;
                    emit(Event::Rejected { offset, rejection });
                }
            }
            // Resynchronise one byte past this sync0.
            self.counters.bytes_discarded += 1;
            pos += 1;
        }
    }

    /// Applies the reader rules to a CRC-valid frame.
    fn frame(&mut self, bytes: &[u8], offset: u64, emit: &mut impl FnMut(Event)) {
        self.counters.frames += 1;
        let frame_type = bytes[3];
        let seq = u32::from_le_bytes([bytes[6], bytes[7], bytes[8], bytes[9]]);
        let payload = &bytes[HEADER_LEN..bytes.len() - TRAILER_LEN];
        let parsed = match frame_type {
            TYPE_SAMPLE => parse_sample(seq, payload).map(Frame::Sample),
            TYPE_BOARD_INFO => parse_board_info(seq, payload).map(Frame::BoardInfo),
            other => Err(MalformedReason::UnknownType(other)),
        };
        let sample_time = match &parsed {
            Ok(Frame::Sample(s)) => Some((s.t_us, s.flags)),
            _ => None,
        };
        match self.seq.observe(seq, sample_time) {
            SeqOutcome::Duplicate => {
                self.counters.duplicate_frames += 1;
                emit(Event::Rejected {
                    offset,
                    rejection: Rejection::Duplicate { seq },
                });
                return;
            }
            SeqOutcome::Fresh { lost, reset } => {
                if reset {
                    self.counters.board_resets += 1;
                    emit(Event::Reset { offset, seq });
                }
                if lost > 0 {
                    self.counters.lost_frames += lost;
                    emit(Event::Lost {
                        offset,
                        count: lost,
                    });
                }
            }
        }
        let checked = parsed.and_then(|frame| self.check_against_board(frame));
        match checked {
            Ok(frame) => {
                match &frame {
                    Frame::Sample(_) => self.counters.sample_frames += 1,
                    Frame::BoardInfo(info) => {
                        self.counters.board_info_frames += 1;
                        self.board = Some(BoardParams {
                            n: info.n,
                            adc_bits: info.adc_bits,
                        });
                        self.board_info = Some(*info);
                    }
                }
                emit(Event::Frame { offset, frame });
            }
            Err(reason) => {
                self.counters.malformed_frames += 1;
                emit(Event::Rejected {
                    offset,
                    rejection: Rejection::Malformed {
                        seq,
                        frame_type,
                        reason,
                    },
                });
            }
        }
    }

    /// A SAMPLE must have the last BOARD_INFO's channel count, and codes within the ADC range.
    fn check_against_board(&mut self, frame: Frame) -> Result<Frame, MalformedReason> {
        let (Frame::Sample(mut sample), Some(board)) = (frame, self.board) else {
            return Ok(frame);
        };
        if sample.n != board.n {
            return Err(MalformedReason::ChannelsDifferFromBoardInfo {
                n: sample.n,
                board_n: board.n,
            });
        }
        if let Some(max) = max_code(board.adc_bits) {
            let mut invalid = 0_u16;
            for (i, &code) in sample.channel_codes().iter().enumerate() {
                if !(0..=max).contains(&code) {
                    invalid |= 1 << i;
                }
            }
            sample.invalid = invalid;
            self.counters.code_range_errors += u64::from(invalid.count_ones());
        }
        Ok(Frame::Sample(sample))
    }
}

fn le_u16(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn le_u32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    u64::from(le_u32(b, at)) | (u64::from(le_u32(b, at + 4)) << 32)
}

fn parse_sample(seq: u32, p: &[u8]) -> Result<Sample, MalformedReason> {
    let len = p.len() as u16; // ≤ 240, checked by the header
    if p.len() < sample_payload_len(1) {
        return Err(MalformedReason::SampleLength { len });
    }
    let n = p[12];
    if !(1..=MAX_CHANNELS).contains(&usize::from(n)) {
        return Err(MalformedReason::ChannelCount(n));
    }
    if p.len() != sample_payload_len(usize::from(n)) {
        return Err(MalformedReason::SampleLength { len });
    }
    let mut codes = [0_i32; MAX_CHANNELS];
    for (code, raw) in codes.iter_mut().zip(p[SAMPLE_FIXED_LEN..].chunks_exact(4)) {
        *code = i32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]]);
    }
    Ok(Sample {
        seq,
        t_us: le_u64(p, 0),
        flags: le_u16(p, 8),
        saturated: le_u16(p, 10),
        invalid: 0,
        n,
        codes,
    })
}

fn parse_board_info(seq: u32, p: &[u8]) -> Result<BoardInfo, MalformedReason> {
    if p.len() != BOARD_INFO_LEN {
        return Err(MalformedReason::BoardInfoLength(p.len() as u16));
    }
    let info = BoardInfo {
        seq,
        fw: le_u16(p, 0),
        adc_bits: p[2],
        n: p[3],
        period_us: le_u32(p, 4),
        lsb_volts: f32::from_bits(le_u32(p, 8)),
        zero_volts: f32::from_bits(le_u32(p, 12)),
        serial: le_u32(p, 16),
    };
    let Some(max) = info.max_code() else {
        return Err(MalformedReason::AdcBits(info.adc_bits));
    };
    if !(1..=MAX_CHANNELS).contains(&usize::from(info.n)) {
        return Err(MalformedReason::ChannelCount(info.n));
    }
    if info.period_us == 0 {
        return Err(MalformedReason::ZeroPeriod);
    }
    let lsb = f64::from(info.lsb_volts);
    let full_scale = lsb * (f64::from(max) + 1.0);
    if !(lsb.is_finite() && lsb > 0.0 && full_scale <= MAX_PLAUSIBLE_VOLTS) {
        return Err(MalformedReason::LsbVolts);
    }
    let zero = f64::from(info.zero_volts);
    if !(zero.is_finite() && zero.abs() <= MAX_PLAUSIBLE_VOLTS) {
        return Err(MalformedReason::ZeroVolts);
    }
    Ok(info)
}

/// Loss, duplicate and reset accounting over `seq` (and `t_us` of SAMPLE frames).
#[derive(Default)]
struct SeqTracker {
    last_seq: Option<u32>,
    /// `t_us` of the last SAMPLE of the current board epoch.
    last_t_us: Option<u64>,
}

enum SeqOutcome {
    Duplicate,
    Fresh { lost: u64, reset: bool },
}

impl SeqTracker {
    /// `sample_time`: `(t_us, flags)` when the frame is a SAMPLE that parsed.
    fn observe(&mut self, seq: u32, sample_time: Option<(u64, u16)>) -> SeqOutcome {
        let Some(last) = self.last_seq else {
            // Start-up: whatever the first frame says, it is not a reset and no loss is known.
            self.last_seq = Some(seq);
            self.last_t_us = sample_time.map(|(t, _)| t);
            return SeqOutcome::Fresh {
                lost: 0,
                reset: false,
            };
        };
        let forward = seq.wrapping_sub(last);
        if forward == 0 {
            return SeqOutcome::Duplicate;
        }
        // A wrap from 2³² − 1 to 0 is a step forward; only a reset makes `seq` go back.
        let seq_went_back = forward >= 1 << 31;
        let (time_went_back, first_after_reset) = match (sample_time, self.last_t_us) {
            (Some((t, flags)), last_t) => (
                last_t.is_some_and(|lt| t < lt) && flags & FLAG_CLOCK_RESYNC == 0,
                flags & FLAG_FIRST_AFTER_RESET != 0,
            ),
            (None, _) => (false, false),
        };
        // The first-after-reset flag marks a new reset only if this epoch already had a
        // SAMPLE; otherwise it confirms the reset already counted (by `seq` going back).
        let flagged_reset = first_after_reset && self.last_t_us.is_some();
        let reset = seq_went_back || time_went_back || flagged_reset;
        let lost = if reset {
            // The new epoch's frames 0..seq were sent and never seen.
            u64::from(seq)
        } else {
            u64::from(forward - 1)
        };
        if reset {
            self.last_t_us = None;
        }
        self.last_seq = Some(seq);
        if let Some((t, _)) = sample_time {
            self.last_t_us = Some(t);
        }
        SeqOutcome::Fresh { lost, reset }
    }
}
