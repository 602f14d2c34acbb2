//! Frame layout of `docs/protocol.md` version 1, the decoded frame types, and the encoder.
//!
//! All multi-byte fields are little-endian with no padding. A frame is
//! `sync0 sync1 version type len(u16) seq(u32) hcrc(u16) payload[len] fcrc(u32)`.

use crate::crc::{crc32c, header_crc};

/// First sync byte.
pub const SYNC0: u8 = 0xA5;
/// Second sync byte.
pub const SYNC1: u8 = 0x5A;
/// The protocol version this crate reads and writes.
pub const VERSION: u8 = 1;
/// Bytes before the payload: sync, version, type, len, seq, hcrc.
pub const HEADER_LEN: usize = 12;
/// Bytes of the trailing `fcrc`.
pub const TRAILER_LEN: usize = 4;
/// Largest payload a valid frame may claim.
pub const MAX_PAYLOAD_LEN: usize = 240;
/// Largest valid frame in bytes.
pub const MAX_FRAME_LEN: usize = HEADER_LEN + MAX_PAYLOAD_LEN + TRAILER_LEN;
/// Most channels a SAMPLE frame may carry.
pub const MAX_CHANNELS: usize = 16;

/// `type` byte of a SAMPLE frame.
pub const TYPE_SAMPLE: u8 = 0x01;
/// `type` byte of a BOARD_INFO frame.
pub const TYPE_BOARD_INFO: u8 = 0x02;

/// Payload bytes of a SAMPLE before the codes: `t_us`, `flags`, `saturated`, `n`, reserved.
pub const SAMPLE_FIXED_LEN: usize = 14;
/// Payload length of a BOARD_INFO frame.
pub const BOARD_INFO_LEN: usize = 20;

/// SAMPLE `flags` bit 0: a conversion was lost inside the board (ADC overrun).
pub const FLAG_ADC_OVERRUN: u16 = 1 << 0;
/// SAMPLE `flags` bit 1: the board clock was resynchronised, `t_us` may step.
pub const FLAG_CLOCK_RESYNC: u16 = 1 << 1;
/// SAMPLE `flags` bit 2: first sample after a board reset.
pub const FLAG_FIRST_AFTER_RESET: u16 = 1 << 2;
/// The flag bits version 1 defines; the others are reserved and ignored when reading.
pub const FLAGS_DEFINED: u16 = FLAG_ADC_OVERRUN | FLAG_CLOCK_RESYNC | FLAG_FIRST_AFTER_RESET;

/// Payload length of a SAMPLE with `n` channels: L = 14 + 4·n.
pub const fn sample_payload_len(n: usize) -> usize {
    SAMPLE_FIXED_LEN + 4 * n
}

/// Frame length of a payload of `len` bytes: 16 + len (so 30 + 4·n for a SAMPLE).
pub const fn frame_len(payload_len: usize) -> usize {
    HEADER_LEN + payload_len + TRAILER_LEN
}

/// One ADC conversion instant, as the board sent it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// Frame counter since board reset, over all frame types.
    pub seq: u32,
    /// Board time of the conversion, µs since board reset.
    pub t_us: u64,
    /// `FLAG_*` bits; reserved bits are kept as received but carry no meaning.
    pub flags: u16,
    /// Bit i set: channel i was at an ADC rail.
    pub saturated: u16,
    /// Bit i set: channel i's code is outside `0..2^adc_bits` and must not be used.
    /// Set by the decoder, not sent by the board.
    pub invalid: u16,
    /// Channel count, 1 to 16.
    pub n: u8,
    /// ADC codes; only the first `n` are meaningful, the rest are 0.
    pub codes: [i32; MAX_CHANNELS],
}

impl Sample {
    /// The codes of the `n` channels present.
    pub fn channel_codes(&self) -> &[i32] {
        &self.codes[..usize::from(self.n).min(MAX_CHANNELS)]
    }
}

/// The board's self-description, sent after reset and then once a second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardInfo {
    /// Frame counter of this frame.
    pub seq: u32,
    /// Firmware version, major in the high byte.
    pub fw: u16,
    /// ADC resolution in bits: codes run from 0 to 2^adc_bits − 1.
    pub adc_bits: u8,
    /// Channel count of the SAMPLE frames.
    pub n: u8,
    /// Sample period, µs.
    pub period_us: u32,
    /// Volts per ADC code.
    pub lsb_volts: f32,
    /// Volts at code 0.
    pub zero_volts: f32,
    /// Board serial number.
    pub serial: u32,
}

impl BoardInfo {
    /// Voltage of an ADC code: `zero_volts + code · lsb_volts` (docs/protocol.md), in V.
    pub fn volts(&self, code: i32) -> f64 {
        f64::from(self.zero_volts) + f64::from(code) * f64::from(self.lsb_volts)
    }

