//! The DSP board: frames each ADC conversion as `docs/protocol.md` (version 1) says.
//!
//! The board's crystal runs fast or slow against true time by `clock_error_ppm`
//! (`t_board = t_true · (1 + ppm·10⁻⁶)` from its reset), so a reader must learn the rate of the
//! board clock as well as its offset. Conversions happen every `period_us` of *board* time;
//! [`Board::next_conversion_s`] says when in true time. A BOARD_INFO goes out right after reset
//! and then before the first conversion of each further second of board time. The faults the
//! board itself can have are methods: [`Board::reset`], [`Board::jump_clock`] and
//! [`Board::overrun_next`].

use ins_config::Config;
use ins_wire::decoder::MAX_PLAUSIBLE_VOLTS;
use ins_wire::frame::{
    BoardInfo, FLAG_ADC_OVERRUN, FLAG_CLOCK_RESYNC, FLAG_FIRST_AFTER_RESET, MAX_FRAME_LEN, Sample,
    encode_board_info, encode_sample,
};

use crate::sensors::{Adc, ChannelCodes, MAX_CHANNELS};

/// Firmware version the simulated board reports (major in the high byte): 1.2.
pub const DEFAULT_FW: u16 = 0x0102;
/// Serial number the simulated board reports.
pub const DEFAULT_SERIAL: u32 = 0x00C0_FFEE;
/// Default crystal error, ppm: the board clock gains 35 µs per second, well inside a cheap
/// crystal's tolerance and large enough that a reader which learns only the clock offset
/// drifts by a sample period (at 1 kHz) within half a minute.
pub const DEFAULT_CLOCK_ERROR_PPM: f64 = 35.0;
/// Largest crystal error accepted, ppm (1 %; real crystals are within ±100 ppm).
pub const MAX_CLOCK_ERROR_PPM: f64 = 10_000.0;
/// Longest uptime accepted, s (about 317 years): board time in µs stays exact in an f64.
pub const MAX_UPTIME_S: f64 = 1e10;

const US_PER_S: u64 = 1_000_000;

/// What the board is and how it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardParams {
    /// Channel count `n` of the SAMPLE frames, 1 to 16.
    pub n: u8,
    /// ADC resolution in bits, 1 to 31.
    pub adc_bits: u8,
    /// Volts per ADC code, V (sent as f32 in BOARD_INFO).
    pub lsb_volts: f64,
    /// Volts at code 0, V (sent as f32 in BOARD_INFO).
    pub zero_volts: f64,
    /// Sample period, µs of board time.
    pub period_us: u32,
    /// Board serial number.
    pub serial: u32,
    /// Firmware version, major in the high byte.
    pub fw: u16,
    /// How fast the board's crystal runs against true time, ppm (positive: fast).
    pub clock_error_ppm: f64,
    /// How long the board has been running when the simulation starts (true time 0), s. 0 is a
    /// power-up at 0 s: the stream starts with BOARD_INFO `seq` 0 and SAMPLE `seq` 1 with flag
    /// bit 2. Otherwise the stream starts in the middle of the board's life, `seq` and `t_us`
    /// far from 0 (`seq` may even wrap during the run).
    pub uptime_s: f64,
}

impl BoardParams {
    /// The board of `config`: its channel count and period, the ADC of [`Adc::from_config`]
    /// (the protocol's test-vector ADC when `[board.adc]` is absent), and the defaults for the
    /// rest (firmware [`DEFAULT_FW`], serial [`DEFAULT_SERIAL`], [`DEFAULT_CLOCK_ERROR_PPM`],
    /// power-up at 0 s).
    pub fn from_config(config: &Config) -> Self {
        let board = config.board();
        Self::new(board.channels, board.period_us, Adc::from_config(config))
    }

    /// A board with `n` channels, `period_us` and `adc`, and the defaults for the rest.
    pub fn new(n: u8, period_us: u32, adc: Adc) -> Self {
        Self {
            n,
            adc_bits: adc.bits,
            lsb_volts: adc.lsb_volts,
            zero_volts: adc.zero_volts,
            period_us,
            serial: DEFAULT_SERIAL,
            fw: DEFAULT_FW,
            clock_error_ppm: DEFAULT_CLOCK_ERROR_PPM,
            uptime_s: 0.0,
        }
    }

