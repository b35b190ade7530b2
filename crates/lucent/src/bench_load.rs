//! `lucent bench load`: loading a large `.glb` (read, parse, validate, first flattening)
//! against what serde_json alone needs to parse the same JSON chunk.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _, Result};
use lucent_scene::synthetic::{synthetic_scene, SyntheticParams};
use lucent_scene::{LoadOptions, Scene};
use serde_json::json;

#[derive(clap::Args, Debug)]
pub struct LoadBenchArgs {
    /// Nodes of the synthetic scene written as the measured `.glb` (ignored with --file).
    #[arg(long, default_value_t = 1_000_000)]
    pub nodes: usize,
    /// Measure this `.glb` instead of a synthetic one.
    #[arg(long)]
    pub file: Option<PathBuf>,
    /// Repetitions of each measurement (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub iterations: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Median wall times of the phases, each measured on its own.
struct LoadTimes {
    read: Duration,
    json_value: Duration,
    model: Duration,
    scene: Duration,
}

pub fn run(args: &LoadBenchArgs) -> Result<()> {
    if args.iterations == 0 {
        bail!("--iterations must be at least 1");
    }
    let (path, temporary) = match &args.file {
        Some(p) => (p.clone(), false),
        None => (write_synthetic(args.nodes)?, true),
    };
    let result = measure(&path, args.iterations);
    if temporary {
        let _ = std::fs::remove_file(&path);
    }
    let (bytes, json_bytes, nodes, t) = result?;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let ratio = t.scene.as_secs_f64() / t.json_value.as_secs_f64().max(1e-9);
    if args.json {
        let report = json!({
            "file": path.display().to_string(),
            "file_bytes": bytes,
            "json_bytes": json_bytes,
            "nodes": nodes,
            "read_ms": ms(t.read),
            "serde_json_value_ms": ms(t.json_value),
            "load_model_ms": ms(t.model),
            "scene_load_ms": ms(t.scene),
            "ratio_scene_load_to_serde_json": ratio,
        });
        println!("{report}");
    } else {
        println!(
            "{} nodes, {:.1} MiB file ({:.1} MiB JSON)",
            nodes,
            bytes as f64 / 1048576.0,
            json_bytes as f64 / 1048576.0
        );
        println!(
            "  read {:.1} ms   serde_json::Value {:.1} ms",
            ms(t.read),
            ms(t.json_value)
        );
        println!(
            "  load (read + parse + validate) {:.1} ms   Scene::load (+ first flattening) {:.1} ms = {:.2}× serde_json",
            ms(t.model),
            ms(t.scene),
            ratio
        );
    }
    Ok(())
}

/// Writes the synthetic scene as a `.glb` in the temporary directory.
fn write_synthetic(nodes: usize) -> Result<PathBuf> {
    let model = synthetic_scene(&SyntheticParams::with_nodes(nodes));
    let path = std::env::temp_dir().join(format!("lucent-bench-load-{}.glb", std::process::id()));
    lucent_scene::save::save(&model, &path, &Default::default())
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

fn measure(path: &Path, iterations: usize) -> Result<(usize, usize, usize, LoadTimes)> {
    let read = |p: &Path| std::fs::read(p).with_context(|| format!("reading {}", p.display()));
    let bytes = read(path)?;
    let json = glb_json_chunk(&bytes)
        .with_context(|| format!("{}: not a .glb with a JSON chunk", path.display()))?;
    let nodes = Scene::load(path, &LoadOptions::default())?
        .model()
        .doc
        .nodes
        .len();
    let times = |f: &mut dyn FnMut() -> Result<()>| -> Result<Duration> {
        let mut v = Vec::with_capacity(iterations);
        for _ in 0..iterations {
            let t = Instant::now();
            f()?;
            v.push(t.elapsed());
        }
        v.sort_unstable();
        Ok(v[v.len() / 2])
    };
    let t = LoadTimes {
        read: times(&mut || read(path).map(drop))?,
        json_value: times(&mut || {
            let v: serde_json::Value = serde_json::from_slice(json)?;
            drop(std::hint::black_box(v));
            Ok(())
        })?,
        model: times(&mut || {
            lucent_scene::load(path, &LoadOptions::default())
                .map(drop)
                .map_err(Into::into)
        })?,
        scene: times(&mut || {
            Scene::load(path, &LoadOptions::default())
                .map(drop)
                .map_err(Into::into)
        })?,
    };
    Ok((bytes.len(), json.len(), nodes, t))
}

/// The JSON chunk of a GLB container (the first chunk, by the specification).
fn glb_json_chunk(bytes: &[u8]) -> Option<&[u8]> {
    let u32_at = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    if bytes.get(..4)? != b"glTF" || u32_at(16)? != 0x4E4F_534A {
        return None;
    }
    bytes.get(20..20 + u32_at(12)?)
}
