//! The whole configuration: the file as written ([`ConfigFile`]) and its validated form
//! ([`Config`]).

use std::io::Read;
use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;
use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

use crate::board::{BoardChecks, BoardConfig, MAX_CHANNELS};
use crate::channel::{Channel, ChannelConfig, ChannelRole, validate_channel};
use crate::diagnostic::{ConfigErrors, Diagnostic, LoadError, MAX_DIAGNOSTICS, Report};
use crate::filter::FilterConfig;
use crate::gnss::{GnssConfig, GnssSource, MAX_LATENCY_S};
use crate::ipc::Iceoryx2Config;
use crate::mounting::MountingConfig;
use crate::realtime::RealtimeConfig;
use crate::sensor_set::{SensorSet, detect};
use crate::span_index::SpanIndex;
use crate::storage::StorageConfig;

/// Files larger than this are refused unread: a configuration is a few kilobytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// With the reduced set the x accelerometer must be longitudinal: warn above this rotation.
const REDUCED_SET_MAX_MOUNTING_DEG: f64 = 5.0;

const TOP_LEVEL_KEYS: &str = "board, channel, gnss, mounting, filter, iceoryx2, storage, realtime";

/// The configuration file as written: one TOML document with these tables.
///
/// Build one in code and check it with [`Config::validate`]; text goes through
/// [`Config::from_toml_str`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfigFile {
    /// `[board]`, required.
    pub board: BoardConfig,
    /// `[gnss]`; without it, no GNSS.
    pub gnss: GnssConfig,
    /// `[mounting]`; without it, the IMU is aligned with the vehicle.
    pub mounting: MountingConfig,
    /// `[filter]`; without it, every default.
    pub filter: FilterConfig,
    /// `[iceoryx2]`; without it, iceoryx2's defaults and the default service names.
    pub iceoryx2: Iceoryx2Config,
    /// `[storage]`; without it, no state file and no recording.
    pub storage: StorageConfig,
    /// `[realtime]`; without it, normal scheduling and no memory locking.
    pub realtime: RealtimeConfig,
    /// `[[channel]]`, one table per board channel that is connected (at least one).
    #[serde(rename = "channel")]
    pub channels: Vec<ChannelConfig>,
}

/// A validated configuration: every key in range, the frames fit the baud rate, and the
/// channel map forms a [`SensorSet`].
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    file: ConfigFile,
    channels: Vec<Channel>,
    sensor_set: SensorSet,
    warnings: Vec<Diagnostic>,
}

impl Config {
    /// Parses and validates a TOML document, reporting every error found.
    pub fn from_toml_str(input: &str) -> Result<Self, ConfigErrors> {
        let (document, syntax_errors) = DeTable::parse_recoverable(input);
        let index = SpanIndex::new(input, document.get_ref());
        if !syntax_errors.is_empty() {
            let total = syntax_errors.len();
            let kept = syntax_errors
                .iter()
                .take(MAX_DIAGNOSTICS)
                .map(|e| index.diagnostic(e, ""))
                .collect();
            return Err(ConfigErrors::counted(kept, total));
        }
        let mut report = Report::default();
        let file = sections(document.into_inner(), &index, &mut report);
        let result = match file {
            Some(file) if !report.has_errors() => check(file, report),
            _ => Err(report),
        };
        match result {
            Ok(mut config) => {
                config.warnings.truncate(MAX_DIAGNOSTICS);
                index.fill_lines(&mut config.warnings);
                Ok(config)
            }
            Err(report) => {
                let mut errors = ConfigErrors::new(report.errors);
                index.fill_lines(errors.as_mut_slice());
                Err(errors)
            }
        }
    }

