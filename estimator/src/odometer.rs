//! The wheel-pulse odometer: a board channel whose code is a running pulse count, turned into
//! speeds the navigator fuses at their time of validity.
//!
//! **From counts to a speed.** The count wraps at the ADC's range (`2^bits`), so the pulses
//! between two samples are the difference modulo that. They are summed over a window of
//! [`OdometerConfig::window_s`]: the mean speed over it is `pulses·metres_per_pulse / T`, valid
//! at the window's middle (for a speed that changes linearly the mean is the middle's value
//! exactly; a land vehicle's curvature over half a second is below a centimetre per second).
//! Each count is a floor of the distance, so the pulses of a window are off by less than one
//! either way with a triangular distribution, variance 1/6 pulse²: the speed's quantisation
//! sigma is `metres_per_pulse / (T·√6)`, added to the configured sigma.
//!
//! **Refusals.** A step in the count faster than [`MAX_SPEED_MPS`] (a counter reset, a
//! corrupt code), time going back or a gap beyond [`OdometerConfig::max_gap_s`] start the
//! window afresh and are counted; nothing is extrapolated across them.
//!
//! **Direction.** A pulse counter does not know it: the navigator gives the speed the sign of
//! the estimated forward velocity when that is clearly negative (reversing).

use nalgebra::Vector3;

/// A pulse rate implying more than this is refused, m/s (360 km/h).
pub const MAX_SPEED_MPS: f64 = 100.0;

/// The odometer as installed and as the filter models it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometerConfig {
    /// Index of the wheel-pulse channel on the board.
    pub channel_index: usize,
    /// Distance per pulse as configured, m (the filter estimates its error).
    pub metres_per_pulse: f64,
    /// The counter's modulus: `2^bits` of the board's ADC.
    pub count_modulus: u64,
    /// Where the odometer measures, body frame FRD, m.
    pub lever_arm_body_m: Vector3<f64>,
    /// Speed sigma beyond the quantisation, m/s.
    pub speed_sigma_mps: f64,
    /// Initial sigma of the scale-factor error, relative.
    pub scale_sigma: f64,
    /// Counting window, s.
    pub window_s: f64,
    /// Samples further apart than this start a new window, s.
    pub max_gap_s: f64,
}

/// One speed from the wheel pulses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometerSample {
    /// Time of validity (the window's middle), s.
    pub time_s: f64,
    /// Mean speed over the window, m/s, not signed.
    pub speed_mps: f64,
    /// Its sigma, m/s: the configured one and the quantisation's.
    pub sigma_mps: f64,
}

/// Counts refused by [`Odometer`] since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OdometerCounters {
    /// Speeds made.
    pub speeds: u64,
    /// Steps in the count beyond [`MAX_SPEED_MPS`].
    pub jumps: u64,
    /// Gaps or steps back in time that restarted the window.
    pub gaps: u64,
}

/// Counts to speeds. See the module documentation.
#[derive(Debug, Clone)]
pub struct Odometer {
    config: OdometerConfig,
    /// Start of the window: time, s.
    window_start_s: Option<f64>,
    /// The previous sample: time, s, and count.
    last: Option<(f64, u64)>,
    /// Pulses since the window started.
    pulses: u64,
    counters: OdometerCounters,
}

