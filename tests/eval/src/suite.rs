//! The robustness suite: simulated drives over a grid of profiles (sensor grade, turn-on bias
//! size, GNSS error profile, receiver with or without velocity, start at rest or driving,
//! with the installation's configuration or the estimator's defaults, the configuration in the
//! joint mode, with a wheel-pulse odometer), several seeds each,
//! and per profile the median and the worst of the figures that say whether the estimator can
//! be trusted: aided horizontal RMS, per-outage maximum, heading RMS, position NEES, time to
//! align, resets and frozen epochs. The worst case is the figure to improve.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Context as _;
use ins_config::{Config, FilterMode};
use ins_sim::realism::GnssProfile;
use ins_sim::scenario::Scenario;

use crate::drive::{Drive, DriveSpec, simulate};
use crate::kfgins::KfginsConfig;
use crate::metrics::{self, EpochError, FrozenCounter};

/// The paper's sensor set (ADXL05 + Gyrostar, 16 Hz).
const PAPER: &str = include_str!("../../../deploy/config/paper-adxl05-gyrostar-16hz.toml");
/// A six-axis analog MEMS IMU at 200 Hz.
const MEMS: &str = include_str!("../../../deploy/config/mems-imu6-200hz.toml");
/// Issue 12's consumer MEMS IMU at 100 Hz.
const CONSUMER: &str = include_str!("../../../deploy/config/consumer-mems-imu6-100hz.toml");

/// The sensors of a profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grade {
    /// `deploy/config/paper-adxl05-gyrostar-16hz.toml`.
    Paper,
    /// `deploy/config/mems-imu6-200hz.toml`.
    Mems,
    /// `deploy/config/consumer-mems-imu6-100hz.toml`.
    Consumer,
}

/// Distance per pulse of the odometer profiles, m: an ABS ring of 48 teeth on a 1.9 m tyre,
/// both rear wheels' pulses counted (0.02 m).
pub const ODOMETER_METRES_PER_PULSE: f64 = 0.02;

impl Grade {
    /// The installation; with `odometer_lever_arm_body_m`, with a wheel-pulse channel after the
    /// others counting the rear axle's pulses, measured there.
    fn config(self, odometer_lever_arm_body_m: Option<[f64; 3]>) -> anyhow::Result<Config> {
        let text = match self {
            Self::Paper => PAPER,
            Self::Mems => MEMS,
            Self::Consumer => CONSUMER,
        };
        let config = Config::from_toml_str(text)
            .map_err(|e| anyhow::anyhow!("{self:?} configuration: {e}"))?;
        let Some([x, y, z]) = odometer_lever_arm_body_m else {
            return Ok(config);
        };
        let n = config.board().channels;
        let text =
            text.replacen(
                &format!("channels = {n}"),
                &format!("channels = {}", n + 1),
                1,
            )
            .replacen(
                "[filter]",
                &format!("[filter]\nodometer_lever_arm_body_m = [{x}, {y}, {z}]"),
                1,
            ) + &format!(
                "\n[[channel]]\nindex = {n}\nkind = \"wheel-pulse\"\nmetres_per_pulse = \
                 {ODOMETER_METRES_PER_PULSE}\n"
            );
        Config::from_toml_str(&text)
            .map_err(|e| anyhow::anyhow!("{self:?} configuration with an odometer: {e}"))
    }

    fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Mems => "mems6",
            Self::Consumer => "consumer",
        }
    }
}

/// The receiver's errors of a profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Receiver {
    /// The scenario's own (the hard drives: correlated errors and random multipath).
    Scenario,
    /// White errors only, 1.5 m horizontal, 3 m vertical.
    White,
    /// Gauss–Markov errors (1.5 m, 3 m, 60 s) with a tenth of white noise.
    Correlated,
    /// Correlated errors and a multipath jump of 10 to 50 m a minute on average.
    Multipath,
}

/// One profile of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Built-in scenario.
    pub scenario: &'static str,
    /// Sensors.
    pub grade: Grade,
    /// Turn-on biases as a multiple of the estimator's default bias sigmas (magnitudes
    /// uniform in 0.5 to 1.5 times that, random signs); `None`: the scenario's.
    pub bias_factor: Option<f64>,
    /// GNSS error profile.
    pub receiver: Receiver,
    /// Whether the receiver reports velocity.
    pub velocity: bool,
    /// Whether the estimator gets the installation's configuration (else its defaults, as
    /// `ins-eval kfgins` without `--config`).
    pub configured: bool,
    /// With the installation's configuration, the mode instead of its `filter.mode`.
    pub mode: Option<FilterMode>,
    /// A wheel-pulse odometer on the rear axle (configured profiles only).
    pub odometer: bool,
}

