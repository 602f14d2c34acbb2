//! The motion-definition file: what the TOML says, before conversion to SI units and
//! validation.

use ins_config::MountingConfig;
use serde::Deserialize;

use crate::realism::{self};

use super::builtin::turntable_mounting;
use super::{
    LAB_HEIGHT_M, LAB_LAT_DEG, LAB_LON_DEG, MAX_SEGMENTS, Motion, MultipathEvent, Platform,
    Scenario, ScenarioError, Segment, StartPoint, TemperatureProfile, TimeWindow,
};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileScenario {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) duration_s: Option<f64>,
    #[serde(default)]
    pub(super) indoor: bool,
    #[serde(default)]
    pub(super) repeat: bool,
    #[serde(default)]
    pub(super) start: FileStart,
    #[serde(default)]
    pub(super) temperature: FileTemperature,
    pub(super) mounting: Option<MountingConfig>,
    pub(super) turntable: Option<FileTurntable>,
    #[serde(default)]
    pub(super) segment: Vec<FileSegment>,
    #[serde(default)]
    pub(super) outage: Vec<FileWindow>,
    #[serde(default)]
    pub(super) multipath: Vec<FileMultipath>,
    #[serde(default)]
    pub(super) vehicle: realism::FileVehicle,
    #[serde(default)]
    pub(super) vibration: realism::FileVibration,
    #[serde(default)]
    pub(super) imu: realism::FileImu,
    #[serde(default)]
    pub(super) gnss: realism::FileGnss,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct FileStart {
    pub(super) lat_deg: f64,
    pub(super) lon_deg: f64,
    pub(super) height_m: f64,
    pub(super) heading_deg: f64,
    pub(super) speed_mps: f64,
}

impl Default for FileStart {
    fn default() -> Self {
        Self {
            lat_deg: LAB_LAT_DEG,
            lon_deg: LAB_LON_DEG,
            height_m: LAB_HEIGHT_M,
            heading_deg: 0.0,
            speed_mps: 0.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct FileTemperature {
    pub(super) start_c: f64,
    pub(super) warmup_rise_c: f64,
    pub(super) warmup_time_constant_s: f64,
}

impl Default for FileTemperature {
    fn default() -> Self {
        let t = TemperatureProfile::default();
        Self {
            start_c: t.start_c,
            warmup_rise_c: t.warmup_rise_c,
            warmup_time_constant_s: t.warmup_time_constant_s,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileTurntable {
    pub(super) radius_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSegment {
    pub(super) duration_s: f64,
    #[serde(default)]
    pub(super) accel_mps2: f64,
    #[serde(default)]
    pub(super) jerk_mps3: f64,
    #[serde(default)]
    pub(super) yaw_rate_dps: f64,
    #[serde(default)]
    pub(super) yaw_accel_dps2: f64,
    #[serde(default)]
    pub(super) pitch_rate_dps: f64,
    #[serde(default)]
    pub(super) pitch_accel_dps2: f64,
    #[serde(default = "default_true")]
    pub(super) gnss: bool,
}

pub(super) fn default_true() -> bool {
    true
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileWindow {
    pub(super) start_s: f64,
    pub(super) duration_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileMultipath {
    pub(super) start_s: f64,
    pub(super) duration_s: f64,
    pub(super) offset_ned_m: [f64; 3],
}

impl FileScenario {
    pub(super) fn into_scenario(self) -> Result<Scenario, ScenarioError> {
        if self.segment.len() > MAX_SEGMENTS {
            return Err(ScenarioError::invalid(
                "segment",
                format!(
                    "at most {MAX_SEGMENTS} segments, got {}",
                    self.segment.len()
                ),
            ));
        }
        let segments: Vec<Segment> = self
            .segment
            .iter()
            .map(|s| Segment {
                duration_s: s.duration_s,
                accel_mps2: s.accel_mps2,
                jerk_mps3: s.jerk_mps3,
                yaw_rate_radps: s.yaw_rate_dps.to_radians(),
                yaw_accel_radps2: s.yaw_accel_dps2.to_radians(),
                pitch_rate_radps: s.pitch_rate_dps.to_radians(),
                pitch_accel_radps2: s.pitch_accel_dps2.to_radians(),
                gnss_visible: s.gnss,
            })
            .collect();
        let lap_s = segments.iter().fold(0.0, |sum, s| sum + s.duration_s);
        let duration_s = match self.duration_s {
            Some(d) => d,
            None if !segments.is_empty() => lap_s,
            None => {
                return Err(ScenarioError::invalid(
                    "duration_s",
                    "is required when there is no [[segment]]",
                ));
            }
        };
        let platform = match self.turntable {
            Some(t) => Platform::Turntable {
                radius_m: t.radius_m,
            },
            None => Platform::Vehicle,
        };
        let on_turntable = matches!(platform, Platform::Turntable { .. });
        if on_turntable && self.start.speed_mps != 0.0 {
            return Err(ScenarioError::invalid(
                "start.speed_mps",
                "must be 0 (or absent) on a [turntable]: its speed follows from rate and radius",
            ));
        }
        Ok(Scenario {
            name: self.name,
            description: self.description,
            start: StartPoint {
                lat_rad: self.start.lat_deg.to_radians(),
                lon_rad: self.start.lon_deg.to_radians(),
                height_m: self.start.height_m,
                heading_rad: self.start.heading_deg.to_radians(),
                speed_mps: self.start.speed_mps,
            },
            duration_s,
            indoor: self.indoor,
            motion: Motion {
                platform,
                segments,
                repeat: self.repeat,
            },
            outages: self
                .outage
                .iter()
                .map(|w| TimeWindow {
                    start_s: w.start_s,
                    duration_s: w.duration_s,
                })
                .collect(),
            multipath: self
                .multipath
                .iter()
                .map(|m| MultipathEvent {
                    window: TimeWindow {
                        start_s: m.start_s,
                        duration_s: m.duration_s,
                    },
                    offset_ned_m: m.offset_ned_m,
                })
                .collect(),
            temperature: TemperatureProfile {
                start_c: self.temperature.start_c,
                warmup_rise_c: self.temperature.warmup_rise_c,
                warmup_time_constant_s: self.temperature.warmup_time_constant_s,
            },
            // A turntable without its own [mounting] gets the bench's: body x at the axis.
            mounting: self.mounting.or(on_turntable.then(turntable_mounting)),
            realism: realism::from_file(self.vehicle, self.vibration, self.imu, self.gnss),
        })
    }
}
