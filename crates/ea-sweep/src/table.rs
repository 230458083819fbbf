//! A table of an answer: typed columns built from serde rows, rendered generically by every
//! front end (the CLI's aligned table, CSV and JSON rows; Python's numpy arrays).
//!
//! Each table has one row type, a `#[derive(Serialize)]` struct (`SweepRow`, `LegRow`, …): its
//! field names, in declaration order, are the column names everywhere, so the CLI's CSV header,
//! its JSON row keys and Python's dict keys are the same words by construction. [`Table::new`]
//! serializes the rows with a small serde serializer straight into typed columns (no JSON values
//! in between, so a 300,000-row sweep converts in milliseconds):
//!
//! | field type | column | JSON cell | Python |
//! |---|---|---|---|
//! | `f64` | [`Values::F64`] | number (a non-finite value is refused at the output) | float64 |
//! | `u64`, `u32`, … | [`Values::U64`] | number | uint64 |
//! | `i64`, … | [`Values::I64`] | number | int64 |
//! | `bool` | [`Values::Bool`] | `true`/`false` | bool |
//! | `String`, `&str`, [`SharedText`], unit enum variant | [`Values::Str`] | string | object (`str`) |
//! | (a [`TypedRows`] text column) | [`Values::Categorical`] | string | object (`str`) |
//! | `Option<f64>` | [`Values::OptF64`] | number or `null` | float64, NaN for none |
//! | `Option<u64>` | [`Values::OptU64`] | number or `null` | float64, NaN for none |
//! | `Option<String>` | [`Values::OptStr`] | string or `null` | object, `None` for none |
//!
//! A field marked `#[serde(skip_serializing_if = "Option::is_none")]` is an optional column
//! whose cells are left out of a JSON row where there is none ([`Column::omit_none`]), as serde
//! would write that row; an `Option` written as `None` is `null` in JSON. Such a column is left
//! out of the table altogether only when it is one of [`ABSENT_WHEN_SKIPPED`] (the charge time,
//! which exists only for missions with a charge) and every row skips it. A row may also be a
//! map (a struct with a `#[serde(flatten)]` map of dynamic columns): every row must then have
//! the same keys in the same order.
//!
//! A row type on a hot path may build its columns itself instead ([`TypedRows`]: the paper's
//! sweep from Python spent nearly half its time in the serializer): field by field into the same
//! typed columns, with [`Column::optional`] giving an `Option` field the column [`Table::new`]
//! would (every row a value: a plain column; some none: an optional one; a skipped field that
//! every row skips left out as above). Its test checks that the two tables are equal, so the
//! serde derive stays the one definition of the columns' names and order.

use std::borrow::Cow;
use std::fmt;
use std::sync::Arc;

use serde::Serialize;
use serde::ser::{self, Impossible, SerializeMap, SerializeStruct};

/// The values of one column.
///
/// Equality is the values': a [`Values::Categorical`] column equals the [`Values::Str`] column
/// of the same texts.
#[derive(Debug, Clone)]
pub enum Values {
    /// Floating-point numbers.
    F64(Vec<f64>),
    /// Unsigned integers.
    U64(Vec<u64>),
    /// Signed integers.
    I64(Vec<i64>),
    /// Yes/no.
    Bool(Vec<bool>),
    /// Text.
    Str(Vec<String>),
    /// Optional numbers.
    OptF64(Vec<Option<f64>>),
    /// Optional unsigned integers.
    OptU64(Vec<Option<u64>>),
    /// Optional text.
    OptStr(Vec<Option<String>>),
    /// Text of a few distinct values, each stored once ([`TypedRows`] tables: their scenario
    /// names and end reasons); the same cells as [`Values::Str`] everywhere.
    Categorical(Categorical),
}

impl PartialEq for Values {
    fn eq(&self, other: &Self) -> bool {
        use Values::*;
        match (self, other) {
            (F64(a), F64(b)) => a == b,
            (U64(a), U64(b)) => a == b,
            (I64(a), I64(b)) => a == b,
            (Bool(a), Bool(b)) => a == b,
            (OptF64(a), OptF64(b)) => a == b,
            (OptU64(a), OptU64(b)) => a == b,
            (OptStr(a), OptStr(b)) => a == b,
            (Str(a), Str(b)) => a == b,
            (Categorical(a), Categorical(b)) => a.len() == b.len() && a.iter().eq(b.iter()),
            (Str(a), Categorical(b)) | (Categorical(b), Str(a)) => {
                a.len() == b.len() && a.iter().map(String::as_str).eq(b.iter())
            }
            _ => false,
        }
    }
}

