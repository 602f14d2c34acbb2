//! The launcher installed on a vehicle (`ins-deploy` without its default feature `demo`, as
//! `install.sh` requires) links only what `ins run` and `ins check-config` need: no simulator,
//! no evaluation, no plots, no pose client with its serial port.

use std::process::Command;

/// Crates that have no place in the vehicle's launcher.
const NOT_ON_A_VEHICLE: [&str; 5] = [
    "ins-sim",
    "ins-eval",
    "plotters",
    "ins-publisher",
    "serialport",
];

#[test]
fn the_vehicles_launcher_carries_no_simulator_evaluation_or_plots() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .args([
            "tree",
            "-p",
            "ins-deploy",
            "--no-default-features",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--locked",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    let crates: Vec<&str> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    // The tree is the launcher's: it has what `ins run` needs.
    for needed in ["ins-deploy", "ins-config", "ins-ipc", "iceoryx2", "clap"] {
        assert!(crates.contains(&needed), "{needed} missing from:\n{tree}");
    }
    for unwanted in NOT_ON_A_VEHICLE {
        assert!(
            !crates.contains(&unwanted),
            "{unwanted} in the vehicle's launcher:\n{tree}"
        );
    }
    // With the default feature (the repository's `ins demo`), the demonstration's crates are
    // there: the check above is not vacuous.
    let with_demo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()))
        .args([
            "tree",
            "-p",
            "ins-deploy",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--locked",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    let tree = String::from_utf8_lossy(&with_demo.stdout);
    assert!(tree.lines().any(|l| l.starts_with("ins-eval ")), "{tree}");
}
