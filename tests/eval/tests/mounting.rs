//! The mounting is found: on the hard drive, whose IMU sits 2°/−3°/4° (roll, pitch, yaw) off
//! an installation that says 0, the estimator without configuration (as `ins-eval kfgins`
//! runs) ends with the vehicle's forward axis, in the body frame, within a degree of the
//! truth's. Roll is not observable from the vehicle-frame constraints and is not checked.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ins_eval::drive::simulate;
use ins_eval::kfgins::{self, KfginsConfig};
use ins_eval::metrics::replay_physical;
use ins_eval::suite::Profile;
use nalgebra::{Matrix3, Vector3};

#[test]
fn the_hard_drives_mounting_is_found() {
    let profile = Profile {
        configured: false,
        ..Profile::hard_rest_mems6()
    };
    let spec = profile.spec(1, Some(300.0)).unwrap();
    let mounting = spec
        .scenario
        .mounting
        .clone()
        .expect("the hard drive has a mounting");
    let drive = simulate(&spec).unwrap();
    let mut estimator = KfginsConfig::default()
        .estimator(kfgins::DEFAULT_MODE)
        .unwrap();
    replay_physical(&mut estimator, &drive, |_, _, _| {});
    let truth = Matrix3::from_row_slice(&mounting.vehicle_from_body_matrix().concat());
    let forward_truth = truth.transpose() * Vector3::x();
    let found = estimator.navigator().vehicle_from_body();
    let forward_found = found.inverse() * Vector3::x();
    let off_deg = forward_found.angle(&forward_truth).to_degrees();
    let (_, pitch, yaw) = found.euler_angles();
    assert!(
        off_deg < 1.0,
        "forward axis {off_deg:.2}° off: found pitch {:.2}°, yaw {:.2}° against {mounting:?}",
        pitch.to_degrees(),
        yaw.to_degrees()
    );
}
