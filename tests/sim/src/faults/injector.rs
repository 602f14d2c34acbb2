//! The injector: the board's frames passed through or spoiled as the plan says.

use ins_wire::DecoderCounters;
use ins_wire::crc::{crc32c, header_crc};
use ins_wire::frame::{
    FLAG_FIRST_AFTER_RESET, HEADER_LEN, MAX_CHANNELS, MAX_FRAME_LEN, MAX_PAYLOAD_LEN, SYNC0,
    TRAILER_LEN, TYPE_BOARD_INFO, TYPE_SAMPLE, VERSION, encode_raw,
};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::board::Board;
use crate::sensors::component_rng;

use super::model::{Bookkeeping, Content, InFrame, Variant, le_u32, split_frame};
use super::model::{FrameInputError, InjectedFaults};
use super::{
    DspFaultPlan, FAULT_COMPONENT, FaultSpecError, STREAM_BITS, STREAM_BOARD, STREAM_FRAMES,
    STREAM_GARBAGE,
};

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

    pub(super) fn draw(&mut self, rate: f64) -> bool {
        rate > 0.0 && self.frame_rng.random::<f64>() < rate
    }

    pub(super) fn frame(&mut self, frame: &InFrame<'_>, out: &mut Vec<u8>) {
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
    pub(super) fn rewrite(&mut self, frame: &InFrame<'_>, variant: Variant) -> usize {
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
    pub(super) fn malformed(&mut self, frame: &InFrame<'_>) -> usize {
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
    pub(super) fn send(
        &mut self,
        len: usize,
        variant: Variant,
        content: Content,
        out: &mut Vec<u8>,
    ) {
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
    pub(super) fn draw_error_gap(&mut self) -> u64 {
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

    pub(super) fn write_garbage(&mut self, len: usize, out: &mut Vec<u8>) {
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
pub(super) fn reseal(frame: &mut [u8]) {
    let len = frame.len();
    if len < HEADER_LEN + TRAILER_LEN {
        return;
    }
    let hcrc = header_crc(&frame[2..10]);
    frame[10..12].copy_from_slice(&hcrc.to_le_bytes());
    let fcrc = crc32c(&frame[2..len - TRAILER_LEN]);
    frame[len - TRAILER_LEN..].copy_from_slice(&fcrc.to_le_bytes());
}