/// Text shared by many rows (a sweep's scenario name, the same for every row of its scenario):
/// a clone copies no text, so rows of a few names allocate once per name, not once per row.
/// Serialized, compared, printed and dereferenced as the text itself.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SharedText(Arc<str>);

impl SharedText {
    /// The text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl From<&str> for SharedText {
    fn from(s: &str) -> Self {
        Self(Arc::from(s))
    }
}

impl From<&String> for SharedText {
    fn from(s: &String) -> Self {
        Self::from(s.as_str())
    }
}

impl From<String> for SharedText {
    fn from(s: String) -> Self {
        Self(Arc::from(s))
    }
}

impl std::ops::Deref for SharedText {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl AsRef<str> for SharedText {
    fn as_ref(&self) -> &str {
        &self.0
    }
}

impl std::borrow::Borrow<str> for SharedText {
    fn borrow(&self) -> &str {
        &self.0
    }
}

impl PartialEq<str> for SharedText {
    fn eq(&self, other: &str) -> bool {
        *self.0 == *other
    }
}

impl PartialEq<&str> for SharedText {
    fn eq(&self, other: &&str) -> bool {
        *self.0 == **other
    }
}

impl PartialEq<String> for SharedText {
    fn eq(&self, other: &String) -> bool {
        *self.0 == **other
    }
}

impl PartialEq<SharedText> for str {
    fn eq(&self, other: &SharedText) -> bool {
        *self == *other.0
    }
}

impl PartialEq<SharedText> for &str {
    fn eq(&self, other: &SharedText) -> bool {
        **self == *other.0
    }
}

impl PartialEq<SharedText> for String {
    fn eq(&self, other: &SharedText) -> bool {
        **self == *other.0
    }
}

impl fmt::Debug for SharedText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&*self.0, f)
    }
}

impl fmt::Display for SharedText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&*self.0, f)
    }
}

impl Serialize for SharedText {
    fn serialize<S: ser::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.0)
    }
}

/// A text column of few distinct values: each distinct text (a level) stored once, and per row
/// the index of its level. Pushing a text compares it with the level of the row before, then
/// with every level: meant for columns of a handful of values (a table's scenario names and
/// end reasons), not for free text.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Categorical {
    levels: Vec<String>,
    codes: Vec<u32>,
}

impl Categorical {
    /// An empty column with room for `rows` rows.
    pub fn with_capacity(rows: usize) -> Self {
        Self {
            levels: Vec::new(),
            codes: Vec::with_capacity(rows),
        }
    }

    /// The level of `s`: that of the row before, another one, or none yet.
    fn find(&self, s: &str) -> Option<u32> {
        if let Some(&c) = self.codes.last()
            && self.levels[c as usize] == s
        {
            return Some(c);
        }
        self.levels.iter().position(|l| l == s).map(|i| i as u32)
    }

    /// Adds `level`, returning its index.
    fn add(&mut self, level: String) -> u32 {
        self.levels.push(level);
        (self.levels.len() - 1) as u32
    }

    /// Adds a row of text `s` (copied only if it is a new level).
    pub fn push(&mut self, s: &str) {
        let c = self.find(s).unwrap_or_else(|| self.add(s.to_owned()));
        self.codes.push(c);
    }

    /// Adds a row of text `s` (kept as the level if it is a new one).
    pub fn push_owned(&mut self, s: String) {
        let c = match self.find(&s) {
            Some(c) => c,
            None => self.add(s),
        };
        self.codes.push(c);
    }

    /// The distinct texts, in order of first appearance.
    pub fn levels(&self) -> &[String] {
        &self.levels
    }

    /// Per row, the index of its text in [`Self::levels`].
    pub fn codes(&self) -> &[u32] {
        &self.codes
    }

    /// The text of row `i`.
    pub fn get(&self, i: usize) -> &str {
        &self.levels[self.codes[i] as usize]
    }

    /// The rows' texts.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.codes.iter().map(|&c| self.levels[c as usize].as_str())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }
}

impl<'a> FromIterator<&'a str> for Categorical {
    fn from_iter<I: IntoIterator<Item = &'a str>>(it: I) -> Self {
        let it = it.into_iter();
        let mut c = Self::with_capacity(it.size_hint().0);
        it.for_each(|s| c.push(s));
        c
    }
}

impl FromIterator<String> for Categorical {
    fn from_iter<I: IntoIterator<Item = String>>(it: I) -> Self {
        let it = it.into_iter();
        let mut c = Self::with_capacity(it.size_hint().0);
        it.for_each(|s| c.push_owned(s));
        c
    }
}

