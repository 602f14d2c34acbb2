//! Lines of a KF-GINS text file split into numbers, without allocating: a line lying whole in
//! the reader's buffer is parsed where it lies; one that straddles the buffer's end is copied
//! into a fixed buffer of [`MAX_LINE_BYTES`], and a longer one is refused and skipped as it
//! streams past, never held.

use std::io::{self, BufRead};

use super::format::{KfginsError, KfginsErrorKind};

/// The longest line accepted, in bytes without its line ending.
pub const MAX_LINE_BYTES: usize = 4096;

/// The largest number of columns any row has (a GNSS row with velocity).
pub(crate) const MAX_COLUMNS: usize = 13;

/// Reads lines and splits them into numbers.
#[derive(Debug)]
pub(crate) struct Lines<R> {
    inner: R,
    buf: Box<[u8; MAX_LINE_BYTES]>,
    line: u64,
    failed: bool,
}

impl<R: BufRead> Lines<R> {
    pub(crate) fn new(inner: R) -> Self {
        Self {
            inner,
            buf: Box::new([0; MAX_LINE_BYTES]),
            line: 0,
            failed: false,
        }
    }

    /// An error on the line read last.
    pub(crate) fn error(&self, kind: KfginsErrorKind) -> KfginsError {
        KfginsError {
            line: self.line,
            kind,
        }
    }

    /// The next data line's numbers (how many, at most [`MAX_COLUMNS`] stored), skipping blank
    /// and comment lines; `None` at the end of input and after a read failure.
    pub(crate) fn next_numbers(
        &mut self,
        numbers: &mut [f64; MAX_COLUMNS],
    ) -> Option<Result<usize, KfginsError>> {
        loop {
            if self.failed {
                return None;
            }
            // A whole line in the reader's buffer: parsed in place.
            let parsed = match self.inner.fill_buf() {
                Ok(available) => memchr::memchr(b'\n', available)
                    .filter(|&end| end <= MAX_LINE_BYTES)
                    .map(|end| (end, parse_numbers(&available[..end], numbers))),
                Err(_) => None,
            };
            let parsed = match parsed {
                Some((end, parsed)) => {
                    self.inner.consume(end + 1);
                    self.line = self.line.saturating_add(1);
                    parsed
                }
                None => match self.read_straddling() {
                    Ok(Some(len)) => parse_numbers(&self.buf[..len], numbers),
                    Ok(None) => return None,
                    Err(e) => return Some(Err(e)),
                },
            };
            match parsed {
                Ok(Some(count)) => return Some(Ok(count)),
                Ok(None) => continue,
                Err(kind) => return Some(Err(self.error(kind))),
            }
        }
    }

    /// Reads a line piece by piece into the fixed buffer: its length, `None` at the end of
    /// input; a line longer than the buffer is consumed and refused.
    fn read_straddling(&mut self) -> Result<Option<usize>, KfginsError> {
        let mut len = 0;
        let mut too_long = false;
        let mut any = false;
        loop {
            let available = match self.inner.fill_buf() {
                Ok(bytes) => bytes,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    self.failed = true;
                    self.line = self.line.saturating_add(1);
                    return Err(self.error(KfginsErrorKind::Io(e.kind())));
                }
            };
            if available.is_empty() {
                if !any {
                    return Ok(None);
                }
                break;
            }
            any = true;
            let newline = memchr::memchr(b'\n', available);
            let chunk = &available[..newline.unwrap_or(available.len())];
            if !too_long {
                match self.buf.get_mut(len..len + chunk.len()) {
                    Some(dst) => {
                        dst.copy_from_slice(chunk);
                        len += chunk.len();
                    }
                    None => too_long = true,
                }
            }
            let used = chunk.len() + usize::from(newline.is_some());
            self.inner.consume(used);
            if newline.is_some() {
                break;
            }
        }
        self.line = self.line.saturating_add(1);
        if too_long {
            return Err(self.error(KfginsErrorKind::LineTooLong));
        }
        Ok(Some(len))
    }
}

