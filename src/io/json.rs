//! JSON in and out, strictly.
//!
//! Out: [`to_json`] refuses to write a document holding a non-finite number (serde_json
//! would write `null`, which tprf's own readers then reject), naming the field.
//!
//! In: [`read_input`] reads a file of at most [`MAX_INPUT_BYTES`], accepting and dropping a
//! UTF-8 byte-order mark; [`from_str`] parses a document strictly (one value, nothing after
//! it but whitespace) and names the JSON path, line and column of an error.

use serde::ser::{self, Serialize};
use std::fmt;
use std::io::Read;
use std::path::Path;

/// The largest input file (world or measurement) tprf reads: 64 MiB. Larger files (or an
/// endless stream such as `/dev/zero`) are refused after reading this much, not read whole.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Why an input file cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InputError {
    /// The file cannot be opened or read.
    #[error("{path}: cannot read the file: {message}")]
    Read {
        /// The path.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// The file is larger than [`MAX_INPUT_BYTES`].
    #[error("{path}: the file is larger than the limit of {limit} bytes (64 MiB); tprf reads world and measurement files only up to that size")]
    TooLarge {
        /// The path.
        path: String,
        /// The limit, [`MAX_INPUT_BYTES`].
        limit: u64,
    },
    /// The file is not UTF-8 text.
    #[error(
        "{path}: byte {offset} is not valid UTF-8; world and measurement files are UTF-8 JSON text"
    )]
    NotUtf8 {
        /// The path.
        path: String,
        /// The offset of the first bad byte.
        offset: usize,
    },
}

/// Reads a text input file of at most [`MAX_INPUT_BYTES`], without a leading UTF-8
/// byte-order mark.
///
/// # Example
/// ```
/// let path = std::env::temp_dir().join(format!("tprf-doc-bom-{}.json", std::process::id()));
/// std::fs::write(&path, "\u{feff}{}").unwrap();
/// assert_eq!(tprf::io::json::read_input(&path)?, "{}");
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), tprf::io::json::InputError>(())
/// ```
pub fn read_input(path: &Path) -> Result<String, InputError> {
    let name = path.display().to_string();
    let read_err = |e: std::io::Error| InputError::Read {
        path: name.clone(),
        message: e.to_string(),
    };
    let file = std::fs::File::open(path).map_err(read_err)?;
    if let Ok(m) = file.metadata() {
        if m.is_dir() {
            return Err(InputError::Read {
                path: name,
                message: "it is a directory".into(),
            });
        }
        if m.is_file() && m.len() > MAX_INPUT_BYTES {
            return Err(InputError::TooLarge {
                path: name,
                limit: MAX_INPUT_BYTES,
            });
        }
    }
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge {
            path: name,
            limit: MAX_INPUT_BYTES,
        });
    }
    let text = String::from_utf8(bytes).map_err(|e| InputError::NotUtf8 {
        path: name,
        offset: e.utf8_error().valid_up_to(),
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// A JSON error: where (a JSON path, line and column) and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JsonError {
    /// The JSON path of the value (`interfaces[2].position`), empty at the top level.
    pub path: String,
    /// The line and column, when known.
    pub line_column: Option<(usize, usize)>,
    /// What is wrong, without serde_json's own " at line L column C".
    pub message: String,
}

impl JsonError {
    /// Where, as text: `interfaces[2].position (line 4 column 17)`, or `line 1 column 1`.
    pub fn location(&self) -> String {
        match (self.path.is_empty(), self.line_column) {
            (true, Some((l, c))) => format!("line {l} column {c}"),
            (false, Some((l, c))) => format!("{} (line {l} column {c})", self.path),
            (false, None) => self.path.clone(),
            (true, None) => "the document".to_string(),
        }
    }
}

impl fmt::Display for JsonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location(), self.message)
    }
}

impl std::error::Error for JsonError {}

