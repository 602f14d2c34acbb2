//! The KF-GINS text formats: samples shaped like KF-GINS's example data, every error with its
//! line number, the `.nav` writer's exact output, round trips, and arbitrary input.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code: a failed expectation panics

use std::io::{self, BufRead, BufReader, Read};

use ins_eval::kfgins::format::{GnssVelocity, MAX_FORCE_MPS2, MAX_RATE_RADPS};
use ins_eval::kfgins::{
    GnssReader, GnssRow, ImuReader, ImuRow, KfginsError, KfginsErrorKind, MAX_LINE_BYTES, NavRow,
    RATE_WINDOW, RateCheck, write_nav_row,
};
use proptest::prelude::*;

/// 200 Hz IMU rows like KF-GINS's example: GPS seconds of week, increments of ~1e-5 rad and
/// ~0.05 m/s (gravity on the down axis over 5 ms).
fn imu_sample(rows: usize, start_s: f64) -> String {
    let mut text = String::new();
    for k in 0..rows {
        let t_s = start_s + k as f64 * 0.005;
        text.push_str(&format!(
            "{t_s:.3} {:.9e} {:.9e} {:.9e} {:.9e} {:.9e} {:.9e}\n",
            1.2e-5 + k as f64 * 1e-8,
            -3.4e-6,
            7.9e-6,
            1.1e-3,
            -2.2e-4,
            -4.9033e-2,
        ));
    }
    text
}

fn imu_rows(text: &str) -> Vec<Result<ImuRow, KfginsError>> {
    ImuReader::new(text.as_bytes()).collect()
}

fn gnss_rows(text: &str) -> Vec<Result<GnssRow, KfginsError>> {
    GnssReader::new(text.as_bytes()).collect()
}

fn error(line: u64, kind: KfginsErrorKind) -> Result<(), KfginsError> {
    Err(KfginsError { line, kind })
}

/// The results with rows replaced by `Ok(())`, to compare error positions.
fn shape<T>(results: &[Result<T, KfginsError>]) -> Vec<Result<(), KfginsError>> {
    results
        .iter()
        .map(|r| r.as_ref().map(|_| ()).map_err(|e| *e))
        .collect()
}

#[test]
fn imu_sample_reads_with_nominal_interval_and_no_gaps() {
    let text = imu_sample(40, 456300.0);
    let mut reader = ImuReader::new(text.as_bytes());
    let rows: Vec<ImuRow> = reader.by_ref().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 40);
    assert_eq!(rows[0].t_s, 456300.0);
    assert_eq!(rows[0].interval_s, None);
    assert_eq!(rows[0].dtheta_frd_rad, [1.2e-5, -3.4e-6, 7.9e-6]);
    assert_eq!(rows[0].dv_frd_mps, [1.1e-3, -2.2e-4, -4.9033e-2]);
    assert_eq!(rows[39].t_s, 456300.195);
    assert!((rows[1].interval_s.unwrap() - 0.005).abs() < 1e-9);
    assert!(rows.iter().all(|r| !r.gap));
    assert!((reader.median_interval_s().unwrap() - 0.005).abs() < 1e-9);
    assert_eq!(reader.gaps(), 0);
}

#[test]
fn imu_gap_is_flagged_and_counted_not_an_error() {
    let mut text = imu_sample(30, 1000.0);
    // Three samples lost: 20 ms instead of 5 ms.
    text.push_str("1000.165 1e-5 0 0 0 0 -0.049\n");
    text.push_str("1000.170 1e-5 0 0 0 0 -0.049\n");
    let mut reader = ImuReader::new(text.as_bytes());
    let rows: Vec<ImuRow> = reader.by_ref().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 32);
    let gaps: Vec<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.gap)
        .map(|(k, _)| k)
        .collect();
    assert_eq!(gaps, vec![30]);
    assert_eq!(reader.gaps(), 1);
}

