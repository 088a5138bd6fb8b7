//! Typing the keys of a `[[propulsors]]` entry as written by the structs of its kind, with
//! errors that say under which key they arose ([`super::config`], "Reading an entry").
//!
//! A [`serde::Deserializer`] over the TOML values kept from the file: every error carries
//! the keys and array indices it passed on its way out, and an unknown or a missing key
//! stays apart from the other errors, so that the caller can say which kind it belongs to.
//! [`keys_of`] reads a struct's keys from its derived `Deserialize`, so the lists of keys
//! come from the types and no copy of them is kept.
//!
//! Owns nothing but this machinery. May use: `serde`, the `toml` value tree and the TOML
//! key syntax of [`crate::config`]; nothing above physics.

use crate::config::join_key;
use serde::de::value::MapAccessDeserializer;
use serde::de::{
    self, DeserializeOwned, DeserializeSeed, Expected, IntoDeserializer, MapAccess, SeqAccess,
    Unexpected, Visitor,
};
use std::fmt;
use toml::Value;

/// Why written keys do not fit their struct, and where.
#[derive(Debug)]
pub(super) struct KeyError {
    /// The keys and indices from the error out to the entry, innermost first.
    steps: Vec<Step>,
    pub(super) what: What,
}

/// One key or array index on the way from an error out to the entry.
#[derive(Debug)]
enum Step {
    Key(String),
    Index(usize),
}

#[derive(Debug)]
pub(super) enum What {
    /// A key the struct does not have, with the keys it has.
    Unknown {
        key: String,
        expected: &'static [&'static str],
    },
    /// A key the struct requires and the table lacks.
    Missing(&'static str),
    /// Anything else (a wrong type, length or value), in serde's words.
    Invalid(String),
}

impl KeyError {
    fn under(mut self, step: Step) -> KeyError {
        self.steps.push(step);
        self
    }

    /// Whether the error is in the entry's own table rather than in one of its values.
    pub(super) fn at_top(&self) -> bool {
        self.steps.is_empty()
    }

    /// The key path of the error below `prefix`: the value for [`What::Invalid`], the
    /// table for [`What::Unknown`] and [`What::Missing`] (whose key is theirs).
    pub(super) fn path(&self, prefix: &str) -> String {
        self.steps
            .iter()
            .rev()
            .fold(prefix.to_string(), |path, step| match step {
                Step::Key(key) => join_key(&path, key),
                Step::Index(i) => format!("{path}[{i}]"),
            })
    }
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.what {
            What::Unknown { key, expected } => {
                write!(
                    f,
                    "{}",
                    <de::value::Error as de::Error>::unknown_field(key, expected)
                )
            }
            What::Missing(key) => write!(f, "missing field `{key}`"),
            What::Invalid(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for KeyError {}

impl de::Error for KeyError {
    fn custom<T: fmt::Display>(message: T) -> KeyError {
        KeyError {
            steps: Vec::new(),
            what: What::Invalid(message.to_string()),
        }
    }

    fn unknown_field(key: &str, expected: &'static [&'static str]) -> KeyError {
        KeyError {
            steps: Vec::new(),
            what: What::Unknown {
                key: key.to_string(),
                expected,
            },
        }
    }

    fn missing_field(key: &'static str) -> KeyError {
        KeyError {
            steps: Vec::new(),
            what: What::Missing(key),
        }
    }
}

/// `T` from the keys and values `entries` of a table, in their order.
pub(super) fn typed<'a, T: DeserializeOwned>(
    entries: impl Iterator<Item = (&'a str, &'a Value)>,
) -> Result<T, KeyError> {
    T::deserialize(MapAccessDeserializer::new(Entries {
        entries,
        value: None,
    }))
}

/// One written value.
struct Written<'a>(&'a Value);

impl<'de> de::Deserializer<'de> for Written<'_> {
    type Error = KeyError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, KeyError> {
        match self.0 {
            Value::String(s) => visitor.visit_str(s),
            Value::Integer(i) => visitor.visit_i64(*i),
            Value::Float(x) => visitor.visit_f64(*x),
            Value::Boolean(b) => visitor.visit_bool(*b),
            Value::Datetime(_) => Err(de::Error::invalid_type(
                Unexpected::Other("datetime"),
                &visitor,
            )),
            // Elements beyond those the type reads are ignored, as the `toml` deserializer
            // ignores them in the rest of the file.
            Value::Array(items) => visitor.visit_seq(Items(items.iter().enumerate())),
            Value::Table(table) => visitor.visit_map(Entries {
                entries: table.iter().map(|(k, v)| (k.as_str(), v)),
                value: None,
            }),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, KeyError> {
        visitor.visit_some(self)
    }

    /// A unit variant from its name.
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, KeyError> {
        let unexpected = match self.0 {
            Value::String(s) => return visitor.visit_enum(s.as_str().into_deserializer()),
            Value::Integer(i) => Unexpected::Signed(*i),
            Value::Float(x) => Unexpected::Float(*x),
            Value::Boolean(b) => Unexpected::Bool(*b),
            Value::Datetime(_) => Unexpected::Other("datetime"),
            Value::Array(_) => Unexpected::Seq,
            Value::Table(_) => Unexpected::Map,
        };
        Err(de::Error::invalid_type(unexpected, &OneOf(variants)))
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, KeyError> {
        visitor.visit_newtype_struct(self)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct seq tuple tuple_struct map struct identifier ignored_any
    }
}

/// The names of an enum's variants, as serde lists them.
struct OneOf(&'static [&'static str]);

impl Expected for OneOf {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            [a, b] => write!(f, "`{a}` or `{b}`"),
            names => {
                let names: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
                write!(f, "one of {}", names.join(", "))
            }
        }
    }
}

