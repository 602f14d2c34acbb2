//! The gpsd report reader without a connection: reports split anywhere, junk, overlong lines,
//! the ISO 8601 times gpsd writes; property tests that nothing panics and every fix validates.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)] // test code

use ins_acquisition::gpsd::{GpsdReader, MAX_LINE_BYTES, parse_iso8601_utc};
use ins_messages::{GNSS_VALID_HDOP, GNSS_VALID_POSITION, GnssFix};
use proptest::prelude::*;

const TPV: &str = r#"{"class":"TPV","mode":2,"time":"2026-06-01T23:59:60.5Z","lat":-33.9,"lon":151.2,"speed":0.0}"#;
const SKY: &str = r#"{"class":"SKY","hdop":1.5,"pdop":2.5,"vdop":2.0,"uSat":7}"#;

fn push_all(reader: &mut GpsdReader, bytes: &[u8], split: usize) -> Vec<GnssFix> {
    let mut fixes = Vec::new();
    let split = split.min(bytes.len());
    reader.push(&bytes[..split], 1_000_000_000, |f| fixes.push(f));
    reader.push(&bytes[split..], 2_000_000_000, |f| fixes.push(f));
    fixes
}

#[test]
fn a_split_report_is_one_fix_and_sky_fills_the_dops() {
    for split in [0, 1, 40, TPV.len(), TPV.len() + 1] {
        let mut reader = GpsdReader::new(50_000_000);
        let text = format!("{SKY}\n{TPV}\n");
        let fixes = push_all(&mut reader, text.as_bytes(), SKY.len() + 1 + split);
        assert_eq!(fixes.len(), 1);
        let f = &fixes[0];
        assert!(f.header.has(GNSS_VALID_POSITION | GNSS_VALID_HDOP));
        assert_eq!(f.hdop, 1.5);
        assert_eq!(f.satellites_used, 7);
        assert!((f.lat_rad.to_degrees() + 33.9).abs() < 1e-12);
        // 2D: no heights.
        assert_eq!(f.height_msl_m, 0.0);
        // The leap second: the first second of the next day, half a second in.
        let (unix, tod) = parse_iso8601_utc("2026-06-02T00:00:00.5Z").unwrap();
        assert_eq!(f.utc_unix_ns, unix);
        assert_eq!(f.utc_time_of_day_ns, 86_400_500_000_000);
        assert_eq!(tod, 500_000_000);
        // Received with the read that held its line end.
        let rx_ns = if split > TPV.len() {
            1_000_000_000
        } else {
            2_000_000_000
        };
        assert_eq!(f.host_receive_time_ns, rx_ns);
        assert_eq!(f.header.host_time_ns, rx_ns - 50_000_000);
        assert!(f.validate().is_ok());
    }
}

#[test]
fn junk_and_overlong_lines_are_counted_and_what_follows_is_read() {
    let mut reader = GpsdReader::new(0);
    let overlong = vec![b'{'; MAX_LINE_BYTES + 10];
    let mut fixes = Vec::new();
    let mut push = |b: &[u8]| reader.push(b, 5, |f| fixes.push(f));
    push(b"garbage\n{\"class\":1}\n\n");
    push(&overlong);
    push(b"\n");
    push(br#"{"class":"TPV","mode":9}"#);
    push(b"\n");
    push(TPV.as_bytes());
    push(b"\r\n");
    let c = *reader.counters();
    assert_eq!(fixes.len(), 1);
    assert_eq!(
        (c.malformed, c.overlong_lines, c.tpv, c.lines),
        (3, 1, 1, 4)
    );
}

#[test]
fn times_gpsd_writes() {
    assert_eq!(parse_iso8601_utc("1970-01-01T00:00:00Z"), Some((0, 0)));
    assert_eq!(
        parse_iso8601_utc("2000-03-01T12:30:15.123456789Z"),
        Some((951_913_815_123_456_789, 45_015_123_456_789))
    );
    for bad in [
        "",
        "2026-06-01",
        "2026-06-01T10:00:00",
        "2026-13-01T10:00:00Z",
        "2026-06-01T24:00:00Z",
        "2026-06-01T10:60:00Z",
        "2026-06-01T10:00:61Z",
        "2026-06-01T10:00:00.Z",
        "2026-06-01T10:00:00+01:00",
        "２026-06-01T10:00:00Z",
    ] {
        assert_eq!(parse_iso8601_utc(bad), None, "{bad:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_bytes_never_panic_and_every_fix_validates(
        parts in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..200), 0..20),
    ) {
        let mut reader = GpsdReader::new(1);
        for part in &parts {
            reader.push(part, 7, |f| assert!(f.validate().is_ok(), "{f:?}"));
        }
    }

    #[test]
    fn tpv_reports_with_any_numbers_give_valid_fixes_or_none(
        mode in 0_u8..5, status in 0_u8..10,
        lat in proptest::num::f64::ANY, lon in proptest::num::f64::ANY,
        alt in -1e6_f64..1e6, speed in -10.0_f64..1e4, track in -10.0_f64..400.0,
        ep in -1.0_f64..1e6, hdop in -1.0_f64..2e3,
    ) {
        let num = |x: f64| if x.is_finite() { format!("{x}") } else { "null".to_owned() };
        let line = format!(
            "{{\"class\":\"SKY\",\"hdop\":{}}}\n{{\"class\":\"TPV\",\"mode\":{mode},\"status\":{status},\
             \"lat\":{},\"lon\":{},\"altMSL\":{alt},\"altHAE\":{alt},\"speed\":{speed},\"track\":{track},\
             \"epx\":{ep},\"epy\":{ep},\"epv\":{ep},\"time\":\"2026-06-01T10:00:00Z\"}}\n",
            num(hdop), num(lat), num(lon)
        );
        let mut reader = GpsdReader::new(0);
        let mut fixes = Vec::new();
        reader.push(line.as_bytes(), 1, |f| fixes.push(f));
        prop_assert!(fixes.len() <= 1);
        for f in &fixes {
            prop_assert!(f.validate().is_ok(), "{f:?}");
        }
    }

    #[test]
    fn consecutive_seconds_are_one_second_apart(day in 0_i64..40_000, second in 0_u32..86_399) {
        let date = |d: i64, s: u32| {
            let secs = d * 86_400 + i64::from(s);
            let days = secs.div_euclid(86_400);
            let tod = secs.rem_euclid(86_400);
            // Civil date of `days` since 1970 (Hinnant's civil_from_days).
            let z = days + 719_468;
            let era = z.div_euclid(146_097);
            let doe = z - era * 146_097;
            let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
            let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
            let mp = (5 * doy + 2) / 153;
            let dd = doy - (153 * mp + 2) / 5 + 1;
            let mm = if mp < 10 { mp + 3 } else { mp - 9 };
            let yy = yoe + era * 400 + i64::from(mm <= 2);
            format!("{yy:04}-{mm:02}-{dd:02}T{:02}:{:02}:{:02}Z", tod / 3600, tod / 60 % 60, tod % 60)
        };
        let (a, _) = parse_iso8601_utc(&date(day, second)).unwrap();
        let (b, _) = parse_iso8601_utc(&date(day, second + 1)).unwrap();
        prop_assert_eq!(b - a, 1_000_000_000);
        prop_assert_eq!(a, (day * 86_400 + i64::from(second)) * 1_000_000_000);
    }
}
