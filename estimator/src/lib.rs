//! The estimator's filters, as a library without I/O: per-sensor primary Kalman filters
//! (offset and sensitivity drift, paper §4) feeding a secondary strapdown navigation filter
//! (quaternion attitude, NED navigation frame, FRD body frame). The `ins-estimator` process
//! around them (iceoryx2, real-time options, the saved sensor errors) is the crate
//! `ins-estimator-daemon` in `estimator/daemon`; replays and evaluations use this crate alone.
//!
//! The paper's words and the code's types:
//!
//! | paper | code |
//! | --- | --- |
//! | sensor model `U = (k_nom + dk)·x + b + v` (eq. 4.4) | [`primary`]: one [`primary::PrimaryFilter`] per channel |
//! | offset `b`, sensitivity (drift) `dk` | the primary filter's state slots; [`cascade::ChannelEstimate`] |
//! | primary filters with their references (fig. 4.3) | [`cascade::Cascade`]: windows, standstill and GNSS references |
//! | secondary filter (strapdown navigation, GNSS aiding) | [`navigator::Navigator`] on the error-state filter [`eskf`] |
//! | strapdown mechanisation | [`strapdown`], on the WGS-84 model [`earth`] |
//! | the whole estimator in one of the modes of `filter.mode` | [`modes::Estimator`] (`joint`: the sensor errors as the secondary filter's states) |
//! | standstill (zero-velocity and zero-rate updates) | [`standstill`] |
//! | wheel pulses to speeds (DESIGN.md's optional odometer) | [`odometer`]; fused with a scale-factor state by the navigator |
//!
//! Around the filters: the configuration from an installation's ([`setup`], which also
//! converts volts to physical units), messages to filter inputs ([`inputs`], volts from
//! acquisition's messages), and the logic between the messages ([`pipeline`]). Equations cite the paper (`../shared/reference`) or Groves,
//! *Principles of GNSS, Inertial, and Multisensor Integrated Navigation Systems* (2nd ed.).

pub mod cascade;
pub mod chi2;
pub mod earth;
pub mod eskf;
pub mod inputs;
pub mod modes;
pub mod navigator;
pub mod odometer;
pub mod pipeline;
pub mod primary;
pub mod setup;
pub mod standstill;
pub mod strapdown;
