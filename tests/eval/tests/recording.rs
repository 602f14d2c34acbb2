//! A simulated drive recorded by the simulator (bytes of both serial lines, with a noisy DSP
//! line) through the acquisition's and the estimator's pipelines: the solution matches the
//! truth to metres, and a second replay gives the same solutions bit for bit.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::io::BufReader;

use ins_config::Config;
use ins_eval::recording::{Comparison, Truth, replay};
use ins_sim::engine::{RunSpec, Simulation};
use ins_sim::faults::DspFaultPlan;
use ins_sim::gnss::GnssParams;
use ins_sim::gnss::NmeaFaultPlan;
use ins_sim::output::Outputs;
use ins_sim::scenario::Scenario;

const MEMS: &str = include_str!("../../../deploy/config/mems-imu6-200hz.toml");

#[test]
fn a_recorded_drive_through_both_pipelines() {
    let config = Config::from_toml_str(MEMS).unwrap();
    let dir = std::env::temp_dir().join(format!("ins-eval-recording-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (recording, truth_path) = (dir.join("drive.insrec"), dir.join("truth.csv"));
    let mut outputs = Outputs::default();
    outputs.open_recording(&recording, "{}".to_owned()).unwrap();
    outputs
        .open_truth(&truth_path, config.channels().len())
        .unwrap();
    let mut sim = Simulation::new(RunSpec {
        scenario: Scenario::builtin("urban").unwrap(),
        config: config.clone(),
        duration_s: 100.0,
        seed: 3,
        gnss: Some(GnssParams::from_config(config.gnss())),
        dsp_faults: DspFaultPlan::parse("ber=1e-6,garbage=0.001").unwrap(),
        nmea_faults: NmeaFaultPlan::default(),
    })
    .unwrap();
    let mut deliver = |e: &ins_sim::output::Emission, o: &mut Outputs| o.emit(e);
    while sim.step(&mut outputs, &mut deliver).unwrap() {}
    outputs.flush().unwrap();
    drop(outputs);

    let truth = Truth::read(BufReader::new(std::fs::File::open(&truth_path).unwrap())).unwrap();
    let run = || {
        let mut comparison = Comparison::default();
        let mut solutions = Vec::new();
        let file = BufReader::new(std::fs::File::open(&recording).unwrap());
        let report = replay(file, &config, |s| {
            comparison.add(s, &truth);
            let mut s = *s;
            s.header.publish_host_time_ns = 0;
            solutions.push(s.as_bytes().to_vec());
        })
        .unwrap();
        (report, comparison, solutions)
    };
    let (report, comparison, first) = run();
    assert!(
        report.raw_samples > 19_000 && report.fixes > 95,
        "{report:?}"
    );
    assert!(comparison.epochs > 15_000, "{comparison:?}");
    assert!(comparison.horizontal_rms_m() < 5.0, "{comparison:?}");
    assert!(
        comparison.heading_rms_rad().to_degrees() < 1.5,
        "{comparison:?}"
    );
    let (_, _, second) = run();
    assert!(first == second, "a second replay differs");
    std::fs::remove_dir_all(&dir).unwrap();
}
