//! The NMEA port, on a thread of its own: a serial port or pseudo-terminal can block (a full
//! line, nobody reading), and the fan-out must never wait on it. The fan-out hands over
//! solutions through a bounded queue with `try_send`; a full queue drops the epoch and counts it.

use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use ins_messages::NavSolution;
use thiserror::Error;

use crate::nmea_out::{NmeaOptions, nmea_epoch};

/// Epochs waiting for the port at most.
const QUEUE_LEN: usize = 8;

/// Why the NMEA port could not be set up.
#[derive(Debug, Error)]
pub enum NmeaSinkError {
    /// The port would not open.
    #[error("cannot open NMEA port {path}: {source}")]
    Open {
        /// The port.
        path: String,
        /// serialport's error.
        source: serialport::Error,
    },
    /// The thread could not be started.
    #[error("cannot start the NMEA thread: {0}")]
    Thread(#[source] std::io::Error),
}

/// Counters of the NMEA output, shared with its thread.
#[derive(Debug, Default)]
pub struct NmeaCounters {
    /// Epochs written.
    pub written: AtomicU64,
    /// Epochs dropped because the queue was full (the port not keeping up).
    pub dropped: AtomicU64,
    /// Epochs that could not be formatted or written.
    pub errors: AtomicU64,
}

/// One epoch's input: the solution and whether it is stale.
type Job = (NavSolution, bool);

/// The fan-out's end of the NMEA output.
#[derive(Debug)]
pub struct NmeaSink {
    queue: Option<SyncSender<Job>>,
    counters: Arc<NmeaCounters>,
    thread: Option<JoinHandle<()>>,
}

impl NmeaSink {
    /// Opens `path` (a serial port or pseudo-terminal) at `baud` (8N1, no flow control) and
    /// starts the writer thread.
    pub fn open(path: &str, baud: u32, options: NmeaOptions) -> Result<Self, NmeaSinkError> {
        let port = serialport::new(path, baud)
            .open_native()
            .map_err(|source| NmeaSinkError::Open {
                path: path.to_owned(),
                source,
            })?;
        Self::start(port, options)
    }

    /// Starts the writer thread on any byte sink.
    pub fn start(
        port: impl Write + Send + 'static,
        options: NmeaOptions,
    ) -> Result<Self, NmeaSinkError> {
        let (queue, jobs) = sync_channel(QUEUE_LEN);
        let counters = Arc::new(NmeaCounters::default());
        let thread_counters = Arc::clone(&counters);
        let thread = std::thread::Builder::new()
            .name("nmea-out".to_owned())
            .spawn(move || write_epochs(port, &jobs, &options, &thread_counters))
            .map_err(NmeaSinkError::Thread)?;
        Ok(Self {
            queue: Some(queue),
            counters,
            thread: Some(thread),
        })
    }

    /// Hands an epoch to the thread without waiting; dropped (and counted) if it is behind.
    pub fn offer(&self, nav: &NavSolution, stale: bool) {
        let Some(queue) = &self.queue else { return };
        match queue.try_send((*nav, stale)) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.counters.dropped.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => {
                self.counters.errors.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// The counters.
    pub fn counters(&self) -> &NmeaCounters {
        &self.counters
    }
}

impl Drop for NmeaSink {
    fn drop(&mut self) {
        // Closing the queue ends the thread once it has written what is queued.
        self.queue = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn write_epochs(
    mut port: impl Write,
    jobs: &Receiver<Job>,
    options: &NmeaOptions,
    counters: &NmeaCounters,
) {
    let mut reported = false;
    while let Ok((nav, stale)) = jobs.recv() {
        let written = nmea_epoch(&nav, stale, options)
            .map_err(|e| e.to_string())
            .and_then(|epoch| {
                epoch
                    .lines()
                    .iter()
                    .try_for_each(|line| port.write_all(line))
                    .and_then(|()| port.flush())
                    .map_err(|e| e.to_string())
            });
        match written {
            Ok(()) => {
                counters.written.fetch_add(1, Ordering::Relaxed);
            }
            Err(e) => {
                counters.errors.fetch_add(1, Ordering::Relaxed);
                // Once: a port that keeps failing must not flood the log.
                if !reported {
                    tracing::warn!("NMEA output: {e}");
                    reported = true;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;

    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn writes_five_lines_per_epoch_and_counts() {
        let out = Shared::default();
        let sink = NmeaSink::start(out.clone(), NmeaOptions::default()).unwrap();
        let nav = NavSolution {
            q_nav_from_body: [1.0, 0.0, 0.0, 0.0],
            channel_count: 1,
            ..NavSolution::default()
        };
        sink.offer(&nav, false);
        sink.offer(&nav, true);
        let counters = Arc::clone(&sink.counters);
        drop(sink);
        let text = String::from_utf8(out.0.lock().unwrap().clone()).unwrap();
        assert_eq!(text.lines().count(), 10);
        assert_eq!(counters.written.load(Ordering::Relaxed), 2);
        assert_eq!(counters.errors.load(Ordering::Relaxed), 0);
    }
}
