//! The `ins-acquisition` process: ports (or a recording) in, iceoryx2 services out.
//!
//! One thread, one loop: `poll(2)` on the DSP port and the GNSS input with a 50 ms tick;
//! every read is stamped with the host monotonic time and fed to the [`Pipeline`], each
//! sample is published at once and its event notified. The tick reopens lost ports (capped
//! exponential backoff), detects stalls, closes GNSS epochs after their quiet gap, and once a
//! second publishes the health message and logs a summary of rejected input.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::net::TcpStream;
use std::os::fd::{AsRawFd, RawFd};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use ins_config::{Config, GnssSource};
use ins_ipc::{Sender, ServiceLimits, monotonic_now_ns};
use ins_messages::{
    ACQ_STATUS_GNSS_STALE, ACQ_STATUS_IMU_STALE, ACQ_STATUS_RECORDING, ACQ_STATUS_REPLAY,
    AcquisitionHealth, GnssFix, PORT_STATE_CLOSED, PortHealth, RawImuSample,
};
use ins_wire::recording::{RecordingHeader, RecordingReader, RecordingWriter, Stream};
use serialport::TTYPort;

use crate::backlog::{BacklogGate, Verdict};
use crate::gpsd::{GpsdReader, WATCH_COMMAND};
use crate::link::{Link, LinkChange, LinkState, LinkTiming};
use crate::pipeline::{Notice, Pipeline, PipelineConfig, Sink, dsp_rejections};

/// Recording stream id of gpsd's JSON (a stream the shared format leaves to its users).
pub const GPSD_STREAM: Stream = Stream::Other(3);
/// Poll timeout: the longest the loop sleeps without data, ns.
const TICK_NS: u64 = 50_000_000;
/// Health and log summaries, ns.
const HEALTH_PERIOD_NS: u64 = 1_000_000_000;
/// Bytes taken per read.
const READ_BUFFER: usize = 4096;
/// Most of a port's backlog drained at an opening (a pseudo-terminal holds up to 64 KiB).
const BACKLOG_MAX_BYTES: usize = 1 << 20;
/// A GNSS input without data for this long is stale (a receiver sends at 1 Hz at least).
const GNSS_STALL_NS: u64 = 3_000_000_000;
/// The DSP port is stalled after ten sample periods, but not under this.
const DSP_MIN_STALL_NS: u64 = 500_000_000;
/// How long a gpsd connection attempt may block the loop (localhost answers at once).
const GPSD_CONNECT_TIMEOUT: Duration = Duration::from_millis(50);
/// Name of the node on iceoryx2.
const NODE_NAME: &str = "ins-acquisition";

/// How fast a replay runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    /// This many times real time (1.0: as recorded).
    Factor(f64),
    /// As fast as possible.
    Max,
}

impl std::str::FromStr for Speed {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s == "max" {
            return Ok(Self::Max);
        }
        match s.parse::<f64>() {
            Ok(f) if f.is_finite() && f > 0.0 && f <= 1e6 => Ok(Self::Factor(f)),
            _ => Err(format!(
                "{s:?} is not a speed: give a factor above 0 (up to 1e6) or \"max\""
            )),
        }
    }
}

/// What the process was asked to do (the command line).
#[derive(Debug, Clone)]
pub struct Options {
    /// The installation's configuration file.
    pub config: PathBuf,
    /// iceoryx2 `global.prefix`, over the configuration's.
    pub iceoryx2_prefix: Option<String>,
    /// DSP board port, over `board.port`.
    pub dsp_port: Option<String>,
    /// GNSS receiver port, over `gnss.port` (and implies `gnss.source = "serial"`).
    pub gnss_port: Option<String>,
    /// Record both raw streams to this file.
    pub record: Option<PathBuf>,
    /// Replay this recording instead of reading ports.
    pub replay: Option<PathBuf>,
    /// Replay speed.
    pub speed: Speed,
}

/// The three services, as the pipeline's sink.
struct Outputs {
    raw: Sender<RawImuSample>,
    fix: Sender<GnssFix>,
    health: Sender<AcquisitionHealth>,
    send_errors: u64,
    last_send_error: Option<ins_ipc::SendError>,
}

impl Outputs {
    fn create(
        node: &iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
        config: &Config,
    ) -> Result<Self> {
        let names = &config.iceoryx2().services;
        Ok(Self {
            raw: Sender::create(node, &names.raw_imu, ServiceLimits::STREAM)?,
            fix: Sender::create(node, &names.gnss_fix, ServiceLimits::STREAM)?,
            health: Sender::create(node, &names.acquisition_health, ServiceLimits::LATEST)?,
            send_errors: 0,
            last_send_error: None,
        })
    }