    /// The BOARD_INFO these parameters make (with `seq` 0).
    pub fn board_info(&self) -> BoardInfo {
        BoardInfo {
            seq: 0,
            fw: self.fw,
            adc_bits: self.adc_bits,
            n: self.n,
            period_us: self.period_us,
            lsb_volts: self.lsb_volts as f32,
            zero_volts: self.zero_volts as f32,
            serial: self.serial,
        }
    }

    /// Checks that every frame the board would send is one a reader accepts.
    fn validate(&self) -> Result<(), BoardParamsError> {
        if !(1..=MAX_CHANNELS).contains(&usize::from(self.n)) {
            return Err(BoardParamsError::Channels(self.n));
        }
        let Some(max_code) = ins_wire::frame::max_code(self.adc_bits) else {
            return Err(BoardParamsError::AdcBits(self.adc_bits));
        };
        if self.period_us == 0 {
            return Err(BoardParamsError::Period);
        }
        // Judged as sent: as f32.
        let (lsb_ok, zero_ok) =
            plausible_volts(max_code, self.lsb_volts as f32, self.zero_volts as f32);
        if !lsb_ok {
            return Err(BoardParamsError::LsbVolts(self.lsb_volts));
        }
        if !zero_ok {
            return Err(BoardParamsError::ZeroVolts(self.zero_volts));
        }
        if !(self.clock_error_ppm.is_finite() && self.clock_error_ppm.abs() <= MAX_CLOCK_ERROR_PPM)
        {
            return Err(BoardParamsError::ClockError(self.clock_error_ppm));
        }
        if !(self.uptime_s.is_finite() && (0.0..=MAX_UPTIME_S).contains(&self.uptime_s)) {
            return Err(BoardParamsError::Uptime(self.uptime_s));
        }
        Ok(())
    }
}

/// Whether a BOARD_INFO's `lsb_volts` and `zero_volts` are ones a reader accepts (finite, a
/// positive LSB, full scale and zero within `MAX_PLAUSIBLE_VOLTS`), for an ADC whose largest
/// code is `max_code`.
pub(crate) fn plausible_volts(max_code: i32, lsb_volts: f32, zero_volts: f32) -> (bool, bool) {
    let lsb = f64::from(lsb_volts);
    let full_scale = lsb * (f64::from(max_code) + 1.0);
    let zero = f64::from(zero_volts);
    (
        lsb.is_finite() && lsb > 0.0 && full_scale <= MAX_PLAUSIBLE_VOLTS,
        zero.is_finite() && zero.abs() <= MAX_PLAUSIBLE_VOLTS,
    )
}

/// Why [`Board::new`] refused its parameters: the board would send frames a reader rejects.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BoardParamsError {
    /// `n` outside 1 to 16.
    #[error("channel count {0} is outside 1 to 16")]
    Channels(u8),
    /// ADC resolution outside 1 to 31 bits.
    #[error("ADC resolution of {0} bits is outside 1 to 31")]
    AdcBits(u8),
    /// A sample period of 0 µs.
    #[error("the sample period must be at least 1 µs")]
    Period,
    /// `lsb_volts` not finite and positive, or a full scale over 1000 V.
    #[error("lsb_volts {0} V must be finite and positive with a full scale of at most 1000 V")]
    LsbVolts(f64),
    /// `zero_volts` not finite or beyond ±1000 V.
    #[error("zero_volts {0} V must be finite and within ±1000 V")]
    ZeroVolts(f64),
    /// Crystal error not finite or beyond ±10 000 ppm.
    #[error("clock error {0} ppm must be finite and within ±10000 ppm")]
    ClockError(f64),
    /// Uptime negative, not finite or beyond 10¹⁰ s.
    #[error("uptime {0} s must be finite, from 0 to 1e10 s")]
    Uptime(f64),
}

