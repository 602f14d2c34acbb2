//! GNSS fix assembly: real receiver bursts, GGA-only receivers, no-fix epochs, epoch ends
//! (new time, quiet gap, learned set), late sentences, implausible content, dates across
//! midnight; the simulator's urban drive with and without NMEA faults; arbitrary sentence
//! sequences.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code: a failed expectation panics

use ins_acquisition::gnss_fix::{
    FixAssembler, FixAssemblerConfig, set_board_time, set_board_time_after_delay,
};
use ins_config::GnssConfig;
use ins_messages::{
    FIX_QUALITY_GPS, FIX_QUALITY_INVALID, FIX_TYPE_3D, FIX_TYPE_NONE, FIX_TYPE_UNKNOWN,
    GNSS_VALID_BOARD_TIME, GNSS_VALID_COURSE, GNSS_VALID_HDOP, GNSS_VALID_HEIGHT_ELLIPSOID,
    GNSS_VALID_HEIGHT_MSL, GNSS_VALID_PDOP_VDOP, GNSS_VALID_POSITION, GNSS_VALID_SIGMAS,
    GNSS_VALID_SPEED, GNSS_VALID_UTC_DATE, GNSS_VALID_UTC_TIME, GnssFix,
};
use ins_nmea::{
    Date, FixQuality, Gga, Gsa, GsaFix, GsaSelection, Gst, LatLon, NmeaReader, PrnList, Rmc,
    RmcStatus, Sentence, SentenceData, Talker, UtcTime, Vtg, checksum,
};
use ins_sim::earth::{meridian_radius_m, transverse_radius_m};
use ins_sim::gnss::{
    GnssChunk, GnssFixTruth, GnssParams, GnssReceiver, NmeaFaultPlan, SentenceSet,
};
use ins_sim::scenario::Scenario;
use ins_sim::trajectory::Trajectory;
use proptest::prelude::*;

const MS: u64 = 1_000_000;
const S: u64 = 1_000_000_000;

/// 9600 baud, 100 ms latency, 342 ms quiet gap.
fn config() -> FixAssemblerConfig {
    FixAssemblerConfig::from_config(&GnssConfig::default())
}

/// A line with its checksum and terminator, from the body between `$` and `*`.
fn line(body: &str) -> String {
    format!("${body}*{:02X}\r\n", checksum(body.as_bytes()))
}

/// Feeds NMEA text as one read at `rx_ns` and collects the fixes.
struct Harness {
    reader: NmeaReader,
    assembler: FixAssembler,
    fixes: Vec<GnssFix>,
}

impl Harness {
    fn new() -> Self {
        Self {
            reader: NmeaReader::default(),
            assembler: FixAssembler::new(config()),
            fixes: Vec::new(),
        }
    }

    fn feed(&mut self, bytes: &[u8], rx_ns: u64) {
        let Self {
            reader,
            assembler,
            fixes,
        } = self;
        reader.push_lines(bytes, |raw, result| {
            if let Ok(sentence) = result {
                assembler.push(&sentence, raw.len() + 2, rx_ns, |fix| fixes.push(fix));
            }
        });
    }

    /// Each line as its own read, 10 ms apart from `start_ns`.
    fn feed_lines(&mut self, lines: &[String], start_ns: u64) {
        for (i, l) in lines.iter().enumerate() {
            self.feed(l.as_bytes(), start_ns + i as u64 * 10 * MS);
        }
    }

    fn poll(&mut self, now_ns: u64) {
        let fixes = &mut self.fixes;
        self.assembler.poll(now_ns, |fix| fixes.push(fix));
    }
}