impl Values {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::OptF64(v) => v.len(),
            Values::OptU64(v) => v.len(),
            Values::OptStr(v) => v.len(),
            Values::Categorical(v) => v.len(),
        }
    }

    /// Whether the column has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i` as a JSON value (`null` for none, and for a non-finite number: the output
    /// boundary refuses those, see the CLI's `output` module).
    pub fn json(&self, i: usize) -> serde_json::Value {
        use serde_json::Value;
        let num = |x: f64| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
        match self {
            Values::F64(v) => num(v[i]),
            Values::U64(v) => Value::from(v[i]),
            Values::I64(v) => Value::from(v[i]),
            Values::Bool(v) => Value::from(v[i]),
            Values::Str(v) => Value::from(v[i].as_str()),
            Values::OptF64(v) => v[i].map_or(Value::Null, num),
            Values::OptU64(v) => v[i].map_or(Value::Null, Value::from),
            Values::OptStr(v) => v[i].as_deref().map_or(Value::Null, Value::from),
            Values::Categorical(v) => Value::from(v.get(i)),
        }
    }

    /// Whether row `i` has no value (an optional column's none).
    pub fn is_none(&self, i: usize) -> bool {
        match self {
            Values::OptF64(v) => v[i].is_none(),
            Values::OptU64(v) => v[i].is_none(),
            Values::OptStr(v) => v[i].is_none(),
            _ => false,
        }
    }

    /// Whether the column holds numbers (right-aligned in a text table).
    pub fn is_numeric(&self) -> bool {
        matches!(
            self,
            Values::F64(_)
                | Values::U64(_)
                | Values::I64(_)
                | Values::OptF64(_)
                | Values::OptU64(_)
        )
    }

    /// The column as floating-point numbers (integers converted, none as NaN); `None` for text
    /// and yes/no columns.
    pub fn as_f64(&self) -> Option<Vec<f64>> {
        Some(match self {
            Values::F64(v) => v.clone(),
            Values::U64(v) => v.iter().map(|&x| x as f64).collect(),
            Values::I64(v) => v.iter().map(|&x| x as f64).collect(),
            Values::OptF64(v) => v.iter().map(|x| x.unwrap_or(f64::NAN)).collect(),
            Values::OptU64(v) => v.iter().map(|x| x.map_or(f64::NAN, |x| x as f64)).collect(),
            Values::Bool(_) | Values::Str(_) | Values::OptStr(_) | Values::Categorical(_) => {
                return None;
            }
        })
    }

    /// The column as text (`None` for other columns).
    pub fn as_str(&self) -> Option<Vec<&str>> {
        match self {
            Values::Str(v) => Some(v.iter().map(String::as_str).collect()),
            Values::OptStr(v) => Some(v.iter().map(|s| s.as_deref().unwrap_or("")).collect()),
            Values::Categorical(v) => Some(v.iter().collect()),
            _ => None,
        }
    }
}

/// One named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The row type's field name.
    pub name: String,
    /// The values, one per row.
    pub values: Values,
    /// An optional field left out of a serialised row when it has none
    /// (`skip_serializing_if`): its JSON rows omit the key there instead of writing `null`.
    pub omit_none: bool,
}

impl Column {
    /// A column that is never none.
    pub fn new(name: &str, values: Values) -> Self {
        Self {
            name: name.to_owned(),
            values,
            omit_none: false,
        }
    }

    /// The column [`Table::new`] makes of an `Option<f64>` field's cells: `F64` when every
    /// row has a value, else `OptF64`; `skipped` for a field marked
    /// `skip_serializing_if = "Option::is_none"` (its nones left out of JSON rows, and the
    /// column left out altogether, `None` here, when every row skips it and it is one of
    /// [`ABSENT_WHEN_SKIPPED`]).
    pub fn optional(name: &str, cells: Vec<Option<f64>>, skipped: bool) -> Option<Self> {
        let nones = cells.iter().filter(|c| c.is_none()).count();
        if nones == 0 {
            return Some(Self::new(
                name,
                Values::F64(cells.into_iter().flatten().collect()),
            ));
        }
        if skipped && nones == cells.len() && ABSENT_WHEN_SKIPPED.contains(&name) {
            return None;
        }
        Some(Self {
            name: name.to_owned(),
            values: Values::OptF64(cells),
            omit_none: skipped,
        })
    }
}

/// A row type that builds its table itself, column by column (no serializer, no cell per
/// field): [`TypedRows::table`] must equal [`Table::new`] of the same rows, which the row
/// type's test checks. For the tables the Python wheel converts on every call (the paper's
/// sweep).
pub trait TypedRows: Serialize + Clone {
    /// The table of `rows`, the same as `Table::new(&rows)`; their text moves into it.
    fn into_table(rows: Vec<Self>) -> Table;

