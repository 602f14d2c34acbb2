//! Where the simulated byte streams and the truth go: raw files, a recording with simulated
//! receive times, serial devices or pseudo-terminals, and the truth CSV.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use ins_wire::recording::{RecordingHeader, RecordingWriter, Stream};

use crate::sensors::ChannelTruth;
use crate::truth::TruthState;

/// Bytes that reach the host at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Emission {
    /// Which line.
    pub stream: Stream,
    /// Host receive time, s since the start of the simulation (the host clock is true time).
    pub rx_time_s: f64,
    /// The bytes, as the host would read them.
    pub bytes: Vec<u8>,
}

/// The host's monotonic clock reading at simulation time 0, ns. Recordings carry receive times
/// on this clock; any fixed value works, a non-zero one catches code that assumes zero.
pub const HOST_CLOCK_AT_START_NS: u64 = 1_000_000_000_000;

/// Host monotonic time of a simulation time, ns.
pub fn host_time_ns(t_s: f64) -> u64 {
    HOST_CLOCK_AT_START_NS + (t_s.max(0.0) * 1e9).round() as u64
}

/// The open outputs. Each is optional; a run with none of them still counts.
#[derive(Default)]
pub struct Outputs {
    /// The DSP board's raw bytes.
    pub dsp_file: Option<BufWriter<File>>,
    /// The GNSS receiver's raw bytes.
    pub gnss_file: Option<BufWriter<File>>,
    /// Both streams with receive times.
    pub recording: Option<RecordingWriter<BufWriter<File>>>,
    /// A live DSP line (serial device or pseudo-terminal master).
    pub dsp_port: Option<Box<dyn Write + Send>>,
    /// A live GNSS line.
    pub gnss_port: Option<Box<dyn Write + Send>>,
    /// The truth CSV.
    pub truth: Option<TruthCsv<BufWriter<File>>>,
}

fn create(path: &Path) -> io::Result<BufWriter<File>> {
    File::create(path)
        .map(|f| BufWriter::with_capacity(1 << 16, f))
        .map_err(|e| io::Error::new(e.kind(), format!("cannot create {}: {e}", path.display())))
}

impl Outputs {
    /// Opens a raw DSP capture file.
    pub fn open_dsp_file(&mut self, path: &Path) -> io::Result<()> {
        self.dsp_file = Some(create(path)?);
        Ok(())
    }

    /// Opens a raw NMEA file.
    pub fn open_gnss_file(&mut self, path: &Path) -> io::Result<()> {
        self.gnss_file = Some(create(path)?);
        Ok(())
    }

    /// Opens a recording; `metadata` describes the run (scenario, seed, configuration).
    pub fn open_recording(&mut self, path: &Path, metadata: String) -> io::Result<()> {
        let header = RecordingHeader {
            start_host_time_ns: HOST_CLOCK_AT_START_NS,
            start_utc_unix_ns: 0,
            metadata,
        };
        self.recording =
            Some(RecordingWriter::new(create(path)?, &header).map_err(io::Error::other)?);
        Ok(())
    }

    /// Opens the truth CSV for `channels` channels.
    pub fn open_truth(&mut self, path: &Path, channels: usize) -> io::Result<()> {
        self.truth = Some(TruthCsv::new(create(path)?, channels)?);
        Ok(())
    }

    /// Writes bytes that reach the host, to every output of their stream.
    pub fn emit(&mut self, e: &Emission) -> io::Result<()> {
        let (file, port) = match e.stream {
            Stream::Dsp => (&mut self.dsp_file, &mut self.dsp_port),
            Stream::Gnss => (&mut self.gnss_file, &mut self.gnss_port),
            Stream::Other(_) => return Ok(()),
        };
        if let Some(f) = file {
            f.write_all(&e.bytes)?;
        }
        if let Some(p) = port {
            p.write_all(&e.bytes)?;
            p.flush()?;
        }
        if let Some(r) = &mut self.recording {
            r.write_chunk(e.stream, host_time_ns(e.rx_time_s), &e.bytes)
                .map_err(io::Error::other)?;
        }
        Ok(())
    }

    /// Flushes everything.
    pub fn flush(&mut self) -> io::Result<()> {
        for f in [&mut self.dsp_file, &mut self.gnss_file]
            .into_iter()
            .flatten()
        {
            f.flush()?;
        }
        for p in [&mut self.dsp_port, &mut self.gnss_port]
            .into_iter()
            .flatten()
        {
            p.flush()?;
        }
        if let Some(r) = &mut self.recording {
            r.flush().map_err(io::Error::other)?;
        }
        if let Some(t) = &mut self.truth {
            t.out.flush()?;
        }
        Ok(())
    }
}

/// The truth, one row per ADC conversion.
pub struct TruthCsv<W: Write> {
    out: W,
}

