//! The backlog gate: after the DSP port opens, no sample is published until the stream is
//! seen to arrive at the board's own pace.
//!
//! When acquisition (re)starts, the port may hold, or its writer may still deliver, seconds of
//! frames sent while nothing read them. They arrive far faster than real time, and until the
//! board→host mapping is learnt each is stamped with its receive time, so they would go out
//! as fresh. The gate measures how the receive time runs against the board time: the lag
//! `host_time_ns − 1000 · board_time_us` of a backlog shrinks by almost the host time that
//! passes (old samples first, each newer one less late), while the lag of a live stream only
//! jitters. Every `window_ns` of host time the gate compares the lag with the lag at the
//! window's start; it opens at the first window over which the lag fell by no more than
//! `TOLERANCE_NS`, and stays open until it is armed again. It opens at once for a sample on a
//! locked mapping (`RAW_STATUS_TIME_MAPPING_VALID`: its time is right, however late it
//! comes), and after `MAX_HOLD_NS` whatever the pace (a source that runs faster than real
//! time for good). What it held back is counted, and the first sample it lets through says
//! `RAW_STATUS_GAP_BEFORE`. The process arms it only when the port already holds bytes at
//! its opening.

use ins_messages::{RAW_STATUS_GAP_BEFORE, RAW_STATUS_TIME_MAPPING_VALID, RawImuSample};

/// Host time per window, ns: the least data held back at an opening.
pub const WINDOW_NS: u64 = 100_000_000;
/// Lag decrease over a window that still counts as a live stream (receive-time jitter), ns.
pub const TOLERANCE_NS: i128 = 20_000_000;
/// Longest hold, host ns from the first sample held.
pub const MAX_HOLD_NS: u64 = 2_000_000_000;

/// See the module documentation.
#[derive(Debug, Clone, Copy, Default)]
pub struct BacklogGate {
    /// Holding samples back; the lag and host time at the start of the current window.
    armed: Option<Option<(u64, i128)>>,
    /// Host time of the first sample held since the arming, ns.
    first_held_ns: Option<u64>,
    /// Samples held back since the last arming.
    held: u64,
    /// Samples held back since construction.
    held_total: u64,
}

/// What [`BacklogGate::pass`] decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Publish the sample.
    Pass,
    /// Hold it back: the stream has not yet been seen at the board's pace.
    Hold,
    /// Publish it: the gate has just opened after holding back this many samples.
    Opened {
        /// Samples held back since the port opened.
        held: u64,
        /// Opened after `MAX_HOLD_NS`, not because the stream came to the board's pace.
        timed_out: bool,
    },
}

impl BacklogGate {
    /// Closes the gate: the port has just been opened.
    pub fn arm(&mut self) {
        self.armed = Some(None);
        self.first_held_ns = None;
        self.held = 0;
    }

    /// Samples held back since construction.
    pub fn held_total(&self) -> u64 {
        self.held_total
    }

