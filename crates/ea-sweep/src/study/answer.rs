//! What a [`super::Study`] answers: everything a front end shows, already in the library's words
//! and columns, so the CLI and Python render it generically and say the same thing.
//!
//! * [`Answer::headline`] — the answer in words, the lines that lead the CLI's table output;
//! * [`Answer::sections`] — named sections in output order: typed [`Table`]s (one serde row type
//!   each) and JSON objects. Each says where it appears: the JSON document (the CLI's `--format
//!   json`, whose top-level keys are the section names), the text output (with a title, or only
//!   with the CLI's `--all`), and Python (under its own key);
//! * [`Answer::primary`] — the table that CSV writes and whose columns Python returns;
//! * [`Answer::warnings`] / [`Answer::notes`] — every warning once, in the order found;
//! * [`Answer::bands`] — with draws, the Monte Carlo statistics and the nominal rows they band;
//! * [`Answer::figure`] — when the question asked for one, the typed data of the paper's figure.

use serde_json::{Map, Value};

use crate::lifetime::CycleRow;
use crate::montecarlo::{Draws, McStats};
use crate::optimize::{Objective, OptimumRow};
use crate::sweep::SweepRow;
use crate::table::Table;
use crate::uam::{UamHistory, UamOptimum};

/// Where a section appears in the CLI's text (table) output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TextRole {
    /// Not in the text output.
    Hidden,
    /// Shown, after a title line when there is one.
    Shown(Option<String>),
    /// Shown only on request (the CLI's `--all`), after its title; when it is not shown, the
    /// text output says how to see it (`hint`).
    Detail {
        /// The title line.
        title: String,
        /// What the text output says in its place.
        hint: String,
    },
}

/// A section's content.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// Rows of one row type.
    Table(Table),
    /// A JSON value (an object of scalars, or nested rows that are not a flat table).
    Value(Value),
}

/// One named section of an answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// The name: the JSON key and, unless [`Self::python`] says otherwise, Python's.
    pub name: &'static str,
    /// The content.
    pub content: Content,
    /// Whether the JSON document has it.
    pub json: bool,
    /// Where the text output shows it.
    pub text: TextRole,
    /// The key Python returns it under (`None`: not returned to Python).
    pub python: Option<&'static str>,
}

impl Section {
    /// A table in JSON, Python (same name) and, as given, the text output.
    pub fn table(name: &'static str, table: Table, text: TextRole) -> Self {
        Self {
            name,
            content: Content::Table(table),
            json: true,
            text,
            python: Some(name),
        }
    }

    /// A JSON value in JSON and Python, not in the text output.
    pub fn value(name: &'static str, value: Value) -> Self {
        Self {
            name,
            content: Content::Value(value),
            json: true,
            text: TextRole::Hidden,
            python: Some(name),
        }
    }

    /// A table shown only in the text output (a view for people: wide or worded columns).
    pub fn text_only(name: &'static str, table: Table, text: TextRole) -> Self {
        Self {
            name,
            content: Content::Table(table),
            json: false,
            text,
            python: None,
        }
    }

    /// This section under another Python key.
    pub fn python_as(mut self, key: Option<&'static str>) -> Self {
        self.python = key;
        self
    }
}

/// How Python returns an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PythonView {
    /// The primary table's columns (a `dict` of numpy arrays: `pandas.DataFrame(result)`).
    Columns,
    /// A `dict` of the sections Python sees (tables as column dicts), with `warnings`.
    Sections,
}

/// The Monte Carlo part of an answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    /// The draws flown.
    pub draws: Draws,
    /// Their statistics.
    pub stats: McStats,
    /// The nominal rows the bands belong to (JSON objects: rows of one study may differ in
    /// their keys, e.g. an optimum's `best` row and its per-battery rows).
    pub rows: Vec<Map<String, Value>>,
    /// The statistics' row name of each nominal row.
    pub row_names: Vec<String>,
    /// Whether the text table shows each banded number as `nominal [P10–P90]` in its own
    /// column (a sweep: many rows) instead of `_p10`/`_p90` columns.
    pub compact: bool,
}

/// The typed data of the paper's figure for an answer (the CLI draws it as SVG).
#[derive(Debug, Clone, PartialEq)]
pub enum Figure {
    /// Figs. 2 and 4: total endurance and range over speed, per scenario.
    Sweep(Vec<SweepRow>),
    /// Figs. 2 and 4 with the optima of `optima` marked, over the scan `scan`.
    Optimum {
        /// The sweep over the speed bounds.
        scan: Vec<SweepRow>,
        /// The optimum of each scenario.
        optima: Vec<OptimumRow>,
        /// What was maximised.
        objective: Objective,
    },
    /// Figs. 3 and 5: capacity and endurance of every cycle at one speed.
    Cycles {
        /// The cycles.
        rows: Vec<CycleRow>,
        /// The speed, km/h.
        speed_kmh: f64,
    },
    /// Fig. 6(a) beside 6(b): flights per speed and battery, and the DOD history at
    /// `history.speed_kmh` (the first crossover above the best speed away from the best
    /// battery, the paper's 146 km/h; else the best speed).
    FixedLegOptimum {
        /// The optimum over the speeds.
        optimum: Box<UamOptimum>,
        /// The DOD history shown beside it.
        history: Box<UamHistory>,
    },
    /// Fig. 6(b): the DOD of every flight at one speed.
    FixedLegHistory(Box<UamHistory>),
}

/// Everything a study answers.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// The command (`lifetime`, `sweep`, `optimize`): the JSON document's `command`.
    pub command: &'static str,
    /// The resolved inputs (`scenario`, `mission`, the question's parameters, `max_cycles`).
    pub inputs: Value,
    /// The answer in words: the lines that lead the text output (none for a plain table).
    pub headline: Vec<String>,
    /// The sections, in output order.
    pub sections: Vec<Section>,
    /// The name of the table CSV writes and Python returns.
    pub primary: &'static str,
    /// How Python returns the answer.
    pub python: PythonView,
    /// Warnings: answers that hit a cap, a bound, an extrapolation or a validity envelope.
    pub warnings: Vec<String>,
    /// Notes: how the answer was made (e.g. what a partial scenario file left to the defaults).
    pub notes: Vec<String>,
    /// The Monte Carlo bands, with draws.
    pub bands: Option<Bands>,
    /// The figure's data, when asked for.
    pub figure: Option<Figure>,
}

impl Default for Answer {
    fn default() -> Self {
        Answer {
            command: "",
            inputs: Value::Null,
            headline: Vec::new(),
            sections: Vec::new(),
            primary: "results",
            python: PythonView::Columns,
            warnings: Vec::new(),
            notes: Vec::new(),
            bands: None,
            figure: None,
        }
    }
}

impl Answer {
    /// The section named `name`.
    pub fn section(&self, name: &str) -> Option<&Section> {
        self.sections.iter().find(|s| s.name == name)
    }

    /// The table named `name`.
    pub fn table(&self, name: &str) -> Option<&Table> {
        match self.section(name).map(|s| &s.content) {
            Some(Content::Table(t)) => Some(t),
            _ => None,
        }
    }

    /// The primary table (CSV, Python's columns).
    pub fn primary_table(&self) -> Option<&Table> {
        self.table(self.primary)
    }

    /// Adds `w` unless it is there already.
    pub fn warn(&mut self, w: impl Into<String>) {
        let w = w.into();
        if !self.warnings.contains(&w) {
            self.warnings.push(w);
        }
    }
}
