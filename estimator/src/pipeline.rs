//! The estimator process's logic without I/O: validated raw samples and GNSS fixes in,
//! [`NavSolution`]s and [`EstimatorHealth`] out. The process and the tests feed the same
//! [`EstimatorPipeline`], so a test can compute in-process what the process must publish.
//!
//! **Merge and determinism.** Raw samples and fixes arrive on two services, so their
//! interleaving depends on scheduling. The pipeline keeps the fixes it has been given in a
//! small queue ordered by board time and hands each to the navigator just before the first
//! raw sample at or after its time of validity. The navigator in turn fuses a fix at its time
//! inside its fixed delay horizon (`filter.fixed_delay_horizon_s`), whenever within the horizon
//! it was given. So the published solutions are a function of the two message sequences alone
//! (bit for bit, publish-time fields aside) as long as every fix reaches the pipeline before
//! the raw samples have run a horizon past it; the process drains the raw samples before the
//! fixes on every wake-up, so a fix published before a raw sample is always seen with it, and
//! acquisition publishes a fix about `gnss.latency_s` after its time of validity (0.1 s
//! against a 1 s horizon by default). A fix later than that is counted by the navigator
//! (`gnss_dropped`).
//!
//! Everything that is published is derived from board time and message content: the UTC of
//! a solution comes from the last fix whose time the filter has passed, the NED origin is the
//! first published position.
//!
//! **Timelines.** A board reset (`RAW_STATUS_AFTER_RESET`) or board time going back by more
//! than [`RESTART_BACKWARD_US`] (acquisition restarted on another run, a replay started
//! again) starts a new navigator; counters carry on, the NED origin is kept, and the health
//! counts it as a filter reset.

use std::collections::VecDeque;

use ins_config::{Config, FilterMode};
use ins_messages::{
    EST_STATUS_GNSS_UPDATE_SEEN, EST_STATUS_LAST_GNSS_REJECTED, EstimatorHealth,
    FILTER_STATE_ALIGNING, FILTER_STATE_NAVIGATING, FILTER_STATE_RECOVERING, FILTER_STATE_WAITING,
    GNSS_VALID_UTC_DATE, GNSS_VALID_UTC_TIME, GnssFix, MAX_CHANNELS, MESSAGE_KIND_ESTIMATOR_HEALTH,
    MESSAGE_KIND_NAV_SOLUTION, MessageHeader, NAV_STATUS_ALIGNED, NAV_STATUS_DEAD_RECKONING,
    NAV_STATUS_DEGRADED, NAV_STATUS_GNSS_AIDED, NAV_STATUS_HEADING_VALID,
    NAV_STATUS_POSITION_VALID, NAV_STATUS_STANDSTILL, NAV_STATUS_TIME_LEARNING,
    NAV_STATUS_UTC_VALID, NavSolution, RAW_STATUS_AFTER_RESET, RAW_STATUS_TIME_MAPPING_VALID,
    RawImuSample,
};
use nalgebra::Vector3;
use thiserror::Error;

use crate::cascade::CascadeChannel;
use crate::earth::{ECCENTRICITY_SQ, SEMI_MAJOR_AXIS_M};
use crate::inputs::{FixReject, RawReject, SampleCheck, gnss_sample};
use crate::modes::{Estimator, secondary_config};
use crate::navigator::{
    GnssSample, Navigator, NavigatorConfig, NavigatorCounters, Solution, status,
};
use crate::setup::{cascade_channels, navigator_config};

/// Board time going back by more than this starts a new timeline, µs (smaller steps back are
/// the navigator's to count and drop).
pub const RESTART_BACKWARD_US: u64 = 1_000_000;
/// A fix more than this ahead of the newest raw sample is refused, µs: no receiver latency
/// explains it, so it belongs to another timeline or is corrupt.
pub const MAX_FIX_AHEAD_US: u64 = 60_000_000;
/// Fixes held for the merge at most; beyond, the oldest goes to the navigator at once.
const FIX_QUEUE: usize = 64;

/// Why the pipeline could not be set up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum PipelineError {
    /// The navigator refused the configuration (gate probability outside (0, 1)).
    #[error("the navigator refused the configuration (filter.gnss_gate_probability)")]
    NavigatorConfig,
}

