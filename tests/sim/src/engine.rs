//! The simulation loop: true time advances from one event to the next (an ADC conversion of the
//! board, a GNSS fix), each event's bytes travel down their serial line to the host, and the
//! host receives them in time order.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use ins_wire::recording::Stream;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::board::{Board, BoardParams};
use crate::faults::{DspFaultInjector, DspFaultPlan};
use crate::gnss::{GnssChunk, GnssParams, GnssReceiver, NmeaFaultPlan};
use crate::output::{Emission, Outputs};
use crate::scenario::Scenario;
use crate::sensors::SensorArray;
use crate::trajectory::Trajectory;

/// Time from an ADC conversion to the first bit of its frame on the line, s.
const BOARD_PROCESSING_S: f64 = 50e-6;
/// A USB serial adapter hands received bytes to the host after its latency timer: 1 ms on an
/// installation that sets it low (the udev rule in `deploy/`), with up to another 1 ms of
/// scheduling jitter on the host.
const USB_LATENCY_S: f64 = 1e-3;
/// See `USB_LATENCY_S`.
const USB_JITTER_S: f64 = 1e-3;
/// Share of conversions whose bytes the host reads in two pieces, as a real serial read
/// splits frames wherever the adapter's buffer happened to end.
const SPLIT_READ_PROBABILITY: f64 = 0.2;
/// Seed salt of the host-link generator, so the link's randomness is its own.
const HOST_LINK_SALT: u64 = 0x484F_5354_4C49_4E4B;

/// What to simulate.
pub struct RunSpec {
    /// The motion and its environment.
    pub scenario: Scenario,
    /// The installation: channel map and sensor models, board, GNSS receiver, mounting.
    pub config: ins_config::Config,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Seed of every random generator.
    pub seed: u64,
    /// The GNSS receiver, if the run has one.
    pub gnss: Option<GnssParams>,
    /// Faults on the DSP line.
    pub dsp_faults: DspFaultPlan,
    /// Faults on the GNSS line.
    pub nmea_faults: NmeaFaultPlan,
}

/// Bytes waiting to reach the host, ordered by receive time (then by creation, for ties).
struct Pending {
    order: u64,
    emission: Emission,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    /// Reversed, so that `BinaryHeap` pops the earliest first.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .emission
            .rx_time_s
            .total_cmp(&self.emission.rx_time_s)
            .then(other.order.cmp(&self.order))
    }
}

/// A running simulation.
pub struct Simulation {
    duration_s: f64,
    trajectory: Trajectory,
    sensors: SensorArray,
    board: Board,
    dsp_baud: f64,
    dsp_faults: DspFaultInjector,
    gnss: Option<GnssReceiver>,
    link: ChaCha8Rng,
    pending: BinaryHeap<Pending>,
    created: u64,
    frames: Vec<u8>,
    spoiled: Vec<u8>,
    gnss_chunks: Vec<GnssChunk>,
    /// When the DSP line is free for the next transmission, true time s.
    dsp_line_free_s: f64,
    /// Receive time of the last DSP bytes, s: the adapter delivers in order.
    dsp_last_rx_s: f64,
    /// Receive time of the last GNSS bytes, s.
    gnss_last_rx_s: f64,
    /// Nominal sensitivity of each channel, V per SI unit (0 where it has none), for the truth.
    k_nom_v_per_si: Vec<f64>,
    now_s: f64,
    finished: bool,
}

/// What the run has produced so far, for the caller's progress display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time reached, s.
    pub t_s: f64,
    /// Simulated time of the whole run, s.
    pub duration_s: f64,
}