    /// Reads, parses and validates the file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, LoadError> {
        let path = path.as_ref();
        let read_error = |source| LoadError::Read {
            path: path.to_owned(),
            source,
        };
        let file = std::fs::File::open(path).map_err(read_error)?;
        let mut text = String::new();
        file.take(MAX_FILE_BYTES + 1)
            .read_to_string(&mut text)
            .map_err(read_error)?;
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(LoadError::TooLarge {
                path: path.to_owned(),
                limit_bytes: MAX_FILE_BYTES,
            });
        }
        Self::from_toml_str(&text).map_err(|errors| LoadError::Invalid {
            path: path.to_owned(),
            errors,
        })
    }

    /// Validates a configuration built in code (its diagnostics carry no line).
    pub fn validate(file: ConfigFile) -> Result<Self, ConfigErrors> {
        check(file, Report::default()).map_err(|report| ConfigErrors::new(report.errors))
    }

    /// The configuration as TOML that [`Config::from_toml_str`] reads back to an equal one.
    pub fn to_toml_string(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(&self.file)
    }

    /// The file as written (defaults filled in).
    pub fn file(&self) -> &ConfigFile {
        &self.file
    }

    /// `[board]`.
    pub fn board(&self) -> &BoardConfig {
        &self.file.board
    }

    /// `[gnss]`.
    pub fn gnss(&self) -> &GnssConfig {
        &self.file.gnss
    }

    /// `[mounting]`.
    pub fn mounting(&self) -> &MountingConfig {
        &self.file.mounting
    }

    /// `[filter]`.
    pub fn filter(&self) -> &FilterConfig {
        &self.file.filter
    }

    /// `[iceoryx2]`.
    pub fn iceoryx2(&self) -> &Iceoryx2Config {
        &self.file.iceoryx2
    }

    /// `[storage]`.
    pub fn storage(&self) -> &StorageConfig {
        &self.file.storage
    }

    /// `[realtime]`.
    pub fn realtime(&self) -> &RealtimeConfig {
        &self.file.realtime
    }

    /// Every board channel, `board.channels` of them, in SAMPLE-frame order
    /// (`channels()[i].index == i`); channels the file does not list are `Unused`.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The channel at position `index` of SAMPLE frames.
    pub fn channel(&self, index: usize) -> Option<&Channel> {
        self.channels.get(index)
    }

    /// The sensor set the channel map forms.
    pub fn sensor_set(&self) -> SensorSet {
        self.sensor_set
    }

    /// What is accepted but doubtful (a nearly full serial link, a coarse sensitivity, ...).
    pub fn warnings(&self) -> &[Diagnostic] {
        &self.warnings
    }
}

/// Deserializes each top-level table on its own, so that errors in several tables (and in
/// several channels) are all reported; `None` if any failed or `[board]` or `[[channel]]` is
/// missing.
fn sections(document: DeTable<'_>, index: &SpanIndex, report: &mut Report) -> Option<ConfigFile> {
    let mut board = None;
    let mut gnss = None;
    let mut mounting = None;
    let mut filter = None;
    let mut iceoryx2 = None;
    let mut storage = None;
    let mut realtime = None;
    let mut channels = None;
    let (mut board_seen, mut channels_seen) = (false, false);
    for (key, value) in document {
        let key = key.get_ref().as_ref();
        board_seen |= key == "board";
        channels_seen |= key == "channel";
        match key {
            "board" => board = section(value, key, index, report),
            "gnss" => gnss = section(value, key, index, report),
            "mounting" => mounting = section(value, key, index, report),
            "filter" => filter = section(value, key, index, report),
            "iceoryx2" => iceoryx2 = section(value, key, index, report),
            "storage" => storage = section(value, key, index, report),
            "realtime" => realtime = section(value, key, index, report),
            "channel" => channels = channel_tables(value, index, report),
            other => report.error(
                other,
                format!("unknown key; allowed top-level keys: {TOP_LEVEL_KEYS}"),
            ),
        }
    }
    if !board_seen {
        report.error(
            "board",
            "missing: the [board] table names the DSP board's port, baud, period_us and channels",
        );
    }
    if !channels_seen {
        report.error(
            "channel",
            "missing: one [[channel]] table per connected board channel is needed",
        );
    }
    if report.has_errors() {
        return None;
    }
    Some(ConfigFile {
        board: board?,
        gnss: gnss.unwrap_or_default(),
        mounting: mounting.unwrap_or_default(),
        filter: filter.unwrap_or_default(),
        iceoryx2: iceoryx2.unwrap_or_default(),
        storage: storage.unwrap_or_default(),
        realtime: realtime.unwrap_or_default(),
        channels: channels?,
    })
}

fn section<T: DeserializeOwned>(
    value: Spanned<DeValue<'_>>,
    key: &str,
    index: &SpanIndex,
    report: &mut Report,
) -> Option<T> {
    match T::deserialize(ValueDeserializer::from(value)) {
        Ok(section) => Some(section),
        Err(error) => {
            report.errors.push(index.diagnostic(&error, key));
            None
        }
    }
}

fn channel_tables(
    value: Spanned<DeValue<'_>>,
    index: &SpanIndex,
    report: &mut Report,
) -> Option<Vec<ChannelConfig>> {
    let DeValue::Array(tables) = value.get_ref() else {
        report.error(
            "channel",
            "must be an array of tables: write [[channel]] (double brackets) once per channel",
        );
        return None;
    };
    if tables.len() > usize::from(MAX_CHANNELS) {
        report.error(
            "channel",
            format!(
                "{} [[channel]] tables; allowed: at most {MAX_CHANNELS}, the board's maximum",
                tables.len()
            ),
        );
        return None;
    }
    let mut channels = Vec::with_capacity(tables.len());
    let mut failed = false;
    for (i, table) in tables.iter().enumerate() {
        match section(table.clone(), &format!("channel[{i}]"), index, report) {
            Some(channel) => channels.push(channel),
            None => failed = true,
        }
    }
    (!failed).then_some(channels)
}

