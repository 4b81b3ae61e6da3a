//! How the engine's raw output crosses a worker boundary (the browser's pool): arrays of f64
//! as little-endian bytes, one byte string per array, instead of one encoded item per number.
//! The bytes are the numbers' bits, so the round trip is exact (NaN payloads and −0 included),
//! and encoding is a copy: a Monte-Carlo share holds millions of numbers.

use serde::de::{SeqAccess, Visitor};
use serde::ser::SerializeSeq as _;
use serde::{Deserializer, Serializer};

fn to_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn from_bytes<E: serde::de::Error>(bytes: &[u8]) -> Result<Vec<f64>, E> {
    if !bytes.len().is_multiple_of(8) {
        return Err(E::custom(format!(
            "{} bytes are not a whole number of f64",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|c| {
            let mut b = [0u8; 8];
            b.copy_from_slice(c);
            f64::from_le_bytes(b)
        })
        .collect())
}

/// One array of f64 as a byte string.
struct Raw;

impl<'de> Visitor<'de> for Raw {
    type Value = Vec<f64>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("f64 values as little-endian bytes")
    }

    fn visit_bytes<E: serde::de::Error>(self, v: &[u8]) -> Result<Vec<f64>, E> {
        from_bytes(v)
    }

    fn visit_byte_buf<E: serde::de::Error>(self, v: Vec<u8>) -> Result<Vec<f64>, E> {
        from_bytes(&v)
    }
}

/// A `Vec<f64>` read from a byte string.
struct RawArray(Vec<f64>);

impl<'de> serde::Deserialize<'de> for RawArray {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_byte_buf(Raw).map(RawArray)
    }
}

/// `#[serde(with = "wire::arrays")]` for a `Vec<Vec<f64>>`: each inner array as bytes.
pub(crate) mod arrays {
    use super::*;

    pub(crate) fn serialize<S: Serializer>(v: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(v.len()))?;
        for a in v {
            seq.serialize_element(&Bytes(to_bytes(a)))?;
        }
        seq.end()
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        struct Arrays;
        impl<'de> Visitor<'de> for Arrays {
            type Value = Vec<Vec<f64>>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a sequence of byte strings of f64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 16));
                while let Some(RawArray(a)) = seq.next_element()? {
                    out.push(a);
                }
                Ok(out)
            }
        }
        d.deserialize_seq(Arrays)
    }

    /// An array's bytes, serialized as a byte string (not as a sequence of u8).
    struct Bytes(Vec<u8>);

    impl serde::Serialize for Bytes {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_bytes(&self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize, PartialEq, Debug)]
    struct Holder {
        #[serde(with = "super::arrays")]
        arrays: Vec<Vec<f64>>,
    }

    #[test]
    fn arrays_round_trip_bit_for_bit_through_cbor() {
        let h = Holder {
            arrays: vec![
                vec![0.1, -0.0, f64::MIN_POSITIVE, 1e308, f64::INFINITY],
                vec![],
                vec![std::f64::consts::PI; 5],
            ],
        };
        let mut cbor = Vec::new();
        ciborium::into_writer(&h, &mut cbor).expect("encodes");
        // Bytes, not one item per number: 8 bytes a value plus small headers.
        assert!(cbor.len() < 8 * 10 + 20, "{} bytes", cbor.len());
        let back: Holder = ciborium::from_reader(cbor.as_slice()).expect("decodes");
        let bits = |h: &Holder| -> Vec<Vec<u64>> {
            h.arrays
                .iter()
                .map(|a| a.iter().map(|v| v.to_bits()).collect())
                .collect()
        };
        assert_eq!(bits(&back), bits(&h));
        let nan = Holder {
            arrays: vec![vec![f64::from_bits(0x7ff8_0000_0000_1234)]],
        };
        let mut cbor = Vec::new();
        ciborium::into_writer(&nan, &mut cbor).expect("encodes");
        let back: Holder = ciborium::from_reader(cbor.as_slice()).expect("decodes");
        assert_eq!(bits(&back), bits(&nan), "a NaN keeps its payload");
    }

    #[test]
    fn a_byte_string_of_the_wrong_length_is_refused() {
        let mut cbor = Vec::new();
        #[derive(Serialize)]
        struct Bad {
            arrays: Vec<serde_bytes_like::B>,
        }
        mod serde_bytes_like {
            pub struct B(pub Vec<u8>);
            impl serde::Serialize for B {
                fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    s.serialize_bytes(&self.0)
                }
            }
        }
        ciborium::into_writer(
            &Bad {
                arrays: vec![serde_bytes_like::B(vec![1, 2, 3])],
            },
            &mut cbor,
        )
        .expect("encodes");
        let back: Result<Holder, _> = ciborium::from_reader(cbor.as_slice());
        assert!(back.is_err());
    }
}
