//! The estimator: per-sensor primary Kalman filters (offset and sensitivity drift, paper §4)
//! feeding a secondary strapdown navigation filter (quaternion attitude, NED navigation frame).
//!
//! What exists: the WGS-84 Earth model ([`earth`]); the strapdown mechanisation
//! ([`strapdown`]); the secondary filter ([`navigator`], on the error-state filter [`eskf`] and
//! the gate quantiles [`chi2`]) with its configuration from an installation's ([`setup`]); and
//! the process: messages to filter inputs ([`inputs`]),
//! the logic between the messages ([`pipeline`]) and the I/O loop ([`process`]). Still to come:
//! the primary filters (issue 6), which replace the nominal calibration in [`inputs`].

pub mod cascade;
pub mod chi2;
pub mod earth;
pub mod eskf;
pub mod estimator;
pub mod inputs;
pub mod navigator;
pub mod pipeline;
pub mod primary;
pub mod process;
pub mod refusal_log;
pub mod setup;
pub mod standstill;
pub mod state_file;
pub mod strapdown;
