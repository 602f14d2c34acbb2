//! `validate` accepts good messages, ignores what readers must ignore, and rejects each
//! bad case with the field at fault.

// Test helpers outside #[test] fns: failing loudly is their job.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ins_messages::*;
use proptest::prelude::*;

const ALL_NAV_BITS: u32 = NAV_STATUS_ALIGNED
    | NAV_STATUS_HEADING_VALID
    | NAV_STATUS_POSITION_VALID
    | NAV_STATUS_GNSS_AIDED
    | NAV_STATUS_UTC_VALID;

fn raw() -> RawImuSample {
    let mut m = RawImuSample {
        board_time_us: 62_500,
        board_seq: 1,
        channel_count: 4,
        saturated_mask: 0b0001,
        invalid_code_mask: 0b0100,
        ..Default::default()
    };
    m.header.status = RAW_STATUS_TIME_MAPPING_VALID | RAW_STATUS_BOARD_INFO_KNOWN;
    m.volts[..4].copy_from_slice(&[2.5, 1.25, f64::NAN, 2.0]);
    m.codes[..4].copy_from_slice(&[32_768, 16_384, -1, 26_214]);
    m.volts[5] = f64::NAN; // beyond channel_count: ignored
    m
}

fn gnss() -> GnssFix {
    let mut m = GnssFix {
        host_receive_time_ns: 2_000_000_000,
        board_time_us: 1_900_000,
        utc_unix_ns: 1_700_000_000_000_000_000,
        utc_time_of_day_ns: 86_399_999_999_999,
        lat_rad: 0.85,
        lon_rad: -0.1,
        height_ellipsoid_m: 150.0,
        height_msl_m: 102.0,
        geoid_separation_m: 48.0,
        speed_over_ground_mps: 13.9,
        course_over_ground_rad: std::f64::consts::TAU,
        vel_ned_mps: [10.0, -9.6, 0.2],
        sigma_ned_m: [1.5, 1.2, 3.0],
        hdop: 0.9,
        pdop: 1.6,
        vdop: 1.3,
        fix_quality: FIX_QUALITY_DGPS,
        fix_type: FIX_TYPE_3D,
        satellites_used: 11,
        ..Default::default()
    };
    m.header.status = (GNSS_VALID_BOARD_TIME << 1) - 1; // every group valid
    m
}

fn nav() -> NavSolution {
    let mut m = NavSolution {
        board_time_us: 10_000_000,
        lat_rad: std::f64::consts::FRAC_PI_2,
        lon_rad: -std::f64::consts::PI,
        height_m: 120.0,
        origin_lat_rad: 0.85,
        origin_lon_rad: 0.1,
        origin_height_m: 100.0,
        pos_ned_m: [10.0, 20.0, -20.0],
        vel_ned_mps: [1.0, 2.0, 0.0],
        q_nav_from_body: [0.5, 0.5, 0.5, 0.5],
        roll_rad: std::f64::consts::PI,
        pitch_rad: -std::f64::consts::FRAC_PI_2,
        yaw_rad: 3.0,
        angular_rate_body_radps: [0.0, 0.0, 0.1],
        specific_force_body_mps2: [0.0, 0.0, -9.81],
        pos_ned_var_m2: [1.0, 1.0, 4.0],
        vel_ned_var_m2ps2: [0.01, 0.01, 0.04],
        attitude_var_rad2: [1e-6, 1e-6, 1e-4],
        dead_reckoning_s: 0.0,
        offset_observable_mask: 0b0011,
        sensitivity_observable_mask: 0b0001,
        channel_count: 4,
        estimator_mode: ESTIMATOR_MODE_OFFSET_SENSITIVITY,
        ..Default::default()
    };
    m.header.status = ALL_NAV_BITS;
    m.offset_v[..4].copy_from_slice(&[2.5, 2.5, 2.5, 1.65]);
    m.offset_sigma_v[..4].copy_from_slice(&[1e-3; 4]);
    m.sensitivity_drift_v_per_unit[..4].copy_from_slice(&[1e-4, 0.0, 0.0, -2e-4]);
    m.sensitivity_drift_sigma_v_per_unit[..4].copy_from_slice(&[1e-5; 4]);
    m.offset_v[4] = f64::NAN; // beyond channel_count: ignored
    m
}

