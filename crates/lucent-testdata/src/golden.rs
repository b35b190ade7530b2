//! Golden images: one rule for every test that compares a picture with a kept PNG. The error
//! is the RMSE over all RGBA bytes (8-bit steps); `LUCENT_UPDATE_GOLDEN=1` rewrites the golden
//! file instead (look at every changed one, and say why in the commit). A failed comparison
//! writes the actual image to the temporary folder and names it.

use std::path::Path;

/// Set to rewrite golden images.
pub const UPDATE_ENV: &str = "LUCENT_UPDATE_GOLDEN";

/// Root-mean-square difference of two equally long byte images.
pub fn rmse(a: &[u8], b: &[u8]) -> f64 {
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2))
        .sum();
    (sum / a.len().max(1) as f64).sqrt()
}

/// Compares `rgba` (`width` × `height`, RGBA8) with the golden PNG at `path`, or writes it
/// there with [`UPDATE_ENV`] set. `Err` says what differs.
pub fn check(
    path: &Path,
    rgba: &[u8],
    width: u32,
    height: u32,
    tolerance: f64,
) -> Result<(), String> {
    let name = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let save =
        |to: &Path| image::save_buffer(to, rgba, width, height, image::ExtendedColorType::Rgba8);
    if std::env::var_os(UPDATE_ENV).is_some() {
        return save(path).map_err(|e| format!("{name}: writing {}: {e}", path.display()));
    }
    let golden = image::open(path)
        .map_err(|_| {
            format!(
                "{name}: no golden image at {} (run with {UPDATE_ENV}=1)",
                path.display()
            )
        })?
        .to_rgba8();
    if golden.dimensions() != (width, height) {
        return Err(format!(
            "{name}: golden is {:?}, the image is {width}x{height}",
            golden.dimensions()
        ));
    }
    let e = rmse(golden.as_raw(), rgba);
    if e <= tolerance {
        return Ok(());
    }
    let actual = std::env::temp_dir().join(format!("lucent-{name}-actual.png"));
    let _ = save(&actual);
    Err(format!(
        "{name}: RMSE {e:.2} > {tolerance} (8-bit); actual image at {}",
        actual.display()
    ))
}
