//! Result rows (serde structs) → a `dict` of equal-length numpy arrays, one per field, named
//! and ordered like the CLI's CSV/JSON columns (the rows' serde field names).
//!
//! A small serde serializer collects each field straight into a typed column (no intermediate
//! JSON values): `f64` → float64, unsigned → uint64, signed → int64, `bool` → bool, strings and
//! unit enum variants → object arrays of `str`. The columns are built with the GIL released;
//! only [`Table::into_dict`] needs it.

use std::fmt;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use serde::Serialize;
use serde::ser::{self, Impossible, SerializeStruct};

/// A typed column.
enum Column {
    F64(Vec<f64>),
    U64(Vec<u64>),
    I64(Vec<i64>),
    Bool(Vec<bool>),
    Str(Vec<String>),
}

impl Column {
    fn for_cell(c: &Cell, n: usize) -> Self {
        match c {
            Cell::F(_) | Cell::None => Column::F64(Vec::with_capacity(n)),
            Cell::U(_) => Column::U64(Vec::with_capacity(n)),
            Cell::I(_) => Column::I64(Vec::with_capacity(n)),
            Cell::B(_) => Column::Bool(Vec::with_capacity(n)),
            Cell::S(_) => Column::Str(Vec::with_capacity(n)),
        }
    }

    fn len(&self) -> usize {
        match self {
            Column::F64(c) => c.len(),
            Column::U64(c) => c.len(),
            Column::I64(c) => c.len(),
            Column::Bool(c) => c.len(),
            Column::Str(c) => c.len(),
        }
    }

    fn push(&mut self, name: &str, cell: Cell) -> Result<(), String> {
        match (self, cell) {
            (Column::F64(c), Cell::F(x)) => c.push(x),
            (Column::F64(c), Cell::None) => c.push(f64::NAN),
            (Column::U64(c), Cell::U(x)) => c.push(x),
            (Column::I64(c), Cell::I(x)) => c.push(x),
            (Column::Bool(c), Cell::B(x)) => c.push(x),
            (Column::Str(c), Cell::S(x)) => c.push(x),
            (Column::Str(c), Cell::None) => c.push(String::new()),
            _ => return Err(format!("column {name} changes type between rows")),
        }
        Ok(())
    }

    fn into_py(self, py: Python<'_>) -> Bound<'_, PyAny> {
        match self {
            Column::F64(c) => c.into_pyarray(py).into_any(),
            Column::U64(c) => c.into_pyarray(py).into_any(),
            Column::I64(c) => c.into_pyarray(py).into_any(),
            Column::Bool(c) => c.into_pyarray(py).into_any(),
            Column::Str(c) => {
                // Rows repeat a few names (scenarios, end reasons) many times: one str each.
                let mut last: Option<(String, Py<PyAny>)> = None;
                let objs: Vec<Py<PyAny>> = c
                    .into_iter()
                    .map(|s| match &last {
                        Some((prev, obj)) if *prev == s => obj.clone_ref(py),
                        _ => {
                            let obj = PyString::new(py, &s).into_any().unbind();
                            last = Some((s, obj.clone_ref(py)));
                            obj
                        }
                    })
                    .collect();
                PyArray1::from_vec(py, objs).into_any()
            }
        }
    }
}

/// Columns of serde rows (struct fields in declaration order).
pub struct Table {
    names: Vec<String>,
    columns: Vec<Column>,
}

impl Table {
    /// The columns of `rows`, which must serialize as structs of numbers, bools and strings.
    ///
    /// # Errors
    /// A row that is not such a struct, or rows whose fields differ.
    pub fn new<T: Serialize>(rows: &[T]) -> Result<Self, String> {
        let mut names: Vec<&'static str> = Vec::new();
        let mut columns: Vec<Column> = Vec::new();
        let mut cells: Vec<(&'static str, Cell)> = Vec::new();
        for (i, r) in rows.iter().enumerate() {
            cells.clear();
            r.serialize(RowSerializer { cells: &mut cells })
                .map_err(|e| e.0)?;
            if i == 0 {
                names = cells.iter().map(|(n, _)| *n).collect();
                columns = cells
                    .iter()
                    .map(|(_, c)| Column::for_cell(c, rows.len()))
                    .collect();
            }
            if cells.len() != names.len() || cells.iter().zip(&names).any(|((a, _), b)| a != b) {
                return Err(format!("row {} has other fields than the first row", i + 1));
            }
            for ((name, cell), col) in cells.drain(..).zip(columns.iter_mut()) {
                col.push(name, cell)?;
            }
        }
        debug_assert!(columns.iter().all(|c| c.len() == rows.len()));
        Ok(Self {
            names: names.into_iter().map(String::from).collect(),
            columns,
        })
    }

    /// The `dict` of numpy arrays.
    pub fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        for (name, c) in self.names.into_iter().zip(self.columns) {
            d.set_item(name, c.into_py(py))?;
        }
        Ok(d)
    }
}

// ---------------------------------------------------------------------------------------------
// The serializer

#[derive(Debug)]
struct Error(String);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

impl ser::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Error(msg.to_string())
    }
}

fn unsupported<T>(what: &str) -> Result<T, Error> {
    Err(Error(format!(
        "result rows must be flat structs; found a {what}"
    )))
}

/// One field's value.
enum Cell {
    F(f64),
    U(u64),
    I(i64),
    B(bool),
    S(String),
    None,
}

/// Serializes one row: a struct, field by field.
struct RowSerializer<'a> {
    cells: &'a mut Vec<(&'static str, Cell)>,
}