    /// The table of `rows` kept (their text copied).
    fn table(rows: &[Self]) -> Table {
        Self::into_table(rows.to_vec())
    }
}

/// Optional columns (`skip_serializing_if`) that exist only for some inputs, left out of the
/// table when every row skips them: the charge time of a mission with `[mission.charge]`
/// (issue 20), so that every answer without a charge keeps its columns exactly. Other optional
/// columns stay, as empty cells, whatever the rows.
pub const ABSENT_WHEN_SKIPPED: &[&str] = &["charge_min", "charge_cc_min", "charge_cv_min"];

/// Typed columns of equal length, from serde rows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    columns: Vec<Column>,
    rows: usize,
}

/// A row that cannot be a table row (a nested value, rows of different fields): a bug of the
/// row type, reported as an internal error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("table rows must be flat structs with the same fields: {0}")]
pub struct TableError(pub String);

impl ser::Error for TableError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        TableError(msg.to_string())
    }
}

impl Table {
    /// The columns of `rows` (structs, or maps, of numbers, yes/no, text and options of them).
    ///
    /// # Errors
    /// A row that is not such a struct, or rows whose fields differ.
    pub fn new<T: Serialize>(rows: &[T]) -> Result<Self, TableError> {
        // Field names borrowed from the row type (serde's `&'static str`), owned only for map
        // keys: a row costs no allocation per cell but its text values. Each column is built
        // typed while its cells keep the first row's type (a struct's numbers: the common
        // case), and falls back to the cells themselves otherwise.
        let mut cells: Vec<(Cow<'static, str>, Cell)> = Vec::new();
        let mut names: Vec<Cow<'static, str>> = Vec::new();
        let mut cols: Vec<Builder> = Vec::new();
        for (i, r) in rows.iter().enumerate() {
            cells.clear();
            r.serialize(RowSerializer {
                cells: &mut cells,
                key: None,
            })?;
            if i == 0 {
                names = cells.iter().map(|(n, _)| n.clone()).collect();
                cols = cells
                    .iter()
                    .map(|(_, c)| Builder::for_cell(c, rows.len()))
                    .collect();
            }
            if cells.len() != names.len()
                || cells.iter().zip(&names).any(|((a, _), b)| !same_name(a, b))
            {
                return Err(TableError(format!(
                    "row {} has other fields than the first row",
                    i + 1
                )));
            }
            for ((_, cell), col) in cells.drain(..).zip(cols.iter_mut()) {
                col.push(cell, i, rows.len());
            }
        }
        let columns = names
            .into_iter()
            .zip(cols)
            .filter(|(name, col)| {
                !(ABSENT_WHEN_SKIPPED.contains(&name.as_ref()) && col.all_skipped())
            })
            .map(|(name, col)| col.finish(name.into_owned()))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            columns,
            rows: rows.len(),
        })
    }

    /// A table of the given columns, each of `rows` values (a [`TypedRows`] table: equal
    /// lengths by construction, checked in debug builds). No rows: no columns, as
    /// [`Table::new`] of no rows.
    pub fn of_rows(rows: usize, columns: Vec<Column>) -> Self {
        debug_assert!(columns.iter().all(|c| c.values.len() == rows));
        if rows == 0 {
            return Self::default();
        }
        Self { columns, rows }
    }

    /// A table of the given columns.
    ///
    /// # Errors
    /// Columns of different lengths.
    pub fn from_columns(columns: Vec<Column>) -> Result<Self, TableError> {
        let rows = columns.first().map_or(0, |c| c.values.len());
        if let Some(c) = columns.iter().find(|c| c.values.len() != rows) {
            return Err(TableError(format!(
                "column {} has {} rows, the first {rows}",
                c.name,
                c.values.len()
            )));
        }
        Ok(Self { columns, rows })
    }

    /// The columns, in the row type's field order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Takes the columns.
    pub fn into_columns(self) -> Vec<Column> {
        self.columns
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<&Values> {
        self.columns
            .iter()
            .find(|c| c.name == name)
            .map(|c| &c.values)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Row `i` as a JSON object, keys in column order (an omitted none is left out).
    pub fn json_row(&self, i: usize) -> serde_json::Map<String, serde_json::Value> {
        self.columns
            .iter()
            .filter(|c| !(c.omit_none && c.values.is_none(i)))
            .map(|c| (c.name.clone(), c.values.json(i)))
            .collect()
    }

    /// Every row as a JSON object.
    pub fn json_rows(&self) -> Vec<serde_json::Map<String, serde_json::Value>> {
        (0..self.rows).map(|i| self.json_row(i)).collect()
    }
}

/// One field's value.
#[derive(Debug, Clone, PartialEq)]
enum Cell {
    F(f64),
    U(u64),
    I(i64),
    B(bool),
    S(String),
    /// `None` written as `null`.
    None,
    /// `None` left out (`skip_serializing_if`).
    Skipped,
}

/// Whether two field names are the same (the same `&'static str` of a row type, at once).
fn same_name(a: &str, b: &str) -> bool {
    (a.as_ptr() == b.as_ptr() && a.len() == b.len()) || a == b
}

/// One column while its rows come in: typed while every cell has the first cell's type, else
/// the cells ([`column`] then types them, or names the one that does not fit).
enum Builder {
    F(Vec<f64>),
    U(Vec<u64>),
    I(Vec<i64>),
    B(Vec<bool>),
    S(Vec<String>),
    Cells(Vec<Cell>),
}

impl Builder {
    fn for_cell(c: &Cell, rows: usize) -> Self {
        match c {
            Cell::F(_) => Builder::F(Vec::with_capacity(rows)),
            Cell::U(_) => Builder::U(Vec::with_capacity(rows)),
            Cell::I(_) => Builder::I(Vec::with_capacity(rows)),
            Cell::B(_) => Builder::B(Vec::with_capacity(rows)),
            Cell::S(_) => Builder::S(Vec::with_capacity(rows)),
            Cell::None | Cell::Skipped => Builder::Cells(Vec::with_capacity(rows)),
        }
    }

    /// Adds the cell of row `i` (of `rows`).
    #[inline]
    fn push(&mut self, cell: Cell, i: usize, rows: usize) {
        match (&mut *self, cell) {
            (Builder::F(v), Cell::F(x)) => v.push(x),
            (Builder::U(v), Cell::U(x)) => v.push(x),
            (Builder::I(v), Cell::I(x)) => v.push(x),
            (Builder::B(v), Cell::B(x)) => v.push(x),
            (Builder::S(v), Cell::S(x)) => v.push(x),
            (Builder::Cells(v), c) => v.push(c),
            (_, c) => {
                let mut cells = self.take_cells(rows);
                debug_assert_eq!(cells.len(), i);
                cells.push(c);
                *self = Builder::Cells(cells);
            }
        }
    }

    /// The cells so far.
    fn take_cells(&mut self, rows: usize) -> Vec<Cell> {
        let mut out = Vec::with_capacity(rows);
        match std::mem::replace(self, Builder::Cells(Vec::new())) {
            Builder::F(v) => out.extend(v.into_iter().map(Cell::F)),
            Builder::U(v) => out.extend(v.into_iter().map(Cell::U)),
            Builder::I(v) => out.extend(v.into_iter().map(Cell::I)),
            Builder::B(v) => out.extend(v.into_iter().map(Cell::B)),
            Builder::S(v) => out.extend(v.into_iter().map(Cell::S)),
            Builder::Cells(v) => return v,
        }
        out
    }

    /// Whether every cell was skipped (`skip_serializing_if`).
    fn all_skipped(&self) -> bool {
        matches!(self, Builder::Cells(v) if v.iter().all(|c| matches!(c, Cell::Skipped)))
    }

    fn finish(self, name: String) -> Result<Column, TableError> {
        let values = match self {
            Builder::F(v) => Values::F64(v),
            Builder::U(v) => Values::U64(v),
            Builder::I(v) => Values::I64(v),
            Builder::B(v) => Values::Bool(v),
            Builder::S(v) => Values::Str(v),
            Builder::Cells(cells) => return column(name, cells),
        };
        Ok(Column {
            name,
            values,
            omit_none: false,
        })
    }
}

/// The typed column of one field's cells.
fn column(name: String, cells: Vec<Cell>) -> Result<Column, TableError> {
    let omit_none = cells.iter().any(|c| matches!(c, Cell::Skipped));
    let optional = omit_none || cells.iter().any(|c| matches!(c, Cell::None));
    let kind = cells
        .iter()
        .find(|c| !matches!(c, Cell::None | Cell::Skipped))
        .cloned();
    let bad = |c: &Cell| {
        TableError(format!(
            "column {name} changes type between rows ({kind:?} and {c:?})"
        ))
    };
    // The cells as values of the column's kind, or an error naming the first that is not;
    // in an optional column (`opt`) a none is `None`.
    // (The cells are taken by value: a text cell moves into its column.)
    fn all<T>(
        cells: Vec<Cell>,
        get: impl Fn(Cell) -> Result<T, Cell>,
        bad: impl Fn(&Cell) -> TableError,
    ) -> Result<Vec<T>, TableError> {
        cells
            .into_iter()
            .map(|c| get(c).map_err(|c| bad(&c)))
            .collect()
    }
    fn opt<T>(
        cells: Vec<Cell>,
        get: impl Fn(Cell) -> Result<T, Cell>,
        bad: impl Fn(&Cell) -> TableError,
    ) -> Result<Vec<Option<T>>, TableError> {
        let get = |c: Cell| match c {
            Cell::None | Cell::Skipped => Ok(None),
            c => get(c).map(Some),
        };
        all(cells, get, bad)
    }
    // The value of a cell of one variant, or the cell back.
    macro_rules! of {
        ($variant:ident) => {
            |c: Cell| match c {
                Cell::$variant(x) => Ok(x),
                c => Err(c),
            }
        };
    }
    let values = match (kind.as_ref(), optional) {
        // Every cell none: an optional number column (NaN in Python, null in JSON).
        (None, _) => Values::OptF64(vec![None; cells.len()]),
        (Some(Cell::F(_)), false) => Values::F64(all(cells, of!(F), bad)?),
        (Some(Cell::F(_)), true) => Values::OptF64(opt(cells, of!(F), bad)?),
        (Some(Cell::U(_)), false) => Values::U64(all(cells, of!(U), bad)?),
        (Some(Cell::U(_)), true) => Values::OptU64(opt(cells, of!(U), bad)?),
        (Some(Cell::S(_)), false) => Values::Str(all(cells, of!(S), bad)?),
        (Some(Cell::S(_)), true) => Values::OptStr(opt(cells, of!(S), bad)?),
        (Some(Cell::I(_)), false) => Values::I64(all(cells, of!(I), bad)?),
        (Some(Cell::B(_)), false) => Values::Bool(all(cells, of!(B), bad)?),
        (Some(c), true) => {
            return Err(TableError(format!(
                "column {name}: an optional {c:?} column is not supported"
            )));
        }
        (Some(c @ (Cell::None | Cell::Skipped)), false) => return Err(bad(c)),
    };
    Ok(Column {
        name,
        values,
        omit_none,
    })
}

fn unsupported<T>(what: &str) -> Result<T, TableError> {
    Err(TableError(format!("found a {what}")))
}

/// Serializes one row: a struct field by field, or a map entry by entry.
struct RowSerializer<'a> {
    cells: &'a mut Vec<(Cow<'static, str>, Cell)>,
    /// The key of a map entry whose value comes next.
    key: Option<String>,
}

