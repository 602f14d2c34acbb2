//! The restart delay of a supervised process: 100 ms after the first failure, doubling at each
//! failure in a row up to 10 s, and back to 100 ms once a run has lasted 60 s (a process that
//! ran that long was healthy; its next failure is a new story, not the next of a series).

use std::time::Duration;

/// Restart delays of one process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Backoff {
    initial: Duration,
    max: Duration,
    reset_after: Duration,
    next: Duration,
}

impl Default for Backoff {
    fn default() -> Self {
        Self::new(
            Duration::from_millis(100),
            Duration::from_secs(10),
            Duration::from_secs(60),
        )
    }
}

impl Backoff {
    /// Delays from `initial` doubling to `max`, reset after a run of `reset_after`.
    pub fn new(initial: Duration, max: Duration, reset_after: Duration) -> Self {
        Self {
            initial,
            max: max.max(initial),
            reset_after,
            next: initial,
        }
    }

    /// The delay before restarting a process that ran for `ran_for` and then ended.
    pub fn after_run(&mut self, ran_for: Duration) -> Duration {
        if ran_for >= self.reset_after {
            self.next = self.initial;
        }
        let delay = self.next;
        self.next = self.next.saturating_mul(2).min(self.max);
        delay
    }

    /// The delay before the next attempt after a start that failed outright (the executable
    /// could not be run): counted as a run of no time.
    pub fn after_failed_start(&mut self) -> Duration {
        self.after_run(Duration::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_from_100_ms_to_10_s() {
        let mut b = Backoff::default();
        let delays: Vec<u64> = (0..10)
            .map(|_| b.after_run(Duration::from_secs(1)).as_millis() as u64)
            .collect();
        assert_eq!(
            delays,
            [100, 200, 400, 800, 1600, 3200, 6400, 10_000, 10_000, 10_000]
        );
    }

    #[test]
    fn a_minute_of_good_running_resets_it() {
        let mut b = Backoff::default();
        for _ in 0..5 {
            b.after_run(Duration::from_secs(1));
        }
        assert_eq!(b.after_run(Duration::from_secs(59)).as_millis(), 3200);
        assert_eq!(b.after_run(Duration::from_secs(60)).as_millis(), 100);
        assert_eq!(b.after_failed_start().as_millis(), 200);
    }
}
