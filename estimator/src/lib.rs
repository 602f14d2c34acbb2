//! The estimator: per-sensor primary Kalman filters (offset and sensitivity drift, paper §4)
//! feeding a secondary strapdown navigation filter (quaternion attitude, NED navigation frame).
//!
//! What exists now: the estimator's own WGS-84 Earth model ([`earth`]) and the strapdown
//! mechanisation ([`strapdown`]), which carries position, velocity and attitude from one IMU
//! sample to the next from rates or from increments, and readers and a writer for the KF-GINS
//! text formats ([`kfgins`]). Still to come: the secondary filter and
//! replay (issue 5), the primary filters (issue 6), the process (issue 7).

pub mod chi2;
pub mod earth;
pub mod eskf;
pub mod inputs;
pub mod kfgins;
pub mod navigator;
pub mod pipeline;
pub mod process;
pub mod setup;
pub mod strapdown;
