//! The scenario file's sections for these effects, in the file's units (degrees, mg, percent),
//! and their conversion to SI.

use serde::Deserialize;

use super::{DEFAULT_ROAD_BAND_HZ, GnssProfile, ImuEffects, Realism, VehicleEffects, Vibration};

/// `[vehicle]` of a scenario file.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileVehicle {
    roll_deg_per_mps2: f64,
    sideslip_deg_per_mps2: f64,
    imu_lever_arm_m: [f64; 3],
}

/// `[vibration]` of a scenario file.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileVibration {
    engine_hz: f64,
    engine_accel_mps2: f64,
    engine_rate_dps: f64,
    road_accel_mps2_per_mps: f64,
    road_rate_dps_per_mps: f64,
    road_band_hz: Option<[f64; 2]>,
}

/// `[imu]` of a scenario file.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileImu {
    interval_jitter: [f64; 2],
    gyro_turn_on_bias_dps: [f64; 2],
    accel_turn_on_bias_mg: [f64; 2],
    gyro_scale_error_pct: [f64; 2],
    accel_scale_error_pct: [f64; 2],
    odometer_scale_error_pct: [f64; 2],
}

/// `[gnss]` of a scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct FileGnss {
    white_sigma_m: Option<[f64; 2]>,
    correlated_sigma_m: Option<[f64; 2]>,
    correlation_time_s: Option<f64>,
    multipath_per_hour: f64,
    multipath_offset_m: [f64; 2],
    multipath_duration_s: [f64; 2],
    velocity: bool,
}

impl Default for FileGnss {
    fn default() -> Self {
        let p = GnssProfile::default();
        Self {
            white_sigma_m: p.white_sigma_m,
            correlated_sigma_m: p.correlated_sigma_m,
            correlation_time_s: p.correlation_time_s,
            multipath_per_hour: p.multipath_per_hour,
            multipath_offset_m: p.multipath_offset_m,
            multipath_duration_s: p.multipath_duration_s,
            velocity: p.velocity,
        }
    }
}

/// 1 mg in m/s².
pub(super) const MG_MPS2: f64 = 9.806_65e-3;

pub(crate) fn from_file(
    vehicle: FileVehicle,
    vibration: FileVibration,
    imu: FileImu,
    gnss: FileGnss,
) -> Realism {
    let rad = |v: [f64; 2]| v.map(f64::to_radians);
    Realism {
        vehicle: VehicleEffects {
            roll_per_lateral_accel_rad: vehicle.roll_deg_per_mps2.to_radians(),
            sideslip_per_lateral_accel_rad: vehicle.sideslip_deg_per_mps2.to_radians(),
            imu_lever_arm_vehicle_m: vehicle.imu_lever_arm_m,
        },
        vibration: Vibration {
            engine_hz: vibration.engine_hz,
            engine_accel_mps2: vibration.engine_accel_mps2,
            engine_rate_radps: vibration.engine_rate_dps.to_radians(),
            road_accel_per_mps: vibration.road_accel_mps2_per_mps,
            road_rate_per_mps: vibration.road_rate_dps_per_mps.to_radians(),
            road_band_hz: vibration.road_band_hz.unwrap_or(DEFAULT_ROAD_BAND_HZ),
        },
        imu: ImuEffects {
            interval_jitter: imu.interval_jitter,
            gyro_turn_on_bias_radps: rad(imu.gyro_turn_on_bias_dps),
            accel_turn_on_bias_mps2: imu.accel_turn_on_bias_mg.map(|x| x * MG_MPS2),
            gyro_scale_error: imu.gyro_scale_error_pct.map(|x| x * 0.01),
            accel_scale_error: imu.accel_scale_error_pct.map(|x| x * 0.01),
            odometer_scale_error: imu.odometer_scale_error_pct.map(|x| x * 0.01),
        },
        gnss: GnssProfile {
            white_sigma_m: gnss.white_sigma_m,
            correlated_sigma_m: gnss.correlated_sigma_m,
            correlation_time_s: gnss.correlation_time_s,
            multipath_per_hour: gnss.multipath_per_hour,
            multipath_offset_m: gnss.multipath_offset_m,
            multipath_duration_s: gnss.multipath_duration_s,
            velocity: gnss.velocity,
        },
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;

    #[test]
    fn file_sections_parse_and_errors_name_their_key() {
        let text = "name = \"x\"\nduration_s = 10\n[vehicle]\nroll_deg_per_mps2 = 0.4\n\
                    imu_lever_arm_m = [1.2, 0.0, -1.3]\n[vibration]\nengine_hz = 28\n\
                    engine_accel_mps2 = 0.6\n[imu]\ninterval_jitter = [-0.2, 0.1]\n\
                    gyro_turn_on_bias_dps = [0.25, 0.75]\naccel_turn_on_bias_mg = [10, 30]\n\
                    [gnss]\nwhite_sigma_m = [2, 4]\nvelocity = false\n";
        let s = Scenario::from_toml_str(text).unwrap();
        let r = s.realism;
        assert!((r.vehicle.roll_per_lateral_accel_rad - 0.4_f64.to_radians()).abs() < 1e-15);
        assert_eq!(r.vehicle.imu_lever_arm_vehicle_m, [1.2, 0.0, -1.3]);
        assert_eq!(r.vibration.road_band_hz, super::DEFAULT_ROAD_BAND_HZ);
        assert!((r.imu.accel_turn_on_bias_mps2[1] - 30.0 * super::MG_MPS2).abs() < 1e-12);
        assert_eq!(r.gnss.white_sigma_m, Some([2.0, 4.0]));
        assert!(!r.gnss.velocity && r.moves_the_truth());
        for (bad, key) in [
            (
                "[imu]\ninterval_jitter = [0.1, 0.2]\n",
                "imu.interval_jitter",
            ),
            (
                "[vehicle]\nroll_deg_per_mps2 = 90\n",
                "vehicle.roll_deg_per_mps2",
            ),
            (
                "[imu]\ngyro_turn_on_bias_dps = [2, 1]\n",
                "imu.gyro_turn_on_bias_dps",
            ),
            (
                "[gnss]\nmultipath_per_hour = -1\n",
                "gnss.multipath_per_hour",
            ),
            ("[vibration]\nbogus = 1\n", "vibration.bogus"),
        ] {
            let e = Scenario::from_toml_str(&format!("name = \"x\"\nduration_s = 10\n{bad}"))
                .unwrap_err();
            assert_eq!(e.key(), key, "{bad}: {e}");
        }
        let turntable = "name = \"t\"\nduration_s = 10\n[turntable]\nradius_m = 0.2\n\
                         [vehicle]\nroll_deg_per_mps2 = 0.4\n";
        assert_eq!(
            Scenario::from_toml_str(turntable).unwrap_err().key(),
            "vehicle"
        );
    }
}