impl SerializeStruct for RowSerializer<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Error> {
        let cell = value.serialize(CellSerializer)?;
        self.cells.push((key, cell));
        Ok(())
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

macro_rules! refuse {
    ($($method:ident($($arg:ty),*) -> $ok:ty, $what:literal;)*) => {
        $(fn $method(self, $(_: $arg),*) -> Result<$ok, Error> {
            unsupported($what)
        })*
    };
}

impl<'a> ser::Serializer for RowSerializer<'a> {
    type Ok = ();
    type Error = Error;
    type SerializeSeq = Impossible<(), Error>;
    type SerializeTuple = Impossible<(), Error>;
    type SerializeTupleStruct = Impossible<(), Error>;
    type SerializeTupleVariant = Impossible<(), Error>;
    type SerializeMap = Impossible<(), Error>;
    type SerializeStruct = RowSerializer<'a>;
    type SerializeStructVariant = Impossible<(), Error>;

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Error> {
        Ok(self)
    }

    refuse! {
        serialize_bool(bool) -> (), "bool";
        serialize_i8(i8) -> (), "number";
        serialize_i16(i16) -> (), "number";
        serialize_i32(i32) -> (), "number";
        serialize_i64(i64) -> (), "number";
        serialize_u8(u8) -> (), "number";
        serialize_u16(u16) -> (), "number";
        serialize_u32(u32) -> (), "number";
        serialize_u64(u64) -> (), "number";
        serialize_f32(f32) -> (), "number";
        serialize_f64(f64) -> (), "number";
        serialize_char(char) -> (), "char";
        serialize_str(&str) -> (), "string";
        serialize_bytes(&[u8]) -> (), "byte string";
        serialize_none() -> (), "none";
        serialize_unit() -> (), "unit";
        serialize_unit_struct(&'static str) -> (), "unit struct";
        serialize_unit_variant(&'static str, u32, &'static str) -> (), "enum";
        serialize_seq(Option<usize>) -> Self::SerializeSeq, "sequence";
        serialize_tuple(usize) -> Self::SerializeTuple, "tuple";
        serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct, "tuple struct";
        serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant, "enum";
        serialize_map(Option<usize>) -> Self::SerializeMap, "map";
        serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant, "enum";
    }

    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<(), Error> {
        unsupported("option")
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), Error> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), Error> {
        unsupported("enum")
    }
}

/// Serializes one field's value into a [`Cell`].
struct CellSerializer;

impl ser::Serializer for CellSerializer {
    type Ok = Cell;
    type Error = Error;
    type SerializeSeq = Impossible<Cell, Error>;
    type SerializeTuple = Impossible<Cell, Error>;
    type SerializeTupleStruct = Impossible<Cell, Error>;
    type SerializeTupleVariant = Impossible<Cell, Error>;
    type SerializeMap = Impossible<Cell, Error>;
    type SerializeStruct = Impossible<Cell, Error>;
    type SerializeStructVariant = Impossible<Cell, Error>;

    fn serialize_bool(self, v: bool) -> Result<Cell, Error> {
        Ok(Cell::B(v))
    }
    fn serialize_i8(self, v: i8) -> Result<Cell, Error> {
        Ok(Cell::I(v.into()))
    }
    fn serialize_i16(self, v: i16) -> Result<Cell, Error> {
        Ok(Cell::I(v.into()))
    }
    fn serialize_i32(self, v: i32) -> Result<Cell, Error> {
        Ok(Cell::I(v.into()))
    }
    fn serialize_i64(self, v: i64) -> Result<Cell, Error> {
        Ok(Cell::I(v))
    }
    fn serialize_u8(self, v: u8) -> Result<Cell, Error> {
        Ok(Cell::U(v.into()))
    }
    fn serialize_u16(self, v: u16) -> Result<Cell, Error> {
        Ok(Cell::U(v.into()))
    }
    fn serialize_u32(self, v: u32) -> Result<Cell, Error> {
        Ok(Cell::U(v.into()))
    }
    fn serialize_u64(self, v: u64) -> Result<Cell, Error> {
        Ok(Cell::U(v))
    }
    fn serialize_f32(self, v: f32) -> Result<Cell, Error> {
        Ok(Cell::F(v.into()))
    }
    fn serialize_f64(self, v: f64) -> Result<Cell, Error> {
        Ok(Cell::F(v))
    }
    fn serialize_char(self, v: char) -> Result<Cell, Error> {
        Ok(Cell::S(v.to_string()))
    }
    fn serialize_str(self, v: &str) -> Result<Cell, Error> {
        Ok(Cell::S(v.to_string()))
    }
    fn serialize_none(self) -> Result<Cell, Error> {
        Ok(Cell::None)
    }
    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<Cell, Error> {
        value.serialize(self)
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<Cell, Error> {
        Ok(Cell::S(variant.to_string()))
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<Cell, Error> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<Cell, Error> {
        unsupported("enum with data")
    }

    refuse! {
        serialize_bytes(&[u8]) -> Cell, "byte string";
        serialize_unit() -> Cell, "unit";
        serialize_unit_struct(&'static str) -> Cell, "unit struct";
        serialize_seq(Option<usize>) -> Self::SerializeSeq, "sequence";
        serialize_tuple(usize) -> Self::SerializeTuple, "tuple";
        serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct, "tuple struct";
        serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant, "enum";
        serialize_map(Option<usize>) -> Self::SerializeMap, "map";
        serialize_struct(&'static str, usize) -> Self::SerializeStruct, "nested struct";
        serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant, "enum";
    }
}