/// `ESTIMATOR_MODE_*` of a filter mode.
pub fn estimator_mode_code(mode: FilterMode) -> u8 {
    match mode {
        FilterMode::Fixed => ins_messages::ESTIMATOR_MODE_FIXED,
        FilterMode::Offset => ins_messages::ESTIMATOR_MODE_OFFSET,
        FilterMode::OffsetAndSensitivity => ins_messages::ESTIMATOR_MODE_OFFSET_SENSITIVITY,
        FilterMode::Joint => ins_messages::ESTIMATOR_MODE_JOINT,
    }
}

/// What the pipeline refused or did on its own, since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PipelineCounters {
    /// Raw samples given.
    pub raw_received: u64,
    /// Raw samples that failed `validate()`.
    pub raw_invalid: u64,
    /// Raw samples without volts (no BOARD_INFO yet) or with an inertial channel unusable.
    pub raw_unusable: u64,
    /// Raw samples with an absurd board time.
    pub raw_bad_time: u64,
    /// Raw samples the navigator refused (time duplicate or backwards, first of a timeline).
    pub raw_refused: u64,
    /// Fixes given.
    pub fixes_received: u64,
    /// Fixes that failed `validate()`.
    pub fixes_invalid: u64,
    /// Fixes without `GNSS_VALID_BOARD_TIME`, dropped.
    pub fixes_without_board_time: u64,
    /// Fixes with neither position nor velocity, or an absurd board time.
    pub fixes_unusable: u64,
    /// Fixes more than [`MAX_FIX_AHEAD_US`] ahead of the raw samples.
    pub fixes_ahead: u64,
    /// New timelines started (board reset, time going back).
    pub timeline_restarts: u64,
    /// Solutions not published because they failed `validate()` (a filter fault).
    pub solutions_invalid: u64,
}

impl PipelineCounters {
    /// Inputs refused, all causes.
    pub fn rejected(&self) -> u64 {
        self.raw_invalid
            + self.raw_unusable
            + self.raw_bad_time
            + self.fixes_invalid
            + self.fixes_without_board_time
            + self.fixes_unusable
            + self.fixes_ahead
    }
}

/// A fix waiting for the merge, with what the solutions later take from it.
#[derive(Debug, Clone, Copy)]
struct PendingFix {
    board_time_us: u64,
    sample: GnssSample,
    utc_unix_ns: Option<i64>,
}

/// A fix the navigator took, kept until the filter has passed its time.
#[derive(Debug, Clone, Copy)]
struct PushedFix {
    board_time_us: u64,
    utc_unix_ns: Option<i64>,
}

/// The estimator: conversion, merge, navigator, and the messages it publishes.
#[derive(Debug)]
pub struct EstimatorPipeline {
    nav_config: NavigatorConfig,
    estimator: Estimator,
    check: SampleCheck,
    estimator_mode: u8,
    horizon_us: u64,
    pending: VecDeque<PendingFix>,
    pushed: VecDeque<PushedFix>,
    newest_raw_us: Option<u64>,
    last_raw_host_ns: u64,
    origin: Option<Origin>,
    /// (board time µs, UTC ns) of the last fix the filter has passed that had a UTC.
    utc_anchor: Option<(u64, i64)>,
    last_gnss_board_time_us: Option<u64>,
    last_status: Option<u32>,
    /// Navigator counters of earlier timelines.
    earlier: NavigatorCounters,
    counters: PipelineCounters,
}

impl EstimatorPipeline {
    /// For an installation, in its `filter.mode`.
    pub fn new(config: &Config) -> Result<Self, PipelineError> {
        Self::with_mode(config, config.filter().mode)
    }

    /// For an installation, in `mode` whatever its configuration says.
    pub fn with_mode(config: &Config, mode: FilterMode) -> Result<Self, PipelineError> {
        Self::with_channels(config, mode, &cascade_channels(config))
    }