/// Validates every table, then the checks that span tables; all errors are collected.
fn check(file: ConfigFile, mut report: Report) -> Result<Config, Report> {
    let board = &file.board;
    let board_checks = board.validate(&mut report);
    let period_s = board.period_s();
    // An out-of-range latency is reported by [gnss]; comparing with it would only add noise.
    let gnss_latency_s = Some(file.gnss.latency_s)
        .filter(|_| file.gnss.source != GnssSource::None)
        .filter(|latency_s| (0.0..=MAX_LATENCY_S).contains(latency_s));
    file.gnss.validate(&board.port, &mut report);
    file.mounting.validate(&mut report);
    let valid_period_s = board_checks.period_ok.then_some(period_s);
    file.filter
        .validate(valid_period_s, gnss_latency_s, &mut report);
    file.iceoryx2.validate(&mut report);
    file.storage.validate(&mut report);
    file.realtime.validate(&mut report);

    let channels = check_channels(&file, board_checks, &mut report);
    let sensor_set = channels.as_ref().and_then(|channels| {
        let keyed: Vec<(String, &Channel)> = file
            .channels
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                channels
                    .get(usize::from(c.index))
                    .map(|channel| (format!("channel[{i}]"), channel))
            })
            .collect();
        detect(&keyed, &mut report)
    });
    let wheel_pulses = channels.as_ref().is_some_and(|channels| {
        channels
            .iter()
            .any(|c| matches!(c.role, ChannelRole::WheelPulse(_)))
    });
    let filter = &file.filter;
    if wheel_pulses && filter.odometer_window_s > 2.0 * filter.fixed_delay_horizon_s {
        report.error(
            "filter.odometer_window_s",
            format!(
                "{} s is more than twice filter.fixed_delay_horizon_s ({} s): the wheel pulses' \
                 speed is valid at the window's middle, which the filter would have passed; \
                 allowed: at most {} s",
                filter.odometer_window_s,
                filter.fixed_delay_horizon_s,
                2.0 * filter.fixed_delay_horizon_s
            ),
        );
    }
    if sensor_set == Some(SensorSet::PaperReduced) {
        let angle_deg = file.mounting.rotation_angle_deg();
        if angle_deg > REDUCED_SET_MAX_MOUNTING_DEG {
            report.warn(
                "mounting",
                format!(
                    "the IMU is turned {angle_deg:.1}° from the vehicle, so the reduced set's x \
                     accelerometer is not longitudinal; the vehicle constraint that stands in \
                     for the missing accelerometers assumes it is"
                ),
            );
        }
    }
    match (channels, sensor_set) {
        (Some(channels), Some(sensor_set)) if !report.has_errors() => Ok(Config {
            file,
            channels,
            sensor_set,
            warnings: report.warnings,
        }),
        _ => Err(report),
    }
}

/// Checks each `[[channel]]` and lays them out by index; `None` if any is wrong.
fn check_channels(
    file: &ConfigFile,
    board_checks: BoardChecks,
    report: &mut Report,
) -> Option<Vec<Channel>> {
    let board = &file.board;
    let n = usize::from(board.channels);
    if file.channels.is_empty() {
        report.error(
            "channel",
            "no [[channel]] table: at least one channel must be wired",
        );
        return None;
    }
    let mut slots: Vec<Option<(usize, Channel)>> = vec![None; n];
    let mut ok = true;
    for (i, config) in file.channels.iter().enumerate() {
        let key = format!("channel[{i}]");
        let index = usize::from(config.index);
        // An invalid ADC range would only make every offset look out of range.
        let adc = board.adc.as_ref().filter(|_| board_checks.adc_ok);
        let channel = validate_channel(config, &key, adc, board.period_s(), report);
        if !board_checks.channels_ok {
            // Without a valid channel count, index checks would only add noise.
            ok = false;
            continue;
        }
        if index >= n {
            report.error(
                format!("{key}.index"),
                format!(
                    "{index} is not a channel of the board; allowed: 0 to {} (board.channels = {n})",
                    n.saturating_sub(1)
                ),
            );
            ok = false;
            continue;
        }
        let Some(channel) = channel else {
            ok = false;
            continue;
        };
        match slots.get_mut(index) {
            Some(Some((first, _))) => {
                report.error(
                    format!("{key}.index"),
                    format!("{index} is already used by channel[{first}]; each index appears once"),
                );
                ok = false;
            }
            Some(slot) => *slot = Some((i, channel)),
            None => ok = false,
        }
    }
    if !ok {
        return None;
    }
    let channels = slots
        .into_iter()
        .enumerate()
        .map(|(index, slot)| match slot {
            Some((_, channel)) => channel,
            None => {
                report.warn(
                    "channel",
                    format!(
                        "no [[channel]] has index = {index}; that board channel is read as unused"
                    ),
                );
                Channel {
                    index,
                    name: None,
                    role: ChannelRole::Unused,
                }
            }
        })
        .collect();
    Some(channels)
}