    /// Largest valid code, 2^adc_bits − 1; `None` when `adc_bits` is out of 1..=31.
    pub fn max_code(&self) -> Option<i32> {
        max_code(self.adc_bits)
    }
}

/// Largest code of an `adc_bits`-bit ADC sent as i32; `None` outside 1..=31 bits.
pub fn max_code(adc_bits: u8) -> Option<i32> {
    if (1..=31).contains(&adc_bits) {
        Some(((1_u32 << adc_bits) - 1) as i32)
    } else {
        None
    }
}

/// A well-formed frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Frame {
    /// A SAMPLE frame.
    Sample(Sample),
    /// A BOARD_INFO frame.
    BoardInfo(BoardInfo),
}

impl Frame {
    /// The frame's `seq`.
    pub fn seq(&self) -> u32 {
        match self {
            Frame::Sample(s) => s.seq,
            Frame::BoardInfo(b) => b.seq,
        }
    }
}

/// Why a frame could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The payload is longer than the 240 bytes a frame may carry.
    #[error("payload of {0} bytes exceeds the 240-byte limit")]
    PayloadTooLong(usize),
    /// The output buffer cannot hold the frame.
    #[error("output buffer of {have} bytes cannot hold a {need}-byte frame")]
    BufferTooSmall {
        /// Bytes the frame needs.
        need: usize,
        /// Bytes the buffer has.
        have: usize,
    },
    /// A SAMPLE must carry 1 to 16 channels.
    #[error("a SAMPLE carries 1 to 16 channels, not {0}")]
    ChannelCount(u8),
}

/// Writes a frame of any `frame_type` with an arbitrary payload into `out`, with correct
/// CRCs, and returns its length. Used for the defined types below, and by the simulator and
/// tests to write reserved types or malformed payloads that a reader must reject.
pub fn encode_raw(
    frame_type: u8,
    seq: u32,
    payload: &[u8],
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    if payload.len() > MAX_PAYLOAD_LEN {
        return Err(EncodeError::PayloadTooLong(payload.len()));
    }
    let total = frame_len(payload.len());
    let Some(frame) = out.get_mut(..total) else {
        return Err(EncodeError::BufferTooSmall {
            need: total,
            have: out.len(),
        });
    };
    frame[0] = SYNC0;
    frame[1] = SYNC1;
    frame[2] = VERSION;
    frame[3] = frame_type;
    // Cannot truncate: checked against MAX_PAYLOAD_LEN above.
    frame[4..6].copy_from_slice(&(payload.len() as u16).to_le_bytes());
    frame[6..10].copy_from_slice(&seq.to_le_bytes());
    let hcrc = header_crc(&frame[2..10]);
    frame[10..12].copy_from_slice(&hcrc.to_le_bytes());
    frame[HEADER_LEN..HEADER_LEN + payload.len()].copy_from_slice(payload);
    let fcrc = crc32c(&frame[2..HEADER_LEN + payload.len()]);
    frame[HEADER_LEN + payload.len()..].copy_from_slice(&fcrc.to_le_bytes());
    Ok(total)
}

/// Writes a SAMPLE frame into `out` and returns its length (30 + 4·n). `invalid` is ignored:
/// it is the reader's judgement, not a field of the wire format.
pub fn encode_sample(sample: &Sample, out: &mut [u8]) -> Result<usize, EncodeError> {
    let n = usize::from(sample.n);
    if !(1..=MAX_CHANNELS).contains(&n) {
        return Err(EncodeError::ChannelCount(sample.n));
    }
    let mut payload = [0_u8; sample_payload_len(MAX_CHANNELS)];
    payload[0..8].copy_from_slice(&sample.t_us.to_le_bytes());
    payload[8..10].copy_from_slice(&sample.flags.to_le_bytes());
    payload[10..12].copy_from_slice(&sample.saturated.to_le_bytes());
    payload[12] = sample.n;
    payload[13] = 0;
    for (chunk, code) in payload[SAMPLE_FIXED_LEN..]
        .chunks_exact_mut(4)
        .zip(sample.channel_codes())
    {
        chunk.copy_from_slice(&code.to_le_bytes());
    }
    encode_raw(
        TYPE_SAMPLE,
        sample.seq,
        &payload[..sample_payload_len(n)],
        out,
    )
}