#[test]
fn rate_check_median_ignores_a_gap_in_its_window_and_counts_it() {
    let mut check = RateCheck::new();
    for k in 0..RATE_WINDOW {
        let interval_s = if k == 3 { 0.02 } else { 0.005 };
        assert!(!check.observe(interval_s));
    }
    assert_eq!(check.median_interval_s(), Some(0.005));
    assert_eq!(check.gaps(), 1);
    assert!(!check.observe(0.0074)); // within 50 %
    assert!(check.observe(0.0076));
    assert!(check.observe(0.0024));
    assert_eq!(check.gaps(), 3);
}

#[test]
fn comments_blank_lines_and_crlf_are_skipped_and_lines_still_counted() {
    let text = "% KF-GINS IMU\r\n\n   \t\n# t gx gy gz ax ay az\n1.0 0 0 0 0 0 0\r\n  # indented comment\n1.005 0 0 0 0 0 x\n";
    let results = imu_rows(text);
    assert_eq!(
        shape(&results),
        vec![Ok(()), error(7, KfginsErrorKind::NotANumber { column: 7 })]
    );
}

#[test]
fn imu_errors_carry_their_line_numbers() {
    let text = "\
1.000 0 0 0 0 0 0
1.005 0 0 0 0 0
1.010 0 0 0 0 0 0 0
1.015 0 0 nan 0 0 0
1.020 0 0 0 inf 0 0
1.025 0 0 0 0 1e400 0
1.030 0 abc 0 0 0 0
1.030 0 0 0 0 0 0
1.029 0 0 0 0 0 0
1.035 0 0 0 0 0 0
";
    let results = imu_rows(text);
    assert_eq!(
        shape(&results),
        vec![
            Ok(()),
            error(
                2,
                KfginsErrorKind::ColumnCount {
                    found: 6,
                    expected: "7"
                }
            ),
            error(
                3,
                KfginsErrorKind::ColumnCount {
                    found: 8,
                    expected: "7"
                }
            ),
            error(4, KfginsErrorKind::NonFinite { column: 4 }),
            error(5, KfginsErrorKind::NonFinite { column: 5 }),
            error(6, KfginsErrorKind::NonFinite { column: 6 }),
            error(7, KfginsErrorKind::NotANumber { column: 3 }),
            Ok(()),
            error(
                9,
                KfginsErrorKind::TimeNotIncreasing {
                    previous_s: 1.03,
                    t_s: 1.029
                }
            ),
            Ok(()),
        ]
    );
    // An equal time is refused too (zero interval), against the last accepted row.
    let results = imu_rows("2.0 0 0 0 0 0 0\n2.0 0 0 0 0 0 0\n");
    assert_eq!(
        results[1],
        Err(KfginsError {
            line: 2,
            kind: KfginsErrorKind::TimeNotIncreasing {
                previous_s: 2.0,
                t_s: 2.0
            }
        })
    );
    // The accepted row after the errors measures its interval from the last accepted one.
    let last = results_last_ok(&imu_rows(text));
    assert!((last.interval_s.unwrap() - 0.005).abs() < 1e-12);
}

fn results_last_ok(results: &[Result<ImuRow, KfginsError>]) -> ImuRow {
    *results.iter().rev().find_map(|r| r.as_ref().ok()).unwrap()
}

#[test]
fn impossible_increments_are_refused_and_move_the_clock_on() {
    // 5 ms: up to 0.5 rad and 5 m/s; the first row is checked over 1 s.
    let text = "\
1.000 99 0 0 0 0 999
1.005 0 0 0.49 0 0 -4.99
1.010 0 0.51 0 0 0 0
1.015 0 0 0 1e30 0 0
1.020 0 0 0 0 -5.01 0
1.025 0 0 0 0 0 nan
1.030 0 0 0 0 0 0
";
    let results = imu_rows(text);
    let refused = |line: usize, column, value: f64, interval_s: f64| {
        let Err(e): &Result<ImuRow, KfginsError> = &results[line - 1] else {
            panic!("line {line} accepted");
        };
        assert_eq!(e.line, line as u64);
        assert!(e.kind.is_refusal());
        let KfginsErrorKind::ImpossibleIncrement {
            column: c,
            value: v,
            interval_s: i,
        } = e.kind
        else {
            panic!("line {line}: {e}");
        };
        assert_eq!((c, v), (column, value));
        assert!((i - interval_s).abs() < 1e-9);
    };
    assert!(results[0].is_ok() && results[1].is_ok() && results[6].is_ok());
    refused(3, 3, 0.51, 0.005);
    refused(4, 5, 1e30, 0.005);
    refused(5, 6, -5.01, 0.005);
    assert_eq!(
        shape(&results[5..6]),
        vec![error(6, KfginsErrorKind::NonFinite { column: 7 })]
    );
    // The refused rows' times were good: the last row's interval is one sample.
    assert!((results_last_ok(&results).interval_s.unwrap() - 0.005).abs() < 1e-9);
}