/// The simulated board. Call [`Board::next_conversion_s`] for when the next conversion
/// happens, sample the sensors at that instant, then [`Board::convert`].
#[derive(Debug, Clone)]
pub struct Board {
    params: BoardParams,
    /// Board seconds per true second, 1 + ppm·10⁻⁶.
    clock_rate: f64,
    /// True time at which this epoch's oscillator count was 0, s.
    epoch_start_s: f64,
    /// Index of the next conversion since the reset.
    conversion: u64,
    /// `seq` of the next frame.
    seq: u32,
    /// Sum of the clock steps since the reset, µs.
    clock_step_us: i64,
    /// Oscillator time (µs since reset, without clock steps) at or after which the next
    /// BOARD_INFO is due.
    next_info_us: u64,
    /// Flags for the next SAMPLE.
    pending_flags: u16,
    /// The next conversion is lost inside the board.
    lose_next: bool,
    frame: [u8; MAX_FRAME_LEN],
}

impl Board {
    /// A board that powered up `params.uptime_s` before true time 0.
    pub fn new(params: BoardParams) -> Result<Self, BoardParamsError> {
        params.validate()?;
        let clock_rate = 1.0 + params.clock_error_ppm * 1e-6;
        let period_us = u64::from(params.period_us);
        // The first conversion at or after true time 0, counted from power-up.
        let uptime_board_us = params.uptime_s * 1e6 * clock_rate;
        let first = (uptime_board_us / period_us as f64).ceil() as u64;
        let mut board = Self {
            params,
            clock_rate,
            epoch_start_s: -params.uptime_s,
            conversion: first,
            seq: 0,
            clock_step_us: 0,
            next_info_us: 0,
            pending_flags: FLAG_FIRST_AFTER_RESET,
            lose_next: false,
            frame: [0; MAX_FRAME_LEN],
        };
        if first > 0 {
            // Frames sent before: one SAMPLE per conversion, and the BOARD_INFO of each
            // second j ≥ 0 whose first conversion (the first k with k·P ≥ j·10⁶) came before.
            let last_us = (first - 1).saturating_mul(period_us);
            let infos = last_us / US_PER_S + 1;
            // seq wraps at 2³²: keeping the low 32 bits is the wrap.
            board.seq = first.wrapping_add(infos) as u32;
            board.next_info_us = infos.saturating_mul(US_PER_S);
            board.pending_flags = 0;
        }
        Ok(board)
    }

    /// The parameters.
    pub fn params(&self) -> &BoardParams {
        &self.params
    }

    /// True time of the next conversion, s.
    pub fn next_conversion_s(&self) -> f64 {
        self.epoch_start_s + self.oscillator_us() as f64 * 1e-6 / self.clock_rate
    }

    /// Board time the next conversion's SAMPLE will carry (`t_us`), µs since the board's reset.
    pub fn next_t_us(&self) -> u64 {
        let t = i128::from(self.oscillator_us()) + i128::from(self.clock_step_us);
        // A backward clock step cannot take board time below 0: the counter is unsigned.
        u64::try_from(t.max(0)).unwrap_or(u64::MAX)
    }

    /// `seq` of the next frame.
    pub fn next_seq(&self) -> u32 {
        self.seq
    }

    /// Oscillator time of the next conversion: µs since reset, clock steps left out.
    fn oscillator_us(&self) -> u64 {
        self.conversion
            .saturating_mul(u64::from(self.params.period_us))
    }

    /// Performs the next conversion with `codes` and appends its frames to `out`: a BOARD_INFO
    /// when one is due, then the SAMPLE (none when the conversion is lost to an overrun). The
    /// board sends its own `n` channels from `codes.codes`; `codes.n` is not consulted.
    pub fn convert(&mut self, codes: &ChannelCodes, out: &mut Vec<u8>) {
        let oscillator_us = self.oscillator_us();
        if oscillator_us >= self.next_info_us {
            let info = BoardInfo {
                seq: self.seq,
                ..self.params.board_info()
            };
            // Cannot fail: the buffer holds any frame.
            if let Ok(len) = encode_board_info(&info, &mut self.frame) {
                out.extend_from_slice(&self.frame[..len]);
            }
            self.seq = self.seq.wrapping_add(1);
            self.next_info_us = (oscillator_us / US_PER_S + 1).saturating_mul(US_PER_S);
        }
        if self.lose_next {
            self.lose_next = false;
            self.pending_flags |= FLAG_ADC_OVERRUN;
        } else {
            let n = usize::from(self.params.n);
            let mut sample_codes = [0; MAX_CHANNELS];
            sample_codes[..n].copy_from_slice(&codes.codes[..n]);
            let channel_mask = u16::try_from((1_u32 << n) - 1).unwrap_or(u16::MAX);
            let sample = Sample {
                seq: self.seq,
                t_us: self.next_t_us(),
                flags: self.pending_flags,
                saturated: codes.saturated & channel_mask,
                invalid: 0,
                n: self.params.n,
                codes: sample_codes,
            };
            // Cannot fail: n is validated in `new` and the buffer holds any frame.
            if let Ok(len) = encode_sample(&sample, &mut self.frame) {
                out.extend_from_slice(&self.frame[..len]);
            }
            self.seq = self.seq.wrapping_add(1);
            self.pending_flags = 0;
        }
        self.conversion = self.conversion.saturating_add(1);
    }