/// Column separators: blanks and commas, as KF-GINS's loader splits (`", \t"`).
fn is_separator(b: u8) -> bool {
    b.is_ascii_whitespace() || b == b','
}

/// Splits a line into numbers; `None` for a blank or comment line. Counts every column even
/// past [`MAX_COLUMNS`], so a too-long row reports how many it had. Values are not checked
/// here (`nan`, `inf` and `1e400` read as what they are).
pub(crate) fn parse_numbers(
    line: &[u8],
    numbers: &mut [f64; MAX_COLUMNS],
) -> Result<Option<usize>, KfginsErrorKind> {
    match line.iter().find(|b| !b.is_ascii_whitespace()) {
        None | Some(b'#') | Some(b'%') => return Ok(None),
        Some(_) => {}
    }
    let mut count = 0;
    for token in line.split(|&b| is_separator(b)).filter(|t| !t.is_empty()) {
        count += 1;
        if let Some(slot) = numbers.get_mut(count - 1) {
            *slot = parse_f64(token).ok_or(KfginsErrorKind::NotANumber { column: count })?;
        }
    }
    Ok(Some(count))
}

/// A decimal number, the whole token: `fast_float2` (Lemire's algorithm, correctly rounded like
/// `str::parse`, and taking the bytes as they are, without a UTF-8 check first). It accepts
/// what `str::parse::<f64>` accepts (`nan`, `inf`, `infinity` in any case, a sign, `1.`, `.5`,
/// exponents); a token it reads only in part is not a number.
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    match fast_float2::parse_partial::<f64, _>(token) {
        Ok((value, len)) if len == token.len() => Some(value),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The fast parser reads what `str::parse::<f64>` reads, to the same bits, and refuses
        /// what it refuses, on number-like text.
        #[test]
        fn parses_as_std_does(token in "[-+]?[0-9]{0,20}[.]?[0-9]{0,20}([eE][-+]?[0-9]{0,4})?|[-+]?(nan|NaN|inf|Infinity|INF|infinit)|[-+.eE0-9a-z]{0,12}") {
            let ours = parse_f64(token.as_bytes());
            let std = token.parse::<f64>().ok();
            prop_assert_eq!(ours.map(f64::to_bits).filter(|_| !ours.is_some_and(f64::is_nan)),
                            std.map(f64::to_bits).filter(|_| !std.is_some_and(f64::is_nan)));
            prop_assert_eq!(ours.is_some_and(f64::is_nan), std.is_some_and(f64::is_nan));
        }

        /// Any f64 written in Rust's shortest form reads back to the same bits.
        #[test]
        fn shortest_form_round_trips(x in any::<f64>().prop_filter("finite", |x| x.is_finite())) {
            prop_assert_eq!(parse_f64(x.to_string().as_bytes()).map(f64::to_bits), Some(x.to_bits()));
            prop_assert_eq!(parse_f64(format!("{x:e}").as_bytes()).map(f64::to_bits), Some(x.to_bits()));
        }
    }

    #[test]
    fn a_line_splits_on_blanks_tabs_and_commas() {
        let mut numbers = [0.0; MAX_COLUMNS];
        assert_eq!(
            parse_numbers(b" 1,2\t3 ,, 4e1  -5. \r", &mut numbers),
            Ok(Some(5))
        );
        assert_eq!(numbers[..5], [1.0, 2.0, 3.0, 40.0, -5.0]);
        assert_eq!(
            parse_numbers(b"1 2x 3", &mut numbers),
            Err(KfginsErrorKind::NotANumber { column: 2 })
        );
        assert_eq!(parse_numbers(b"  % comment", &mut numbers), Ok(None));
        assert_eq!(parse_numbers(b"\t\r", &mut numbers), Ok(None));
    }
}
