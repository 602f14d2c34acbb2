//! `[filter]`: tuning of the primary (sensor) and secondary (navigation) Kalman filters.
//!
//! Every key has a default; the per-channel noise and drift models live in `[[channel]]`.

use serde::{Deserialize, Serialize};

use crate::diagnostic::{Allowed, Report};

/// Which sensor parameters the primary filters estimate (the accuracy benchmark compares all).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FilterMode {
    /// Nominal offset and sensitivity, no primary filter.
    #[serde(rename = "fixed")]
    Fixed,
    /// Offset estimated, sensitivity nominal (the usual approach).
    #[serde(rename = "offset")]
    Offset,
    /// Offset and sensitivity drift estimated (the paper's approach).
    #[default]
    #[serde(rename = "offset+sensitivity")]
    OffsetAndSensitivity,
    /// No primary filter: the secondary (navigation) filter estimates every sensor's bias
    /// and scale factor among its own states (the usual loosely coupled INS), for comparison
    /// with the cascade.
    #[serde(rename = "joint")]
    Joint,
}

impl FilterMode {
    /// Every mode, in the order the accuracy benchmark reports them.
    pub const ALL: [Self; 4] = [
        Self::Fixed,
        Self::Offset,
        Self::OffsetAndSensitivity,
        Self::Joint,
    ];

