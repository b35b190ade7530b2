//! The directional albedo of `KHR_materials_sheen`'s lobe, tabulated once for both renderers.
//!
//! The sheen BRDF is the Charlie distribution (Estevez and Kulla 2017) with Neubelt and
//! Pettineo's visibility, `f = sheenColor * D(h) / (4 (n.l + n.v - n.l n.v))`. The layer below
//! the sheen is scaled by `1 - max(sheenColor) * E(n.v)` (and by the same at n.l, whichever is
//! smaller), where `E` is that BRDF's directional albedo for a white sheen colour. Near grazing
//! views of smooth sheen `E` exceeds 1 (the visibility term is an approximation), so the
//! shaders also divide the lobe by `max(E, 1)`. `E` has no closed form, so it is integrated here numerically and read by the shaders' `lucent_sheen_albedo`
//! (`shaders/material_model.glsl`) from the scene table's `sheenAlbedo` address.

use std::f64::consts::PI;
use std::sync::OnceLock;

/// Entries per axis: `E[r][c]` at n.v = c / (N - 1) and sheen roughness r / (N - 1).
pub const SHEEN_ALBEDO_SIZE: usize = 32;

/// The lowest sheen roughness the renderers use: the Charlie distribution narrows to a
/// singular one at 0 (the shaders clamp to the same value).
pub const MIN_SHEEN_ROUGHNESS: f64 = 0.07;

/// The Charlie distribution for alpha = roughness², at the half vector's cosine to n.
pub fn charlie_d(alpha: f64, cos_h: f64) -> f64 {
    let inv = 1.0 / alpha;
    let sin2 = (1.0 - cos_h * cos_h).max(0.0);
    (2.0 + inv) * sin2.powf(0.5 * inv) / (2.0 * PI)
}

/// Neubelt and Pettineo's sheen visibility, `1 / (4 (n.l + n.v - n.l n.v))`.
pub fn neubelt_v(cos_l: f64, cos_v: f64) -> f64 {
    1.0 / (4.0 * (cos_l + cos_v - cos_l * cos_v)).max(1e-12)
}

