//! Assembles the NMEA sentences of one receiver epoch into one [`GnssFix`].
//!
//! A receiver sends a burst of sentences per epoch (GGA, RMC, VTG, GSA, GST in its own order,
//! several GSA from a multi-constellation receiver). Sentences with a UTC time field (GGA,
//! RMC, GST) belong to the epoch of that time; VTG and GSA carry none and join the epoch in
//! progress. An epoch ends when a sentence with another time arrives, when the line has been
//! quiet for the configured gap ([`FixAssembler::poll`]), or when the epoch holds exactly the
//! sentences the receiver sent in its last few complete epochs (learned, so a fix is not
//! held back until the next burst). All state is fixed-size: nothing is allocated per
//! sentence.
//!
//! Implausible content (a zero DOP with a fix, an absurd height or speed, GGA and RMC
//! disagreeing on the position) clears the affected validity bits and is counted in
//! [`FixCounters`]; every emitted fix passes [`GnssFix::validate`].

use ins_config::GnssConfig;
use ins_messages::{
    FIX_TYPE_2D, GNSS_VALID_BOARD_TIME, GNSS_VALID_COURSE, GNSS_VALID_HDOP,
    GNSS_VALID_HEIGHT_ELLIPSOID, GNSS_VALID_HEIGHT_MSL, GNSS_VALID_PDOP_VDOP, GNSS_VALID_POSITION,
    GNSS_VALID_SIGMAS, GNSS_VALID_SPEED, GNSS_VALID_UTC_DATE, GNSS_VALID_UTC_TIME, GnssFix,
};
use ins_nmea::{
    Date, FixQuality, Gga, Gsa, GsaFix, Gst, PosMode, Rmc, RmcStatus, Sentence, SentenceData,
    SentenceKind, Vtg,
};

const NANOS_PER_SECOND: u64 = 1_000_000_000;
const NANOS_PER_DAY: u64 = 86_400 * NANOS_PER_SECOND;
/// Bits per byte on an 8N1 line (start, 8 data, stop).
const BITS_PER_BYTE: u64 = 10;
/// Floor of the default quiet gap, ns: above the USB adapter's buffering and the scheduling
/// delays of a loaded host.
const MIN_QUIET_GAP_NS: u64 = 100_000_000;
/// Longest NMEA 0183 line, bytes (82 including `\r\n`). The gap between two accepted
/// sentences is the transmission time of what came between: the next sentence, or a rejected
/// line (garbage, an overlong line) before it; the default gap allows four such lines.
const MAX_LINE_BYTES: u64 = 82;
/// Line times in the default quiet gap.
const QUIET_GAP_LINES: u64 = 4;
/// Consecutive epochs that must end with the same sentence counts before that set is taken as
/// the receiver's complete epoch.
const LEARN_EPOCHS: u8 = 3;
/// Heights outside this range, m above MSL, are not a land vehicle's (nor a receiver's working
/// range): the height fields are flagged implausible.
const HEIGHT_MSL_RANGE_M: (f64, f64) = (-1_000.0, 20_000.0);
/// Largest plausible geoid separation, m (the geoid stays within about ±110 m of WGS-84).
const MAX_GEOID_SEPARATION_M: f64 = 200.0;
/// Largest plausible speed over ground, m/s (1000 kn, the export limit of receivers).
const MAX_SPEED_MPS: f64 = 515.0;
/// Largest plausible DOP; beyond it the value is garbage, not geometry.
const MAX_DOP: f64 = 1_000.0;
/// GGA and RMC positions of one epoch farther apart than this, rad (about 6 m), contradict
/// each other: both are the same solution, printed with at most a few mm of rounding.
const MAX_POSITION_DISAGREEMENT_RAD: f64 = 1e-6;
/// A date is carried from an earlier epoch to one without RMC only within this host time, ns.
const DATE_CARRY_NS: u64 = 60 * NANOS_PER_SECOND;

