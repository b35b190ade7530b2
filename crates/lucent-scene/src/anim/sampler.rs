//! Keyframe samplers: decoded once (into one buffer per program, see `program`), evaluated
//! at any time without allocating.
//!
//! The glTF rules (specification §3.11): times before the first key hold the first value,
//! times after the last hold the last; STEP holds the previous key; LINEAR interpolates
//! (rotations by spherical linear interpolation along the shortest arc); CUBICSPLINE stores
//! in-tangent, value, out-tangent per key and scales the tangents by the key interval.

use glam::Quat;

use crate::doc::Interpolation;

/// How the values of a sampler are combined between two keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Blend {
    /// Component by component.
    Plain,
    /// Unit quaternions `[x, y, z, w]`: LINEAR slerps, CUBICSPLINE is normalized after.
    Rotation,
    /// Discrete values (booleans): always STEP, whatever the sampler says, because the
    /// animation pointer specification allows nothing else for them.
    Discrete,
}

/// A decoded sampler: key times and `width` floats per output element, borrowed from the
/// buffer that holds them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampler<'a> {
    pub times: &'a [f32],
    /// Per key: `width` values, or for CUBICSPLINE `3 * width` (in-tangent, value, out-tangent).
    pub values: &'a [f32],
    pub width: usize,
    pub interpolation: Interpolation,
    pub blend: Blend,
}

impl<'a> Sampler<'a> {
    /// Checks that `values` holds exactly one element of `width` floats (three for
    /// CUBICSPLINE) per key; `None` when it does not, or when there is no key.
    pub fn new(
        times: &'a [f32],
        values: &'a [f32],
        width: usize,
        interpolation: Interpolation,
        blend: Blend,
    ) -> Option<Sampler<'a>> {
        let per_key = width
            * if interpolation == Interpolation::Cubicspline {
                3
            } else {
                1
            };
        if times.is_empty() || width == 0 || values.len() != times.len() * per_key {
            return None;
        }
        Some(Sampler {
            times,
            values,
            width,
            interpolation,
            blend,
        })
    }

    /// The value element of key `k`.
    fn value(&self, k: usize) -> &'a [f32] {
        let w = self.width;
        match self.interpolation {
            Interpolation::Cubicspline => &self.values[(3 * k + 1) * w..(3 * k + 2) * w],
            _ => &self.values[k * w..(k + 1) * w],
        }
    }

    /// Writes the value at time `t` into `out` (`width` floats).
    pub fn eval(&self, t: f32, out: &mut [f32]) {
        let out = &mut out[..self.width];
        let last = self.times.len() - 1;
        // The last key whose time is at or before `t`; none when `t` precedes every key.
        let after = self.times.partition_point(|&k| k <= t);
        if after == 0 {
            out.copy_from_slice(self.value(0));
            return;
        }
        let k = after - 1;
        if k == last {
            out.copy_from_slice(self.value(last));
            return;
        }
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        // Times that are not increasing (an invalid file) never divide by zero here.
        if dt.is_nan() || dt <= 0.0 {
            out.copy_from_slice(self.value(k));
            return;
        }
        let s = ((t - t0) / dt).clamp(0.0, 1.0);
        match (self.blend, self.interpolation) {
            (Blend::Discrete, _) | (_, Interpolation::Step) => {
                out.copy_from_slice(self.value(k));
            }
            (Blend::Rotation, Interpolation::Linear) if self.width == 4 => {
                let a = quat(self.value(k));
                let b = quat(self.value(k + 1));
                out.copy_from_slice(&a.slerp(b, s).to_array());
            }
            (_, Interpolation::Linear) => {
                let (a, b) = (self.value(k), self.value(k + 1));
                for i in 0..self.width {
                    out[i] = a[i] + (b[i] - a[i]) * s;
                }
            }
            (_, Interpolation::Cubicspline) => {
                self.hermite(k, s, dt, out);
                if self.blend == Blend::Rotation && self.width == 4 {
                    let q = quat(out);
                    if q.length_squared() > 0.0 {
                        out.copy_from_slice(&q.normalize().to_array());
                    }
                }
            }
        }
    }

    /// The cubic Hermite spline between keys `k` and `k + 1` at `s` in [0, 1].
    fn hermite(&self, k: usize, s: f32, dt: f32, out: &mut [f32]) {
        let w = self.width;
        let at =
            |key: usize, part: usize| &self.values[(3 * key + part) * w..(3 * key + part + 1) * w];
        let (v0, out_tangent) = (at(k, 1), at(k, 2));
        let (in_tangent, v1) = (at(k + 1, 0), at(k + 1, 1));
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        for i in 0..w {
            out[i] =
                h00 * v0[i] + h10 * dt * out_tangent[i] + h01 * v1[i] + h11 * dt * in_tangent[i];
        }
    }
}

