//! Capacity checks (CSV): a flight (or cycle) count and a measured capacity per row, for
//! `eaplan fade fit`. Columns are chosen by name (case-insensitive; by default
//! `missions_before_rpt` and `rpt_capacity_ah`, the CMU eVTOL layout); other columns are
//! ignored and `#` starts a comment line.
//!
//! Accepted: flight counts finite, in `[0, `[`MAX_FLIGHTS`]`]` (the cycle cap of a life) and
//! strictly increasing; capacities in
//! `(0, `[`CAPACITY_MAX_AH`]`]` Ah that do not rise above their running minimum by more than
//! [`RISE_TOLERANCE_FRACTION`] of the first capacity (fade does not reverse; a larger rise is a
//! mixed-up file or several cells in one). At most [`crate::MAX_CELL_BYTES`] (16 MiB) and
//! [`MAX_CHECK_ROWS`] rows.

use std::io::Read;
use std::path::Path;

use ea_model::error::number;

use crate::{Error, clip, input_err, outside_positive};

/// Default flight-count column.
pub const DEFAULT_X: &str = "missions_before_rpt";
/// Default capacity column.
pub const DEFAULT_Y: &str = "rpt_capacity_ah";
/// Largest capacity accepted, Ah.
pub const CAPACITY_MAX_AH: f64 = 1e4;
/// Largest rise of the capacity above its running minimum, as a fraction of the first one.
pub const RISE_TOLERANCE_FRACTION: f64 = 0.02;
/// Largest flight (or cycle) count accepted: the cycle cap of a life
/// (`ea_model::lifetime::MAX_CYCLES_LIMIT`, 10⁸).
pub const MAX_FLIGHTS: f64 = ea_model::lifetime::MAX_CYCLES_LIMIT as f64;
/// Largest number of rows of a capacity-check file.
pub const MAX_CHECK_ROWS: usize = 1_000_000;
/// Default resistance column (the CMU eVTOL DCIR layout: 60 % SOC, 30 s pulse).
pub const DEFAULT_RESISTANCE_Y: &str = "dcir_60pct_30s_ohm";
/// Largest internal resistance accepted, Ω.
pub const RESISTANCE_MAX_OHM: f64 = 1e3;

/// Resistance measurements (e.g. DCIR pulses) read from one file, for the resistance-growth fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ResistanceChecks {
    /// Name of the input, for messages.
    pub source: String,
    /// Flights (or cycles) before each measurement.
    pub flights: Vec<f64>,
    /// Measured internal resistance, Ω.
    pub resistance_ohm: Vec<f64>,
    /// Line of each measurement in the file.
    pub lines: Vec<u64>,
}

/// Reads the resistance measurements at `path` (see [`read_resistance_checks`]).
///
/// # Errors
/// See [`crate::open_regular`] and [`read_resistance_checks`].
pub fn load_resistance_checks_file(
    path: &Path,
    x_col: &str,
    y_col: &str,
) -> Result<ResistanceChecks, Error> {
    let f = crate::open_regular(path, "resistance file", crate::MAX_CELL_BYTES)?;
    read_resistance_checks(
        std::io::BufReader::new(f),
        &path.display().to_string(),
        x_col,
        y_col,
    )
}

/// Reads resistance measurements from CSV with the flight column `x_col` and resistance column
/// `y_col` (Ω): the same layout and limits as [`read_capacity_checks`], with resistances in
/// `(0, `[`RESISTANCE_MAX_OHM`]`]` Ω and no monotonicity asked of them (a pulse measurement is
/// noisy and resistance grows, so a rise is the normal case).
///
/// # Errors
/// A missing column, a non-numeric, non-finite or out-of-range cell, flight counts that do not
/// increase, no rows, too many rows or bytes — naming `source`, the line and the column.
pub fn read_resistance_checks<R: Read>(
    reader: R,
    source: &str,
    x_col: &str,
    y_col: &str,
) -> Result<ResistanceChecks, Error> {
    let (flights, resistance_ohm, lines) =
        read_xy(reader, source, x_col, y_col, Quantity::Resistance)?;
    Ok(ResistanceChecks {
        source: source.to_string(),
        flights,
        resistance_ohm,
        lines,
    })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Capacity,
    Resistance,
}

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
    let (flights, capacity_ah, lines) = read_xy(reader, source, x_col, y_col, Quantity::Capacity)?;
    Ok(CapacityChecks {
        source: source.to_string(),
        flights,
        capacity_ah,
        lines,
    })
}

type Columns = (Vec<f64>, Vec<f64>, Vec<u64>);

fn read_xy<R: Read>(
    reader: R,
    source: &str,
    x_col: &str,
    y_col: &str,
    q: Quantity,
) -> Result<Columns, Error> {
    let what = match q {
        Quantity::Capacity => "a capacity-check file",
        Quantity::Resistance => "a resistance file",
    };
    let mut rdr = crate::csv_reader(reader, crate::MAX_CELL_BYTES);
    let csv_err = |e: csv::Error| crate::csv_error(source, what, crate::MAX_CELL_BYTES, &e);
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
        source: String::new(),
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
                format!("more than {MAX_CHECK_ROWS} rows: the limit of {what}"),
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
        if x > MAX_FLIGHTS {
            return Err(input_err(
                source,
                Some(line),
                Some(&xn),
                format!(
                    "flights {} is above the accepted {MAX_FLIGHTS:e} (the cycle cap of a life)",
                    number(x)
                ),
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
        let outside = if q == Quantity::Resistance {
            outside_positive("resistance", y, "ohm", RESISTANCE_MAX_OHM)
        } else {
            outside_positive("capacity", y, "Ah", CAPACITY_MAX_AH)
        };
        if let Some(m) = outside {
            return Err(input_err(source, Some(line), Some(&yn), m));
        }
        if q == Quantity::Capacity
            && let Some(&first) = out.capacity_ah.first()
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
    Ok((out.flights, out.capacity_ah, out.lines))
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
            (
                "n,q\n0,3\n1e300,2.9\n",
                "c.csv:3: column n: flights 1e300 is above the accepted 1e8 (the cycle cap of a life)",
            ),
            ("a,q\n0,3\n", "c.csv:1: no column \"n\" (--x); found a, q"),
            ("n,q\n", "c.csv: no data rows"),
        ];
        for (t, want) in cases {
            let e = read(t).unwrap_err().to_string();
            assert!(e.contains(want), "{t:?}: {e}");
        }
    }

    #[test]
    fn resistance_may_rise_but_not_leave_its_range() {
        let r = |t: &str| read_resistance_checks(t.as_bytes(), "r.csv", "n", "r");
        let d = r("n,r\n0,0.03\n50,0.036\n100,0.035\n").unwrap();
        assert_eq!(d.resistance_ohm, vec![0.03, 0.036, 0.035]);
        for (t, want) in [
            (
                "n,r\n0,0.03\n0,0.04\n",
                "r.csv:3: column n: flights 0 after 0",
            ),
            ("n,r\n0,0.03\n10,NaN\n", "r.csv:3: column r: NaN"),
            (
                "n,r\n0,0\n",
                "resistance 0 ohm is outside the accepted (0, 1000] ohm",
            ),
            ("n,x\n0,1\n", "no column \"r\" (--y)"),
        ] {
            let e = r(t).unwrap_err().to_string();
            assert!(e.contains(want), "{t:?}: {e}");
        }
    }
}