    /// The mode as written in the configuration.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Offset => "offset",
            Self::OffsetAndSensitivity => "offset+sensitivity",
            Self::Joint => "joint",
        }
    }

    /// Parses a mode as written in the configuration.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// `[filter]`: Kalman filter tuning. Units are in the key names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterConfig {
    /// What the primary filters estimate; default `"offset+sensitivity"`.
    pub mode: FilterMode,
    /// Probability of the chi-square gate on GNSS innovations (0.5 to < 1, default 0.999):
    /// a fix whose normalised innovation lies beyond this quantile is rejected and counted.
    pub gnss_gate_probability: f64,
    /// GNSS position sigma in m, used when the receiver reports none (no GST); default 5.
    pub gnss_position_sigma_m: f64,
    /// GNSS velocity sigma in m/s, used when the receiver reports none; default 0.3.
    pub gnss_velocity_sigma_mps: f64,
    /// Correlation time in s of the receiver's position errors, 0 to 3600; default 0 (white,
    /// each fix independent). Real receivers' errors wander over a minute or more; with a
    /// correlation time the filter no longer claims a position better than a fix.
    pub gnss_position_correlation_time_s: f64,
    /// With a correlation time, the part of a fix's sigma that is white noise (the rest is the
    /// receiver's slowly wandering bias, which the filter estimates as three states);
    /// default 0.3.
    pub gnss_position_white_fraction: f64,
    /// How far back in s a late GNSS fix is still fused at its time of validity, 0 to 10;
    /// default 1. Must cover `gnss.latency_s`.
    pub fixed_delay_horizon_s: f64,
    /// Apply the land-vehicle constraint (no sideways or vertical velocity in the vehicle
    /// frame); default true. Without it a MEMS filter drifts tens of metres a minute.
    pub vehicle_constraint: bool,
    /// Sigma in m/s of the constraint's zero lateral velocity (skid, crab); default 0.2.
    pub constraint_lateral_velocity_sigma_mps: f64,
    /// Sigma in m/s of the constraint's zero vertical velocity (suspension); default 0.1.
    pub constraint_vertical_velocity_sigma_mps: f64,
    /// Length in s of the standstill detector's window; default 1.
    pub standstill_window_s: f64,
    /// Standstill needs the std-dev of each corrected turn rate below this, °/s; default 0.5.
    pub standstill_max_rate_std_dps: f64,
    /// Standstill needs the std-dev of each specific force below this, m/s²; default 0.1.
    pub standstill_max_accel_std_mps2: f64,
    /// Standstill needs the mean corrected turn rate below this, °/s; default 1. Variance alone
    /// also fires during steady cruising.
    pub standstill_max_mean_rate_dps: f64,
    /// Standstill needs the mean horizontal specific force (local-level frame) below this,
    /// m/s²; default 0.05. Variance alone also fires during constant braking, and a gentle start
    /// (a scale train's 0.25 m/s²) would pass a looser limit, with the zero-velocity updates then
    /// holding the speed at zero.
    pub standstill_max_mean_horizontal_accel_mps2: f64,
    /// Standstill needs the GNSS speed, when there is a fix, below this, m/s; default 0.3.
    pub standstill_max_gnss_speed_mps: f64,
    /// Sigma in m/s of the zero-velocity update at standstill; default 0.02.
    pub zero_velocity_sigma_mps: f64,
    /// Sigma in °/s of the zero-rate update at standstill (the gyros then read Earth rate
    /// only); default 0.1.
    pub zero_rate_sigma_dps: f64,
    /// Sigma in m/s of the wheel-pulse speed beyond the pulses' own quantisation (slip, an
    /// uneven road), used only with a wheel-pulse channel; default 0.1.
    pub odometer_speed_sigma_mps: f64,
    /// Initial sigma of the odometer's scale-factor error, relative (tyre wear and pressure
    /// make `metres_per_pulse` wrong by a per cent or two); the filter estimates it while GNSS
    /// is there; default 0.02.
    pub odometer_scale_sigma: f64,
    /// Interval over which wheel pulses are counted into one speed, s: one pulse in it is
    /// the speed's resolution. At most twice `fixed_delay_horizon_s` (the speed is valid at
    /// the interval's middle, which the filter must not have passed); default 0.5.
    pub odometer_window_s: f64,
    /// Where the odometer measures, in the IMU's body frame, FRD, m: the point whose speed
    /// the pulses count (the middle of the axle for an averaged axle speed, the wheel's
    /// centre for one wheel); default [0, 0, 0].
    pub odometer_lever_arm_body_m: [f64; 3],
    /// Initial horizontal and vertical position sigma in m; default 10.
    pub initial_position_sigma_m: f64,
    /// Initial velocity sigma in m/s; default 1.
    pub initial_velocity_sigma_mps: f64,
    /// Initial roll and pitch sigma in degrees, after levelling at rest; default 5.
    pub initial_tilt_sigma_deg: f64,
    /// Heading sigma in degrees when the heading is first set from GNSS course; default 10.
    pub initial_heading_sigma_deg: f64,
    /// A gap between samples longer than this, in s, is a time fault: the filter stops
    /// predicting across it and reinitialises; default 0.5.
    pub max_sample_gap_s: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            mode: FilterMode::OffsetAndSensitivity,
            gnss_gate_probability: 0.999,
            gnss_position_sigma_m: 5.0,
            gnss_velocity_sigma_mps: 0.3,
            gnss_position_correlation_time_s: 0.0,
            gnss_position_white_fraction: 0.5,
            fixed_delay_horizon_s: 1.0,
            vehicle_constraint: true,
            constraint_lateral_velocity_sigma_mps: 0.2,
            constraint_vertical_velocity_sigma_mps: 0.1,
            standstill_window_s: 1.0,
            standstill_max_rate_std_dps: 0.5,
            standstill_max_accel_std_mps2: 0.1,
            standstill_max_mean_rate_dps: 1.0,
            standstill_max_mean_horizontal_accel_mps2: 0.05,
            standstill_max_gnss_speed_mps: 0.3,
            zero_velocity_sigma_mps: 0.02,
            zero_rate_sigma_dps: 0.1,
            odometer_speed_sigma_mps: 0.1,
            odometer_scale_sigma: 0.02,
            odometer_window_s: 0.5,
            odometer_lever_arm_body_m: [0.0; 3],
            initial_position_sigma_m: 10.0,
            initial_velocity_sigma_mps: 1.0,
            initial_tilt_sigma_deg: 5.0,
            initial_heading_sigma_deg: 10.0,
            max_sample_gap_s: 0.5,
        }
    }
}