#[test]
fn gnss_with_seven_and_thirteen_columns() {
    let text = "\
456300.000 30.4447873701 114.4718632047 20.899 0.005 0.004 0.008
456301.000 30.4447885031 114.4718614533 20.903 1.25 -0.19 0.01 0.005 0.004 0.008 0.02 0.02 0.03
";
    let rows: Vec<GnssRow> = gnss_rows(text).into_iter().map(Result::unwrap).collect();
    assert_eq!(
        rows,
        vec![
            GnssRow {
                t_s: 456300.0,
                lat_deg: 30.4447873701,
                lon_deg: 114.4718632047,
                h_m: 20.899,
                std_ned_m: [0.005, 0.004, 0.008],
                velocity: None,
            },
            GnssRow {
                t_s: 456301.0,
                lat_deg: 30.4447885031,
                lon_deg: 114.4718614533,
                h_m: 20.903,
                std_ned_m: [0.005, 0.004, 0.008],
                velocity: Some(GnssVelocity {
                    vel_ned_mps: [1.25, -0.19, 0.01],
                    std_ned_mps: [0.02, 0.02, 0.03],
                }),
            },
        ]
    );
}

/// Rows laid out as KF-GINS's own data set and loader lay them (src/fileio/gnssfileloader.h:
/// position sigmas in columns 5-7 of a 7-column row, 8-10 of a 13-column one, the velocity in
/// 5-7 before them): columns padded with runs of blanks, a blank before the line end, commas
/// and tabs as separators (its loader splits on `", \t"`).
#[test]
fn gnss_rows_as_kfgins_lays_them() {
    let text = "\
456250.000    30.4447858054   114.4718661162     21.095    0.010    0.009    0.019 \n\
456251.000    30.4447857891   114.4718661133     21.091    2.125   -0.310    0.045    0.011    0.009    0.020    0.050    0.040    0.080 \n\
456252.000,30.4447858189,114.4718661201,21.087,0.010,0.009,0.019\n\
456253.000\t30.4447858069\t114.4718661154\t21.092\t0.010, 0.009\t0.019\r\n";
    let rows: Vec<GnssRow> = gnss_rows(text).into_iter().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[0].std_ned_m, [0.010, 0.009, 0.019]);
    assert_eq!(rows[0].velocity, None);
    assert_eq!(rows[1].h_m, 21.091);
    assert_eq!(rows[1].std_ned_m, [0.011, 0.009, 0.020]);
    assert_eq!(
        rows[1].velocity,
        Some(GnssVelocity {
            vel_ned_mps: [2.125, -0.310, 0.045],
            std_ned_mps: [0.050, 0.040, 0.080],
        })
    );
    assert_eq!(rows[2].lat_deg, 30.4447858189);
    assert_eq!(rows[3].std_ned_m, [0.010, 0.009, 0.019]);
    // Our former layout (sigmas before the velocity) has a negative "sigma" here: refused
    // with its line, not misread.
    let ours = "456251.000 30.44 114.47 21.0 0.011 0.009 0.020 2.125 -0.310 0.045 0.05 0.04 0.08\n";
    assert_eq!(
        shape(&gnss_rows(ours)),
        vec![error(
            1,
            KfginsErrorKind::StdNotPositive {
                column: 9,
                value: -0.31
            }
        )]
    );
}

