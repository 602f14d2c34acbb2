//! The text formats of the open-source KF-GINS project, the research community's way to share
//! IMU and GNSS data and navigation solutions: streaming readers for its IMU and GNSS files and a
//! writer for its `.nav` rows (docs/kfgins.md).
//!
//! The readers take any [`BufRead`] and yield one result per data line, without allocating
//! ([`super::lines`]); an error names its 1-based line number, and reading goes on with the next
//! line. Empty lines and lines whose first non-blank byte is `#` or `%` are skipped.

use std::io::{self, BufRead, Write};

use thiserror::Error;

use super::lines::{Lines, MAX_COLUMNS, MAX_LINE_BYTES};
use super::rate::{GapSummary, RateCheck};

/// The largest mean angular rate an IMU row may carry, rad/s (about 5700 °/s, beyond the range
/// of any strapdown gyro).
pub const MAX_RATE_RADPS: f64 = 100.0;

/// The largest mean specific force an IMU row may carry, m/s² (about 100 g).
pub const MAX_FORCE_MPS2: f64 = 1000.0;

/// What is wrong with a line, and where.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("line {line}: {kind}")]
pub struct KfginsError {
    /// 1-based line number in the file, counting blank and comment lines.
    pub line: u64,
    /// What is wrong.
    pub kind: KfginsErrorKind,
}

/// What can be wrong with a line of a KF-GINS file.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum KfginsErrorKind {
    /// The underlying reader failed; the reader yields nothing after this.
    #[error("read failed: {0:?}")]
    Io(io::ErrorKind),
    /// The line is longer than [`MAX_LINE_BYTES`].
    #[error("line longer than {MAX_LINE_BYTES} bytes")]
    LineTooLong,
    /// The row has the wrong number of columns.
    #[error("{found} columns, expected {expected}")]
    ColumnCount {
        /// Columns found.
        found: usize,
        /// Columns the format allows.
        expected: &'static str,
    },
    /// A column is not a decimal number.
    #[error("column {column} is not a number")]
    NotANumber {
        /// 1-based column.
        column: usize,
    },
    /// A column is infinite or NaN.
    #[error("column {column} is not finite")]
    NonFinite {
        /// 1-based column.
        column: usize,
    },
    /// The time does not follow the previous row's (IMU: strictly increasing; GNSS:
    /// non-decreasing), so the interval would be zero or negative.
    #[error("time {t_s} s does not follow the previous row's {previous_s} s")]
    TimeNotIncreasing {
        /// The previous accepted row's time, s.
        previous_s: f64,
        /// This row's time, s.
        t_s: f64,
    },
    /// Latitude outside ±90°.
    #[error("latitude {lat_deg} deg outside ±90")]
    LatitudeOutOfRange {
        /// The latitude read, degrees.
        lat_deg: f64,
    },
    /// Longitude outside ±180°.
    #[error("longitude {lon_deg} deg outside ±180")]
    LongitudeOutOfRange {
        /// The longitude read, degrees.
        lon_deg: f64,
    },
    /// A standard deviation is negative or zero (a zero would give the fix infinite weight).
    #[error("standard deviation in column {column} is {value}: it must be positive")]
    StdNotPositive {
        /// 1-based column.
        column: usize,
        /// The value read.
        value: f64,
    },
    /// An increment is larger than any IMU measures: its mean rate over the interval is above
    /// [`MAX_RATE_RADPS`] or its mean specific force above [`MAX_FORCE_MPS2`].
    #[error(
        "increment in column {column} is {value}: more than any IMU measures over {interval_s} s"
    )]
    ImpossibleIncrement {
        /// 1-based column.
        column: usize,
        /// The value read, rad or m/s.
        value: f64,
        /// The interval it is checked over, s (1 s for the first row).
        interval_s: f64,
    },
}

impl KfginsErrorKind {
    /// A row of the format whose values are impossible (not finite, out of range, time not
    /// increasing, a standard deviation not positive, an increment no IMU measures): the row
    /// is refused and counted and reading goes on. Otherwise (columns, not a number, a long
    /// line, a read failure) the file is not in the format.
    pub fn is_refusal(&self) -> bool {
        matches!(
            self,
            Self::NonFinite { .. }
                | Self::TimeNotIncreasing { .. }
                | Self::LatitudeOutOfRange { .. }
                | Self::LongitudeOutOfRange { .. }
                | Self::StdNotPositive { .. }
                | Self::ImpossibleIncrement { .. }
        )
    }
}