fn acq() -> AcquisitionHealth {
    let mut m = AcquisitionHealth {
        imu_data_age_ns: 62_500_000,
        gnss_data_age_ns: DATA_AGE_NEVER,
        ..Default::default()
    };
    m.imu_port.state = PORT_STATE_OPEN;
    m.gnss_port.state = PORT_STATE_ERROR;
    m.clock = ClockMappingHealth {
        offset_ns: -5_000,
        drift_ppm: -12.5,
        residual_jitter_ns: 80_000.0,
        samples_in_window: 64,
        state: CLOCK_STATE_LOCKED,
        ..Default::default()
    };
    m
}

fn est() -> EstimatorHealth {
    let mut m = EstimatorHealth {
        samples_processed: 1000,
        last_gnss_pos_test_ratio: 0.3,
        last_gnss_vel_test_ratio: 1.7,
        filter_state: FILTER_STATE_RECOVERING,
        estimator_mode: ESTIMATOR_MODE_OFFSET,
        ..Default::default()
    };
    m.header.status = EST_STATUS_GNSS_UPDATE_SEEN | EST_STATUS_LAST_GNSS_REJECTED;
    m
}

/// `change` applied to the good message makes `validate` fail with `expected`.
#[track_caller]
fn rejects<T: Message>(good: T, change: impl FnOnce(&mut T), expected: MessageError) {
    assert_eq!(good.validate(), Ok(()), "the base message must be valid");
    let mut bad = good;
    change(&mut bad);
    assert_eq!(bad.validate(), Err(expected));
}

/// `change` applied to the good message leaves it valid.
#[track_caller]
fn accepts<T: Message>(good: T, change: impl FnOnce(&mut T)) {
    let mut m = good;
    change(&mut m);
    assert_eq!(m.validate(), Ok(()));
}

fn not_finite(field: &'static str) -> MessageError {
    MessageError::NotFinite { field }
}

fn out_of_range(field: &'static str) -> MessageError {
    MessageError::OutOfRange { field }
}

fn beyond(field: &'static str) -> MessageError {
    MessageError::MaskBeyondChannels { field }
}

#[test]
fn good_messages_pass() {
    assert_eq!(raw().validate(), Ok(()));
    assert_eq!(gnss().validate(), Ok(()));
    assert_eq!(nav().validate(), Ok(()));
    assert_eq!(acq().validate(), Ok(()));
    assert_eq!(est().validate(), Ok(()));
}

#[test]
fn header_kind_and_version_are_checked() {
    rejects(
        nav(),
        |m| m.header.message_kind = MESSAGE_KIND_GNSS_FIX,
        MessageError::WrongKind {
            expected: MESSAGE_KIND_NAV_SOLUTION,
            found: MESSAGE_KIND_GNSS_FIX,
        },
    );
    rejects(
        raw(),
        |m| m.header.layout_version = LAYOUT_VERSION + 1,
        MessageError::WrongLayoutVersion {
            expected: LAYOUT_VERSION,
            found: LAYOUT_VERSION + 1,
        },
    );
    rejects(
        est(),
        |m| m.header.message_kind = 0,
        MessageError::WrongKind {
            expected: MESSAGE_KIND_ESTIMATOR_HEALTH,
            found: 0,
        },
    );
}

#[test]
fn reserved_fields_and_unknown_status_bits_are_ignored() {
    accepts(raw(), |m| {
        m._reserved0 = 0xFF;
        m._reserved1 = u32::MAX;
        m.header.status |= 1 << 31;
        m.board_flags = u16::MAX;
    });
    accepts(gnss(), |m| {
        m._reserved0 = 1;
        m.header.status |= 0xFFFF_0000;
    });
    accepts(nav(), |m| {
        m._reserved0 = 0xBEEF;
        m.header.status |= 1 << 30;
    });
    accepts(acq(), |m| {
        m.imu_port._reserved0 = 1;
        m.gnss_port._reserved1 = 2;
        m.clock._reserved1 = 3;
    });
    accepts(est(), |m| {
        m._reserved0 = 1;
        m._reserved1 = 2;
    });
}

