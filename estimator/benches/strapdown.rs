//! Cost of one strapdown step against a quaternion-rotation baseline, in the same run, and of
//! the secondary filter's prediction per sample.
//!
//! `cargo bench -p ins-estimator --bench strapdown -- --warm-up-time 1 --measurement-time 3`;
//! see BENCHMARKS.md for the figures.

#![allow(missing_docs)] // a benchmark, not product code

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ins_estimator::eskf::{Covariance, ErrorStateFilter, SensorErrors, StepInput};
use ins_estimator::navigator::NavigatorConfig;
use ins_estimator::strapdown::{NavState, Strapdown};
use nalgebra::{UnitQuaternion, Vector3};

const DT_S: f64 = 0.005;

fn start() -> NavState {
    NavState {
        lat_rad: 0.8,
        lon_rad: 0.1,
        height_m: 100.0,
        vel_ned_mps: Vector3::new(10.0, 5.0, 0.1),
        q_nav_from_body: UnitQuaternion::from_euler_angles(0.01, 0.02, 0.5),
    }
}

/// Steps per measured iteration: each iteration starts again from the same state, so the
/// state never wanders off into a region (or an error) that would change the cost.
const STEPS: u64 = 1_000;

fn run_rates(start: &Strapdown, rate: Vector3<f64>, force: Vector3<f64>) -> u64 {
    let mut strapdown = start.clone();
    (0..STEPS)
        .filter(|_| {
            strapdown
                .step_rates(black_box(rate), black_box(force), DT_S)
                .is_ok()
        })
        .count() as u64
}

fn run_increments(start: &Strapdown, rate: Vector3<f64>, force: Vector3<f64>) -> u64 {
    let mut strapdown = start.clone();
    (0..STEPS)
        .filter(|_| {
            strapdown
                .step_increments(black_box(rate * DT_S), black_box(force * DT_S), DT_S)
                .is_ok()
        })
        .count() as u64
}

fn bench(c: &mut Criterion) {
    let rate = Vector3::new(0.01, -0.02, 0.1);
    let force = Vector3::new(0.3, 0.5, -9.8);
    let start = Strapdown::new(start());
    assert_eq!(
        run_rates(&start, rate, force),
        STEPS,
        "every step must do its full work"
    );
    assert_eq!(
        run_increments(&start, rate, force),
        STEPS,
        "every step must do its full work"
    );

    let mut group = c.benchmark_group("strapdown_step");
    group.throughput(Throughput::Elements(STEPS));
    // Baseline: rotating one vector by a quaternion and composing two quaternions, the core
    // operations a step is built from, as many times as there are steps.
    let turn = UnitQuaternion::from_scaled_axis(rate * DT_S);
    group.bench_function("baseline_quaternion_rotate_and_multiply", |b| {
        b.iter(|| {
            let mut q = start.state().q_nav_from_body;
            let mut sum = Vector3::zeros();
            for _ in 0..STEPS {
                sum += q * black_box(force);
                q = black_box(q * turn);
            }
            sum
        });
    });
    group.bench_function("rates", |b| b.iter(|| run_rates(&start, rate, force)));
    group.bench_function("increments", |b| {
        b.iter(|| run_increments(&start, rate, force));
    });
    group.finish();

    // The secondary filter's prediction per sample: the accumulation of ∫F dt at every
    // sample, and the covariance propagation once per 50 ms (10 samples at 200 Hz), both per
    // sample.
    let noise = NavigatorConfig::typical_mems().noise;
    let nav = start.state();
    let step = StepInput {
        nav,
        rate_body_radps: rate,
        specific_force_body_mps2: force,
        dt_s: DT_S,
        measured_accel_axes: Vector3::repeat(1.0),
        extra_variance: (0.0, 0.0),
    };
    let p0 = Covariance::from_diagonal_element(1e-2);
    let mut group = c.benchmark_group("filter_prediction");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("accumulate", |b| {
        b.iter(|| {
            let mut filter = ErrorStateFilter::new(p0, noise, SensorErrors::default());
            for _ in 0..STEPS {
                filter.accumulate(black_box(&step));
            }
            filter.pending_s()
        });
    });
    group.bench_function("accumulate_and_flush_every_10", |b| {
        b.iter(|| {
            let mut filter = ErrorStateFilter::new(p0, noise, SensorErrors::default());
            for k in 0..STEPS {
                filter.accumulate(black_box(&step));
                if k % 10 == 9 {
                    filter.flush();
                }
            }
            filter.covariance()[(0, 0)]
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
