//! Acceptance tests of the simulator's kinematics (issue 3): a closed track returns to its
//! start; a static sensor reads gravity and Earth rate; the turntable's rate and centripetal
//! acceleration match the formulas; integrating the true rates and specific forces with an
//! independent strapdown integrator reproduces the true trajectory (and stops doing so when
//! the Coriolis or Earth-rate terms are dropped); the truth is deterministic; motion files
//! load, and their errors name the key.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code: a failed expectation panics

use std::f64::consts::PI;

use ins_config::MountingConfig;
use ins_sim::earth;
use ins_sim::scenario::{Scenario, ScenarioError};
use ins_sim::trajectory::Trajectory;
use ins_sim::truth::TruthState;
use proptest::prelude::*;

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
const DEG: f64 = PI / 180.0;

fn trajectory(scenario: &Scenario) -> Trajectory {
    Trajectory::new(scenario, IDENTITY).unwrap()
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn wrap(angle_rad: f64) -> f64 {
    (angle_rad + PI).rem_euclid(2.0 * PI) - PI
}

/// Position of `b` relative to `a` in metres, NED at `a`.
fn offset_ned_m(a: &TruthState, b: &TruthState) -> [f64; 3] {
    let rn = earth::meridian_radius_m(a.lat_rad) + a.height_m;
    let re = earth::transverse_radius_m(a.lat_rad) + a.height_m;
    [
        (b.lat_rad - a.lat_rad) * rn,
        wrap(b.lon_rad - a.lon_rad) * re * a.lat_rad.cos(),
        a.height_m - b.height_m,
    ]
}

/// Body-from-nav rotation of a truth state applied to a NED vector.
fn nav_to_body(truth: &TruthState, v: [f64; 3]) -> [f64; 3] {
    let c = dcm(truth.q_nav_from_body);
    [
        c[0][0] * v[0] + c[1][0] * v[1] + c[2][0] * v[2],
        c[0][1] * v[0] + c[1][1] * v[1] + c[2][1] * v[2],
        c[0][2] * v[0] + c[1][2] * v[1] + c[2][2] * v[2],
    ]
}

// ---------------------------------------------------------------------------------------------
// A closed track returns to its start.

/// Checks that `end` is back at `start`: position, heading, attitude, speed.
fn assert_back_at_start(start: &TruthState, end: &TruthState, what: &str) {
    let d = offset_ned_m(start, end);
    let horizontal_m = d[0].hypot(d[1]);
    assert!(
        horizontal_m < 0.02,
        "{what}: {horizontal_m} m off horizontally"
    );
    assert!(d[2].abs() < 0.01, "{what}: {} m off vertically", d[2]);
    assert!(
        wrap(end.yaw_rad - start.yaw_rad).abs() < 1e-6,
        "{what}: heading {} rad off",
        wrap(end.yaw_rad - start.yaw_rad)
    );
    assert!(
        (end.pitch_rad - start.pitch_rad).abs() < 1e-9,
        "{what}: pitch"
    );
    assert!((end.roll_rad - start.roll_rad).abs() < 1e-9, "{what}: roll");
    // Laps end in a standstill; the lap's end time, summed segment by segment, may fall a
    // rounding error before the train comes to rest.
    let speed_change = norm(end.vel_ned_mps) - norm(start.vel_ned_mps);
    assert!(speed_change.abs() < 1e-9, "{what}: speed {speed_change}");
}

#[test]
fn scale_train_returns_to_the_station_after_every_lap() {
    let scenario = Scenario::builtin("scale-train").unwrap();
    let lap_s = scenario.lap_duration_s();
    assert!(scenario.motion.repeat);
    let mut t = trajectory(&scenario);
    let start = t.state();
    let mut farthest_m: f64 = 0.0;
    let mut highest_m: f64 = 0.0;
    let mut fastest_mps: f64 = 0.0;
    for lap in 1..=5 {
        for i in 1..=100 {
            let truth = t.advance_to((f64::from(lap - 1) + f64::from(i) / 100.0) * lap_s);
            let d = offset_ned_m(&start, &truth);
            farthest_m = farthest_m.max(d[0].hypot(d[1]));
            highest_m = highest_m.max(-d[2]);
            fastest_mps = fastest_mps.max(norm(truth.vel_ned_mps));
        }
        assert_back_at_start(&start, &t.state(), &format!("lap {lap}"));
    }
    // The test means something only if the train went somewhere.
    assert!((5.0..30.0).contains(&farthest_m), "oval of {farthest_m} m");
    assert!((0.05..0.3).contains(&highest_m), "hump of {highest_m} m");
    assert!((0.5..=2.0).contains(&fastest_mps), "{fastest_mps} m/s");
    let distance_m = t.state().distance_m;
    assert!(distance_m > 5.0 * 30.0, "{distance_m} m in five laps");
}

#[test]
fn urban_loop_returns_to_its_start() {
    let scenario = Scenario::builtin("urban").unwrap();
    assert_eq!(scenario.duration_s, scenario.lap_duration_s());
    let mut t = trajectory(&scenario);
    let start = t.state();
    let end = t.advance_to(scenario.duration_s);
    assert_back_at_start(&start, &end, "urban");
    assert!(end.distance_m > 5_000.0, "{} m", end.distance_m);
}

#[test]
fn urban_has_stops_turns_hills_outages_and_multipath() {
    let scenario = Scenario::builtin("urban").unwrap();
    assert!(!scenario.indoor);
    let duration_s = scenario.duration_s;
    assert!(
        (15.0 * 60.0..=20.0 * 60.0).contains(&duration_s),
        "{duration_s} s"
    );
    let mut t = trajectory(&scenario);
    let dt_s = 0.1;
    let mut fastest_mps: f64 = 0.0;
    let mut steepest: f64 = 0.0;
    let mut standing_s = 0.0;
    let mut stops = Vec::new();
    let mut hidden_s = 0.0;
    let mut outages = Vec::new();
    let mut last_yaw = t.state().yaw_rad;
    let mut turned_rad = 0.0;
    let mut turns = 0;
    let steps = (duration_s / dt_s).round() as u32;
    for i in 1..=steps {
        let truth = t.advance_to(f64::from(i) * dt_s);
        let speed = norm(truth.vel_ned_mps);
        fastest_mps = fastest_mps.max(speed);
        steepest = steepest.max(truth.pitch_rad.abs());
        if speed == 0.0 {
            standing_s += dt_s;
        } else if standing_s > 0.0 {
            stops.push(standing_s);
            standing_s = 0.0;
        }
        if truth.gnss_visible {
            if hidden_s > 0.0 {
                outages.push(hidden_s);
            }
            hidden_s = 0.0;
        } else {
            hidden_s += dt_s;
        }
        let dyaw = wrap(truth.yaw_rad - last_yaw);
        last_yaw = truth.yaw_rad;
        turned_rad += dyaw;
        if speed > 0.0 && dyaw == 0.0 && turned_rad.abs() > 0.1 {
            assert!(
                (turned_rad.abs() - PI / 2.0).abs() < 1e-6,
                "a turn of {} deg",
                turned_rad / DEG
            );
            turns += 1;
            turned_rad = 0.0;
        }
    }
    stops.push(standing_s);
    assert!((13.0..=14.0).contains(&fastest_mps), "{fastest_mps} m/s");
    // A 5 % slope, and never steeper.
    assert!((steepest - 0.05_f64.atan()).abs() < 1e-9, "{steepest}");
    // Standstills: at the start, five on the way, at the end; each several seconds of speed
    // exactly zero.
    assert_eq!(stops.len(), 7, "{stops:?}");
    assert!(stops.iter().all(|s| *s >= 4.9), "{stops:?}");
    assert_eq!(turns, 6);
    let mut outages_s: Vec<f64> = outages.iter().map(|s| (s / 10.0).round() * 10.0).collect();
    outages_s.sort_by(f64::total_cmp);
    assert_eq!(outages_s, [30.0, 60.0, 120.0]);
    assert!(scenario.multipath.len() >= 3);
    for event in &scenario.multipath {
        let jump_m = norm(event.offset_ned_m);
        assert!((20.0..=50.0).contains(&jump_m), "{jump_m} m");
        assert!((2.0..=5.0).contains(&event.window.duration_s));
        assert!(event.window.start_s + event.window.duration_s < duration_s);
        assert!(!scenario.in_outage(event.window.start_s));
    }
}

// ---------------------------------------------------------------------------------------------
// The built-in motion is smooth: no steps in the true rate or specific force.

/// Fastest change of the true specific force in the built-in scenarios, m/s³: the urban drive's
/// braking jerk is 1.5 m/s³, a corner's lateral jerk `v·ψ̈` 0.87 m/s³ (urban) and 0.79 m/s³
/// (scale train), a hill's `g·θ̇` 0.09 m/s³.
const MAX_JERK_MPS3: f64 = 2.0;
/// Fastest change of the true angular rate, rad/s²: the scale train's curve entry, 45 °/s in
/// 1 s (0.79 rad/s²).
const MAX_ANGULAR_ACCEL_RADPS2: f64 = 1.0;

/// The largest change of rate and specific force between consecutive samples at 1 kHz over
/// `duration_s`, divided by the sample interval: a step between two samples shows up as a
/// change of (step size) × 1000.
fn fastest_changes(scenario: &Scenario, duration_s: f64) -> (f64, f64) {
    const DT_S: f64 = 1e-3;
    let mut t = trajectory(scenario);
    let mut last = t.state();
    let (mut rate_change, mut force_change) = (0.0_f64, 0.0_f64);
    let steps = (duration_s / DT_S).round() as u32;
    for i in 1..=steps {
        let truth = t.advance_to(f64::from(i) * DT_S);
        let dw = [0, 1, 2].map(|j| truth.rate_body_radps[j] - last.rate_body_radps[j]);
        let df =
            [0, 1, 2].map(|j| truth.specific_force_body_mps2[j] - last.specific_force_body_mps2[j]);
        rate_change = rate_change.max(norm(dw) / DT_S);
        force_change = force_change.max(norm(df) / DT_S);
        last = truth;
    }
    (rate_change, force_change)
}

#[test]
fn builtin_motion_has_no_steps() {
    for name in ["urban", "scale-train", "turntable"] {
        let scenario = Scenario::builtin(name).unwrap();
        // A lap and a bit: the wrap from one lap to the next must be smooth too.
        let duration_s = scenario.lap_duration_s() + 20.0;
        let (rate_change, force_change) = fastest_changes(&scenario, duration_s);
        assert!(
            rate_change <= MAX_ANGULAR_ACCEL_RADPS2,
            "{name}: the rate changes at {rate_change} rad/s²"
        );
        assert!(
            force_change <= MAX_JERK_MPS3,
            "{name}: the specific force changes at {force_change} m/s³"
        );
        // ... and the limits are not so loose that nothing moves.
        if name != "turntable" {
            assert!(rate_change > 0.1 * MAX_ANGULAR_ACCEL_RADPS2, "{name}");
            assert!(force_change > 0.1 * MAX_JERK_MPS3, "{name}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// A static sensor reads gravity and Earth rate.

#[test]
fn static_sensor_reads_gravity_and_earth_rate() {
    for (lat_deg, height_m, heading_deg) in [
        (48.5734, 142.0, 0.0),
        (0.0, 0.0, 30.0),
        (-33.9, 2_500.0, -120.0),
        (80.0, -50.0, 200.0),
    ] {
        let mut scenario = Scenario::builtin("static").unwrap();
        scenario.start.lat_rad = lat_deg * DEG;
        scenario.start.height_m = height_m;
        scenario.start.heading_rad = heading_deg * DEG;
        let lat = scenario.start.lat_rad;
        let g = earth::normal_gravity_mps2(lat, height_m);
        let omega = earth::EARTH_RATE_RADPS;
        let psi = heading_deg * DEG;
        let mut t = trajectory(&scenario);
        for time_s in [0.0, 1.0, 1_000.0, 4_000.0] {
            let truth = t.advance_to(time_s);
            let f = truth.specific_force_body_mps2;
            assert!(((norm(f) - g) / g).abs() < 1e-9, "|f| {} vs {g}", norm(f));
            // Level: the specific force points up, −z in FRD.
            assert!(f[0].abs() < 1e-12 && f[1].abs() < 1e-12, "{f:?}");
            assert!((f[2] + g).abs() < 1e-9 * g);
            // Earth rate Ω[cos φ, 0, −sin φ] turned by the heading ψ into body axes.
            let w = truth.rate_body_radps;
            let expected = [
                omega * lat.cos() * psi.cos(),
                -omega * lat.cos() * psi.sin(),
                -omega * lat.sin(),
            ];
            for axis in 0..3 {
                assert!(
                    (w[axis] - expected[axis]).abs() < 1e-15,
                    "{lat_deg} {heading_deg} {w:?} {expected:?}"
                );
            }
            assert_eq!(truth.vel_ned_mps, [0.0; 3]);
            assert_eq!(truth.lat_rad, lat);
            assert_eq!(truth.height_m, height_m);
            assert!(wrap(truth.yaw_rad - psi).abs() < 1e-12);
        }
    }
}

#[test]
fn static_sensor_mounted_upside_down_and_turned() {
    let scenario = Scenario::builtin("static").unwrap();
    let lat = scenario.start.lat_rad;
    let g = earth::normal_gravity_mps2(lat, scenario.start.height_m);
    let omega = earth::EARTH_RATE_RADPS;
    let mounting = MountingConfig {
        roll_deg: 180.0,
        pitch_deg: 0.0,
        yaw_deg: 90.0,
    };
    let mut t = Trajectory::new(&scenario, mounting.vehicle_from_body_matrix()).unwrap();
    let truth = t.advance_to(100.0);
    // The vehicle is level, facing north. R = Rz(90°)·Rx(180°) takes body x to vehicle y
    // (east), body y to vehicle x (north) and body z to −vehicle z (up). The specific force
    // points up, +z_body; the Earth rate Ω(cos φ·north − sin φ·down) is
    // Ω(cos φ·y_body + sin φ·z_body).
    let f = truth.specific_force_body_mps2;
    assert!(f[0].abs() < 1e-12 && f[1].abs() < 1e-12 && (f[2] - g).abs() < 1e-9 * g);
    let w = truth.rate_body_radps;
    let expected = [0.0, omega * lat.cos(), omega * lat.sin()];
    for axis in 0..3 {
        assert!(
            (w[axis] - expected[axis]).abs() < 1e-15,
            "{w:?} {expected:?}"
        );
    }
    assert!((truth.roll_rad.abs() - PI).abs() < 1e-12);
    assert!((truth.yaw_rad - PI / 2.0).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// The turntable.

/// Bound on everything the formulas below leave out: the Coriolis acceleration 2Ω·v and the
/// transport rate v/R at a rim speed of at most 0.2 m × 50°/s = 0.175 m/s.
const TURNTABLE_FORCE_TOL_MPS2: f64 = 3e-5;
const TURNTABLE_RATE_TOL_RADPS: f64 = 1e-7;

fn check_turntable_sample(truth: &TruthState, rate_radps: f64, accel_radps2: f64, r_m: f64) {
    let lat = truth.lat_rad;
    let g = earth::normal_gravity_mps2(lat, truth.height_m);
    let omega = earth::EARTH_RATE_RADPS;
    let w = truth.rate_body_radps;
    // About the vertical: the table's rate plus the vertical Earth-rate component.
    assert!(
        (w[2] - (rate_radps - omega * lat.sin())).abs() < TURNTABLE_RATE_TOL_RADPS,
        "{w:?}"
    );
    // In the horizontal plane: the horizontal Earth rate, turning with the table.
    assert!((w[0].hypot(w[1]) - omega * lat.cos()).abs() < TURNTABLE_RATE_TOL_RADPS);
    let f = truth.specific_force_body_mps2;
    // x points at the axis: it reads the centripetal acceleration ω²r, positive.
    assert!(
        (f[0] - rate_radps * rate_radps * r_m).abs() < TURNTABLE_FORCE_TOL_MPS2,
        "{f:?} at {rate_radps} rad/s"
    );
    // y = z × x is tangential, pointing against the motion of a positive rate: −r·dω/dt.
    assert!(
        (f[1] + r_m * accel_radps2).abs() < TURNTABLE_FORCE_TOL_MPS2,
        "{f:?}"
    );
    assert!((f[2] + g).abs() < TURNTABLE_FORCE_TOL_MPS2, "{f:?}");
}

#[test]
fn turntable_rate_and_centripetal_acceleration() {
    let scenario = Scenario::builtin("turntable").unwrap();
    assert_eq!(scenario.turntable_radius_m(), Some(0.2));
    assert!(scenario.indoor);
    let mut t = trajectory(&scenario);
    let rate = 50.0 * DEG;
    let mut last_distance_m = 0.0;
    for i in 0..200 {
        let time_s = f64::from(i) * 0.37;
        let truth = t.advance_to(time_s);
        check_turntable_sample(&truth, rate, 0.0, 0.2);
        assert!((norm(truth.vel_ned_mps) - rate * 0.2).abs() < 1e-12);
        assert!((truth.distance_m - rate * 0.2 * time_s).abs() < 1e-9);
        assert!(truth.distance_m >= last_distance_m);
        last_distance_m = truth.distance_m;
    }
    // ω²r = 0.1523 m/s² is what the x accelerometer sees beyond the tolerance many times over.
    assert!(rate * rate * 0.2 > 1_000.0 * TURNTABLE_FORCE_TOL_MPS2);

    let other = Scenario::turntable(-20.0, 0.5).unwrap();
    let mut t = trajectory(&other);
    for i in 0..50 {
        let truth = t.advance_to(f64::from(i) * 1.3);
        check_turntable_sample(&truth, -20.0 * DEG, 0.0, 0.5);
    }
}

const BENCH_PROFILE: &str = r#"
name = "bench-profile"
description = "Spin up, hold, reverse through zero, hold."
duration_s = 45
indoor = true

[turntable]
radius_m = 0.2

[[segment]]
duration_s = 5
yaw_accel_dps2 = 10

[[segment]]
duration_s = 10
yaw_rate_dps = 50

[[segment]]
duration_s = 10
yaw_rate_dps = 50
yaw_accel_dps2 = -10

[[segment]]
duration_s = 20
yaw_rate_dps = -50
"#;

/// The commanded profile's rate and angular acceleration at `t_s`, deg/s and deg/s².
fn bench_command(t_s: f64) -> (f64, f64) {
    if t_s < 5.0 {
        (10.0 * t_s, 10.0)
    } else if t_s < 15.0 {
        (50.0, 0.0)
    } else if t_s < 25.0 {
        (50.0 - 10.0 * (t_s - 15.0), -10.0)
    } else {
        (-50.0, 0.0)
    }
}

#[test]
fn turntable_commanded_profile_tangential_acceleration() {
    let scenario = Scenario::from_toml_str(BENCH_PROFILE).unwrap();
    let mut t = trajectory(&scenario);
    let r = 0.2;
    let mut centre: Option<[f64; 2]> = None;
    let start = t.state();
    for i in 1..450 {
        let time_s = f64::from(i) * 0.1 + 0.01;
        let truth = t.advance_to(time_s);
        let (rate_dps, accel_dps2) = bench_command(time_s);
        check_turntable_sample(&truth, rate_dps * DEG, accel_dps2 * DEG, r);
        // The IMU stays on a circle of radius r about a fixed axis: the axis lies r along
        // body x (which points at it) from the IMU.
        let c = dcm(truth.q_nav_from_body);
        let d = offset_ned_m(&start, &truth);
        let axis = [d[0] + r * c[0][0], d[1] + r * c[1][0]];
        match centre {
            None => centre = Some(axis),
            Some(c0) => assert!(
                (axis[0] - c0[0]).hypot(axis[1] - c0[1]) < 1e-6,
                "axis moved to {axis:?} from {c0:?}"
            ),
        }
    }
    // Distance is the arc length of the rim, through the reversal: 0.2 m × (125 + 250 + 250
    // + 500 ... ) degrees of table angle.
    let table_deg = 0.5 * 50.0 * 5.0 + 50.0 * 10.0 + 2.0 * (0.5 * 50.0 * 5.0) + 50.0 * 20.0;
    let truth = t.advance_to(45.0);
    assert!((truth.distance_m - r * table_deg * DEG).abs() < 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Integrating the true rates and specific forces reproduces the true trajectory.

type Quat = [f64; 4];

fn quat_mul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Rotation matrix `nav_from_body` of a unit quaternion `[w, x, y, z]`.
fn dcm(q: Quat) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The strapdown state: attitude `nav_from_body`, NED velocity, latitude/longitude/height.
#[derive(Clone, Copy, Debug)]
struct Nav {
    q: Quat,
    v: [f64; 3],
    p: [f64; 3],
}

#[derive(Clone, Copy)]
struct Terms {
    coriolis: bool,
    earth_rate_in_attitude: bool,
}

const ALL_TERMS: Terms = Terms {
    coriolis: true,
    earth_rate_in_attitude: true,
};

/// Time derivative of the strapdown state for gyro `w_ib_b` and accelerometer `f_b`:
/// `q̇ = ½ q ⊗ ω_ib^b − ½ ω_in^n ⊗ q`, `v̇ = C_b^n f + g − (2ω_ie + ω_en) × v`, and the
/// latitude/longitude/height rates.
fn derivative(nav: &Nav, w_ib_b: [f64; 3], f_b: [f64; 3], terms: Terms) -> Nav {
    let [lat, _, h] = nav.p;
    let w_ie = earth::earth_rate_ned_radps(lat);
    let w_en = earth::transport_rate_ned_radps(lat, h, nav.v);
    let w_ie_att = if terms.earth_rate_in_attitude {
        w_ie
    } else {
        [0.0; 3]
    };
    let w_in = [
        w_ie_att[0] + w_en[0],
        w_ie_att[1] + w_en[1],
        w_ie_att[2] + w_en[2],
    ];
    let body = quat_mul(nav.q, [0.0, w_ib_b[0], w_ib_b[1], w_ib_b[2]]);
    let nav_turn = quat_mul([0.0, w_in[0], w_in[1], w_in[2]], nav.q);
    let q_dot = [0, 1, 2, 3].map(|i| 0.5 * (body[i] - nav_turn[i]));
    let c = dcm(nav.q);
    let f_n = [0, 1, 2].map(|i| c[i][0] * f_b[0] + c[i][1] * f_b[1] + c[i][2] * f_b[2]);
    let g = earth::gravity_ned_mps2(lat, h);
    let coriolis_rate = if terms.coriolis {
        [0, 1, 2].map(|i| 2.0 * w_ie[i] + w_en[i])
    } else {
        w_en
    };
    let turn = cross(coriolis_rate, nav.v);
    let v_dot = [0, 1, 2].map(|i| f_n[i] + g[i] - turn[i]);
    Nav {
        q: q_dot,
        v: v_dot,
        p: earth::position_rates(lat, h, nav.v),
    }
}

fn add_scaled(a: &Nav, k: &Nav, h: f64) -> Nav {
    Nav {
        q: [0, 1, 2, 3].map(|i| a.q[i] + h * k.q[i]),
        v: [0, 1, 2].map(|i| a.v[i] + h * k.v[i]),
        p: [0, 1, 2].map(|i| a.p[i] + h * k.p[i]),
    }
}

fn nav_of(truth: &TruthState) -> Nav {
    Nav {
        q: truth.q_nav_from_body,
        v: truth.vel_ned_mps,
        p: [truth.lat_rad, truth.lon_rad, truth.height_m],
    }
}

/// Largest errors of the strapdown solution against the truth over a run.
#[derive(Debug, Default)]
struct Errors {
    position_m: f64,
    velocity_mps: f64,
    attitude_rad: f64,
}

/// Times at which the scenario's segments end, up to `until_s`, summed the way the trajectory
/// sums them: the only instants where the true rates and forces may jump.
fn segment_ends_s(scenario: &Scenario, until_s: f64) -> Vec<f64> {
    let mut ends = Vec::new();
    let mut t_s = 0.0;
    'laps: loop {
        for seg in &scenario.motion.segments {
            t_s += seg.duration_s;
            ends.push(t_s);
            if t_s > until_s {
                break 'laps;
            }
        }
        if !scenario.motion.repeat || scenario.motion.segments.is_empty() {
            break;
        }
    }
    ends
}

/// Integrates the truth's own rates and specific forces with RK4 for `duration_s` from the
/// truth at t = 0, and returns the largest errors against the truth sampled at the same
/// instants. Inputs are sampled at the start, middle and end of each step of at most `dt_s`;
/// steps end at the segment boundaries, where the rates and forces may jump, and take their
/// end sample (at most) a nanosecond before it, so that no step straddles a jump.
fn strapdown_errors(scenario: &Scenario, duration_s: f64, dt_s: f64, terms: Terms) -> Errors {
    const BEFORE_JUMP_S: f64 = 1e-9;
    let ends = segment_ends_s(scenario, duration_s);
    let mut next_end = 0;
    let mut t = trajectory(scenario);
    let mut start = t.state();
    let mut nav = nav_of(&start);
    let mut errors = Errors::default();
    let mut t0 = 0.0;
    while t0 < duration_s {
        while ends.get(next_end).is_some_and(|e| *e <= t0) {
            next_end += 1;
        }
        let boundary = ends.get(next_end).copied().unwrap_or(f64::INFINITY);
        let (t1, at_jump) = if boundary < t0 + dt_s {
            (boundary, true)
        } else {
            ((t0 + dt_s).min(duration_s), false)
        };
        let h = t1 - t0;
        let mid = t.advance_to(t0 + 0.5 * h);
        let end = t.advance_to(if at_jump {
            t1 - BEFORE_JUMP_S.min(0.25 * h)
        } else {
            t1
        });
        let (w1, f1) = (start.rate_body_radps, start.specific_force_body_mps2);
        let (w2, f2) = (mid.rate_body_radps, mid.specific_force_body_mps2);
        let (w4, f4) = (end.rate_body_radps, end.specific_force_body_mps2);
        let k1 = derivative(&nav, w1, f1, terms);
        let k2 = derivative(&add_scaled(&nav, &k1, 0.5 * h), w2, f2, terms);
        let k3 = derivative(&add_scaled(&nav, &k2, 0.5 * h), w2, f2, terms);
        let k4 = derivative(&add_scaled(&nav, &k3, h), w4, f4, terms);
        let sum = Nav {
            q: [0, 1, 2, 3].map(|j| k1.q[j] + 2.0 * k2.q[j] + 2.0 * k3.q[j] + k4.q[j]),
            v: [0, 1, 2].map(|j| k1.v[j] + 2.0 * k2.v[j] + 2.0 * k3.v[j] + k4.v[j]),
            p: [0, 1, 2].map(|j| k1.p[j] + 2.0 * k2.p[j] + 2.0 * k3.p[j] + k4.p[j]),
        };
        nav = add_scaled(&nav, &sum, h / 6.0);
        let qn = (nav.q.iter().map(|c| c * c).sum::<f64>()).sqrt();
        nav.q = nav.q.map(|c| c / qn);

        let estimate = TruthState {
            lat_rad: nav.p[0],
            lon_rad: nav.p[1],
            height_m: nav.p[2],
            ..end
        };
        errors.position_m = errors.position_m.max(norm(offset_ned_m(&end, &estimate)));
        let dv = [0, 1, 2].map(|j| nav.v[j] - end.vel_ned_mps[j]);
        errors.velocity_mps = errors.velocity_mps.max(norm(dv));
        let tq = end.q_nav_from_body;
        let conj = [tq[0], -tq[1], -tq[2], -tq[3]];
        let e = quat_mul(conj, nav.q);
        let angle = 2.0 * norm([e[1], e[2], e[3]]).atan2(e[0].abs());
        errors.attitude_rad = errors.attitude_rad.max(angle);
        start = if at_jump { t.advance_to(t1) } else { end };
        t0 = t1;
    }
    errors
}

/// What the strapdown solution must hold against the truth. Far below anything a physical
/// term would give (the Coriolis term alone is worth metres in minutes, the Earth rate
/// milliradians, the transport rate micro- to milliradians), so they can only hold if rates,
/// forces and trajectory agree, every term included. What remains is RK4 truncation at 2 ms and
/// rounding (measured: urban 10 min 5e-6 m, 1.5e-9 m/s, 3e-10 rad).
const POSITION_BOUND_M: f64 = 1e-3;
const VELOCITY_BOUND_MPS: f64 = 1e-6;
const ATTITUDE_BOUND_RAD: f64 = 1e-8;

fn assert_reproduced(e: &Errors, what: &str) {
    assert!(e.position_m < POSITION_BOUND_M, "{what}: {e:?}");
    assert!(e.velocity_mps < VELOCITY_BOUND_MPS, "{what}: {e:?}");
    assert!(e.attitude_rad < ATTITUDE_BOUND_RAD, "{what}: {e:?}");
}

#[test]
fn strapdown_reproduces_urban_for_ten_minutes() {
    let scenario = Scenario::builtin("urban").unwrap();
    let e = strapdown_errors(&scenario, 600.0, 0.002, ALL_TERMS);
    assert_reproduced(&e, "urban");
}

#[test]
fn strapdown_reproduces_a_scale_train_lap() {
    let scenario = Scenario::builtin("scale-train").unwrap();
    let e = strapdown_errors(&scenario, scenario.lap_duration_s(), 0.002, ALL_TERMS);
    assert_reproduced(&e, "scale-train");
}

#[test]
fn strapdown_reproduces_the_turntable_profile() {
    let scenario = Scenario::from_toml_str(BENCH_PROFILE).unwrap();
    let e = strapdown_errors(&scenario, 45.0, 0.002, ALL_TERMS);
    assert_reproduced(&e, "turntable");
}

#[test]
fn strapdown_check_fails_without_coriolis_or_earth_rate() {
    // Three minutes of the urban drive: the check is sensitive to each term by orders of
    // magnitude (measured: 14 m without Coriolis, 0.013 rad without the Earth rate).
    let scenario = Scenario::builtin("urban").unwrap();
    let no_coriolis = Terms {
        coriolis: false,
        ..ALL_TERMS
    };
    let e = strapdown_errors(&scenario, 180.0, 0.002, no_coriolis);
    assert!(e.position_m > 1_000.0 * POSITION_BOUND_M, "{e:?}");
    let no_earth_rate = Terms {
        earth_rate_in_attitude: false,
        ..ALL_TERMS
    };
    let e = strapdown_errors(&scenario, 180.0, 0.002, no_earth_rate);
    assert!(e.attitude_rad > 1e5 * ATTITUDE_BOUND_RAD, "{e:?}");
}

#[test]
fn strapdown_reproduces_a_hard_drive_with_roll_lever_arm_and_vibration() {
    // The hard drive's truth (roll, sideslip, lever arm, vibration, misaligned mounting) is
    // still one motion: its rates and forces integrate back to it. Vibration at up to 62 Hz
    // needs 0.5 ms steps.
    let scenario = Scenario::builtin("hard-rest").unwrap();
    let e = strapdown_errors(&scenario, 150.0, 0.0005, ALL_TERMS);
    assert_reproduced(&e, "hard-rest");
}

#[test]
fn hard_drive_rolls_in_turns_and_vibrates_at_rest() {
    let scenario = Scenario::builtin("hard-rest").unwrap();
    let mut t = Trajectory::with_seed(&scenario, IDENTITY, 4).unwrap();
    let (mut peak_f, mut peak_w, mut mean_fz, mut n) = (0.0_f64, 0.0_f64, 0.0, 0.0);
    let mut max_roll = 0.0_f64;
    let mut max_grade = 0.0_f64;
    for i in 1..=480_000 {
        let s = t.advance_to(f64::from(i) * 1e-3);
        if s.t_s < 20.0 {
            // Parked, engine running: oscillation around gravity, no mean.
            let f = s.specific_force_body_mps2;
            peak_f = peak_f.max((f[2] + norm(f)).abs().max(f[0].abs()));
            peak_w = peak_w.max(norm(s.rate_body_radps));
            mean_fz += f[2];
            n += 1.0;
        }
        max_roll = max_roll.max(s.roll_rad.abs());
        max_grade = max_grade.max(s.pitch_rad.abs());
    }
    assert!(peak_f > 0.2 && peak_f < 1.0, "{peak_f}");
    assert!(peak_w > 0.5 * DEG && peak_w < 3.0 * DEG, "{}", peak_w / DEG);
    // The mean over 20 s is gravity (tilted by the 2-3 degree mounting) to a few mm/s².
    let g = ins_sim::earth::gravity_ned_mps2(scenario.start.lat_rad, scenario.start.height_m)[2];
    let tilt = (2.0 * DEG).cos() * (3.0 * DEG).cos();
    assert!(
        (mean_fz / n + g * tilt).abs() < 5e-3,
        "{}",
        mean_fz / n + g * tilt
    );
    // Roll from the mounting (2 degrees) plus the body's lean in corners.
    assert!(max_roll > 3.0 * DEG, "{}", max_roll / DEG);
    assert!(max_grade > 4.0 * DEG, "{}", max_grade / DEG);
}

// ---------------------------------------------------------------------------------------------
// Determinism.

fn bits(s: &TruthState) -> Vec<u64> {
    let mut out = vec![
        s.t_s.to_bits(),
        s.lat_rad.to_bits(),
        s.lon_rad.to_bits(),
        s.height_m.to_bits(),
        s.roll_rad.to_bits(),
        s.pitch_rad.to_bits(),
        s.yaw_rad.to_bits(),
        s.distance_m.to_bits(),
        s.temperature_c.to_bits(),
        u64::from(s.gnss_visible),
    ];
    for v in [
        s.vel_ned_mps,
        s.rate_body_radps,
        s.specific_force_body_mps2,
        s.multipath_ned_m,
    ] {
        out.extend(v.map(f64::to_bits));
    }
    out.extend(s.q_nav_from_body.map(f64::to_bits));
    out
}

#[test]
fn same_scenario_gives_the_same_truth_bits() {
    for name in Scenario::names() {
        let scenario = Scenario::builtin(name).unwrap();
        let mut a = trajectory(&scenario);
        let mut b = trajectory(&scenario);
        for i in 0..20_000 {
            let time_s = f64::from(i) * 0.0125;
            assert_eq!(
                bits(&a.advance_to(time_s)),
                bits(&b.advance_to(time_s)),
                "{name}"
            );
        }
    }
}

#[test]
fn truth_does_not_depend_on_the_sampling_rate() {
    let scenario = Scenario::builtin("urban").unwrap();
    let mut fine = trajectory(&scenario);
    let mut coarse = trajectory(&scenario);
    for i in 1..=300 {
        let time_s = f64::from(i);
        for j in 1..=100 {
            fine.advance_to(time_s - 1.0 + f64::from(j) * 0.01);
        }
        let a = fine.state();
        let b = coarse.advance_to(time_s);
        assert!(norm(offset_ned_m(&a, &b)) < 1e-6, "at {time_s} s");
        assert_eq!(a.vel_ned_mps, b.vel_ned_mps);
        assert_eq!(a.q_nav_from_body, b.q_nav_from_body);
        assert_eq!(a.distance_m, b.distance_m);
    }
}

// ---------------------------------------------------------------------------------------------
// Motion files.

fn example_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/example-drive.toml")
}

#[test]
fn example_motion_file_loads_and_runs() {
    let scenario = Scenario::load(&example_path()).unwrap();
    assert_eq!(scenario.name, "example-drive");
    assert!(!scenario.indoor);
    assert!(!scenario.motion.segments.is_empty());
    assert!(!scenario.outages.is_empty());
    assert!(!scenario.multipath.is_empty());
    assert!(scenario.motion.segments.iter().any(|s| !s.gnss_visible));
    let mut t = trajectory(&scenario);
    let start = t.state();
    let mut hidden = false;
    let steps = (scenario.duration_s * 10.0).round() as u32;
    for i in 0..=steps {
        let truth = t.advance_to(f64::from(i) * 0.1);
        assert!(bits(&truth).iter().all(|b| f64::from_bits(*b).is_finite()));
        hidden |= !truth.gnss_visible;
    }
    assert!(hidden);
    assert!((scenario.duration_s - 220.0).abs() < 1e-9);
    // Once round the block: back at the start (a block of 0.1 km² misses by a centimetre or
    // two on the curved Earth), heading and speed as at the start.
    let end = t.state();
    let d = offset_ned_m(&start, &end);
    assert!(norm(d) < 0.05, "{d:?}");
    assert!(wrap(end.yaw_rad - start.yaw_rad).abs() < 1e-9);
    assert_eq!(end.vel_ned_mps, [0.0; 3]);
    assert!(end.distance_m > 1_400.0, "{}", end.distance_m);
}

/// The optional ramp keys: a jerk and a pitch acceleration, integrated in closed form.
#[test]
fn ramp_keys_integrate_exactly() {
    let text = "name = \"ramps\"\nduration_s = 10\n\
                [[segment]]\nduration_s = 2\njerk_mps3 = 1.5\npitch_accel_dps2 = 1\n\
                [[segment]]\nduration_s = 2\naccel_mps2 = 3\njerk_mps3 = -1.5\n\
                pitch_rate_dps = 2\npitch_accel_dps2 = -1\n";
    let scenario = Scenario::from_toml_str(text).unwrap();
    let mut t = trajectory(&scenario);
    // After 2 s: v = j·T²/2 = 3 m/s, s = j·T³/6 = 2 m, θ = α·T²/2 = 2°.
    let at_2 = t.advance_to(2.0);
    assert!((norm(at_2.vel_ned_mps) - 3.0).abs() < 1e-12, "{at_2:?}");
    assert!((at_2.distance_m - 2.0).abs() < 1e-12, "{at_2:?}");
    assert!((at_2.pitch_rad - 2.0 * DEG).abs() < 1e-12, "{at_2:?}");
    // After 4 s: the acceleration and the pitch rate are back at zero, v = 6 m/s, θ = 4°.
    let at_4 = t.advance_to(4.0);
    assert!((norm(at_4.vel_ned_mps) - 6.0).abs() < 1e-12, "{at_4:?}");
    assert!((at_4.distance_m - (2.0 + 3.0 * 2.0 + 1.5 * 4.0 - 1.5 * 8.0 / 6.0)).abs() < 1e-12);
    assert!((at_4.pitch_rad - 4.0 * DEG).abs() < 1e-12, "{at_4:?}");
    // Nothing steps at the boundary or at the end: the rate changes at the pitch acceleration
    // (1 °/s², 0.0175 rad/s²), the force at the jerk plus g·θ̇ (1.5 + 0.34 m/s³).
    let (rate_change, force_change) = fastest_changes(&scenario, 6.0);
    assert!(
        rate_change < 0.02 && force_change < 2.0,
        "{rate_change} {force_change}"
    );

    let e = error_of(&text.replace("jerk_mps3 = 1.5", "jerk_mps3 = 15"));
    assert_eq!(e.key(), "segment[0].jerk_mps3", "{e}");
    assert!(
        e.to_string().contains("takes the acceleration to 30"),
        "{e}"
    );
    let e = error_of(&text.replace("pitch_accel_dps2 = 1\n", "pitch_accel_dps2 = 30\n"));
    assert_eq!(e.key(), "segment[0].pitch_accel_dps2", "{e}");
    let e = error_of(
        "name = \"x\"\n[turntable]\nradius_m = 0.2\n[[segment]]\nduration_s = 1\njerk_mps3 = 1\n",
    );
    assert_eq!(e.key(), "segment[0].jerk_mps3", "{e}");
}

fn error_of(text: &str) -> ScenarioError {
    match Scenario::from_toml_str(text) {
        Ok(s) => panic!("accepted: {s:?}"),
        Err(e) => e,
    }
}

#[test]
fn motion_file_errors_name_the_key() {
    let base = "name = \"x\"\n[[segment]]\nduration_s = 5\n[[segment]]\nduration_s = 5\n";

    let e = error_of(&format!("{base}acel_mps2 = 1\n"));
    assert_eq!(e.key(), "segment[1].acel_mps2", "{e}");
    let text = e.to_string();
    assert!(
        text.contains("line 6") && text.contains("accel_mps2"),
        "{text}"
    );

    let e = error_of(&format!("{base}accel_mps2 = \"fast\"\n"));
    assert_eq!(e.key(), "segment[1].accel_mps2", "{e}");

    let e = error_of(&format!("{base}accel_mps2 = 25\n"));
    assert_eq!(e.key(), "segment[1].accel_mps2", "{e}");
    assert!(
        e.to_string().contains("must be between -20 and 20, got 25"),
        "{e}"
    );

    let e = error_of(&base.replace(
        "duration_s = 5\n[[segment]]",
        "duration_s = -5\n[[segment]]",
    ));
    assert_eq!(e.key(), "segment[0].duration_s", "{e}");

    let e = error_of("name = \"x\"\nduration_s = 10\n[start]\nlat_deg = 91\n");
    assert_eq!(e.key(), "start.lat_deg", "{e}");

    let e = error_of("name = \"x\"\nduration_s = 10\nspeed = 3\n");
    assert_eq!(e.key(), "speed", "{e}");
    assert!(e.to_string().contains("unknown field"), "{e}");

    let e = error_of("duration_s = 10\n");
    assert!(e.to_string().contains("`name`"), "{e}");

    let e = error_of("name = \"x\"\n");
    assert_eq!(e.key(), "duration_s", "{e}");

    let e = error_of(&format!("{base}[turntable]\nradius_m = 0.2\n").replace(
        "[[segment]]\nduration_s = 5\n[[segment]]",
        "[[segment]]\nduration_s = 5\naccel_mps2 = 1\n[[segment]]",
    ));
    assert_eq!(e.key(), "segment[0].accel_mps2", "{e}");

    let e = error_of(&format!("repeat = true\n{base}pitch_rate_dps = 1\n"));
    assert_eq!(e.key(), "repeat", "{e}");

    let e = error_of(&format!(
        "{base}[[multipath]]\nstart_s = 1\nduration_s = 2\noffset_ned_m = [1, 2]\n"
    ));
    assert!(e.key().starts_with("multipath[0]"), "{e}");

    let e = error_of(&format!("{base}[mounting]\nyaw_deg = 270\n"));
    assert_eq!(e.key(), "mounting.yaw_deg", "{e}");

    let e = error_of(&"#".repeat(ins_sim::scenario::MAX_FILE_BYTES + 1));
    assert!(matches!(e, ScenarioError::TooLarge { .. }));

    let missing = Scenario::load(std::path::Path::new("/nonexistent/motion.toml")).unwrap_err();
    assert!(matches!(missing, ScenarioError::Read { .. }), "{missing}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,400}") {
        let _ = Scenario::from_toml_str(&text);
    }

    #[test]
    fn edited_example_never_panics(edits in prop::collection::vec((any::<prop::sample::Index>(), any::<char>()), 1..6)) {
        let mut text: Vec<char> = std::fs::read_to_string(example_path()).unwrap().chars().collect();
        for (at, c) in edits {
            let i = at.index(text.len());
            text[i] = c;
        }
        let text: String = text.into_iter().collect();
        if let Ok(s) = Scenario::from_toml_str(&text) {
            let mut t = Trajectory::new(&s, IDENTITY).unwrap();
            t.advance_to(s.duration_s.min(30.0));
        }
    }

}

proptest! {
    // Each case simulates 20 s at 1 ms sub-steps: fewer cases keep the suite quick.
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn valid_random_motion_gives_finite_truth(
        segments in prop::collection::vec(
            (0.01f64..30.0, -5.0f64..5.0, -30.0f64..30.0, -5.0f64..5.0, -1.0f64..1.0, any::<bool>(), -2.0f64..2.0, -0.5f64..0.5),
            0..8),
        speed in 0.0f64..20.0,
        lat in -80.0f64..80.0,
    ) {
        let mut text = format!("name = \"random\"\nduration_s = 20\n[start]\nlat_deg = {lat}\nspeed_mps = {speed}\n");
        for (d, a, w, wdot, p, gnss, j, pdot) in segments {
            text.push_str(&format!(
                "[[segment]]\nduration_s = {d}\naccel_mps2 = {a}\nyaw_rate_dps = {w}\n\
                 yaw_accel_dps2 = {wdot}\npitch_rate_dps = {p}\ngnss = {gnss}\n\
                 jerk_mps3 = {j}\npitch_accel_dps2 = {pdot}\n"));
        }
        if let Ok(s) = Scenario::from_toml_str(&text) {
            let mut t = Trajectory::new(&s, IDENTITY).unwrap();
            let mut last_m = 0.0;
            for i in 1..=40 {
                let truth = t.advance_to(f64::from(i) * 0.5);
                prop_assert!(bits(&truth).iter().all(|b| f64::from_bits(*b).is_finite()));
                prop_assert!(truth.distance_m >= last_m);
                last_m = truth.distance_m;
                let speed = norm(truth.vel_ned_mps);
                // Velocity along body x (no sideslip, identity mounting).
                let v_body = nav_to_body(&truth, truth.vel_ned_mps);
                prop_assert!(v_body[0] >= -1e-12);
                prop_assert!(v_body[1].abs() < 1e-9 * (1.0 + speed) && v_body[2].abs() < 1e-9 * (1.0 + speed));
            }
        }
    }
}