#[test]
fn raw_sample_bad_cases() {
    rejects(
        raw(),
        |m| m.channel_count = 0,
        MessageError::ChannelCount(0),
    );
    rejects(
        raw(),
        |m| m.channel_count = 17,
        MessageError::ChannelCount(17),
    );
    rejects(
        raw(),
        |m| m.saturated_mask = 1 << 4,
        beyond("saturated_mask"),
    );
    rejects(
        raw(),
        |m| m.invalid_code_mask = 1 << 15,
        beyond("invalid_code_mask"),
    );
    rejects(raw(), |m| m.volts[3] = f64::INFINITY, not_finite("volts"));
    rejects(raw(), |m| m.volts[0] = f64::NAN, not_finite("volts"));
    // 16 channels: every mask bit is in range.
    accepts(raw(), |m| {
        m.channel_count = 16;
        m.saturated_mask = u16::MAX;
        m.invalid_code_mask = u16::MAX;
    });
    // Without BOARD_INFO there are no volts to check.
    accepts(raw(), |m| {
        m.header.status &= !RAW_STATUS_BOARD_INFO_KNOWN;
        m.volts = [f64::NAN; MAX_CHANNELS];
    });
}

#[test]
fn gnss_fix_bad_cases() {
    rejects(gnss(), |m| m.fix_quality = 9, out_of_range("fix_quality"));
    rejects(gnss(), |m| m.fix_type = 4, out_of_range("fix_type"));
    rejects(gnss(), |m| m.lat_rad = 1.6, out_of_range("lat_rad"));
    rejects(gnss(), |m| m.lat_rad = f64::NAN, not_finite("lat_rad"));
    rejects(gnss(), |m| m.lon_rad = -3.2, out_of_range("lon_rad"));
    rejects(
        gnss(),
        |m| m.height_msl_m = f64::INFINITY,
        not_finite("height_msl_m"),
    );
    rejects(
        gnss(),
        |m| m.height_ellipsoid_m = f64::NAN,
        not_finite("height_ellipsoid_m"),
    );
    rejects(
        gnss(),
        |m| m.geoid_separation_m = f64::NAN,
        not_finite("geoid_separation_m"),
    );
    rejects(
        gnss(),
        |m| m.speed_over_ground_mps = -0.1,
        out_of_range("speed_over_ground_mps"),
    );
    rejects(
        gnss(),
        |m| m.course_over_ground_rad = 6.3,
        out_of_range("course_over_ground_rad"),
    );
    rejects(
        gnss(),
        |m| m.course_over_ground_rad = -0.01,
        out_of_range("course_over_ground_rad"),
    );
    rejects(
        gnss(),
        |m| m.vel_ned_mps[2] = f64::NAN,
        not_finite("vel_ned_mps"),
    );
    rejects(
        gnss(),
        |m| m.sigma_ned_m[1] = -1.0,
        out_of_range("sigma_ned_m"),
    );
    rejects(gnss(), |m| m.hdop = f32::NAN, not_finite("hdop"));
    rejects(gnss(), |m| m.pdop = -1.0, out_of_range("pdop"));
    rejects(gnss(), |m| m.vdop = f32::INFINITY, not_finite("vdop"));
    rejects(
        gnss(),
        |m| m.utc_time_of_day_ns = 86_401_000_000_000,
        out_of_range("utc_time_of_day_ns"),
    );
}

#[test]
fn gnss_fields_without_their_validity_bit_are_not_checked() {
    accepts(gnss(), |m| {
        m.header.status = 0;
        m.lat_rad = f64::NAN;
        m.lon_rad = 100.0;
        m.height_msl_m = f64::NAN;
        m.height_ellipsoid_m = f64::NAN;
        m.geoid_separation_m = f64::NAN;
        m.speed_over_ground_mps = -1.0;
        m.course_over_ground_rad = f64::NAN;
        m.vel_ned_mps = [f64::NAN; 3];
        m.sigma_ned_m = [-1.0; 3];
        m.hdop = f32::NAN;
        m.pdop = f32::NAN;
        m.vdop = f32::NAN;
        m.utc_time_of_day_ns = u64::MAX;
    });
}