    fn failed(&mut self, e: ins_ipc::SendError) {
        self.send_errors += 1;
        self.last_send_error = Some(e);
    }

    fn health(&mut self, health: AcquisitionHealth) {
        if let Err(e) = self.health.publish(health) {
            self.failed(e);
        }
    }
}

impl Sink for Outputs {
    fn raw(&mut self, sample: &RawImuSample) {
        if let Err(e) = self.raw.publish(*sample) {
            self.failed(e);
        }
    }

    fn fix(&mut self, fix: &GnssFix) {
        if let Err(e) = self.fix.publish(*fix) {
            self.failed(e);
        }
    }
}

/// Runs until `stop` is set (or a replay ends). Errors are setup failures; everything that
/// goes wrong with the inputs afterwards is handled, counted and logged.
pub fn run(options: &Options, stop: &AtomicBool) -> Result<()> {
    // The error names the file and the reason already.
    let config = Config::load(&options.config).map_err(|e| anyhow::anyhow!("{e}"))?;
    for warning in config.warnings() {
        tracing::warn!("configuration: {warning}");
    }
    let ipc_config =
        ins_ipc::iceoryx2_config(config.iceoryx2(), options.iceoryx2_prefix.as_deref())?;
    let node = ins_ipc::create_node(&ipc_config, NODE_NAME)?;
    let mut outputs = Outputs::create(&node, &config)?;
    let pipeline_config = PipelineConfig::from_config(&config);
    let mut pipeline = Pipeline::new(&pipeline_config).context("clock mapping parameters")?;
    tracing::info!(
        "iceoryx2 prefix {:?}, services {:?}, {:?}, {:?}",
        ipc_config.global.prefix.to_string(),
        config.iceoryx2().services.raw_imu,
        config.iceoryx2().services.gnss_fix,
        config.iceoryx2().services.acquisition_health
    );
    ins_ipc::sd_notify::notify_ready();
    let result = match &options.replay {
        Some(path) => replay(
            path,
            options.speed,
            &config,
            &mut pipeline,
            &mut outputs,
            stop,
        ),
        None => Live::new(options, &config)?.run(&mut pipeline, &mut outputs, stop),
    };
    if outputs.send_errors > 0 {
        tracing::warn!(
            "{} publish errors, the last: {:?}",
            outputs.send_errors,
            outputs.last_send_error
        );
    }
    // Ports, node and services are released by their drops, in that order.
    result
}

/// Logs what the pipeline noticed.
fn log_notices(pipeline: &mut Pipeline) {
    while let Some(notice) = pipeline.take_notice() {
        match notice {
            Notice::ClockRestart(reason) => {
                tracing::info!("board clock mapping restarts: {reason:?}");
            }
            Notice::BoardInfo(info) => tracing::info!(
                "BOARD_INFO: firmware {:#06x}, serial {:#010x}, {} channels, {} bits, period {} µs, \
                 lsb {} V, zero {} V",
                info.fw,
                info.serial,
                info.n,
                info.adc_bits,
                info.period_us,
                info.lsb_volts,
                info.zero_volts
            ),
            Notice::WaitingForBoardInfo => tracing::warn!(
                "no BOARD_INFO yet and no [board.adc] in the configuration: samples are \
                 published with their codes and NaN volts until a BOARD_INFO comes"
            ),
        }
    }
}

/// Once-a-second summary of rejected input, so bad input costs one log line per second.
#[derive(Debug, Default)]
struct Summary {
    dsp_rejected: u64,
    dsp_lost: u64,
    dsp_discarded: u64,
    nmea_rejected: u64,
    notices_dropped: u64,
}

impl Summary {
    fn log(&mut self, pipeline: &Pipeline, gpsd: Option<&GpsdReader>) {
        let d = pipeline.dsp_counters();
        let rejected = dsp_rejections(d);
        let nmea_rejected = match gpsd {
            Some(g) => g.counters().malformed + g.counters().overlong_lines,
            None => pipeline.nmea_counters().rejected(),
        };
        let now = Self {
            dsp_rejected: rejected,
            dsp_lost: d.lost_frames,
            dsp_discarded: d.bytes_discarded,
            nmea_rejected,
            notices_dropped: pipeline.notices_dropped(),
        };
        if now.dsp_rejected != self.dsp_rejected
            || now.dsp_lost != self.dsp_lost
            || now.dsp_discarded != self.dsp_discarded
        {
            tracing::warn!(
                "DSP line in the last second: {} frames rejected, {} lost, {} bytes discarded \
                 (totals {} / {} / {}; CRC {} + {}, length {}, version {}, malformed {}, \
                 duplicate {})",
                now.dsp_rejected - self.dsp_rejected,
                now.dsp_lost - self.dsp_lost,
                now.dsp_discarded - self.dsp_discarded,
                now.dsp_rejected,
                now.dsp_lost,
                now.dsp_discarded,
                d.header_crc_errors,
                d.frame_crc_errors,
                d.length_errors,
                d.version_errors,
                d.malformed_frames,
                d.duplicate_frames
            );
        }
        if pipeline.notices_dropped() != self.notices_dropped {
            tracing::warn!(
                "{} notices (clock restarts, BOARD_INFO changes) came too fast to log",
                pipeline.notices_dropped() - self.notices_dropped
            );
        }
        if now.nmea_rejected != self.nmea_rejected {
            tracing::warn!(
                "GNSS input in the last second: {} lines rejected (total {})",
                now.nmea_rejected - self.nmea_rejected,
                now.nmea_rejected
            );
        }
        *self = now;
    }
}