/// One row of a KF-GINS IMU file: the increments over the interval that ends at `t_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuRow {
    /// End of the interval, s, on the file's own time scale.
    pub t_s: f64,
    /// Angle increment about the FRD body axes, rad.
    pub dtheta_frd_rad: [f64; 3],
    /// Velocity increment (integrated specific force) along the FRD body axes, m/s.
    pub dv_frd_mps: [f64; 3],
    /// Time since the previous row whose time was accepted, s; `None` on the first row.
    pub interval_s: Option<f64>,
    /// The interval differs from the nominal one by more than 50 % (missing or doubled
    /// samples). Only set once the nominal interval is known (`RATE_WINDOW` intervals in).
    pub gap: bool,
}

/// GNSS velocity of a 13-column GNSS row (columns 5–7, its sigmas 11–13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssVelocity {
    /// Velocity north, east, down, m/s.
    pub vel_ned_mps: [f64; 3],
    /// Its standard deviations north, east, down, m/s.
    pub std_ned_mps: [f64; 3],
}

/// One row of a KF-GINS GNSS file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssRow {
    /// Time of the fix, s, on the file's own time scale.
    pub t_s: f64,
    /// Geodetic latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Height above the ellipsoid, m.
    pub h_m: f64,
    /// Position standard deviations north, east, down, m (columns 5–7 of a 7-column row, 8–10
    /// of a 13-column one).
    pub std_ned_m: [f64; 3],
    /// Velocity, when the row has 13 columns.
    pub velocity: Option<GnssVelocity>,
}

/// One row of a KF-GINS `.nav` solution file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavRow {
    /// GPS week, 0 when unknown.
    pub week: u32,
    /// Time, s, on the input's own time scale, unchanged.
    pub t_s: f64,
    /// Geodetic latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Height above the ellipsoid, m.
    pub h_m: f64,
    /// Velocity north, east, down, m/s.
    pub vel_ned_mps: [f64; 3],
    /// Roll of the FRD body frame from the NED frame, degrees.
    pub roll_deg: f64,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Yaw (heading from north, clockwise seen from above), degrees.
    pub yaw_deg: f64,
}

/// Writes one `.nav` row with its line ending: week as an integer, time in the shortest form
/// that reads back as the same `f64`, lat/lon to 1e-9°, height and velocities to 0.1 mm and
/// mm/s, angles to 1e-6°.
pub fn write_nav_row(out: &mut impl Write, row: &NavRow) -> io::Result<()> {
    let [vn, ve, vd] = row.vel_ned_mps;
    writeln!(
        out,
        "{} {} {:.9} {:.9} {:.4} {:.4} {:.4} {:.4} {:.6} {:.6} {:.6}",
        row.week,
        row.t_s,
        row.lat_deg,
        row.lon_deg,
        row.h_m,
        vn,
        ve,
        vd,
        row.roll_deg,
        row.pitch_deg,
        row.yaw_deg
    )
}

/// Streams [`ImuRow`]s from a KF-GINS IMU file (exactly 7 columns a row, time strictly
/// increasing), watching the sample rate with a [`RateCheck`].
#[derive(Debug)]
pub struct ImuReader<R> {
    lines: Lines<R>,
    previous_t_s: Option<f64>,
    rate: RateCheck,
}

impl<R: BufRead> ImuReader<R> {
    /// A reader over an IMU file's text.
    pub fn new(inner: R) -> Self {
        Self {
            lines: Lines::new(inner),
            previous_t_s: None,
            rate: RateCheck::new(),
        }
    }

    /// The nominal IMU interval, s (median of the first `RATE_WINDOW` intervals), once seen.
    pub fn median_interval_s(&self) -> Option<f64> {
        self.rate.median_interval_s()
    }

    /// Intervals found to be gaps so far.
    pub fn gaps(&self) -> u64 {
        self.rate.gaps()
    }

    /// The gaps so far: how many, the longest, the rows they miss.
    pub fn gap_summary(&self) -> GapSummary {
        self.rate.summary()
    }

    /// A row from its numbers. A row refused for its time leaves the clock where it was; one
    /// refused for its increments moves it on (its interval is lost, as in a gap).
    fn row(
        &mut self,
        numbers: &[f64; MAX_COLUMNS],
        count: usize,
    ) -> Result<ImuRow, KfginsErrorKind> {
        if count != 7 {
            return Err(KfginsErrorKind::ColumnCount {
                found: count,
                expected: "7",
            });
        }
        let [t_s, gx, gy, gz, ax, ay, az, ..] = *numbers;
        if !t_s.is_finite() {
            return Err(KfginsErrorKind::NonFinite { column: 1 });
        }
        let interval_s = match self.previous_t_s {
            Some(previous_s) if t_s <= previous_s => {
                return Err(KfginsErrorKind::TimeNotIncreasing { previous_s, t_s });
            }
            Some(previous_s) => Some(t_s - previous_s),
            None => None,
        };
        self.previous_t_s = Some(t_s);
        let gap = interval_s.is_some_and(|i| self.rate.observe(i));
        let checked_s = interval_s.unwrap_or(1.0);
        for (k, value) in [gx, gy, gz, ax, ay, az].into_iter().enumerate() {
            let column = k + 2;
            if !value.is_finite() {
                return Err(KfginsErrorKind::NonFinite { column });
            }
            let limit = if k < 3 {
                MAX_RATE_RADPS
            } else {
                MAX_FORCE_MPS2
            };
            if value.abs() > limit * checked_s {
                return Err(KfginsErrorKind::ImpossibleIncrement {
                    column,
                    value,
                    interval_s: checked_s,
                });
            }
        }
        Ok(ImuRow {
            t_s,
            dtheta_frd_rad: [gx, gy, gz],
            dv_frd_mps: [ax, ay, az],
            interval_s,
            gap,
        })
    }
}

