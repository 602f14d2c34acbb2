//! The acquisition logic without I/O: bytes with their host receive times in, raw samples and
//! GNSS fixes out, and the counters for the health message.
//!
//! The live process and the replay feed the same [`Ingest`] with the same calls in the same
//! order (each read of either port with its receive time), so a replay publishes what the live
//! run published. To keep that true for the GNSS quiet gap, the assembler is polled with the
//! receive time of every chunk before the chunk is handled, and with the current time at each
//! tick: an epoch closed by a tick in the live run is then closed in the replay before the next
//! chunk, with the same board-clock mapping either way.

use ins_config::{AdcConfig, Config, LINE_BITS_PER_BYTE};
use ins_messages::{
    AcquisitionHealth, CLOCK_STATE_LEARNING, CLOCK_STATE_LOCKED, CLOCK_STATE_NONE,
    ClockMappingHealth, DATA_AGE_NEVER, DspCounters, GnssFix, MAX_CHANNELS, NmeaCounters,
    RAW_STATUS_AFTER_RESET, RAW_STATUS_BOARD_INFO_KNOWN, RAW_STATUS_GAP_BEFORE,
    RAW_STATUS_TIME_MAPPING_LEARNING, RAW_STATUS_TIME_MAPPING_VALID, RawImuSample,
};
use ins_nmea::{NmeaError, NmeaReader, Sentence};
use ins_wire::frame::{FLAG_ADC_OVERRUN, FLAG_CLOCK_RESYNC};
use ins_wire::{BoardInfo, Decoder, DecoderCounters, Event, Frame, Rejection, Sample};

use crate::clock::{
    BoardClockMapping, ClockParams, ClockParamsError, ClockState, Discontinuity, ObserveOutcome,
};

/// Notices held between two [`Ingest::take_notice`] rounds.
const NOTICE_QUEUE: usize = 8;
use crate::gnss_fix::{FixAssembler, FixAssemblerConfig, FixCounters, set_board_time_after_delay};

/// Time the board takes from a conversion to the first byte of its SAMPLE frame, ns (the
/// firmware's processing; ins-sim models the same 50 µs).
const BOARD_PROCESSING_NS: u64 = 50_000;
/// Latency of a USB serial adapter's receive timer, ns: an FTDI chip's default 1 ms, which
/// ins-sim models as well. A pseudo-terminal fed by ins-sim carries it in its timing.
const USB_LATENCY_NS: u64 = 1_000_000;

/// Where the published samples and fixes go.
pub trait Sink {
    /// A raw sample, complete except `header.seq` and `header.publish_host_time_ns`.
    fn raw(&mut self, sample: &RawImuSample);
    /// A GNSS fix, complete except `header.seq` and `header.publish_host_time_ns`.
    fn fix(&mut self, fix: &GnssFix);
}

/// What the pipeline needs from the installation's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct IngestConfig {
    /// Tuning of the board→host clock mapping (with the link's minimum delay).
    pub clock: ClockParams,
    /// Timing of the GNSS receiver.
    pub fix: FixAssemblerConfig,
    /// ADC parameters used until the first BOARD_INFO, if the configuration gives them.
    pub adc: Option<AdcConfig>,
    /// Channels the configuration expects (for the decoder, with `adc`).
    pub channels: u8,
}

impl IngestConfig {
    /// From the installation's configuration. The clock mapping's minimum link delay is the
    /// board's processing time, the line time of one SAMPLE frame at the configured baud rate
    /// and a USB adapter's 1 ms latency timer.
    pub fn from_config(config: &Config) -> Self {
        let board = config.board();
        let frame_bits = board
            .sample_frame_bytes()
            .saturating_mul(LINE_BITS_PER_BYTE);
        let line_ns = frame_bits.saturating_mul(1_000_000_000) / u64::from(board.baud.max(1));
        Self {
            clock: ClockParams {
                min_link_delay_ns: BOARD_PROCESSING_NS + line_ns + USB_LATENCY_NS,
                ..ClockParams::default()
            },
            fix: FixAssemblerConfig::from_config(config.gnss()),
            adc: board.adc.clone(),
            channels: board.channels,
        }
    }
}

/// Where the volts of a sample come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VoltsSource {
    /// The board's last BOARD_INFO.
    BoardInfo,
    /// The configuration's `[board.adc]`, until a BOARD_INFO comes.
    Config,
    /// Neither yet: volts are NaN.
    Unknown,
}