impl Profile {
    /// The grid's centre: the hard drive from rest with the six-axis MEMS IMU, the scenario's
    /// receiver with velocity, the installation's configuration and mode, no odometer.
    pub fn hard_rest_mems6() -> Self {
        Self {
            scenario: "hard-rest",
            grade: Grade::Mems,
            bias_factor: None,
            receiver: Receiver::Scenario,
            velocity: true,
            configured: true,
            mode: None,
            odometer: false,
        }
    }

    /// A short name for the table.
    pub fn name(&self) -> String {
        let bias = self
            .bias_factor
            .map_or(String::new(), |f| format!(" bias×{f}"));
        let receiver = match self.receiver {
            Receiver::Scenario => "",
            Receiver::White => " white",
            Receiver::Correlated => " correlated",
            Receiver::Multipath => " multipath",
        };
        format!(
            "{} {}{bias}{receiver}{}{}{}{}",
            self.scenario,
            self.grade.name(),
            if self.velocity { "" } else { " pos-only" },
            if self.odometer { " odo" } else { "" },
            self.mode
                .map_or(String::new(), |m| format!(" {}", m.name())),
            if self.configured { "" } else { " defaults" },
        )
    }

    /// The drive of `seed`, `duration_s` long (default: the scenario's).
    pub fn spec(&self, seed: u64, duration_s: Option<f64>) -> anyhow::Result<DriveSpec> {
        let mut scenario = Scenario::builtin(self.scenario)
            .with_context(|| format!("no built-in scenario {}", self.scenario))?;
        let gnss = &mut scenario.realism.gnss;
        match self.receiver {
            Receiver::Scenario => {}
            Receiver::White => *gnss = GnssProfile::white(1.5, 3.0),
            Receiver::Correlated => *gnss = GnssProfile::correlated(1.5, 3.0, 60.0),
            Receiver::Multipath => {
                *gnss = GnssProfile {
                    multipath_per_hour: 60.0,
                    ..GnssProfile::correlated(1.5, 3.0, 60.0)
                };
            }
        }
        // The white-only scenario of issue 12 keeps its own receiver unless asked otherwise.
        gnss.velocity = gnss.velocity && self.velocity;
        if let Some(f) = self.bias_factor {
            let defaults = KfginsConfig::default();
            let (g, a) = (
                defaults.gyro_figures().offset_sigma,
                defaults.accel_figures().offset_sigma,
            );
            let imu = &mut scenario.realism.imu;
            imu.gyro_turn_on_bias_radps = [0.5 * f * g, 1.5 * f * g];
            imu.accel_turn_on_bias_mps2 = [0.5 * f * a, 1.5 * f * a];
        }
        let duration_s = duration_s.unwrap_or(scenario.duration_s);
        // The odometer measures at the rear axle's centre: the IMU's lever arm from there,
        // reversed (the installations say the IMU is not turned).
        let odometer_lever_arm = self
            .odometer
            .then(|| scenario.realism.vehicle.imu_lever_arm_vehicle_m.map(|x| -x));
        Ok(DriveSpec {
            scenario,
            config: self.grade.config(odometer_lever_arm)?,
            duration_s,
            seed,
        })
    }
}

/// The default grid: variations one at a time around the hard drive with the six-axis MEMS
/// IMU, the consumer IMU on issue 12's drive, and the paper's sensor set.
pub fn default_grid() -> Vec<Profile> {
    let base = Profile::hard_rest_mems6();
    let consumer = Profile {
        scenario: "consumer-drive",
        grade: Grade::Consumer,
        velocity: false,
        ..base.clone()
    };
    let with = |f: &dyn Fn(&mut Profile)| {
        let mut p = base.clone();
        f(&mut p);
        p
    };
    vec![
        consumer.clone(),
        Profile {
            configured: false,
            ..consumer
        },
        base.clone(),
        with(&|p| p.configured = false),
        with(&|p| p.grade = Grade::Paper),
        with(&|p| p.grade = Grade::Consumer),
        with(&|p| {
            p.grade = Grade::Consumer;
            p.configured = false;
        }),
        with(&|p| p.scenario = "hard-moving"),
        with(&|p| {
            p.scenario = "hard-moving";
            p.configured = false;
        }),
        with(&|p| p.receiver = Receiver::White),
        with(&|p| p.receiver = Receiver::Correlated),
        with(&|p| p.receiver = Receiver::Multipath),
        with(&|p| p.velocity = false),
        with(&|p| p.bias_factor = Some(0.1)),
        with(&|p| p.bias_factor = Some(3.0)),
        with(&|p| {
            p.bias_factor = Some(3.0);
            p.configured = false;
        }),
        with(&|p| p.mode = Some(FilterMode::Joint)),
        with(&|p| p.odometer = true),
        with(&|p| {
            p.odometer = true;
            p.mode = Some(FilterMode::Joint);
        }),
        with(&|p| {
            p.odometer = true;
            p.velocity = false;
        }),
        with(&|p| {
            p.odometer = true;
            p.grade = Grade::Paper;
        }),
    ]
}

