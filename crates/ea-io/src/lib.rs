//! # ea-io — eaplan's file formats, read with bounds
//!
//! * [`curves`] — long-form constant-current discharge data (CSV): [`read_cc_curves`],
//!   [`load_cc_curves_file`];
//! * [`capacity`] — capacity checks versus flights (CSV) for the fade-law fit:
//!   [`read_capacity_checks`], [`load_capacity_checks_file`]; resistance measurements versus
//!   flights for the resistance-growth fit: [`read_resistance_checks`],
//!   [`load_resistance_checks_file`];
//! * [`cell`] — the cell JSON file that `eaplan discharge fit` writes and `--cell` reads:
//!   [`read_cell_spec`], [`load_cell_file`], [`write_cell_spec`].
//!
//! ## Limits (refused beyond, with an error naming the file)
//!
//! | what | limit |
//! |---|---|
//! | a curves CSV file | [`MAX_CURVES_BYTES`] = 256 MiB, [`MAX_CURVE_ROWS`] = 10 000 000 data rows |
//! | a cell JSON file, a capacity-check file | [`MAX_CELL_BYTES`] = 16 MiB (capacity checks: 10⁶ rows) |
//! | the file itself | a regular file: a directory, FIFO or device (`/dev/zero`) is refused |
//! | a value echoed in a message | [`ECHO_CHARS`] = 40 characters, then `…` |
//!
//! Values in a curves file must be physical ([`curves`] states the ranges); a file that could
//! only be written with `NaN`/`null` is never written ([`write_cell_spec`]).

pub mod capacity;
pub mod cell;
pub mod curves;
pub mod date;
pub mod fleet_checks;
pub mod records;

use std::fmt;
use std::io::Read;
use std::path::Path;

pub use capacity::{
    CapacityChecks, ResistanceChecks, load_capacity_checks_file, load_resistance_checks_file,
    read_capacity_checks, read_resistance_checks,
};
pub use cell::{load_cell_file, read_cell_spec, write_cell_spec};
pub use curves::{CcCurve, CcData, load_cc_curves_file, read_cc_curves};
pub use fleet_checks::{FleetCheck, FleetChecks, load_fleet_checks_file, read_fleet_checks};
pub use records::{Record, RecordColumns, RecordSample, load_records_file, read_records};

use ea_model::ModelError;

/// Largest curves CSV file accepted, bytes (256 MiB).
pub const MAX_CURVES_BYTES: u64 = 256 * 1024 * 1024;
/// Largest number of data rows of a curves CSV file.
pub const MAX_CURVE_ROWS: usize = 10_000_000;
/// Largest cell JSON file accepted, bytes (16 MiB).
pub const MAX_CELL_BYTES: u64 = 16 * 1024 * 1024;
/// Largest charge-record or capacity-check CSV file accepted (`eaplan charge fit`), bytes
/// (64 MiB).
pub const MAX_CHARGE_DATA_BYTES: u64 = 64 * 1024 * 1024;
/// Characters of an input value echoed in an error message before it is cut with `…`.
pub const ECHO_CHARS: usize = 40;

/// Errors of reading and writing eaplan's files (and of fits on their data).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A problem at a place in an input file.
    #[error("{file}{}: {message}", Location(*.line, .column.as_deref()))]
    Input {
        /// Name of the input (file path or `<stdin>`).
        file: String,
        /// Line in the file (1-based), if the problem has one.
        line: Option<u64>,
        /// Column (or field) name, if the problem has one.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A file that cannot be opened or is not one eaplan reads (directory, device, too large).
    #[error("cannot {verb} {path}: {message}")]
    Open {
        /// `open` or `read`.
        verb: &'static str,
        /// The kind of file (`curves file`, `cell file`).
        what: String,
        /// The path as given.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The data cannot support the requested fit.
    #[error("{0}")]
    Fit(String),
    /// A file would be written with a value that cannot be represented (NaN, infinity).
    #[error("refusing to write the {what}: {field} = {value} is not a finite number")]
    NotFinite {
        /// What was being written.
        what: &'static str,
        /// Dotted path of the value.
        field: String,
        /// The value as text.
        value: String,
    },
    /// An invalid model parameter.
    #[error(transparent)]
    Model(#[from] ModelError),
}

struct Location<'a>(Option<u64>, Option<&'a str>);

impl fmt::Display for Location<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(l) = self.0 {
            write!(f, ":{l}")?;
        }
        if let Some(c) = self.1 {
            write!(f, ": column {}", clip(c))?;
        }
        Ok(())
    }
}

/// An [`Error::Input`].
pub fn input_err(file: &str, line: Option<u64>, column: Option<&str>, message: String) -> Error {
    Error::Input {
        file: file.to_string(),
        line,
        column: column.map(str::to_string),
        message,
    }
}