impl SerializeStruct for RowSerializer<'_> {
    type Ok = ();
    type Error = TableError;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), TableError> {
        let cell = value.serialize(CellSerializer)?;
        self.cells.push((Cow::Borrowed(key), cell));
        Ok(())
    }
    fn skip_field(&mut self, key: &'static str) -> Result<(), TableError> {
        self.cells.push((Cow::Borrowed(key), Cell::Skipped));
        Ok(())
    }
    fn end(self) -> Result<(), TableError> {
        Ok(())
    }
}

impl SerializeMap for RowSerializer<'_> {
    type Ok = ();
    type Error = TableError;
    fn serialize_key<T: ?Sized + Serialize>(&mut self, key: &T) -> Result<(), TableError> {
        match key.serialize(CellSerializer)? {
            Cell::S(k) => {
                self.key = Some(k);
                Ok(())
            }
            other => unsupported(&format!("map key {other:?} that is not text")),
        }
    }
    fn serialize_value<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), TableError> {
        let key = self
            .key
            .take()
            .ok_or_else(|| TableError("a map value without its key".into()))?;
        let cell = value.serialize(CellSerializer)?;
        self.cells.push((Cow::Owned(key), cell));
        Ok(())
    }
    fn end(self) -> Result<(), TableError> {
        Ok(())
    }
}

