//! Scenarios: where the run starts, how the vehicle (or the turntable) moves, when the sky is
//! hidden from the GNSS antenna, when multipath spoils a fix, how warm the sensors are.
//!
//! A scenario is either built in ([`Scenario::builtin`]: `static`, `turntable`, `scale-train`,
//! `urban`) or read from a motion-definition file ([`Scenario::load`], TOML; see
//! `scenarios/example-drive.toml` and `docs/simulator.md`). The motion is a list of
//! [`Segment`]s, each of constant along-track jerk, yaw acceleration and pitch acceleration
//! (so that acceleration, yaw rate and pitch rate can change without steps);
//! [`crate::trajectory::Trajectory`] turns it into the true kinematics. The built-in
//! scenarios ramp every change of acceleration, yaw rate and pitch rate: their true angular
//! rate and specific force are continuous in time.
//!
//! Angles are stored in radians and rates in rad/s; the file uses degrees (`_deg`, `_dps`,
//! `_dps2`), as people write them. Everything read from a file is validated: errors name the key
//! (`segment[2].accel_mps2`) and say what is allowed; nothing in here panics on any input.

use std::path::{Path, PathBuf};

use ins_config::MountingConfig;

use crate::realism::Realism;

mod builtin;
mod file;
pub mod hard;
mod route;

pub use builtin::turntable_mounting;
use builtin::{scale_train_scenario, static_scenario, turntable_scenario, urban_scenario};
use file::FileScenario;

/// The built-in scenarios, by the name [`Scenario::builtin`] takes.
const BUILTIN_NAMES: [&str; 8] = [
    "static",
    "turntable",
    "scale-train",
    "urban",
    "urban-hard",
    "hard-rest",
    "hard-moving",
    "consumer-drive",
];

/// A motion file larger than this is refused unread: no real one comes near it.
pub const MAX_FILE_BYTES: usize = 1 << 20;
/// At most this many motion segments.
pub const MAX_SEGMENTS: usize = 10_000;
/// At most this many GNSS outage windows, and as many multipath events.
pub const MAX_WINDOWS: usize = 1_000;
/// Longest run a scenario may ask for, s (about 116 days).
pub const MAX_DURATION_S: f64 = 1e7;
/// Shortest segment, s: shorter ones would only cost time in the integration.
pub const MIN_SEGMENT_S: f64 = 1e-3;
/// A vehicle speed at most this far above zero at the end of a segment is taken as zero, m/s,
/// so that a deceleration written with rounded numbers still ends in a true standstill.
pub const STOP_SNAP_MPS: f64 = 1e-9;

/// Fastest vehicle or turntable-rim speed, m/s.
const MAX_SPEED_MPS: f64 = 100.0;
/// Steepest vehicle pitch the motion may reach, deg (away from the Euler singularity at 90°).
const MAX_PITCH_DEG: f64 = 80.0;
/// Fastest yaw rate (turntables turn faster than cars), deg/s.
const MAX_YAW_RATE_DPS: f64 = 1_000.0;
/// Largest along-track acceleration, m/s².
const MAX_ACCEL_MPS2: f64 = 20.0;
/// Largest along-track jerk, m/s³.
const MAX_JERK_MPS3: f64 = 100.0;
/// Largest pitch rate, deg/s.
const MAX_PITCH_RATE_DPS: f64 = 45.0;
/// Largest pitch acceleration, deg/s².
const MAX_PITCH_ACCEL_DPS2: f64 = 1_000.0;
/// Repeating laps must return pitch to its start value within this, rad, or it would creep.
const LAP_PITCH_TOLERANCE_RAD: f64 = 1e-9;
/// ... and speed within this, m/s, or it would grow lap after lap.
const LAP_SPEED_TOLERANCE_MPS: f64 = 1e-6;
/// Messages quote at most this many characters of what the file said.
const MAX_MESSAGE_CHARS: usize = 300;

/// Default start point of the built-in scenarios: a laboratory in Strasbourg, 48.5734° N,
/// 7.7521° E, 142 m above the ellipsoid.
const LAB_LAT_DEG: f64 = 48.5734;
const LAB_LON_DEG: f64 = 7.7521;
const LAB_HEIGHT_M: f64 = 142.0;

