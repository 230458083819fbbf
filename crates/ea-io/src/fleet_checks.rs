//! A fleet's capacity checks (CSV) for `eaplan fleet update`: one row per check of a tail's
//! pack. Columns by name (case-insensitive; `#` starts a comment line, other columns are
//! ignored):
//!
//! | column | meaning |
//! |---|---|
//! | `tail` or `pack` | the tail (`city-3`), or the pack (`city-3#1`, the tail's first pack; `city-3#2`, its second: `ea_fleet::update` counts a replacement's flights from its install) |
//! | `capacity_ah` or `soh` | the measured capacity, Ah in `(0, `[`crate::capacity::CAPACITY_MAX_AH`]`]`, or SOH in `(0, `[`MAX_SOH`]`]` |
//! | `flights` | flights the pack had flown at the check, in `[0, `[`crate::capacity::MAX_FLIGHTS`]`]` |
//! | `date` | the day of the check, ISO `YYYY-MM-DD` ([`crate::date::parse_date`]) |
//! | `dcir_mohm` | optional: DC internal resistance, mΩ in `(0, `[`MAX_DCIR_MOHM`]`]` (carried, not used) |
//!
//! Each check needs `flights` or `date` (or both): a file may have either column or both, and
//! with both a row may leave one cell empty. A date places the check on the fleet's calendar,
//! which needs the fleet's `[fleet] start_date` (day 1 of the horizon); `ea_fleet::update`
//! turns it into the flights the tail's schedule had flown by the end of that day, and checks
//! a row with both that they agree. This reader checks each cell on its own (finite, in range,
//! a real calendar date); what needs the fleet (a tail not in it, flights beyond what a tail
//! could have flown, a date before its service or after today, a capacity rising beyond
//! noise) is checked by `ea_fleet::update`, naming the same `file:line`. A file with a header
//! and no rows holds no checks (valid); an empty file, one without a header, is refused. At
//! most [`crate::MAX_CELL_BYTES`] and [`crate::capacity::MAX_CHECK_ROWS`] rows.

use std::io::Read;
use std::path::Path;

use ea_model::error::number;

use crate::capacity::{CAPACITY_MAX_AH, MAX_CHECK_ROWS, MAX_FLIGHTS};
use crate::{Error, clip, input_err, outside_positive};

/// Highest SOH accepted (a new pack may test a little above its rated capacity).
pub const MAX_SOH: f64 = 1.5;
/// Highest DCIR accepted, mΩ (1 kΩ: no pack of a flying aircraft).
pub const MAX_DCIR_MOHM: f64 = 1e6;

/// What a check measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measured {
    /// Capacity, Ah.
    CapacityAh(f64),
    /// State of health, fraction of the rated capacity.
    Soh(f64),
}

/// One check of a tail's pack.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetCheck {
    /// The tail's name.
    pub tail: String,
    /// The pack's ordinal on the tail (1: its first pack; from `tail#n`, 1 for a `tail` column).
    pub pack: u32,
    /// Flights the pack had flown, when given.
    pub flights: Option<f64>,
    /// The day of the check (days since 1970-01-01, [`crate::date`]), when given.
    pub date: Option<i64>,
    /// The capacity measured.
    pub measured: Measured,
    /// DC internal resistance, mΩ, when given.
    pub dcir_mohm: Option<f64>,
    /// Its line in the file.
    pub line: u64,
}

/// The checks of one file.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetChecks {
    /// Name of the input, for messages.
    pub source: String,
    /// The checks in file order.
    pub checks: Vec<FleetCheck>,
}

/// Reads the checks at `path` (see [`read_fleet_checks`]).
///
/// # Errors
/// See [`crate::open_regular`] and [`read_fleet_checks`].
pub fn load_fleet_checks_file(path: &Path) -> Result<FleetChecks, Error> {
    let f = crate::open_regular(path, "checks file", crate::MAX_CELL_BYTES)?;
    read_fleet_checks(std::io::BufReader::new(f), &path.display().to_string())
}

/// Reads a fleet's checks from CSV (module docs).
///
/// # Errors
/// No header, a missing column (or neither `flights` nor `date`), a malformed date, an empty, non-numeric, non-finite or out-of-range
/// cell, a bad pack name, too many rows or bytes — naming `source`, the line and the column.
pub fn read_fleet_checks<R: Read>(reader: R, source: &str) -> Result<FleetChecks, Error> {
    read_at_most(reader, source, MAX_CHECK_ROWS)
}