#[test]
fn nav_solution_bad_cases() {
    rejects(
        nav(),
        |m| m.channel_count = 0,
        MessageError::ChannelCount(0),
    );
    rejects(
        nav(),
        |m| m.channel_count = 255,
        MessageError::ChannelCount(255),
    );
    rejects(
        nav(),
        |m| m.offset_observable_mask = 1 << 4,
        beyond("offset_observable_mask"),
    );
    rejects(
        nav(),
        |m| m.sensitivity_observable_mask = 0x8000,
        beyond("sensitivity_observable_mask"),
    );
    rejects(
        nav(),
        |m| m.estimator_mode = 4,
        out_of_range("estimator_mode"),
    );
    rejects(nav(), |m| m.lat_rad = -1.6, out_of_range("lat_rad"));
    rejects(nav(), |m| m.lon_rad = 3.15, out_of_range("lon_rad"));
    rejects(nav(), |m| m.height_m = f64::NAN, not_finite("height_m"));
    rejects(
        nav(),
        |m| m.origin_lat_rad = f64::NAN,
        not_finite("origin_lat_rad"),
    );
    rejects(
        nav(),
        |m| m.origin_lon_rad = 4.0,
        out_of_range("origin_lon_rad"),
    );
    rejects(
        nav(),
        |m| m.origin_height_m = f64::INFINITY,
        not_finite("origin_height_m"),
    );
    rejects(
        nav(),
        |m| m.pos_ned_m[0] = f64::NAN,
        not_finite("pos_ned_m"),
    );
    rejects(
        nav(),
        |m| m.vel_ned_mps[1] = f64::NEG_INFINITY,
        not_finite("vel_ned_mps"),
    );
    rejects(
        nav(),
        |m| m.q_nav_from_body = [0.5; 4].map(|c| c * 1.01),
        out_of_range("q_nav_from_body"),
    );
    rejects(
        nav(),
        |m| m.q_nav_from_body = [0.0; 4],
        out_of_range("q_nav_from_body"),
    );
    rejects(
        nav(),
        |m| m.q_nav_from_body[3] = f64::NAN,
        not_finite("q_nav_from_body"),
    );
    rejects(nav(), |m| m.roll_rad = 3.2, out_of_range("roll_rad"));
    rejects(nav(), |m| m.pitch_rad = 1.6, out_of_range("pitch_rad"));
    rejects(nav(), |m| m.yaw_rad = -3.2, out_of_range("yaw_rad"));
    rejects(nav(), |m| m.yaw_rad = f64::NAN, not_finite("yaw_rad"));
    rejects(
        nav(),
        |m| m.angular_rate_body_radps[2] = f64::NAN,
        not_finite("angular_rate_body_radps"),
    );
    rejects(
        nav(),
        |m| m.specific_force_body_mps2[0] = f64::INFINITY,
        not_finite("specific_force_body_mps2"),
    );
    rejects(
        nav(),
        |m| m.pos_ned_var_m2[2] = -1e-9,
        out_of_range("pos_ned_var_m2"),
    );
    rejects(
        nav(),
        |m| m.vel_ned_var_m2ps2[0] = f64::NAN,
        not_finite("vel_ned_var_m2ps2"),
    );
    rejects(
        nav(),
        |m| m.attitude_var_rad2[1] = -1.0,
        out_of_range("attitude_var_rad2"),
    );
    rejects(nav(), |m| m.offset_v[3] = f64::NAN, not_finite("offset_v"));
    rejects(
        nav(),
        |m| m.offset_sigma_v[0] = -1.0,
        out_of_range("offset_sigma_v"),
    );
    rejects(
        nav(),
        |m| m.sensitivity_drift_v_per_unit[1] = f64::INFINITY,
        not_finite("sensitivity_drift_v_per_unit"),
    );
    rejects(
        nav(),
        |m| m.sensitivity_drift_sigma_v_per_unit[2] = -1e-6,
        out_of_range("sensitivity_drift_sigma_v_per_unit"),
    );
    rejects(
        nav(),
        |m| m.dead_reckoning_s = -1.0,
        out_of_range("dead_reckoning_s"),
    );
    rejects(
        nav(),
        |m| m.dead_reckoning_s = f64::INFINITY,
        not_finite("dead_reckoning_s"),
    );
    // Per-channel entries beyond channel_count are not read.
    accepts(nav(), |m| {
        m.offset_sigma_v[15] = -1.0;
        m.sensitivity_drift_v_per_unit[4] = f64::NAN;
    });
    // A quaternion normalised in f64 is well inside the tolerance.
    accepts(nav(), |m| {
        let q = [0.3, -0.2, 0.9, 0.1];
        let n = q.iter().map(|c: &f64| c * c).sum::<f64>().sqrt();
        m.q_nav_from_body = q.map(|c| c / n);
    });
}