/// A complete description of one simulated run's motion and environment.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Short name, e.g. `urban`.
    pub name: String,
    /// One-paragraph description for humans.
    pub description: String,
    /// Where and how the run starts.
    pub start: StartPoint,
    /// Default length of the run, s (the command line may override it).
    pub duration_s: f64,
    /// Indoor scenario: the simulator runs no GNSS receiver unless asked to. The truth's
    /// `gnss_visible` does not depend on it: it only says whether the sky is open.
    pub indoor: bool,
    /// How the vehicle or turntable moves.
    pub motion: Motion,
    /// Windows of time in which the sky is hidden (tunnels, urban canyons), on top of the
    /// segments' own `gnss_visible`.
    pub outages: Vec<TimeWindow>,
    /// Multipath events: windows of time in which the receiver's fix is offset.
    pub multipath: Vec<MultipathEvent>,
    /// Sensor temperature over the run.
    pub temperature: TemperatureProfile,
    /// Mounting of the IMU on the vehicle (or the turntable) that replaces the installation's
    /// `[mounting]` for this scenario; `None` keeps the installation's. The turntable has
    /// [`turntable_mounting`] (also a `[turntable]` file without a `[mounting]` of its own).
    pub mounting: Option<MountingConfig>,
    /// Roll, sideslip, lever arm, vibration, sample jitter, turn-on sensor errors and the
    /// receiver's error profile ([`Realism`]); all off by default.
    pub realism: Realism,
}

/// Start of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartPoint {
    /// Geodetic latitude (WGS-84), rad.
    pub lat_rad: f64,
    /// Longitude, rad, east positive.
    pub lon_rad: f64,
    /// Height above the WGS-84 ellipsoid, m.
    pub height_m: f64,
    /// Heading of the vehicle frame's x axis (its direction of travel), rad from north towards
    /// east. On a turntable, the direction the block travels in for a positive rate.
    pub heading_rad: f64,
    /// Speed along the vehicle's x axis at t = 0, m/s (a vehicle only; a turntable's speed
    /// follows from its rate).
    pub speed_mps: f64,
}

/// How the platform moves: a list of segments, once or lap after lap.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// What moves.
    pub platform: Platform,
    /// The segments, in order. After the last one (without `repeat`) the motion goes on with
    /// zero accelerations and zero pitch rate: speed, yaw rate and pitch keep their final values.
    pub segments: Vec<Segment>,
    /// Run the segments again and again (laps) instead of once.
    pub repeat: bool,
}

/// What carries the IMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Platform {
    /// A land vehicle: velocity along its x axis (no sideslip), speed never negative, heading
    /// and pitch driven by the segments, roll zero.
    Vehicle,
    /// A turntable turning about the local vertical, the IMU at `radius_m` from the axis. The
    /// vehicle frame is fixed to the table with x tangential (along the motion for a positive
    /// rate) and y pointing at the axis; the tangential speed is `rate·radius`, signed.
    Turntable {
        /// Distance of the IMU from the turntable's axis, m.
        radius_m: f64,
    },
}

/// One piece of motion with constant along-track jerk, yaw acceleration and pitch acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Length of the segment, s.
    pub duration_s: f64,
    /// Along-track acceleration at the start of the segment, m/s² (vehicle only). A
    /// deceleration that would reverse the vehicle stops it at zero speed (and zero
    /// acceleration) for the rest of the segment.
    pub accel_mps2: f64,
    /// Along-track jerk, m/s³ (vehicle only): the acceleration changes linearly through the
    /// segment.
    pub jerk_mps3: f64,
    /// Yaw (heading) rate at the start of the segment, rad/s, positive turning right (clockwise
    /// seen from above: about NED down). On a turntable, the table's rate.
    pub yaw_rate_radps: f64,
    /// Yaw acceleration, rad/s²: the yaw rate changes linearly through the segment.
    pub yaw_accel_radps2: f64,
    /// Pitch rate at the start of the segment, rad/s, positive nose up (vehicle only; slopes).
    pub pitch_rate_radps: f64,
    /// Pitch acceleration, rad/s² (vehicle only): the pitch rate changes linearly through the
    /// segment.
    pub pitch_accel_radps2: f64,
    /// Whether the sky is open to the GNSS antenna during the segment.
    pub gnss_visible: bool,
}

/// A window of time `[start_s, start_s + duration_s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeWindow {
    /// Start, s since the start of the run.
    pub start_s: f64,
    /// Length, s.
    pub duration_s: f64,
}

/// A multipath reflection that offsets the receiver's fix for a while.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultipathEvent {
    /// When it happens.
    pub window: TimeWindow,
    /// Offset of the fix from the truth, NED, m.
    pub offset_ned_m: [f64; 3],
}

/// Sensor temperature: a first-order warm-up, `T(t) = start + rise·(1 − e^{−t/τ})`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemperatureProfile {
    /// Temperature at t = 0, °C.
    pub start_c: f64,
    /// Rise from the start value after a long time, °C (negative for cooling).
    pub warmup_rise_c: f64,
    /// Time constant τ of the warm-up, s.
    pub warmup_time_constant_s: f64,
}

