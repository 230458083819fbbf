//! The fleet's calendar: `[fleet] start_date = "YYYY-MM-DD"` names the calendar date of fleet
//! day 1, so that fleet day `d` is the date `start + (d − 1)` days
//! ([`ea_io::date`], the proleptic Gregorian calendar) and a date `z` is fleet day
//! `z − start + 1`. Without a start date the plan counts fleet days only and every date is
//! refused where it would be needed (`eaplan fleet update`'s `date` column and `--today`).

use serde::de::{self, Deserializer, MapAccess, Visitor};

use crate::FleetSpec;

/// The calendar of a fleet with a start date.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Calendar {
    /// Day number ([`ea_io::date`]) of fleet day 1.
    start: i64,
}

impl Calendar {
    /// The fleet's calendar, `None` without `[fleet] start_date` (or with one that does not
    /// parse, which [`FleetSpec::validate`] refuses).
    pub fn of(spec: &FleetSpec) -> Option<Self> {
        let s = spec.fleet.start_date.as_deref()?;
        ea_io::date::parse_date(s).ok().map(|start| Self { start })
    }

    /// The fleet day of the date `z` (day number), `< 1` before the horizon.
    pub fn day_of(&self, z: i64) -> i64 {
        z - self.start + 1
    }

    /// The date of fleet day `d`, ISO `YYYY-MM-DD`.
    pub fn date_of(&self, d: u32) -> String {
        ea_io::date::format_date(self.start + i64::from(d) - 1)
    }

    /// The fleet day of the ISO date `text`, or why not.
    ///
    /// # Errors
    /// A malformed date ([`ea_io::date::parse_date`]).
    pub fn parse_day(&self, text: &str) -> Result<i64, String> {
        ea_io::date::parse_date(text).map(|z| self.day_of(z))
    }
}

/// `[fleet] start_date` as text: a TOML string (`"2027-03-01"`) or a TOML local date
/// (`2027-03-01`, unquoted), checked later by [`ea_io::date::parse_date`].
pub(crate) fn de_start_date<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = String;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a calendar date YYYY-MM-DD")
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<String, E> {
            Ok(v.to_string())
        }
        fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<String, A::Error> {
            // the toml crate hands a date to serde as a one-entry map holding its text
            match m.next_entry::<String, String>()? {
                Some((_, v)) => Ok(v),
                None => Err(de::Error::custom("expected a calendar date YYYY-MM-DD")),
            }
        }
    }
    d.deserialize_any(V).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(line: &str) -> Result<FleetSpec, crate::Error> {
        let text = crate::EXAMPLE_TOML.replacen("[fleet]\n", &format!("[fleet]\n{line}\n"), 1);
        assert_ne!(text, crate::EXAMPLE_TOML, "the example has a [fleet] table");
        FleetSpec::from_toml(&text, "f.toml")
    }

    #[test]
    fn a_start_date_names_fleet_day_one_quoted_or_not() {
        for line in ["start_date = \"2027-03-01\"", "start_date = 2027-03-01"] {
            let spec = with(line).unwrap();
            let c = Calendar::of(&spec).unwrap();
            assert_eq!(c.date_of(1), "2027-03-01", "{line}");
            assert_eq!(c.date_of(366), "2028-02-29");
            assert_eq!(c.parse_day("2027-03-01"), Ok(1));
            assert_eq!(c.parse_day("2027-02-28"), Ok(0));
        }
        let plain = FleetSpec::from_toml(crate::EXAMPLE_TOML, "f.toml").unwrap();
        assert_eq!(Calendar::of(&plain), None);
    }

    #[test]
    fn a_bad_start_date_is_refused_naming_the_key() {
        for (line, want) in [
            ("start_date = \"2027-02-30\"", "day 30 is not in 1 … 28"),
            (
                "start_date = \"March 1\"",
                "expected a calendar date YYYY-MM-DD",
            ),
            (
                "start_date = 2027-03-01T10:00:00",
                "expected a calendar date YYYY-MM-DD",
            ),
            ("start_date = 3", "a calendar date YYYY-MM-DD"),
        ] {
            let e = with(line).unwrap_err().to_string();
            assert!(e.contains("start_date") && e.contains(want), "{line}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }
}
