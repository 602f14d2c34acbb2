//! The launcher installed on a vehicle (`ins-deploy` without its default feature `demo`, as
//! `install.sh` requires) links only what `ins run` and `ins check-config` need: no simulator,
//! no evaluation, no plots, no pose client with its serial port.

#![allow(clippy::expect_used, missing_docs)]

use std::process::Command;

/// Crates that have no place in the vehicle's launcher.
const NOT_ON_A_VEHICLE: [&str; 5] = [
    "ins-sim",
    "ins-eval",
    "plotters",
    "ins-publisher",
    "serialport",
];

/// The crates `ins-deploy` links (normal dependencies), with `extra` arguments to `cargo tree`.
fn linked_crates(extra: &[&str]) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .args([
            "tree",
            "-p",
            "ins-deploy",
            "-e",
            "normal",
            "--prefix",
            "none",
        ])
        .args(["--locked", "--offline"])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .collect()
}

#[test]
fn the_vehicles_launcher_carries_no_simulator_evaluation_or_plots() {
    let crates = linked_crates(&["--no-default-features"]);
    // The tree is the launcher's: it has what `ins run` needs.
    for needed in ["ins-deploy", "ins-config", "ins-ipc", "iceoryx2", "clap"] {
        assert!(
            crates.iter().any(|c| c == needed),
            "{needed} missing: {crates:?}"
        );
    }
    for unwanted in NOT_ON_A_VEHICLE {
        assert!(
            !crates.iter().any(|c| c == unwanted),
            "{unwanted} in the vehicle's launcher: {crates:?}"
        );
    }
    // With the default feature (the repository's `ins demo`) the demonstration's crates are
    // there: the check above is not vacuous.
    let with_demo = linked_crates(&[]);
    assert!(with_demo.iter().any(|c| c == "ins-eval"), "{with_demo:?}");
}
