//! Evaluation of the estimator: simulated drives against their truth ([`drive`], [`metrics`]),
//! the estimator run over files in the KF-GINS formats ([`kfgins`]), and recordings through the
//! acquisition's and the estimator's pipelines ([`recording`]); output files that appear whole
//! or not at all ([`output`]). The `ins-eval`
//! command is the user's way in.

pub mod drive;
pub mod kfgins;
pub mod metrics;
pub mod modes;
pub mod output;
pub mod paper;
pub mod plot;
pub mod recording;
pub mod suite;