/// Writes both raw streams as read.
struct Recorder {
    path: PathBuf,
    writer: Option<RecordingWriter<BufWriter<File>>>,
}

impl Recorder {
    fn create(path: &PathBuf, config: &Config, options: &Options) -> Result<Self> {
        let file = File::create(path)
            .with_context(|| format!("cannot create the recording {}", path.display()))?;
        let header = RecordingHeader {
            start_host_time_ns: monotonic_now_ns(),
            start_utc_unix_ns: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .ok()
                .and_then(|d| i64::try_from(d.as_nanos()).ok())
                .unwrap_or(0),
            metadata: format!(
                "ins-acquisition {}; config {}; dsp {}; gnss {:?}",
                env!("CARGO_PKG_VERSION"),
                options.config.display(),
                config.board().port,
                config.gnss().source
            ),
        };
        let writer = RecordingWriter::new(BufWriter::with_capacity(1 << 16, file), &header)
            .with_context(|| format!("cannot write the recording {}", path.display()))?;
        tracing::info!("recording to {}", path.display());
        Ok(Self {
            path: path.clone(),
            writer: Some(writer),
        })
    }

    fn active(&self) -> bool {
        self.writer.is_some()
    }

    fn chunk(&mut self, stream: Stream, rx_ns: u64, bytes: &[u8]) {
        if let Some(writer) = &mut self.writer
            && let Err(e) = writer.write_chunk(stream, rx_ns, bytes)
        {
            tracing::error!("recording {} stopped: {e}", self.path.display());
            self.writer = None;
        }
    }

    fn flush(&mut self) {
        if let Some(writer) = &mut self.writer
            && let Err(e) = writer.flush()
        {
            tracing::error!("recording {} stopped: {e}", self.path.display());
            self.writer = None;
        }
    }

    fn finish(&mut self) {
        if let Some(writer) = self.writer.take() {
            match writer.into_inner() {
                Ok(_) => tracing::info!("recording {} closed", self.path.display()),
                Err(e) => tracing::error!("recording {}: {e}", self.path.display()),
            }
        }
    }
}

/// What a read gave.
enum ReadOutcome {
    /// Bytes, at this host time.
    Data(usize, u64),
    /// Nothing now (would block, interrupted).
    Nothing,
    /// The link is gone (end of file, hang-up, error number; 0 for end of file).
    Lost(i32),
}

fn errno_of(e: &std::io::Error) -> i32 {
    e.raw_os_error().unwrap_or(0)
}

/// Reads from a raw tty descriptor without blocking. `revents` is what poll reported: a tty
/// whose VMIN is 0 reads 0 bytes when it merely has nothing, so 0 means the end only together
/// with a hang-up or an error.
fn read_fd(fd: RawFd, buf: &mut [u8], revents: i16) -> ReadOutcome {
    // SAFETY: `buf` is valid for writes of `buf.len()` bytes for the call's duration and `fd`
    // is an open descriptor owned by the caller's port.
    let n = unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) };
    match usize::try_from(n) {
        Ok(0) if revents & (libc::POLLHUP | libc::POLLERR) != 0 => ReadOutcome::Lost(0),
        Ok(0) => ReadOutcome::Nothing,
        Ok(n) => ReadOutcome::Data(n.min(buf.len()), monotonic_now_ns()),
        Err(_) => {
            let e = std::io::Error::last_os_error();
            match e.kind() {
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted => {
                    ReadOutcome::Nothing
                }
                _ => ReadOutcome::Lost(errno_of(&e)),
            }
        }
    }
}