/// A finite number from a CSV cell of `file:line`, column `name`, or an error that names them
/// (an empty cell, text that is not a number, NaN or infinity), echoing at most a clipped value.
pub(crate) fn parse_number(file: &str, line: u64, name: &str, raw: &str) -> Result<f64, Error> {
    let fail = |message: String| Err(input_err(file, Some(line), Some(name), message));
    if raw.is_empty() {
        return fail("empty cell".into());
    }
    match raw.parse::<f64>() {
        Err(_) => fail(format!("\"{}\" is not a number", clip(raw))),
        Ok(v) if !v.is_finite() => fail(format!("{} is not a finite number", clip(raw))),
        Ok(v) => Ok(v),
    }
}

/// The one-line refusal of a measured `what` (`capacity`, `SOH`) of `v` outside `(0, max]`,
/// in `unit` (empty for a ratio), or `None` when `v` is inside (NaN is outside). The bound is
/// written plainly below 10⁶ and in scientific notation from there (`(0, 10000] Ah`,
/// `(0, 1e6] mOhm`).
pub(crate) fn outside_positive(what: &str, v: f64, unit: &str, max: f64) -> Option<String> {
    if v > 0.0 && v <= max {
        return None;
    }
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    let max = if max >= 1e6 {
        format!("{max:e}")
    } else {
        format!("{max}")
    };
    Some(format!(
        "{what} {}{unit} is outside the accepted (0, {max}]{unit}",
        ea_model::error::number(v)
    ))
}

/// `s` cut to [`ECHO_CHARS`] characters with `…` when longer (for echoing input in errors).
pub fn clip(s: &str) -> String {
    let cut = match s.char_indices().nth(ECHO_CHARS) {
        None => s.to_string(),
        Some((k, _)) => format!("{}…", &s[..k]),
    };
    one_line(&cut)
}

/// `s` with every control character escaped (`\n`, `\t`, `\u{…}`), so an echoed value can
/// never break the one-line error.
fn one_line(s: &str) -> String {
    if !s.chars().any(char::is_control) {
        return s.to_string();
    }
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A message from a parser that may quote input, cut to a few lines' worth (200 characters).
pub(crate) fn clip_long(s: &str) -> String {
    one_line(&match s.char_indices().nth(200) {
        None => s.to_string(),
        Some((k, _)) => format!("{}…", &s[..k]),
    })
}

/// Checks that `path` names a regular file (not missing, not a directory, not a device, FIFO or
/// socket) and returns its metadata: the one regular-file check of every input file eaplan
/// reads (the scenario, the cell, the fleet file, data files).
///
/// # Errors
/// [`Error::Open`]: `cannot read PATH: no such file`, `… is a directory, not a WHAT`, `… is not
/// a regular file (a device, FIFO or socket), not a WHAT`, or the system's reason.
pub fn check_regular_file(path: &Path, what: &str) -> Result<std::fs::Metadata, Error> {
    let err = |message: String| Error::Open {
        verb: "read",
        what: what.to_string(),
        path: path.display().to_string(),
        message,
    };
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(err("no such file".into()));
        }
        Err(e) => return Err(err(e.to_string())),
    };
    if meta.is_dir() {
        return Err(err(format!("is a directory, not a {what}")));
    }
    if !meta.is_file() {
        return Err(err(format!(
            "is not a regular file (a device, FIFO or socket), not a {what}"
        )));
    }
    Ok(meta)
}

/// Opens `path` for reading when it is a regular file of at most `max_bytes`.
///
/// # Errors
/// Not a regular file ([`check_regular_file`]), cannot be opened (permission), or larger than
/// `max_bytes`; `what` names the kind of file in the message.
pub fn open_regular(path: &Path, what: &str, max_bytes: u64) -> Result<std::fs::File, Error> {
    let err = |verb: &'static str, message: String| Error::Open {
        verb,
        what: what.to_string(),
        path: path.display().to_string(),
        message,
    };
    let meta = check_regular_file(path, what)?;
    if meta.len() > max_bytes {
        return Err(err(
            "read",
            format!(
                "the {what} has {} bytes, above the limit of {} MiB",
                meta.len(),
                max_bytes / (1024 * 1024)
            ),
        ));
    }
    std::fs::File::open(path).map_err(|e| err("open", e.to_string()))
}