/// Figures of one drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// RMS horizontal error while GNSS-aided (a fix fused within 2 s), m.
    pub aided_rms_m: f64,
    /// Outages of the drive (GNSS gaps, `Drive::outages`).
    pub outages: usize,
    /// Largest horizontal error within any outage, m (NaN: none).
    pub outage_max_m: f64,
    /// Longest time from an outage's end to the first fix used (fused, or reset to) after it, s
    /// ([`metrics::Summary::outage_recovery_s`]; 0 without outages).
    pub recovery_s: f64,
    /// RMS heading error, degrees.
    pub heading_rms_deg: f64,
    /// Mean position NEES (3 is consistent).
    pub nees_position: f64,
    /// Time of the first solution with a heading, s (infinite: never).
    pub align_s: f64,
    /// Filter resets.
    pub resets: u64,
    /// Frozen epochs ([`FrozenCounter`]).
    pub frozen: u64,
}

/// Runs one drive of `profile`.
pub fn run_one(profile: &Profile, seed: u64, duration_s: Option<f64>) -> anyhow::Result<Outcome> {
    let spec = profile.spec(seed, duration_s)?;
    let drive = simulate(&spec)?;
    let config = &spec.config;
    // With the installation's configuration on the channels' volts, or as `ins-eval kfgins`
    // makes it without `--config` and `--mode`, on the samples in physical units.
    let mut estimator = if profile.configured {
        ins_estimator::setup::estimator(config, profile.mode.unwrap_or(config.filter().mode))
            .context("the GNSS gate probability must be in (0, 1)")?
    } else {
        KfginsConfig::default().estimator(crate::kfgins::DEFAULT_MODE)?
    };
    let mut errors = Vec::with_capacity(drive.imu.len());
    let mut frozen = FrozenCounter::default();
    let each = |k, solution: ins_estimator::navigator::Solution, _: &_| {
        record(&drive, k, &solution, &mut errors, &mut frozen);
    };
    if profile.configured {
        metrics::replay(&mut estimator, &drive, each);
    } else {
        metrics::replay_physical(&mut estimator, &drive, each);
    }
    let summary = metrics::summarise(&errors, &drive.outages);
    Ok(Outcome {
        outages: drive.outages.len(),
        aided_rms_m: summary.horizontal_rms_aided_m,
        outage_max_m: summary
            .outage_max_m
            .iter()
            .copied()
            .fold(f64::NAN, f64::max),
        recovery_s: summary
            .outage_recovery_s
            .iter()
            .copied()
            .fold(0.0, f64::max),
        heading_rms_deg: summary.heading_rms_rad.to_degrees(),
        nees_position: summary.nees_mean[0],
        align_s: summary.aligned_at_s.unwrap_or(f64::INFINITY),
        resets: estimator.navigator().counters().filter_resets,
        frozen: frozen.frozen,
    })
}

fn record(
    drive: &Drive,
    k: usize,
    solution: &ins_estimator::navigator::Solution,
    errors: &mut Vec<EpochError>,
    frozen: &mut FrozenCounter,
) {
    let truth = &drive.truth[k];
    let [vn, ve, vd] = truth.vel_ned_mps;
    frozen.add(solution, (vn * vn + ve * ve + vd * vd).sqrt());
    errors.push(metrics::epoch_error(
        solution,
        &metrics::truth_nav(truth),
        &drive.sensor_truth[k],
    ));
}

