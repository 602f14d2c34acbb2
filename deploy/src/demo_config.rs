//! The demonstration's installation: an example configuration with the simulator's
//! pseudo-terminals as ports, the chosen filter mode, the demo's own iceoryx2 prefix and no
//! storage (nothing written outside the demo's scratch directory).

use std::path::PathBuf;

use ins_config::{Config, FilterMode, GnssSource, Iceoryx2Config, StorageConfig};

/// The paper's sensor set, built in: the demo runs from any directory.
pub const PAPER_CONFIG: &str = include_str!("../config/paper-adxl05-gyrostar-16hz.toml");

/// Ports given to the simulator's copy before the pseudo-terminals exist (it only reads the
/// channel map, the sensor models and the baud rates).
pub const PLACEHOLDER_PORTS: (&str, &str) = ("/dev/ins-demo-dsp", "/dev/ins-demo-gnss");

/// What to change in the example.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSettings {
    /// The DSP board's port.
    pub dsp_port: String,
    /// The GNSS receiver's port (NMEA over serial, whatever the example's source).
    pub gnss_port: String,
    /// `[filter] mode`.
    pub mode: Option<FilterMode>,
    /// `[iceoryx2] prefix` (any `config_file` of the example is dropped).
    pub prefix: String,
}

/// `base` with `settings` applied, checked, as TOML text. The errors are the configuration's
/// own, one per line.
pub fn derive(base: &Config, settings: &DemoSettings) -> anyhow::Result<String> {
    let mut file = base.file().clone();
    file.board.port.clone_from(&settings.dsp_port);
    file.gnss.source = GnssSource::Serial;
    file.gnss.port = Some(settings.gnss_port.clone());
    if let Some(mode) = settings.mode {
        file.filter.mode = mode;
    }
    file.iceoryx2 = Iceoryx2Config {
        config_file: None,
        prefix: Some(settings.prefix.clone()),
        services: file.iceoryx2.services,
    };
    file.storage = StorageConfig::default();
    let config = Config::validate(file)
        .map_err(|e| anyhow::anyhow!("the demo's configuration is not valid:\n{e}"))?;
    config
        .to_toml_string()
        .map_err(|e| anyhow::anyhow!("cannot write the demo's configuration: {e}"))
}

/// The example to start from: `path`, or the built-in paper configuration.
pub fn base_config(path: Option<&PathBuf>) -> anyhow::Result<Config> {
    match path {
        Some(p) => Config::load(p).map_err(|e| anyhow::anyhow!("{e}")),
        None => Config::from_toml_str(PAPER_CONFIG)
            .map_err(|e| anyhow::anyhow!("the built-in configuration: {e}")),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn settings() -> DemoSettings {
        DemoSettings {
            dsp_port: "/dev/pts/7".into(),
            gnss_port: "/dev/pts/8".into(),
            mode: Some(FilterMode::Offset),
            prefix: "demo_1".into(),
        }
    }

    #[test]
    fn the_derived_configuration_reads_back_with_the_changes() {
        let base = base_config(None).unwrap();
        let text = derive(&base, &settings()).unwrap();
        let config = Config::from_toml_str(&text).unwrap();
        assert_eq!(config.board().port, "/dev/pts/7");
        assert_eq!(config.gnss().port.as_deref(), Some("/dev/pts/8"));
        assert_eq!(config.filter().mode, FilterMode::Offset);
        assert_eq!(config.iceoryx2().prefix.as_deref(), Some("demo_1"));
        assert_eq!(config.storage(), &StorageConfig::default());
        assert_eq!(config.channels(), base.channels());
    }

    #[test]
    fn the_six_axis_example_becomes_serial_gnss() {
        let path = PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/config/mems-imu6-200hz.toml"
        ));
        let base = base_config(Some(&path)).unwrap();
        assert_eq!(base.gnss().source, GnssSource::Gpsd);
        let config = Config::from_toml_str(&derive(&base, &settings()).unwrap()).unwrap();
        assert_eq!(config.gnss().source, GnssSource::Serial);
    }

    #[test]
    fn equal_ports_are_refused_in_words() {
        let base = base_config(None).unwrap();
        let mut s = settings();
        s.gnss_port.clone_from(&s.dsp_port);
        let errors = derive(&base, &s).unwrap_err();
        assert!(errors.to_string().contains("gnss.port"), "{errors}");
    }
}
