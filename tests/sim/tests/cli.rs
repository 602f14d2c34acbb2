//! `ins-sim` as a process: every scenario's stream decodes with zero errors, injected faults
//! are counted exactly, the same seed gives the same bytes, the recording holds the same bytes
//! as the raw files, and the live pseudo-terminal stream equals the file stream.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)] // test code

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use ins_nmea::{NmeaCounters, NmeaReader};
use ins_wire::recording::{RecordingReader, Stream};
use ins_wire::{Decoder, DecoderCounters};
use serde_json::Value;

const INS_SIM: &str = env!("CARGO_BIN_EXE_ins-sim");

struct Dir(PathBuf);

impl Dir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("ins-sim-cli-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn run(args: &[&str]) {
    let out = Command::new(INS_SIM)
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ins-sim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn decode_dsp(bytes: &[u8]) -> DecoderCounters {
    let mut decoder = Decoder::new();
    decoder.feed(bytes, |_| {});
    decoder.finish(|_| {});
    *decoder.counters()
}

fn read_nmea(bytes: &[u8]) -> NmeaCounters {
    let mut reader = NmeaReader::new();
    reader.push(bytes, |_| {});
    *reader.counters()
}

/// The counters `--expected` wrote: every field must be there (`deny_unknown_fields` is not
/// on the counters, so check the keys both ways).
fn expected(path: &Path) -> (DecoderCounters, Option<NmeaCounters>) {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let dsp: DecoderCounters = serde_json::from_value(v["dsp"].clone()).unwrap();
    assert_eq!(serde_json::to_value(dsp).unwrap(), v["dsp"]);
    let nmea: Option<NmeaCounters> = serde_json::from_value(v["nmea"].clone()).unwrap();
    if let Some(n) = nmea {
        assert_eq!(serde_json::to_value(n).unwrap(), v["nmea"]);
    }
    (dsp, nmea)
}

/// What a run wrote and what correct readers make of it.
struct Decoded {
    dsp: DecoderCounters,
    nmea: NmeaCounters,
    expected_dsp: DecoderCounters,
    expected_nmea: Option<NmeaCounters>,
}

/// Runs ins-sim with `args` plus the raw outputs and `--expected`, and reads what it wrote.
fn simulate(dir: &Dir, args: &[&str]) -> Decoded {
    let (out, gnss, exp) = (dir.path("f.bin"), dir.path("g.nmea"), dir.path("e.json"));
    let outputs = [
        "--out",
        out.to_str().unwrap(),
        "--gnss-out",
        gnss.to_str().unwrap(),
        "--expected",
        exp.to_str().unwrap(),
    ];
    run(&[args, &outputs[..]].concat());
    let (expected_dsp, expected_nmea) = expected(&exp);
    Decoded {
        dsp: decode_dsp(&std::fs::read(&out).unwrap()),
        nmea: read_nmea(&std::fs::read(&gnss).unwrap()),
        expected_dsp,
        expected_nmea,
    }
}

#[test]
fn every_scenario_decodes_without_a_single_error() {
    let dir = Dir::new("scenarios");
    for scenario in ["static", "turntable", "scale-train", "urban"] {
        let run = simulate(
            &dir,
            &["--scenario", scenario, "--duration", "120", "--gnss"],
        );
        let c = run.dsp;
        assert_eq!(c, run.expected_dsp, "{scenario}");
        assert_eq!(
            c.bytes_discarded + c.lost_frames + c.malformed_frames,
            0,
            "{scenario}"
        );
        // 16 Hz for 120 s, and a BOARD_INFO each second.
        assert!(
            c.sample_frames >= 1919 && c.sample_frames <= 1921,
            "{scenario}: {c:?}"
        );
        assert!(c.board_info_frames >= 120, "{scenario}: {c:?}");
        let n = run.nmea;
        assert_eq!(Some(n), run.expected_nmea, "{scenario}");
        assert_eq!(n.rejected(), 0, "{scenario}: {n:?}");
        assert!(n.gga >= 120, "{scenario}: {n:?}");
    }
}

#[test]
fn a_six_axis_imu_at_200_hz_decodes_without_a_single_error() {
    let dir = Dir::new("imu6");
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../deploy/config/mems-imu6-200hz.toml"
    );
    let run = simulate(
        &dir,
        &[
            "--config",
            config,
            "--scenario",
            "urban",
            "--duration",
            "30",
        ],
    );
    let c = run.dsp;
    assert_eq!(c, run.expected_dsp);
    assert_eq!(c.bytes_discarded + c.lost_frames + c.malformed_frames, 0);
    assert!(
        (5999..=6001).contains(&c.sample_frames),
        "200 Hz for 30 s: {c:?}"
    );
}