/// Why a scenario was refused.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The motion file could not be read.
    #[error("cannot read motion file {}: {source}", path.display())]
    Read {
        /// The file asked for.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The motion file (or text) is larger than [`MAX_FILE_BYTES`].
    #[error("motion file is larger than {limit_bytes} bytes")]
    TooLarge {
        /// The size limit, bytes.
        limit_bytes: usize,
    },
    /// The text is not TOML, or does not fit the schema (unknown key, wrong type, missing key).
    #[error("{}", keyed(*line, key, message))]
    Syntax {
        /// 1-based line of the text, when known.
        line: Option<usize>,
        /// Dotted key path the error is about, e.g. `segment[1].duration_s`; empty for the
        /// document as a whole.
        key: String,
        /// What is wrong and, for an unknown key, the keys allowed there.
        message: String,
    },
    /// A value is out of its range or the motion is impossible.
    #[error("{}", keyed(None, key, message))]
    Invalid {
        /// Dotted key path, in the file's names and units (e.g. `start.lat_deg`).
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

impl ScenarioError {
    /// The dotted key path the error is about (empty when it is about no single key).
    pub fn key(&self) -> &str {
        match self {
            Self::Syntax { key, .. } | Self::Invalid { key, .. } => key,
            Self::Read { .. } | Self::TooLarge { .. } => "",
        }
    }

    pub(crate) fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            key: key.into(),
            message: message.into(),
        }
    }
}

fn keyed(line: Option<usize>, key: &str, message: &str) -> String {
    let mut out = String::new();
    if let Some(line) = line {
        out.push_str(&format!("line {line}: "));
    }
    if !key.is_empty() {
        out.push_str(key);
        out.push_str(": ");
    }
    out.push_str(message);
    out
}

impl Segment {
    /// A segment of `duration_s` with no acceleration and no rates, sky open.
    pub const fn new(duration_s: f64) -> Self {
        Self {
            duration_s,
            accel_mps2: 0.0,
            jerk_mps3: 0.0,
            yaw_rate_radps: 0.0,
            yaw_accel_radps2: 0.0,
            pitch_rate_radps: 0.0,
            pitch_accel_radps2: 0.0,
            gnss_visible: true,
        }
    }

    /// Yaw rate at the end of the segment, rad/s.
    pub fn end_yaw_rate_radps(&self) -> f64 {
        self.yaw_rate_radps + self.yaw_accel_radps2 * self.duration_s
    }

    /// Pitch rate at the end of the segment, rad/s.
    pub fn end_pitch_rate_radps(&self) -> f64 {
        self.pitch_rate_radps + self.pitch_accel_radps2 * self.duration_s
    }

    /// When a vehicle entering at `start_speed_mps` comes to rest, s into the segment (at
    /// any time, not only within it): the first root of `v₀ + a·τ + j·τ²/2` from which the
    /// speed would turn negative. `None` if it never does.
    pub(crate) fn vehicle_stop_s(&self, start_speed_mps: f64) -> Option<f64> {
        let (v0, a, j) = (start_speed_mps, self.accel_mps2, self.jerk_mps3);
        if v0 <= 0.0 {
            // At rest and not pushed forwards: stays at rest.
            if a < 0.0 || (a == 0.0 && j <= 0.0) {
                return Some(0.0);
            }
            // Pushed forwards by a dying acceleration: v = τ·(a + j·τ/2) is back to zero at
            // τ = −2a/j.
            return (j < 0.0).then(|| -2.0 * a / j);
        }
        if j == 0.0 {
            return (a < 0.0).then(|| v0 / -a);
        }
        let disc = a * a - 2.0 * j * v0;
        if disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        [(-a - sq) / j, (-a + sq) / j]
            .into_iter()
            .filter(|r| *r > 0.0)
            .reduce(f64::min)
    }

    /// Vehicle speed (m/s) and its rate (m/s²) `tau_s` into the segment, entered at
    /// `start_speed_mps`: `v = v₀ + a·τ + j·τ²/2` until it reaches zero, then zero.
    pub(crate) fn vehicle_speed(&self, start_speed_mps: f64, tau_s: f64) -> (f64, f64) {
        match self.vehicle_stop_s(start_speed_mps) {
            Some(stop_s) if stop_s <= tau_s => (0.0, 0.0),
            _ => {
                let (a, j) = (self.accel_mps2, self.jerk_mps3);
                // A stop that only touches zero (a double root) may round a hair below it.
                let v = start_speed_mps + (a + 0.5 * j * tau_s) * tau_s;
                (v.max(0.0), a + j * tau_s)
            }
        }
    }

    /// Vehicle speed at the end of the segment, m/s, with [`STOP_SNAP_MPS`] applied.
    pub(crate) fn vehicle_end_speed_mps(&self, start_speed_mps: f64) -> f64 {
        let (v, _) = self.vehicle_speed(start_speed_mps, self.duration_s);
        if v <= STOP_SNAP_MPS { 0.0 } else { v }
    }