#[test]
fn gnss_errors_carry_their_line_numbers() {
    let text = "\
# GNSS
10 30 114 20 0.1 0.1 0.2
11 30 114 20 0.1 0.1
11 30 114 20 0.1 0.1 0.2 1 2 3
11 30 114 20 0.1 0.1 0.2 1 2 3 0.1 0.1 0.1 9
11 90.5 114 20 0.1 0.1 0.2
11 -30 -180.01 20 0.1 0.1 0.2
11 30 114 20 0.1 -0.1 0.2
11 30 114 20 0.1 0.1 0.2 1 2 3 0.1 0.1 -0.1
9.5 30 114 20 0.1 0.1 0.2
10 -90 180 20 0.1 0.1 0.1
10 30 114 20 0.1 0.1 NaN
10 30 114 20 0.1 0.1 0
10 30 114 20 1 2 3 0.1 0 0.2 0.1 0.1 0.1
";
    let results = gnss_rows(text);
    assert_eq!(
        shape(&results),
        vec![
            Ok(()),
            error(
                3,
                KfginsErrorKind::ColumnCount {
                    found: 6,
                    expected: "7 or 13"
                }
            ),
            error(
                4,
                KfginsErrorKind::ColumnCount {
                    found: 10,
                    expected: "7 or 13"
                }
            ),
            error(
                5,
                KfginsErrorKind::ColumnCount {
                    found: 14,
                    expected: "7 or 13"
                }
            ),
            error(6, KfginsErrorKind::LatitudeOutOfRange { lat_deg: 90.5 }),
            error(7, KfginsErrorKind::LongitudeOutOfRange { lon_deg: -180.01 }),
            error(
                8,
                KfginsErrorKind::StdNotPositive {
                    column: 6,
                    value: -0.1
                }
            ),
            error(
                9,
                KfginsErrorKind::StdNotPositive {
                    column: 13,
                    value: -0.1
                }
            ),
            error(
                10,
                KfginsErrorKind::TimeNotIncreasing {
                    previous_s: 10.0,
                    t_s: 9.5
                }
            ),
            // Equal time is allowed for GNSS, and the range ends are inside.
            Ok(()),
            error(12, KfginsErrorKind::NonFinite { column: 7 }),
            // A zero sigma, in either layout (column 9: the 13-column row's east sigma).
            error(
                13,
                KfginsErrorKind::StdNotPositive {
                    column: 7,
                    value: 0.0
                }
            ),
            error(
                14,
                KfginsErrorKind::StdNotPositive {
                    column: 9,
                    value: 0.0
                }
            ),
        ]
    );
    // Values refused, rows counted; the others mean the file is not in the format.
    let refusals: Vec<bool> = results
        .iter()
        .filter_map(|r| r.as_ref().err())
        .map(|e| e.kind.is_refusal())
        .collect();
    assert_eq!(
        refusals,
        [
            false, false, false, true, true, true, true, true, true, true, true
        ]
    );
}

#[test]
fn long_line_is_refused_and_reading_goes_on() {
    let mut text = String::from("1.0 0 0 0 0 0 0\n");
    text.push_str(&"1".repeat(MAX_LINE_BYTES + 1));
    text.push('\n');
    text.push_str(&"0".repeat(MAX_LINE_BYTES)); // exactly the limit: read, then one column
    text.push('\n');
    text.push_str("1.005 0 0 0 0 0 0");
    let results = imu_rows(&text);
    assert_eq!(
        shape(&results),
        vec![
            Ok(()),
            error(2, KfginsErrorKind::LineTooLong),
            error(
                3,
                KfginsErrorKind::ColumnCount {
                    found: 1,
                    expected: "7"
                }
            ),
            Ok(()),
        ]
    );
    assert_eq!(results_last_ok(&results).t_s, 1.005);
}

/// A reader that yields a line then an endless stream without a newline, counting what it
/// gave, to show the long-line refusal holds at most one buffer of the line.
struct Endless {
    given: usize,
    limit: usize,
}