    /// Decides on `sample` (its `header.host_time_ns` the receive-time estimate while the
    /// mapping is unlearnt); sets `RAW_STATUS_GAP_BEFORE` on the first sample let through
    /// after samples were held back.
    pub fn pass(&mut self, sample: &mut RawImuSample) -> Verdict {
        let Some(window) = self.armed else {
            return Verdict::Pass;
        };
        let host_ns = sample.header.host_time_ns;
        let first_held_ns = *self.first_held_ns.get_or_insert(host_ns);
        let timed_out = host_ns.saturating_sub(first_held_ns) >= MAX_HOLD_NS;
        let lag = i128::from(host_ns) - 1000 * i128::from(sample.board_time_us);
        let at_pace = match window {
            None => {
                self.armed = Some(Some((host_ns, lag)));
                false
            }
            Some((start_ns, start_lag)) if host_ns.saturating_sub(start_ns) >= WINDOW_NS => {
                self.armed = Some(Some((host_ns, lag)));
                start_lag - lag <= TOLERANCE_NS
            }
            Some(_) => false,
        };
        if at_pace || timed_out || sample.header.has(RAW_STATUS_TIME_MAPPING_VALID) {
            self.armed = None;
            if self.held > 0 {
                sample.header.status |= RAW_STATUS_GAP_BEFORE;
            }
            return Verdict::Opened {
                held: self.held,
                timed_out: timed_out && !at_pace,
            };
        }
        self.held += 1;
        self.held_total += 1;
        Verdict::Hold
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(board_us: u64, host_ns: u64) -> RawImuSample {
        let mut s = RawImuSample {
            board_time_us: board_us,
            ..RawImuSample::default()
        };
        s.header.host_time_ns = host_ns;
        s
    }

    /// Feeds `n` samples of a 1 kHz board: sample i converted at 1 ms · i, received at
    /// `rx(i)`. Returns the index of the first sample let through and the count held.
    fn run(gate: &mut BacklogGate, n: u64, rx: impl Fn(u64) -> u64) -> Option<(u64, u64)> {
        (0..n).find_map(|i| match gate.pass(&mut sample(i * 1000, rx(i))) {
            Verdict::Opened { held, .. } => Some((i, held)),
            Verdict::Pass => Some((i, 0)),
            Verdict::Hold => None,
        })
    }

    #[test]
    fn an_open_gate_lets_everything_through() {
        let mut gate = BacklogGate::default();
        assert_eq!(gate.pass(&mut sample(0, 0)), Verdict::Pass);
    }

    #[test]
    fn a_live_stream_goes_through_after_one_window() {
        let mut gate = BacklogGate::default();
        gate.arm();
        // Received 2 ms after conversion, ± 5 ms of jitter.
        let (first, held) = run(&mut gate, 1000, |i| {
            i * 1_000_000 + 2_000_000 + (i % 7) * 700_000
        })
        .unwrap();
        assert!((95..=105).contains(&first), "{first}: about one window");
        assert_eq!(held, first);
    }

    #[test]
    fn a_backlog_is_held_back_until_the_stream_runs_at_the_board_pace() {
        let mut gate = BacklogGate::default();
        gate.arm();
        // Three seconds of backlog delivered 20 times faster than real time from 3 s on,
        // live (1 ms after conversion) once it has caught up, at sample 3157.
        let backlog = 3157;
        let rx = |i: u64| (i * 1_000_000 + 1_000_000).max(3_000_000_000 + i * 50_000);
        let (first, held) = run(&mut gate, 10_000, rx).unwrap();
        assert!(first > backlog, "{first}: a backlog sample went through");
        assert_eq!(held, first);
        let mut next = sample(first * 1000 + 1000, rx(first + 1));
        assert_eq!(gate.pass(&mut next), Verdict::Pass);
        assert_eq!(gate.held_total(), held);
    }

    #[test]
    fn a_source_faster_than_real_time_for_good_is_let_through_after_the_longest_hold() {
        let mut gate = BacklogGate::default();
        gate.arm();
        // Ten times real time throughout.
        let (first, _) = run(&mut gate, 100_000, |i| i * 100_000).unwrap();
        assert_eq!(first, 20_000, "2 s of host time");
    }

    #[test]
    fn a_sample_on_a_locked_mapping_opens_the_gate() {
        let mut gate = BacklogGate::default();
        gate.arm();
        let mut s = sample(0, 0);
        s.header.status |= RAW_STATUS_TIME_MAPPING_VALID;
        assert!(matches!(gate.pass(&mut s), Verdict::Opened { held: 0, .. }));
        assert!(!s.header.has(RAW_STATUS_GAP_BEFORE));
    }

    #[test]
    fn the_first_sample_after_a_hold_says_there_is_a_gap() {
        let mut gate = BacklogGate::default();
        gate.arm();
        let mut opened = None;
        for i in 0..200 {
            let mut s = sample(i * 1000, i * 1_000_000);
            if let Verdict::Opened { .. } = gate.pass(&mut s) {
                opened = Some(s);
                break;
            }
        }
        assert!(opened.unwrap().header.has(RAW_STATUS_GAP_BEFORE));
    }
}