    /// Distance travelled `tau_s` into the segment by a vehicle entering at `start_speed_mps`, m.
    pub(crate) fn vehicle_distance_m(&self, start_speed_mps: f64, tau_s: f64) -> f64 {
        let (a, j) = (self.accel_mps2, self.jerk_mps3);
        let m = match self.vehicle_stop_s(start_speed_mps) {
            Some(stop_s) => stop_s.clamp(0.0, tau_s),
            None => tau_s,
        };
        ((start_speed_mps + (0.5 * a + j * m / 6.0) * m) * m).max(0.0)
    }

    /// Heading change `tau_s` into the segment, rad.
    pub(crate) fn yaw_change_rad(&self, tau_s: f64) -> f64 {
        (self.yaw_rate_radps + 0.5 * self.yaw_accel_radps2 * tau_s) * tau_s
    }

    /// Pitch change `tau_s` into the segment, rad.
    pub(crate) fn pitch_change_rad(&self, tau_s: f64) -> f64 {
        (self.pitch_rate_radps + 0.5 * self.pitch_accel_radps2 * tau_s) * tau_s
    }

    /// Instant within the segment (strictly inside) where a quantity starting at `rate` and
    /// changing at `accel` per second turns round, s; the extremum of its integral.
    fn turning_point_s(&self, rate: f64, accel: f64) -> Option<f64> {
        let t = -rate / accel;
        (accel != 0.0 && t > 0.0 && t < self.duration_s).then_some(t)
    }
}

impl TimeWindow {
    /// Whether `t_s` lies in the window (start included, end excluded).
    pub fn contains(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s - self.start_s < self.duration_s
    }
}

impl TemperatureProfile {
    /// Temperature at `t_s` since the start of the run, °C.
    pub fn at(&self, t_s: f64) -> f64 {
        self.start_c + self.warmup_rise_c * (1.0 - (-t_s / self.warmup_time_constant_s).exp())
    }
}

impl Default for TemperatureProfile {
    /// A laboratory: 21 °C, warming by 6 °C with a time constant of 10 minutes.
    fn default() -> Self {
        Self {
            start_c: 21.0,
            warmup_rise_c: 6.0,
            warmup_time_constant_s: 600.0,
        }
    }
}

impl StartPoint {
    fn lab(heading_rad: f64) -> Self {
        Self {
            lat_rad: LAB_LAT_DEG.to_radians(),
            lon_rad: LAB_LON_DEG.to_radians(),
            height_m: LAB_HEIGHT_M,
            heading_rad,
            speed_mps: 0.0,
        }
    }
}

