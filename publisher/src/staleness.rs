//! When the pose goes stale: no navigation solution for longer than a timeout, on the host's
//! receive clock (the estimator's own times cannot tell that it has stopped).

/// What changed at an observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// Nothing changed.
    None,
    /// No solution came for longer than the timeout: mark the pose stale.
    BecameStale,
    /// A solution came while stale: the pose is fresh again.
    Recovered,
}

/// Watches the receive times of navigation solutions. Before the first solution there is
/// no pose, so nothing is stale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StalenessMonitor {
    timeout_ns: u64,
    last_receive_ns: Option<u64>,
    stale: bool,
}

impl StalenessMonitor {
    /// A monitor that calls the pose stale after `timeout_ns` (host clock, ns) without a
    /// solution.
    pub const fn new(timeout_ns: u64) -> Self {
        Self {
            timeout_ns,
            last_receive_ns: None,
            stale: false,
        }
    }

    /// The timeout, ns.
    pub const fn timeout_ns(&self) -> u64 {
        self.timeout_ns
    }

    /// `true` while stale.
    pub const fn is_stale(&self) -> bool {
        self.stale
    }

    /// A solution was received at `now_ns`.
    pub fn on_solution(&mut self, now_ns: u64) -> Transition {
        self.last_receive_ns = Some(now_ns);
        if self.stale {
            self.stale = false;
            Transition::Recovered
        } else {
            Transition::None
        }
    }

    /// A check at `now_ns` (the wait's timeout tick, or any wake-up). A clock reading before
    /// the last receive (impossible on a monotonic clock) counts as no time passed.
    pub fn check(&mut self, now_ns: u64) -> Transition {
        let Some(last) = self.last_receive_ns else {
            return Transition::None;
        };
        if !self.stale && now_ns.saturating_sub(last) > self.timeout_ns {
            self.stale = true;
            Transition::BecameStale
        } else {
            Transition::None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goes_stale_after_the_timeout_and_recovers_once() {
        let mut m = StalenessMonitor::new(100);
        assert_eq!(
            m.check(1_000_000),
            Transition::None,
            "no pose yet: not stale"
        );
        assert_eq!(m.on_solution(1_000), Transition::None);
        assert_eq!(
            m.check(1_100),
            Transition::None,
            "exactly the timeout is fresh"
        );
        assert_eq!(m.check(1_101), Transition::BecameStale);
        assert!(m.is_stale());
        assert_eq!(m.check(5_000), Transition::None, "reported once");
        assert_eq!(m.on_solution(5_001), Transition::Recovered);
        assert!(!m.is_stale());
        assert_eq!(m.on_solution(5_002), Transition::None);
        assert_eq!(
            m.check(5_000),
            Transition::None,
            "clock behind: no time passed"
        );
    }
}