/// Timing of one receiver, for [`FixAssembler`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FixAssemblerConfig {
    /// Receiver latency from a fix's time of validity to its first byte, ns (`latency_s`).
    pub latency_ns: u64,
    /// Transmission time of one byte at the receiver's baud rate, ns (8N1).
    pub byte_time_ns: u64,
    /// Quiet time after the last sentence after which the epoch in progress is complete, ns.
    /// Must exceed the transmission time of the longest sentence; far below the epoch
    /// period, so a fix is not held back for a whole period.
    pub quiet_gap_ns: u64,
}

impl FixAssemblerConfig {
    /// From the receiver's configuration: its latency and baud rate; the quiet gap is the
    /// larger of 100 ms and four times the transmission time of an 82-byte line (342 ms at
    /// 9600 baud).
    pub fn from_config(config: &GnssConfig) -> Self {
        // A negative or NaN latency cannot come out of a validated configuration; it maps to 0.
        let latency_ns = (config.latency_s.max(0.0) * 1e9) as u64;
        let byte_time_ns = BITS_PER_BYTE * NANOS_PER_SECOND / u64::from(config.baud.max(1));
        let quiet_gap_ns = MIN_QUIET_GAP_NS.max(QUIET_GAP_LINES * MAX_LINE_BYTES * byte_time_ns);
        Self {
            latency_ns,
            byte_time_ns,
            quiet_gap_ns,
        }
    }
}

/// What the assembler did, for the health message and logs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FixCounters {
    /// Fixes emitted.
    pub fixes: u64,
    /// Emitted fixes without a position (receiver alive, no fix).
    pub fixes_without_position: u64,
    /// Epochs ended by a sentence with a new time.
    pub ended_by_new_time: u64,
    /// Epochs ended by the quiet gap.
    pub ended_by_quiet_gap: u64,
    /// Epochs ended by holding the learned complete set.
    pub ended_by_complete_set: u64,
    /// Sentences that came after their epoch was emitted, dropped.
    pub late_sentences: u64,
    /// Repeats of a sentence type already in the epoch (other than GSA), dropped.
    pub duplicate_sentences: u64,
    /// Field groups flagged implausible (validity bit cleared).
    pub implausible_fields: u64,
    /// Fixes whose assembly failed `GnssFix::validate` and were emitted stripped to the
    /// timing fields (a defect if ever non-zero).
    pub failed_validation: u64,
}

/// Why an epoch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EpochEnd {
    NewTime,
    QuietGap,
    CompleteSet,
}

/// Sentences of one epoch, as received (the first of each type; every GSA's fix type).
#[derive(Debug, Clone, Copy, Default)]
struct Epoch {
    /// Sentences per type, in `SentenceKind::ALL` order (saturating).
    counts: [u8; 5],
    first_rx_ns: u64,
    first_line_len: usize,
    last_rx_ns: u64,
    time_of_day_ns: Option<u64>,
    gga: Option<Gga>,
    rmc: Option<Rmc>,
    vtg: Option<Vtg>,
    gsa: Option<Gsa>,
    /// Largest GSA fix code of the epoch: multi-constellation receivers send one GSA per
    /// system, and a system without satellites reports "no fix" for itself only.
    gsa_fix_code: u8,
    gst: Option<Gst>,
}

impl Epoch {
    fn is_empty(&self) -> bool {
        self.counts == [0; 5]
    }
}

