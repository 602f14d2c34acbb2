//! The IMU file read on its own thread, overlapped with the filter: rows go across in batches
//! of [`BATCH_ROWS`] from a fixed pool of batches that the consumer hands back, so nothing is
//! allocated per row and the order is the file's.

use std::io::BufRead;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::{Scope, ScopedJoinHandle};

use super::format::{ImuReader, ImuRow, KfginsError};
use super::rate::GapSummary;

/// Rows a batch carries.
pub const BATCH_ROWS: usize = 1024;

/// Batches the reader may be ahead of the filter: 16 384 rows, some 35 ms of the filter's work,
/// so that the reader's thread may wait that long for a core on a loaded machine without the
/// filter waiting for rows.
const BATCHES_AHEAD: usize = 16;

type Batch = Vec<Result<ImuRow, KfginsError>>;

/// The rows read on the other thread, in file order.
#[derive(Debug)]
pub struct RowPipe {
    full: Receiver<Batch>,
    empty: SyncSender<Batch>,
    current: Batch,
    next: usize,
}

/// Starts reading `imu` on a thread of `scope`; the thread ends at the end of the file or when
/// the [`RowPipe`] is dropped, and gives the file's gaps.
pub fn spawn<'scope, R: BufRead + Send + 'scope>(
    scope: &'scope Scope<'scope, '_>,
    imu: R,
) -> (RowPipe, ScopedJoinHandle<'scope, GapSummary>) {
    let (full_tx, full) = sync_channel::<Batch>(BATCHES_AHEAD);
    let (empty, empty_rx) = sync_channel::<Batch>(BATCHES_AHEAD + 1);
    for _ in 0..=BATCHES_AHEAD {
        // The pool is made once; a failed send cannot happen (the receiver is alive here).
        let _ = empty.send(Vec::with_capacity(BATCH_ROWS));
    }
    let handle = scope.spawn(move || {
        let mut reader = ImuReader::new(imu);
        while let Ok(mut batch) = empty_rx.recv() {
            batch.clear();
            batch.extend(reader.by_ref().take(BATCH_ROWS));
            let last = batch.len() < BATCH_ROWS;
            if batch.is_empty() || full_tx.send(batch).is_err() || last {
                break;
            }
        }
        reader.gap_summary()
    });
    let pipe = RowPipe {
        full,
        empty,
        current: Vec::new(),
        next: 0,
    };
    (pipe, handle)
}

impl Iterator for RowPipe {
    type Item = Result<ImuRow, KfginsError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(&row) = self.current.get(self.next) {
                self.next += 1;
                return Some(row);
            }
            let used = std::mem::take(&mut self.current);
            if used.capacity() > 0 {
                // The reader may have ended already: then the batch is not needed.
                let _ = self.empty.send(used);
            }
            self.current = self.full.recv().ok()?;
            self.next = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn rows_come_across_in_order_with_the_gaps() {
        let mut text = String::new();
        for k in 0..(3 * BATCH_ROWS + 17) {
            // One row missing at 2000: a gap.
            if k != 2000 {
                text.push_str(&format!("{} 0 0 0 0 0 0\n", k as f64 * 0.005));
            }
        }
        let (rows, gaps) = std::thread::scope(|scope| {
            let (pipe, handle) = spawn(scope, text.as_bytes());
            let rows: Vec<f64> = pipe.map(|r| r.unwrap().t_s).collect();
            (rows, handle.join().unwrap())
        });
        let direct: Vec<f64> = ImuReader::new(text.as_bytes())
            .map(|r| r.unwrap().t_s)
            .collect();
        assert_eq!(rows, direct);
        assert_eq!(gaps.gaps, 1);
        assert_eq!(gaps.missing_rows, 1);
    }

    #[test]
    fn dropping_the_pipe_ends_the_reader() {
        let text = "1 0 0 0 0 0 0\n".to_owned() + &"x\n".repeat(20 * BATCH_ROWS);
        std::thread::scope(|scope| {
            let (mut pipe, handle) = spawn(scope, text.as_bytes());
            assert!(pipe.next().unwrap().is_ok());
            drop(pipe);
            handle.join().unwrap();
        });
    }
}