/// A serial port that is reopened when it goes away.
struct SerialInput {
    what: &'static str,
    path: String,
    baud: u32,
    port: Option<TTYPort>,
    link: Link,
    /// Opened and not yet drained of what it held before ([`SerialInput::drain_backlog`]).
    backlog_due: bool,
}

impl SerialInput {
    fn new(what: &'static str, path: String, baud: u32, timing: LinkTiming, now: u64) -> Self {
        Self {
            what,
            path,
            baud,
            port: None,
            link: Link::new(timing, now),
            backlog_due: false,
        }
    }

    fn fd(&self) -> Option<RawFd> {
        self.port.as_ref().map(AsRawFd::as_raw_fd)
    }

    fn try_open(&mut self, now: u64) {
        if !self.link.open_due(now) {
            return;
        }
        let opened = serialport::new(&self.path, self.baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .open_native()
            .map_err(|e| open_error(&self.path, e))
            .and_then(|port| set_nonblocking(port.as_raw_fd()).map(|()| port));
        match opened {
            Ok(port) => {
                self.port = Some(port);
                self.backlog_due = true;
                let change = self.link.opened(now);
                log_change(self.what, &self.path, change, None);
            }
            Err(e) => {
                if let Some(change) = self.link.open_failed(now, errno_of(&e)) {
                    log_change(self.what, &self.path, change, Some(&e.to_string()));
                }
            }
        }
    }

    fn read(&mut self, buf: &mut [u8], revents: i16) -> ReadOutcome {
        match self.fd() {
            Some(fd) => read_fd(fd, buf, revents),
            None => ReadOutcome::Nothing,
        }
    }

    /// Once after an opening: reads what the port already held (sent while nothing read it:
    /// acquisition down or restarting, of unknown age) and hands it to `take`; stops when
    /// the port has nothing more at once, or after `BACKLOG_MAX_BYTES` (a writer faster than
    /// this reader). A read error is left for the next ordinary read to report.
    fn drain_backlog(&mut self, buf: &mut [u8], now: u64, mut take: impl FnMut(&[u8])) {
        if !std::mem::take(&mut self.backlog_due) {
            return;
        }
        let Some(fd) = self.fd() else { return };
        let mut total = 0_usize;
        while total < BACKLOG_MAX_BYTES {
            // SAFETY: `buf` is valid for `buf.len()` bytes; `fd` is the open, non-blocking
            // descriptor of `self.port`.
            let n = unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) };
            let Ok(n) = usize::try_from(n) else { break };
            if n == 0 {
                break;
            }
            take(buf.get(..n).unwrap_or_default());
            total = total.saturating_add(n);
        }
        if total > 0 {
            let _ = self.link.received(total, now);
            tracing::info!(
                "{} {}: opened with {total} bytes already buffered: read, not published, \
                 their time of validity is unknown",
                self.what,
                self.path
            );
        }
    }

    fn lose(&mut self, now: u64, errno: i32) {
        self.port = None;
        let change = self.link.lost(now, errno);
        let why = if errno == 0 {
            "end of file".to_owned()
        } else {
            std::io::Error::from_raw_os_error(errno).to_string()
        };
        log_change(self.what, &self.path, change, Some(&why));
    }

    fn check_stall(&mut self, now: u64) {
        if let Some(change) = self.link.check_stall(now) {
            if change == LinkChange::StallReopen {
                self.port = None;
            }
            log_change(self.what, &self.path, change, None);
        }
    }
}

/// serialport's error keeps the kind but not the OS error number; the path's own lookup
/// gives it for the common cases (missing device, no permission).
fn open_error(path: &str, e: serialport::Error) -> std::io::Error {
    match std::fs::metadata(path) {
        Err(lookup) if lookup.raw_os_error().is_some() => lookup,
        _ => std::io::Error::from(e),
    }
}

/// Bytes the port holds ready to read (`FIONREAD`); 0 when unknown.
fn bytes_waiting(fd: RawFd) -> i32 {
    let mut n: libc::c_int = 0;
    // SAFETY: FIONREAD writes one c_int through the pointer, valid for the call.
    let rc = unsafe { libc::ioctl(fd, libc::FIONREAD, &mut n) };
    if rc < 0 { 0 } else { n }
}