/// Turns a stream of parsed sentences into one [`GnssFix`] per receiver epoch.
///
/// Emitted fixes have `header.host_time_ns` (time of validity on the host clock: first
/// sentence's first byte minus the configured latency) and `host_receive_time_ns` set, and
/// `GNSS_VALID_BOARD_TIME` clear: the caller places each fix on the board's timeline with
/// [`set_board_time`] before publishing. `header.seq` and `publish_host_time_ns` are the
/// publisher's.
#[derive(Debug, Clone)]
pub struct FixAssembler {
    config: FixAssemblerConfig,
    epoch: Epoch,
    /// Time of day of the last emitted epoch, ns: a timed sentence with this time is late.
    last_emitted_time_ns: Option<u64>,
    /// Sentence counts of a complete epoch, once learned.
    learned: Option<[u8; 5]>,
    candidate: [u8; 5],
    candidate_repeats: u8,
    /// Last known date: (days since 1970-01-01, its time of day ns, host receive time ns).
    last_date: Option<(i64, u64, u64)>,
    counters: FixCounters,
}

impl FixAssembler {
    /// An assembler that has seen nothing yet.
    pub fn new(config: FixAssemblerConfig) -> Self {
        Self {
            config,
            epoch: Epoch::default(),
            last_emitted_time_ns: None,
            learned: None,
            candidate: [0; 5],
            candidate_repeats: 0,
            last_date: None,
            counters: FixCounters::default(),
        }
    }

    /// What happened so far.
    pub const fn counters(&self) -> &FixCounters {
        &self.counters
    }

    /// Sentence counts per type (`SentenceKind::ALL` order) of the receiver's complete epoch,
    /// once learned.
    pub const fn learned_epoch(&self) -> Option<[u8; 5]> {
        self.learned
    }

    /// Takes one parsed sentence: `line_len` is its line's length in bytes (as
    /// `NmeaReader::push_lines` gives it), `rx_host_ns` the host monotonic time at which its
    /// last byte was read. Fixes of epochs this completes go to `emit` (zero, one or two).
    pub fn push(
        &mut self,
        sentence: &Sentence,
        line_len: usize,
        rx_host_ns: u64,
        mut emit: impl FnMut(GnssFix),
    ) {
        self.push_timed(sentence, line_len, rx_host_ns, |fix, _| emit(fix));
    }

    /// [`FixAssembler::push`], with each fix's receiver-side delay (latency and the first
    /// line's time on the line, ns: `header.host_time_ns` is the first byte's receive time
    /// less it) for [`set_board_time_after_delay`].
    pub fn push_timed(
        &mut self,
        sentence: &Sentence,
        line_len: usize,
        rx_host_ns: u64,
        mut emit: impl FnMut(GnssFix, u64),
    ) {
        self.poll_timed(rx_host_ns, &mut emit);
        let time_ns = sentence_time_ns(sentence);
        if let Some(t) = time_ns {
            match self.epoch.time_of_day_ns {
                Some(current) if current != t => self.finish(EpochEnd::NewTime, &mut emit),
                None if self.last_emitted_time_ns == Some(t) => {
                    // The epoch went out early: the learned set was wrong or the receiver
                    // changed its output. This sentence and the untimed ones since belong to
                    // the emitted epoch; drop them and learn again.
                    let stragglers: u64 = self.epoch.counts.iter().map(|&c| u64::from(c)).sum();
                    self.counters.late_sentences += stragglers + 1;
                    self.epoch = Epoch::default();
                    self.unlearn();
                    return;
                }
                _ => {}
            }
        }
        let epoch = &mut self.epoch;
        if epoch.is_empty() {
            epoch.first_rx_ns = rx_host_ns;
            epoch.first_line_len = line_len;
        }
        epoch.last_rx_ns = rx_host_ns;
        if epoch.time_of_day_ns.is_none() {
            epoch.time_of_day_ns = time_ns;
        }
        let kind = sentence.kind();
        let index = kind_index(kind);
        let seen = epoch.counts.get(index).copied().unwrap_or(0);
        if let Some(count) = epoch.counts.get_mut(index) {
            *count = count.saturating_add(1);
        }
        match sentence.data {
            SentenceData::Gsa(gsa) => {
                epoch.gsa_fix_code = epoch.gsa_fix_code.max(gsa.fix.code());
                epoch.gsa.get_or_insert(gsa);
            }
            _ if seen > 0 => self.counters.duplicate_sentences += 1,
            SentenceData::Gga(gga) => epoch.gga = Some(gga),
            SentenceData::Rmc(rmc) => epoch.rmc = Some(rmc),
            SentenceData::Vtg(vtg) => epoch.vtg = Some(vtg),
            SentenceData::Gst(gst) => epoch.gst = Some(gst),
        }
        if self.learned == Some(self.epoch.counts) {
            self.finish(EpochEnd::CompleteSet, &mut emit);
        }
    }

