//! A table of a scenario file as written: the keys of its spec and, among them, the
//! `uncertainty` table that the scenario keeps apart ([`super::Uncertainty`]).
//!
//! `[battery] uncertainty = { … }`, `[pack] uncertainty = { … }` and `[fade.uncertainty]` sit
//! inside the tables they perturb, but the specs ([`super::BatterySpec`], …) carry no such field:
//! [`AsWritten`] reads a table into its spec and its uncertainty table, and writes them back in
//! the same place. Reading streams every other key straight to the spec's own deserializer, so
//! unknown keys are refused by the spec and every error keeps the line of the key or value that
//! caused it (TOML spans); writing puts `uncertainty` where the spec's field used to be.

use std::fmt;
use std::ops::{Deref, DerefMut};

use serde::de::{DeserializeSeed, Deserializer, IntoDeserializer, MapAccess, SeqAccess, Visitor};
use serde::ser::{Impossible, SerializeStruct, Serializer};
use serde::{Deserialize, Serialize};

/// The key of the uncertainty table inside a table.
pub const UNCERTAINTY_KEY: &str = "uncertainty";

/// A spec that a scenario table holds, with where its `uncertainty` table is written.
pub trait Table: Serialize {
    /// The field before which `uncertainty` is written (`None`: after the last field).
    const UNCERTAINTY_BEFORE: Option<&'static str> = None;
}

/// A table as written: the spec `T` and the `uncertainty` table `U` inside it (module docs).
/// Dereferences to the spec.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AsWritten<T, U> {
    /// The table's own keys.
    pub spec: T,
    /// Its `uncertainty` table, when given.
    pub uncertainty: Option<U>,
}

impl<T, U> Deref for AsWritten<T, U> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.spec
    }
}

impl<T, U> DerefMut for AsWritten<T, U> {
    fn deref_mut(&mut self) -> &mut T {
        &mut self.spec
    }
}

impl<'de, T: Deserialize<'de>, U: Deserialize<'de>> Deserialize<'de> for AsWritten<T, U> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut uncertainty = None;
        let spec = T::deserialize(Lift::new(d, &mut uncertainty))?;
        Ok(Self { spec, uncertainty })
    }
}

impl<T: Table, U: Serialize> Serialize for AsWritten<T, U> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match &self.uncertainty {
            None => self.spec.serialize(s),
            Some(table) => self.spec.serialize(Place {
                inner: s,
                table,
                before: T::UNCERTAINTY_BEFORE,
            }),
        }
    }
}

/// The table as the spec sees it, minus `uncertainty`, whose value goes to `slot`: `inner` is
/// the table's deserializer (handed to the spec), then the visitor the spec hands back, then
/// the map that visitor reads; `fields` are the spec's own keys, once it names them.
pub(crate) struct Lift<'a, T, U> {
    inner: T,
    slot: &'a mut Option<U>,
    fields: Fields,
}

impl<'a, D, U> Lift<'a, D, U> {
    /// `inner`, whose `uncertainty` key will go to `slot`.
    pub(crate) fn new(inner: D, slot: &'a mut Option<U>) -> Self {
        Self {
            inner,
            slot,
            fields: None,
        }
    }
}

/// The spec's own keys, when it names them (a struct does), for the unknown-key message.
type Fields = Option<&'static [&'static str]>;

impl<'de, D: Deserializer<'de>, U: Deserialize<'de>> Deserializer<'de> for Lift<'_, D, U> {
    type Error = D::Error;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, D::Error> {
        self.inner.deserialize_any(Lift {
            inner: v,
            slot: self.slot,
            fields: None,
        })
    }

    fn deserialize_map<V: Visitor<'de>>(self, v: V) -> Result<V::Value, D::Error> {
        self.inner.deserialize_map(Lift {
            inner: v,
            slot: self.slot,
            fields: None,
        })
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, D::Error> {
        self.inner.deserialize_struct(
            name,
            fields,
            Lift {
                inner: v,
                slot: self.slot,
                fields: Some(fields),
            },
        )
    }

    fn is_human_readable(&self) -> bool {
        self.inner.is_human_readable()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct enum identifier ignored_any
    }
}

impl<'de, V: Visitor<'de>, U: Deserialize<'de>> Visitor<'de> for Lift<'_, V, U> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.inner.expecting(f)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        self.inner.visit_map(Lift {
            inner: map,
            slot: self.slot,
            fields: self.fields,
        })
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
        self.inner.visit_seq(seq)
    }
}

/// The table's keys as the spec sees them: every one but `uncertainty`, whose value is read
/// into `slot` on the way.
impl<'de, A: MapAccess<'de>, U: Deserialize<'de>> MapAccess<'de> for Lift<'_, A, U> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        mut seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        loop {
            match self.inner.next_key_seed(KeySeed(seed, self.fields))? {
                None => return Ok(None),
                Some(Key::Spec(k)) => return Ok(Some(k)),
                Some(Key::Uncertainty(s)) => {
                    *self.slot = Some(self.inner.next_value()?);
                    seed = s;
                }
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        self.inner.next_value_seed(seed)
    }

    fn size_hint(&self) -> Option<usize> {
        self.inner.size_hint()
    }
}

/// A key of the table: one of the spec's (deserialized by the spec's own seed, inside the
/// table's key deserializer, so that an unknown key is refused at its own position), or
/// `uncertainty` (the seed is handed back for the next key).
enum Key<V, K> {
    Spec(V),
    Uncertainty(K),
}

struct KeySeed<K>(K, Fields);