/// A u-blox F9P burst (shared/nmea/tests/real_world.rs) at the time of day `hhmmss`.
fn ublox_burst(hhmmss: &str) -> Vec<String> {
    [
        format!("GNRMC,{hhmmss}.00,A,4604.15257,N,01108.97976,E,0.004,,051121,,,A,V"),
        "GNVTG,,T,,M,0.004,N,0.008,K,A".to_owned(),
        format!("GNGGA,{hhmmss}.00,4604.15257,N,01108.97976,E,1,12,0.59,372.1,M,46.1,M,,"),
        "GNGSA,A,3,05,07,13,14,15,20,30,,,,,,0.97,0.59,0.77,1".to_owned(),
        "GNGSA,A,3,26,24,10,14,21,,,,,,,,0.97,0.59,0.77,4".to_owned(),
        format!("GNGST,{hhmmss}.00,1.8,,,,1.7,1.3,2.2"),
    ]
    .iter()
    .map(|b| line(b))
    .collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn ublox_epochs_fill_every_field_and_are_learned() {
    let mut h = Harness::new();
    let times = ["141148", "141149", "141150", "141151", "141152"];
    for (i, t) in times.iter().enumerate() {
        h.feed_lines(&ublox_burst(t), 10 * S + i as u64 * S);
    }
    // Three epochs end by the quiet gap before the next burst and teach the set; the fourth
    // and fifth end on their own last sentence.
    assert_eq!(h.fixes.len(), 5);
    let c = *h.assembler.counters();
    assert_eq!(c.ended_by_quiet_gap, 3);
    assert_eq!(c.ended_by_complete_set, 2);
    assert_eq!(h.assembler.learned_epoch(), Some([1, 1, 1, 2, 1]));

    let fix = h.fixes[0];
    fix.validate().unwrap();
    let all = GNSS_VALID_POSITION
        | GNSS_VALID_HEIGHT_MSL
        | GNSS_VALID_HEIGHT_ELLIPSOID
        | GNSS_VALID_SPEED
        | GNSS_VALID_SIGMAS
        | GNSS_VALID_UTC_TIME
        | GNSS_VALID_UTC_DATE
        | GNSS_VALID_HDOP
        | GNSS_VALID_PDOP_VDOP;
    // No course: the receiver left it empty at standstill.
    assert_eq!(fix.header.status, all);
    assert!(close(
        fix.lat_rad,
        (46.0 + 4.15257 / 60.0_f64).to_radians(),
        1e-12
    ));
    assert!(close(
        fix.lon_rad,
        (11.0 + 8.97976 / 60.0_f64).to_radians(),
        1e-12
    ));
    assert!(close(fix.height_msl_m, 372.1, 1e-9));
    assert!(close(fix.geoid_separation_m, 46.1, 1e-9));
    assert!(close(fix.height_ellipsoid_m, 418.2, 1e-9));
    assert!(close(
        fix.speed_over_ground_mps,
        0.004 * 1852.0 / 3600.0,
        1e-9
    ));
    assert_eq!(fix.sigma_ned_m, [1.7, 1.3, 2.2]);
    assert_eq!((fix.hdop, fix.pdop, fix.vdop), (0.59, 0.97, 0.77));
    assert_eq!(fix.fix_quality, FIX_QUALITY_GPS);
    assert_eq!(fix.fix_type, FIX_TYPE_3D);
    assert_eq!(fix.satellites_used, 12);
    let tod_ns = (14 * 3600 + 11 * 60 + 48) * S;
    assert_eq!(fix.utc_time_of_day_ns, tod_ns);
    // 2021-11-05 is day 18 936 since 1970-01-01.
    assert_eq!(fix.utc_unix_ns, (18_936 * 86_400 * S + tod_ns) as i64);
    // Time of validity: the RMC's first byte (its last at 10 s, minus its line time at
    // 9600 baud) minus 100 ms latency; received when the GST came, 50 ms later.
    let rmc_len = ublox_burst("141148")[0].len() as u64;
    assert_eq!(
        fix.header.host_time_ns,
        10 * S - rmc_len * 1_041_666 - 100 * MS
    );
    assert_eq!(fix.host_receive_time_ns, 10 * S + 50 * MS);
    assert_eq!(fix.header.status & GNSS_VALID_BOARD_TIME, 0);
    for (i, fix) in h.fixes.iter().enumerate() {
        fix.validate().unwrap();
        assert_eq!(fix.utc_time_of_day_ns, tod_ns + i as u64 * S);
    }
}

#[test]
fn new_time_ends_the_epoch_in_progress() {
    let mut h = Harness::new();
    // Bursts 100 ms apart, closer than the quiet gap: only the next time ends an epoch.
    for (i, t) in ["141148", "141149", "141150"].iter().enumerate() {
        h.feed_lines(&ublox_burst(t), S + i as u64 * 100 * MS);
    }
    assert_eq!(h.fixes.len(), 2);
    assert_eq!(h.assembler.counters().ended_by_new_time, 2);
    assert_eq!(
        h.fixes[1].utc_time_of_day_ns,
        (14 * 3600 + 11 * 60 + 49) * S
    );
    assert_eq!(h.fixes[1].host_receive_time_ns, S + 150 * MS);
    // The third is complete by the learned set only after three epochs, so it waits.
    h.poll(S + 250 * MS + 342 * MS);
    assert_eq!(h.fixes.len(), 3);
}

#[test]
fn quiet_gap_flushes_the_last_epoch() {
    let mut h = Harness::new();
    h.feed_lines(&ublox_burst("141148"), 10 * S);
    assert!(h.fixes.is_empty(), "the set is not learned yet");
    h.poll(10 * S + 50 * MS + 341 * MS);
    assert!(h.fixes.is_empty(), "341 ms is within the gap");
    h.poll(10 * S + 50 * MS + 342 * MS);
    assert_eq!(h.fixes.len(), 1);
    assert_eq!(h.assembler.counters().ended_by_quiet_gap, 1);
    h.poll(20 * S);
    assert_eq!(h.fixes.len(), 1, "nothing more to flush");
}

#[test]
fn gga_only_receiver_has_time_without_date_across_midnight() {
    let mut h = Harness::new();
    let times = ["235958.0", "235959.0", "000000.0", "000001.0"];
    for (i, t) in times.iter().enumerate() {
        let l = line(&format!(
            "GPGGA,{t},4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"
        ));
        h.feed(l.as_bytes(), (i as u64 + 1) * S);
    }
    h.poll(10 * S);
    let tods: Vec<u64> = h.fixes.iter().map(|f| f.utc_time_of_day_ns).collect();
    assert_eq!(tods, [86_398 * S, 86_399 * S, 0, S]);
    for fix in &h.fixes {
        fix.validate().unwrap();
        assert!(fix.header.has(GNSS_VALID_UTC_TIME | GNSS_VALID_POSITION));
        assert!(!fix.header.has(GNSS_VALID_UTC_DATE));
        assert!(!fix.header.has(GNSS_VALID_SPEED | GNSS_VALID_PDOP_VDOP));
        assert_eq!(fix.fix_type, FIX_TYPE_UNKNOWN);
    }
}

#[test]
fn date_carries_over_midnight_when_rmc_is_missing() {
    let mut h = Harness::new();
    let rmc = line("GPRMC,235959.0,A,4807.038,N,01131.000,E,0.0,,311226,,,A");
    let gga = |t: &str| {
        line(&format!(
            "GPGGA,{t},4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"
        ))
    };
    h.feed_lines(&[rmc, gga("235959.0")], S);
    // The next epoch's RMC was lost: the date rolls over with the time of day.
    h.feed(gga("000000.0").as_bytes(), 2 * S);
    h.poll(3 * S);
    assert_eq!(h.fixes.len(), 2);
    let day_2027_01_01 = 20_819_i64;
    assert_eq!(
        h.fixes[0].utc_unix_ns,
        (day_2027_01_01 * 86_400 - 1) * S as i64
    );
    assert!(h.fixes[1].header.has(GNSS_VALID_UTC_DATE));
    assert_eq!(h.fixes[1].utc_unix_ns, day_2027_01_01 * 86_400 * S as i64);
    // After a minute without an RMC the date is not carried any more.
    h.feed(gga("000200.0").as_bytes(), 122 * S);
    h.poll(123 * S);
    assert!(!h.fixes[2].header.has(GNSS_VALID_UTC_DATE));
    assert!(h.fixes[2].header.has(GNSS_VALID_UTC_TIME));
}

#[test]
fn no_fix_epoch_is_emitted_without_position() {
    let mut h = Harness::new();
    // Real no-fix output (shared/nmea/tests/real_world.rs).
    let burst = [
        line("GPRMC,075851.891,V,5611.5305,N,00302.0369,W,002.2,252.9,160411,,,N"),
        line("GPGGA,075851.891,5611.5305,N,00302.0369,W,0,00,4.8,44.0,M,52.0,M,,0000"),
        line("GPGSA,A,1,,,,,,,,,,,,,4.8,4.8,0.7"),
        line("GPVTG,252.9,T,,M,002.2,N,004.1,K,N"),
    ];
    h.feed_lines(&burst, S);
    h.poll(5 * S);
    assert_eq!(h.fixes.len(), 1);
    let fix = h.fixes[0];
    fix.validate().unwrap();
    assert!(fix.header.has(GNSS_VALID_UTC_TIME | GNSS_VALID_UTC_DATE));
    let none = GNSS_VALID_POSITION
        | GNSS_VALID_HEIGHT_MSL
        | GNSS_VALID_HEIGHT_ELLIPSOID
        | GNSS_VALID_SPEED
        | GNSS_VALID_COURSE
        | GNSS_VALID_SIGMAS;
    assert_eq!(fix.header.status & none, 0);
    assert_eq!(fix.fix_quality, FIX_QUALITY_INVALID);
    assert_eq!(fix.fix_type, FIX_TYPE_NONE);
    assert_eq!(h.assembler.counters().fixes_without_position, 1);
}

#[test]
fn implausible_content_is_flagged_not_used() {
    let mut h = Harness::new();
    // HDOP 0 with a fix, height 60 km, GGA and RMC 1.8 km apart.
    let burst = [
        line("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.0,60000.0,M,46.9,M,,"),
        line("GPRMC,123519,A,4808.038,N,01131.000,E,000.0,360.0,130998,011.3,E"),
    ];
    h.feed_lines(&burst, S);
    h.poll(5 * S);
    let fix = h.fixes[0];
    fix.validate().unwrap();
    assert!(!fix.header.has(GNSS_VALID_HDOP));
    assert!(!fix.header.has(GNSS_VALID_POSITION));
    assert!(!fix.header.has(GNSS_VALID_HEIGHT_MSL));
    assert_eq!(h.assembler.counters().implausible_fields, 2);
    // Speed and course are still the receiver's (course 360° is north).
    assert!(fix.header.has(GNSS_VALID_SPEED | GNSS_VALID_COURSE));
    assert!(close(
        fix.course_over_ground_rad,
        std::f64::consts::TAU,
        1e-12
    ));
}

#[test]
fn late_sentence_after_an_early_end_is_dropped_and_set_relearned() {
    let mut h = Harness::new();
    // A receiver that sends RMC+GGA for three epochs, then adds a GST after the GGA.
    for i in 0..3u64 {
        let t = format!("10000{i}.00");
        h.feed_lines(
            &[
                line(&format!(
                    "GPRMC,{t},A,4807.038,N,01131.000,E,0.0,,010626,,,A"
                )),
                line(&format!(
                    "GPGGA,{t},4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"
                )),
            ],
            (i + 1) * S,
        );
    }
    h.poll(3 * S + 500 * MS);
    assert_eq!(h.fixes.len(), 3);
    assert_eq!(h.assembler.learned_epoch(), Some([1, 1, 0, 0, 0]));
    h.feed_lines(
        &[
            line("GPRMC,100003.00,A,4807.038,N,01131.000,E,0.0,,010626,,,A"),
            line("GPGGA,100003.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
            line("GPGST,100003.00,1.8,,,,1.7,1.3,2.2"),
        ],
        4 * S,
    );
    assert_eq!(h.fixes.len(), 4, "emitted at the GGA");
    assert!(!h.fixes[3].header.has(GNSS_VALID_SIGMAS));
    assert_eq!(h.assembler.counters().late_sentences, 1);
    assert_eq!(h.assembler.learned_epoch(), None);
}

/// The receiver's latency and the line time pass on the receiver's clock: with a board 10×
/// faster than the host (a simulator at `--speed 10`) they must not grow tenfold.
#[test]
fn the_receiver_delay_is_taken_off_in_board_time() {
    let gga = line("GPGGA,100001.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
    let mut reader = NmeaReader::default();
    let mut assembler = FixAssembler::new(config());
    let rx_ns = 3 * S;
    reader.push_lines(gga.as_bytes(), |raw, result| {
        let sentence = result.unwrap();
        assembler.push_timed(&sentence, raw.len() + 2, rx_ns, |_, _| {});
    });
    let mut got = Vec::new();
    assembler.flush_timed(|fix, delay_ns| got.push((fix, delay_ns)));
    let (fix, delay_ns) = got[0];
    // 100 ms of latency and the line's 10 bits a byte at 9600 baud.
    let line_ns = gga.len() as u64 * 10 * S / 9600;
    assert!(delay_ns.abs_diff(100 * MS + line_ns) < 1_000, "{delay_ns}");
    assert_eq!(fix.header.host_time_ns, rx_ns - delay_ns);
    // The host at 10× the board's pace: 100 host ns per board µs.
    let mut fast = fix;
    set_board_time_after_delay(&mut fast, delay_ns, |host_ns| Some(host_ns / 100));
    let true_board_us = rx_ns / 100 - delay_ns / 1000;
    assert!(fast.board_time_us.abs_diff(true_board_us) <= 1);
    assert!(fast.header.has(GNSS_VALID_BOARD_TIME));
    // Taken off in host time the fix would be (F − 1) = 9 delays early: 1.56 s, beyond the
    // estimator's 1 s horizon.
    let mut in_host_time = fix;
    set_board_time(&mut in_host_time, |host_ns| Some(host_ns / 100));
    let early_us = true_board_us - in_host_time.board_time_us;
    assert!(early_us.abs_diff(9 * delay_ns / 1000) <= 2, "{early_us}");
    // At real time the two agree.
    let (mut a, mut b) = (fix, fix);
    set_board_time_after_delay(&mut a, delay_ns, |host_ns| Some(host_ns / 1000));
    set_board_time(&mut b, |host_ns| Some(host_ns / 1000));
    assert!(a.board_time_us.abs_diff(b.board_time_us) <= 1);
    // No mapping at the receive time: no board time.
    set_board_time_after_delay(&mut a, delay_ns, |_| None);
    assert!(!a.header.has(GNSS_VALID_BOARD_TIME));
}

#[test]
fn board_time_is_the_callers() {
    let mut fix = GnssFix::default();
    fix.header.host_time_ns = 5 * S;
    set_board_time(&mut fix, |host_ns| Some(host_ns / 1000 + 7));
    assert_eq!(fix.board_time_us, 5_000_007);
    assert!(fix.header.has(GNSS_VALID_BOARD_TIME));
    fix.validate().unwrap();
    set_board_time(&mut fix, |_| None);
    assert_eq!(fix.board_time_us, 0);
    assert!(!fix.header.has(GNSS_VALID_BOARD_TIME));
}

/// Host time of a simulated instant, ns (an offset, so early times are not near 0).
fn host_ns(t_s: f64) -> u64 {
    ((t_s + 100.0) * 1e9).round() as u64
}

/// Runs `params` (with `faults`) along the urban scenario for `duration_s`: the receiver's
/// truth per epoch, and the fixes assembled from its bytes as the host receives them.
fn urban_run(
    params: GnssParams,
    faults: NmeaFaultPlan,
    duration_s: f64,
) -> (Vec<GnssFixTruth>, Vec<GnssFix>, FixAssembler) {
    let scenario = Scenario::builtin("urban").unwrap();
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut trajectory = Trajectory::new(&scenario, identity).unwrap();
    let gnss_config = GnssConfig {
        baud: params.baud,
        latency_s: params.latency_s,
        ..GnssConfig::default()
    };
    let mut receiver = GnssReceiver::with_faults(params, faults, 7).unwrap();
    let mut assembler = FixAssembler::new(FixAssemblerConfig::from_config(&gnss_config));
    let mut reader = NmeaReader::default();
    let mut truths = Vec::new();
    let mut fixes = Vec::new();
    let mut chunks: Vec<GnssChunk> = Vec::new();
    while receiver.next_epoch_s() <= duration_s {
        let truth = trajectory.advance_to(receiver.next_epoch_s());
        chunks.clear();
        truths.push(receiver.epoch(&truth, &mut chunks).unwrap());
        for chunk in &chunks {
            // As the engine does: the bytes reach the host 1 ms after their last stop bit.
            let rx = host_ns(chunk.t_end_s + 1e-3);
            assembler.poll(rx, |fix| fixes.push(fix));
            reader.push_lines(chunk.as_bytes(), |raw, result| {
                if let Ok(sentence) = result {
                    assembler.push(&sentence, raw.len() + 2, rx, |fix| fixes.push(fix));
                }
            });
        }
    }
    assembler.flush(|fix| fixes.push(fix));
    (truths, fixes, assembler)
}

/// Checks `fix` against the receiver's report in `truth`: the position is the true antenna
/// position plus the receiver's own error, to the NMEA rounding. The time of validity may be
/// up to `lost_lead_s` late (the burst's first sentences lost to faults).
fn check_against_truth(
    fix: &GnssFix,
    truth: &GnssFixTruth,
    latency_jitter_s: f64,
    lost_lead_s: f64,
) {
    fix.validate().unwrap();
    assert_eq!(fix.utc_time_of_day_ns, truth.utc_time.nanos_of_day());
    assert_eq!(fix.header.has(GNSS_VALID_POSITION), truth.fix_valid);
    // Validity: first byte minus latency is the true time of validity plus the jitter and
    // the 1 ms USB delay.
    let tov_error_s = (fix.header.host_time_ns as f64 - host_ns(truth.t_valid_s) as f64) * 1e-9;
    assert!(
        (-latency_jitter_s - 1e-6..=latency_jitter_s + 1e-3 + 1e-6 + lost_lead_s)
            .contains(&tov_error_s),
        "time of validity off by {tov_error_s} s"
    );
    if !truth.fix_valid {
        assert!(!fix.header.has(GNSS_VALID_SPEED | GNSS_VALID_HEIGHT_MSL));
        return;
    }
    let r_n = meridian_radius_m(truth.antenna_lat_rad) + truth.antenna_height_m;
    let r_e = transverse_radius_m(truth.antenna_lat_rad) + truth.antenna_height_m;
    let north = (fix.lat_rad - truth.antenna_lat_rad) * r_n;
    let east = (fix.lon_rad - truth.antenna_lon_rad) * r_e * truth.antenna_lat_rad.cos();
    let [e_n, e_e, e_d] = truth.position_error_ned_m;
    assert!(close(north, e_n, 0.02), "north {north} vs {e_n}");
    assert!(close(east, e_e, 0.02), "east {east} vs {e_e}");
    if fix.header.has(GNSS_VALID_HEIGHT_ELLIPSOID) {
        let up = fix.height_ellipsoid_m - truth.antenna_height_m;
        assert!(close(up, -e_d, 0.02), "up {up} vs {}", -e_d);
    }
    if fix.header.has(GNSS_VALID_SIGMAS) {
        assert!(close(fix.sigma_ned_m[0], truth.horizontal_sigma_m, 0.01));
        assert!(close(fix.sigma_ned_m[2], truth.vertical_sigma_m, 0.01));
    }
    if fix.header.has(GNSS_VALID_SPEED) {
        let [v_n, v_e, _] = truth.antenna_vel_ned_mps;
        let [dv_n, dv_e, _] = truth.velocity_error_ned_mps;
        let speed = (v_n + dv_n).hypot(v_e + dv_e);
        assert!(close(fix.speed_over_ground_mps, speed, 0.01));
    }
    if fix.fix_quality != FIX_QUALITY_INVALID {
        assert_eq!(fix.satellites_used, truth.satellites_used);
    }
}

#[test]
fn urban_drive_one_fix_per_epoch_matching_truth() {
    let params = GnssParams::default();
    let jitter = params.latency_jitter_s;
    let (truths, fixes, assembler) = urban_run(params, NmeaFaultPlan::NONE, 400.0);
    assert_eq!(fixes.len(), truths.len());
    assert!(truths.iter().any(|t| !t.fix_valid), "the drive has outages");
    for (fix, truth) in fixes.iter().zip(&truths) {
        check_against_truth(fix, truth, jitter, 0.0);
        assert!(fix.header.has(GNSS_VALID_UTC_DATE | GNSS_VALID_HDOP));
        assert_eq!(fix.satellites_used, truth.satellites_used);
    }
    let c = assembler.counters();
    assert_eq!(c.fixes, truths.len() as u64);
    assert_eq!(
        c.fixes_without_position,
        truths.iter().filter(|t| !t.fix_valid).count() as u64
    );
    assert!(
        c.ended_by_complete_set > c.fixes * 9 / 10,
        "fixes go out at the end of their burst: {c:?}"
    );
    assert_eq!(c.failed_validation, 0);
}

#[test]
fn urban_drive_gga_rmc_receiver_at_10_hz() {
    let params = GnssParams {
        rate_hz: 10,
        baud: 115_200,
        sentences: SentenceSet {
            gga: true,
            rmc: true,
            vtg: false,
            gsa: false,
            gst: false,
        },
        ..GnssParams::default()
    };
    let jitter = params.latency_jitter_s;
    let (truths, fixes, _) = urban_run(params, NmeaFaultPlan::NONE, 120.0);
    assert_eq!(fixes.len(), truths.len());
    for (fix, truth) in fixes.iter().zip(&truths) {
        check_against_truth(fix, truth, jitter, 0.0);
        assert!(!fix.header.has(GNSS_VALID_SIGMAS | GNSS_VALID_PDOP_VDOP));
    }
}

#[test]
fn urban_drive_with_nmea_faults_never_gives_a_wrong_fix() {
    let params = GnssParams::default();
    let jitter = params.latency_jitter_s;
    let faults = NmeaFaultPlan {
        checksum: 0.05,
        malformed: 0.05,
        truncated: 0.05,
        garbage: 0.05,
        unsupported: 0.05,
        overlong: 0.02,
    };
    let (truths, fixes, assembler) = urban_run(params, faults, 400.0);
    let mut matched = 0;
    for fix in &fixes {
        fix.validate().unwrap();
        if !fix.header.has(GNSS_VALID_UTC_TIME) {
            // Only untimed sentences survived: nothing to place, nothing claimed.
            assert!(!fix.header.has(GNSS_VALID_POSITION));
            continue;
        }
        let truth = truths
            .iter()
            .find(|t| t.utc_time.nanos_of_day() == fix.utc_time_of_day_ns)
            .expect("a fix of an epoch that was sent");
        if fix.header.has(GNSS_VALID_POSITION) || !truth.fix_valid {
            // A burst at 9600 baud lasts under 0.6 s, with the lines faults add.
            check_against_truth(fix, truth, jitter, 0.6);
        }
        matched += 1;
    }
    // About 1 in 5 sentences is lost; an epoch is lost only when all of its timed
    // sentences are.
    assert!(
        matched > truths.len() * 95 / 100,
        "{matched} of {}",
        truths.len()
    );
    assert!(
        fixes.len() <= truths.len() + truths.len() / 50,
        "{} fixes",
        fixes.len()
    );
    let c = assembler.counters();
    eprintln!(
        "{matched} of {} epochs, {} fixes, {c:?}",
        truths.len(),
        fixes.len()
    );
    assert_eq!(c.failed_validation, 0);
    // The faults did reach the assembler: some fixes miss a group their epoch was sent with.
    let partial = fixes
        .iter()
        .filter(|f| f.header.has(GNSS_VALID_UTC_TIME) && !f.header.has(GNSS_VALID_SIGMAS))
        .count();
    assert!(partial > 10, "{partial} fixes without GST");
}

fn utc_time() -> impl Strategy<Value = Option<UtcTime>> {
    // A handful of times, so that equal and different times both come up often.
    prop_oneof![
        1 => Just(None),
        6 => (0u64..4).prop_map(|s| UtcTime::from_nanos_of_day(86_398 * S + s * S / 2)),
    ]
}

fn opt_f64() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        Just(None),
        Just(Some(0.0)),
        (-1e9..1e9f64).prop_map(|v| Some(v.abs())),
        (0.0..100f64).prop_map(Some),
    ]
}

fn signed_f64() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![Just(None), (-1e7..1e7f64).prop_map(Some)]
}

