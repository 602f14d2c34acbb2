//! Evaluation of the estimator: simulated drives against their truth ([`drive`], [`metrics`]),
//! and the estimator run over files in the KF-GINS formats ([`kfgins`]). The `ins-eval`
//! command is the user's way in.

pub mod drive;
pub mod kfgins;
pub mod metrics;