    /// Resets the board between the last conversion and the next: the next conversion (at the
    /// same true time) is conversion 0 of a new epoch, `seq` and `t_us` start again from 0, a
    /// BOARD_INFO goes first, and the first SAMPLE carries flag bit 2. Pending clock steps and
    /// overruns are forgotten with the rest of the board's state.
    pub fn reset(&mut self) {
        self.epoch_start_s = self.next_conversion_s();
        self.conversion = 0;
        self.seq = 0;
        self.clock_step_us = 0;
        self.next_info_us = 0;
        self.pending_flags = FLAG_FIRST_AFTER_RESET;
        self.lose_next = false;
    }

    /// Steps the board clock by `delta_us` (a resynchronisation): every later `t_us` is shifted
    /// by it (never below 0) and the next SAMPLE carries flag bit 1. The conversions keep their
    /// true times: only the counter steps, not the crystal.
    pub fn jump_clock(&mut self, delta_us: i64) {
        self.clock_step_us = self.clock_step_us.saturating_add(delta_us);
        self.pending_flags |= FLAG_CLOCK_RESYNC;
    }

    /// The next conversion is lost inside the board (ADC overrun): it sends no SAMPLE for it,
    /// and the SAMPLE after carries flag bit 0 with `t_us` two periods after the last one.
    pub fn overrun_next(&mut self) {
        self.lose_next = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BoardParams {
        BoardParams::new(4, 62_500, Adc::DEFAULT)
    }

    #[test]
    fn power_up_sends_the_protocol_test_vectors_layout() {
        let mut p = params();
        p.clock_error_ppm = 0.0;
        let mut board = Board::new(p).unwrap();
        let mut out = Vec::new();
        let mut codes = ChannelCodes {
            n: 4,
            codes: [0; MAX_CHANNELS],
            saturated: 0,
        };
        codes.codes[..4].copy_from_slice(&[32_768, 16_384, 40_000, 26_214]);
        assert_eq!(board.next_conversion_s(), 0.0);
        board.convert(&codes, &mut out);
        // BOARD_INFO seq 0: exactly the spec's first test vector.
        let info = ins_wire::frame::encode_to_vec(&ins_wire::Frame::BoardInfo(BoardInfo {
            seq: 0,
            fw: 0x0102,
            adc_bits: 16,
            n: 4,
            period_us: 62_500,
            lsb_volts: 5.0 / 65_536.0,
            zero_volts: 0.0,
            serial: 0x00C0_FFEE,
        }))
        .unwrap();
        assert_eq!(&out[..36], &info[..]);
        assert_eq!(out.len(), 36 + 46);
        out.clear();
        board.convert(&codes, &mut out);
        // The second conversion is the spec's second test vector (seq 2 here, no flags).
        assert_eq!(out.len(), 46);
        assert_eq!(out[6], 2);
        assert_eq!(&out[12..20], &62_500_u64.to_le_bytes());
    }

    #[test]
    fn refuses_boards_a_reader_would_reject() {
        let mut p = params();
        p.n = 17;
        assert_eq!(Board::new(p).err(), Some(BoardParamsError::Channels(17)));
        let mut p = params();
        p.adc_bits = 32;
        assert_eq!(Board::new(p).err(), Some(BoardParamsError::AdcBits(32)));
        let mut p = params();
        p.lsb_volts = 1.0;
        assert!(matches!(Board::new(p), Err(BoardParamsError::LsbVolts(_))));
        let mut p = params();
        p.uptime_s = f64::NAN;
        assert!(matches!(Board::new(p), Err(BoardParamsError::Uptime(_))));
    }
}
