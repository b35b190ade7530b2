//! Integers as glTF writes them. JSON has one number type, so an index or a count may be
//! written `1.0`; the specification only asks that the value be an integer. These readers
//! accept any integral value in range and refuse fractions, negatives and overflow.

use std::fmt;

use serde::de::{self, Deserializer, Visitor};

struct UintVisitor(u64);

impl Visitor<'_> for UintVisitor {
    type Value = u64;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a non-negative integer not above {}", self.0)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<u64, E> {
        if v <= self.0 {
            Ok(v)
        } else {
            Err(E::invalid_value(de::Unexpected::Unsigned(v), &self))
        }
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<u64, E> {
        u64::try_from(v)
            .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            .and_then(|v| self.visit_u64(v))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<u64, E> {
        // 2^64 itself is not representable; anything below it that is integral fits.
        if v.fract() == 0.0 && (0.0..18_446_744_073_709_551_616.0).contains(&v) {
            self.visit_u64(v as u64)
        } else {
            Err(E::invalid_value(de::Unexpected::Float(v), &self))
        }
    }
}

/// Reads an integer in `0..=max`.
pub(crate) fn uint<'de, D: Deserializer<'de>>(d: D, max: u64) -> Result<u64, D::Error> {
    d.deserialize_any(UintVisitor(max))
}

pub(crate) fn u64<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    uint(d, u64::MAX)
}

pub(crate) fn u32<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    uint(d, u32::MAX as u64).map(|v| v as u32)
}

pub(crate) fn opt_u64<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    u64(d).map(Some)
}

pub(crate) fn opt_u32<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    u32(d).map(Some)
}

/// The `f64` with the same shortest decimal form as `x`: an edit that stores 0.1 (an `f32`)
/// writes `0.1`, not `0.10000000149011612`.
pub fn f64_of(x: f32) -> f64 {
    if x.is_finite() {
        x.to_string().parse().unwrap_or(x as f64)
    } else {
        x as f64
    }
}

pub fn f64s<const N: usize>(a: [f32; N]) -> [f64; N] {
    a.map(f64_of)
}

pub fn f32s<const N: usize>(a: [f64; N]) -> [f32; N] {
    a.map(|v| v as f32)
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    #[derive(Deserialize)]
    struct Count {
        #[serde(deserialize_with = "super::u32")]
        count: u32,
    }

    fn count(json: &str) -> Option<u32> {
        serde_json::from_str::<Count>(json).ok().map(|c| c.count)
    }

    #[test]
    fn integral_values_in_any_spelling() {
        assert_eq!(count(r#"{"count": 3}"#), Some(3));
        assert_eq!(count(r#"{"count": 3.0}"#), Some(3));
        assert_eq!(count(r#"{"count": 3e0}"#), Some(3));
        assert_eq!(count(r#"{"count": 4294967295}"#), Some(u32::MAX));
    }

    #[test]
    fn f32_values_keep_their_short_form() {
        assert_eq!(super::f64_of(0.1), 0.1);
        assert_eq!(super::f64_of(0.075), 0.075);
        assert_eq!(super::f64_of(1.0e-7), 1.0e-7);
    }

    #[test]
    fn fractions_negatives_and_overflow_are_refused() {
        assert_eq!(count(r#"{"count": 3.5}"#), None);
        assert_eq!(count(r#"{"count": -1}"#), None);
        assert_eq!(count(r#"{"count": 4294967296}"#), None);
        assert_eq!(count(r#"{"count": "3"}"#), None);
    }
}