/// [`read_fleet_checks`] refusing more than `max_rows` checks (the tests' small limit stands for
/// [`MAX_CHECK_ROWS`], whose million rows take a debug build tens of seconds to parse).
fn read_at_most<R: Read>(reader: R, source: &str, max_rows: usize) -> Result<FleetChecks, Error> {
    let what = "a checks file";
    let mut rdr = crate::csv_reader(reader, crate::MAX_CELL_BYTES);
    let csv_err = |e: csv::Error| crate::csv_error(source, what, crate::MAX_CELL_BYTES, &e);
    let headers = crate::csv_headers(&mut rdr, csv_err)?;
    if headers.iter().all(String::is_empty) {
        return Err(input_err(
            source,
            None,
            None,
            "empty file: expected a header with tail (or pack), capacity_ah (or soh) and flights"
                .into(),
        ));
    }
    let pos = |n: &str| headers.iter().position(|h| h == n);
    let missing = |want: &str| {
        input_err(
            source,
            Some(1),
            None,
            format!("no column {want}; found {}", clip(&headers.join(", "))),
        )
    };
    let (who, by_pack) = match (pos("tail"), pos("pack")) {
        (Some(i), _) => (i, false),
        (None, Some(i)) => (i, true),
        _ => return Err(missing("tail (or pack)")),
    };
    let (cap, soh) = match (pos("capacity_ah"), pos("soh")) {
        (Some(i), _) => (i, false),
        (None, Some(i)) => (i, true),
        _ => return Err(missing("capacity_ah (or soh)")),
    };
    let (flights, date) = (pos("flights"), pos("date"));
    if flights.is_none() && date.is_none() {
        return Err(missing("flights (or date)"));
    }
    let dcir = pos("dcir_mohm");
    let mut checks = Vec::new();
    let mut record = csv::StringRecord::new();
    while rdr.read_record(&mut record).map_err(csv_err)? {
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(str::is_empty) {
            continue;
        }
        if checks.len() >= max_rows {
            return Err(input_err(
                source,
                Some(line),
                None,
                format!("more than {max_rows} rows: the limit of {what}"),
            ));
        }
        let raw = |k: usize| record.get(k).unwrap_or("");
        let cell = |k: usize, name: &str| crate::parse_number(source, line, name, raw(k));
        let bad = |col: &str, m: String| Err(input_err(source, Some(line), Some(col), m));
        let name = raw(who);
        let (tail, pack) = if by_pack {
            match name.rsplit_once('#').map(|(t, n)| (t, n.parse::<u32>())) {
                Some((t, Ok(n))) if n >= 1 && !t.is_empty() => (t.to_string(), n),
                _ => {
                    return bad(
                        "pack",
                        format!(
                            "\"{}\": expected <tail>#<n>, n ≥ 1 the pack's ordinal on its tail",
                            clip(name)
                        ),
                    );
                }
            }
        } else if name.is_empty() {
            return bad("tail", "empty cell".into());
        } else {
            (name.to_string(), 1)
        };
        let given = |k: Option<usize>| k.filter(|&k| !raw(k).is_empty());
        let (n, day) = (given(flights), given(date));
        if n.is_none() && day.is_none() {
            let (col, m) = match (flights, date) {
                (Some(_), Some(_)) => ("flights", "empty cells flights and date: expected either"),
                (Some(_), None) => ("flights", "empty cell"),
                _ => ("date", "empty cell"),
            };
            return bad(col, m.into());
        }
        let n = match n {
            Some(k) => {
                let n = cell(k, "flights")?;
                if !(0.0..=MAX_FLIGHTS).contains(&n) {
                    return bad(
                        "flights",
                        format!(
                            "{} flights is outside the accepted [0, {MAX_FLIGHTS:e}] flights",
                            number(n)
                        ),
                    );
                }
                Some(n)
            }
            None => None,
        };
        let day = match day {
            Some(k) => match crate::date::parse_date(raw(k)) {
                Ok(z) => Some(z),
                Err(m) => return bad("date", m),
            },
            None => None,
        };
        let measured = if soh {
            let v = cell(cap, "soh")?;
            if let Some(m) = outside_positive("SOH", v, "", MAX_SOH) {
                return bad("soh", m);
            }
            Measured::Soh(v)
        } else {
            let v = cell(cap, "capacity_ah")?;
            if let Some(m) = outside_positive("capacity", v, "Ah", CAPACITY_MAX_AH) {
                return bad("capacity_ah", m);
            }
            Measured::CapacityAh(v)
        };
        let dcir_mohm = match dcir {
            Some(k) if !raw(k).is_empty() => {
                let v = cell(k, "dcir_mohm")?;
                if let Some(m) = outside_positive("DCIR", v, "mOhm", MAX_DCIR_MOHM) {
                    return bad("dcir_mohm", m);
                }
                Some(v)
            }
            _ => None,
        };
        checks.push(FleetCheck {
            tail,
            pack,
            flights: n,
            date: day,
            measured,
            dcir_mohm,
            line,
        });
    }
    Ok(FleetChecks {
        source: source.to_string(),
        checks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(t: &str) -> Result<FleetChecks, Error> {
        read_fleet_checks(t.as_bytes(), "k.csv")
    }

    #[test]
    fn reads_tails_and_packs_and_refuses_in_one_line() {
        let d =
            read("# month 1\ntail,flights,soh,dcir_mohm\ncity-1,300,0.97,\ncity-2,310,0.96,21\n")
                .unwrap();
        assert_eq!(d.checks.len(), 2);
        assert_eq!(d.checks[1].tail, "city-2");
        assert_eq!(d.checks[1].measured, Measured::Soh(0.96));
        assert_eq!(d.checks[1].dcir_mohm, Some(21.0));
        assert_eq!(d.checks[0].line, 3);
        let p = read("pack,flights,capacity_ah\ncity-1#1,300,220\n").unwrap();
        assert_eq!((p.checks[0].tail.as_str(), p.checks[0].pack), ("city-1", 1));
        assert!(read("tail,flights,soh\n").unwrap().checks.is_empty());
        // a date instead of, or beside, the flights
        let d =
            read("tail,flights,date,soh\nx,,2026-03-01,0.97\nx,40,,0.96\nx,50,2026-03-09,0.95\n")
                .unwrap();
        let z = crate::date::parse_date("2026-03-01").unwrap();
        let got: Vec<_> = d.checks.iter().map(|c| (c.flights, c.date)).collect();
        assert_eq!(
            got,
            [
                (None, Some(z)),
                (Some(40.0), None),
                (Some(50.0), Some(z + 8))
            ]
        );
        let only = read("tail,date,soh\nx,2026-03-01,0.97\n").unwrap();
        assert_eq!(
            (only.checks[0].flights, only.checks[0].date),
            (None, Some(z))
        );
        for (t, want) in [
            ("", "k.csv: empty file"),
            (
                "tail,date,soh\nx,2026-02-30,0.9\n",
                "k.csv:2: column date: \"2026-02-30\": day 30 is not in 1 … 28",
            ),
            (
                "tail,date,soh\nx,1/3/2026,0.9\n",
                "k.csv:2: column date: \"1/3/2026\": expected a calendar date YYYY-MM-DD",
            ),
            (
                "tail,flights,date,soh\nx,,,0.9\n",
                "k.csv:2: column flights: empty cells flights and date: expected either",
            ),
            (
                "tail,date,soh\nx,,0.9\n",
                "k.csv:2: column date: empty cell",
            ),
            (
                "tail,flights,soh\nx,,0.9\n",
                "k.csv:2: column flights: empty cell",
            ),
            ("tail,soh\nx,0.9\n", "k.csv:1: no column flights (or date)"),
            ("tail,flights\nx,1\n", "no column capacity_ah (or soh)"),
            (
                "tail,flights,soh\nx,-1,0.9\n",
                "k.csv:2: column flights: -1 flights is outside",
            ),
            (
                "tail,flights,soh\nx,1,NaN\n",
                "k.csv:2: column soh: NaN is not a finite",
            ),
            (
                "tail,flights,soh\nx,1,2\n",
                "SOH 2 is outside the accepted (0, 1.5]",
            ),
            (
                "tail,flights,capacity_ah\nx,1,1e308\n",
                "capacity 1e308 Ah is outside",
            ),
            (
                "pack,flights,soh\nx#0,1,0.9\n",
                "column pack: \"x#0\": expected <tail>#<n>",
            ),
            (
                "tail,flights,soh\n,1,0.9\n",
                "k.csv:2: column tail: empty cell",
            ),
        ] {
            let e = read(t).unwrap_err().to_string();
            assert!(e.contains(want), "{t:?}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn more_rows_than_the_limit_are_refused_at_the_first_row_beyond() {
        let mut t = String::from("tail,flights,soh\n");
        t.push_str(&"x,0,1\n,,\n".repeat(3));
        // blank rows do not count; the fourth check (line 8) is one too many for a limit of 3
        assert_eq!(
            read_at_most(t.as_bytes(), "k.csv", 3).unwrap().checks.len(),
            3
        );
        t.push_str("x,0,1\n");
        let e = read_at_most(t.as_bytes(), "k.csv", 3)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "k.csv:8: more than 3 rows: the limit of a checks file");
        // the real limit is this function's with MAX_CHECK_ROWS
        let one = read("tail,flights,soh\nx,0,1\n").unwrap();
        assert_eq!(one.checks.len(), 1);
    }
}