    /// For an installation, in `mode`, with the primary filters' channels given (their
    /// initial values from a state file, say: `ins_estimator_daemon::state_file`).
    pub fn with_channels(
        config: &Config,
        mode: FilterMode,
        channels: &[CascadeChannel],
    ) -> Result<Self, PipelineError> {
        let nav_config = navigator_config(config);
        let estimator = Estimator::new(nav_config.clone(), channels, mode)
            .ok_or(PipelineError::NavigatorConfig)?;
        let horizon_us = (nav_config.fixed_delay_horizon_s * 1e6).max(0.0) as u64;
        Ok(Self {
            estimator,
            nav_config: secondary_config(nav_config, mode),
            check: SampleCheck::new(config.channels()),
            estimator_mode: estimator_mode_code(mode),
            horizon_us,
            pending: VecDeque::with_capacity(FIX_QUEUE),
            pushed: VecDeque::with_capacity(FIX_QUEUE * 2),
            newest_raw_us: None,
            last_raw_host_ns: 0,
            origin: None,
            utc_anchor: None,
            last_gnss_board_time_us: None,
            last_status: None,
            earlier: NavigatorCounters::default(),
            counters: PipelineCounters::default(),
        })
    }

    /// The estimator (primary and secondary filters).
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// Counters so far.
    pub fn counters(&self) -> &PipelineCounters {
        &self.counters
    }

    /// Navigator counters, summed over every timeline.
    pub fn navigator_counters(&self) -> NavigatorCounters {
        sum_counters(&self.earlier, &self.estimator.navigator().counters())
    }

    /// Takes a GNSS fix (any time order) for the merge. Refused (counted) if invalid, without
    /// board time, empty, or far ahead of the raw samples.
    pub fn push_fix(&mut self, fix: &GnssFix) -> Result<(), FixReject> {
        self.counters.fixes_received += 1;
        let sample = match gnss_sample(fix) {
            Ok(sample) => sample,
            Err(e) => {
                match e {
                    FixReject::Invalid(_) => self.counters.fixes_invalid += 1,
                    FixReject::NoBoardTime => self.counters.fixes_without_board_time += 1,
                    FixReject::BoardTime(_) | FixReject::Empty => {
                        self.counters.fixes_unusable += 1;
                    }
                }
                return Err(e);
            }
        };
        if let Some(newest) = self.newest_raw_us {
            if fix.board_time_us > newest.saturating_add(MAX_FIX_AHEAD_US) {
                self.counters.fixes_ahead += 1;
                return Err(FixReject::BoardTime(fix.board_time_us));
            }
        }
        if self.pending.len() >= FIX_QUEUE {
            if let Some(oldest) = self.pending.pop_front() {
                self.give_navigator(oldest);
            }
        }
        let utc_unix_ns = fix
            .header
            .has(GNSS_VALID_UTC_TIME | GNSS_VALID_UTC_DATE)
            .then_some(fix.utc_unix_ns);
        let at = self
            .pending
            .iter()
            .rposition(|p| p.board_time_us <= fix.board_time_us)
            .map_or(0, |i| i + 1);
        self.pending.insert(
            at,
            PendingFix {
                board_time_us: fix.board_time_us,
                sample,
                utc_unix_ns,
            },
        );
        Ok(())
    }

    /// Takes one raw sample: hands the navigator the fixes up to its time, then the sample,
    /// and returns the solution at it (complete but for `header.seq` and
    /// `header.publish_host_time_ns`), or `None` before alignment or when the sample was
    /// refused. No allocation.
    pub fn push_raw(&mut self, raw: &RawImuSample) -> Result<Option<NavSolution>, RawReject> {
        self.counters.raw_received += 1;
        let (time_s, saturated_mask) = match self.check.check(raw) {
            Ok(checked) => checked,
            Err(e) => {
                match e {
                    RawReject::Invalid(_) => self.counters.raw_invalid += 1,
                    RawReject::NoBoardInfo | RawReject::ChannelUnusable => {
                        self.counters.raw_unusable += 1;
                    }
                    RawReject::BoardTime(_) => self.counters.raw_bad_time += 1,
                }
                return Err(e);
            }
        };
        let t_us = raw.board_time_us;
        let went_back = self
            .newest_raw_us
            .is_some_and(|newest| t_us.saturating_add(RESTART_BACKWARD_US) < newest);
        if went_back || (raw.header.has(RAW_STATUS_AFTER_RESET) && self.newest_raw_us.is_some()) {
            self.new_timeline();
        }
        if self.newest_raw_us.is_none_or(|newest| t_us > newest) {
            self.newest_raw_us = Some(t_us);
        }
        while let Some(fix) = self.pending.front().copied() {
            if fix.board_time_us > t_us {
                break;
            }
            self.pending.pop_front();
            self.give_navigator(fix);
        }
        let n = usize::from(raw.channel_count).min(MAX_CHANNELS);
        let codes = raw.codes.get(..n).unwrap_or(&[]);
        self.estimator
            .push_wheel_codes(time_s, codes, raw.invalid_code_mask);
        let volts = raw.volts.get(..n).unwrap_or(&[]);
        if !self
            .estimator
            .push_sample(time_s, volts, None, saturated_mask)
        {
            self.counters.raw_refused += 1;
            return Ok(None);
        }
        self.last_raw_host_ns = raw.header.host_time_ns;
        self.mature_fixes(t_us.saturating_sub(self.horizon_us));
        let Some(solution) = self.estimator.current_solution() else {
            return Ok(None);
        };
        self.last_status = Some(solution.status);
        let nav = self.nav_solution(&solution, raw);
        if nav.validate().is_err() {
            self.counters.solutions_invalid += 1;
            return Ok(None);
        }
        Ok(Some(nav))
    }