/// Counts of the pipeline's own, beyond the decoder's and the NMEA reader's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IngestCounters {
    /// Raw samples handed to the sink.
    pub samples: u64,
    /// GNSS fixes handed to the sink.
    pub fixes: u64,
    /// Samples published before the clock mapping gave a time (receive-time estimate).
    pub unmapped_samples: u64,
    /// Times the clock mapping restarted (reset, jump, host gap).
    pub clock_restarts: u64,
    /// NMEA sentences accepted from the GNSS port's backlog and not made into fixes.
    pub backlog_sentences: u64,
}

/// Something worth one log line, reported by [`Ingest::take_notice`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Notice {
    /// The clock mapping restarted.
    ClockRestart(crate::clock::Discontinuity),
    /// The first BOARD_INFO, or one that differs from the last.
    BoardInfo(BoardInfo),
    /// Samples come without volts: no BOARD_INFO yet and no `[board.adc]`.
    WaitingForBoardInfo,
}

/// Decoder, clock mapping, NMEA reader and fix assembler, fed bytes with receive times.
pub struct Ingest {
    decoder: Decoder,
    mapping: BoardClockMapping,
    nmea: NmeaReader,
    fixes: FixAssembler,
    state: SampleState,
}

/// What the sample path needs beside the decoder (split so the decoder's callback can use it).
struct SampleState {
    adc: Option<AdcConfig>,
    board_info: Option<BoardInfo>,
    /// `RAW_STATUS_AFTER_RESET` / `RAW_STATUS_GAP_BEFORE` for the next sample.
    pending_status: u32,
    last_sample_host_ns: Option<u64>,
    last_fix_rx_ns: Option<u64>,
    /// (board µs, host ns) of the last sample mapped by the clock mapping.
    last_mapped: Option<(u64, u64)>,
    counters: IngestCounters,
    /// Notices not yet taken, oldest first (the runner takes them after every chunk; a
    /// chunk of at most 4 KiB holds few resets, so the fixed queue seldom overflows).
    notices: [Option<Notice>; NOTICE_QUEUE],
    notices_dropped: u64,
    warned_no_volts: bool,
}

impl Ingest {
    /// A pipeline that has seen nothing.
    pub fn new(config: &IngestConfig) -> Result<Self, ClockParamsError> {
        let decoder = match &config.adc {
            Some(adc) => Decoder::with_board_params(config.channels, adc.bits),
            None => Decoder::new(),
        };
        Ok(Self {
            decoder,
            mapping: BoardClockMapping::new(config.clock)?,
            nmea: NmeaReader::new(),
            fixes: FixAssembler::new(config.fix),
            state: SampleState {
                adc: config.adc.clone(),
                board_info: None,
                pending_status: 0,
                last_sample_host_ns: None,
                last_fix_rx_ns: None,
                last_mapped: None,
                counters: IngestCounters::default(),
                notices: [None; NOTICE_QUEUE],
                notices_dropped: 0,
                warned_no_volts: false,
            },
        })
    }

    /// Bytes read from the DSP board's port, the read ending at host time `rx_ns`.
    pub fn dsp(&mut self, bytes: &[u8], rx_ns: u64, sink: &mut impl Sink) {
        self.poll(rx_ns, sink);
        let Self {
            decoder,
            mapping,
            state,
            ..
        } = self;
        decoder.feed(bytes, |event| state.event(event, rx_ns, mapping, sink));
    }

    /// Bytes the GNSS port already held when it was opened: read and counted by the NMEA
    /// reader, but no fix is made of them (`backlog_sentences`): a fix of unknown age
    /// stamped with its receive time would be fused as if it were current.
    pub fn gnss_backlog(&mut self, bytes: &[u8]) {
        let Self { nmea, state, .. } = self;
        nmea.push_lines(bytes, |_, result| {
            if result.is_ok() {
                state.counters.backlog_sentences += 1;
            }
        });
    }

    /// The DSP port closed (end of file, unplugged): a partial frame can never complete.
    pub fn dsp_ended(&mut self, rx_ns: u64, sink: &mut impl Sink) {
        let Self {
            decoder,
            mapping,
            state,
            ..
        } = self;
        decoder.finish(|event| state.event(event, rx_ns, mapping, sink));
    }