fn position() -> impl Strategy<Value = Option<LatLon>> {
    prop_oneof![
        Just(None),
        Just(LatLon::from_deg(0.0, 0.0)),
        (-90.0..=90.0f64, -180.0..=180.0f64).prop_map(|(a, b)| LatLon::from_deg(a, b)),
    ]
}

fn sentence() -> impl Strategy<Value = Sentence> {
    let gga = (
        utc_time(),
        position(),
        0u8..=8,
        opt_f64(),
        signed_f64(),
        signed_f64(),
    )
        .prop_map(|(time, position, q, hdop, alt, sep)| {
            SentenceData::Gga(Gga {
                time,
                position,
                quality: FixQuality::from_code(q).unwrap(),
                satellites_used: Some(q * 3),
                hdop,
                altitude_msl_m: alt,
                geoid_separation_m: sep,
                dgps_age_s: None,
                dgps_station_id: None,
            })
        });
    let rmc = (utc_time(), any::<bool>(), position(), opt_f64(), opt_f64()).prop_map(
        |(time, valid, position, speed, course)| {
            SentenceData::Rmc(Rmc {
                time,
                status: if valid {
                    RmcStatus::Valid
                } else {
                    RmcStatus::Warning
                },
                position,
                speed_mps: speed,
                course_true_deg: course.map(|c| c % 360.0),
                date: Date::new(2026, 12, 31),
                magnetic_variation_deg: None,
                mode: None,
            })
        },
    );
    let vtg = (opt_f64(), opt_f64()).prop_map(|(course, speed)| {
        SentenceData::Vtg(Vtg {
            course_true_deg: course.map(|c| c % 360.0),
            course_magnetic_deg: None,
            speed_mps: speed,
            mode: None,
        })
    });
    let gsa = (1u8..=3, opt_f64(), opt_f64(), opt_f64()).prop_map(|(f, pdop, hdop, vdop)| {
        SentenceData::Gsa(Gsa {
            selection: GsaSelection::Automatic,
            fix: GsaFix::from_code(f).unwrap(),
            prns: PrnList::default(),
            pdop,
            hdop,
            vdop,
            system_id: None,
        })
    });
    let gst = (utc_time(), opt_f64(), opt_f64(), opt_f64()).prop_map(|(time, n, e, d)| {
        SentenceData::Gst(Gst {
            time,
            rms_residual_m: None,
            semi_major_sigma_m: None,
            semi_minor_sigma_m: None,
            semi_major_orientation_deg: None,
            lat_sigma_m: n,
            lon_sigma_m: e,
            alt_sigma_m: d,
        })
    });
    prop_oneof![gga, rmc, vtg, gsa, gst].prop_map(|data| Sentence {
        talker: Talker::Gn,
        data,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any sentences at any times: no panic, every fix valid, never more fixes than
    /// sentences, and a flush leaves nothing behind.
    #[test]
    fn arbitrary_sentences_give_valid_fixes(
        steps in proptest::collection::vec(
            (sentence(), 0usize..200, prop_oneof![Just(0u64), 0..S, Just(u64::MAX / 4)], any::<bool>()),
            0..60,
        )
    ) {
        let mut assembler = FixAssembler::new(config());
        let mut fixes = Vec::new();
        let mut now = 0u64;
        for (sentence, len, dt, poll) in &steps {
            now = now.saturating_add(*dt);
            if *poll {
                assembler.poll(now, |fix| fixes.push(fix));
            }
            assembler.push(sentence, *len, now, |fix| fixes.push(fix));
        }
        assembler.flush(|fix| fixes.push(fix));
        prop_assert!(fixes.len() <= steps.len());
        let late = assembler.counters().late_sentences;
        prop_assert!(fixes.is_empty() == (steps.len() as u64 == late));
        for fix in &fixes {
            prop_assert!(fix.validate().is_ok(), "{:?}", fix.validate());
            prop_assert!(fix.host_receive_time_ns <= now);
            prop_assert!(fix.header.host_time_ns <= fix.host_receive_time_ns);
        }
        prop_assert_eq!(assembler.counters().fixes, fixes.len() as u64);
        prop_assert_eq!(assembler.counters().failed_validation, 0);
    }
}