impl Odometer {
    /// An odometer with nothing counted yet.
    pub fn new(config: OdometerConfig) -> Self {
        Self {
            config,
            window_start_s: None,
            last: None,
            pulses: 0,
            counters: OdometerCounters::default(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &OdometerConfig {
        &self.config
    }

    /// Counters so far.
    pub fn counters(&self) -> OdometerCounters {
        self.counters
    }

    /// Starts again (a new timeline): the next count opens a window.
    pub fn restart(&mut self) {
        self.window_start_s = None;
        self.last = None;
        self.pulses = 0;
    }

    /// The count at `time_s`; a speed when a window is complete. No allocation.
    pub fn push(&mut self, time_s: f64, count: u64) -> Option<OdometerSample> {
        let modulus = self.config.count_modulus.max(1);
        let count = count % modulus;
        let Some((last_s, last_count)) = self.last.replace((time_s, count)) else {
            self.open(time_s);
            return None;
        };
        let dt_s = time_s - last_s;
        if !(dt_s > 0.0 && dt_s <= self.config.max_gap_s) {
            self.counters.gaps += 1;
            self.open(time_s);
            return None;
        }
        let step = (count + modulus - last_count) % modulus;
        if step as f64 * self.config.metres_per_pulse > MAX_SPEED_MPS * dt_s {
            self.counters.jumps += 1;
            self.open(time_s);
            return None;
        }
        self.pulses += step;
        let start_s = self.window_start_s?;
        let span_s = time_s - start_s;
        if span_s < self.config.window_s {
            return None;
        }
        let mpp = self.config.metres_per_pulse;
        let quantisation = mpp / (span_s * 6.0_f64.sqrt());
        let sample = OdometerSample {
            time_s: start_s + 0.5 * span_s,
            speed_mps: self.pulses as f64 * mpp / span_s,
            sigma_mps: self.config.speed_sigma_mps.hypot(quantisation),
        };
        self.counters.speeds += 1;
        self.open(time_s);
        Some(sample)
    }

    fn open(&mut self, time_s: f64) {
        self.window_start_s = Some(time_s);
        self.pulses = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> OdometerConfig {
        OdometerConfig {
            channel_index: 6,
            metres_per_pulse: 0.05,
            count_modulus: 1 << 16,
            lever_arm_body_m: Vector3::zeros(),
            speed_sigma_mps: 0.1,
            scale_sigma: 0.02,
            window_s: 0.5,
            max_gap_s: 0.5,
        }
    }

    /// Counts of a vehicle at `speed_mps` sampled every `dt_s` from `start_m`.
    fn speeds(
        odometer: &mut Odometer,
        speed_mps: f64,
        dt_s: f64,
        n: usize,
        start_m: f64,
    ) -> Vec<OdometerSample> {
        (0..n)
            .filter_map(|k| {
                let t = k as f64 * dt_s;
                let pulses = ((start_m + speed_mps * t) / 0.05).floor() as u64;
                odometer.push(t, pulses)
            })
            .collect()
    }

    #[test]
    fn a_steady_speed_is_measured_at_each_window_middle() {
        let mut odometer = Odometer::new(config());
        let out = speeds(&mut odometer, 12.3, 0.01, 301, 0.0);
        assert_eq!(out.len(), 6);
        for (k, s) in out.iter().enumerate() {
            assert!((s.time_s - (0.25 + 0.5 * k as f64)).abs() < 1e-9, "{s:?}");
            // One pulse in 0.5 s is 0.1 m/s.
            assert!((s.speed_mps - 12.3).abs() <= 0.1 + 1e-9, "{s:?}");
            assert!(s.sigma_mps > 0.1 && s.sigma_mps < 0.11);
        }
        assert_eq!(odometer.counters().speeds, 6);
    }

    #[test]
    fn the_count_wraps_at_the_adc_range() {
        let mut odometer = Odometer::new(config());
        // Start 10 pulses below the wrap: 2^16 · 0.05 m = 3276.8 m.
        let out = speeds(&mut odometer, 20.0, 0.01, 201, 3276.3);
        assert_eq!(out.len(), 4);
        assert!(
            out.iter().all(|s| (s.speed_mps - 20.0).abs() <= 0.1 + 1e-9),
            "{out:?}"
        );
        assert_eq!(odometer.counters().jumps, 0);
    }

    #[test]
    fn a_jump_or_a_gap_restarts_the_window_and_is_counted() {
        let mut odometer = Odometer::new(config());
        assert_eq!(odometer.push(0.0, 100), None);
        // 30 000 pulses in 10 ms: 150 km in a hundredth of a second.
        assert_eq!(odometer.push(0.01, 30_100), None);
        assert_eq!(odometer.counters().jumps, 1);
        assert_eq!(odometer.push(2.0, 30_100), None);
        assert_eq!(odometer.push(1.9, 30_100), None);
        assert_eq!(odometer.counters().gaps, 2);
        // Standing still after the restart: zero speed, a window later.
        let out: Vec<_> = (1..=60)
            .filter_map(|k| odometer.push(1.9 + 0.01 * f64::from(k), 30_100))
            .collect();
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].speed_mps, 0.0);
    }
}