#[test]
fn injected_faults_are_counted_exactly() {
    let dir = Dir::new("faults");
    for seed in ["1", "2", "3"] {
        let run = simulate(
            &dir,
            &[
                "--scenario",
                "urban",
                "--duration",
                "90",
                "--seed",
                seed,
                "--faults",
                "garbage=0.01,ber=1e-5,drop=0.005,dup=0.005,malformed=0.005,version=0.002,\
                 oversize=0.002,reset@30,jump@50:+20000,overrun@60,truncate",
                "--nmea-faults",
                "nmea-checksum=0.02,nmea-malformed=0.02",
            ],
        );
        let c = run.dsp;
        assert_eq!(c, run.expected_dsp, "seed {seed}");
        assert_eq!(c.board_resets, 1, "seed {seed}");
        assert!(c.lost_frames > 0 && c.duplicate_frames > 0 && c.malformed_frames > 0);
        assert!(c.header_crc_errors + c.frame_crc_errors > 0);
        // The cut frame counts as truncated only when its header made it out whole.
        assert!(c.truncated_frames <= 1);
        let n = run.nmea;
        assert_eq!(Some(n), run.expected_nmea, "seed {seed}");
        assert!(n.checksum_errors > 0 && n.malformed > 0, "{n:?}");
    }
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_the_recording_holds_them() {
    let dir = Dir::new("seed");
    let mut runs = Vec::new();
    for (name, seed) in [("a", "5"), ("b", "5"), ("c", "6")] {
        let out = dir.path(&format!("{name}.bin"));
        let gnss = dir.path(&format!("{name}.nmea"));
        let rec = dir.path(&format!("{name}.insrec"));
        let truth = dir.path(&format!("{name}.csv"));
        run(&[
            "--scenario",
            "urban",
            "--duration",
            "60",
            "--seed",
            seed,
            "--faults",
            "ber=1e-5,drop=0.01",
            "--out",
            out.to_str().unwrap(),
            "--gnss-out",
            gnss.to_str().unwrap(),
            "--recording",
            rec.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
        ]);
        runs.push([
            std::fs::read(&out).unwrap(),
            std::fs::read(&gnss).unwrap(),
            std::fs::read(&rec).unwrap(),
            std::fs::read(&truth).unwrap(),
        ]);
    }
    assert_eq!(runs[0], runs[1], "same seed, same bytes");
    for (i, (a, c)) in runs[0].iter().zip(&runs[2]).take(3).enumerate() {
        assert_ne!(a, c, "another seed, other bytes ({i})");
    }
    // The recording carries exactly the raw streams, in receive-time order.
    let [dsp, gnss, rec, _] = &runs[0];
    let mut reader = RecordingReader::new(rec.as_slice()).unwrap();
    assert!(reader.header().metadata.contains("\"scenario\":\"urban\""));
    let (mut rec_dsp, mut rec_gnss) = (Vec::<u8>::new(), Vec::<u8>::new());
    let mut last_ns = 0;
    let mut split = 0;
    while let Some(chunk) = reader.next_chunk().unwrap() {
        assert!(chunk.host_time_ns >= last_ns, "receive times go forward");
        last_ns = chunk.host_time_ns;
        match chunk.stream {
            Stream::Dsp => {
                split += usize::from(chunk.bytes.first() != Some(&0xA5));
                rec_dsp.extend(chunk.bytes);
            }
            Stream::Gnss => rec_gnss.extend(chunk.bytes),
            Stream::Other(_) => panic!("no other stream"),
        }
    }
    assert_eq!(&rec_dsp, dsp);
    assert_eq!(&rec_gnss, gnss);
    assert!(
        split > 0,
        "some reads split a frame, as real serial reads do"
    );
}

#[test]
fn the_truth_file_has_a_row_per_conversion_with_true_drift() {
    let dir = Dir::new("truth");
    let truth = dir.path("t.csv");
    run(&[
        "--scenario",
        "static",
        "--duration",
        "100",
        "--truth",
        truth.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&truth).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t_s",
        "board_seq",
        "board_t_us",
        "lat_deg",
        "f_z_mps2",
        "ch0_b_v",
        "ch3_dk_v_per_si",
    ] {
        assert!(header.contains(&col), "{col}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1601, "16 Hz for 100 s, both ends included");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, f_z, b0) = (col("t_s"), col("f_z_mps2"), col("ch0_b_v"));
    assert!(
        rows.iter().all(|r| (r[f_z] + 9.81).abs() < 0.01),
        "static: gravity"
    );
    assert!(rows.windows(2).all(|w| w[1][t] > w[0][t]));
    assert_ne!(rows[0][b0], rows[1600][b0], "the offset drifts");
}

#[test]
fn live_pseudo_terminals_carry_the_same_bytes_as_files() {
    let dir = Dir::new("pty");
    let out = dir.path("f.bin");
    let gnss = dir.path("g.nmea");
    let common = ["--scenario", "urban", "--duration", "8", "--seed", "9"];
    run(&[
        &common[..],
        &[
            "--out",
            out.to_str().unwrap(),
            "--gnss-out",
            gnss.to_str().unwrap(),
        ],
    ]
    .concat());
    let mut child = Command::new(INS_SIM)
        .args(common)
        .args(["--pty", "--speed", "4", "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut paths = Vec::new();
    for _ in 0..2 {
        let mut line = String::new();
        stdout.read_line(&mut line).unwrap();
        paths.push(line.split_whitespace().last().unwrap().to_string());
    }
    assert!(paths[0].starts_with("/dev/pts/"), "{paths:?}");
    let readers: Vec<_> = paths
        .into_iter()
        .map(|path| {
            std::thread::spawn(move || {
                let mut port = serialport::new(&path, 115_200)
                    .timeout(std::time::Duration::from_millis(100))
                    .open()
                    .unwrap();
                let mut got = Vec::new();
                let mut buf = [0_u8; 4096];
                loop {
                    match port.read(&mut buf) {
                        Ok(0) => break,
                        Ok(n) => got.extend_from_slice(&buf[..n]),
                        Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                        Err(_) => break, // hung up: ins-sim has finished
                    }
                }
                got
            })
        })
        .collect();
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(status.success(), "{stderr}");
    let got: Vec<Vec<u8>> = readers.into_iter().map(|r| r.join().unwrap()).collect();
    assert_eq!(got[0], std::fs::read(&out).unwrap(), "DSP line");
    assert_eq!(got[1], std::fs::read(&gnss).unwrap(), "GNSS line");
}

#[test]
fn bad_options_are_refused_in_words() {
    for (args, words) in [
        (&["--scenario", "mars"][..], "unknown scenario"),
        (&["--speed=-3"][..], "--speed"),
        (&["--faults", "ber=2"][..], "--faults"),
        (&["--duration", "0"][..], "duration"),
    ] {
        let out = Command::new(INS_SIM).args(args).output().unwrap();
        assert!(!out.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(words), "{args:?}: {stderr}");
    }
}

#[test]
fn kfgins_out_writes_the_four_files_in_their_layouts() {
    let dir = Dir::new("kfgins");
    let out = dir.path("kf");
    let out_s = out.to_str().unwrap();
    // The hard drive (jittered samples, vibration, lever arm) on the six-axis IMU, 20 s.
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../deploy/config/mems-imu6-200hz.toml"
    );
    run(&[
        "--scenario",
        "hard-rest",
        "--config",
        config,
        "--duration",
        "20",
        "--kfgins-out",
        out_s,
    ]);
    let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
    let columns = |text: &str, n: usize| {
        for line in text.lines() {
            let values: Vec<f64> = line.split(' ').map(|v| v.parse().unwrap()).collect();
            assert_eq!(values.len(), n, "{line}");
            assert!(values.iter().all(|v| v.is_finite()), "{line}");
        }
        text.lines().count()
    };
    let imu = read("imu.txt");
    let rows = columns(&imu, 7);
    assert!((3_800..=4_300).contains(&rows), "{rows}");
    // The stamps jitter (8 to 11 ms at 200 Hz's 5 ms: 4 to 5.5 ms) and only go forward.
    let times: Vec<f64> = imu
        .lines()
        .map(|l| l.split(' ').next().unwrap().parse().unwrap())
        .collect();
    let steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(
        steps
            .iter()
            .all(|d| (0.004 - 1e-9..=0.0055 + 1e-9).contains(d))
    );
    assert!(steps.iter().any(|d| (d - 0.005).abs() > 2e-4));
    // Parked, engine running: the z increment is about −g·dt, with vibration on top.
    let dvz: Vec<f64> = imu
        .lines()
        .skip(1)
        .take(1000)
        .map(|l| l.split(' ').nth(6).unwrap().parse::<f64>().unwrap())
        .collect();
    let dt = steps[..1000].iter().sum::<f64>() / 1000.0;
    let mean = dvz.iter().sum::<f64>() / dvz.len() as f64 / dt;
    assert!((mean + 9.8).abs() < 0.7, "{mean}");
    assert_eq!(columns(&read("truth.nav"), 11), rows);
    let fixes = columns(&read("gnss.txt"), 7);
    assert!((19..=21).contains(&fixes), "{fixes}");
    assert_eq!(columns(&read("gnss-vel.txt"), 13), fixes);

    // A position-only receiver writes no velocity file.
    let out2 = dir.path("kf2");
    run(&[
        "--scenario",
        "consumer-drive",
        "--config",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../deploy/config/consumer-mems-imu6-100hz.toml"
        ),
        "--duration",
        "5",
        "--kfgins-out",
        out2.to_str().unwrap(),
    ]);
    assert!(out2.join("gnss.txt").exists());
    assert!(!out2.join("gnss-vel.txt").exists());
}