    fn give_navigator(&mut self, fix: PendingFix) {
        let dropped = self.estimator.navigator().counters().gnss_dropped;
        self.estimator.push_gnss(fix.sample);
        if self.estimator.navigator().counters().gnss_dropped == dropped {
            if self.pushed.len() == self.pushed.capacity() {
                self.pushed.pop_front();
            }
            self.pushed.push_back(PushedFix {
                board_time_us: fix.board_time_us,
                utc_unix_ns: fix.utc_unix_ns,
            });
        }
    }

    /// Takes the fixes at or before `filter_us` (the filter has passed them) as the last GNSS
    /// update and the UTC anchor. Pushed fixes are in time order but for the rare one that
    /// overtook an earlier one; the scan stops at the first still ahead.
    fn mature_fixes(&mut self, filter_us: u64) {
        while let Some(fix) = self.pushed.front().copied() {
            if fix.board_time_us > filter_us {
                break;
            }
            self.pushed.pop_front();
            self.last_gnss_board_time_us = Some(fix.board_time_us);
            if let Some(utc) = fix.utc_unix_ns {
                self.utc_anchor = Some((fix.board_time_us, utc));
            }
        }
    }

    fn new_timeline(&mut self) {
        self.earlier = self.navigator_counters();
        // Cannot fail: the same configuration was accepted at start.
        if let Some(navigator) = Navigator::new(self.nav_config.clone()) {
            self.estimator.restart_timeline(navigator);
        }
        // Pending fixes stay: acquisition publishes a fix only after the samples up to its
        // time, so what is still pending belongs to the new timeline (drained with its first
        // samples).
        self.pushed.clear();
        self.newest_raw_us = None;
        self.utc_anchor = None;
        self.last_gnss_board_time_us = None;
        self.last_status = None;
        self.counters.timeline_restarts += 1;
    }

