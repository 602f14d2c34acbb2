//! ins-ipc over real shared memory, each test in its own iceoryx2 prefix.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)] // test code

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::time::Duration;

use ins_config::Iceoryx2Config;
use ins_ipc::{
    IpcError, Receiver, Sender, ServiceLimits, create_node, iceoryx2_config, is_valid_prefix,
    unique_test_prefix,
};
use ins_messages::{AcquisitionHealth, RawImuSample};
use proptest::prelude::*;

/// A configuration for `prefix` in which iceoryx2 itself never removes dead nodes (its
/// defaults do, on node creation and service opening): what is removed then, `create_node`
/// removed.
fn config_without_automatic_cleanup(prefix: &str) -> iceoryx2::config::Config {
    let mut config = iceoryx2_config(&Iceoryx2Config::default(), Some(prefix)).unwrap();
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    config.global.service.cleanup_dead_nodes_on_open = false;
    config
}

fn config(tag: &str) -> iceoryx2::config::Config {
    iceoryx2_config(&Iceoryx2Config::default(), Some(&unique_test_prefix(tag))).unwrap()
}

fn sample(board_time_us: u64) -> RawImuSample {
    RawImuSample {
        board_time_us,
        channel_count: 1,
        ..RawImuSample::default()
    }
}

#[test]
fn samples_arrive_in_order_with_stamped_sequence() {
    let config = config("order");
    let node = create_node(&config, "test-node").unwrap();
    let rx =
        Receiver::<RawImuSample>::open_or_create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    let mut tx = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    for t in 0..100 {
        let sent = tx.publish(sample(t * 1000)).unwrap();
        assert_eq!(sent.header.seq, t);
        assert!(sent.header.publish_host_time_ns > 0);
    }
    assert_eq!(tx.next_seq(), 100);
    rx.wait(Duration::from_secs(5)).unwrap();
    let mut got = Vec::new();
    let n = rx
        .drain_valid(|s| got.push(*s), |_, e| panic!("rejected: {e}"))
        .unwrap();
    assert_eq!(n, 100);
    let times: Vec<u64> = got.iter().map(|s| s.board_time_us).collect();
    assert_eq!(times, (0..100).map(|t| t * 1000).collect::<Vec<_>>());
    let seqs: Vec<u64> = got.iter().map(|s| s.header.seq).collect();
    assert_eq!(seqs, (0..100).collect::<Vec<_>>());
    // Nothing left, and the events were consumed with the samples.
    assert_eq!(rx.drain(|_| {}).unwrap(), 0);
}

#[test]
fn invalid_payloads_are_handed_to_the_invalid_callback() {
    let config = config("invalid");
    let node = create_node(&config, "test-node").unwrap();
    let rx =
        Receiver::<RawImuSample>::open_or_create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    let tx = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    let mut bad = sample(1);
    bad.channel_count = 0;
    tx.send_copy(bad).unwrap();
    tx.send_copy(sample(2)).unwrap();
    let (mut valid, mut invalid) = (Vec::new(), Vec::new());
    rx.drain_valid(
        |s| valid.push(s.board_time_us),
        |s, _| invalid.push(s.board_time_us),
    )
    .unwrap();
    assert_eq!(valid, [2]);
    assert_eq!(invalid, [1]);
}

#[test]
fn loan_publish_stamps_like_publish() {
    let config = config("loan");
    let node = create_node(&config, "test-node").unwrap();
    let rx =
        Receiver::<AcquisitionHealth>::open_or_create(&node, "t/h", ServiceLimits::LATEST).unwrap();
    let mut tx = Sender::<AcquisitionHealth>::create(&node, "t/h", ServiceLimits::LATEST).unwrap();
    tx.loan_publish(|h| h.imu_data_age_ns = 7).unwrap();
    tx.loan_publish(|h| h.imu_data_age_ns = 8).unwrap();
    let mut got = Vec::new();
    rx.drain(|h| got.push((h.header.seq, h.imu_data_age_ns, h.validate().is_ok())))
        .unwrap();
    assert_eq!(got, [(0, 7, true), (1, 8, true)]);
}

#[test]
fn a_late_joiner_gets_the_latest_state() {
    let config = config("late");
    let node = create_node(&config, "test-node").unwrap();
    let mut tx = Sender::<AcquisitionHealth>::create(&node, "t/h", ServiceLimits::LATEST).unwrap();
    tx.publish(AcquisitionHealth::default()).unwrap();
    tx.publish(AcquisitionHealth::default()).unwrap();
    let rx =
        Receiver::<AcquisitionHealth>::open_or_create(&node, "t/h", ServiceLimits::LATEST).unwrap();
    // History is delivered when the publisher next updates its connections: on its next send.
    tx.publish(AcquisitionHealth::default()).unwrap();
    let mut seqs = Vec::new();
    rx.drain(|h| seqs.push(h.header.seq)).unwrap();
    assert_eq!(seqs, [1, 2]);
}

