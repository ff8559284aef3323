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

/// Parses one JSON document strictly into `T`: trailing data after the value is an error,
/// and every error names the JSON path and the line and column.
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
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        JsonError {
            path: if path == "." { String::new() } else { path },
            line_column: (inner.line() > 0).then(|| (inner.line(), inner.column())),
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

impl ser::SerializeSeq for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        v.serialize(FiniteCheck)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeTuple for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        v.serialize(FiniteCheck)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        v.serialize(FiniteCheck)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for FiniteCheck {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        v.serialize(FiniteCheck)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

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
