//! The publisher: fans the navigation solution out to local consumers over iceoryx2, isolating
//! the estimator from slow or crashed consumers, and writes it as NMEA 0183 for gpsd.
//!
//! - [`cli`]: the options `ins-publisher` and `ins-tap` share.
//! - [`fanout`]: the `ins-publisher` process loop (estimator → pose service, store, NMEA).
//! - [`pose`]: the consumer-facing pose service (`ins/pose`): history 1 for late joiners,
//!   room for at least 32 consumers, safe overflow so that no consumer holds anyone back, an
//!   event so consumers wait; [`pose::POSE_STATUS_STALE`] marks a pose the estimator stopped
//!   updating.
//! - [`store`]: the latest-value store (iceoryx2 blackboard `ins/pose/store`): publisher
//!   health, estimator health, calibration.
//! - [`client`]: the library for applications: connect, wait for the next pose or read the
//!   latest, at a chosen rate, with missed-sample counts.
//! - [`nmea_out`] and [`nmea_sink`]: GGA, RMC, VTG and HDT to a serial port or pseudo-terminal.
//! - [`tap`]: the rows `ins-tap` prints.
//!
//! Frames and units follow `ins_messages::NavSolution`: NED navigation frame, FRD body frame,
//! host times on `CLOCK_MONOTONIC` in ns. See `docs/publisher.md`.

pub mod cli;
pub mod client;
pub mod fanout;
pub mod ipc;
pub mod nmea_out;
pub mod nmea_sink;
pub mod pose;
pub mod sampling;
pub mod staleness;
pub mod store;
pub mod tap;
