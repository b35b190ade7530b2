//! A second, deliberately naive reader of glTF files for tests: the JSON through
//! `serde_json::Value`, the binary chunk or `.bin` files as bytes, accessors decoded by hand.
//! It shares no code with the crate, so tests can check the crate against it.

use std::path::Path;

use serde_json::Value;

pub struct RawGltf {
    pub json: Value,
    pub buffers: Vec<Vec<u8>>,
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize
}

/// Reads a `.glb` (JSON chunk + BIN chunk) or a `.gltf` with external `.bin` files.
pub fn read(path: &Path) -> RawGltf {
    let bytes = std::fs::read(path).unwrap();
    if &bytes[0..4] == b"glTF" {
        let json_len = u32_at(&bytes, 12);
        let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
        let bin_at = 20 + json_len;
        let bin = if bin_at + 8 <= bytes.len() {
            let len = u32_at(&bytes, bin_at);
            bytes[bin_at + 8..bin_at + 8 + len].to_vec()
        } else {
            Vec::new()
        };
        return RawGltf {
            json,
            buffers: vec![bin],
        };
    }
    let json: Value = serde_json::from_slice(&bytes).unwrap();
    let dir = path.parent().unwrap();
    let buffers = json["buffers"]
        .as_array()
        .map(|bs| {
            bs.iter()
                .map(|b| std::fs::read(dir.join(b["uri"].as_str().unwrap())).unwrap())
                .collect()
        })
        .unwrap_or_default();
    RawGltf { json, buffers }
}

impl RawGltf {
    /// An accessor's values as floats (normalized integers mapped as glTF says), with its
    /// component count. Accessors without a buffer view are zeros.
    pub fn floats(&self, accessor: usize) -> (Vec<f32>, usize) {
        let a = &self.json["accessors"][accessor];
        assert!(
            a.get("sparse").is_none(),
            "the naive reader has no sparse support"
        );
        let comps = match a["type"].as_str().unwrap() {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            other => panic!("type {other}"),
        };
        let count = a["count"].as_u64().unwrap() as usize;
        let Some(view) = a.get("bufferView").and_then(Value::as_u64) else {
            return (vec![0.0; count * comps], comps);
        };
        let ct = a["componentType"].as_u64().unwrap();
        let normalized = a["normalized"].as_bool().unwrap_or(false);
        let size = match ct {
            5120 | 5121 => 1,
            5122 | 5123 => 2,
            _ => 4,
        };
        let v = &self.json["bufferViews"][view as usize];
        let data = &self.buffers[v["buffer"].as_u64().unwrap() as usize];
        let start = v["byteOffset"].as_u64().unwrap_or(0) as usize
            + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        let stride = v["byteStride"]
            .as_u64()
            .map_or(comps * size, |s| s as usize);
        let mut out = Vec::with_capacity(count * comps);
        for i in 0..count {
            for c in 0..comps {
                let at = start + i * stride + c * size;
                let b = &data[at..at + size];
                let x = match (ct, normalized) {
                    (5126, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                    (5120, true) => (b[0] as i8 as f32 / 127.0).max(-1.0),
                    (5120, false) => b[0] as i8 as f32,
                    (5121, true) => b[0] as f32 / 255.0,
                    (5121, false) => b[0] as f32,
                    (5122, true) => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
                    (5122, false) => i16::from_le_bytes([b[0], b[1]]) as f32,
                    (5123, true) => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
                    (5123, false) => u16::from_le_bytes([b[0], b[1]]) as f32,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
                };
                out.push(x);
            }
        }
        (out, comps)
    }

    /// A node's authored `[f32; N]` property, or `default`.
    pub fn node_vec<const N: usize>(&self, node: usize, key: &str, default: [f32; N]) -> [f32; N] {
        match self.json["nodes"][node].get(key) {
            Some(Value::Array(a)) => {
                let mut out = [0.0; N];
                for (o, v) in out.iter_mut().zip(a) {
                    *o = v.as_f64().unwrap() as f32;
                }
                out
            }
            _ => default,
        }
    }
}

/// The glTF sampler rules, written out from the specification for tests: `values` holds
/// `width` floats per key (three elements per key for CUBICSPLINE: in-tangent, value,
/// out-tangent). Rotations slerp along the shortest arc (LINEAR) or are normalized
/// (CUBICSPLINE).
pub fn reference_sample(
    times: &[f32],
    values: &[f32],
    width: usize,
    interpolation: &str,
    rotation: bool,
    t: f32,
) -> Vec<f32> {
    let cubic = interpolation == "CUBICSPLINE";
    let value = |k: usize| -> Vec<f32> {
        let at = if cubic {
            (3 * k + 1) * width
        } else {
            k * width
        };
        values[at..at + width].to_vec()
    };
    let n = times.len();
    if n == 1 || t <= times[0] {
        return value(0);
    }
    if t >= times[n - 1] {
        return value(n - 1);
    }
    let mut k = 0;
    while times[k + 1] <= t {
        k += 1;
    }
    let dt = times[k + 1] - times[k];
    let s = (t - times[k]) / dt;
    match interpolation {
        "STEP" => value(k),
        "LINEAR" if rotation => slerp(&value(k), &value(k + 1), s),
        "LINEAR" => value(k)
            .iter()
            .zip(value(k + 1))
            .map(|(a, b)| a * (1.0 - s) + b * s)
            .collect(),
        _ => {
            let part =
                |key: usize, p: usize| &values[(3 * key + p) * width..(3 * key + p + 1) * width];
            let (v0, b0, a1, v1) = (part(k, 1), part(k, 2), part(k + 1, 0), part(k + 1, 1));
            let (s2, s3) = (s * s, s * s * s);
            let mut out: Vec<f32> = (0..width)
                .map(|i| {
                    (2.0 * s3 - 3.0 * s2 + 1.0) * v0[i]
                        + dt * (s3 - 2.0 * s2 + s) * b0[i]
                        + (-2.0 * s3 + 3.0 * s2) * v1[i]
                        + dt * (s3 - s2) * a1[i]
                })
                .collect();
            if rotation {
                let len = out.iter().map(|x| x * x).sum::<f32>().sqrt();
                out.iter_mut().for_each(|x| *x /= len);
            }
            out
        }
    }
}

/// Spherical linear interpolation of unit quaternions along the shorter arc.
fn slerp(a: &[f32], b: &[f32], s: f32) -> Vec<f32> {
    let mut d: f32 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let sign = if d < 0.0 { -1.0 } else { 1.0 };
    d *= sign;
    let (wa, wb) = if d > 0.9999 {
        (1.0 - s, s)
    } else {
        let theta = d.acos();
        (
            ((1.0 - s) * theta).sin() / theta.sin(),
            (s * theta).sin() / theta.sin(),
        )
    };
    let mut out: Vec<f32> = a
        .iter()
        .zip(b)
        .map(|(x, y)| wa * x + wb * sign * y)
        .collect();
    let len = out.iter().map(|x| x * x).sum::<f32>().sqrt();
    out.iter_mut().for_each(|x| *x /= len);
    out
}