fn set_nonblocking(fd: RawFd) -> std::io::Result<()> {
    // SAFETY: F_GETFL/F_SETFL on a descriptor the caller owns; no memory is passed.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    // SAFETY: as above.
    if flags < 0 || unsafe { libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

fn log_change(what: &str, path: &str, change: LinkChange, why: Option<&str>) {
    let why = why.unwrap_or("");
    match change {
        LinkChange::Opened { after_failures: 0 } => tracing::info!("{what} {path}: open"),
        LinkChange::Opened { after_failures } => {
            tracing::info!("{what} {path}: open after {after_failures} failed attempts");
        }
        LinkChange::OpenFailing => tracing::warn!(
            "{what} {path}: cannot open ({why}); retrying with backoff up to 5 s, quietly"
        ),
        LinkChange::Lost => tracing::warn!("{what} {path}: lost ({why}); reopening"),
        LinkChange::Stalled => tracing::warn!("{what} {path}: no data, stalled"),
        LinkChange::Resumed => tracing::info!("{what} {path}: data again"),
        LinkChange::StallReopen => {
            tracing::warn!("{what} {path}: stalled too long; closing and reopening");
        }
    }
}

/// The gpsd connection, reconnected when it goes away.
struct GpsdInput {
    address: String,
    stream: Option<TcpStream>,
    link: Link,
    reader: GpsdReader,
}

impl GpsdInput {
    fn try_open(&mut self, now: u64) {
        if !self.link.open_due(now) {
            return;
        }
        match connect_gpsd(&self.address) {
            Ok(stream) => {
                self.stream = Some(stream);
                log_change("gpsd", &self.address, self.link.opened(now), None);
            }
            Err(e) => {
                if let Some(change) = self.link.open_failed(now, errno_of(&e)) {
                    log_change("gpsd", &self.address, change, Some(&e.to_string()));
                }
            }
        }
    }

    fn read(&mut self, buf: &mut [u8]) -> ReadOutcome {
        let Some(stream) = &mut self.stream else {
            return ReadOutcome::Nothing;
        };
        match stream.read(buf) {
            Ok(0) => ReadOutcome::Lost(0),
            Ok(n) => ReadOutcome::Data(n.min(buf.len()), monotonic_now_ns()),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted
                ) =>
            {
                ReadOutcome::Nothing
            }
            Err(e) => ReadOutcome::Lost(errno_of(&e)),
        }
    }

    fn lose(&mut self, now: u64, errno: i32) {
        self.stream = None;
        self.reader.reset_line();
        let why = if errno == 0 {
            "connection closed".to_owned()
        } else {
            std::io::Error::from_raw_os_error(errno).to_string()
        };
        log_change(
            "gpsd",
            &self.address,
            self.link.lost(now, errno),
            Some(&why),
        );
    }

    fn check_stall(&mut self, now: u64) {
        if let Some(change) = self.link.check_stall(now) {
            if change == LinkChange::StallReopen {
                self.stream = None;
                self.reader.reset_line();
            }
            log_change("gpsd", &self.address, change, None);
        }
    }
}

fn connect_gpsd(address: &str) -> std::io::Result<TcpStream> {
    use std::net::ToSocketAddrs;
    let mut last = std::io::Error::other("the address resolves to nothing");
    for addr in address.to_socket_addrs()? {
        match TcpStream::connect_timeout(&addr, GPSD_CONNECT_TIMEOUT) {
            Ok(mut stream) => {
                stream.set_nodelay(true)?;
                stream.write_all(WATCH_COMMAND)?;
                stream.set_nonblocking(true)?;
                return Ok(stream);
            }
            Err(e) => last = e,
        }
    }
    Err(last)
}

enum GnssInput {
    Serial(SerialInput),
    Gpsd(GpsdInput),
    None,
}

impl GnssInput {
    fn fd(&self) -> Option<RawFd> {
        match self {
            Self::Serial(s) => s.fd(),
            Self::Gpsd(g) => g.stream.as_ref().map(AsRawFd::as_raw_fd),
            Self::None => None,
        }
    }

    fn link(&self) -> Option<&Link> {
        match self {
            Self::Serial(s) => Some(&s.link),
            Self::Gpsd(g) => Some(&g.link),
            Self::None => None,
        }
    }

    fn try_open(&mut self, now: u64) {
        match self {
            Self::Serial(s) => s.try_open(now),
            Self::Gpsd(g) => g.try_open(now),
            Self::None => {}
        }
    }

    fn check_stall(&mut self, now: u64) {
        match self {
            Self::Serial(s) => s.check_stall(now),
            Self::Gpsd(g) => g.check_stall(now),
            Self::None => {}
        }
    }

    fn gpsd_reader(&self) -> Option<&GpsdReader> {
        match self {
            Self::Gpsd(g) => Some(&g.reader),
            _ => None,
        }
    }
}

/// The live loop's state.
struct Live {
    dsp: SerialInput,
    gnss: GnssInput,
    recorder: Option<Recorder>,
    summary: Summary,
    gate: BacklogGate,
}

/// The outputs behind the DSP port's backlog gate.
struct Gated<'a> {
    outputs: &'a mut Outputs,
    gate: &'a mut BacklogGate,
    what: &'static str,
}