impl Read for Endless {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = buf.len().min(self.limit - self.given);
        buf[..n].fill(b'7');
        self.given += n;
        Ok(n)
    }
}

#[test]
fn huge_line_without_newline_is_streamed_through() {
    let source = Endless {
        given: 0,
        limit: 10_000_000,
    };
    let mut reader = GnssReader::new(BufReader::with_capacity(512, source));
    assert_eq!(
        reader.next(),
        Some(Err(KfginsError {
            line: 1,
            kind: KfginsErrorKind::LineTooLong
        }))
    );
    assert_eq!(reader.next(), None);
}

/// Fails on every read.
struct Broken;

impl Read for Broken {
    fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
        Err(io::Error::new(io::ErrorKind::BrokenPipe, "gone"))
    }
}

#[test]
fn read_failure_is_reported_once_then_the_reader_ends() {
    let source = "1.0 0 0 0 0 0 0\n".as_bytes().chain(BufReader::new(Broken));
    let mut reader = ImuReader::new(BufReader::new(source));
    assert!(reader.next().unwrap().is_ok());
    assert_eq!(
        reader.next(),
        Some(Err(KfginsError {
            line: 2,
            kind: KfginsErrorKind::Io(io::ErrorKind::BrokenPipe)
        }))
    );
    assert_eq!(reader.next(), None);
}

#[test]
fn nav_row_format_is_exact() {
    let row = NavRow {
        week: 2017,
        t_s: 456300.005,
        lat_deg: 30.444787370123,
        lon_deg: -114.47186320470,
        h_m: 20.89912,
        vel_ned_mps: [1.234567, -0.00004, 0.5],
        roll_deg: 0.0123456789,
        pitch_deg: -1.5,
        yaw_deg: 359.9999994,
    };
    let mut out = Vec::new();
    write_nav_row(&mut out, &row).unwrap();
    write_nav_row(
        &mut out,
        &NavRow {
            week: 0,
            t_s: 12.0,
            ..row
        },
    )
    .unwrap();
    assert_eq!(
        String::from_utf8(out).unwrap(),
        "2017 456300.005 30.444787370 -114.471863205 20.8991 1.2346 -0.0000 0.5000 0.012346 -1.500000 359.999999\n\
         0 12 30.444787370 -114.471863205 20.8991 1.2346 -0.0000 0.5000 0.012346 -1.500000 359.999999\n"
    );
}

fn parse_nav_line(line: &str) -> NavRow {
    let f: Vec<f64> = line
        .split_whitespace()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(f.len(), 10);
    NavRow {
        week: line.split_whitespace().next().unwrap().parse().unwrap(),
        t_s: f[0],
        lat_deg: f[1],
        lon_deg: f[2],
        h_m: f[3],
        vel_ned_mps: [f[4], f[5], f[6]],
        roll_deg: f[7],
        pitch_deg: f[8],
        yaw_deg: f[9],
    }
}

/// Writes GNSS rows the way a KF-GINS data set prints them (lat/lon to 1e-10°, the rest to
/// 1e-4 or 1e-3), for a round trip within that precision.
fn write_gnss(rows: &[GnssRow]) -> String {
    let mut text = String::new();
    for r in rows {
        let [sn, se, sd] = r.std_ned_m;
        text.push_str(&format!(
            "{:.3} {:.10} {:.10} {:.4}",
            r.t_s, r.lat_deg, r.lon_deg, r.h_m
        ));
        let sigmas = format!(" {sn:.4} {se:.4} {sd:.4}");
        match r.velocity {
            // KF-GINS's 13-column layout: the velocity before the position's sigmas.
            Some(v) => {
                let [vn, ve, vd] = v.vel_ned_mps;
                let [a, b, c] = v.std_ned_mps;
                text.push_str(&format!(
                    " {vn:.4} {ve:.4} {vd:.4}{sigmas} {a:.4} {b:.4} {c:.4}"
                ));
            }
            None => text.push_str(&sigmas),
        }
        text.push('\n');
    }
    text
}