/// serde_json's message without its trailing " at line L column C" (printed once, by
/// [`JsonError::location`]).
fn strip_location(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i)
            if message[i + 9..]
                .split(" column ")
                .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit())) =>
        {
            message[..i].to_string()
        }
        _ => message.to_string(),
    }
}

/// Parses one JSON document strictly into `T`: trailing data after the value is an error, a
/// struct is read only from a JSON object (never from a positional array), and every error
/// names the JSON path and the line and column.
///
/// # Example
/// ```
/// #[derive(serde::Deserialize, Debug)]
/// struct P { x: u32 }
/// let e = tprf::io::json::from_str::<P>("{\"x\": 1} {\"x\": 2}").unwrap_err();
/// assert!(e.message.contains("trailing"), "{e}");
/// let e = tprf::io::json::from_str::<P>("{\"x\": \"one\"}").unwrap_err();
/// assert_eq!(e.path, "x");
/// ```
pub fn from_str<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, JsonError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(Strict(&mut de)).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        JsonError {
            path: if path == "." { String::new() } else { path },
            line_column: (inner.line() > 0 && inner.column() > 0)
                .then(|| (inner.line(), inner.column())),
            message: strip_location(&inner.to_string()),
        }
    })?;
    de.end().map_err(|e| JsonError {
        path: String::new(),
        line_column: Some((e.line(), e.column())),
        message: "trailing data after the JSON value: a file holds exactly one document"
            .to_string(),
    })?;
    Ok(value)
}

/// Why a document cannot be written as JSON.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct WriteError {
    /// The JSON path of the offending value.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

/// Pretty JSON text of `value`, refusing non-finite numbers (which JSON cannot hold and
/// serde_json would write as `null`): the error names the field.
///
/// # Example
/// ```
/// #[derive(serde::Serialize)]
/// struct R { values: Vec<f64> }
/// assert!(tprf::io::json::to_json(&R { values: vec![0.5] }).is_ok());
/// let e = tprf::io::json::to_json(&R { values: vec![0.5, f64::INFINITY] }).unwrap_err();
/// assert_eq!(e.path, "values[1]");
/// // Tuples are checked element by element too.
/// let e = tprf::io::json::to_json(&(1.0, f64::NAN)).unwrap_err();
/// assert_eq!(e.path, "[1]"); // the second element
/// ```
pub fn to_json<T: Serialize + ?Sized>(value: &T) -> Result<String, WriteError> {
    serde_path_to_error::serialize(value, FiniteCheck).map_err(|e| WriteError {
        path: e.path().to_string(),
        message: e.into_inner().0,
    })?;
    serde_json::to_string_pretty(value).map_err(|e| WriteError {
        path: String::new(),
        message: e.to_string(),
    })
}

/// A serializer that writes nothing and fails on the first non-finite float.
struct FiniteCheck;

#[derive(Debug)]
struct NotFinite(String);

impl fmt::Display for NotFinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NotFinite {}

impl ser::Error for NotFinite {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        NotFinite(msg.to_string())
    }
}

fn check_float(v: f64) -> Result<(), NotFinite> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(NotFinite(format!(
            "{v} is not a finite number, which JSON cannot hold; the input that produced it is out of range"
        )))
    }
}

macro_rules! ok_scalars {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, _: $t) -> Result<(), NotFinite> { Ok(()) })*
    };
}