    fn nav_solution(&mut self, solution: &Solution, raw: &RawImuSample) -> NavSolution {
        let nav = &solution.nav;
        let origin = *self
            .origin
            .get_or_insert_with(|| Origin::new(nav.lat_rad, nav.lon_rad, nav.height_m));
        let (roll_rad, pitch_rad, yaw_rad) = nav.roll_pitch_yaw_rad();
        let q = nav.q_nav_from_body.quaternion();
        let utc_unix_ns = self.utc_anchor.and_then(|(anchor_us, utc_ns)| {
            let dt_us = i64::try_from(raw.board_time_us).ok()? - i64::try_from(anchor_us).ok()?;
            utc_ns.checked_add(dt_us.checked_mul(1000)?)
        });
        let mut status_bits = nav_status(solution.status);
        if utc_unix_ns.is_some() {
            status_bits |= NAV_STATUS_UTC_VALID;
        }
        // Its host time is the sample's: approximate until acquisition's mapping is locked.
        if !raw.header.has(RAW_STATUS_TIME_MAPPING_VALID) {
            status_bits |= NAV_STATUS_TIME_LEARNING;
        }
        let n = usize::from(raw.channel_count).min(MAX_CHANNELS);
        let mut offset_v = [0.0; MAX_CHANNELS];
        let mut offset_sigma_v = [0.0; MAX_CHANNELS];
        let mut dk = [0.0; MAX_CHANNELS];
        let mut dk_sigma = [0.0; MAX_CHANNELS];
        let (mut offset_observable, mut dk_observable) = (0_u16, 0_u16);
        for (i, offset) in self.check.offsets_v().iter().enumerate().take(n) {
            offset_v[i] = *offset;
        }
        for e in self.estimator.channel_estimates(solution) {
            if e.index >= n {
                continue;
            }
            offset_v[e.index] = e.offset.0;
            offset_sigma_v[e.index] = e.offset.1;
            dk[e.index] = e.sensitivity_drift.0;
            dk_sigma[e.index] = e.sensitivity_drift.1;
            offset_observable |= u16::from(e.offset_observable) << e.index;
            dk_observable |= u16::from(e.sensitivity_observable) << e.index;
        }
        let variance = |v: &Vector3<f64>| [v.x.max(0.0), v.y.max(0.0), v.z.max(0.0)];
        NavSolution {
            header: MessageHeader {
                host_time_ns: raw.header.host_time_ns,
                status: status_bits,
                ..MessageHeader::new(MESSAGE_KIND_NAV_SOLUTION)
            },
            board_time_us: raw.board_time_us,
            utc_unix_ns: utc_unix_ns.unwrap_or(0),
            lat_rad: nav.lat_rad,
            lon_rad: nav.lon_rad,
            height_m: nav.height_m,
            origin_lat_rad: origin.lat_rad,
            origin_lon_rad: origin.lon_rad,
            origin_height_m: origin.height_m,
            pos_ned_m: origin.ned_m(nav.lat_rad, nav.lon_rad, nav.height_m),
            vel_ned_mps: nav.vel_ned_mps.into(),
            q_nav_from_body: [q.w, q.i, q.j, q.k],
            roll_rad,
            pitch_rad,
            yaw_rad,
            angular_rate_body_radps: solution.rate_body_radps.into(),
            specific_force_body_mps2: solution.specific_force_body_mps2.into(),
            pos_ned_var_m2: variance(&solution.pos_var_ned_m2),
            vel_ned_var_m2ps2: variance(&solution.vel_var_ned_m2ps2),
            attitude_var_rad2: variance(&solution.att_var_rad2),
            offset_v,
            offset_sigma_v,
            sensitivity_drift_v_per_unit: dk,
            sensitivity_drift_sigma_v_per_unit: dk_sigma,
            dead_reckoning_s: solution.dead_reckoning_s.max(0.0),
            offset_observable_mask: offset_observable,
            sensitivity_observable_mask: dk_observable,
            channel_count: raw.channel_count,
            estimator_mode: self.estimator_mode,
            _reserved0: 0,
        }
    }

    /// The health message as of now (`header.host_time_ns`: validity of the last sample
    /// processed), with the process's timing figures passed in; `input_live`: raw samples are
    /// arriving (otherwise the filter state says waiting).
    pub fn health(&self, timing: &ProcessingTiming, input_live: bool) -> EstimatorHealth {
        let c = self.navigator_counters();
        let (pos_ratio, vel_ratio) = self.estimator.navigator().last_test_ratios();
        let mut status_bits = 0;
        if self.last_gnss_board_time_us.is_some() {
            status_bits |= EST_STATUS_GNSS_UPDATE_SEEN;
            if pos_ratio > 1.0 || vel_ratio > 1.0 {
                status_bits |= EST_STATUS_LAST_GNSS_REJECTED;
            }
        }
        let filter_state = match self.last_status {
            _ if !input_live => FILTER_STATE_WAITING,
            None if c.samples == 0 => FILTER_STATE_WAITING,
            None => FILTER_STATE_ALIGNING,
            Some(s) if s & status::RESET != 0 => FILTER_STATE_RECOVERING,
            Some(s) if s & status::HEADING_VALID != 0 => FILTER_STATE_NAVIGATING,
            Some(_) => FILTER_STATE_ALIGNING,
        };
        let finite_or_zero = |x: f64| if x.is_finite() { x.max(0.0) } else { 0.0 };
        EstimatorHealth {
            header: MessageHeader {
                host_time_ns: self.last_raw_host_ns,
                status: status_bits,
                ..MessageHeader::new(MESSAGE_KIND_ESTIMATOR_HEALTH)
            },
            samples_processed: c.samples,
            gnss_fixes: self.counters.fixes_received,
            updates_accepted: c.gnss_position_accepted
                + c.gnss_velocity_accepted
                + c.constraint_updates
                + c.zero_velocity_updates
                + c.zero_rate_updates
                + c.odometer_updates,
            updates_rejected: c.gnss_position_rejected
                + c.gnss_velocity_rejected
                + c.zero_velocity_rejected
                + c.odometer_rejected,
            // A new timeline restarts the filter: a reset too.
            filter_resets: c.filter_resets + self.counters.timeline_restarts,
            nan_guard_trips: c.nan_guard_trips,
            covariance_repairs: c.covariance_repairs,
            time_gaps: c.time_gaps,
            time_duplicates: c.time_duplicates,
            time_backwards: c.time_backwards,
            last_gnss_board_time_us: self.last_gnss_board_time_us.unwrap_or(0),
            processing_last_ns: timing.processing_last_ns,
            processing_max_ns: timing.processing_max_ns,
            latency_last_ns: timing.latency_last_ns,
            last_gnss_pos_test_ratio: finite_or_zero(pos_ratio),
            last_gnss_vel_test_ratio: finite_or_zero(vel_ratio),
            filter_state,
            estimator_mode: self.estimator_mode,
            _reserved0: 0,
            _reserved1: 0,
        }
    }
}