#[test]
fn a_second_live_publisher_is_refused() {
    let config = config("second");
    let node = create_node(&config, "test-node").unwrap();
    let _tx = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    let second = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM);
    assert!(
        matches!(second, Err(IpcError::Publisher { .. })),
        "{second:?}"
    );
}

#[test]
fn bad_names_are_errors() {
    let cfg = Iceoryx2Config::default();
    for prefix in ["", ".", "..", "a/b", "with space", &"x".repeat(33)] {
        let err = iceoryx2_config(&cfg, Some(prefix)).unwrap_err();
        assert!(
            matches!(err, IpcError::InvalidName { what: "prefix", .. }),
            "{err}"
        );
    }
    let config = config("names");
    assert!(matches!(
        create_node(&config, &"n".repeat(300)),
        Err(IpcError::InvalidName { .. })
    ));
    let node = create_node(&config, "ok").unwrap();
    assert!(matches!(
        Sender::<RawImuSample>::create(&node, "", ServiceLimits::STREAM),
        Err(IpcError::InvalidName { .. })
    ));
}

#[test]
fn the_override_prefix_wins_over_the_configured_one() {
    let cfg = Iceoryx2Config {
        prefix: Some("fromfile".to_owned()),
        ..Iceoryx2Config::default()
    };
    let from_file = iceoryx2_config(&cfg, None).unwrap();
    assert_eq!(from_file.global.prefix.to_string(), "fromfile");
    let overridden = iceoryx2_config(&cfg, Some("cli")).unwrap();
    assert_eq!(overridden.global.prefix.to_string(), "cli");
}

#[test]
fn a_missing_config_file_is_an_error() {
    let cfg = Iceoryx2Config {
        config_file: Some("/nonexistent/iceoryx2.toml".into()),
        ..Iceoryx2Config::default()
    };
    assert!(matches!(
        iceoryx2_config(&cfg, None),
        Err(IpcError::ConfigFile { .. })
    ));
}

/// Run by `a_crashed_publisher_is_cleaned_up` in a child process: holds a publisher until
/// killed.
#[test]
#[ignore = "child process of a_crashed_publisher_is_cleaned_up"]
fn child_holds_a_publisher() {
    let Ok(prefix) = std::env::var("INS_IPC_TEST_PREFIX") else {
        return;
    };
    let config = config_without_automatic_cleanup(&prefix);
    let node = create_node(&config, "doomed").unwrap();
    let _tx = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    println!("ready");
    std::thread::sleep(Duration::from_secs(60));
}

#[test]
fn a_crashed_publisher_is_cleaned_up() {
    let prefix = unique_test_prefix("crash");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_holds_a_publisher",
            "--ignored",
            "--nocapture",
        ])
        .env("INS_IPC_TEST_PREFIX", &prefix)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    assert!(lines.any(|l| l.is_ok_and(|l| l.contains("ready"))));
    let config = config_without_automatic_cleanup(&prefix);
    {
        // While it lives, its publisher holds the one slot.
        let node = create_node(&config, "survivor").unwrap();
        let second = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM);
        assert!(
            matches!(second, Err(IpcError::Publisher { .. })),
            "{second:?}"
        );
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let node = create_node(&config, "survivor").unwrap();
    let tx = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM);
    assert!(tx.is_ok(), "{tx:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn unique_prefixes_are_valid_and_distinct(tag in ".{0,40}") {
        let a = unique_test_prefix(&tag);
        let b = unique_test_prefix(&tag);
        prop_assert!(is_valid_prefix(&a), "{a:?}");
        prop_assert_ne!(a, b);
    }
}

#[test]
fn an_iceoryx2_config_file_is_read_and_the_override_still_wins() {
    let dir = std::env::temp_dir().join(unique_test_prefix("cfgfile"));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("iceoryx2.toml");
    std::fs::write(&path, "[global]\nprefix = \"fromtoml\"\n").unwrap();
    let cfg = Iceoryx2Config {
        config_file: Some(path),
        ..Iceoryx2Config::default()
    };
    let config = iceoryx2_config(&cfg, None).unwrap();
    assert_eq!(config.global.prefix.to_string(), "fromtoml");
    let config = iceoryx2_config(&cfg, Some("over")).unwrap();
    assert_eq!(config.global.prefix.to_string(), "over");
    std::fs::write(dir.join("iceoryx2.toml"), "[global\nnot toml").unwrap();
    assert!(matches!(
        iceoryx2_config(&cfg, None),
        Err(IpcError::ConfigFile { .. })
    ));
    std::fs::remove_dir_all(dir).unwrap();
}