    /// Bytes read from the GNSS receiver's port, the read ending at host time `rx_ns`.
    pub fn gnss(&mut self, bytes: &[u8], rx_ns: u64, sink: &mut impl Sink) {
        self.poll(rx_ns, sink);
        let Self {
            nmea,
            fixes,
            mapping,
            state,
            ..
        } = self;
        nmea.push_lines(bytes, |line, result| {
            state.nmea_line(fixes, line, result, rx_ns, mapping, sink);
        });
    }

    /// The GNSS port closed: an unfinished line is handled as ended, the epoch goes out.
    pub fn gnss_ended(&mut self, rx_ns: u64, sink: &mut impl Sink) {
        let Self {
            nmea,
            fixes,
            mapping,
            state,
            ..
        } = self;
        nmea.finish(|line, result| {
            state.nmea_line(fixes, line, result, rx_ns, mapping, sink);
        });
        fixes.flush_timed(|fix, delay_ns| state.fix(fix, delay_ns, mapping, sink));
    }

    /// A fix from another source (gpsd), its host times set: placed on the board timeline
    /// and published.
    pub fn external_fix(&mut self, fix: GnssFix, sink: &mut impl Sink) {
        // gpsd's fixes: the receive time less the configured latency (which covers gpsd's
        // own delay).
        let delay_ns = self.fixes.latency_ns();
        self.state.fix(fix, delay_ns, &self.mapping, sink);
    }

    /// Host time `now_ns` has come without data: closes a GNSS epoch after its quiet gap.
    pub fn poll(&mut self, now_ns: u64, sink: &mut impl Sink) {
        let Self {
            fixes,
            mapping,
            state,
            ..
        } = self;
        fixes.poll_timed(now_ns, |fix, delay_ns| {
            state.fix(fix, delay_ns, mapping, sink);
        });
    }

    /// End of all input (replay's end, shutdown): flushes both streams.
    pub fn finish(&mut self, now_ns: u64, sink: &mut impl Sink) {
        self.dsp_ended(now_ns, sink);
        self.gnss_ended(now_ns, sink);
    }

    /// Takes the pending notice, if any (for a log line).
    pub fn take_notice(&mut self) -> Option<Notice> {
        let notices = &mut self.state.notices;
        let first = notices.first_mut()?.take();
        notices.rotate_left(1);
        first
    }

    /// Notices dropped because the queue was full.
    pub fn notices_dropped(&self) -> u64 {
        self.state.notices_dropped
    }

    /// The decoder's counters.
    pub fn dsp_counters(&self) -> &DecoderCounters {
        self.decoder.counters()
    }

    /// The NMEA reader's counters.
    pub fn nmea_counters(&self) -> &ins_nmea::NmeaCounters {
        self.nmea.counters()
    }

    /// The fix assembler's counters.
    pub fn fix_counters(&self) -> &FixCounters {
        self.fixes.counters()
    }

    /// The pipeline's own counters.
    pub fn counters(&self) -> &IngestCounters {
        &self.state.counters
    }

    /// The clock mapping, for its quality.
    pub fn mapping(&self) -> &BoardClockMapping {
        &self.mapping
    }

    /// Where volts come from now.
    pub fn volts_source(&self) -> VoltsSource {
        self.state.volts_source()
    }

    /// The health message at host time `now_ns` with everything the pipeline knows:
    /// counters, clock mapping and data ages; the caller fills in the ports and status.
    pub fn health(&self, now_ns: u64) -> AcquisitionHealth {
        let age = |t: Option<u64>| t.map_or(DATA_AGE_NEVER, |t| now_ns.saturating_sub(t));
        let mut health = AcquisitionHealth {
            dsp: dsp_counters(self.decoder.counters()),
            nmea: nmea_counters(self.nmea.counters()),
            clock: self.clock_health(),
            imu_data_age_ns: age(self.state.last_sample_host_ns),
            gnss_data_age_ns: age(self.state.last_fix_rx_ns),
            ..AcquisitionHealth::default()
        };
        health.header.host_time_ns = now_ns;
        health
    }