/// Reads `path` as UTF-8 text when it is a regular file of at most `max_bytes` (checked by
/// [`open_regular`] before the first byte is read, and again while reading, so a file that grows
/// meanwhile cannot run past the cap): the one bounded reader of a text input file (a fleet
/// file, a scenario file).
///
/// # Errors
/// As [`open_regular`]; a file that grows past `max_bytes` while it is read, or is not UTF-8.
pub fn read_regular_to_string(path: &Path, what: &str, max_bytes: u64) -> Result<String, Error> {
    let f = open_regular(path, what, max_bytes)?;
    let mut text = String::new();
    Capped::new(f, max_bytes)
        .read_to_string(&mut text)
        .map_err(|e| Error::Open {
            verb: "read",
            what: what.to_string(),
            path: path.display().to_string(),
            message: if is_cap_error(&e) {
                format!(
                    "the {what} grew past the limit of {} MiB while it was read",
                    max_bytes / (1024 * 1024)
                )
            } else {
                e.to_string()
            },
        })?;
    Ok(text)
}

/// The 1-based line and column (in characters) of byte `offset` in `text`: where a parser's
/// span points, for messages `file:line:column`. An offset past the end is the end; one inside
/// a character is that character.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut o = offset.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    let upto = &text[..o];
    let line = upto.matches('\n').count() + 1;
    let column = upto.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Marker text of the error a [`Capped`] reader returns past its limit.
const CAP_MESSAGE: &str = "input larger than the limit";

/// A reader that fails (instead of ending) once more than `left` bytes come through, so a
/// stream cannot grow without bound and a cut stream is never taken for a complete one.
pub(crate) struct Capped<R> {
    inner: R,
    left: u64,
}

impl<R: Read> Capped<R> {
    pub(crate) fn new(inner: R, limit: u64) -> Self {
        Self { inner, left: limit }
    }
}

impl<R: Read> Read for Capped<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.left == 0 {
            // probe: one more byte means the limit is exceeded
            let mut one = [0u8; 1];
            return match self.inner.read(&mut one)? {
                0 => Ok(0),
                _ => Err(std::io::Error::other(CAP_MESSAGE)),
            };
        }
        let n = buf
            .len()
            .min(usize::try_from(self.left).unwrap_or(usize::MAX));
        let got = self.inner.read(&mut buf[..n])?;
        self.left -= got as u64;
        Ok(got)
    }
}

/// A CSV reader of `reader` as every eaplan data file is read: `#` comment lines, fields trimmed,
/// rows of any length (checked by the caller), at most `limit` bytes.
pub(crate) fn csv_reader<R: std::io::Read>(reader: R, limit: u64) -> csv::Reader<Capped<R>> {
    csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(Capped::new(reader, limit))
}

/// A data row of a CSV text and its 1-based line in the file.
pub type CsvRow = (u64, csv::StringRecord);

/// A whole CSV text read as every eaplan data file is read (`#` comment lines, fields trimmed,
/// rows of any length): its lower-cased header and each data row with its line, rows whose
/// every field is empty skipped. For the readers outside this crate whose rows are not one
/// fixed schema (charge records, a pooled fit's cells); `source` names the file in errors and
/// `what` the reader that refuses more than `max_rows` rows.
///
/// # Errors
/// Text that is not valid CSV (naming the line), more than `max_rows` data rows, or none.
pub fn csv_rows(
    text: &str,
    source: &str,
    what: &str,
    max_rows: usize,
) -> Result<(Vec<String>, Vec<CsvRow>), Error> {
    let mut rdr = csv_reader(text.as_bytes(), u64::MAX);
    let bad = |e: csv::Error| csv_error(source, what, u64::MAX, &e);
    let header = csv_headers(&mut rdr, bad)?;
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(bad)?;
        if rec.iter().all(str::is_empty) {
            continue;
        }
        if rows.len() == max_rows {
            let line = rec.position().map(csv::Position::line);
            return Err(input_err(
                source,
                line,
                None,
                format!("more than {max_rows} data rows: the most {what} takes"),
            ));
        }
        rows.push((rec.position().map_or(0, csv::Position::line), rec));
    }
    if rows.is_empty() {
        return Err(input_err(source, None, None, "no data rows".into()));
    }
    Ok((header, rows))
}

/// The lower-cased, trimmed header names of a CSV reader made by [`csv_reader`].
pub(crate) fn csv_headers<R: std::io::Read>(
    rdr: &mut csv::Reader<R>,
    csv_err: impl Fn(csv::Error) -> Error,
) -> Result<Vec<String>, Error> {
    Ok(rdr
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(|h| h.trim().to_ascii_lowercase())
        .collect())
}

/// The error of a CSV reader made by [`csv_reader`]: over the size limit (`what` names the
/// kind of file), or not valid CSV at a line.
pub(crate) fn csv_error(source: &str, what: &str, limit: u64, e: &csv::Error) -> Error {
    if let csv::ErrorKind::Io(io) = e.kind()
        && is_cap_error(io)
    {
        return input_err(
            source,
            None,
            None,
            format!(
                "larger than the limit of {} MiB for {what}",
                limit / (1024 * 1024)
            ),
        );
    }
    let line = e.position().map(|p| p.line());
    input_err(source, line, None, format!("not valid CSV: {e}"))
}