macro_rules! refuse {
    ($($method:ident($($arg:ty),*) -> $ok:ty, $what:literal;)*) => {
        $(fn $method(self, $(_: $arg),*) -> Result<$ok, TableError> {
            unsupported($what)
        })*
    };
}

/// A newtype struct serialises as its value; a newtype variant (an enum with data) is refused.
macro_rules! newtypes {
    ($ok:ty, $what:literal) => {
        fn serialize_newtype_struct<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            value: &T,
        ) -> Result<$ok, TableError> {
            value.serialize(self)
        }
        fn serialize_newtype_variant<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: &T,
        ) -> Result<$ok, TableError> {
            unsupported($what)
        }
    };
}

/// The serializer methods of the values a cell holds: each widened into its [`Cell`] variant.
macro_rules! accept {
    ($($method:ident($ty:ty) => $cell:ident;)*) => {
        $(fn $method(self, v: $ty) -> Result<Cell, TableError> {
            Ok(Cell::$cell(v.into()))
        })*
    };
}

impl<'a> ser::Serializer for RowSerializer<'a> {
    type Ok = ();
    type Error = TableError;
    type SerializeSeq = Impossible<(), TableError>;
    type SerializeTuple = Impossible<(), TableError>;
    type SerializeTupleStruct = Impossible<(), TableError>;
    type SerializeTupleVariant = Impossible<(), TableError>;
    type SerializeMap = RowSerializer<'a>;
    type SerializeStruct = RowSerializer<'a>;
    type SerializeStructVariant = Impossible<(), TableError>;

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, TableError> {
        Ok(self)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self, TableError> {
        Ok(self)
    }

    refuse! {
        serialize_bool(bool) -> (), "row that is a bool";
        serialize_i8(i8) -> (), "row that is a number";
        serialize_i16(i16) -> (), "row that is a number";
        serialize_i32(i32) -> (), "row that is a number";
        serialize_i64(i64) -> (), "row that is a number";
        serialize_u8(u8) -> (), "row that is a number";
        serialize_u16(u16) -> (), "row that is a number";
        serialize_u32(u32) -> (), "row that is a number";
        serialize_u64(u64) -> (), "row that is a number";
        serialize_f32(f32) -> (), "row that is a number";
        serialize_f64(f64) -> (), "row that is a number";
        serialize_char(char) -> (), "row that is a char";
        serialize_str(&str) -> (), "row that is a string";
        serialize_bytes(&[u8]) -> (), "row that is a byte string";
        serialize_none() -> (), "row that is none";
        serialize_unit() -> (), "row that is a unit";
        serialize_unit_struct(&'static str) -> (), "row that is a unit struct";
        serialize_unit_variant(&'static str, u32, &'static str) -> (), "row that is an enum";
        serialize_seq(Option<usize>) -> Self::SerializeSeq, "row that is a sequence";
        serialize_tuple(usize) -> Self::SerializeTuple, "row that is a tuple";
        serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct, "row that is a tuple struct";
        serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant, "row that is an enum";
        serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant, "row that is an enum";
    }

    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<(), TableError> {
        unsupported("row that is an option")
    }
    newtypes!((), "row that is an enum");
}

/// Serializes one field's value into a [`Cell`].
struct CellSerializer;

impl ser::Serializer for CellSerializer {
    type Ok = Cell;
    type Error = TableError;
    type SerializeSeq = Impossible<Cell, TableError>;
    type SerializeTuple = Impossible<Cell, TableError>;
    type SerializeTupleStruct = Impossible<Cell, TableError>;
    type SerializeTupleVariant = Impossible<Cell, TableError>;
    type SerializeMap = Impossible<Cell, TableError>;
    type SerializeStruct = Impossible<Cell, TableError>;
    type SerializeStructVariant = Impossible<Cell, TableError>;

    accept! {
        serialize_bool(bool) => B;
        serialize_i8(i8) => I;
        serialize_i16(i16) => I;
        serialize_i32(i32) => I;
        serialize_i64(i64) => I;
        serialize_u8(u8) => U;
        serialize_u16(u16) => U;
        serialize_u32(u32) => U;
        serialize_u64(u64) => U;
        serialize_f32(f32) => F;
        serialize_f64(f64) => F;
        serialize_char(char) => S;
        serialize_str(&str) => S;
    }
    fn serialize_none(self) -> Result<Cell, TableError> {
        Ok(Cell::None)
    }
    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<Cell, TableError> {
        value.serialize(self)
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<Cell, TableError> {
        Ok(Cell::S(variant.to_string()))
    }
    newtypes!(Cell, "enum with data");

    refuse! {
        serialize_bytes(&[u8]) -> Cell, "byte string";
        serialize_unit() -> Cell, "unit";
        serialize_unit_struct(&'static str) -> Cell, "unit struct";
        serialize_seq(Option<usize>) -> Self::SerializeSeq, "sequence in a cell";
        serialize_tuple(usize) -> Self::SerializeTuple, "tuple in a cell";
        serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct, "tuple struct in a cell";
        serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant, "enum in a cell";
        serialize_map(Option<usize>) -> Self::SerializeMap, "map in a cell";
        serialize_struct(&'static str, usize) -> Self::SerializeStruct, "nested struct";
        serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant, "enum in a cell";
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row<'a> {
        name: &'a str,
        n: u64,
        x: f64,
        ok: bool,
        #[serde(skip_serializing_if = "Option::is_none")]
        segment: Option<String>,
        retired: Option<u32>,
    }

    #[test]
    fn rows_become_typed_columns_and_back_into_the_same_json() {
        let rows = [
            Row {
                name: "a",
                n: 3,
                x: 0.5,
                ok: true,
                segment: None,
                retired: Some(7),
            },
            Row {
                name: "b",
                n: 4,
                x: 1.5,
                ok: false,
                segment: Some("cruise".into()),
                retired: None,
            },
        ];
        let t = Table::new(&rows).unwrap();
        let names: Vec<&str> = t.columns().iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["name", "n", "x", "ok", "segment", "retired"]);
        assert_eq!(t.column("n"), Some(&Values::U64(vec![3, 4])));
        assert_eq!(
            t.column("segment"),
            Some(&Values::OptStr(vec![None, Some("cruise".into())]))
        );
        assert_eq!(
            t.column("retired"),
            Some(&Values::OptU64(vec![Some(7), None]))
        );
        // JSON rows are what serde_json writes for the same rows.
        for (i, r) in rows.iter().enumerate() {
            let want = serde_json::to_value(r).unwrap();
            assert_eq!(serde_json::Value::Object(t.json_row(i)), want, "row {i}");
        }
    }

    /// A shared text is its text everywhere (serialised, compared, printed, in a table), and its
    /// clones share one copy of it.
    #[test]
    fn shared_text_is_its_text_and_clones_share_it() {
        #[derive(Serialize)]
        struct Named {
            name: SharedText,
            n: u64,
        }
        let a = SharedText::from("sqrt-exp");
        let b = a.clone();
        assert!(
            std::ptr::eq(a.as_str(), b.as_str()),
            "a clone copies no text"
        );
        assert_eq!(a, "sqrt-exp");
        assert_eq!("sqrt-exp", a);
        assert_eq!(a, String::from("sqrt-exp"));
        assert_ne!(a, "sqrt");
        assert_eq!(a, SharedText::from(String::from("sqrt-exp")));
        assert_eq!(format!("{a} {a:?}"), "sqrt-exp \"sqrt-exp\"");
        assert_eq!(a.len(), 8);
        let rows = [Named { name: a, n: 1 }, Named { name: b, n: 2 }];
        assert_eq!(
            serde_json::to_string(&rows[0]).unwrap(),
            r#"{"name":"sqrt-exp","n":1}"#
        );
        let t = Table::new(&rows).unwrap();
        assert_eq!(
            t.column("name"),
            Some(&Values::Str(vec!["sqrt-exp".into(), "sqrt-exp".into()]))
        );
    }

    /// A categorical column stores each text once, gives every row its own text back, and
    /// equals the plain text column of the same texts (and no other).
    #[test]
    fn categorical_text_is_the_same_text() {
        let texts = ["sqrt", "sqrt", "linear", "sqrt", "", "linear"];
        let c: Categorical = texts.iter().copied().collect();
        assert_eq!(c.levels(), ["sqrt", "linear", ""]);
        assert_eq!(c.codes(), [0, 0, 1, 0, 2, 1]);
        assert_eq!(c.iter().collect::<Vec<_>>(), texts);
        let owned: Categorical = texts.iter().map(|s| s.to_string()).collect();
        assert_eq!(owned, c);
        let plain = Values::Str(texts.iter().map(|s| s.to_string()).collect());
        let cat = Values::Categorical(c);
        assert_eq!(cat, plain);
        assert_eq!(plain, cat);
        for i in 0..texts.len() {
            assert_eq!(cat.json(i), plain.json(i));
        }
        assert_eq!(cat.as_str(), plain.as_str());
        assert!(!cat.is_numeric() && cat.as_f64().is_none() && !cat.is_none(0));
        let other = Values::Str(vec!["sqrt".into(); texts.len()]);
        assert_ne!(cat, other);
        assert_ne!(cat, Values::Str(vec![]));
        assert_ne!(
            cat,
            Values::OptStr(texts.iter().map(|s| Some(s.to_string())).collect())
        );
    }

    #[test]
    fn maps_and_empty_tables_and_bad_rows() {
        use std::collections::BTreeMap;
        let rows: Vec<BTreeMap<&str, f64>> = vec![
            [("a", 1.0), ("b", 2.0)].into(),
            [("a", 3.0), ("b", 4.0)].into(),
        ];
        let t = Table::new(&rows).unwrap();
        assert_eq!(t.column("b"), Some(&Values::F64(vec![2.0, 4.0])));
        let empty: [Row; 0] = [];
        assert!(Table::new(&empty).unwrap().is_empty());
        let ragged: Vec<BTreeMap<&str, f64>> = vec![[("a", 1.0)].into(), [("b", 1.0)].into()];
        assert!(Table::new(&ragged).is_err());
        #[derive(Serialize)]
        struct Nested {
            v: Vec<u8>,
        }
        assert!(Table::new(&[Nested { v: vec![1] }]).is_err());
    }
}