/// Every profile's seeds, run on `threads` threads (jobs taken in order), with `progress`
/// called after each drive; `outcomes[i]` holds profile i's seeds in order.
pub fn run(
    profiles: &[Profile],
    seeds: std::ops::Range<u64>,
    duration_s: Option<f64>,
    threads: usize,
    progress: impl Fn() + Sync,
) -> anyhow::Result<Vec<Vec<Outcome>>> {
    let jobs: Vec<(usize, u64)> = (0..profiles.len())
        .flat_map(|p| seeds.clone().map(move |s| (p, s)))
        .collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<anyhow::Result<Outcome>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for i in 0..threads.max(1) {
            let (jobs, next, results, progress) = (&jobs, &next, &results, &progress);
            let worker = move || {
                loop {
                    let j = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&(p, seed)) = jobs.get(j) else {
                        return;
                    };
                    let outcome = run_one(&profiles[p], seed, duration_s)
                        .with_context(|| format!("{} seed {seed}", profiles[p].name()));
                    if let Ok(mut r) = results.lock() {
                        r[j] = Some(outcome);
                    }
                    progress();
                }
            };
            if let Err(e) = std::thread::Builder::new()
                .name(format!("suite-{i}"))
                .spawn_scoped(scope, worker)
            {
                eprintln!("ins-eval suite: cannot start a worker thread: {e}");
            }
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a suite worker panicked"))?;
    let mut out: Vec<Vec<Outcome>> = vec![Vec::new(); profiles.len()];
    for ((p, _), r) in jobs.iter().zip(results) {
        let outcome = r.context("a drive was not run")??;
        out[*p].push(outcome);
    }
    Ok(out)
}

/// Median and largest of finite values (NaN, NaN if none; a non-finite value makes the worst
/// infinite: a drive that never aligned or diverged).
pub fn median_and_worst(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let mut v: Vec<f64> = values
        .into_iter()
        .map(|x| if x.is_nan() { f64::INFINITY } else { x })
        .collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (median, v[n - 1])
}

/// `median / worst` of a figure over `runs` (∞: a drive never aligned or diverged).
fn cell_of(runs: &[Outcome], f: &dyn Fn(&Outcome) -> f64, digits: usize) -> String {
    let (median, worst) = median_and_worst(runs.iter().map(f));
    let show = |x: f64| {
        if x.is_finite() {
            format!("{x:.digits$}")
        } else if x.is_nan() {
            "–".to_owned()
        } else {
            "∞".to_owned()
        }
    };
    format!("{} / {}", show(median), show(worst))
}

/// The suite's table in markdown: one row per profile, each figure as `median / worst`.
pub fn table(profiles: &[Profile], outcomes: &[Vec<Outcome>]) -> String {
    let mut out = String::from(
        "| profile | seeds | aided hor. RMS, m | outage max, m | recovery, s | heading RMS, ° | \
         pos. NEES | align, s | resets | frozen |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (profile, runs) in profiles.iter().zip(outcomes) {
        let with_outages: Vec<Outcome> = runs.iter().filter(|o| o.outages > 0).copied().collect();
        let outage_cell = |f: &dyn Fn(&Outcome) -> f64, digits: usize| {
            if with_outages.is_empty() {
                "no outage".to_owned()
            } else {
                cell_of(&with_outages, f, digits)
            }
        };
        let cell = |f: &dyn Fn(&Outcome) -> f64, digits: usize| cell_of(runs, f, digits);
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            profile.name(),
            runs.len(),
            cell(&|o| o.aided_rms_m, 2),
            outage_cell(&|o| o.outage_max_m, 1),
            outage_cell(&|o| o.recovery_s, 1),
            cell(&|o| o.heading_rms_deg, 2),
            cell(&|o| o.nees_position, 1),
            cell(&|o| o.align_s, 1),
            cell(&|o| o.resets as f64, 0),
            cell(&|o| o.frozen as f64, 0),
        ));
    }
    out
}

/// Longest time from an outage's end to the first fix used after it that issue 12 allows: the
/// third fix at 1 Hz (the first comes at the outage's end), s.
pub const RECOVERY_LIMIT_S: f64 = 2.5;

/// How much worse the aided RMS may be without a configuration than with it (per seed).
pub const DEFAULTS_RATIO_LIMIT: f64 = 1.5;