    /// Emits the epoch in progress if the line has been quiet for the configured gap at host
    /// time `now_host_ns`. Call it when a read times out, so the last epoch before a pause is
    /// not held back.
    pub fn poll(&mut self, now_host_ns: u64, mut emit: impl FnMut(GnssFix)) {
        self.poll_timed(now_host_ns, |fix, _| emit(fix));
    }

    /// [`FixAssembler::poll`], with each fix's receiver-side delay.
    pub fn poll_timed(&mut self, now_host_ns: u64, mut emit: impl FnMut(GnssFix, u64)) {
        let quiet = now_host_ns.saturating_sub(self.epoch.last_rx_ns) >= self.config.quiet_gap_ns;
        if !self.epoch.is_empty() && quiet {
            self.finish(EpochEnd::QuietGap, &mut emit);
        }
    }

    /// Emits the epoch in progress whatever the time (end of input).
    pub fn flush(&mut self, mut emit: impl FnMut(GnssFix)) {
        self.flush_timed(|fix, _| emit(fix));
    }

    /// [`FixAssembler::flush`], with each fix's receiver-side delay.
    pub fn flush_timed(&mut self, mut emit: impl FnMut(GnssFix, u64)) {
        if !self.epoch.is_empty() {
            self.finish(EpochEnd::QuietGap, &mut emit);
        }
    }

    fn unlearn(&mut self) {
        self.learned = None;
        self.candidate_repeats = 0;
    }

    fn learn(&mut self, end: EpochEnd) {
        let counts = self.epoch.counts;
        if end == EpochEnd::CompleteSet {
            return;
        }
        if self.learned.is_some_and(|learned| learned != counts) {
            self.unlearn();
        }
        if self.candidate == counts {
            self.candidate_repeats = self.candidate_repeats.saturating_add(1);
        } else {
            self.candidate = counts;
            self.candidate_repeats = 1;
        }
        if self.candidate_repeats >= LEARN_EPOCHS {
            self.learned = Some(counts);
        }
    }

    /// The configured receiver latency, ns.
    pub fn latency_ns(&self) -> u64 {
        self.config.latency_ns
    }

    fn finish(&mut self, end: EpochEnd, emit: &mut impl FnMut(GnssFix, u64)) {
        match end {
            EpochEnd::NewTime => self.counters.ended_by_new_time += 1,
            EpochEnd::QuietGap => self.counters.ended_by_quiet_gap += 1,
            EpochEnd::CompleteSet => self.counters.ended_by_complete_set += 1,
        }
        self.learn(end);
        let date_days = self.epoch_date_days();
        let delay_ns = receiver_delay_ns(&self.epoch, &self.config);
        let mut fix = build_fix(&self.epoch, &self.config, date_days, &mut self.counters);
        if fix.validate().is_err() {
            self.counters.failed_validation += 1;
            let timing = fix;
            fix = GnssFix::default();
            fix.header.host_time_ns = timing.header.host_time_ns;
            fix.host_receive_time_ns = timing.host_receive_time_ns;
        }
        self.counters.fixes += 1;
        if !fix.header.has(GNSS_VALID_POSITION) {
            self.counters.fixes_without_position += 1;
        }
        if self.epoch.time_of_day_ns.is_some() {
            self.last_emitted_time_ns = self.epoch.time_of_day_ns;
        }
        self.epoch = Epoch::default();
        emit(fix, delay_ns);
    }