impl Simulation {
    /// Sets the run up; fails on a configuration the simulator cannot serve.
    pub fn new(spec: RunSpec) -> anyhow::Result<Self> {
        let RunSpec {
            scenario,
            config,
            duration_s,
            seed,
            gnss,
            dsp_faults,
            nmea_faults,
        } = spec;
        anyhow::ensure!(
            duration_s.is_finite() && duration_s > 0.0,
            "the duration must be a positive number of seconds, got {duration_s}"
        );
        let trajectory = Trajectory::with_seed(
            &scenario,
            config.mounting().vehicle_from_body_matrix(),
            seed,
        )
        .map_err(|e| anyhow::anyhow!("scenario {}: {e}", scenario.name))?;
        let sensors = SensorArray::with_turn_on(&config, seed, &scenario.realism.imu);
        let mut gnss = gnss;
        if let Some(params) = gnss.as_mut() {
            scenario.realism.gnss.apply(params);
        }
        let board = Board::new(BoardParams::from_config(&config))
            .map_err(|e| anyhow::anyhow!("board: {e}"))?;
        let dsp_baud = f64::from(config.board().baud);
        let dsp_faults = DspFaultInjector::new(dsp_faults, seed)
            .map_err(|e| anyhow::anyhow!("DSP faults: {e}"))?;
        let gnss = match gnss {
            Some(params) => Some(
                GnssReceiver::with_faults(params, nmea_faults, seed)
                    .map_err(|e| anyhow::anyhow!("GNSS receiver: {e}"))?,
            ),
            None => None,
        };
        let k_nom_v_per_si = config
            .channels()
            .iter()
            .map(|c| match &c.role {
                ins_config::ChannelRole::Gyro(i) | ins_config::ChannelRole::Accelerometer(i) => {
                    i.sensitivity_v_per_si
                }
                _ => 0.0,
            })
            .collect();
        Ok(Self {
            duration_s,
            trajectory,
            sensors,
            board,
            dsp_baud,
            dsp_faults,
            gnss,
            link: ChaCha8Rng::seed_from_u64(seed ^ HOST_LINK_SALT),
            pending: BinaryHeap::new(),
            created: 0,
            frames: Vec::with_capacity(512),
            spoiled: Vec::with_capacity(1024),
            gnss_chunks: Vec::new(),
            dsp_line_free_s: 0.0,
            dsp_last_rx_s: 0.0,
            gnss_last_rx_s: 0.0,
            k_nom_v_per_si,
            now_s: 0.0,
            finished: false,
        })
    }

    /// How far the run is.
    pub fn progress(&self) -> Progress {
        Progress {
            t_s: self.now_s,
            duration_s: self.duration_s,
        }
    }

    fn push(&mut self, stream: Stream, rx_time_s: f64, bytes: Vec<u8>) {
        self.created += 1;
        self.pending.push(Pending {
            order: self.created,
            emission: Emission {
                stream,
                rx_time_s,
                bytes,
            },
        });
    }

    /// Runs the next event. `deliver` gets, in receive-time order, every emission that the
    /// host has received by now, and `outputs` the truth row of a conversion. Returns false
    /// once the run is over (everything pending has then been delivered).
    pub fn step(
        &mut self,
        outputs: &mut Outputs,
        deliver: &mut dyn FnMut(&Emission, &mut Outputs) -> std::io::Result<()>,
    ) -> anyhow::Result<bool> {
        if self.finished {
            return Ok(false);
        }
        let t_dsp = self.board.next_conversion_s();
        let t_gnss = self
            .gnss
            .as_ref()
            .map_or(f64::INFINITY, GnssReceiver::next_epoch_s);
        let t = t_dsp.min(t_gnss);
        if t > self.duration_s {
            self.finish(outputs, deliver)?;
            return Ok(false);
        }
        self.now_s = t;
        let truth = self.trajectory.advance_to(t);
        if t_dsp <= t_gnss {
            self.conversion(&truth, outputs)?;
        } else if let Some(receiver) = &mut self.gnss {
            self.gnss_chunks.clear();
            receiver
                .epoch(&truth, &mut self.gnss_chunks)
                .map_err(|e| anyhow::anyhow!("GNSS epoch at {t} s: {e}"))?;
            let chunks = std::mem::take(&mut self.gnss_chunks);
            for chunk in &chunks {
                let bytes = chunk.as_bytes();
                if !bytes.is_empty() {
                    let rx = (chunk.t_end_s + USB_LATENCY_S).max(self.gnss_last_rx_s);
                    self.gnss_last_rx_s = rx;
                    self.push(Stream::Gnss, rx, bytes.to_vec());
                }
            }
            self.gnss_chunks = chunks;
        }
        // Whatever arrives before the next event is final: later events happen later.
        while self
            .pending
            .peek()
            .is_some_and(|p| p.emission.rx_time_s <= t)
        {
            if let Some(p) = self.pending.pop() {
                deliver(&p.emission, outputs)?;
            }
        }
        Ok(true)
    }

