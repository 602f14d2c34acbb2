//! `ins demo --speed max`: a live pseudo-terminal has no pace to put on the receive times (the
//! whole drive arrives at once and every fix gets the same time), so the simulator writes a
//! recording with simulated receive times and acquisition replays it, once the estimator and
//! the publisher have said they are ready (systemd's `READY=1` on a socket of the demo's).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};

use crate::binaries::SIM;
use crate::child::{ChildProcess, describe};
use crate::demo::{START_TIMEOUT, STOP_TIMEOUT, log_tail};

/// Longest wait for the simulator to write the recording of a `--speed max` run.
const RECORDING_TIMEOUT: Duration = Duration::from_secs(600);
/// Board samples per second of host time that a `--speed max` replay feeds the chain: what the
/// estimator and the publisher keep up with on a loaded two-core machine, so that no queue
/// overflows (a live run at `--speed 10` of the 200 Hz configuration is 2 000 a second).
pub const MAX_REPLAY_SAMPLES_PER_S: f64 = 4_000.0;

/// The replay factor for `--speed max`: [`MAX_REPLAY_SAMPLES_PER_S`] at `sample_rate_hz`,
/// never below real time.
pub fn max_replay_factor(sample_rate_hz: f64) -> f64 {
    if sample_rate_hz.is_finite() && sample_rate_hz > 0.0 {
        (MAX_REPLAY_SAMPLES_PER_S / sample_rate_hz).max(1.0)
    } else {
        1.0
    }
}

/// Waits for the simulator to have written its recording (it ends by itself).
pub fn wait_for_recording(
    sim: &mut ChildProcess,
    dir: &Path,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let started = Instant::now();
    loop {
        if let Some(status) = sim.try_wait()? {
            if status.success() {
                return Ok(());
            }
            bail!(
                "ins-sim ended with {}; its log ends:\n{}",
                describe(status),
                log_tail(dir, SIM)
            );
        }
        if stop.load(Ordering::Relaxed) || started.elapsed() > RECORDING_TIMEOUT {
            let _ = sim.stop(STOP_TIMEOUT);
            bail!("the simulation was stopped before its recording was written");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// systemd's readiness protocol without systemd: a datagram socket given to the processes as
/// `NOTIFY_SOCKET`, on which each says `READY=1` once its services are up.
pub struct ReadySocket {
    socket: std::os::unix::net::UnixDatagram,
    /// The socket's path, for `NOTIFY_SOCKET`.
    pub path: PathBuf,
}

impl ReadySocket {
    /// Binds `notify.sock` in `dir`.
    pub fn bind(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join("notify.sock");
        let socket = std::os::unix::net::UnixDatagram::bind(&path)
            .with_context(|| format!("cannot bind {}", path.display()))?;
        socket.set_read_timeout(Some(Duration::from_millis(100)))?;
        Ok(Self { socket, path })
    }

    /// Waits for `count` `READY=1`, while `failure` says nothing (a process that ended).
    pub fn wait_for(
        &self,
        count: usize,
        mut failure: impl FnMut() -> Option<String>,
        stop: &AtomicBool,
    ) -> anyhow::Result<()> {
        let started = Instant::now();
        let mut ready = 0;
        let mut buf = [0_u8; 256];
        while ready < count {
            if let Ok(n) = self.socket.recv(&mut buf) {
                let text = String::from_utf8_lossy(&buf[..n]);
                ready += text.lines().filter(|l| *l == "READY=1").count();
            }
            if let Some(f) = failure() {
                bail!("{f}");
            }
            if stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            if started.elapsed() > START_TIMEOUT {
                bail!("the processes were not ready within {START_TIMEOUT:?}");
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_replay_factor_holds_the_sample_rate() {
        assert_eq!(max_replay_factor(16.0), 250.0);
        assert_eq!(max_replay_factor(200.0), 20.0);
        // A board faster than the budget is replayed at real time, never slower.
        assert_eq!(max_replay_factor(10_000.0), 1.0);
        assert_eq!(max_replay_factor(0.0), 1.0);
        assert_eq!(max_replay_factor(f64::NAN), 1.0);
    }
}
