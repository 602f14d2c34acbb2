//! The state of one input link (a serial port or the gpsd connection): open, reopen with
//! capped exponential backoff, stall detection, and the `PortHealth` it reports. Pure logic:
//! the caller does the I/O and tells the link what happened, with the host time.

use ins_messages::{
    PORT_STATE_CLOSED, PORT_STATE_ERROR, PORT_STATE_OPEN, PORT_STATE_OPENING, PORT_STATE_STALLED,
    PortHealth,
};

/// Timing of reopen attempts and stall detection, host ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkTiming {
    /// First wait before a reopen attempt.
    pub backoff_min_ns: u64,
    /// Longest wait between attempts (the backoff doubles up to it).
    pub backoff_max_ns: u64,
    /// No byte for this long: the link is stalled (reported, not closed).
    pub stall_ns: u64,
    /// Stalled for this long: closed and reopened (a wedged USB adapter).
    pub stall_reopen_ns: u64,
}

impl LinkTiming {
    /// For a stream expected every `period_ns`: stalled after ten periods but not under
    /// `min_stall_ns`; reopened after 10 s of silence; backoff 100 ms to 5 s.
    pub fn for_period(period_ns: u64, min_stall_ns: u64) -> Self {
        Self {
            backoff_min_ns: 100_000_000,
            backoff_max_ns: 5_000_000_000,
            stall_ns: period_ns.saturating_mul(10).max(min_stall_ns),
            stall_reopen_ns: 10_000_000_000,
        }
    }
}

/// What a link is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkState {
    /// Not open; the next attempt is due at `retry_at_ns`.
    Closed {
        /// Host time of the next open attempt, ns.
        retry_at_ns: u64,
    },
    /// Open; the last byte came at `last_rx_ns` (or the link opened then).
    Open {
        /// Host time of the last byte, or of the opening, ns.
        last_rx_ns: u64,
        /// Reported stalled.
        stalled: bool,
    },
}

/// A change worth one log line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkChange {
    /// Opened (for the first time, or again after a failure).
    Opened {
        /// Failed attempts before this one since the link last closed.
        after_failures: u32,
    },
    /// The first failed attempt after the link closed (later ones are not reported).
    OpenFailing,
    /// Lost while open (end of file, hang-up, I/O error).
    Lost,
    /// No data for the stall time.
    Stalled,
    /// Data again after a stall.
    Resumed,
    /// Closed for being stalled too long; will be reopened.
    StallReopen,
}

/// One link's state machine and counters.
#[derive(Debug, Clone)]
pub struct Link {
    timing: LinkTiming,
    state: LinkState,
    backoff_ns: u64,
    failures: u32,
    ever_opened: bool,
    health: PortHealth,
}

impl Link {
    /// A closed link whose first attempt is due at `now_ns`.
    pub fn new(timing: LinkTiming, now_ns: u64) -> Self {
        Self {
            timing,
            state: LinkState::Closed {
                retry_at_ns: now_ns,
            },
            backoff_ns: timing.backoff_min_ns,
            failures: 0,
            ever_opened: false,
            health: PortHealth {
                state: PORT_STATE_OPENING,
                ..PortHealth::default()
            },
        }
    }

    /// Where the link is.
    pub fn state(&self) -> LinkState {
        self.state
    }

    /// `true` when an open attempt is due at `now_ns`.
    pub fn open_due(&self, now_ns: u64) -> bool {
        matches!(self.state, LinkState::Closed { retry_at_ns } if now_ns >= retry_at_ns)
    }

    /// The health block for the message.
    pub fn health(&self) -> PortHealth {
        self.health
    }

    /// Host time of the next attempt, if closed.
    pub fn retry_at_ns(&self) -> Option<u64> {
        match self.state {
            LinkState::Closed { retry_at_ns } => Some(retry_at_ns),
            LinkState::Open { .. } => None,
        }
    }

    /// The open attempt at `now_ns` succeeded.
    pub fn opened(&mut self, now_ns: u64) -> LinkChange {
        let after_failures = self.failures;
        if self.ever_opened {
            self.health.reopens += 1;
        }
        self.ever_opened = true;
        self.failures = 0;
        self.backoff_ns = self.timing.backoff_min_ns;
        self.state = LinkState::Open {
            last_rx_ns: now_ns,
            stalled: false,
        };
        self.health.state = PORT_STATE_OPEN;
        LinkChange::Opened { after_failures }
    }

    /// The open attempt at `now_ns` failed with `errno` (0 if none). Returns a change only
    /// for the first failure in a row, so retries are not logged each time.
    pub fn open_failed(&mut self, now_ns: u64, errno: i32) -> Option<LinkChange> {
        self.failures = self.failures.saturating_add(1);
        self.health.errors += 1;
        self.health.last_errno = errno;
        self.health.state = PORT_STATE_ERROR;
        self.state = LinkState::Closed {
            retry_at_ns: now_ns.saturating_add(self.backoff_ns),
        };
        self.backoff_ns = self
            .backoff_ns
            .saturating_mul(2)
            .min(self.timing.backoff_max_ns);
        (self.failures == 1).then_some(LinkChange::OpenFailing)
    }