impl ser::Serializer for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    ok_scalars!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_char: char,
        serialize_str: &str, serialize_bytes: &[u8]);

    fn serialize_f32(self, v: f32) -> Result<(), NotFinite> {
        check_float(v as f64)
    }
    fn serialize_f64(self, v: f64) -> Result<(), NotFinite> {
        check_float(v)
    }
    fn serialize_none(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), NotFinite> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        v.serialize(self)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self, NotFinite> {
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, NotFinite> {
        Ok(self)
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, NotFinite> {
        Ok(self)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, NotFinite> {
        Ok(self)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self, NotFinite> {
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, NotFinite> {
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, NotFinite> {
        Ok(self)
    }
}

/// The sequence-like compounds: each element is checked in turn.
macro_rules! check_elements {
    ($($trait:ident :: $method:ident),*) => {$(
        impl ser::$trait for FiniteCheck {
            type Ok = ();
            type Error = NotFinite;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
                v.serialize(FiniteCheck)
            }
            fn end(self) -> Result<(), NotFinite> {
                Ok(())
            }
        }
    )*};
}

check_elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

impl ser::SerializeMap for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), NotFinite> {
        k.serialize(FiniteCheck)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        v.serialize(FiniteCheck)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeStruct for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        _: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        v.serialize(FiniteCheck)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        _: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        v.serialize(FiniteCheck)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Strict structure: objects only where a struct is expected.

/// A deserializer wrapper under which a struct is read only from a JSON object (serde's
/// derive also accepts a positional array, `[0.5, 1, 1]` for an emitter, which silently
/// depends on the field order), at every depth. It also words "expected struct Emitter" as
/// "expected a JSON object".
struct Strict<D>(D);

struct StrictVisitor<V>(V);

struct StrictSeed<S>(S);

impl<'de, S: serde::de::DeserializeSeed<'de>> serde::de::DeserializeSeed<'de> for StrictSeed<S> {
    type Value = S::Value;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<S::Value, D::Error> {
        self.0.deserialize(Strict(d))
    }
}

macro_rules! forward_strict {
    ($($method:ident),*) => {
        $(fn $method<V: serde::de::Visitor<'de>>(self, v: V) -> Result<V::Value, D::Error> {
            self.0.$method(StrictVisitor(v))
        })*
    };
}

impl<'de, D: serde::Deserializer<'de>> serde::Deserializer<'de> for Strict<D> {
    type Error = D::Error;
    forward_strict!(
        deserialize_any,
        deserialize_bool,
        deserialize_i8,
        deserialize_i16,
        deserialize_i32,
        deserialize_i64,
        deserialize_i128,
        deserialize_u8,
        deserialize_u16,
        deserialize_u32,
        deserialize_u64,
        deserialize_u128,
        deserialize_f32,
        deserialize_f64,
        deserialize_char,
        deserialize_str,
        deserialize_string,
        deserialize_bytes,
        deserialize_byte_buf,
        deserialize_option,
        deserialize_unit,
        deserialize_seq,
        deserialize_map,
        deserialize_identifier,
        deserialize_ignored_any
    );

    fn deserialize_unit_struct<V: serde::de::Visitor<'de>>(
        self,
        name: &'static str,
        v: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_unit_struct(name, StrictVisitor(v))
    }
    fn deserialize_newtype_struct<V: serde::de::Visitor<'de>>(
        self,
        name: &'static str,
        v: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_newtype_struct(name, StrictVisitor(v))
    }
    fn deserialize_tuple<V: serde::de::Visitor<'de>>(
        self,
        len: usize,
        v: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_tuple(len, StrictVisitor(v))
    }
    fn deserialize_tuple_struct<V: serde::de::Visitor<'de>>(
        self,
        name: &'static str,
        len: usize,
        v: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_tuple_struct(name, len, StrictVisitor(v))
    }
    fn deserialize_struct<V: serde::de::Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, D::Error> {
        // A map, never a sequence.
        self.0.deserialize_map(StrictVisitor(v))
    }
    fn deserialize_enum<V: serde::de::Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_enum(name, variants, StrictVisitor(v))
    }
    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

macro_rules! forward_visit {
    ($($method:ident: $t:ty),*) => {
        $(fn $method<E: serde::de::Error>(self, v: $t) -> Result<V::Value, E> {
            self.0.$method(v)
        })*
    };
}

