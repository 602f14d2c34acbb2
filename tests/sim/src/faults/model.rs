//! The counters a correct reader must report, kept by the injector's own bookkeeping of what
//! it wrote and the reader rules of `docs/protocol.md` (never by running a decoder).

use ins_wire::DecoderCounters;
use ins_wire::crc::{crc32c, header_crc};
use ins_wire::frame::{
    BOARD_INFO_LEN, FLAG_CLOCK_RESYNC, FLAG_FIRST_AFTER_RESET, HEADER_LEN, MAX_CHANNELS,
    MAX_PAYLOAD_LEN, SYNC0, SYNC1, TRAILER_LEN, TYPE_BOARD_INFO, TYPE_SAMPLE, VERSION, max_code,
    sample_payload_len,
};

use crate::board::plausible_volts;

use super::CANDIDATE_HEADER_LEN;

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
pub(super) enum Content {
    Sample,
    BoardInfo,
    Malformed,
}

/// How a frame is rewritten before it goes on the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Variant {
    AsIs,
    Malformed,
    Version,
    Oversize,
}

/// A frame of the input, checked.
#[derive(Debug, Clone, Copy)]
pub(super) struct InFrame<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) frame_type: u8,
    pub(super) seq: u32,
    pub(super) flags: u16,
}

pub(super) fn le_u16(b: &[u8], at: usize) -> u16 {
    b.get(at..at + 2)
        .and_then(|s| s.try_into().ok())
        .map_or(0, u16::from_le_bytes)
}

pub(super) fn le_u32(b: &[u8], at: usize) -> u32 {
    b.get(at..at + 4)
        .and_then(|s| s.try_into().ok())
        .map_or(0, u32::from_le_bytes)
}

pub(super) fn le_u64(b: &[u8], at: usize) -> u64 {
    b.get(at..at + 8)
        .and_then(|s| s.try_into().ok())
        .map_or(0, u64::from_le_bytes)
}

/// Splits the first frame off `input` and checks it is one a board writes: valid sync,
/// version, CRCs and length, a SAMPLE of 1 to 16 channels with `len` = 14 + 4·n or a sane
/// BOARD_INFO.
pub(super) fn split_frame(
    input: &[u8],
    offset: usize,
) -> Result<(InFrame<'_>, &[u8]), FrameInputError> {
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
pub(super) struct ReaderModel {
    pub(super) last_seq: Option<u32>,
    /// `t_us` of the last SAMPLE of the current board epoch.
    pub(super) last_t_us: Option<u64>,
    /// `(n, adc_bits)` of the last well-formed BOARD_INFO.
    pub(super) board: Option<(u8, u8)>,
}

impl ReaderModel {
    pub(super) fn deliver(&mut self, frame: &[u8], content: Content, c: &mut DecoderCounters) {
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
pub(super) const RECENT_LEN: usize = 16;
/// Most candidates awaiting bytes at once. Those awaiting their header start in the last 11
/// bytes, two apart at least (6); those whose header held are almost always a spoiled frame's
/// own start and resolve when its last byte is written.
pub(super) const MAX_PENDING: usize = 32;

/// An `A5 5A` in discarded bytes: a reader checks it as a frame start.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Candidate {
    /// Stream offset of its `0xA5`.
    pub(super) start: u64,
    pub(super) stage: Stage,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) enum Stage {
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
pub(super) struct Bookkeeping {
    pub(super) counters: DecoderCounters,
    pub(super) reader: ReaderModel,
    /// The last byte written was discarded and is `0xA5`: a `0x5A` next makes a candidate.
    pub(super) discarded_a5: bool,
    /// The last `RECENT_LEN` bytes written, at `offset % RECENT_LEN`.
    pub(super) recent: [u8; RECENT_LEN],
    pub(super) pending: [Candidate; MAX_PENDING],
    pub(super) pending_len: usize,
    /// Pending candidates still without a complete header.
    pub(super) headers_pending: usize,
}

impl Bookkeeping {
    /// A frame that arrives intact: the reader rules decide what it counts as.
    pub(super) fn write_intact(&mut self, frame: &[u8], content: Content, out: &mut Vec<u8>) {
        self.write(frame, false, out);
        self.reader.deliver(frame, content, &mut self.counters);
    }

    /// Bytes no reader can take as a frame (garbage, spoiled frames, cut frames): every
    /// `A5 5A` in them is a candidate that a reader checks and rejects.
    pub(super) fn write_discarded(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        self.write(bytes, true, out);
        self.counters.bytes_discarded += bytes.len() as u64;
    }

    pub(super) fn write(&mut self, bytes: &[u8], discarded: bool, out: &mut Vec<u8>) {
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

    pub(super) fn remember(&mut self, offset: u64, byte: u8) {
        self.recent[(offset % RECENT_LEN as u64) as usize] = byte;
    }

    pub(super) fn add(&mut self, start: u64) {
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
    pub(super) fn read_headers(&mut self, offset: u64) {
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
    pub(super) fn resolve_frames(&mut self) {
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

    pub(super) fn compact(&mut self, mut keep: impl FnMut(&Candidate) -> bool) {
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
    pub(super) fn at_end(&self) -> DecoderCounters {
        let mut counters = self.counters;
        counters.truncated_frames += self.pending[..self.pending_len]
            .iter()
            .filter(|c| matches!(c.stage, Stage::Frame { .. }))
            .count() as u64;
        counters
    }
}