impl Sink for Gated<'_> {
    fn raw(&mut self, sample: &RawImuSample) {
        let mut sample = *sample;
        match self.gate.pass(&mut sample) {
            Verdict::Hold => {}
            Verdict::Pass => self.outputs.raw(&sample),
            Verdict::Opened { held, timed_out } => {
                if timed_out {
                    tracing::warn!(
                        "{}: samples still come faster than real time {} s after the opening; \
                         publishing them",
                        self.what,
                        crate::backlog::MAX_HOLD_NS / 1_000_000_000
                    );
                }
                if held > 0 {
                    tracing::info!(
                        "{}: {held} backlog samples not published (they came faster than \
                         real time after the opening: old, of unknown time)",
                        self.what
                    );
                }
                self.outputs.raw(&sample);
            }
        }
    }

    fn fix(&mut self, fix: &GnssFix) {
        self.outputs.fix(fix);
    }
}

impl Live {
    fn new(options: &Options, config: &Config) -> Result<Self> {
        let now = monotonic_now_ns();
        let board = config.board();
        let period_ns = u64::from(board.period_us).saturating_mul(1000);
        let dsp_path = options
            .dsp_port
            .clone()
            .unwrap_or_else(|| board.port.clone());
        let dsp = SerialInput::new(
            "DSP board port",
            dsp_path,
            board.baud,
            LinkTiming::for_period(period_ns, DSP_MIN_STALL_NS),
            now,
        );
        let gnss_cfg = config.gnss();
        let gnss_timing = LinkTiming::for_period(0, GNSS_STALL_NS);
        let gnss = match (&options.gnss_port, gnss_cfg.source) {
            (Some(path), _) => GnssInput::Serial(SerialInput::new(
                "GNSS port",
                path.clone(),
                gnss_cfg.baud,
                gnss_timing,
                now,
            )),
            (None, GnssSource::Serial) => match &gnss_cfg.port {
                Some(path) => GnssInput::Serial(SerialInput::new(
                    "GNSS port",
                    path.clone(),
                    gnss_cfg.baud,
                    gnss_timing,
                    now,
                )),
                None => bail!("gnss.source is \"serial\" but gnss.port is not set"),
            },
            (None, GnssSource::Gpsd) => {
                let latency_ns = (gnss_cfg.latency_s.max(0.0) * 1e9) as u64;
                GnssInput::Gpsd(GpsdInput {
                    address: gnss_cfg.gpsd_address.clone(),
                    stream: None,
                    link: Link::new(gnss_timing, now),
                    reader: GpsdReader::new(latency_ns),
                })
            }
            (None, GnssSource::None) => GnssInput::None,
        };
        let recorder = match &options.record {
            Some(path) => Some(Recorder::create(path, config, options)?),
            None => None,
        };
        Ok(Self {
            dsp,
            gnss,
            recorder,
            summary: Summary::default(),
            gate: BacklogGate::default(),
        })
    }

    fn run(
        mut self,
        pipeline: &mut Pipeline,
        outputs: &mut Outputs,
        stop: &AtomicBool,
    ) -> Result<()> {
        let mut buf = [0_u8; READ_BUFFER];
        let mut next_health = monotonic_now_ns();
        while !stop.load(Ordering::Relaxed) {
            let now = monotonic_now_ns();
            self.dsp.try_open(now);
            self.gnss.try_open(now);
            self.drain_backlogs(&mut buf, now, pipeline);
            let mut fds = [
                libc::pollfd {
                    fd: self.dsp.fd().unwrap_or(-1),
                    events: libc::POLLIN,
                    revents: 0,
                },
                libc::pollfd {
                    fd: self.gnss.fd().unwrap_or(-1),
                    events: libc::POLLIN,
                    revents: 0,
                },
            ];
            let timeout_ms = i32::try_from(TICK_NS / 1_000_000).unwrap_or(50);
            // SAFETY: `fds` is a valid array of two pollfd for the call's duration; a negative
            // fd is ignored by poll(2).
            let ready = unsafe { libc::poll(fds.as_mut_ptr(), 2, timeout_ms) };
            if ready > 0 {
                if fds[0].revents != 0 {
                    self.read_dsp(&mut buf, fds[0].revents, pipeline, outputs);
                }
                if fds[1].revents != 0 {
                    self.read_gnss(&mut buf, fds[1].revents, pipeline, outputs);
                }
            }
            ins_ipc::sd_notify::notify_watchdog();
            let now = monotonic_now_ns();
            pipeline.poll(now, outputs);
            self.dsp.check_stall(now);
            self.gnss.check_stall(now);
            log_notices(pipeline);
            if now >= next_health {
                next_health = now.saturating_add(HEALTH_PERIOD_NS);
                self.publish_health(now, pipeline, outputs);
                self.summary.log(pipeline, self.gnss.gpsd_reader());
                if let Some(recorder) = &mut self.recorder {
                    recorder.flush();
                }
            }
        }
        tracing::info!("stopping");
        let now = monotonic_now_ns();
        pipeline.finish(now, outputs);
        self.dsp.link.shut();
        if let GnssInput::Serial(s) = &mut self.gnss {
            s.link.shut();
        }
        if let GnssInput::Gpsd(g) = &mut self.gnss {
            g.link.shut();
        }
        self.publish_health(now, pipeline, outputs);
        if let Some(recorder) = &mut self.recorder {
            recorder.finish();
        }
        Ok(())
    }