/// `true` when `e` is the error of a [`Capped`] reader.
pub(crate) fn is_cap_error(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::Other && e.to_string() == CAP_MESSAGE
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_measured_value_outside_its_positive_range_is_refused_with_the_bound_as_written() {
        assert_eq!(outside_positive("capacity", 3.0, "Ah", 1e4), None);
        assert_eq!(outside_positive("SOH", 1.5, "", 1.5), None);
        assert_eq!(
            outside_positive("capacity", 0.0, "Ah", 1e4).unwrap(),
            "capacity 0 Ah is outside the accepted (0, 10000] Ah"
        );
        assert_eq!(
            outside_positive("SOH", 2.0, "", 1.5).unwrap(),
            "SOH 2 is outside the accepted (0, 1.5]"
        );
        assert_eq!(
            outside_positive("DCIR", 2e6, "mOhm", 1e6).unwrap(),
            "DCIR 2000000 mOhm is outside the accepted (0, 1e6] mOhm"
        );
        assert!(outside_positive("capacity", f64::NAN, "Ah", 1e4).is_some());
    }

    #[test]
    fn csv_rows_give_lines_skip_blank_rows_and_refuse_beyond_the_limit() {
        let text = "# made by hand\nCell, Q\na,1\n,\nb,2\n";
        let (header, rows) = csv_rows(text, "c.csv", "a test", 2).unwrap();
        assert_eq!(header, ["cell", "q"]);
        let got: Vec<(u64, &str)> = rows.iter().map(|(l, r)| (*l, &r[0])).collect();
        assert_eq!(got, [(3, "a"), (5, "b")]);
        let e = csv_rows(text, "c.csv", "a test", 1)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "c.csv:5: more than 1 data rows: the most a test takes");
        let e = csv_rows("cell,q\n", "c.csv", "a test", 2)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "c.csv: no data rows");
    }

    #[test]
    fn clip_cuts_long_values_on_char_boundaries() {
        assert_eq!(clip("short"), "short");
        let long = "9".repeat(1000);
        let c = clip(&long);
        assert_eq!(c.chars().count(), ECHO_CHARS + 1);
        assert!(c.ends_with('…'));
        let wide = "é".repeat(100);
        assert_eq!(clip(&wide).chars().count(), ECHO_CHARS + 1);
    }

    #[test]
    fn capped_reader_fails_past_its_limit() {
        let mut s = String::new();
        assert!(
            Capped::new("abc".as_bytes(), 3)
                .read_to_string(&mut s)
                .is_ok()
        );
        let e = Capped::new("abcd".as_bytes(), 3)
            .read_to_string(&mut String::new())
            .unwrap_err();
        assert!(is_cap_error(&e));
    }

    #[test]
    fn line_col_counts_lines_and_characters() {
        let t = "ab\ncé d\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 3), (2, 1));
        // 'é' is two bytes: the column counts characters
        assert_eq!(line_col(t, 6), (2, 3));
        // inside 'é', and past the end
        assert_eq!(line_col(t, 5), (2, 2));
        assert_eq!(line_col(t, 1000), (3, 1));
    }

    #[test]
    fn read_regular_to_string_reads_files_and_refuses_devices_and_size() {
        let p = std::env::temp_dir().join(format!("ea-io-read-{}.txt", std::process::id()));
        std::fs::write(&p, "years = 3\n").unwrap();
        assert_eq!(
            read_regular_to_string(&p, "fleet file", 100).unwrap(),
            "years = 3\n"
        );
        let e = read_regular_to_string(&p, "fleet file", 4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("above the limit"), "{e}");
        std::fs::write(&p, [0xff, 0xfe]).unwrap();
        let e = read_regular_to_string(&p, "fleet file", 100)
            .unwrap_err()
            .to_string();
        assert!(e.contains("UTF-8"), "{e}");
        let _ = std::fs::remove_file(&p);
        if Path::new("/dev/zero").exists() {
            let e = read_regular_to_string(Path::new("/dev/zero"), "fleet file", 1 << 24)
                .unwrap_err()
                .to_string();
            assert!(e.contains("is not a regular file"), "{e}");
        }
    }

    #[test]
    fn open_regular_refuses_directories_and_devices() {
        let d = std::env::temp_dir();
        let e = open_regular(&d, "curves file", 10).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        if Path::new("/dev/zero").exists() {
            let e = open_regular(Path::new("/dev/zero"), "cell file", 10)
                .unwrap_err()
                .to_string();
            assert!(e.contains("is not a regular file"), "{e}");
        }
        let e = open_regular(Path::new("/nonexistent/x"), "cell file", 10)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "cannot read /nonexistent/x: no such file");
    }
}