    fn clock_health(&self) -> ClockMappingHealth {
        let q = self.mapping.quality();
        let state = match q.state {
            ClockState::Locked => CLOCK_STATE_LOCKED,
            _ if q.offset_ns.is_some() || q.points > 0 => CLOCK_STATE_LEARNING,
            _ => CLOCK_STATE_NONE,
        };
        let offset_ns = self.state.last_mapped.map_or(0, |(board_us, host_ns)| {
            let offset = i128::from(host_ns) - 1000 * i128::from(board_us);
            i64::try_from(offset).unwrap_or(if offset < 0 { i64::MIN } else { i64::MAX })
        });
        let drift_ppm = q
            .rate_ns_per_us
            .map(|r| (r / 1000.0 - 1.0) * 1e6)
            .filter(|d| d.is_finite())
            .unwrap_or(0.0);
        let jitter = q.floor_spread_ns;
        let c = q.counters;
        ClockMappingHealth {
            offset_ns,
            drift_ppm,
            residual_jitter_ns: if jitter.is_finite() && jitter >= 0.0 {
                jitter
            } else {
                0.0
            },
            resets: c.resets + c.jumps + c.host_gaps + c.host_time_back,
            samples_in_window: u32::try_from(q.points).unwrap_or(u32::MAX),
            state,
            ..ClockMappingHealth::default()
        }
    }
}

impl SampleState {
    fn notice(&mut self, notice: Notice) {
        match self.notices.iter_mut().find(|n| n.is_none()) {
            Some(slot) => *slot = Some(notice),
            None => self.notices_dropped += 1,
        }
    }

    fn volts_source(&self) -> VoltsSource {
        if self.board_info.is_some() {
            VoltsSource::BoardInfo
        } else if self.adc.is_some() {
            VoltsSource::Config
        } else {
            VoltsSource::Unknown
        }
    }

    fn event(
        &mut self,
        event: Event,
        rx_ns: u64,
        mapping: &mut BoardClockMapping,
        sink: &mut impl Sink,
    ) {
        match event {
            Event::Frame {
                frame: Frame::Sample(sample),
                ..
            } => self.sample(&sample, rx_ns, mapping, sink),
            Event::Frame {
                frame: Frame::BoardInfo(info),
                ..
            } => self.board_info(info),
            Event::Lost { .. } => self.pending_status |= RAW_STATUS_GAP_BEFORE,
            Event::Reset { .. } => {
                mapping.board_reset();
                self.counters.clock_restarts += 1;
                self.notice(Notice::ClockRestart(Discontinuity::BoardReset));
                self.pending_status |= RAW_STATUS_AFTER_RESET;
            }
            // A repeated frame carries nothing new; anything else rejected may have been a
            // sample.
            Event::Rejected {
                rejection: Rejection::Duplicate { .. },
                ..
            } => {}
            Event::Rejected { .. } => self.pending_status |= RAW_STATUS_GAP_BEFORE,
        }
    }

    fn board_info(&mut self, info: BoardInfo) {
        // Each BOARD_INFO has its own seq; a change of anything else is news.
        let same = self.board_info.is_some_and(|old| {
            BoardInfo {
                seq: info.seq,
                ..old
            } == info
        });
        if !same {
            self.notice(Notice::BoardInfo(info));
        }
        self.board_info = Some(info);
    }

    fn sample(
        &mut self,
        s: &Sample,
        rx_ns: u64,
        mapping: &mut BoardClockMapping,
        sink: &mut impl Sink,
    ) {
        if s.flags & FLAG_CLOCK_RESYNC != 0 {
            mapping.clock_jump();
            self.counters.clock_restarts += 1;
            self.notice(Notice::ClockRestart(Discontinuity::ClockJump));
        }
        if let ObserveOutcome::Restarted(reason) = mapping.observe(s.t_us, rx_ns) {
            self.counters.clock_restarts += 1;
            self.notice(Notice::ClockRestart(reason));
        }
        let mut status = std::mem::take(&mut self.pending_status);
        if s.flags & FLAG_ADC_OVERRUN != 0 {
            status |= RAW_STATUS_GAP_BEFORE;
        }
        let host_time_ns = match mapping.board_to_host_ns(s.t_us) {
            Some(host_ns) => {
                status |= if mapping.state() == ClockState::Locked {
                    RAW_STATUS_TIME_MAPPING_VALID
                } else {
                    RAW_STATUS_TIME_MAPPING_LEARNING
                };
                self.last_mapped = Some((s.t_us, host_ns));
                host_ns
            }
            None => {
                // A first estimate: the receive time less the link's known minimum delay.
                self.counters.unmapped_samples += 1;
                status |= RAW_STATUS_TIME_MAPPING_LEARNING;
                rx_ns.saturating_sub(mapping.params().min_link_delay_ns)
            }
        };
        let mut raw = RawImuSample {
            board_time_us: s.t_us,
            board_seq: s.seq,
            channel_count: s.n,
            board_flags: s.flags,
            saturated_mask: s.saturated,
            invalid_code_mask: s.invalid,
            ..RawImuSample::default()
        };
        let n = usize::from(s.n).min(MAX_CHANNELS);
        let source = self.volts_source();
        for (i, (&code, (out_code, out_volts))) in s
            .codes
            .iter()
            .zip(raw.codes.iter_mut().zip(raw.volts.iter_mut()))
            .take(n)
            .enumerate()
        {
            *out_code = code;
            let invalid = s.invalid & (1 << i) != 0;
            *out_volts = match (&self.board_info, &self.adc) {
                _ if invalid => f64::NAN,
                (Some(info), _) => info.volts(code),
                (None, Some(adc)) => adc.volts_from_code(code),
                (None, None) => f64::NAN,
            };
        }
        if source == VoltsSource::Unknown {
            if !self.warned_no_volts {
                self.warned_no_volts = true;
                self.notice(Notice::WaitingForBoardInfo);
            }
        } else {
            status |= RAW_STATUS_BOARD_INFO_KNOWN;
        }
        raw.header.status = status;
        raw.header.host_time_ns = host_time_ns;
        self.last_sample_host_ns = Some(rx_ns);
        self.counters.samples += 1;
        sink.raw(&raw);
    }