    /// After an opening: when the DSP port already holds bytes, its backlog gate is armed
    /// ([`BacklogGate`]); the GNSS
    /// port's backlog is drained (NMEA at 1 Hz fits in what a port holds at once) and read
    /// without making fixes ([`Pipeline::gnss_backlog`]). Neither backlog is recorded.
    fn drain_backlogs(&mut self, buf: &mut [u8], now: u64, pipeline: &mut Pipeline) {
        if std::mem::take(&mut self.dsp.backlog_due)
            && self.dsp.fd().is_some_and(|fd| bytes_waiting(fd) > 0)
        {
            self.gate.arm();
        }
        if let GnssInput::Serial(s) = &mut self.gnss {
            s.drain_backlog(buf, now, |bytes| pipeline.gnss_backlog(bytes));
        }
    }

    fn read_dsp(
        &mut self,
        buf: &mut [u8],
        revents: i16,
        pipeline: &mut Pipeline,
        outputs: &mut Outputs,
    ) {
        match self.dsp.read(buf, revents) {
            ReadOutcome::Data(n, rx) => {
                let bytes = buf.get(..n).unwrap_or_default();
                if let Some(recorder) = &mut self.recorder {
                    recorder.chunk(Stream::Dsp, rx, bytes);
                }
                let mut gated = Gated {
                    outputs,
                    gate: &mut self.gate,
                    what: self.dsp.what,
                };
                pipeline.dsp(bytes, rx, &mut gated);
                if let Some(change) = self.dsp.link.received(n, rx) {
                    log_change(self.dsp.what, &self.dsp.path, change, None);
                }
            }
            ReadOutcome::Nothing => {}
            ReadOutcome::Lost(errno) => {
                let now = monotonic_now_ns();
                pipeline.dsp_ended(now, outputs);
                self.dsp.lose(now, errno);
            }
        }
    }

    fn read_gnss(
        &mut self,
        buf: &mut [u8],
        revents: i16,
        pipeline: &mut Pipeline,
        outputs: &mut Outputs,
    ) {
        let outcome = match &mut self.gnss {
            GnssInput::Serial(s) => s.read(buf, revents),
            GnssInput::Gpsd(g) => g.read(buf),
            GnssInput::None => ReadOutcome::Nothing,
        };
        match outcome {
            ReadOutcome::Data(n, rx) => {
                let bytes = buf.get(..n).unwrap_or_default();
                match &mut self.gnss {
                    GnssInput::Serial(s) => {
                        if let Some(recorder) = &mut self.recorder {
                            recorder.chunk(Stream::Gnss, rx, bytes);
                        }
                        pipeline.gnss(bytes, rx, outputs);
                        if let Some(change) = s.link.received(n, rx) {
                            log_change(s.what, &s.path, change, None);
                        }
                    }
                    GnssInput::Gpsd(g) => {
                        if let Some(recorder) = &mut self.recorder {
                            recorder.chunk(GPSD_STREAM, rx, bytes);
                        }
                        feed_gpsd(&mut g.reader, bytes, rx, pipeline, outputs);
                        if let Some(change) = g.link.received(n, rx) {
                            log_change("gpsd", &g.address, change, None);
                        }
                    }
                    GnssInput::None => {}
                }
            }
            ReadOutcome::Nothing => {}
            ReadOutcome::Lost(errno) => {
                let now = monotonic_now_ns();
                match &mut self.gnss {
                    GnssInput::Serial(s) => {
                        pipeline.gnss_ended(now, outputs);
                        s.lose(now, errno);
                    }
                    GnssInput::Gpsd(g) => g.lose(now, errno),
                    GnssInput::None => {}
                }
            }
        }
    }