impl<'de, V: serde::de::Visitor<'de>> serde::de::Visitor<'de> for StrictVisitor<V> {
    type Value = V::Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let inner = format!("{}", Expecting(&self.0));
        match inner.strip_prefix("struct ") {
            Some(_) => f.write_str("a JSON object"),
            None => f.write_str(&inner),
        }
    }
    forward_visit!(visit_bool: bool, visit_i8: i8, visit_i16: i16, visit_i32: i32,
        visit_i64: i64, visit_i128: i128, visit_u8: u8, visit_u16: u16, visit_u32: u32,
        visit_u64: u64, visit_u128: u128, visit_f32: f32, visit_f64: f64, visit_char: char,
        visit_str: &str, visit_borrowed_str: &'de str, visit_string: String,
        visit_bytes: &[u8], visit_borrowed_bytes: &'de [u8], visit_byte_buf: Vec<u8>);
    fn visit_none<E: serde::de::Error>(self) -> Result<V::Value, E> {
        self.0.visit_none()
    }
    fn visit_unit<E: serde::de::Error>(self) -> Result<V::Value, E> {
        self.0.visit_unit()
    }
    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
        self.0.visit_some(Strict(d))
    }
    fn visit_newtype_struct<D: serde::Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
        self.0.visit_newtype_struct(Strict(d))
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
        self.0.visit_seq(StrictAccess(seq))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        self.0.visit_map(StrictAccess(map))
    }
    fn visit_enum<A: serde::de::EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
        self.0.visit_enum(StrictAccess(data))
    }
}

/// A visitor's `expecting` text, through `Display`.
struct Expecting<'a, V>(&'a V);

impl<'de, V: serde::de::Visitor<'de>> fmt::Display for Expecting<'_, V> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.0.expecting(f)
    }
}

struct StrictAccess<A>(A);

impl<'de, A: serde::de::SeqAccess<'de>> serde::de::SeqAccess<'de> for StrictAccess<A> {
    type Error = A::Error;
    fn next_element_seed<T: serde::de::DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, A::Error> {
        self.0.next_element_seed(StrictSeed(seed))
    }
    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

impl<'de, A: serde::de::MapAccess<'de>> serde::de::MapAccess<'de> for StrictAccess<A> {
    type Error = A::Error;
    fn next_key_seed<K: serde::de::DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        self.0.next_key_seed(StrictSeed(seed))
    }
    fn next_value_seed<T: serde::de::DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<T::Value, A::Error> {
        self.0.next_value_seed(StrictSeed(seed))
    }
    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

impl<'de, A: serde::de::EnumAccess<'de>> serde::de::EnumAccess<'de> for StrictAccess<A> {
    type Error = A::Error;
    type Variant = StrictAccess<A::Variant>;
    fn variant_seed<T: serde::de::DeserializeSeed<'de>>(
        self,
        seed: T,
    ) -> Result<(T::Value, Self::Variant), A::Error> {
        self.0
            .variant_seed(StrictSeed(seed))
            .map(|(v, rest)| (v, StrictAccess(rest)))
    }
}

impl<'de, A: serde::de::VariantAccess<'de>> serde::de::VariantAccess<'de> for StrictAccess<A> {
    type Error = A::Error;
    fn unit_variant(self) -> Result<(), A::Error> {
        self.0.unit_variant()
    }
    fn newtype_variant_seed<T: serde::de::DeserializeSeed<'de>>(
        self,
        seed: T,
    ) -> Result<T::Value, A::Error> {
        self.0.newtype_variant_seed(StrictSeed(seed))
    }
    fn tuple_variant<V: serde::de::Visitor<'de>>(
        self,
        len: usize,
        v: V,
    ) -> Result<V::Value, A::Error> {
        self.0.tuple_variant(len, StrictVisitor(v))
    }
    fn struct_variant<V: serde::de::Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, A::Error> {
        self.0.struct_variant(fields, StrictVisitor(v))
    }
}
