//! The built-in scenarios.

use std::f64::consts::{FRAC_PI_2, PI};

use ins_config::MountingConfig;

use crate::realism::Realism;

use super::route::{Route, quarter_corner_advance_m};
use super::{
    Motion, MultipathEvent, Platform, Scenario, Segment, StartPoint, TemperatureProfile, TimeWindow,
};

pub(super) fn static_scenario() -> Scenario {
    Scenario {
        name: "static".to_owned(),
        description: "Sensors immobile and level on the laboratory bench, as in the paper's \
                      fig. 4.1-4.2 (about 4000 s): gravity and Earth rate only."
            .to_owned(),
        start: StartPoint::lab(0.0),
        duration_s: 4_000.0,
        indoor: true,
        motion: Motion {
            platform: Platform::Vehicle,
            segments: Vec::new(),
            repeat: false,
        },
        outages: Vec::new(),
        multipath: Vec::new(),
        temperature: TemperatureProfile::default(),
        mounting: None,
        realism: Realism::default(),
    }
}

pub(super) fn turntable_scenario(rate_dps: f64, radius_m: f64) -> Scenario {
    Scenario {
        name: "turntable".to_owned(),
        description: format!(
            "Gyro test bench turning at a constant {rate_dps} deg/s about the vertical, the IMU \
             {radius_m} m from the axis with its x axis pointing at the axis, so that the x \
             accelerometer reads the centripetal acceleration (the paper's bench, fig. 4.1)."
        ),
        start: StartPoint::lab(0.0),
        duration_s: 4_000.0,
        indoor: true,
        motion: Motion {
            platform: Platform::Turntable { radius_m },
            segments: vec![Segment {
                yaw_rate_radps: rate_dps.to_radians(),
                ..Segment::new(1.0)
            }],
            repeat: false,
        },
        outages: Vec::new(),
        multipath: Vec::new(),
        temperature: TemperatureProfile::default(),
        mounting: Some(turntable_mounting()),
        realism: Realism::default(),
    }
}

/// Body x at the axis: the turntable's vehicle frame has y towards the axis, so the IMU is
/// yawed by +90° on it (body x = vehicle y, body y = −vehicle x, body z = vehicle z = down).
pub fn turntable_mounting() -> MountingConfig {
    MountingConfig {
        roll_deg: 0.0,
        pitch_deg: 0.0,
        yaw_deg: 90.0,
    }
}

pub(super) fn scale_train_scenario() -> Scenario {
    const CRUISE_MPS: f64 = 1.0;
    const ACCEL_MPS2: f64 = 0.25;
    const STRAIGHT_M: f64 = 14.0;
    // Acceleration and pitch rate change over 1 s each (the curves' yaw rate too).
    const ACCEL_RAMP_S: f64 = 1.0;
    const PITCH_RAMP_S: f64 = 1.0;
    let curve_rate = 45.0_f64.to_radians();
    let slope = 2.0_f64.to_radians();
    // Onto the slope in 2 s (the pitch rate peaks at 1 s), so that the hump fits the straight.
    let pitch_rate = 2.0_f64.to_radians();
    // The station is in the middle of the first straight (heading north on the west side of the
    // oval); the train stands there, goes round clockwise and stops there again. The second
    // straight has a hump: a slope up and, mirrored, down at the same speed, so height and
    // length close exactly; the curves are identical 180° turns, whose advance along the
    // straights is zero by symmetry.
    let mut r = Route::new(ACCEL_RAMP_S, PITCH_RAMP_S);
    r.stand(7.0);
    r.speed_to(CRUISE_MPS, ACCEL_MPS2);
    r.finish_leg(STRAIGHT_M / 2.0, CRUISE_MPS, ACCEL_MPS2);
    r.corner(PI, curve_rate, 1.0);
    r.cruise_m(2.0);
    r.hill(slope, pitch_rate, 1.0);
    r.hill(-slope, pitch_rate, 1.0);
    r.finish_leg(STRAIGHT_M, CRUISE_MPS, ACCEL_MPS2);
    r.corner(PI, curve_rate, 1.0);
    r.finish_leg(STRAIGHT_M / 2.0, 0.0, ACCEL_MPS2);
    let lap_s = r.t_s;
    Scenario {
        name: "scale-train".to_owned(),
        description: "A scale model train on a closed oval (two 14 m straights, 180-degree \
                      curves with transition curves, a 2-degree hump): it stands at the station, \
                      runs a lap at 1 m/s and stops at the station again, lap after lap."
            .to_owned(),
        start: StartPoint::lab(0.0),
        duration_s: 20.0 * lap_s,
        indoor: true,
        motion: Motion {
            platform: Platform::Vehicle,
            segments: r.segments,
            repeat: true,
        },
        outages: Vec::new(),
        multipath: Vec::new(),
        temperature: TemperatureProfile::default(),
        mounting: None,
        realism: Realism::default(),
    }
}

