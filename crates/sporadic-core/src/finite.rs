//! The answers' contract on numbers: every number a report carries is finite. JSON has no NaN
//! or ∞, and serde_json writes them as `null` without a word, indistinguishable from an
//! absent value. Undefined statistics are omitted (optional keys), diverging runs end their
//! arrays at `diverged_at`; what is left is checked here, by walking a report's serialization,
//! before the CLI prints it and before the worker sends it.

use serde::ser::{self, Serialize};

/// The path of the first non-finite number in `value`'s serialization (e.g.
/// `observer.mean_e_p[12][0]`), or None when every number is finite.
pub fn first_non_finite<T: Serialize + ?Sized>(value: &T) -> Option<String> {
    let mut walker = Walker {
        path: Vec::new(),
        found: None,
    };
    // The walker's only error is the finding itself.
    let _ = value.serialize(&mut walker);
    walker.found
}

struct Walker {
    path: Vec<Part>,
    found: Option<String>,
}

/// One step of the path to a number: kept as is while walking (a report has hundreds of
/// thousands of numbers; formatting every array index took 2 % of a large `simulate`), and
/// written out only for a finding.
enum Part {
    Index(usize),
    Name(&'static str),
    Key(String),
}

/// Stops the walk at the first finding.
#[derive(Debug)]
struct Found;

impl std::fmt::Display for Found {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("non-finite number")
    }
}

impl std::error::Error for Found {}

impl ser::Error for Found {
    fn custom<M: std::fmt::Display>(_: M) -> Self {
        Found
    }
}

impl Walker {
    fn number(&mut self, v: f64) -> Result<(), Found> {
        if v.is_finite() {
            Ok(())
        } else {
            let mut path = String::new();
            for part in &self.path {
                let name = match part {
                    Part::Index(i) => {
                        path.push_str(&format!("[{i}]"));
                        continue;
                    }
                    Part::Name(name) => name,
                    Part::Key(key) => key.as_str(),
                };
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(name);
            }
            self.found = Some(if path.is_empty() { ".".into() } else { path });
            Err(Found)
        }
    }

    fn nested<T: Serialize + ?Sized>(&mut self, part: Part, value: &T) -> Result<(), Found> {
        self.path.push(part);
        let r = value.serialize(&mut *self);
        self.path.pop();
        r
    }
}

/// Serializes sequences, maps and structs by walking their elements.
struct Compound<'a> {
    walker: &'a mut Walker,
    index: usize,
    key: Option<String>,
}

impl<'a> ser::Serializer for &'a mut Walker {
    type Ok = ();
    type Error = Found;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_bool(self, _: bool) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> Result<(), Found> {
        self.number(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), Found> {
        self.number(v)
    }
    fn serialize_char(self, _: char) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_none(self) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), Found> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        self.nested(Part::Name(variant), value)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, Found> {
        Ok(self.compound())
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, Found> {
        Ok(self.compound())
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Found> {
        Ok(self.compound())
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Found> {
        Ok(self.compound())
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, Found> {
        Ok(self.compound())
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Found> {
        Ok(self.compound())
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Found> {
        Ok(self.compound())
    }
}

impl<'a> Walker {
    fn compound(&'a mut self) -> Compound<'a> {
        Compound {
            walker: self,
            index: 0,
            key: None,
        }
    }
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        let part = Part::Index(self.index);
        self.index += 1;
        self.walker.nested(part, value)
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), Found> {
        let text = serde_json::to_value(key)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string));
        // Map keys are recorded (as text when they are strings) to name the path.
        self.key = text;
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        let part = Part::Key(self.key.take().unwrap_or_else(|| "?".into()));
        self.walker.nested(part, value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        self.walker.nested(Part::Name(key), value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        self.walker.nested(Part::Name(key), value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Inner {
        values: Vec<Vec<f64>>,
        label: String,
    }

    #[derive(serde::Serialize)]
    struct Outer {
        rate: f64,
        maybe: Option<f64>,
        inner: Inner,
        #[serde(flatten)]
        flat: Inner,
    }

    #[test]
    fn the_path_of_the_first_non_finite_number_is_named() {
        let ok = Outer {
            rate: 1.0,
            maybe: None,
            inner: Inner {
                values: vec![vec![1.0, 2.0]],
                label: "x".into(),
            },
            flat: Inner {
                values: vec![],
                label: "y".into(),
            },
        };
        assert_eq!(first_non_finite(&ok), None);
        let bad = Outer {
            inner: Inner {
                values: vec![vec![1.0], vec![3.0, f64::NAN]],
                label: "x".into(),
            },
            ..ok
        };
        assert_eq!(
            first_non_finite(&bad).as_deref(),
            Some("inner.values[1][1]")
        );
        let flat = Outer {
            rate: 2.0,
            maybe: Some(f64::INFINITY),
            inner: Inner {
                values: vec![],
                label: String::new(),
            },
            flat: Inner {
                values: vec![],
                label: String::new(),
            },
        };
        assert_eq!(first_non_finite(&flat).as_deref(), Some("maybe"));
    }
}