#[test]
fn gnss_round_trip_within_printing_precision() {
    let rows: Vec<GnssRow> = (0..5)
        .map(|k| GnssRow {
            t_s: 456300.0 + f64::from(k),
            lat_deg: 30.4447873701 + f64::from(k) * 1.1e-5,
            lon_deg: 114.4718632047 - f64::from(k) * 1.7e-6,
            h_m: 20.899 + f64::from(k) * 0.01,
            std_ned_m: [0.005, 0.004, 0.008],
            velocity: (k % 2 == 1).then_some(GnssVelocity {
                vel_ned_mps: [1.25, -0.19, 0.01],
                std_ned_mps: [0.02, 0.02, 0.03],
            }),
        })
        .collect();
    let back: Vec<GnssRow> = gnss_rows(&write_gnss(&rows))
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(back.len(), rows.len());
    for (a, b) in rows.iter().zip(&back) {
        assert!((a.t_s - b.t_s).abs() <= 5e-4);
        assert!((a.lat_deg - b.lat_deg).abs() <= 5e-11);
        assert!((a.lon_deg - b.lon_deg).abs() <= 5e-11);
        assert!((a.h_m - b.h_m).abs() <= 5e-5);
        assert_eq!(a.velocity.is_some(), b.velocity.is_some());
        let (va, vb) = (
            a.velocity.map(|v| v.vel_ned_mps),
            b.velocity.map(|v| v.vel_ned_mps),
        );
        if let (Some(va), Some(vb)) = (va, vb) {
            assert!(va.iter().zip(&vb).all(|(x, y)| (x - y).abs() <= 5e-5));
        }
    }
}

fn finite(range: f64) -> impl Strategy<Value = f64> {
    -range..range
}

fn nav_row() -> impl Strategy<Value = NavRow> {
    (
        any::<u32>(),
        0.0..1e6,
        -90.0..=90.0,
        -180.0..=180.0,
        finite(1e4),
        [finite(100.0), finite(100.0), finite(100.0)],
        (finite(180.0), finite(90.0), 0.0..360.0),
    )
        .prop_map(
            |(week, t_s, lat_deg, lon_deg, h_m, vel_ned_mps, (roll_deg, pitch_deg, yaw_deg))| {
                NavRow {
                    week,
                    t_s,
                    lat_deg,
                    lon_deg,
                    h_m,
                    vel_ned_mps,
                    roll_deg,
                    pitch_deg,
                    yaw_deg,
                }
            },
        )
}