impl<R: BufRead> Iterator for ImuReader<R> {
    type Item = Result<ImuRow, KfginsError>;

    fn next(&mut self) -> Option<Self::Item> {
        next_row(self, |reader| &mut reader.lines, Self::row)
    }
}

/// Streams [`GnssRow`]s from a KF-GINS GNSS file (7 or 13 columns a row, time non-decreasing).
#[derive(Debug)]
pub struct GnssReader<R> {
    lines: Lines<R>,
    previous_t_s: Option<f64>,
}

impl<R: BufRead> GnssReader<R> {
    /// A reader over a GNSS file's text.
    pub fn new(inner: R) -> Self {
        Self {
            lines: Lines::new(inner),
            previous_t_s: None,
        }
    }

    fn row(
        &mut self,
        numbers: &[f64; MAX_COLUMNS],
        count: usize,
    ) -> Result<GnssRow, KfginsErrorKind> {
        if count != 7 && count != 13 {
            return Err(KfginsErrorKind::ColumnCount {
                found: count,
                expected: "7 or 13",
            });
        }
        if let Some(k) = numbers[..count].iter().position(|v| !v.is_finite()) {
            return Err(KfginsErrorKind::NonFinite { column: k + 1 });
        }
        // KF-GINS's layouts: `t lat lon h σN σE σD`, or with the velocity before the sigmas,
        // `t lat lon h vN vE vD σN σE σD σvN σvE σvD` (its src/fileio/gnssfileloader.h).
        let [t_s, lat_deg, lon_deg, h_m, ..] = *numbers;
        let (first_std_column, velocity) = if count == 13 {
            let [_, _, _, _, vn, ve, vd, _, _, _, svn, sve, svd] = *numbers;
            let velocity = GnssVelocity {
                vel_ned_mps: [vn, ve, vd],
                std_ned_mps: [svn, sve, svd],
            };
            (8, Some(velocity))
        } else {
            (5, None)
        };
        if let Some(previous_s) = self.previous_t_s {
            if t_s < previous_s {
                return Err(KfginsErrorKind::TimeNotIncreasing { previous_s, t_s });
            }
        }
        if lat_deg.abs() > 90.0 {
            return Err(KfginsErrorKind::LatitudeOutOfRange { lat_deg });
        }
        if lon_deg.abs() > 180.0 {
            return Err(KfginsErrorKind::LongitudeOutOfRange { lon_deg });
        }
        let last_std_column = if count == 13 { 13 } else { 7 };
        for column in first_std_column..=last_std_column {
            let value = numbers[column - 1];
            if value <= 0.0 {
                return Err(KfginsErrorKind::StdNotPositive { column, value });
            }
        }
        let s = first_std_column - 1;
        self.previous_t_s = Some(t_s);
        Ok(GnssRow {
            t_s,
            lat_deg,
            lon_deg,
            h_m,
            std_ned_m: [numbers[s], numbers[s + 1], numbers[s + 2]],
            velocity,
        })
    }
}

impl<R: BufRead> Iterator for GnssReader<R> {
    type Item = Result<GnssRow, KfginsError>;

    fn next(&mut self) -> Option<Self::Item> {
        next_row(self, |reader| &mut reader.lines, Self::row)
    }
}

/// A reader's next row: the next data line's numbers made a row by `row`, or what is wrong
/// with the line, with its number.
fn next_row<Reader, R: BufRead, Row>(
    reader: &mut Reader,
    lines: impl Fn(&mut Reader) -> &mut Lines<R>,
    row: impl FnOnce(&mut Reader, &[f64; MAX_COLUMNS], usize) -> Result<Row, KfginsErrorKind>,
) -> Option<Result<Row, KfginsError>> {
    let mut numbers = [0.0; MAX_COLUMNS];
    let count = match lines(reader).next_numbers(&mut numbers)? {
        Ok(count) => count,
        Err(e) => return Some(Err(e)),
    };
    let result = row(reader, &numbers, count);
    Some(result.map_err(|kind| lines(reader).error(kind)))
}