#[test]
fn acquisition_health_bad_cases() {
    rejects(
        acq(),
        |m| m.imu_port.state = 5,
        out_of_range("imu_port.state"),
    );
    rejects(
        acq(),
        |m| m.gnss_port.state = u8::MAX,
        out_of_range("gnss_port.state"),
    );
    rejects(acq(), |m| m.clock.state = 3, out_of_range("clock.state"));
    rejects(
        acq(),
        |m| m.clock.drift_ppm = f64::NAN,
        not_finite("clock.drift_ppm"),
    );
    rejects(
        acq(),
        |m| m.clock.residual_jitter_ns = -1.0,
        out_of_range("clock.residual_jitter_ns"),
    );
}

#[test]
fn estimator_health_bad_cases() {
    rejects(est(), |m| m.filter_state = 4, out_of_range("filter_state"));
    rejects(
        est(),
        |m| m.estimator_mode = 4,
        out_of_range("estimator_mode"),
    );
    rejects(
        est(),
        |m| m.last_gnss_pos_test_ratio = -0.5,
        out_of_range("last_gnss_pos_test_ratio"),
    );
    rejects(
        est(),
        |m| m.last_gnss_vel_test_ratio = f64::NAN,
        not_finite("last_gnss_vel_test_ratio"),
    );
    // Without a GNSS update the ratios mean nothing and are not checked.
    accepts(est(), |m| {
        m.header.status = 0;
        m.last_gnss_pos_test_ratio = f64::NAN;
    });
}

#[test]
fn errors_name_the_field() {
    assert_eq!(not_finite("volts").to_string(), "`volts` is not finite");
    assert_eq!(
        MessageError::ChannelCount(17).to_string(),
        "channel count 17 outside 1..=16"
    );
}

/// Bytes from anywhere (another process, a recording, a fuzzer) never make `validate`
/// panic, and survive `from_bytes` / `as_bytes` unchanged.
fn hostile_bytes<T: Message>(
    bytes: &[u8],
    from: fn(&[u8]) -> Result<T, LengthError>,
    to: fn(&T) -> &[u8],
) {
    let m = from(bytes).unwrap();
    let _ = m.validate();
    assert_eq!(to(&m), bytes);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn any_bytes_are_safe_to_validate(seed in proptest::collection::vec(any::<u8>(), 848)) {
        hostile_bytes(&seed[..248], RawImuSample::from_bytes, RawImuSample::as_bytes);
        hostile_bytes(&seed[..184], GnssFix::from_bytes, GnssFix::as_bytes);
        hostile_bytes(&seed[..848], NavSolution::from_bytes, NavSolution::as_bytes);
        hostile_bytes(&seed[..392], AcquisitionHealth::from_bytes, AcquisitionHealth::as_bytes);
        hostile_bytes(&seed[..168], EstimatorHealth::from_bytes, EstimatorHealth::as_bytes);
    }

    #[test]
    fn header_values_never_matter_beyond_kind_and_version(
        seq in any::<u64>(),
        host in any::<u64>(),
        publish in any::<u64>(),
        extra_status in any::<u32>(),
    ) {
        let mut m = nav();
        m.header.seq = seq;
        m.header.host_time_ns = host;
        m.header.publish_host_time_ns = publish;
        m.header.status |= extra_status;
        prop_assert_eq!(m.validate(), Ok(()));
    }

    #[test]
    fn kinds_and_versions_other_than_ours_are_rejected(kind in any::<u16>(), version in any::<u16>()) {
        let mut m = gnss();
        m.header.message_kind = kind;
        m.header.layout_version = version;
        prop_assert_eq!(m.validate().is_ok(), kind == MESSAGE_KIND_GNSS_FIX && version == LAYOUT_VERSION);
    }

    #[test]
    fn channel_masks_are_checked_against_the_channel_count(n in 1_u8..=16, mask in any::<u16>()) {
        let mut m = raw();
        m.channel_count = n;
        m.volts = [1.0; MAX_CHANNELS];
        m.saturated_mask = mask;
        m.invalid_code_mask = 0;
        let fits = u32::from(mask) < (1_u32 << n);
        prop_assert_eq!(m.validate().is_ok(), fits);
    }
}
