//! The paper's primary-filter experiments (`ins_eval::paper`) at reduced length, over a few
//! seeds: the drift at rest dominates the noise, the primary filter's corrected signal is far
//! better than the nominal calibration's with the right mean, the truth stays inside the
//! filter's ±2σ, and `dk` is unobservable with a constant reference and observable with an
//! alternating one.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ins_eval::paper::{self, ChannelRun, Experiment, PaperOptions, Summary};

const DURATION_S: f64 = 1_500.0;
const SEEDS: [u64; 3] = [1, 2, 3];
/// The fraction of windows the truth must be inside ±2σ (95 % for a consistent filter; the
/// windows are strongly correlated, so one run's fraction scatters).
const MIN_INSIDE_2SIGMA: f64 = 0.8;

fn options(seed: u64) -> PaperOptions {
    PaperOptions {
        seed,
        duration_s: DURATION_S,
        ..PaperOptions::default()
    }
}

fn run(experiment: Experiment, seed: u64) -> (ChannelRun, Summary) {
    let outcome = paper::run(experiment, &options(seed)).unwrap();
    (outcome.runs[0].clone(), outcome.summaries[0].clone())
}

/// Mean of `a − b`.
fn mean_difference(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    a.iter().zip(b).map(|(x, y)| x - y).sum::<f64>() / n as f64
}

#[test]
fn at_rest_the_offsets_drift_far_beyond_the_noise() {
    let outcome = paper::run(Experiment::DriftAtRest, &options(1)).unwrap();
    assert_eq!(outcome.runs.len(), 4);
    for run in &outcome.runs {
        // One window mean's noise, display unit: white noise of the 16 samples averaged.
        let config = paper::paper_config().unwrap();
        let channel = config
            .channels()
            .iter()
            .find(|c| c.name.as_deref() == Some(run.name.as_str()))
            .unwrap();
        let (ins_config::ChannelRole::Gyro(c) | ins_config::ChannelRole::Accelerometer(c)) =
            &channel.role
        else {
            panic!("{} is not inertial", run.name);
        };
        let noise = c.white_noise_sigma_v(16.0) / 4.0 / c.sensitivity_v_per_si / run.unit_si();
        assert!(
            run.raw_drift() > 10.0 * noise,
            "{}: drift {} {} against noise {}",
            run.name,
            run.raw_drift(),
            run.unit(),
            noise
        );
        assert_eq!(run.t_s.len(), DURATION_S as usize);
        assert!(run.corrected_si.is_empty(), "no filter at rest");
    }
}

#[test]
fn a_constant_rate_corrects_the_signal_but_cannot_separate_b_and_dk() {
    for seed in SEEDS {
        let (run, s) = run(Experiment::GyroConstantRate, seed);
        assert!(
            s.corrected_rms < s.raw_rms / 5.0,
            "seed {seed}: corrected {} raw {}",
            s.corrected_rms,
            s.raw_rms
        );
        // The corrected mean is right (within 0.02 °/s, the raw one is off by degrees).
        let bias_dps = mean_difference(&run.corrected_si, &run.input_si).to_degrees();
        assert!(
            bias_dps.abs() < 0.02,
            "seed {seed}: mean error {bias_dps} °/s"
        );
        assert!(
            s.offset_inside_2sigma >= MIN_INSIDE_2SIGMA,
            "seed {seed}: {s:?}"
        );
        assert!(
            s.dk_inside_2sigma >= MIN_INSIDE_2SIGMA,
            "seed {seed}: {s:?}"
        );
        // Only b + dk·x_ref is known: b and dk fully anti-correlated, σ_dk still its prior's.
        assert!(s.final_correlation < -0.95, "seed {seed}: {s:?}");
        assert!(s.dk_sigma_ratio > 0.8, "seed {seed}: {s:?}");
        assert_eq!(s.observable.map(|o| o.1), Some(false), "seed {seed}");
    }
}

#[test]
fn an_alternating_rate_makes_dk_observable() {
    for seed in SEEDS {
        let (run, s) = run(Experiment::GyroAlternatingRate, seed);
        assert!(
            s.corrected_rms < s.raw_rms / 5.0,
            "seed {seed}: corrected {} raw {}",
            s.corrected_rms,
            s.raw_rms
        );
        assert_eq!(s.observable, Some((true, true)), "seed {seed}");
        assert!(s.dk_sigma_ratio < 0.3, "seed {seed}: {s:?}");
        assert!(
            s.offset_inside_2sigma >= MIN_INSIDE_2SIGMA,
            "seed {seed}: {s:?}"
        );
        assert!(
            s.dk_inside_2sigma >= MIN_INSIDE_2SIGMA,
            "seed {seed}: {s:?}"
        );
        // dk is known to a fraction of its spread (the configured 2 % of k_nom).
        let dk_error_rel = (run.dk_est_v_per_si.last().unwrap()
            - run.dk_true_v_per_si.last().unwrap())
            / run.k_nom_v_per_si;
        assert!(
            dk_error_rel.abs() < 0.01,
            "seed {seed}: dk error {dk_error_rel}"
        );
        // What the alternation bought: σ_dk far below the constant rate's at the same seed.
        let (_, constant) = self::run(Experiment::GyroConstantRate, seed);
        assert!(s.dk_sigma_ratio < 0.5 * constant.dk_sigma_ratio);
    }
}

#[test]
fn the_random_ramp_corrects_the_accelerometer_at_one_g() {
    for seed in SEEDS {
        let (run, s) = run(Experiment::AccelerometerOneG, seed);
        // The sensor really stands vertical.
        let g = run.input_si.iter().sum::<f64>() / run.input_si.len() as f64;
        assert!((g / paper::STANDARD_GRAVITY_MPS2 - 1.0).abs() < 0.01, "{g}");
        assert!(
            s.corrected_rms < s.raw_rms / 5.0,
            "seed {seed}: corrected {} raw {}",
            s.corrected_rms,
            s.raw_rms
        );
        let bias_g = mean_difference(&run.corrected_si, &run.input_si) / g;
        assert!(bias_g.abs() < 1e-3, "seed {seed}: mean error {bias_g} g");
        assert!(
            s.offset_inside_2sigma >= MIN_INSIDE_2SIGMA,
            "seed {seed}: {s:?}"
        );
        assert!(
            s.offset_rate_inside_2sigma >= MIN_INSIDE_2SIGMA,
            "seed {seed}: {s:?}"
        );
        // One value of the reference (1 g): dk stays at its prior.
        assert_eq!(s.observable.map(|o| o.1), Some(false), "seed {seed}");
    }
}

#[test]
fn every_figure_is_written_and_the_table_has_a_row_per_channel() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("paper-figures");
    let _ = std::fs::remove_dir_all(&dir);
    let short = PaperOptions {
        duration_s: 200.0,
        ..PaperOptions::default()
    };
    let outcomes = paper::run_all(&short, Some(&dir)).unwrap();
    for experiment in Experiment::ALL {
        let svg = std::fs::read_to_string(dir.join(experiment.file_name())).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("<polyline"), "{}", experiment.file_name());
        if experiment != Experiment::DriftAtRest {
            assert!(
                svg.contains("<polygon"),
                "no ±2σ band in {}",
                experiment.file_name()
            );
            assert!(svg.contains("dk estimate ±2σ"));
        }
    }
    let table = paper::table(&outcomes);
    // Header plus four channels at rest plus three filtered experiments.
    assert_eq!(table.lines().count(), 1 + 4 + 3, "{table}");
}
