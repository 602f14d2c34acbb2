//! The checks of the effects' values; errors use the scenario file's keys and units.

use super::Realism;
use super::file::MG_MPS2;
use crate::scenario::ScenarioError;

impl Realism {
    /// Checks every value against its range; errors use the scenario file's keys and units.
    pub fn validate(&self, vehicle_platform: bool) -> Result<(), ScenarioError> {
        let v = &self.vehicle;
        if !vehicle_platform && self.moves_the_truth() {
            return Err(ScenarioError::invalid(
                "vehicle",
                "roll, sideslip, lever arm and vibration apply to a vehicle, not a [turntable]",
            ));
        }
        check_deg(
            "vehicle.roll_deg_per_mps2",
            v.roll_per_lateral_accel_rad,
            5.0,
        )?;
        check_deg(
            "vehicle.sideslip_deg_per_mps2",
            v.sideslip_per_lateral_accel_rad,
            5.0,
        )?;
        for x in v.imu_lever_arm_vehicle_m {
            within("vehicle.imu_lever_arm_m", x, -10.0, 10.0)?;
        }
        let b = &self.vibration;
        within("vibration.engine_hz", b.engine_hz, 0.0, 500.0)?;
        within(
            "vibration.engine_accel_mps2",
            b.engine_accel_mps2,
            0.0,
            50.0,
        )?;
        within(
            "vibration.engine_rate_dps",
            b.engine_rate_radps.to_degrees(),
            0.0,
            100.0,
        )?;
        within(
            "vibration.road_accel_mps2_per_mps",
            b.road_accel_per_mps,
            0.0,
            1.0,
        )?;
        within(
            "vibration.road_rate_dps_per_mps",
            b.road_rate_per_mps.to_degrees(),
            0.0,
            5.0,
        )?;
        range("vibration.road_band_hz", b.road_band_hz, 0.1, 500.0)?;
        let i = &self.imu;
        let [lo, hi] = i.interval_jitter;
        within("imu.interval_jitter", lo, -0.5, 0.0)?;
        within("imu.interval_jitter", hi, 0.0, 0.5)?;
        range(
            "imu.gyro_turn_on_bias_dps",
            i.gyro_turn_on_bias_radps.map(f64::to_degrees),
            0.0,
            100.0,
        )?;
        range(
            "imu.accel_turn_on_bias_mg",
            i.accel_turn_on_bias_mps2.map(|x| x / MG_MPS2),
            0.0,
            1000.0,
        )?;
        range(
            "imu.gyro_scale_error_pct",
            i.gyro_scale_error.map(|x| x * 100.0),
            0.0,
            50.0,
        )?;
        range(
            "imu.accel_scale_error_pct",
            i.accel_scale_error.map(|x| x * 100.0),
            0.0,
            50.0,
        )?;
        range(
            "imu.odometer_scale_error_pct",
            i.odometer_scale_error.map(|x| x * 100.0),
            0.0,
            50.0,
        )?;
        let g = &self.gnss;
        if let Some(s) = g.white_sigma_m {
            for x in s {
                within("gnss.white_sigma_m", x, 0.0, 100.0)?;
            }
        }
        if let Some(s) = g.correlated_sigma_m {
            for x in s {
                within("gnss.correlated_sigma_m", x, 0.0, 100.0)?;
            }
        }
        if let Some(tau) = g.correlation_time_s {
            within("gnss.correlation_time_s", tau, 0.001, 1e6)?;
        }
        within("gnss.multipath_per_hour", g.multipath_per_hour, 0.0, 3600.0)?;
        range("gnss.multipath_offset_m", g.multipath_offset_m, 0.0, 1000.0)?;
        range(
            "gnss.multipath_duration_s",
            g.multipath_duration_s,
            0.001,
            3600.0,
        )
    }
}

fn within(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be between {lo} and {hi}, got {value}"),
        ))
    }
}

fn check_deg(key: &str, value_rad: f64, limit_deg: f64) -> Result<(), ScenarioError> {
    within(key, value_rad.to_degrees(), -limit_deg, limit_deg)
}

/// `[lo, hi]` within `min..=max` and in order.
fn range(key: &str, [lo, hi]: [f64; 2], min: f64, max: f64) -> Result<(), ScenarioError> {
    within(key, lo, min, max)?;
    within(key, hi, min, max)?;
    if lo > hi {
        return Err(ScenarioError::invalid(
            key,
            format!("must be [low, high] with low ≤ high, got [{lo}, {hi}]"),
        ));
    }
    Ok(())
}