/// Timing figures the process measures (host clock, not part of the deterministic output).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProcessingTiming {
    /// Processing time of the last raw sample, ns.
    pub processing_last_ns: u64,
    /// Largest processing time of a raw sample since start, ns.
    pub processing_max_ns: u64,
    /// Last solution's publish time minus its time of validity, ns.
    pub latency_last_ns: u64,
}

impl ProcessingTiming {
    /// Records one sample's processing time, ns.
    pub fn record_processing(&mut self, ns: u64) {
        self.processing_last_ns = ns;
        self.processing_max_ns = self.processing_max_ns.max(ns);
    }
}

/// Navigator status bits to `NAV_STATUS_*`: the navigator's reset and saturation bits show as
/// degraded, roll unlevelled (reduced set) has no bit of its own.
fn nav_status(bits: u32) -> u32 {
    [
        (status::ALIGNED, NAV_STATUS_ALIGNED),
        (status::HEADING_VALID, NAV_STATUS_HEADING_VALID),
        (status::POSITION_VALID, NAV_STATUS_POSITION_VALID),
        (status::GNSS_AIDED, NAV_STATUS_GNSS_AIDED),
        (status::DEAD_RECKONING, NAV_STATUS_DEAD_RECKONING),
        (status::DEGRADED, NAV_STATUS_DEGRADED),
        (status::RESET, NAV_STATUS_DEGRADED),
        (status::SATURATED, NAV_STATUS_DEGRADED),
        (status::STANDSTILL, NAV_STATUS_STANDSTILL),
    ]
    .iter()
    .filter(|(from, _)| bits & from != 0)
    .fold(0, |out, (_, to)| out | to)
}

fn sum_counters(a: &NavigatorCounters, b: &NavigatorCounters) -> NavigatorCounters {
    NavigatorCounters {
        samples: a.samples + b.samples,
        gnss_fixes: a.gnss_fixes + b.gnss_fixes,
        gnss_position_accepted: a.gnss_position_accepted + b.gnss_position_accepted,
        gnss_position_rejected: a.gnss_position_rejected + b.gnss_position_rejected,
        gnss_velocity_accepted: a.gnss_velocity_accepted + b.gnss_velocity_accepted,
        gnss_velocity_rejected: a.gnss_velocity_rejected + b.gnss_velocity_rejected,
        gnss_dropped: a.gnss_dropped + b.gnss_dropped,
        constraint_updates: a.constraint_updates + b.constraint_updates,
        zero_velocity_updates: a.zero_velocity_updates + b.zero_velocity_updates,
        zero_velocity_rejected: a.zero_velocity_rejected + b.zero_velocity_rejected,
        zero_rate_updates: a.zero_rate_updates + b.zero_rate_updates,
        gnss_noise_adaptations: a.gnss_noise_adaptations + b.gnss_noise_adaptations,
        odometer_updates: a.odometer_updates + b.odometer_updates,
        odometer_rejected: a.odometer_rejected + b.odometer_rejected,
        odometer_dropped: a.odometer_dropped + b.odometer_dropped,
        singular_updates: a.singular_updates + b.singular_updates,
        filter_resets: a.filter_resets + b.filter_resets,
        nan_guard_trips: a.nan_guard_trips + b.nan_guard_trips,
        covariance_repairs: a.covariance_repairs + b.covariance_repairs,
        time_gaps: a.time_gaps + b.time_gaps,
        time_duplicates: a.time_duplicates + b.time_duplicates,
        time_backwards: a.time_backwards + b.time_backwards,
        invalid_samples: a.invalid_samples + b.invalid_samples,
        saturated_samples: a.saturated_samples + b.saturated_samples,
        queue_overflows: a.queue_overflows + b.queue_overflows,
        gnss_recoveries: a.gnss_recoveries + b.gnss_recoveries,
        realignments: a.realignments + b.realignments,
        covariance_inflations: a.covariance_inflations + b.covariance_inflations,
    }
}