impl Scenario {
    /// The names [`Scenario::builtin`] knows.
    pub fn names() -> &'static [&'static str] {
        &BUILTIN_NAMES
    }

    /// A built-in scenario by name (`static`, `turntable`, `scale-train`, `urban`), `None` for
    /// any other name.
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "static" => Some(static_scenario()),
            "turntable" => Some(turntable_scenario(50.0, 0.2)),
            "scale-train" => Some(scale_train_scenario()),
            "urban" => Some(urban_scenario()),
            "urban-hard" => Some(hard::urban_hard()),
            "hard-rest" => Some(hard::hard_drive(false)),
            "hard-moving" => Some(hard::hard_drive(true)),
            "consumer-drive" => Some(hard::consumer_drive()),
            _ => None,
        }
    }

    /// The gyro test bench at a constant `rate_dps` (deg/s, positive clockwise seen from
    /// above) with the IMU at `radius_m` (m) from the axis, its x axis pointing at the axis so
    /// that the x accelerometer reads the centripetal `+ω²r` (see [`Platform::Turntable`]).
    pub fn turntable(rate_dps: f64, radius_m: f64) -> Result<Self, ScenarioError> {
        let scenario = turntable_scenario(rate_dps, radius_m);
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads a motion-definition file (TOML, at most [`MAX_FILE_BYTES`]).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        use std::io::Read;
        let read_error = |source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(read_error)?;
        let mut bytes = Vec::new();
        let limit = u64::try_from(MAX_FILE_BYTES).unwrap_or(u64::MAX);
        file.take(limit.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(read_error)?;
        if bytes.len() > MAX_FILE_BYTES {
            return Err(ScenarioError::TooLarge {
                limit_bytes: MAX_FILE_BYTES,
            });
        }
        let text = String::from_utf8(bytes)
            .map_err(|e| read_error(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        Self::from_toml_str(&text)
    }

    /// Parses and validates a motion definition given as TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        if text.len() > MAX_FILE_BYTES {
            return Err(ScenarioError::TooLarge {
                limit_bytes: MAX_FILE_BYTES,
            });
        }
        let file: FileScenario = toml::from_str(text).map_err(|e| syntax_error(text, &e))?;
        let scenario = file.into_scenario()?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Length of one pass through the segments, s.
    pub fn lap_duration_s(&self) -> f64 {
        self.motion
            .segments
            .iter()
            .fold(0.0, |sum, s| sum + s.duration_s)
    }

    /// The turntable's radius, m, or `None` when the platform is a vehicle.
    pub fn turntable_radius_m(&self) -> Option<f64> {
        match self.motion.platform {
            Platform::Turntable { radius_m } => Some(radius_m),
            Platform::Vehicle => None,
        }
    }

    /// Whether `t_s` falls in one of the outage windows (the segments' `gnss_visible` aside).
    pub fn in_outage(&self, t_s: f64) -> bool {
        self.outages.iter().any(|w| w.contains(t_s))
    }

    /// Multipath offset of the fix at `t_s`, NED, m: the sum of the events active then.
    pub fn multipath_ned_m(&self, t_s: f64) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for event in self.multipath.iter().filter(|e| e.window.contains(t_s)) {
            for (s, o) in sum.iter_mut().zip(event.offset_ned_m) {
                *s += o;
            }
        }
        sum
    }

    /// Checks every value against its range and the motion for feasibility (speed and pitch
    /// stay in range through a lap; repeating laps return to the speed and pitch they start
    /// with). Errors use the motion file's key names and units.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.name.trim().is_empty() || self.name.chars().count() > 64 {
            return Err(ScenarioError::invalid("name", "must be 1 to 64 characters"));
        }
        if self.name.chars().any(char::is_control) {
            return Err(ScenarioError::invalid(
                "name",
                "must not contain control characters",
            ));
        }
        let start = &self.start;
        check_deg("start.lat_deg", start.lat_rad, -85.0, 85.0)?;
        check_deg("start.lon_deg", start.lon_rad, -180.0, 180.0)?;
        check("start.height_m", start.height_m, -1_000.0, 10_000.0)?;
        check_deg("start.heading_deg", start.heading_rad, -360.0, 360.0)?;
        check("start.speed_mps", start.speed_mps, 0.0, MAX_SPEED_MPS)?;
        // The motion first: a default duration_s comes from the segments.
        self.validate_motion()?;
        check("duration_s", self.duration_s, MIN_SEGMENT_S, MAX_DURATION_S)?;
        check(
            "temperature.start_c",
            self.temperature.start_c,
            -60.0,
            125.0,
        )?;
        check(
            "temperature.warmup_rise_c",
            self.temperature.warmup_rise_c,
            -100.0,
            100.0,
        )?;
        check(
            "temperature.warmup_time_constant_s",
            self.temperature.warmup_time_constant_s,
            1.0,
            MAX_DURATION_S,
        )?;
        if let Some(m) = &self.mounting {
            check("mounting.roll_deg", m.roll_deg, -180.0, 180.0)?;
            check("mounting.pitch_deg", m.pitch_deg, -90.0, 90.0)?;
            check("mounting.yaw_deg", m.yaw_deg, -180.0, 180.0)?;
        }
        self.realism
            .validate(matches!(self.motion.platform, Platform::Vehicle))?;
        self.validate_windows()
    }

    fn validate_windows(&self) -> Result<(), ScenarioError> {
        if self.outages.len() > MAX_WINDOWS {
            return Err(ScenarioError::invalid(
                "outage",
                format!("at most {MAX_WINDOWS} outages, got {}", self.outages.len()),
            ));
        }
        if self.multipath.len() > MAX_WINDOWS {
            return Err(ScenarioError::invalid(
                "multipath",
                format!(
                    "at most {MAX_WINDOWS} multipath events, got {}",
                    self.multipath.len()
                ),
            ));
        }
        let windows = self
            .outages
            .iter()
            .map(|w| ("outage", w))
            .chain(self.multipath.iter().map(|e| ("multipath", &e.window)));
        let mut counts = [0_usize; 2];
        for (table, w) in windows {
            let index = usize::from(table == "multipath");
            let i = counts[index];
            counts[index] += 1;
            check(
                format!("{table}[{i}].start_s"),
                w.start_s,
                0.0,
                MAX_DURATION_S,
            )?;
            check(
                format!("{table}[{i}].duration_s"),
                w.duration_s,
                MIN_SEGMENT_S,
                MAX_DURATION_S,
            )?;
        }
        for (i, e) in self.multipath.iter().enumerate() {
            for c in e.offset_ned_m {
                check(format!("multipath[{i}].offset_ned_m"), c, -1_000.0, 1_000.0)?;
            }
        }
        Ok(())
    }

    fn validate_motion(&self) -> Result<(), ScenarioError> {
        let segments = &self.motion.segments;
        if segments.len() > MAX_SEGMENTS {
            return Err(ScenarioError::invalid(
                "segment",
                format!("at most {MAX_SEGMENTS} segments, got {}", segments.len()),
            ));
        }
        if self.motion.repeat && segments.is_empty() {
            return Err(ScenarioError::invalid(
                "repeat",
                "needs at least one [[segment]] to repeat",
            ));
        }
        let radius_m = self.turntable_radius_m();
        if let Some(r) = radius_m {
            check("turntable.radius_m", r, 0.0, 10.0)?;
        }
        let mut speed_mps = self.start.speed_mps;
        let mut pitch_rad = 0.0_f64;
        for (i, seg) in segments.iter().enumerate() {
            let key = |field: &str| format!("segment[{i}].{field}");
            check(key("duration_s"), seg.duration_s, MIN_SEGMENT_S, 1e6)?;
            check(
                key("accel_mps2"),
                seg.accel_mps2,
                -MAX_ACCEL_MPS2,
                MAX_ACCEL_MPS2,
            )?;
            check(
                key("jerk_mps3"),
                seg.jerk_mps3,
                -MAX_JERK_MPS3,
                MAX_JERK_MPS3,
            )?;
            let end_accel = seg.accel_mps2 + seg.jerk_mps3 * seg.duration_s;
            if end_accel.abs() > MAX_ACCEL_MPS2 {
                return Err(ScenarioError::invalid(
                    key("jerk_mps3"),
                    format!(
                        "takes the acceleration to {end_accel:.1} m/s² by the end of the \
                         segment; at most {MAX_ACCEL_MPS2} m/s² either way is allowed"
                    ),
                ));
            }
            check_deg(
                key("yaw_rate_dps"),
                seg.yaw_rate_radps,
                -MAX_YAW_RATE_DPS,
                MAX_YAW_RATE_DPS,
            )?;
            check_deg(
                key("yaw_accel_dps2"),
                seg.yaw_accel_radps2,
                -1_000.0,
                1_000.0,
            )?;
            check_deg(
                key("pitch_rate_dps"),
                seg.pitch_rate_radps,
                -MAX_PITCH_RATE_DPS,
                MAX_PITCH_RATE_DPS,
            )?;
            check_deg(
                key("pitch_accel_dps2"),
                seg.pitch_accel_radps2,
                -MAX_PITCH_ACCEL_DPS2,
                MAX_PITCH_ACCEL_DPS2,
            )?;
            let end_pitch_rate = seg.end_pitch_rate_radps();
            if end_pitch_rate.to_degrees().abs() > MAX_PITCH_RATE_DPS {
                return Err(ScenarioError::invalid(
                    key("pitch_accel_dps2"),
                    format!(
                        "takes the pitch rate to {:.1} deg/s by the end of the segment; \
                         at most {MAX_PITCH_RATE_DPS} deg/s either way is allowed",
                        end_pitch_rate.to_degrees()
                    ),
                ));
            }
            let end_rate = seg.end_yaw_rate_radps();
            if end_rate.to_degrees().abs() > MAX_YAW_RATE_DPS {
                return Err(ScenarioError::invalid(
                    key("yaw_accel_dps2"),
                    format!(
                        "takes the yaw rate to {:.1} deg/s by the end of the segment; \
                         at most {MAX_YAW_RATE_DPS} deg/s is allowed",
                        end_rate.to_degrees()
                    ),
                ));
            }
            if let Some(r) = radius_m {
                for (field, value) in [
                    ("accel_mps2", seg.accel_mps2),
                    ("jerk_mps3", seg.jerk_mps3),
                    ("pitch_rate_dps", seg.pitch_rate_radps),
                    ("pitch_accel_dps2", seg.pitch_accel_radps2),
                ] {
                    if value != 0.0 {
                        return Err(ScenarioError::invalid(
                            key(field),
                            "must be 0 (or absent) on a [turntable]: the table only turns, \
                             its speed follows from rate and radius",
                        ));
                    }
                }
                let rim_mps = r * seg.yaw_rate_radps.abs().max(end_rate.abs());
                if rim_mps > MAX_SPEED_MPS {
                    return Err(ScenarioError::invalid(
                        key("yaw_rate_dps"),
                        format!(
                            "gives a rim speed of {rim_mps:.1} m/s at radius {r} m; \
                             at most {MAX_SPEED_MPS} m/s is allowed"
                        ),
                    ));
                }
            } else {
                // With a jerk the speed may peak inside the segment, not only at its end.
                let peak_mps = seg
                    .turning_point_s(seg.accel_mps2, seg.jerk_mps3)
                    .map_or(0.0, |t| seg.vehicle_speed(speed_mps, t).0);
                let entry_mps = speed_mps;
                speed_mps = seg.vehicle_end_speed_mps(speed_mps);
                let fastest_mps = speed_mps.max(peak_mps);
                if fastest_mps > MAX_SPEED_MPS {
                    return Err(ScenarioError::invalid(
                        key("accel_mps2"),
                        format!(
                            "takes the speed to {fastest_mps:.1} m/s in the segment (entered \
                             at {entry_mps:.1} m/s); at most {MAX_SPEED_MPS} m/s is allowed"
                        ),
                    ));
                }
                let peak_pitch_rad = seg
                    .turning_point_s(seg.pitch_rate_radps, seg.pitch_accel_radps2)
                    .map_or(0.0, |t| pitch_rad + seg.pitch_change_rad(t));
                pitch_rad += seg.pitch_change_rad(seg.duration_s);
                let steepest_rad = if peak_pitch_rad.abs() > pitch_rad.abs() {
                    peak_pitch_rad
                } else {
                    pitch_rad
                };
                if steepest_rad.to_degrees().abs() > MAX_PITCH_DEG {
                    return Err(ScenarioError::invalid(
                        key("pitch_rate_dps"),
                        format!(
                            "takes the pitch to {:.1} deg in the segment; \
                             at most {MAX_PITCH_DEG} deg either way is allowed",
                            steepest_rad.to_degrees()
                        ),
                    ));
                }
            }
        }
        if self.motion.repeat && radius_m.is_none() {
            if pitch_rad.abs() > LAP_PITCH_TOLERANCE_RAD {
                return Err(ScenarioError::invalid(
                    "repeat",
                    format!(
                        "a lap must end at the pitch it starts with (0 deg), but ends at {:.6} deg",
                        pitch_rad.to_degrees()
                    ),
                ));
            }
            if (speed_mps - self.start.speed_mps).abs() > LAP_SPEED_TOLERANCE_MPS {
                return Err(ScenarioError::invalid(
                    "repeat",
                    format!(
                        "a lap must end at the speed it starts with ({} m/s), but ends at {speed_mps} m/s",
                        self.start.speed_mps
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// `value` in `lo..=hi` and finite, or an error naming `key`.
fn check(key: impl Into<String>, value: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be between {lo} and {hi}, got {value}"),
        ))
    }
}

/// [`check`] of an angle (or rate) stored in radians against limits in degrees; a hair of
/// slack so that a limit written in the file survives the conversion to radians and back.
fn check_deg(
    key: impl Into<String>,
    value_rad: f64,
    lo: f64,
    hi: f64,
) -> Result<(), ScenarioError> {
    let deg = value_rad.to_degrees();
    let slack = 1e-9 * hi.abs().max(lo.abs());
    if deg.is_finite() && deg >= lo - slack && deg <= hi + slack {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be between {lo} and {hi}, got {deg}"),
        ))
    }
}

/// `text` cut to its first [`MAX_MESSAGE_CHARS`] characters: a hostile value may be huge.
fn bounded(text: &str) -> String {
    let mut out: String = text.chars().take(MAX_MESSAGE_CHARS).collect();
    if out.len() < text.len() {
        out.push_str("...");
    }
    out
}

/// A TOML or schema error, with the line and the dotted key it is about, found from the span.
fn syntax_error(text: &str, error: &toml::de::Error) -> ScenarioError {
    let message = bounded(error.message());
    let Some(span) = error.span().filter(|s| s.start < s.end) else {
        return ScenarioError::Syntax {
            line: None,
            key: String::new(),
            message,
        };
    };
    let before = text.get(..span.start).unwrap_or("");
    let line_no = before.matches('\n').count() + 1;
    ScenarioError::Syntax {
        line: Some(line_no),
        key: key_at_line(text, line_no),
        message,
    }
}

/// The dotted key of line `line_no` (1-based): the enclosing `[table]` or `[[array]]` (with its
/// index) and the key before the `=` on that line. Best effort for inline tables.
fn key_at_line(text: &str, line_no: usize) -> String {
    let mut table = String::new();
    let mut arrays: Vec<(String, usize)> = Vec::new();
    let mut key = String::new();
    for line in text.lines().take(line_no) {
        let trimmed = line.trim();
        key.clear();
        if let Some(rest) = trimmed.strip_prefix("[[") {
            let name = rest.split("]]").next().unwrap_or("").trim().to_owned();
            let index = match arrays.iter_mut().find(|(n, _)| *n == name) {
                Some((_, count)) => {
                    *count += 1;
                    *count - 1
                }
                None => {
                    arrays.push((name.clone(), 1));
                    0
                }
            };
            table = format!("{name}[{index}]");
        } else if let Some(rest) = trimmed.strip_prefix('[') {
            table = rest.split(']').next().unwrap_or("").trim().to_owned();
        } else if let Some((k, _)) = trimmed.split_once('=') {
            key = k.trim().trim_matches('"').to_owned();
        }
    }
    let full = match (table.is_empty(), key.is_empty()) {
        (true, _) => key,
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    };
    bounded(&full)
}

#[cfg(test)]
mod tests {
    use super::route::{Route, quarter_corner_advance_m};
    use super::*;

    #[test]
    fn builtins_are_valid() {
        for name in Scenario::names() {
            let s = Scenario::builtin(name).unwrap();
            assert_eq!(s.name, *name);
            s.validate().unwrap();
        }
        assert!(Scenario::builtin("nope").is_none());
    }

    #[test]
    fn route_lengths_are_what_was_asked() {
        let mut r = Route::new(1.0, 1.0);
        // 1 s of ramp up, 4 s at 2 m/s², 1 s of ramp down: 6 s at a mean 5 m/s.
        r.speed_to(10.0, 2.0);
        assert!((r.leg_m - 30.0).abs() < 1e-12, "{}", r.leg_m);
        assert!((r.speed_mps - 10.0).abs() < 1e-12);
        assert_eq!(r.segments.len(), 3);
        // Too small a change to reach the peak: a triangle.
        r.speed_to(11.0, 2.0);
        assert_eq!(r.segments.len(), 5);
        assert!((r.speed_mps - 11.0).abs() < 1e-12);
        r.hill(0.05, 0.01, 3.0);
        r.finish_leg(400.0, 0.0, 2.5);
        assert!((r.leg_m - 400.0).abs() < 1e-9, "{}", r.leg_m);
        assert_eq!(r.speed_mps, 0.0);
        assert!(r.pitch_rad.abs() < 1e-15);
    }

    #[test]
    fn corner_advance_of_a_plain_arc() {
        // With a vanishing ramp the corner is a quarter circle of radius v/ω.
        let d = quarter_corner_advance_m(5.0, 0.25, 1e-9);
        assert!((d - 20.0).abs() < 1e-6, "{d}");
        // Transition curves make the corner wider than the plain arc.
        assert!(quarter_corner_advance_m(5.0, 0.25, 1.5) > 20.0);
    }

    #[test]
    fn validation_names_the_key() {
        let mut s = Scenario::builtin("urban").unwrap();
        s.motion.segments[3].accel_mps2 = f64::NAN;
        let e = s.validate().unwrap_err();
        assert_eq!(e.key(), "segment[3].accel_mps2");
        assert!(e.to_string().contains("must be between -20 and 20"), "{e}");

        let mut s = Scenario::builtin("urban").unwrap();
        s.motion.segments[1].accel_mps2 += 0.5;
        let e = s.validate().unwrap_err();
        assert_eq!(e.key(), "repeat", "{e}");

        let mut s = Scenario::builtin("static").unwrap();
        s.start.lat_rad = 89.0_f64.to_radians();
        assert_eq!(s.validate().unwrap_err().key(), "start.lat_deg");

        let mut s = Scenario::turntable(50.0, 0.2).unwrap();
        s.motion.segments[0].accel_mps2 = 1.0;
        assert_eq!(s.validate().unwrap_err().key(), "segment[0].accel_mps2");
        assert!(Scenario::turntable(50.0, -1.0).is_err());
        assert!(Scenario::turntable(f64::INFINITY, 0.2).is_err());
    }

    #[test]
    fn limits_written_in_degrees_survive_conversion() {
        let text = "name = \"x\"\nduration_s = 10\n[start]\nlat_deg = 85\nlon_deg = -180\nheading_deg = 360\n";
        Scenario::from_toml_str(text).unwrap();
    }

    #[test]
    fn speed_never_reverses() {
        let seg = Segment {
            accel_mps2: -2.0,
            ..Segment::new(10.0)
        };
        assert_eq!(seg.vehicle_speed(4.0, 1.0), (2.0, -2.0));
        assert_eq!(seg.vehicle_speed(4.0, 2.0), (0.0, 0.0));
        assert_eq!(seg.vehicle_speed(4.0, 9.0), (0.0, 0.0));
        assert_eq!(seg.vehicle_distance_m(4.0, 9.0), 4.0);
        assert_eq!(seg.vehicle_end_speed_mps(4.0), 0.0);
        let rounded = Segment {
            accel_mps2: -0.1,
            ..Segment::new(3.0)
        };
        assert_eq!(rounded.vehicle_end_speed_mps(0.3), 0.0);
    }

    #[test]
    fn key_of_a_line() {
        let text =
            "name = \"a\"\n[[segment]]\nduration_s = 1\n[[segment]]\nx = 2\n[start]\nlat_deg = 3\n";
        assert_eq!(key_at_line(text, 1), "name");
        assert_eq!(key_at_line(text, 3), "segment[0].duration_s");
        assert_eq!(key_at_line(text, 4), "segment[1]");
        assert_eq!(key_at_line(text, 5), "segment[1].x");
        assert_eq!(key_at_line(text, 7), "start.lat_deg");
    }
}