    /// One ADC conversion: codes, frames, faults, truth row, and the bytes on their way.
    fn conversion(
        &mut self,
        truth: &crate::truth::TruthState,
        outputs: &mut Outputs,
    ) -> anyhow::Result<()> {
        let t = truth.t_s;
        self.dsp_faults.apply_board_faults(t, &mut self.board);
        let codes = self.sensors.sample(truth);
        self.frames.clear();
        self.board.convert(&codes, &mut self.frames);
        if let Some(csv) = &mut outputs.truth {
            let (seq, t_us) = last_sample(&self.frames, codes.n);
            csv.row(
                truth,
                seq,
                t_us,
                self.sensors.channel_truth(),
                &self.k_nom_v_per_si,
            )?;
        }
        self.spoiled.clear();
        self.dsp_faults
            .process(t, &self.frames, &mut self.spoiled)
            .map_err(|e| anyhow::anyhow!("board output at {t} s: {e}"))?;
        let bytes = std::mem::take(&mut self.spoiled);
        self.send_dsp(t, &bytes);
        self.spoiled = bytes;
        Ok(())
    }

    /// Puts the bytes of a conversion (written at true time `t`) on the line to the host. The
    /// line is serial and the adapter delivers in order: a transmission starts when the last
    /// one has ended, and nothing is received before what was sent earlier.
    fn send_dsp(&mut self, t: f64, bytes: &[u8]) {
        if bytes.is_empty() {
            return;
        }
        let line_s = (ins_config::LINE_BITS_PER_BYTE as f64) * bytes.len() as f64 / self.dsp_baud;
        let first_bit = (t + BOARD_PROCESSING_S).max(self.dsp_line_free_s);
        let last_bit = first_bit + line_s;
        self.dsp_line_free_s = last_bit;
        if bytes.len() > 1 && self.link.random_bool(SPLIT_READ_PROBABILITY) {
            let cut = self.link.random_range(1..bytes.len());
            let cut_bit = first_bit + line_s * cut as f64 / bytes.len() as f64;
            let first_rx = self.dsp_rx(cut_bit);
            let second_rx = self.dsp_rx(last_bit);
            self.push(Stream::Dsp, first_rx, bytes[..cut].to_vec());
            self.push(Stream::Dsp, second_rx, bytes[cut..].to_vec());
        } else {
            let rx = self.dsp_rx(last_bit);
            self.push(Stream::Dsp, rx, bytes.to_vec());
        }
    }

    /// Host receive time of DSP bytes whose last bit left the board at `last_bit_s`.
    fn dsp_rx(&mut self, last_bit_s: f64) -> f64 {
        let rx = (last_bit_s + USB_LATENCY_S + self.link.random_range(0.0..USB_JITTER_S))
            .max(self.dsp_last_rx_s);
        self.dsp_last_rx_s = rx;
        rx
    }

    /// The end of the run: the fault plan's last word (a truncated frame), then every byte
    /// still on its way.
    fn finish(
        &mut self,
        outputs: &mut Outputs,
        deliver: &mut dyn FnMut(&Emission, &mut Outputs) -> std::io::Result<()>,
    ) -> anyhow::Result<()> {
        self.finished = true;
        let mut tail = Vec::new();
        self.dsp_faults.finish(&mut tail);
        self.send_dsp(self.duration_s, &tail);
        while let Some(p) = self.pending.pop() {
            deliver(&p.emission, outputs)?;
        }
        Ok(())
    }

    /// The counters a correct DSP reader must report for what was sent so far.
    pub fn expected_dsp(&self) -> ins_wire::DecoderCounters {
        self.dsp_faults.expected()
    }

    /// The counters a correct NMEA reader must report, when the run has a receiver.
    pub fn expected_nmea(&self) -> Option<ins_nmea::NmeaCounters> {
        self.gnss.as_ref().map(|g| *g.expected_counters())
    }
}

/// `seq` and `t_us` of the SAMPLE frame that ends `frames` (the board writes a conversion's
/// BOARD_INFO, if any, before its SAMPLE).
fn last_sample(frames: &[u8], n: u8) -> (u32, u64) {
    let len = ins_wire::frame::frame_len(ins_wire::frame::sample_payload_len(usize::from(n)));
    let Some(frame) = frames
        .len()
        .checked_sub(len)
        .and_then(|at| frames.get(at..))
    else {
        return (0, 0);
    };
    let mut seq = [0_u8; 4];
    seq.copy_from_slice(&frame[6..10]);
    let mut t_us = [0_u8; 8];
    t_us.copy_from_slice(&frame[12..20]);
    (u32::from_le_bytes(seq), u64::from_le_bytes(t_us))
}