/// The local NED frame's origin, WGS-84.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Origin {
    lat_rad: f64,
    lon_rad: f64,
    height_m: f64,
    ecef_m: Vector3<f64>,
}

impl Origin {
    fn new(lat_rad: f64, lon_rad: f64, height_m: f64) -> Self {
        Self {
            lat_rad,
            lon_rad,
            height_m,
            ecef_m: ecef_m(lat_rad, lon_rad, height_m),
        }
    }

    /// Position north, east, down of the origin, m: the ECEF difference turned into the
    /// origin's NED frame (exact, unlike a flat-Earth scaling of the angle differences).
    fn ned_m(&self, lat_rad: f64, lon_rad: f64, height_m: f64) -> [f64; 3] {
        let d = ecef_m(lat_rad, lon_rad, height_m) - self.ecef_m;
        let (sl, cl) = self.lat_rad.sin_cos();
        let (so, co) = self.lon_rad.sin_cos();
        [
            -sl * co * d.x - sl * so * d.y + cl * d.z,
            -so * d.x + co * d.y,
            -cl * co * d.x - cl * so * d.y - sl * d.z,
        ]
    }
}

/// WGS-84 geodetic to ECEF, m (Groves eq. 2.112).
fn ecef_m(lat_rad: f64, lon_rad: f64, height_m: f64) -> Vector3<f64> {
    let (sl, cl) = lat_rad.sin_cos();
    let (so, co) = lon_rad.sin_cos();
    let r_e = SEMI_MAJOR_AXIS_M / (1.0 - ECCENTRICITY_SQ * sl * sl).sqrt();
    Vector3::new(
        (r_e + height_m) * cl * co,
        (r_e + height_m) * cl * so,
        (r_e * (1.0 - ECCENTRICITY_SQ) + height_m) * sl,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ned_of_the_origin_is_zero_and_north_is_north() {
        let o = Origin::new(0.8, 0.2, 100.0);
        let at = o.ned_m(0.8, 0.2, 100.0);
        assert!(at.iter().all(|x| x.abs() < 1e-9), "{at:?}");
        let north = o.ned_m(0.8 + 1e-5, 0.2, 100.0);
        assert!(north[0] > 63.0 && north[0] < 64.0, "{north:?}");
        assert!(north[1].abs() < 1e-6 && north[2].abs() < 0.01, "{north:?}");
        let up = o.ned_m(0.8, 0.2, 110.0);
        assert!((up[2] + 10.0).abs() < 1e-6, "{up:?}");
        let east = o.ned_m(0.8, 0.2 + 1e-5, 100.0);
        assert!(east[1] > 0.0 && east[0].abs() < 1e-3, "{east:?}");
    }

    #[test]
    fn status_bits_map_reset_and_saturation_to_degraded() {
        assert_eq!(nav_status(status::RESET), NAV_STATUS_DEGRADED);
        assert_eq!(nav_status(status::SATURATED), NAV_STATUS_DEGRADED);
        assert_eq!(nav_status(status::ROLL_UNLEVELLED), 0);
        assert_eq!(
            nav_status(status::ALIGNED | status::GNSS_AIDED | status::STANDSTILL),
            NAV_STATUS_ALIGNED | NAV_STATUS_GNSS_AIDED | NAV_STATUS_STANDSTILL
        );
    }
}