/// Writes a BOARD_INFO frame into `out` and returns its length (36).
pub fn encode_board_info(info: &BoardInfo, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut payload = [0_u8; BOARD_INFO_LEN];
    payload[0..2].copy_from_slice(&info.fw.to_le_bytes());
    payload[2] = info.adc_bits;
    payload[3] = info.n;
    payload[4..8].copy_from_slice(&info.period_us.to_le_bytes());
    payload[8..12].copy_from_slice(&info.lsb_volts.to_le_bytes());
    payload[12..16].copy_from_slice(&info.zero_volts.to_le_bytes());
    payload[16..20].copy_from_slice(&info.serial.to_le_bytes());
    encode_raw(TYPE_BOARD_INFO, info.seq, &payload, out)
}

/// Writes either frame type into `out` and returns its length.
pub fn encode(frame: &Frame, out: &mut [u8]) -> Result<usize, EncodeError> {
    match frame {
        Frame::Sample(s) => encode_sample(s, out),
        Frame::BoardInfo(b) => encode_board_info(b, out),
    }
}

/// Encodes a frame into a new `Vec` (for tests, tools and the simulator; not the hot path).
pub fn encode_to_vec(frame: &Frame) -> Result<Vec<u8>, EncodeError> {
    let mut buf = [0_u8; MAX_FRAME_LEN];
    let len = encode(frame, &mut buf)?;
    Ok(buf[..len].to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        s.split_whitespace()
            .map(|b| u8::from_str_radix(b, 16).unwrap())
            .collect()
    }

    /// docs/protocol.md test vector 1.
    pub(crate) const BOARD_INFO_VECTOR: &str = "a5 5a 01 02 14 00 00 00 00 00 2b 0a 02 01 10 04 24 f4 00 00 00 00 a0 38 00 00 00 00 ee ff c0 00 f9 f4 d2 bf";
    /// docs/protocol.md test vector 2.
    pub(crate) const SAMPLE_VECTOR: &str = "a5 5a 01 01 1e 00 01 00 00 00 1f 22 24 f4 00 00 00 00 00 00 00 00 00 00 04 00 00 80 00 00 00 40 00 00 40 9c 00 00 66 66 00 00 e6 0c f9 50";

    pub(crate) fn vector_board_info() -> BoardInfo {
        BoardInfo {
            seq: 0,
            fw: 0x0102,
            adc_bits: 16,
            n: 4,
            period_us: 62_500,
            lsb_volts: 5.0 / 65_536.0,
            zero_volts: 0.0,
            serial: 0x00C0_FFEE,
        }
    }

    pub(crate) fn vector_sample() -> Sample {
        let mut codes = [0; MAX_CHANNELS];
        codes[..4].copy_from_slice(&[32_768, 16_384, 40_000, 26_214]);
        Sample {
            seq: 1,
            t_us: 62_500,
            flags: 0,
            saturated: 0,
            invalid: 0,
            n: 4,
            codes,
        }
    }

    #[test]
    fn encodes_the_board_info_test_vector() {
        let bytes = encode_to_vec(&Frame::BoardInfo(vector_board_info())).unwrap();
        assert_eq!(bytes, hex(BOARD_INFO_VECTOR));
        assert_eq!(bytes.len(), frame_len(BOARD_INFO_LEN));
    }

    #[test]
    fn encodes_the_sample_test_vector() {
        let bytes = encode_to_vec(&Frame::Sample(vector_sample())).unwrap();
        assert_eq!(bytes, hex(SAMPLE_VECTOR));
        assert_eq!(bytes.len(), 30 + 4 * 4);
    }

    #[test]
    fn board_info_volts_follow_the_spec_formula() {
        let info = vector_board_info();
        assert_eq!(info.volts(0), 0.0);
        assert_eq!(info.volts(32_768), 2.5);
        assert_eq!(info.max_code(), Some(65_535));
    }

    #[test]
    fn encoder_refuses_what_the_protocol_cannot_carry() {
        let mut out = [0_u8; MAX_FRAME_LEN];
        assert_eq!(
            encode_raw(TYPE_SAMPLE, 0, &[0; 241], &mut out),
            Err(EncodeError::PayloadTooLong(241))
        );
        let mut small = [0_u8; 20];
        assert_eq!(
            encode(&Frame::Sample(vector_sample()), &mut small),
            Err(EncodeError::BufferTooSmall { need: 46, have: 20 })
        );
        let mut s = vector_sample();
        s.n = 17;
        assert_eq!(
            encode_sample(&s, &mut out),
            Err(EncodeError::ChannelCount(17))
        );
        s.n = 0;
        assert_eq!(
            encode_sample(&s, &mut out),
            Err(EncodeError::ChannelCount(0))
        );
    }

    #[test]
    fn max_code_covers_only_representable_resolutions() {
        assert_eq!(max_code(0), None);
        assert_eq!(max_code(1), Some(1));
        assert_eq!(max_code(24), Some(0xFF_FFFF));
        assert_eq!(max_code(31), Some(i32::MAX));
        assert_eq!(max_code(32), None);
    }
}
