//! Calendar dates of the proleptic Gregorian calendar, as ISO 8601 `YYYY-MM-DD` text, and
//! their day numbers (days since 1970-01-01), for a fleet's `[fleet] start_date` and the `date`
//! column of its capacity checks.
//!
//! The day number of year `y`, month `m`, day `d` is H. Hinnant's `days_from_civil`
//! ("chrono-Compatible Low-Level Date Algorithms", 2013): with the year starting in March
//! (`y' = y − [m ≤ 2]`, `m' = (m + 9) mod 12`), era `e = ⌊y'/400⌋`, year of era
//! `yoe = y' − 400e`, day of year `doy = ⌊(153m' + 2)/5⌋ + d − 1`, day of era
//! `doe = 365·yoe + ⌊yoe/4⌋ − ⌊yoe/100⌋ + doy`, the number is `146097e + doe − 719468`; its
//! inverse is `civil_from_days`. Exact for every date; accepted years 1 … 9999 (four digits).

/// The day number (days since 1970-01-01) of `y-m-d`, which must be a valid date.
fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = i64::from((m + 9) % 12);
    let doy = (153 * mp + 2) / 5 + i64::from(d) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// `(year, month, day)` of the day number `z`.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

fn days_in_month(y: i64, m: u32) -> u32 {
    match m {
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    }
}

/// The day number of the ISO date `text` (`YYYY-MM-DD`, four-digit year 0001 … 9999), or a
/// message saying what is wrong (for `file:line: column date: …`).
///
/// # Errors
/// Text that is not `YYYY-MM-DD` of digits, a month outside 1 … 12, a day the month does not
/// have (`2026-02-29`).
pub fn parse_date(text: &str) -> Result<i64, String> {
    let t = text.trim();
    let bad = || {
        format!(
            "\"{}\": expected a calendar date YYYY-MM-DD (e.g. 2026-03-01)",
            crate::clip(t)
        )
    };
    let b = t.as_bytes();
    if b.len() != 10
        || b[4] != b'-'
        || b[7] != b'-'
        || !b
            .iter()
            .enumerate()
            .all(|(i, c)| i == 4 || i == 7 || c.is_ascii_digit())
    {
        return Err(bad());
    }
    let num = |r: std::ops::Range<usize>| t[r].parse::<u32>().map_err(|_| bad());
    let (y, m, d) = (i64::from(num(0..4)?), num(5..7)?, num(8..10)?);
    if y == 0 {
        return Err(format!("\"{t}\": expected a year 0001 … 9999"));
    }
    if !(1..=12).contains(&m) {
        return Err(format!("\"{t}\": month {m} is not in 1 … 12"));
    }
    let last = days_in_month(y, m);
    if !(1..=last).contains(&d) {
        return Err(format!(
            "\"{t}\": day {d} is not in 1 … {last} of that month"
        ));
    }
    Ok(days_from_civil(y, m, d))
}

/// The ISO text `YYYY-MM-DD` of the day number `z`.
pub fn format_date(z: i64) -> String {
    let (y, m, d) = civil_from_days(z);
    format!("{y:04}-{m:02}-{d:02}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_day_numbers() {
        assert_eq!(parse_date("1970-01-01"), Ok(0));
        assert_eq!(parse_date("2000-03-01"), Ok(11_017));
        assert_eq!(parse_date("2026-12-21"), Ok(20_808));
        assert_eq!(
            parse_date("2024-02-29").unwrap() + 1,
            parse_date("2024-03-01").unwrap()
        );
        assert_eq!(
            parse_date("2026-12-31").unwrap() + 1,
            parse_date("2027-01-01").unwrap()
        );
        assert_eq!(format_date(20_808), "2026-12-21");
    }

    #[test]
    fn every_day_of_four_centuries_round_trips_and_counts_one_a_day() {
        let start = parse_date("1900-01-01").unwrap();
        let mut prev = None;
        for z in start..start + 146_097 {
            let s = format_date(z);
            assert_eq!(parse_date(&s), Ok(z), "{s}");
            if let Some(p) = prev {
                assert!(s > p, "{s} after {p}");
            }
            prev = Some(s);
        }
        assert_eq!(format_date(start + 146_097), "2300-01-01");
    }

    #[test]
    fn malformed_dates_are_refused_saying_why() {
        for (t, want) in [
            ("2026-02-29", "day 29 is not in 1 … 28"),
            ("2100-02-29", "day 29 is not in 1 … 28"),
            ("2026-13-01", "month 13 is not in 1 … 12"),
            ("2026-04-31", "day 31 is not in 1 … 30"),
            ("2026-00-10", "month 0"),
            ("0000-01-01", "expected a year 0001"),
            ("26-01-01", "expected a calendar date YYYY-MM-DD"),
            ("2026/01/01", "expected a calendar date YYYY-MM-DD"),
            ("2026-1-011", "expected a calendar date YYYY-MM-DD"),
            ("", "expected a calendar date"),
            ("2026-01-01T00:00", "expected a calendar date"),
            ("+026-01-01", "expected a calendar date"),
        ] {
            let e = parse_date(t).unwrap_err();
            assert!(e.contains(want), "{t}: {e}");
        }
        assert!(parse_date("2000-02-29").is_ok());
    }
}
