//! The installation files in `deploy/` say what they must: the iceoryx2 configuration loads
//! with the installation's prefix and root, the units are `Type=notify` with a watchdog and the
//! settings iceoryx2 needs under systemd, and `systemd-analyze verify` accepts them where it is
//! available.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::path::Path;

const DEPLOY: &str = env!("CARGO_MANIFEST_DIR");
const SERVICES: [&str; 3] = [
    "ins-acquisition.service",
    "ins-estimator.service",
    "ins-publisher.service",
];

fn read(path: &str) -> String {
    std::fs::read_to_string(Path::new(DEPLOY).join(path)).unwrap()
}

/// The `key=value` lines of a unit file (comments aside).
fn settings(text: &str) -> Vec<(String, String)> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.trim().to_owned(), v.trim().to_owned()))
        .collect()
}

#[test]
fn the_iceoryx2_configuration_loads_with_its_own_prefix() {
    let cfg = ins_config::Iceoryx2Config {
        config_file: Some(Path::new(DEPLOY).join("iceoryx2.toml")),
        ..Default::default()
    };
    let config = ins_ipc::iceoryx2_config(&cfg, None).unwrap();
    assert_eq!(ins_deploy::shm::prefix(&config), "ins_");
    assert_eq!(
        ins_deploy::shm::root_dir(&config),
        Path::new("/run/ins/iceoryx2/")
    );
    assert!(config.global.node.cleanup_dead_nodes_on_creation);
}

#[test]
fn the_units_are_notify_with_a_watchdog_and_what_iceoryx2_needs() {
    for unit in SERVICES {
        let s = settings(&read(&format!("systemd/{unit}")));
        let has = |k: &str, v: &str| s.iter().any(|(a, b)| a == k && b == v);
        let key = |k: &str| s.iter().any(|(a, _)| a == k);
        for (k, v) in [
            ("Type", "notify"),
            ("Restart", "on-failure"),
            ("User", "ins"),
            ("Group", "ins"),
            ("UMask", "0007"),
            ("RemoveIPC", "no"),
            ("PrivateIPC", "no"),
            ("NoNewPrivileges", "yes"),
            ("ProtectSystem", "strict"),
            ("DevicePolicy", "closed"),
            ("RestrictAddressFamilies", "AF_UNIX"),
        ] {
            assert!(has(k, v), "{unit}: {k}={v}");
        }
        assert!(key("WatchdogSec"), "{unit}: WatchdogSec");
        assert!(!key("DynamicUser"), "{unit}: DynamicUser");
        assert!(
            s.iter()
                .any(|(k, v)| k == "ReadWritePaths" && v.contains("/dev/shm")),
            "{unit}: /dev/shm writable"
        );
        assert!(
            s.iter()
                .any(|(k, v)| k == "ExecStart" && v.contains("--config /etc/ins/ins.toml")),
            "{unit}: ExecStart"
        );
    }
    // The ports' group is the daemon's alone, not the consumers'.
    for unit in ["ins-acquisition.service", "ins-publisher.service"] {
        let s = settings(&read(&format!("systemd/{unit}")));
        assert!(
            s.iter()
                .any(|(k, v)| k == "SupplementaryGroups" && v == "dialout"),
            "{unit}: SupplementaryGroups=dialout"
        );
    }
    let acq = settings(&read("systemd/ins-acquisition.service"));
    assert!(
        acq.iter()
            .any(|(k, v)| k == "DeviceAllow" && v.starts_with("/dev/ins-dsp"))
    );
    let gpsd = settings(&read("systemd/ins-acquisition.service.d/gpsd.conf"));
    assert!(
        gpsd.iter()
            .any(|(k, v)| k == "RestrictAddressFamilies" && v.contains("AF_INET"))
    );
    assert!(
        gpsd.iter()
            .any(|(k, v)| k == "IPAddressAllow" && v == "localhost")
    );
}

#[test]
fn the_udev_rule_names_the_board_and_lowers_the_latency_timer() {
    let rules = read("udev/99-ins.rules");
    assert!(rules.contains("SYMLINK+=\"ins-dsp\""));
    assert!(rules.contains("ATTR{latency_timer}=\"1\""));
}

#[test]
fn systemd_analyze_verify_accepts_the_units() {
    let dir = Path::new(DEPLOY).join("systemd");
    let mut command = std::process::Command::new("systemd-analyze");
    command.arg("verify").current_dir(&dir);
    for u in SERVICES.iter().chain(&["ins.target"]) {
        command.arg(u);
    }
    let Ok(out) = command.output() else {
        eprintln!("systemd-analyze is not installed: the units are not verified");
        return;
    };
    let text =
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
    // The programs are not installed here: that one complaint is expected.
    let problems: Vec<&str> = text
        .lines()
        .filter(|l| !l.contains("is not executable") && !l.trim().is_empty())
        .collect();
    assert!(problems.is_empty(), "systemd-analyze verify:\n{text}");
}

#[test]
fn only_the_group_reaches_shared_memory_and_iceoryx2_s_root() {
    let lines: Vec<Vec<String>> = read("tmpfiles.d/ins.conf")
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(str::to_owned).collect())
        .collect();
    let has = |want: &[&str]| {
        lines
            .iter()
            .any(|l| l.len() >= want.len() && l[..want.len()] == *want)
    };
    assert!(has(&["d", "/run/ins", "2770", "ins", "ins"]), "{lines:?}");
    assert!(
        has(&["d", "/run/ins/iceoryx2", "2770", "ins", "ins"]),
        "{lines:?}"
    );
    assert!(has(&["z", "/dev/shm", "1770", "root", "ins"]), "{lines:?}");
}