/// The elements of a written array, each error under its index.
struct Items<'a>(std::iter::Enumerate<std::slice::Iter<'a, Value>>);

impl<'de> SeqAccess<'de> for Items<'_> {
    type Error = KeyError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, KeyError> {
        match self.0.next() {
            Some((i, value)) => seed
                .deserialize(Written(value))
                .map(Some)
                .map_err(|e| e.under(Step::Index(i))),
            None => Ok(None),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

/// The keys and values of a written table, each value's error under its key.
struct Entries<'a, I> {
    entries: I,
    value: Option<(&'a str, &'a Value)>,
}

impl<'de, 'a, I: Iterator<Item = (&'a str, &'a Value)>> MapAccess<'de> for Entries<'a, I> {
    type Error = KeyError;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, KeyError> {
        match self.entries.next() {
            Some((key, value)) => {
                self.value = Some((key, value));
                seed.deserialize(key.into_deserializer()).map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, KeyError> {
        let (key, value) = self
            .value
            .take()
            .ok_or_else(|| de::Error::custom("a value asked for before its key"))?;
        seed.deserialize(Written(value))
            .map_err(|e| e.under(Step::Key(key.to_string())))
    }
}

/// The keys of struct `T`, as its derived `Deserialize` names them: serde hands them to
/// `deserialize_struct`, where this deserializer catches them before anything is read.
/// Empty for a type that is not a plain struct.
pub(super) fn keys_of<T: DeserializeOwned>() -> &'static [&'static str] {
    match T::deserialize(KeyNames) {
        Err(Caught(keys)) => keys,
        Ok(_) => &[],
    }
}

/// The deserializer of [`keys_of`], which reads nothing.
struct KeyNames;

/// Its "error": the keys it was handed.
#[derive(Debug)]
struct Caught(&'static [&'static str]);

impl fmt::Display for Caught {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the keys {:?}", self.0)
    }
}

impl std::error::Error for Caught {}

impl de::Error for Caught {
    fn custom<T: fmt::Display>(_: T) -> Caught {
        Caught(&[])
    }
}

impl<'de> de::Deserializer<'de> for KeyNames {
    type Error = Caught;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Caught> {
        Err(Caught(&[]))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        keys: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Caught> {
        Err(Caught(keys))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
        ignored_any
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        j: Vec<f64>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        a: [f64; 2],
        #[serde(default)]
        b: Option<Inner>,
    }

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    fn outer(text: &str) -> Result<Outer, KeyError> {
        let t = table(text);
        typed(t.iter().map(|(k, v)| (k.as_str(), v)))
    }

    #[test]
    fn keys_come_from_the_struct() {
        assert_eq!(keys_of::<Outer>(), ["a", "b"]);
        assert!(keys_of::<f64>().is_empty());
    }

    #[test]
    fn values_are_typed_as_the_toml_deserializer_types_them() {
        let o = outer("a = [1, -0.0]\nb = { j = [2.5] }").unwrap();
        assert_eq!(o.a[0].to_bits(), 1.0f64.to_bits());
        assert_eq!(o.a[1].to_bits(), (-0.0f64).to_bits());
        assert_eq!(o.b, Some(Inner { j: vec![2.5] }));
    }

    #[test]
    fn errors_carry_their_key_path() {
        let e = outer("a = [1.0, \"x\"]").unwrap_err();
        assert_eq!(e.path("p[0]"), "p[0].a[1]");
        assert!(
            matches!(&e.what, What::Invalid(m) if m.contains("expected f64")),
            "{e}"
        );

        let e = outer("a = [1.0]").unwrap_err();
        assert_eq!(e.path("p"), "p.a");
        assert_eq!(
            e.to_string(),
            "invalid length 1, expected an array of length 2"
        );
        // Extra elements are ignored, as the `toml` deserializer ignores them.
        assert_eq!(outer("a = [1.0, 2.0, 3.0]").unwrap().a, [1.0, 2.0]);

        let e = outer("a = [1.0, 2.0]\nb = { jj = [] }").unwrap_err();
        assert_eq!(e.path("p"), "p.b");
        assert!(matches!(&e.what, What::Unknown { key, .. } if key == "jj"));
        assert!(!e.at_top());

        let e = outer("a = [1.0, 2.0]\nc = 1").unwrap_err();
        assert!(e.at_top() && matches!(&e.what, What::Unknown { key, .. } if key == "c"));

        let e = outer("b = { j = [] }").unwrap_err();
        assert!(e.at_top() && matches!(e.what, What::Missing("a")));
        let e = outer("a = [1.0, 2.0]\nb = {}").unwrap_err();
        assert_eq!(e.path("p"), "p.b");
        assert!(matches!(e.what, What::Missing("j")));
    }
}