/// What fails issue 12's criteria, one line per profile and criterion (empty: all hold): every
/// seed aligns, none freezes, every outage is recovered within [`RECOVERY_LIMIT_S`], and a
/// profile without configuration has, seed by seed, an aided RMS within
/// [`DEFAULTS_RATIO_LIMIT`] of the same profile configured (when that profile is in the grid).
pub fn failures(profiles: &[Profile], outcomes: &[Vec<Outcome>]) -> Vec<String> {
    let mut out = Vec::new();
    for (profile, runs) in profiles.iter().zip(outcomes) {
        let name = profile.name();
        let worst = |f: &dyn Fn(&Outcome) -> f64| median_and_worst(runs.iter().map(f)).1;
        if worst(&|o| o.align_s).is_infinite() {
            out.push(format!("{name}: a seed never aligned"));
        }
        if worst(&|o| o.frozen as f64) > 0.0 {
            out.push(format!("{name}: frozen epochs"));
        }
        let recovery = worst(&|o| o.recovery_s);
        if recovery > RECOVERY_LIMIT_S {
            out.push(format!(
                "{name}: an outage recovered after {recovery:.1} s (limit {RECOVERY_LIMIT_S} s)"
            ));
        }
        if profile.configured {
            continue;
        }
        let configured = Profile {
            configured: true,
            ..profile.clone()
        };
        let Some(k) = profiles.iter().position(|p| *p == configured) else {
            continue;
        };
        let ratio = median_and_worst(
            runs.iter()
                .zip(&outcomes[k])
                .map(|(d, c)| d.aided_rms_m / c.aided_rms_m),
        )
        .1;
        if ratio > DEFAULTS_RATIO_LIMIT {
            out.push(format!(
                "{name}: aided RMS {ratio:.2}x the configured run's (limit {DEFAULTS_RATIO_LIMIT}x)"
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_worst_of_runs() {
        assert_eq!(median_and_worst([3.0, 1.0, 2.0]), (2.0, 3.0));
        assert_eq!(median_and_worst([4.0, 1.0, 2.0, 3.0]), (2.5, 4.0));
        // A drive that never aligned is the worst one.
        assert_eq!(median_and_worst([1.0, f64::INFINITY, 2.0]).1, f64::INFINITY);
        assert_eq!(median_and_worst([1.0, f64::NAN]).1, f64::INFINITY);
        assert!(median_and_worst([]).0.is_nan());
    }

    fn outcome(aided_rms_m: f64) -> Outcome {
        Outcome {
            aided_rms_m,
            outages: 2,
            outage_max_m: 20.0,
            recovery_s: 1.0,
            heading_rms_deg: 1.0,
            nees_position: 3.0,
            align_s: 30.0,
            resets: 0,
            frozen: 0,
        }
    }

    #[test]
    fn failures_name_each_criterion() {
        let configured = default_grid()[0].clone();
        assert!(configured.configured);
        let defaults = Profile {
            configured: false,
            ..configured.clone()
        };
        let profiles = [configured, defaults];
        let good = vec![
            vec![outcome(2.0), outcome(3.0)],
            vec![outcome(2.9), outcome(4.4)],
        ];
        assert!(failures(&profiles, &good).is_empty());

        let mut bad = good.clone();
        bad[0][1].frozen = 3;
        bad[0][0].align_s = f64::INFINITY;
        bad[1][0].recovery_s = 4.0;
        // 3.1 m against 2 m configured on the same seed: 1.55x.
        bad[1][0].aided_rms_m = 3.1;
        let found = failures(&profiles, &bad);
        assert_eq!(found.len(), 4, "{found:?}");
        for what in ["never aligned", "frozen", "recovered after 4.0 s", "1.55x"] {
            assert!(found.iter().any(|f| f.contains(what)), "{what}: {found:?}");
        }
    }

    #[test]
    fn the_grid_covers_what_it_must() {
        let grid = default_grid();
        for grade in [Grade::Paper, Grade::Mems, Grade::Consumer] {
            assert!(grid.iter().any(|p| p.grade == grade));
            grade.config(None).unwrap();
            // With the odometer: one channel more, counting wheel pulses, measured at the arm.
            let odo = grade.config(Some([-1.2, -0.3, 1.3])).unwrap();
            let plain = grade.config(None).unwrap();
            assert_eq!(odo.channels().len(), plain.channels().len() + 1);
            let odometer = ins_estimator::setup::odometer_config(&odo).unwrap();
            assert_eq!(odometer.channel_index, plain.channels().len());
            assert_eq!(odometer.lever_arm_body_m.x, -1.2);
            assert!(ins_estimator::setup::odometer_config(&plain).is_none());
        }
        assert!(grid.iter().any(|p| p.odometer && p.configured));
        assert!(grid.iter().any(|p| p.mode == Some(FilterMode::Joint)));
        assert!(grid.iter().any(|p| !p.configured) && grid.iter().any(|p| p.configured));
        assert!(grid.iter().any(|p| !p.velocity) && grid.iter().any(|p| p.velocity));
        assert!(grid.iter().any(|p| p.scenario == "hard-moving"));
        for r in [Receiver::White, Receiver::Correlated, Receiver::Multipath] {
            assert!(grid.iter().any(|p| p.receiver == r));
        }
        let mut names: Vec<String> = grid.iter().map(Profile::name).collect();
        names.sort();
        names.dedup();
        assert_eq!(
            names.len(),
            grid.len(),
            "names must tell the profiles apart"
        );
        for p in &grid {
            p.spec(1, Some(10.0)).unwrap();
        }
    }
}
