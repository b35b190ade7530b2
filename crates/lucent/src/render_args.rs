//! The values of `lucent render`'s options, checked as clap reads them: what the help says
//! is what runs, and a value the renderers cannot honour is a usage error, not a surprise.

use std::time::Duration;

use glam::Vec3;

pub fn parse_size_arg(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WIDTHxHEIGHT, e.g. 640x400")?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width {w:?}"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height {h:?}"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err("width and height must be 1..=16384".into());
    }
    Ok((w, h))
}

pub fn parse_look_at(s: &str) -> Result<(Vec3, Vec3), String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .map_err(|_| format!("bad number {p:?}"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 6 {
        return Err("expected six numbers: eye x,y,z then target x,y,z".into());
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err("the numbers must be finite".into());
    }
    let (eye, target) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
    if eye == target {
        return Err("the eye and the target are the same point: no direction to look in".into());
    }
    Ok((eye, target))
}

pub fn parse_finite(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{s:?} is not a finite number")),
    }
}

pub fn parse_positive(s: &str) -> Result<f32, String> {
    match parse_finite(s)? {
        v if v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number")),
    }
}

pub fn parse_fov(s: &str) -> Result<f32, String> {
    match parse_finite(s)? {
        v if (1.0..=179.0).contains(&v) => Ok(v),
        _ => Err(format!("{s:?} is not between 1 and 179 degrees")),
    }
}

/// The sample counts the rasterizer is built for: what the help says is what runs.
pub fn parse_msaa(s: &str) -> Result<u32, String> {
    match s.trim() {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err(format!(
            "{s:?}: the rasterizer supports 1 (off) or 4 samples"
        )),
    }
}

/// `--shadow-map-size`: 0 (shadows off) or 16 to 8192 texels.
pub fn parse_shadow_map_size(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if v == 0 || (16..=8192).contains(&v) => Ok(v),
        _ => Err(format!(
            "{s:?}: a shadow map is 16 to 8192 texels a side, or 0 for no shadows"
        )),
    }
}

/// `--time-limit`: `10s`, `1.5s`, `500ms`, `2m`, or a bare number of seconds.
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let t = s.trim();
    let (number, scale) = if let Some(n) = t.strip_suffix("ms") {
        (n, 1e-3)
    } else if let Some(n) = t.strip_suffix('s') {
        (n, 1.0)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 60.0)
    } else {
        (t, 1.0)
    };
    match number.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v * scale <= 1e7 => {
            Ok(Duration::from_secs_f64(v * scale))
        }
        _ => Err(format!(
            "{s:?} is not a positive duration (e.g. 10s, 500ms, 2m)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_take_units() {
        assert_eq!(parse_duration("10s"), Ok(Duration::from_secs(10)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("2m"), Ok(Duration::from_secs(120)));
        assert_eq!(parse_duration("1.5"), Ok(Duration::from_millis(1500)));
        for bad in ["0s", "-1s", "nan", "10h", "", "s"] {
            assert!(parse_duration(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shadow_map_sizes_are_off_or_a_sane_size() {
        assert_eq!(parse_shadow_map_size("0"), Ok(0));
        assert_eq!(parse_shadow_map_size("2048"), Ok(2048));
        assert!(parse_shadow_map_size("8").is_err());
        assert!(parse_shadow_map_size("16384").is_err());
        assert!(parse_shadow_map_size("big").is_err());
    }

    #[test]
    fn msaa_is_what_the_rasterizer_has() {
        assert_eq!(parse_msaa("1"), Ok(1));
        assert_eq!(parse_msaa("4"), Ok(4));
        assert!(parse_msaa("2").is_err());
    }
}
