//! The file path of `ins-eval kfgins` against the filter alone: two minutes of the simulator's
//! urban drive (200 Hz six-axis MEMS, 1 Hz GNSS) written in the KF-GINS formats, then
//!
//! - the IMU reader alone, from the file and from memory (rows per second of text parsed);
//! - the in-memory replay, the baseline: the same rows, parsed beforehand, through the same
//!   run (`kfgins::run_rows` in the default mode, the `.nav` rows formatted into a sink);
//! - the whole `kfgins` run from the files, as `ins-eval kfgins` runs it;
//! - the file's numbers alone through `str::parse` (the baseline) and `fast_float2`.
//!
//! `cargo bench -p ins-eval --bench kfgins_file`; figures in BENCHMARKS.md ("KF-GINS file
//! path"), against the in-memory replay of the same run and KF-GINS's 42 k rows/s.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ins_config::{Config, FilterMode};
use ins_eval::drive::{DriveSpec, simulate};
use ins_eval::kfgins::{self, ImuReader, ImuRow, KfginsConfig, KfginsError, export};
use ins_sim::scenario::Scenario;

const MEMS: &str = include_str!("../../../deploy/config/mems-imu6-200hz.toml");

const CONFIG: &str = export::SIMULATED_MEMS_CONFIG;

/// As `ins-eval kfgins` runs without `--mode`.
const MODE: FilterMode = kfgins::DEFAULT_MODE;

fn open(path: &Path) -> BufReader<File> {
    BufReader::with_capacity(1 << 16, File::open(path).unwrap())
}

fn bench(c: &mut Criterion) {
    let spec = DriveSpec {
        scenario: Scenario::builtin("urban").unwrap(),
        config: Config::from_toml_str(MEMS).unwrap(),
        duration_s: 120.0,
        seed: 1,
    };
    let drive = simulate(&spec).unwrap();
    let imu_text = export::imu_text(&drive, 456_300.0);
    let gnss_text = export::gnss_text(&drive, 456_300.0, false);
    let dir = std::env::temp_dir().join(format!("ins-eval-bench-kfgins-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (imu_path, gnss_path) = (dir.join("imu.txt"), dir.join("gnss.txt"));
    std::fs::write(&imu_path, &imu_text).unwrap();
    std::fs::write(&gnss_path, &gnss_text).unwrap();
    let config = KfginsConfig::from_toml_str(CONFIG).unwrap();
    let rows: Vec<Result<ImuRow, KfginsError>> = ImuReader::new(imu_text.as_bytes()).collect();
    assert!(rows.iter().all(Result::is_ok));
    // The run over these rows, its `.nav` formatted into a sink: the rows written.
    let over = |rows: &mut dyn Iterator<Item = Result<ImuRow, KfginsError>>| {
        let report = kfgins::run_rows(
            rows,
            open(&gnss_path),
            &config,
            MODE,
            &mut std::io::sink(),
            None,
            |_| {},
        );
        let rows = report.unwrap().nav_rows;
        assert!(rows > 20_000);
        rows
    };

    let mut group = c.benchmark_group("kfgins_urban_120s");
    group.throughput(Throughput::Elements(rows.len() as u64));
    group.sample_size(20);
    group.bench_function("reader_from_file", |b| {
        b.iter(|| ImuReader::new(open(&imu_path)).count());
    });
    group.bench_function("reader_from_memory", |b| {
        b.iter(|| ImuReader::new(imu_text.as_bytes()).count());
    });
    group.bench_function("in_memory_replay", |b| {
        b.iter(|| over(&mut rows.iter().copied()));
    });
    group.bench_function("kfgins_run_from_files", |b| {
        b.iter(|| {
            let sink = &mut std::io::sink();
            let report = kfgins::run(
                open(&imu_path),
                open(&gnss_path),
                &config,
                MODE,
                sink,
                None,
                |_| {},
            );
            report.unwrap().nav_rows
        });
    });
    group.finish();

    // The numbers alone: `str::parse` (the baseline) against `fast_float2`, the reader's.
    let tokens: Vec<&[u8]> = imu_text
        .as_bytes()
        .split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
        .collect();
    let mut group = c.benchmark_group("kfgins_numbers");
    group.throughput(Throughput::Elements(tokens.len() as u64));
    group.bench_function("std_str_parse", |b| {
        b.iter(|| {
            tokens
                .iter()
                .map(|t| std::str::from_utf8(t).unwrap().parse::<f64>().unwrap())
                .sum::<f64>()
        });
    });
    group.bench_function("fast_float2", |b| {
        b.iter(|| {
            tokens
                .iter()
                .map(|t| fast_float2::parse::<f64, _>(t).unwrap())
                .sum::<f64>()
        });
    });
    group.finish();
    // The bytes of the file, to say what the reader's rows per second are in MB/s.
    let mut bytes = Vec::new();
    open(&imu_path).read_to_end(&mut bytes).unwrap();
    println!(
        "IMU file: {} rows, {} bytes ({:.1} bytes a row)",
        rows.len(),
        bytes.len(),
        bytes.len() as f64 / rows.len() as f64
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

criterion_group!(benches, bench);
criterion_main!(benches);