/// The columns before the per-channel ones.
pub const TRUTH_COLUMNS: &[&str] = &[
    "t_s",
    "board_seq",
    "board_t_us",
    "lat_deg",
    "lon_deg",
    "height_m",
    "vel_n_mps",
    "vel_e_mps",
    "vel_d_mps",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "rate_x_radps",
    "rate_y_radps",
    "rate_z_radps",
    "f_x_mps2",
    "f_y_mps2",
    "f_z_mps2",
    "distance_m",
    "temperature_c",
    "gnss_visible",
];

impl<W: Write> TruthCsv<W> {
    /// Writes the header: the columns above, then for each channel `i` its true input
    /// (`ch{i}_x_si`: rad/s, m/s², °C, m or 0 by kind), offset (`ch{i}_b_v`), sensitivity
    /// drift (`ch{i}_dk_v_per_si`) and nominal sensitivity (`ch{i}_k_nom_v_per_si`).
    pub fn new(mut out: W, channels: usize) -> io::Result<Self> {
        let mut header = TRUTH_COLUMNS.join(",");
        for i in 0..channels {
            header.push_str(&format!(
                ",ch{i}_x_si,ch{i}_b_v,ch{i}_dk_v_per_si,ch{i}_k_nom_v_per_si"
            ));
        }
        writeln!(out, "{header}")?;
        Ok(Self { out })
    }

    /// One row. Full precision (`{:?}` prints the shortest exact decimal), so the file is the
    /// truth to the bit.
    pub fn row(
        &mut self,
        truth: &TruthState,
        board_seq: u32,
        board_t_us: u64,
        channels: &[ChannelTruth],
        k_nom_v_per_si: &[f64],
    ) -> io::Result<()> {
        let t = truth;
        let q = t.q_nav_from_body;
        let v = t.vel_ned_mps;
        let w = t.rate_body_radps;
        let f = t.specific_force_body_mps2;
        write!(
            self.out,
            "{:?},{board_seq},{board_t_us},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{}",
            t.t_s,
            t.lat_rad.to_degrees(),
            t.lon_rad.to_degrees(),
            t.height_m,
            v[0],
            v[1],
            v[2],
            t.roll_rad.to_degrees(),
            t.pitch_rad.to_degrees(),
            t.yaw_rad.to_degrees(),
            q[0],
            q[1],
            q[2],
            q[3],
            w[0],
            w[1],
            w[2],
            f[0],
            f[1],
            f[2],
            t.distance_m,
            t.temperature_c,
            u8::from(t.gnss_visible),
        )?;
        for (i, c) in channels.iter().enumerate() {
            let k_nom = k_nom_v_per_si.get(i).copied().unwrap_or(0.0);
            write!(
                self.out,
                ",{:?},{:?},{:?},{:?}",
                c.input_si, c.offset_v, c.sensitivity_drift_v_per_si, k_nom
            )?;
        }
        writeln!(self.out)
    }
}

/// A live port's writer that waits for a slow reader instead of failing: a pseudo-terminal
/// (or a serial driver) whose reader falls behind, on a loaded host, fills its buffer and a
/// write then times out; the stream waits (retrying every millisecond) and fails only after
/// [`PatientWriter::GIVE_UP`] without any progress.
#[derive(Debug)]
pub struct PatientWriter<W>(pub W);

impl<W> PatientWriter<W> {
    /// Longest wait without progress before a write fails.
    pub const GIVE_UP: std::time::Duration = std::time::Duration::from_secs(60);

    fn retry<T>(mut op: impl FnMut() -> io::Result<T>) -> io::Result<T> {
        let start = std::time::Instant::now();
        loop {
            match op() {
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::TimedOut
                            | io::ErrorKind::WouldBlock
                            | io::ErrorKind::Interrupted
                    ) && start.elapsed() < Self::GIVE_UP =>
                {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
                other => return other,
            }
        }
    }
}

impl<W: Write> Write for PatientWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let inner = &mut self.0;
        Self::retry(|| inner.write(buf))
    }

    fn flush(&mut self) -> io::Result<()> {
        let inner = &mut self.0;
        Self::retry(|| inner.flush())
    }
}

#[cfg(test)]
mod patient_tests {
    use super::*;

    /// Times out twice, then takes everything.
    struct Slow(u32, Vec<u8>);

    impl Write for Slow {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.0 > 0 {
                self.0 -= 1;
                return Err(io::Error::new(io::ErrorKind::TimedOut, "full"));
            }
            self.1.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_full_line_is_waited_for() {
        let mut w = PatientWriter(Slow(2, Vec::new()));
        w.write_all(b"frame").unwrap();
        assert_eq!(w.0.1, b"frame");
    }

    #[test]
    fn other_errors_are_not_retried() {
        struct Broken;
        impl Write for Broken {
            fn write(&mut self, _: &[u8]) -> io::Result<usize> {
                Err(io::Error::new(io::ErrorKind::BrokenPipe, "gone"))
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let e = PatientWriter(Broken).write_all(b"x").unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::BrokenPipe);
    }
}
