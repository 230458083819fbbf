//! Capacity checks (CSV): a flight (or cycle) count and a measured capacity per row, for
//! `eaplan fade fit`. Columns are chosen by name (case-insensitive; by default
//! `missions_before_rpt` and `rpt_capacity_ah`, the CMU eVTOL layout); other columns are
//! ignored and `#` starts a comment line.
//!
//! Accepted: flight counts finite, `>= 0` and strictly increasing; capacities in
//! `(0, `[`CAPACITY_MAX_AH`]`]` Ah that do not rise above their running minimum by more than
//! [`RISE_TOLERANCE_FRACTION`] of the first capacity (fade does not reverse; a larger rise is a
//! mixed-up file or several cells in one). At most [`crate::MAX_CELL_BYTES`] (16 MiB) and
//! [`MAX_CHECK_ROWS`] rows.

use std::io::Read;
use std::path::Path;

use ea_model::error::number;

use crate::{Error, clip, input_err};

/// Default flight-count column.
pub const DEFAULT_X: &str = "missions_before_rpt";
/// Default capacity column.
pub const DEFAULT_Y: &str = "rpt_capacity_ah";
/// Largest capacity accepted, Ah.
pub const CAPACITY_MAX_AH: f64 = 1e4;
/// Largest rise of the capacity above its running minimum, as a fraction of the first one.
pub const RISE_TOLERANCE_FRACTION: f64 = 0.02;
/// Largest number of rows of a capacity-check file.
pub const MAX_CHECK_ROWS: usize = 1_000_000;

/// Capacity checks read from one file.
#[derive(Debug, Clone, PartialEq)]
pub struct CapacityChecks {
    /// Name of the input, for messages.
    pub source: String,
    /// Flights (or cycles) before each check.
    pub flights: Vec<f64>,
    /// Measured capacity, Ah.
    pub capacity_ah: Vec<f64>,
    /// Line of each check in the file.
    pub lines: Vec<u64>,
}

/// Reads the capacity checks at `path` (see [`read_capacity_checks`]).
///
/// # Errors
/// See [`crate::open_regular`] and [`read_capacity_checks`].
pub fn load_capacity_checks_file(
    path: &Path,
    x_col: &str,
    y_col: &str,
) -> Result<CapacityChecks, Error> {
    let f = crate::open_regular(path, "capacity-check file", crate::MAX_CELL_BYTES)?;
    read_capacity_checks(
        std::io::BufReader::new(f),
        &path.display().to_string(),
        x_col,
        y_col,
    )
}

/// Reads capacity checks from CSV with the flight column `x_col` and capacity column `y_col`.
///
/// # Errors
/// A missing column, a non-numeric, non-finite or out-of-range cell, flight counts that do not
/// increase, a capacity that rises by more than noise, no rows, too many rows or bytes — naming
/// `source`, the line and the column.
pub fn read_capacity_checks<R: Read>(
    reader: R,
    source: &str,
    x_col: &str,
    y_col: &str,
) -> Result<CapacityChecks, Error> {
    let mut rdr = crate::csv_reader(reader, crate::MAX_CELL_BYTES);
    let csv_err = |e: csv::Error| {
        crate::csv_error(source, "a capacity-check file", crate::MAX_CELL_BYTES, &e)
    };
    let headers = crate::csv_headers(&mut rdr, csv_err)?;
    let find = |name: &str, flag: &str| {
        let want = name.to_ascii_lowercase();
        headers.iter().position(|h| *h == want).ok_or_else(|| {
            input_err(
                source,
                Some(1),
                None,
                format!(
                    "no column \"{}\" ({flag}); found {}",
                    clip(name),
                    clip(&headers.join(", "))
                ),
            )
        })
    };
    let xi = find(x_col, "--x")?;
    let yi = find(y_col, "--y")?;
    let (xn, yn) = (clip(x_col), clip(y_col));
    let mut out = CapacityChecks {
        source: source.to_string(),
        flights: Vec::new(),
        capacity_ah: Vec::new(),
        lines: Vec::new(),
    };
    let mut record = csv::StringRecord::new();
    let mut y_min = f64::INFINITY;
    while rdr.read_record(&mut record).map_err(csv_err)? {
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(str::is_empty) {
            continue;
        }
        if out.flights.len() >= MAX_CHECK_ROWS {
            return Err(input_err(
                source,
                Some(line),
                None,
                format!("more than {MAX_CHECK_ROWS} rows: the limit of a capacity-check file"),
            ));
        }
        let cell = |k: usize, name: &str| -> Result<f64, Error> {
            let raw = record.get(k).unwrap_or("");
            crate::parse_number(source, line, name, raw)
        };
        let x = cell(xi, &xn)?;
        let y = cell(yi, &yn)?;
        if x < 0.0 {
            return Err(input_err(
                source,
                Some(line),
                Some(&xn),
                format!("flights {} must be >= 0", number(x)),
            ));
        }
        if let Some(&prev) = out.flights.last()
            && x <= prev
        {
            return Err(input_err(
                source,
                Some(line),
                Some(&xn),
                format!(
                    "flights {} after {}: the flight counts must increase (one cell per file, in order)",
                    number(x),
                    number(prev)
                ),
            ));
        }
        if !(y > 0.0 && y <= CAPACITY_MAX_AH) {
            return Err(input_err(
                source,
                Some(line),
                Some(&yn),
                format!(
                    "capacity {} Ah is outside the accepted (0, {CAPACITY_MAX_AH}] Ah",
                    number(y)
                ),
            ));
        }
        if let Some(&first) = out.capacity_ah.first()
            && y - y_min > RISE_TOLERANCE_FRACTION * first
        {
            return Err(input_err(
                source,
                Some(line),
                Some(&yn),
                format!(
                    "capacity {} Ah rises {:.1} % above the earlier {} Ah, more than the {} % of noise accepted: capacity fade does not reverse",
                    number(y),
                    100.0 * (y - y_min) / first,
                    number(y_min),
                    100.0 * RISE_TOLERANCE_FRACTION
                ),
            ));
        }
        y_min = y_min.min(y);
        out.flights.push(x);
        out.capacity_ah.push(y);
        out.lines.push(line);
    }
    if out.flights.is_empty() {
        return Err(input_err(source, None, None, "no data rows".into()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(t: &str) -> Result<CapacityChecks, Error> {
        read_capacity_checks(t.as_bytes(), "c.csv", "n", "q")
    }

    #[test]
    fn reads_and_refuses_with_line_and_column() {
        let d = read("# x\nN,Q,other\n0,3.0,a\n50,2.9,b\n100,2.85,c\n").unwrap();
        assert_eq!(d.flights, vec![0.0, 50.0, 100.0]);
        assert_eq!(d.lines, vec![3, 4, 5]);
        let cases = [
            ("n,q\n0,3\n0,2.9\n", "c.csv:3: column n: flights 0 after 0"),
            (
                "n,q\n0,3\n10,3.5\n",
                "c.csv:3: column q: capacity 3.5 Ah rises 16.7 %",
            ),
            (
                "n,q\n0,3\n10,NaN\n",
                "c.csv:3: column q: NaN is not a finite number",
            ),
            ("n,q\n0,3\n10,-1\n", "capacity -1 Ah is outside"),
            ("n,q\n-5,3\n", "flights -5 must be >= 0"),
            ("a,q\n0,3\n", "c.csv:1: no column \"n\" (--x); found a, q"),
            ("n,q\n", "c.csv: no data rows"),
        ];
        for (t, want) in cases {
            let e = read(t).unwrap_err().to_string();
            assert!(e.contains(want), "{t:?}: {e}");
        }
    }
}