/// Reads both formats to the end, returning how many items each gave.
fn drain<R: BufRead>(imu: R, gnss: R) -> (usize, usize) {
    (ImuReader::new(imu).count(), GnssReader::new(gnss).count())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let lines = bytes.iter().filter(|&&b| b == b'\n').count();
        let (imu, gnss) = drain(bytes.as_slice(), bytes.as_slice());
        // At most one item a line (plus a last line without newline).
        prop_assert!(imu <= lines + 1);
        prop_assert!(gnss <= lines + 1);
    }

    #[test]
    fn arbitrary_numeric_text_never_panics(
        tokens in proptest::collection::vec(
            prop_oneof![
                Just("nan".to_string()), Just("-inf".to_string()), Just("#".to_string()),
                Just("\n".to_string()), Just("1e999".to_string()), Just("%".to_string()),
                any::<f64>().prop_map(|x| x.to_string()),
                (-200.0..200.0f64).prop_map(|x| x.to_string()),
            ],
            0..80,
        )
    ) {
        let text = tokens.join(" ");
        let (imu, gnss) = drain(text.as_bytes(), text.as_bytes());
        let lines = text.matches('\n').count();
        prop_assert!(imu <= lines + 1 && gnss <= lines + 1);
    }

    #[test]
    fn valid_imu_rows_round_trip_exactly(
        start_s in 0.0..6.048e5,
        steps in proptest::collection::vec(
            (1e-4..0.1, [finite(1.0), finite(1.0), finite(1.0)], [finite(1.0), finite(1.0), finite(1.0)]),
            1..40,
        )
    ) {
        let mut text = String::new();
        let mut expected = Vec::new();
        let mut t_s: f64 = start_s;
        for (dt_s, g, a) in &steps {
            let next_s = t_s + dt_s;
            prop_assume!(next_s > t_s);
            t_s = next_s;
            // Up to half what an IMU can measure over the interval (the limits' own test is
            // `impossible_increments_are_refused`).
            let g = g.map(|x| x * 0.5 * MAX_RATE_RADPS * dt_s);
            let a = &a.map(|x| x * 0.5 * MAX_FORCE_MPS2 * dt_s);
            let g = &g;
            // Rust's shortest round-trip form: reads back as the same f64.
            text.push_str(&format!("{t_s} {} {} {} {} {} {}\n", g[0], g[1], g[2], a[0], a[1], a[2]));
            expected.push((t_s, *g, *a));
        }
        let rows: Vec<ImuRow> = imu_rows(&text).into_iter().map(Result::unwrap).collect();
        prop_assert_eq!(rows.len(), expected.len());
        for (row, (t_s, g, a)) in rows.iter().zip(&expected) {
            prop_assert_eq!(row.t_s, *t_s);
            prop_assert_eq!(row.dtheta_frd_rad, *g);
            prop_assert_eq!(row.dv_frd_mps, *a);
        }
    }

    #[test]
    fn valid_gnss_rows_round_trip_exactly(
        t_s in 0.0..6.048e5,
        lat_deg in -90.0..=90.0,
        lon_deg in -180.0..=180.0,
        h_m in finite(1e4),
        std_ned_m in [1e-4..100.0, 1e-4..100.0, 1e-4..100.0],
        vel in proptest::option::of(([finite(100.0), finite(100.0), finite(100.0)], [1e-4..10.0, 1e-4..10.0, 1e-4..10.0])),
    ) {
        let [sn, se, sd] = std_ned_m;
        let text = match vel {
            None => format!("{t_s} {lat_deg} {lon_deg} {h_m} {sn} {se} {sd}"),
            Some((v, s)) => format!(
                "{t_s} {lat_deg} {lon_deg} {h_m} {} {} {} {sn} {se} {sd} {} {} {}",
                v[0], v[1], v[2], s[0], s[1], s[2]
            ),
        };
        let rows = gnss_rows(&text);
        let expected = GnssRow {
            t_s, lat_deg, lon_deg, h_m, std_ned_m,
            velocity: vel.map(|(vel_ned_mps, std_ned_mps)| GnssVelocity { vel_ned_mps, std_ned_mps }),
        };
        prop_assert_eq!(rows, vec![Ok(expected)]);
    }

    #[test]
    fn nav_rows_read_back_within_printing_precision(row in nav_row()) {
        let mut out = Vec::new();
        write_nav_row(&mut out, &row).unwrap();
        let text = String::from_utf8(out).unwrap();
        prop_assert!(text.ends_with('\n'));
        prop_assert_eq!(text.matches('\n').count(), 1);
        let back = parse_nav_line(text.trim_end());
        prop_assert_eq!(back.week, row.week);
        prop_assert_eq!(back.t_s, row.t_s);
        prop_assert!((back.lat_deg - row.lat_deg).abs() <= 5.1e-10);
        prop_assert!((back.lon_deg - row.lon_deg).abs() <= 5.1e-10);
        prop_assert!((back.h_m - row.h_m).abs() <= 5.1e-5);
        for (b, r) in back.vel_ned_mps.iter().zip(&row.vel_ned_mps) {
            prop_assert!((b - r).abs() <= 5.1e-5);
        }
        prop_assert!((back.roll_deg - row.roll_deg).abs() <= 5.1e-7);
        prop_assert!((back.pitch_deg - row.pitch_deg).abs() <= 5.1e-7);
        prop_assert!((back.yaw_deg - row.yaw_deg).abs() <= 5.1e-7);
    }
}