/// `E(n.v, roughness) = ∫ D V (n.l) dω_l`, integrated over the half vector (where the
/// distribution is peaked) with `dω_l = 4 (v.h) dω_h`.
pub fn sheen_albedo(cos_v: f64, roughness: f64) -> f64 {
    let r = roughness.clamp(MIN_SHEEN_ROUGHNESS, 1.0);
    let alpha = r * r;
    let cos_v = cos_v.clamp(1e-4, 1.0);
    let v = [(1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v];
    const THETA_STEPS: usize = 192;
    const PHI_STEPS: usize = 96;
    let d_theta = 0.5 * PI / THETA_STEPS as f64;
    // The integrand is symmetric in φ around v's plane: integrate [0, π] and double it.
    let d_phi = PI / PHI_STEPS as f64;
    let mut sum = 0.0;
    for i in 0..THETA_STEPS {
        let theta = (i as f64 + 0.5) * d_theta;
        let (sin_t, cos_t) = theta.sin_cos();
        let d = charlie_d(alpha, cos_t);
        for j in 0..PHI_STEPS {
            let phi = (j as f64 + 0.5) * d_phi;
            let h = [sin_t * phi.cos(), sin_t * phi.sin(), cos_t];
            let vh = v[0] * h[0] + v[2] * h[2];
            if vh <= 0.0 {
                continue;
            }
            let cos_l = 2.0 * vh * h[2] - v[2];
            if cos_l <= 0.0 {
                continue;
            }
            sum += d * neubelt_v(cos_l, cos_v) * cos_l * 4.0 * vh * sin_t;
        }
    }
    2.0 * sum * d_theta * d_phi
}

/// The table, row-major by roughness (`SHEEN_ALBEDO_SIZE²` floats), computed once.
pub fn sheen_albedo_table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let n = SHEEN_ALBEDO_SIZE;
        let at = |k: usize| k as f64 / (n - 1) as f64;
        (0..n * n)
            .map(|k| sheen_albedo(at(k % n), at(k / n)) as f32)
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shaders declare the table's size and the roughness floor themselves (GLSL cannot
    /// read Rust); the two declarations must say the same.
    #[test]
    fn the_shared_model_declares_the_same_table() {
        let glsl = include_str!("../shaders/material_model.glsl");
        let value = |name: &str| -> f64 {
            let line = glsl
                .lines()
                .find(|l| l.contains(&format!(" {name} = ")))
                .unwrap_or_else(|| panic!("material_model.glsl declares {name}"));
            let v = line.split('=').nth(1).expect("a value").trim();
            v.trim_end_matches(|c| c != ';')
                .trim_end_matches(';')
                .trim()
                .parse()
                .unwrap_or_else(|e| panic!("{name}: {v:?}: {e}"))
        };
        assert_eq!(value("LUCENT_SHEEN_ALBEDO_SIZE"), SHEEN_ALBEDO_SIZE as f64);
        assert_eq!(value("LUCENT_MIN_SHEEN_ROUGHNESS"), MIN_SHEEN_ROUGHNESS);
    }

    /// The distribution is normalised: ∫ D (n.h) dω_h = 1 (a check of `charlie_d` that does not
    /// go through the albedo integral).
    #[test]
    fn charlie_distribution_is_normalised() {
        for r in [0.1, 0.3, 0.6, 1.0] {
            let alpha: f64 = r * r;
            let steps = 20_000;
            let dt = 0.5 * PI / steps as f64;
            let integral: f64 = (0..steps)
                .map(|i| {
                    let t = (i as f64 + 0.5) * dt;
                    charlie_d(alpha, t.cos()) * t.cos() * t.sin() * 2.0 * PI * dt
                })
                .sum();
            assert!((integral - 1.0).abs() < 1e-3, "roughness {r}: {integral}");
        }
    }

    #[test]
    fn albedo_is_a_fraction_that_grows_with_roughness_and_at_grazing_views() {
        let t = sheen_albedo_table();
        let n = SHEEN_ALBEDO_SIZE;
        assert_eq!(t.len(), n * n);
        assert!(t.iter().all(|&e| e.is_finite() && e >= 0.0), "{t:?}");
        // Neubelt's visibility overshoots near grazing for smooth sheen (the shaders divide the
        // lobe by E there); away from it the lobe reflects less than it receives.
        for (k, &e) in t.iter().enumerate() {
            if k % n >= n / 4 {
                assert!(e < 1.0, "entry {k}: {e}");
            }
        }
        // Rougher sheen reflects more at normal incidence; any sheen reflects most at grazing.
        assert!(t[(n - 1) * n + n - 1] > t[5 * n + n - 1]);
        for row in 0..n {
            assert!(t[row * n + 1] > t[row * n + n - 1], "roughness row {row}");
        }
    }

    /// A Monte Carlo estimate over the light hemisphere (uniform directions, no half-vector
    /// change of variables) agrees with the quadrature.
    #[test]
    fn quadrature_matches_a_hemisphere_estimate() {
        let (cos_v, r) = (0.5_f64, 0.5_f64);
        let v = [(1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v];
        let steps = 400;
        let mut sum = 0.0;
        for i in 0..steps {
            for j in 0..steps {
                let cos_l = (i as f64 + 0.5) / steps as f64; // uniform in cos θ: dω = dcos dφ
                let phi = (j as f64 + 0.5) / steps as f64 * 2.0 * PI;
                let s = (1.0 - cos_l * cos_l).sqrt();
                let l = [s * phi.cos(), s * phi.sin(), cos_l];
                let h = [v[0] + l[0], v[1] + l[1], v[2] + l[2]];
                let len = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
                sum += charlie_d(r * r, h[2] / len) * neubelt_v(cos_l, cos_v) * cos_l;
            }
        }
        let estimate = sum * (2.0 * PI) / (steps * steps) as f64;
        let quadrature = sheen_albedo(cos_v, r);
        assert!(
            (estimate - quadrature).abs() < 2e-3,
            "{estimate} vs {quadrature}"
        );
    }
}