fn quat(v: &[f32]) -> Quat {
    Quat::from_xyzw(v[0], v[1], v[2], v[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampler<'a>(
        times: &'a [f32],
        values: &'a [f32],
        width: usize,
        i: Interpolation,
    ) -> Sampler<'a> {
        Sampler::new(times, values, width, i, Blend::Plain).expect("sampler")
    }

    #[test]
    fn linear_and_step_clamp_outside_the_keys() {
        let s = sampler(
            &[1.0, 2.0, 4.0],
            &[10.0, 20.0, 0.0],
            1,
            Interpolation::Linear,
        );
        let mut out = [0.0];
        for (t, want) in [
            (0.0, 10.0),
            (1.0, 10.0),
            (1.5, 15.0),
            (2.0, 20.0),
            (3.0, 10.0),
            (9.0, 0.0),
        ] {
            s.eval(t, &mut out);
            assert_eq!(out[0], want, "t = {t}");
        }
        let s = sampler(&[1.0, 2.0, 4.0], &[10.0, 20.0, 0.0], 1, Interpolation::Step);
        for (t, want) in [
            (0.5, 10.0),
            (1.99, 10.0),
            (2.0, 20.0),
            (3.9, 20.0),
            (4.0, 0.0),
        ] {
            s.eval(t, &mut out);
            assert_eq!(out[0], want, "t = {t}");
        }
    }

    #[test]
    fn one_key_is_a_constant_and_bad_shapes_are_refused() {
        let s = sampler(&[3.0], &[7.0, 8.0], 2, Interpolation::Linear);
        let mut out = [0.0; 2];
        for t in [-1.0, 3.0, 100.0, f32::NAN] {
            s.eval(t, &mut out);
            assert_eq!(out, [7.0, 8.0]);
        }
        assert!(Sampler::new(&[], &[], 1, Interpolation::Linear, Blend::Plain).is_none());
        assert!(Sampler::new(
            &[0.0, 1.0],
            &[1.0; 3],
            1,
            Interpolation::Linear,
            Blend::Plain
        )
        .is_none());
        assert!(Sampler::new(
            &[0.0, 1.0],
            &[1.0; 2],
            1,
            Interpolation::Cubicspline,
            Blend::Plain
        )
        .is_none());
    }

    #[test]
    fn repeated_times_do_not_divide_by_zero() {
        let s = sampler(&[0.0, 0.0], &[1.0, 2.0], 1, Interpolation::Linear);
        let mut out = [0.0];
        s.eval(0.0, &mut out);
        assert_eq!(out[0], 2.0, "the last key at or before t wins");
        s.eval(-1.0, &mut out);
        assert_eq!(out[0], 1.0);
    }

    #[test]
    fn cubic_tangents_are_scaled_by_the_interval() {
        // Value 0 → 0 over an interval of 2 with out-tangent 1 and in-tangent 0: at s = 0.5,
        // h10 = 0.125, so the value is 0.125 * dt * 1 = 0.25.
        let s = sampler(
            &[0.0, 2.0],
            &[9.0, 0.0, 1.0, 0.0, 0.0, 9.0],
            1,
            Interpolation::Cubicspline,
        );
        let mut out = [0.0];
        s.eval(1.0, &mut out);
        assert!((out[0] - 0.25).abs() < 1e-6, "{}", out[0]);
        s.eval(2.0, &mut out);
        assert_eq!(out[0], 0.0);
        s.eval(-1.0, &mut out);
        assert_eq!(out[0], 0.0, "the in-tangent of key 0 is not its value");
    }

    #[test]
    fn rotations_take_the_shortest_arc() {
        let a = Quat::IDENTITY;
        // The same rotation as 90° about z, written in the far hemisphere.
        let b = -Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let mut v = a.to_array().to_vec();
        v.extend(b.to_array());
        let s = Sampler::new(&[0.0, 1.0], &v, 4, Interpolation::Linear, Blend::Rotation).unwrap();
        let mut out = [0.0; 4];
        s.eval(0.5, &mut out);
        let got = Quat::from_array(out);
        let want = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
        assert!(got.dot(want).abs() > 1.0 - 1e-5, "{got:?}");
    }
}
