//! An [`Answer`] of the library rendered in the format asked for, the same way for every study:
//! its notes and warnings go to stderr (and the JSON `warnings`), then
//!
//! * **table**: the headline, then each section the answer shows, with its title; a detail
//!   section (`--all`) or, in its place, the answer's hint; with draws, the banded rows;
//! * **CSV**: the answer's primary table (with draws: the banded rows, `_p10/_p50/_p90`
//!   columns);
//! * **JSON**: the envelope `{schema_version, command, inputs, <sections>, warnings}`, each
//!   section under its own name (with draws: `montecarlo` and the banded `results`).
//!
//! A figure (`--plot`) is rendered from the answer's typed data and written only when the text
//! rendered ([`crate::figures::finish`]).

use std::path::Path;

use ea_sweep::study::{Answer, Content, TextRole};
use ea_sweep::table::Table;
use serde_json::{Map, Value};

use crate::error::CliError;
use crate::output::{self, Format};

/// The rows of `t` for a text table or CSV: every column in every row, an empty cell where an
/// optional column has no value.
fn flat_rows(t: &Table) -> Vec<Map<String, Value>> {
    (0..t.len())
        .map(|i| {
            t.columns()
                .iter()
                .map(|c| {
                    let v = if c.values.is_none(i) {
                        Value::from("")
                    } else {
                        c.values.json(i)
                    };
                    (c.name.clone(), v)
                })
                .collect()
        })
        .collect()
}

/// A section's JSON value (a table as its rows).
fn json_of(content: &Content) -> Value {
    match content {
        Content::Table(t) => Value::Array(t.json_rows().into_iter().map(Value::Object).collect()),
        Content::Value(v) => v.clone(),
    }
}

/// Renders `a` in `format`; `all` shows the detail sections; `plot` writes the answer's figure.
///
/// # Errors
/// A value that cannot be rendered (a bug), or a figure that cannot be written.
pub fn answer(
    a: &Answer,
    format: Format,
    all: bool,
    plot: Option<&Path>,
) -> Result<String, CliError> {
    a.notes.iter().cloned().for_each(output::note);
    a.warnings.iter().cloned().for_each(output::warn);
    let svg = match (plot, &a.figure) {
        (Some(path), Some(fig)) => {
            Some((crate::figures::render(&crate::figures::figure(fig))?, path))
        }
        (Some(_), None) => {
            return Err(CliError::internal(
                "internal error: a figure was asked for but the answer has none; please report \
                 this bug",
            ));
        }
        (None, _) => None,
    };
    if let Some(b) = &a.bands {
        let mut words = a.headline.join("\n");
        words.push('\n');
        let banded = crate::montecarlo::Banded {
            command: a.command,
            inputs: a.inputs.clone(),
            rows: b.rows.clone(),
            row_names: b.row_names.clone(),
            compact_table: b.compact,
            stats: &b.stats,
            draws: b.draws,
            answer: words,
        };
        return crate::figures::finish(banded.render(format), svg);
    }
    let out = match format {
        Format::Table => text(a, all),
        Format::Csv => match a.primary_table() {
            Some(t) => output::csv(&flat_rows(t)),
            None => Err(CliError::internal(
                "internal error: an answer without its table",
            )),
        },
        Format::Json => output::json_document(
            a.command,
            a.inputs.clone(),
            a.sections
                .iter()
                .filter(|s| s.json)
                .map(|s| (s.name, json_of(&s.content)))
                .collect(),
        ),
    };
    crate::figures::finish(out, svg)
}

/// The text output: the headline, then the shown sections.
fn text(a: &Answer, all: bool) -> Result<String, CliError> {
    let mut s = String::new();
    for line in &a.headline {
        s.push_str(line);
        s.push('\n');
    }
    let mut first = a.headline.is_empty();
    for sec in &a.sections {
        let title = match &sec.text {
            TextRole::Hidden => continue,
            TextRole::Shown(t) => t.as_deref(),
            TextRole::Detail { title, .. } if all => Some(title.as_str()),
            TextRole::Detail { hint, .. } => {
                s.push('\n');
                s.push_str(hint);
                s.push('\n');
                continue;
            }
        };
        if !first {
            s.push('\n');
        }
        first = false;
        if let Some(t) = title {
            s.push_str(t);
            s.push('\n');
        }
        match &sec.content {
            Content::Table(t) => s.push_str(&output::table(&flat_rows(t))?),
            Content::Value(v) => {
                s.push_str(
                    &serde_json::to_string_pretty(v)
                        .map_err(|e| CliError::internal(format!("internal error: {e}")))?,
                );
                s.push('\n');
            }
        }
    }
    Ok(s)
}