impl<'de, K: DeserializeSeed<'de>> DeserializeSeed<'de> for KeySeed<K> {
    type Value = Key<K::Value, K>;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let key = String::deserialize(d)?;
        if key == UNCERTAINTY_KEY {
            Ok(Key::Uncertainty(self.0))
        } else if let Some(fields) = self.1
            && !fields.contains(&key.as_str())
        {
            // The spec's own message would leave `uncertainty` out of the keys it lists.
            let list: Vec<String> = fields
                .iter()
                .chain(&[UNCERTAINTY_KEY])
                .map(|f| format!("`{f}`"))
                .collect();
            Err(serde::de::Error::custom(format_args!(
                "unknown field `{key}`, expected one of {}",
                list.join(", ")
            )))
        } else {
            let key: serde::de::value::StringDeserializer<D::Error> = key.into_deserializer();
            self.0.deserialize(key).map(Key::Spec)
        }
    }
}

/// The serializer handed to the spec: the table's serializer, with the `uncertainty` table
/// written before the field `before` (or last).
struct Place<'a, S, U> {
    inner: S,
    table: &'a U,
    before: Option<&'static str>,
}

struct PlaceStruct<'a, S, U> {
    inner: S,
    table: Option<&'a U>,
    before: Option<&'static str>,
}

impl<S: SerializeStruct, U: Serialize> PlaceStruct<'_, S, U> {
    fn write_table(&mut self) -> Result<(), S::Error> {
        match self.table.take() {
            Some(t) => self.inner.serialize_field(UNCERTAINTY_KEY, t),
            None => Ok(()),
        }
    }

    fn before(&mut self, key: &'static str) -> Result<(), S::Error> {
        if self.before == Some(key) {
            self.write_table()?;
        }
        Ok(())
    }
}

impl<S: SerializeStruct, U: Serialize> SerializeStruct for PlaceStruct<'_, S, U> {
    type Ok = S::Ok;
    type Error = S::Error;

    fn serialize_field<V: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &V,
    ) -> Result<(), S::Error> {
        self.before(key)?;
        self.inner.serialize_field(key, value)
    }

    fn skip_field(&mut self, key: &'static str) -> Result<(), S::Error> {
        self.before(key)?;
        self.inner.skip_field(key)
    }

    fn end(mut self) -> Result<S::Ok, S::Error> {
        self.write_table()?;
        self.inner.end()
    }
}

/// The serde impls of a scenario table's spec `$t`, derived with `#[serde(remote = "Self")]`:
/// read alone, its `uncertainty` table (of type `$u`) is read and dropped.
macro_rules! read_alone {
    ($t:ty, $u:ty) => {
        impl<'de> serde::Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let mut dropped: Option<$u> = None;
                <$t>::deserialize($crate::input::table::Lift::new(d, &mut dropped))
            }
        }

        impl serde::Serialize for $t {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                <$t>::serialize(self, s)
            }
        }
    };
}
pub(crate) use read_alone;

/// What a spec that is not a struct gets (never, for the tables of a scenario).
fn not_a_table<E: serde::ser::Error>() -> E {
    E::custom("a scenario table with an uncertainty table must be a struct")
}

macro_rules! not_a_table {
    ($($f:ident($($t:ty),*);)*) => {
        $(fn $f(self, $(_: $t),*) -> Result<S::Ok, S::Error> {
            Err(not_a_table())
        })*
    };
}

impl<'a, S: Serializer, U: Serialize> Serializer for Place<'a, S, U> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Impossible<S::Ok, S::Error>;
    type SerializeTuple = Impossible<S::Ok, S::Error>;
    type SerializeTupleStruct = Impossible<S::Ok, S::Error>;
    type SerializeTupleVariant = Impossible<S::Ok, S::Error>;
    type SerializeMap = Impossible<S::Ok, S::Error>;
    type SerializeStruct = PlaceStruct<'a, S::SerializeStruct, U>;
    type SerializeStructVariant = Impossible<S::Ok, S::Error>;

    fn serialize_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> Result<Self::SerializeStruct, S::Error> {
        Ok(PlaceStruct {
            inner: self.inner.serialize_struct(name, len + 1)?,
            table: Some(self.table),
            before: self.before,
        })
    }

    fn is_human_readable(&self) -> bool {
        self.inner.is_human_readable()
    }

    not_a_table! {
        serialize_bool(bool); serialize_i8(i8); serialize_i16(i16); serialize_i32(i32);
        serialize_i64(i64); serialize_u8(u8); serialize_u16(u16); serialize_u32(u32);
        serialize_u64(u64); serialize_f32(f32); serialize_f64(f64); serialize_char(char);
        serialize_str(&str); serialize_bytes(&[u8]); serialize_none(); serialize_unit();
        serialize_unit_struct(&'static str);
        serialize_unit_variant(&'static str, u32, &'static str);
    }

    fn serialize_some<V: ?Sized + Serialize>(self, _: &V) -> Result<S::Ok, S::Error> {
        Err(not_a_table())
    }

    fn serialize_newtype_struct<V: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: &V,
    ) -> Result<S::Ok, S::Error> {
        Err(not_a_table())
    }

    fn serialize_newtype_variant<V: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &V,
    ) -> Result<S::Ok, S::Error> {
        Err(not_a_table())
    }

    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, S::Error> {
        Err(not_a_table())
    }

    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, S::Error> {
        Err(not_a_table())
    }

    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, S::Error> {
        Err(not_a_table())
    }

    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, S::Error> {
        Err(not_a_table())
    }

    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, S::Error> {
        Err(not_a_table())
    }

    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, S::Error> {
        Err(not_a_table())
    }
}
