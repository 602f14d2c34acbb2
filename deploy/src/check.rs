//! `ins check-config FILE`: the configuration's problems in words, with key path and line.

use std::fmt::Write as _;
use std::path::Path;

use ins_config::{ChannelRole, Config, GnssSource, LoadError};

/// Exit code: valid (warnings allowed).
pub const EXIT_VALID: i32 = 0;
/// Exit code: read, but not a valid configuration.
pub const EXIT_INVALID: i32 = 1;
/// Exit code: the file could not be read.
pub const EXIT_UNREADABLE: i32 = 2;

/// The report for `path` and the exit code that goes with it.
pub fn check(path: &Path) -> (String, i32) {
    match Config::load(path) {
        Ok(config) => (valid_report(path, &config), EXIT_VALID),
        Err(LoadError::Invalid { errors, .. }) => {
            let mut out = String::new();
            let _ = writeln!(
                out,
                "{}: not valid, {} error{}:",
                path.display(),
                errors.len(),
                plural(errors.len())
            );
            for e in errors.iter() {
                let _ = writeln!(out, "  error: {e}");
            }
            // The Display of ConfigErrors says how many more there were, if it cut them.
            let all = errors.to_string();
            if let Some(more) = all.lines().find(|l| l.contains("more error")) {
                let _ = writeln!(out, "  {more}");
            }
            (out, EXIT_INVALID)
        }
        Err(e @ (LoadError::Read { .. } | LoadError::TooLarge { .. })) => {
            (format!("{e}\n"), EXIT_UNREADABLE)
        }
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// What a valid configuration says, in a few lines, then its warnings.
fn valid_report(path: &Path, config: &Config) -> String {
    let mut out = String::new();
    let warnings = config.warnings();
    let _ = writeln!(
        out,
        "{}: valid{}",
        path.display(),
        if warnings.is_empty() {
            String::new()
        } else {
            format!(
                ", with {} warning{}",
                warnings.len(),
                plural(warnings.len())
            )
        }
    );
    let board = config.board();
    let _ = writeln!(
        out,
        "  board: {} at {} baud, {} channels at {:.1} Hz ({:.0} % of the line)",
        board.port,
        board.baud,
        board.channels,
        board.sample_rate_hz(),
        board.link_load() * 100.0
    );
    let (mut gyros, mut accels, mut other) = (0, 0, 0);
    for c in config.channels() {
        match c.role {
            ChannelRole::Gyro(_) => gyros += 1,
            ChannelRole::Accelerometer(_) => accels += 1,
            _ => other += 1,
        }
    }
    let _ = writeln!(
        out,
        "  sensors: {} ({gyros} gyros, {accels} accelerometers, {other} other channel{})",
        config.sensor_set(),
        plural(other)
    );
    let gnss = config.gnss();
    let gnss_text = match gnss.source {
        GnssSource::Serial => format!(
            "serial {} at {} baud",
            gnss.port.as_deref().unwrap_or("?"),
            gnss.baud
        ),
        GnssSource::Gpsd => format!("gpsd at {}", gnss.gpsd_address),
        GnssSource::None => "none".to_owned(),
    };
    let _ = writeln!(out, "  gnss: {gnss_text}");
    let _ = writeln!(out, "  filter mode: {}", config.filter().mode.name());
    let ipc = config.iceoryx2();
    let ipc_text = match (&ipc.config_file, &ipc.prefix) {
        (Some(file), _) => format!("configuration file {}", file.display()),
        (None, Some(prefix)) => format!("prefix {prefix:?}"),
        (None, None) => "iceoryx2's defaults".to_owned(),
    };
    let _ = writeln!(out, "  iceoryx2: {ipc_text}");
    for w in warnings {
        let _ = writeln!(out, "  warning: {w}");
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const PAPER: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/paper-adxl05-gyrostar-16hz.toml"
    );

    fn scratch(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("ins-check-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn the_examples_are_valid() {
        let (report, code) = check(Path::new(PAPER));
        assert_eq!(code, EXIT_VALID, "{report}");
        assert!(report.contains("valid"), "{report}");
        assert!(
            report.contains("board: /dev/ttyUSB0 at 115200 baud"),
            "{report}"
        );
        let mems = PAPER.replace("paper-adxl05-gyrostar-16hz", "mems-imu6-200hz");
        let (report, code) = check(Path::new(&mems));
        assert_eq!(code, EXIT_VALID, "{report}");
    }

    #[test]
    fn every_error_is_reported_with_key_and_line() {
        let text = std::fs::read_to_string(PAPER)
            .unwrap()
            .replacen("baud = 9600", "baud = \"fast\"", 1)
            .replacen("period_us = 62500", "period_us = 62500\nspeed = 3", 1);
        let path = scratch("bad.toml", &text);
        let (report, code) = check(&path);
        assert_eq!(code, EXIT_INVALID, "{report}");
        assert!(report.contains("2 errors"), "{report}");
        assert!(report.contains("gnss.baud"), "{report}");
        assert!(report.contains("speed"), "{report}");
        assert!(report.contains("line "), "{report}");
    }

    #[test]
    fn an_unreadable_file_is_exit_2() {
        let (report, code) = check(Path::new("/nonexistent/ins.toml"));
        assert_eq!(code, EXIT_UNREADABLE);
        assert!(report.contains("cannot read"), "{report}");
    }
}