impl FilterConfig {
    /// Checks every key; `period_s` is the board's sample period if it is valid,
    /// `gnss_latency_s` the receiver's latency when there is a GNSS source.
    pub(crate) fn validate(
        &self,
        period_s: Option<f64>,
        gnss_latency_s: Option<f64>,
        report: &mut Report,
    ) {
        use Allowed::{AtLeastBelow, Between, PositiveUpTo};
        let checks: [(&str, f64, Allowed); 24] = [
            (
                "gnss_gate_probability",
                self.gnss_gate_probability,
                AtLeastBelow(0.5, 1.0),
            ),
            (
                "gnss_position_sigma_m",
                self.gnss_position_sigma_m,
                PositiveUpTo(1_000.0),
            ),
            (
                "gnss_velocity_sigma_mps",
                self.gnss_velocity_sigma_mps,
                PositiveUpTo(100.0),
            ),
            (
                "gnss_position_correlation_time_s",
                self.gnss_position_correlation_time_s,
                Between(0.0, 3600.0),
            ),
            (
                "gnss_position_white_fraction",
                self.gnss_position_white_fraction,
                Between(0.05, 1.0),
            ),
            (
                "fixed_delay_horizon_s",
                self.fixed_delay_horizon_s,
                Between(0.0, 10.0),
            ),
            (
                "constraint_lateral_velocity_sigma_mps",
                self.constraint_lateral_velocity_sigma_mps,
                PositiveUpTo(10.0),
            ),
            (
                "constraint_vertical_velocity_sigma_mps",
                self.constraint_vertical_velocity_sigma_mps,
                PositiveUpTo(10.0),
            ),
            (
                "standstill_window_s",
                self.standstill_window_s,
                PositiveUpTo(60.0),
            ),
            (
                "standstill_max_rate_std_dps",
                self.standstill_max_rate_std_dps,
                PositiveUpTo(10.0),
            ),
            (
                "standstill_max_accel_std_mps2",
                self.standstill_max_accel_std_mps2,
                PositiveUpTo(5.0),
            ),
            (
                "standstill_max_mean_rate_dps",
                self.standstill_max_mean_rate_dps,
                PositiveUpTo(20.0),
            ),
            (
                "standstill_max_mean_horizontal_accel_mps2",
                self.standstill_max_mean_horizontal_accel_mps2,
                PositiveUpTo(5.0),
            ),
            (
                "standstill_max_gnss_speed_mps",
                self.standstill_max_gnss_speed_mps,
                PositiveUpTo(5.0),
            ),
            (
                "zero_velocity_sigma_mps",
                self.zero_velocity_sigma_mps,
                PositiveUpTo(1.0),
            ),
            (
                "zero_rate_sigma_dps",
                self.zero_rate_sigma_dps,
                PositiveUpTo(10.0),
            ),
            (
                "odometer_speed_sigma_mps",
                self.odometer_speed_sigma_mps,
                PositiveUpTo(10.0),
            ),
            (
                "odometer_scale_sigma",
                self.odometer_scale_sigma,
                PositiveUpTo(0.5),
            ),
            (
                "odometer_window_s",
                self.odometer_window_s,
                PositiveUpTo(10.0),
            ),
            (
                "initial_position_sigma_m",
                self.initial_position_sigma_m,
                PositiveUpTo(1.0e6),
            ),
            (
                "initial_velocity_sigma_mps",
                self.initial_velocity_sigma_mps,
                PositiveUpTo(100.0),
            ),
            (
                "initial_tilt_sigma_deg",
                self.initial_tilt_sigma_deg,
                PositiveUpTo(90.0),
            ),
            (
                "initial_heading_sigma_deg",
                self.initial_heading_sigma_deg,
                PositiveUpTo(180.0),
            ),
            (
                "max_sample_gap_s",
                self.max_sample_gap_s,
                PositiveUpTo(60.0),
            ),
        ];
        let mut ok = true;
        for (name, value, allowed) in checks {
            ok &= report.check(&format!("filter.{name}"), value, allowed);
        }
        for (i, &component) in self.odometer_lever_arm_body_m.iter().enumerate() {
            ok &= report.check(
                &format!("filter.odometer_lever_arm_body_m[{i}]"),
                component,
                Between(-20.0, 20.0),
            );
        }
        // The cross-checks below compare values that must first be in range.
        if !ok {
            return;
        }
        if let Some(period_s) = period_s {
            self.check_against_period(period_s, report);
        }
        if let Some(latency_s) = gnss_latency_s {
            if self.fixed_delay_horizon_s < latency_s {
                report.error(
                    "filter.fixed_delay_horizon_s",
                    format!(
                        "{} s is shorter than gnss.latency_s ({latency_s} s): every fix would \
                         arrive too late to be fused; allowed: at least {latency_s} s",
                        self.fixed_delay_horizon_s
                    ),
                );
            }
        }
    }

    fn check_against_period(&self, period_s: f64, report: &mut Report) {
        if self.standstill_window_s < 2.0 * period_s {
            report.error(
                "filter.standstill_window_s",
                format!(
                    "{} s holds fewer than 2 samples at a {period_s} s period; allowed: at least {} s",
                    self.standstill_window_s,
                    2.0 * period_s
                ),
            );
        }
        if self.max_sample_gap_s < 2.0 * period_s {
            report.error(
                "filter.max_sample_gap_s",
                format!(
                    "{} s is shorter than 2 sample periods ({period_s} s each): every sample \
                     would be a gap; allowed: at least {} s",
                    self.max_sample_gap_s,
                    2.0 * period_s
                ),
            );
        }
    }
}