    /// One NMEA line read by host time `rx_ns` into the epoch assembler; the fix it completes,
    /// if any, is published. The terminator counts for the line's transmission time.
    fn nmea_line(
        &mut self,
        fixes: &mut FixAssembler,
        line: &[u8],
        result: Result<Sentence, NmeaError>,
        rx_ns: u64,
        mapping: &BoardClockMapping,
        sink: &mut impl Sink,
    ) {
        if let Ok(sentence) = result {
            let line_len = line.len().saturating_add(2);
            fixes.push_timed(&sentence, line_len, rx_ns, |fix, delay_ns| {
                self.fix(fix, delay_ns, mapping, sink);
            });
        }
    }

    fn fix(
        &mut self,
        mut fix: GnssFix,
        receiver_delay_ns: u64,
        mapping: &BoardClockMapping,
        sink: &mut impl Sink,
    ) {
        set_board_time_after_delay(&mut fix, receiver_delay_ns, |host_ns| {
            mapping.host_to_board_us(host_ns)
        });
        self.last_fix_rx_ns = Some(fix.host_receive_time_ns);
        self.counters.fixes += 1;
        sink.fix(&fix);
    }
}

/// The decoder's counters in the health message's layout.
pub fn dsp_counters(c: &DecoderCounters) -> DspCounters {
    DspCounters {
        bytes: c.bytes,
        frames: c.frames,
        sample_frames: c.sample_frames,
        board_info_frames: c.board_info_frames,
        header_crc_errors: c.header_crc_errors,
        frame_crc_errors: c.frame_crc_errors,
        length_errors: c.length_errors,
        version_errors: c.version_errors,
        bytes_discarded: c.bytes_discarded,
        lost_frames: c.lost_frames,
        duplicate_frames: c.duplicate_frames,
        board_resets: c.board_resets,
        malformed_frames: c.malformed_frames,
        code_range_errors: c.code_range_errors,
        truncated_frames: c.truncated_frames,
    }
}

/// The NMEA reader's counters in the health message's layout.
pub fn nmea_counters(c: &ins_nmea::NmeaCounters) -> NmeaCounters {
    NmeaCounters {
        bytes_received: c.bytes_received,
        bytes_discarded: c.bytes_discarded,
        lines: c.lines,
        gga: c.gga,
        rmc: c.rmc,
        vtg: c.vtg,
        gsa: c.gsa,
        gst: c.gst,
        checksum_errors: c.checksum_errors,
        missing_checksum: c.missing_checksum,
        malformed: c.malformed,
        unsupported_sentence: c.unsupported_sentence,
        unsupported_talker: c.unsupported_talker,
        overlong_lines: c.overlong_lines,
        interrupted_lines: c.interrupted_lines,
    }
}

/// Rejections of the DSP stream (everything the decoder refused), for rate-limited logs.
pub fn dsp_rejections(c: &DecoderCounters) -> u64 {
    c.header_crc_errors
        + c.frame_crc_errors
        + c.length_errors
        + c.version_errors
        + c.malformed_frames
        + c.truncated_frames
        + c.duplicate_frames
}
