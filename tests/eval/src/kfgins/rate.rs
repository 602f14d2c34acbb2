//! The IMU's sample interval watched: the nominal interval from the first intervals, and the
//! gaps against it (how many, the longest, how many rows they miss).

/// How many intervals at the start of an IMU file give the nominal interval (their median).
pub const RATE_WINDOW: usize = 15;

/// What the gaps of a file amount to.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GapSummary {
    /// The nominal interval, s, once known.
    pub median_interval_s: Option<f64>,
    /// Intervals more than 50 % away from the nominal one (missing or doubled samples).
    pub gaps: u64,
    /// The longest interval found to be a gap, s (0 without gaps).
    pub longest_s: f64,
    /// Rows the gaps miss: for each gap longer than the nominal interval, its length in
    /// nominal intervals, rounded, less one.
    pub missing_rows: u64,
}

/// Watches a sample interval: the median of the first [`RATE_WINDOW`] intervals is the nominal
/// one, and an interval more than 50 % away from it is a gap. A median, not a mean, so a gap
/// among the first rows does not shift the nominal interval.
#[derive(Debug, Clone, Copy)]
pub struct RateCheck {
    window_s: [f64; RATE_WINDOW],
    filled: usize,
    summary: GapSummary,
}

impl Default for RateCheck {
    fn default() -> Self {
        Self::new()
    }
}

impl RateCheck {
    /// A check that has seen no interval yet.
    pub fn new() -> Self {
        Self {
            window_s: [0.0; RATE_WINDOW],
            filled: 0,
            summary: GapSummary::default(),
        }
    }

    /// Takes the next interval, s; true when it is a gap against the nominal interval (always
    /// false until the nominal interval is known; the window's own gaps are counted in
    /// [`Self::gaps`] when it completes).
    pub fn observe(&mut self, interval_s: f64) -> bool {
        if let Some(median_s) = self.summary.median_interval_s {
            return self.count(interval_s, median_s);
        }
        if let Some(slot) = self.window_s.get_mut(self.filled) {
            *slot = interval_s;
            self.filled += 1;
        }
        if self.filled == RATE_WINDOW {
            let mut sorted = self.window_s;
            sorted.sort_by(f64::total_cmp);
            let median_s = sorted[RATE_WINDOW / 2];
            self.summary.median_interval_s = Some(median_s);
            for interval_s in self.window_s {
                self.count(interval_s, median_s);
            }
        }
        false
    }

    fn count(&mut self, interval_s: f64, median_s: f64) -> bool {
        // NaN (only from an infinite interval against an infinite median) counts as a gap.
        let deviation_s = (interval_s - median_s).abs();
        let gap = deviation_s > 0.5 * median_s || deviation_s.is_nan();
        if gap {
            let s = &mut self.summary;
            s.gaps = s.gaps.saturating_add(1);
            s.longest_s = s.longest_s.max(interval_s);
            let missing = (interval_s / median_s).round() - 1.0;
            if missing >= 1.0 {
                // Saturating float-to-integer conversion: an absurd gap counts as u64::MAX.
                s.missing_rows = s.missing_rows.saturating_add(missing as u64);
            }
        }
        gap
    }

    /// The nominal interval, s: the median of the first [`RATE_WINDOW`] intervals, once seen.
    pub fn median_interval_s(&self) -> Option<f64> {
        self.summary.median_interval_s
    }

    /// Intervals found to be gaps so far, those of the window included.
    pub fn gaps(&self) -> u64 {
        self.summary.gaps
    }

    /// The gaps so far.
    pub fn summary(&self) -> GapSummary {
        self.summary
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_summarised_with_the_rows_they_miss() {
        let mut check = RateCheck::new();
        for k in 0..RATE_WINDOW {
            // One gap of three missing rows inside the window.
            check.observe(if k == 2 { 0.02 } else { 0.005 });
        }
        assert!(check.observe(0.051)); // ten intervals: nine rows missing
        assert!(check.observe(0.0024)); // a doubled sample: a gap, no row missing
        assert!(!check.observe(0.005));
        let s = check.summary();
        assert_eq!(s.gaps, 3);
        assert_eq!(s.missing_rows, 3 + 9);
        assert_eq!(s.longest_s, 0.051);
        assert_eq!(s.median_interval_s, Some(0.005));
    }
}