    /// Days since 1970-01-01 of this epoch: from its RMC, else carried from the last dated
    /// epoch when that is recent (across midnight when the time of day went back by more
    /// than half a day).
    fn epoch_date_days(&mut self) -> Option<i64> {
        let epoch = &self.epoch;
        let tod = epoch.time_of_day_ns?;
        if let Some(date) = epoch.rmc.and_then(|rmc| rmc.date) {
            let days = days_from_civil(date);
            self.last_date = Some((days, tod, epoch.last_rx_ns));
            return Some(days);
        }
        let (days, last_tod, last_rx) = self.last_date?;
        if epoch.last_rx_ns.saturating_sub(last_rx) > DATE_CARRY_NS {
            return None;
        }
        let rolled = tod.saturating_add(NANOS_PER_DAY / 2) < last_tod;
        Some(days + i64::from(rolled))
    }
}

/// Places `fix` on the board's timeline: `host_to_board_us` maps its time of validity
/// (`header.host_time_ns`, host monotonic ns) to board µs, `None` while no mapping is
/// available. Sets `board_time_us` and `GNSS_VALID_BOARD_TIME`, or clears both.
pub fn set_board_time(fix: &mut GnssFix, host_to_board_us: impl FnOnce(u64) -> Option<u64>) {
    set_board_time_after_delay(fix, 0, host_to_board_us);
}

/// Places `fix` on the board's timeline from the receive time of its first byte
/// (`header.host_time_ns + receiver_delay_ns`), mapped to board µs, less the receiver-side
/// delay in board time. The receiver's latency and the line's byte times pass on the
/// receiver's clock, not the host's: when the board runs F times faster than the host (a
/// simulator at `--speed F`), taking them off in host time would put the fix `delay · (F − 1)`
/// early on the board's timeline (1.6 s at F = 10 and 9600 baud). At real time both give the
/// same. Sets `board_time_us` and `GNSS_VALID_BOARD_TIME`, or clears both.
pub fn set_board_time_after_delay(
    fix: &mut GnssFix,
    receiver_delay_ns: u64,
    host_to_board_us: impl FnOnce(u64) -> Option<u64>,
) {
    let received_ns = fix.header.host_time_ns.saturating_add(receiver_delay_ns);
    let board = host_to_board_us(received_ns)
        .and_then(|us| us.checked_sub(receiver_delay_ns.saturating_add(500) / 1000));
    match board {
        Some(board_us) => {
            fix.board_time_us = board_us;
            fix.header.status |= GNSS_VALID_BOARD_TIME;
        }
        None => {
            fix.board_time_us = 0;
            fix.header.status &= !GNSS_VALID_BOARD_TIME;
        }
    }
}

fn kind_index(kind: SentenceKind) -> usize {
    match kind {
        SentenceKind::Gga => 0,
        SentenceKind::Rmc => 1,
        SentenceKind::Vtg => 2,
        SentenceKind::Gsa => 3,
        SentenceKind::Gst => 4,
    }
}

fn sentence_time_ns(sentence: &Sentence) -> Option<u64> {
    let time = match sentence.data {
        SentenceData::Gga(g) => g.time,
        SentenceData::Rmc(r) => r.time,
        SentenceData::Gst(g) => g.time,
        SentenceData::Vtg(_) | SentenceData::Gsa(_) => None,
    };
    time.map(|t| t.nanos_of_day())
}

/// Days from 1970-01-01 to `date` (proleptic Gregorian; H. Hinnant's `days_from_civil`).
fn days_from_civil(date: Date) -> i64 {
    days_from_ymd(
        i64::from(date.year()),
        i64::from(date.month()),
        i64::from(date.day()),
    )
}