    /// `bytes` were read at `now_ns`.
    pub fn received(&mut self, bytes: usize, now_ns: u64) -> Option<LinkChange> {
        self.health.bytes_received = self.health.bytes_received.saturating_add(bytes as u64);
        if let LinkState::Open {
            last_rx_ns,
            stalled,
        } = &mut self.state
        {
            *last_rx_ns = now_ns;
            if *stalled {
                *stalled = false;
                self.health.state = PORT_STATE_OPEN;
                return Some(LinkChange::Resumed);
            }
        }
        None
    }

    /// The open link failed at `now_ns` (end of file, hang-up, `errno`; 0 if none): closed,
    /// first reopen attempt after the shortest backoff.
    pub fn lost(&mut self, now_ns: u64, errno: i32) -> LinkChange {
        self.health.errors += 1;
        self.health.last_errno = errno;
        self.close(now_ns, PORT_STATE_ERROR);
        LinkChange::Lost
    }

    /// Checks for a stall at `now_ns`. `Some(StallReopen)` means: close the port now (it is
    /// marked closed here and reopened after the shortest backoff).
    pub fn check_stall(&mut self, now_ns: u64) -> Option<LinkChange> {
        let LinkState::Open {
            last_rx_ns,
            stalled,
        } = &mut self.state
        else {
            return None;
        };
        let quiet_ns = now_ns.saturating_sub(*last_rx_ns);
        if quiet_ns >= self.timing.stall_reopen_ns {
            self.close(now_ns, PORT_STATE_STALLED);
            return Some(LinkChange::StallReopen);
        }
        if quiet_ns >= self.timing.stall_ns && !*stalled {
            *stalled = true;
            self.health.state = PORT_STATE_STALLED;
            return Some(LinkChange::Stalled);
        }
        None
    }

    /// Closed for good (shutdown).
    pub fn shut(&mut self) {
        self.state = LinkState::Closed {
            retry_at_ns: u64::MAX,
        };
        self.health.state = PORT_STATE_CLOSED;
    }

    fn close(&mut self, now_ns: u64, reported: u8) {
        self.failures = 0;
        self.backoff_ns = self.timing.backoff_min_ns;
        self.state = LinkState::Closed {
            retry_at_ns: now_ns.saturating_add(self.backoff_ns),
        };
        self.health.state = reported;
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code

    use super::*;

    const MS: u64 = 1_000_000;

    fn timing() -> LinkTiming {
        LinkTiming::for_period(62_500_000, 500 * MS)
    }

    #[test]
    fn failed_opens_back_off_doubling_to_the_cap_and_report_once() {
        let mut link = Link::new(timing(), 0);
        let mut now = 0;
        let mut waits = Vec::new();
        let mut reported = 0;
        for _ in 0..10 {
            assert!(link.open_due(now));
            if link.open_failed(now, 2).is_some() {
                reported += 1;
            }
            let next = link.retry_at_ns().unwrap();
            assert!(!link.open_due(next - 1));
            waits.push((next - now) / MS);
            now = next;
        }
        assert_eq!(
            waits,
            [100, 200, 400, 800, 1600, 3200, 5000, 5000, 5000, 5000]
        );
        assert_eq!(reported, 1);
        let h = link.health();
        assert_eq!((h.errors, h.last_errno, h.state), (10, 2, PORT_STATE_ERROR));
        assert_eq!(link.opened(now), LinkChange::Opened { after_failures: 10 });
        assert_eq!(
            link.health().reopens,
            0,
            "the first opening is not a reopen"
        );
    }

    #[test]
    fn a_lost_link_is_retried_soon_and_counted_as_a_reopen() {
        let mut link = Link::new(timing(), 0);
        link.opened(0);
        assert_eq!(link.lost(1_000 * MS, 5), LinkChange::Lost);
        assert_eq!(link.health().state, PORT_STATE_ERROR);
        assert_eq!(link.retry_at_ns(), Some(1_100 * MS));
        link.opened(1_100 * MS);
        assert_eq!(link.health().reopens, 1);
        assert_eq!(link.health().state, PORT_STATE_OPEN);
    }

    #[test]
    fn silence_is_a_stall_then_a_reopen() {
        let mut link = Link::new(timing(), 0);
        link.opened(0);
        assert_eq!(link.received(10, 100 * MS), None);
        assert_eq!(link.check_stall(700 * MS), None, "under ten periods");
        assert_eq!(link.check_stall(800 * MS), Some(LinkChange::Stalled));
        assert_eq!(link.check_stall(900 * MS), None, "reported once");
        assert_eq!(link.health().state, PORT_STATE_STALLED);
        assert_eq!(link.received(1, 950 * MS), Some(LinkChange::Resumed));
        assert_eq!(link.health().state, PORT_STATE_OPEN);
        assert_eq!(link.check_stall(10_949 * MS), Some(LinkChange::Stalled));
        assert_eq!(link.check_stall(10_950 * MS), Some(LinkChange::StallReopen));
        assert!(matches!(link.state(), LinkState::Closed { .. }));
        assert_eq!(link.health().bytes_received, 11);
    }
}