    fn publish_health(&self, now: u64, pipeline: &Pipeline, outputs: &mut Outputs) {
        let mut health = pipeline.health(now);
        health.imu_port = self.dsp.link.health();
        let mut status = 0;
        if !matches!(
            self.dsp.link.state(),
            LinkState::Open { stalled: false, .. }
        ) {
            status |= ACQ_STATUS_IMU_STALE;
        }
        if let Some(link) = self.gnss.link() {
            health.gnss_port = link.health();
            if !matches!(link.state(), LinkState::Open { stalled: false, .. }) {
                status |= ACQ_STATUS_GNSS_STALE;
            }
        }
        if let Some(gpsd) = self.gnss.gpsd_reader() {
            health.nmea = gpsd.counters().as_nmea();
        }
        if self.recorder.as_ref().is_some_and(Recorder::active) {
            status |= ACQ_STATUS_RECORDING;
        }
        health.header.status = status;
        outputs.health(health);
    }
}

fn feed_gpsd(
    reader: &mut GpsdReader,
    bytes: &[u8],
    rx: u64,
    pipeline: &mut Pipeline,
    outputs: &mut Outputs,
) {
    pipeline.poll(rx, outputs);
    reader.push(bytes, rx, |fix| pipeline.external_fix(fix, outputs));
}

/// Plays a recording into the pipeline: the recorded receive times are the pipeline's
/// times (so the messages equal the live run's), paced against the host clock at `speed`.
fn replay(
    path: &PathBuf,
    speed: Speed,
    config: &Config,
    pipeline: &mut Pipeline,
    outputs: &mut Outputs,
    stop: &AtomicBool,
) -> Result<()> {
    let file = File::open(path)
        .with_context(|| format!("cannot open the recording {}", path.display()))?;
    let mut reader = RecordingReader::new(BufReader::with_capacity(1 << 16, file))
        .with_context(|| format!("{} is not a readable recording", path.display()))?;
    tracing::info!(
        "replaying {} ({:?}) at {speed:?}",
        path.display(),
        reader.header().metadata
    );
    let latency_ns = (config.gnss().latency_s.max(0.0) * 1e9) as u64;
    let mut gpsd = GpsdReader::new(latency_ns);
    let mut summary = Summary::default();
    let wall_start = monotonic_now_ns();
    let mut first_ns: Option<u64> = None;
    let mut last_ns = 0_u64;
    let mut next_health = wall_start;
    let mut chunks = 0_u64;
    let health = |pipeline: &Pipeline, outputs: &mut Outputs, at: u64| {
        let mut h = pipeline.health(at);
        h.header.status = ACQ_STATUS_REPLAY;
        h.imu_port = PortHealth {
            state: PORT_STATE_CLOSED,
            ..PortHealth::default()
        };
        h.gnss_port = h.imu_port;
        h.imu_port.bytes_received = pipeline.dsp_counters().bytes;
        outputs.health(h);
    };
    let outcome = loop {
        if stop.load(Ordering::Relaxed) {
            break Ok(());
        }
        let chunk = match reader.next_chunk() {
            Ok(Some(chunk)) => chunk,
            Ok(None) => break Ok(()),
            Err(e) => break Err(e),
        };
        let t = chunk.host_time_ns;
        let first = *first_ns.get_or_insert(t);
        if let Speed::Factor(factor) = speed {
            let offset_ns = (t.saturating_sub(first) as f64 / factor) as u64;
            let due = wall_start.saturating_add(offset_ns);
            loop {
                let now = monotonic_now_ns();
                if now >= due || stop.load(Ordering::Relaxed) {
                    break;
                }
                std::thread::sleep(Duration::from_nanos((due - now).min(TICK_NS)));
            }
        }
        match chunk.stream {
            Stream::Dsp => pipeline.dsp(chunk.bytes, t, outputs),
            Stream::Gnss => pipeline.gnss(chunk.bytes, t, outputs),
            s if s == GPSD_STREAM => feed_gpsd(&mut gpsd, chunk.bytes, t, pipeline, outputs),
            Stream::Other(_) => {}
        }
        chunks += 1;
        last_ns = last_ns.max(t);
        log_notices(pipeline);
        let now = monotonic_now_ns();
        if now >= next_health {
            next_health = now.saturating_add(HEALTH_PERIOD_NS);
            health(pipeline, outputs, last_ns);
            summary.log(pipeline, None);
        }
    };
    pipeline.finish(last_ns, outputs);
    log_notices(pipeline);
    health(pipeline, outputs, last_ns);
    let c = pipeline.counters();
    tracing::info!(
        "replay done: {chunks} chunks, {} samples, {} fixes published",
        c.samples,
        c.fixes
    );
    outcome.with_context(|| format!("the recording {} is damaged", path.display()))
}