/// Days from 1970-01-01 to `year`-`month`-`day`, for month 1..=12 and day 1..=31 (a year
/// within ±10⁶ keeps the arithmetic far from overflow).
pub(crate) fn days_from_ymd(year: i64, month: i64, day: i64) -> i64 {
    let year = year - i64::from(month <= 2);
    let era = year.div_euclid(400);
    let year_of_era = year - era * 400;
    let month_from_march = (month + 9) % 12;
    let day_of_year = (153 * month_from_march + 2) / 5 + day - 1;
    let day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
    era * 146_097 + day_of_era - 719_468
}

fn plausible_dop(dop: f64, has_fix: bool) -> bool {
    dop.is_finite() && (0.0..=MAX_DOP).contains(&dop) && !(has_fix && dop == 0.0)
}

/// The receiver latency and the first sentence's line time, ns: from the time of validity to
/// the receive time of the epoch's first line.
fn receiver_delay_ns(epoch: &Epoch, config: &FixAssemblerConfig) -> u64 {
    let line_ns = config
        .byte_time_ns
        .saturating_mul(u64::try_from(epoch.first_line_len).unwrap_or(u64::MAX));
    line_ns.saturating_add(config.latency_ns)
}

/// The fix of one epoch, validity bits honest; implausible groups are counted and left out.
fn build_fix(
    epoch: &Epoch,
    config: &FixAssemblerConfig,
    date_days: Option<i64>,
    counters: &mut FixCounters,
) -> GnssFix {
    let mut fix = GnssFix::default();
    let mut status = 0;
    let line_ns = config
        .byte_time_ns
        .saturating_mul(u64::try_from(epoch.first_line_len).unwrap_or(u64::MAX));
    let first_byte_ns = epoch.first_rx_ns.saturating_sub(line_ns);
    fix.header.host_time_ns = first_byte_ns.saturating_sub(config.latency_ns);
    fix.host_receive_time_ns = epoch.last_rx_ns;

    if let Some(tod) = epoch.time_of_day_ns {
        fix.utc_time_of_day_ns = tod;
        status |= GNSS_VALID_UTC_TIME;
        let unix_ns = date_days
            .and_then(|days| days.checked_mul(NANOS_PER_DAY as i64))
            .and_then(|day_ns| day_ns.checked_add(i64::try_from(tod).ok()?));
        if let Some(unix_ns) = unix_ns {
            fix.utc_unix_ns = unix_ns;
            status |= GNSS_VALID_UTC_DATE;
        }
    }

    // Any sentence of the epoch that says "no fix" withdraws the fix: the receiver is alive
    // but its numbers are not to be used.
    let gga_no_fix = epoch.gga.is_some_and(|g| g.quality == FixQuality::Invalid);
    let rmc_no_fix = epoch
        .rmc
        .is_some_and(|r| r.status == RmcStatus::Warning || r.mode == Some(PosMode::NoFix));
    let vtg_no_fix = epoch.vtg.is_some_and(|v| v.mode == Some(PosMode::NoFix));
    let gsa_no_fix = epoch.gsa.is_some() && epoch.gsa_fix_code == GsaFix::NoFix.code();
    let has_fix = !(gga_no_fix || rmc_no_fix || vtg_no_fix || gsa_no_fix);

    if let Some(gga) = epoch.gga {
        fix.fix_quality = gga.quality.code();
        fix.satellites_used = gga.satellites_used.unwrap_or(0);
    }
    fix.fix_type = if epoch.gsa.is_some() {
        epoch.gsa_fix_code
    } else {
        0
    };

    let gga_position = epoch.gga.and_then(|g| g.position);
    let rmc_position = epoch.rmc.and_then(|r| r.position);
    let position = match (gga_position, rmc_position) {
        (Some(a), Some(b)) => {
            let disagree = (a.lat_rad() - b.lat_rad()).abs() > MAX_POSITION_DISAGREEMENT_RAD
                || (a.lon_rad() - b.lon_rad()).abs() > MAX_POSITION_DISAGREEMENT_RAD;
            if disagree && has_fix {
                counters.implausible_fields += 1;
            }
            (!disagree).then_some(a)
        }
        (a, b) => a.or(b),
    };
    if let Some(p) = position.filter(|_| has_fix) {
        // Exactly 0°, 0° is what broken firmware prints for "no position".
        if p.lat_deg() == 0.0 && p.lon_deg() == 0.0 {
            counters.implausible_fields += 1;
        } else {
            fix.lat_rad = p.lat_rad();
            fix.lon_rad = p.lon_rad();
            status |= GNSS_VALID_POSITION;
        }
    }

    // A 2D fix holds the height fixed; it is not a measurement.
    let fix_2d = fix.fix_type == FIX_TYPE_2D;
    if status & GNSS_VALID_POSITION != 0 && !fix_2d {
        if let Some(msl) = epoch.gga.and_then(|g| g.altitude_msl_m) {
            if msl.is_finite() && (HEIGHT_MSL_RANGE_M.0..=HEIGHT_MSL_RANGE_M.1).contains(&msl) {
                fix.height_msl_m = msl;
                status |= GNSS_VALID_HEIGHT_MSL;
                if let Some(sep) = epoch.gga.and_then(|g| g.geoid_separation_m) {
                    if sep.is_finite() && sep.abs() <= MAX_GEOID_SEPARATION_M {
                        fix.geoid_separation_m = sep;
                        fix.height_ellipsoid_m = msl + sep;
                        status |= GNSS_VALID_HEIGHT_ELLIPSOID;
                    } else {
                        counters.implausible_fields += 1;
                    }
                }
            } else {
                counters.implausible_fields += 1;
            }
        }
    }

    if has_fix {
        let rmc = epoch.rmc.filter(|r| r.status == RmcStatus::Valid);
        let speed = rmc
            .and_then(|r| r.speed_mps)
            .or(epoch.vtg.and_then(|v| v.speed_mps));
        if let Some(speed) = speed {
            if speed.is_finite() && (0.0..=MAX_SPEED_MPS).contains(&speed) {
                fix.speed_over_ground_mps = speed;
                status |= GNSS_VALID_SPEED;
            } else {
                counters.implausible_fields += 1;
            }
        }
        let course = rmc
            .and_then(|r| r.course_true_deg)
            .or(epoch.vtg.and_then(|v| v.course_true_deg));
        if let Some(course) = course.map(f64::to_radians) {
            if (0.0..=core::f64::consts::TAU).contains(&course) {
                fix.course_over_ground_rad = course;
                status |= GNSS_VALID_COURSE;
            } else {
                counters.implausible_fields += 1;
            }
        }
        if let Some(gst) = epoch.gst {
            if let (Some(n), Some(e), Some(d)) = (gst.lat_sigma_m, gst.lon_sigma_m, gst.alt_sigma_m)
            {
                let sigmas = [n, e, d];
                if sigmas.iter().all(|s| s.is_finite() && *s >= 0.0) {
                    fix.sigma_ned_m = sigmas;
                    status |= GNSS_VALID_SIGMAS;
                } else {
                    counters.implausible_fields += 1;
                }
            }
        }
    }

    let hdop = epoch
        .gga
        .and_then(|g| g.hdop)
        .or(epoch.gsa.and_then(|g| g.hdop));
    if let Some(hdop) = hdop {
        if plausible_dop(hdop, has_fix) {
            fix.hdop = hdop as f32;
            status |= GNSS_VALID_HDOP;
        } else {
            counters.implausible_fields += 1;
        }
    }
    if let Some((pdop, vdop)) = epoch.gsa.and_then(|g| g.pdop.zip(g.vdop)) {
        if plausible_dop(pdop, has_fix) && plausible_dop(vdop, has_fix) {
            fix.pdop = pdop as f32;
            fix.vdop = vdop as f32;
            status |= GNSS_VALID_PDOP_VDOP;
        } else {
            counters.implausible_fields += 1;
        }
    }
    fix.header.status = status;
    fix
}