pub(super) fn urban_scenario() -> Scenario {
    const CORNER_MPS: f64 = 5.0;
    const ACCEL_MPS2: f64 = 1.25;
    const BRAKE_MPS2: f64 = 1.5;
    const HILL_MPS: f64 = 12.5;
    // Lobe dimensions: the north/south blocks (straights of the first and last legs, and of
    // the third and fifth) and the east/west ones.
    const BLOCK_NS_M: f64 = 900.0;
    const BLOCK_EW_M: f64 = 1_300.0;
    // A car's acceleration builds up and dies away over a second (braking jerk 1.5 m/s³);
    // onto and off a slope the pitch rate changes over 2 s.
    const ACCEL_RAMP_S: f64 = 1.0;
    const PITCH_RAMP_S: f64 = 2.0;
    let corner_rate = 15.0_f64.to_radians();
    let corner_ramp_s = 1.5;
    let slope = 0.05_f64.atan();
    let pitch_rate = 0.5_f64.to_radians();
    let hill_hold_s = 16.0;
    let right = FRAC_PI_2;
    let left = -FRAC_PI_2;

    // A figure of eight through a crossroads at the start point O: lobe A north-east of O,
    // driven clockwise (three right turns), then lobe B south-west of O, driven
    // anticlockwise (three left turns). B is A turned by 180° about O and driven backwards,
    // so the two enclosed areas cancel; that cancels, to first order, the misclosure that
    // driving a flat-plan loop on the curved Earth gives (the longitude rate depends on
    // latitude). Straights: north from O (p), east (q), south (h), west through O (2w),
    // south (h), east (q), north to O (p), with p = h + d and w = q + d for the advance d of a
    // corner, so the plan closes; all corners are the same manoeuvre at the same speed.
    let d = quarter_corner_advance_m(CORNER_MPS, corner_rate, corner_ramp_s);
    let (p, q, h, w) = (BLOCK_NS_M + d, BLOCK_EW_M, BLOCK_NS_M, BLOCK_EW_M + d);
    let mut r = Route::new(ACCEL_RAMP_S, PITCH_RAMP_S);
    let mut outages = Vec::new();
    let mut multipath = Vec::new();
    let mut outage_from = |start_s: f64, duration_s: f64| {
        outages.push(TimeWindow {
            start_s,
            duration_s,
        });
    };
    let mut reflection = |start_s: f64, duration_s: f64, offset_ned_m: [f64; 3]| {
        multipath.push(MultipathEvent {
            window: TimeWindow {
                start_s,
                duration_s,
            },
            offset_ned_m,
        });
    };

    // 1: north from O, uphill.
    r.stand(10.0);
    r.speed_to(HILL_MPS, ACCEL_MPS2);
    r.cruise_m(100.0);
    reflection(r.t_s, 3.0, [30.0, 0.0, 0.0]);
    r.hill(slope, pitch_rate, hill_hold_s);
    r.finish_leg(p, CORNER_MPS, BRAKE_MPS2);
    r.corner(right, corner_rate, corner_ramp_s);
    // 2: east, a traffic light.
    r.speed_to(13.5, ACCEL_MPS2);
    r.cruise_m(350.0);
    r.speed_to(0.0, BRAKE_MPS2);
    r.stand(15.0);
    r.speed_to(13.5, ACCEL_MPS2);
    outage_from(r.t_s + 5.0, 30.0);
    r.finish_leg(q, CORNER_MPS, BRAKE_MPS2);
    r.corner(right, corner_rate, corner_ramp_s);
    // 3: south, downhill, a stop sign.
    r.speed_to(8.5, ACCEL_MPS2);
    r.cruise_m(150.0);
    r.speed_to(0.0, BRAKE_MPS2);
    r.stand(6.0);
    r.speed_to(HILL_MPS, ACCEL_MPS2);
    r.hill(-slope, pitch_rate, hill_hold_s);
    reflection(r.t_s + 4.0, 2.0, [0.0, -50.0, 0.0]);
    r.finish_leg(h, CORNER_MPS, BRAKE_MPS2);
    r.corner(right, corner_rate, corner_ramp_s);
    // 4: west along the main street, through the crossroads at O (a stop there), between tall
    // buildings (the long outage).
    r.speed_to(13.5, ACCEL_MPS2);
    outage_from(r.t_s + 10.0, 120.0);
    r.finish_leg(w - 15.0, 0.0, BRAKE_MPS2);
    r.stand(8.0);
    r.speed_to(13.5, ACCEL_MPS2);
    r.finish_leg(2.0 * w, CORNER_MPS, BRAKE_MPS2);
    r.corner(left, corner_rate, corner_ramp_s);
    // 5: south, a stop sign at a junction, uphill.
    r.speed_to(8.5, ACCEL_MPS2);
    r.cruise_m(100.0);
    r.speed_to(0.0, BRAKE_MPS2);
    r.stand(6.0);
    r.speed_to(HILL_MPS, ACCEL_MPS2);
    reflection(r.t_s + 5.0, 5.0, [15.0, 15.0, -10.0]);
    r.cruise_m(120.0);
    r.hill(slope, pitch_rate, hill_hold_s);
    r.finish_leg(h, CORNER_MPS, BRAKE_MPS2);
    r.corner(left, corner_rate, corner_ramp_s);
    // 6: east, a 30 km/h zone and an underpass (the 60 s outage), a pedestrian crossing.
    r.speed_to(8.5, ACCEL_MPS2);
    outage_from(r.t_s + 20.0, 60.0);
    r.cruise_m(400.0);
    r.speed_to(0.0, BRAKE_MPS2);
    r.stand(12.0);
    r.speed_to(8.5, ACCEL_MPS2);
    r.finish_leg(q, CORNER_MPS, BRAKE_MPS2);
    r.corner(left, corner_rate, corner_ramp_s);
    // 7: north, downhill, back to O and stop.
    r.speed_to(HILL_MPS, ACCEL_MPS2);
    r.cruise_m(80.0);
    r.hill(-slope, pitch_rate, hill_hold_s);
    reflection(r.t_s + 10.0, 4.0, [-20.0, 35.0, 0.0]);
    r.finish_leg(p, 0.0, BRAKE_MPS2);
    r.stand(5.0);
    let lap_s = r.t_s;
    Scenario {
        name: "urban".to_owned(),
        description: "A drive through town: a figure of eight of 90-degree corners through a \
                      crossroads, with stops at lights and junctions, 5 % hills, speeds up to \
                      13.5 m/s, GNSS outages of 30, 60 and 120 s and four multipath jumps of \
                      20 to 50 m; it ends where it started, standing."
            .to_owned(),
        start: StartPoint::lab(0.0),
        duration_s: lap_s,
        indoor: false,
        motion: Motion {
            platform: Platform::Vehicle,
            segments: r.segments,
            repeat: true,
        },
        outages,
        multipath,
        temperature: TemperatureProfile {
            start_c: 12.0,
            warmup_rise_c: 15.0,
            warmup_time_constant_s: 900.0,
        },
        mounting: None,
        realism: Realism::default(),
    }
}
