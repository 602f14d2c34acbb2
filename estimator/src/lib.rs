//! The estimator: per-sensor primary Kalman filters (offset and sensitivity drift, paper §4)
//! feeding a secondary strapdown navigation filter (quaternion attitude, NED navigation frame,
//! FRD body frame), and the `ins-estimator` process around them.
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
//! | the whole estimator in one of the modes of `filter.mode` | [`estimator::Estimator`] (`joint`: the sensor errors as the secondary filter's states) |
//! | standstill (zero-velocity and zero-rate updates) | [`standstill`] |
//!
//! Around the filters: the configuration from an installation's ([`setup`], which also
//! converts volts to physical units), messages to filter inputs ([`inputs`], volts from
//! acquisition's messages), the logic between the messages ([`pipeline`]), the saved sensor
//! errors ([`state_file`]), the logs of refused inputs ([`refusal_log`]) and the I/O loop of the
//! process ([`process`]). Equations cite the paper (`../shared/reference`) or Groves,
//! *Principles of GNSS, Inertial, and Multisensor Integrated Navigation Systems* (2nd ed.).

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
