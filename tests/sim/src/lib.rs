//! `ins-sim`: a DSP board and a GNSS receiver in software, for tests, benchmarks and the demo.
//!
//! A [`trajectory`] gives the true motion of the vehicle and its IMU ([`truth::TruthState`]):
//! position, velocity and attitude in NED, and the true angular rate and specific force in the
//! body frame (FRD), on a WGS-84 Earth that rotates. The [`sensors`] turn that into ADC codes
//! through each channel's error model, the [`board`] frames them as `docs/protocol.md` says, the
//! [`gnss`] receiver writes NMEA, and [`faults`] spoil either stream on demand, keeping count.
//! Everything random comes from seeded generators: the same seed gives the same bytes.

pub mod board;
pub mod earth;
pub mod engine;
pub mod faults;
pub mod gnss;
pub mod kfgins_out;
pub mod output;
pub mod realism;
pub mod scenario;
pub mod sensors;
pub mod trajectory;
pub mod truth;
