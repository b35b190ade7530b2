//! `lucent bench anim`: the per-frame cost of playing animations — pose evaluation and the
//! world update of the animated subtrees (CPU), and the GPU sync that follows (deformation,
//! BLAS refit, TLAS update) — on a synthetic 1M-node scene, corpus models and a crowd of
//! duplicated skinned characters.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _, Result};
use lucent_scene::anim::AnimationSelection;
use lucent_scene::editor::Edit;
use lucent_scene::synthetic::{synthetic_scene, SyntheticParams};
use lucent_scene::{LoadOptions, Scene, Trs};
use serde_json::{json, Value};

#[derive(clap::Args, Debug)]
pub struct AnimBenchArgs {
    /// Nodes of the synthetic scene (0 skips it).
    #[arg(long, default_value_t = 1_000_000)]
    pub nodes: usize,
    /// Animated leaf nodes of the synthetic scene (translation and rotation channels).
    #[arg(long, default_value_t = 100_000)]
    pub animated: usize,
    /// Animated glTF files to measure (pose + GPU sync per frame), e.g. corpus models.
    #[arg(long = "model")]
    pub models: Vec<PathBuf>,
    /// A skinned, animated model duplicated into a crowd.
    #[arg(long)]
    pub crowd_model: Option<PathBuf>,
    /// Characters in the crowd.
    #[arg(long, default_value_t = 1000)]
    pub crowd: usize,
    /// Frames measured per case (the median is reported); 1/30 s apart.
    #[arg(long, default_value_t = 30)]
    pub frames: usize,
    /// Build the deformed BLAS with `PREFER_FAST_BUILD` instead of `PREFER_FAST_TRACE`.
    #[arg(long)]
    pub fast_build_blas: bool,
    /// Print JSON lines instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub gpu: crate::gpu::GpuArgs,
}

pub fn run(args: &AnimBenchArgs) -> Result<()> {
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    if args.nodes > 0 {
        print(args, &synthetic(args)?);
    }
    if args.models.is_empty() && args.crowd_model.is_none() {
        return Ok(());
    }
    let ctx = args.gpu.context()?;
    for path in &args.models {
        let scene = Scene::load(path, &LoadOptions::default())
            .with_context(|| path.display().to_string())?;
        print(
            args,
            &gpu_case(&ctx, path.display().to_string(), scene, args)?,
        );
    }
    if let Some(path) = &args.crowd_model {
        let scene = crowd(path, args.crowd)?;
        let label = format!("crowd of {} × {}", args.crowd, path.display());
        print(args, &gpu_case(&ctx, label, scene, args)?);
    }
    crate::gpu::check_validation(&ctx).or_else(|e| if args.gpu.validate { Err(e) } else { Ok(()) })
}

fn print(args: &AnimBenchArgs, v: &Value) {
    if args.json {
        println!("{v}");
        return;
    }
    println!("{}", v["case"].as_str().unwrap_or("?"));
    if let Some(obj) = v.as_object() {
        for (k, x) in obj.iter().filter(|(k, _)| *k != "case") {
            println!("  {k}: {x}");
        }
    }
}

fn median_ms(mut v: Vec<Duration>) -> f64 {
    v.sort_unstable();
    v[v.len() / 2].as_secs_f64() * 1e3
}

fn frame_time(k: usize) -> f32 {
    k as f32 / 30.0
}

/// Pose + world update on the synthetic scene, CPU only.
fn synthetic(args: &AnimBenchArgs) -> Result<Value> {
    let params = SyntheticParams {
        animated_nodes: args.animated,
        ..SyntheticParams::with_nodes(args.nodes)
    };
    let mut scene = Scene::new(synthetic_scene(&params))?;
    let all = AnimationSelection::parse(scene.model(), "all")?;
    scene.set_pose(&all, 0.0)?; // compiles the animation once
    scene.take_dirty();
    let mut times = Vec::with_capacity(args.frames);
    let mut changed = 0;
    let mut dirty_render_nodes = 0;
    for k in 1..=args.frames {
        let t = Instant::now();
        let report = scene.set_pose(&all, frame_time(k))?;
        times.push(t.elapsed());
        changed = report.changed_nodes;
        dirty_render_nodes = scene.take_dirty().ssbo.count();
    }
    Ok(json!({
        "case": format!("synthetic {} nodes, {} animated", args.nodes, args.animated),
        "nodes": scene.model().doc.nodes.len(),
        "render_nodes": scene.render_nodes().len(),
        "posed_nodes": scene.pose().posed_nodes().count(),
        "changed_nodes_per_frame": changed,
        "dirty_render_nodes_per_frame": dirty_render_nodes,
        "pose_and_world_update_ms": median_ms(times),
        "threads": rayon_threads(),
    }))
}

fn rayon_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// `count` copies of a model's scene roots, spread on a grid (the editor's duplicate: each
/// copy gets its own skin and animation channels).
fn crowd(path: &PathBuf, count: usize) -> Result<Scene> {
    let mut scene =
        Scene::load(path, &LoadOptions::default()).with_context(|| path.display().to_string())?;
    let s = scene
        .scene_index()
        .context("the crowd model has no scene")?;
    let roots: Vec<usize> = scene.model().doc.scenes[s]
        .nodes
        .iter()
        .map(|n| n.value())
        .collect();
    let [root] = roots[..] else {
        bail!("the crowd model must have one scene root");
    };
    let (lo, hi) = scene.world_bounds().context("the crowd model is empty")?;
    let spacing = (hi - lo).max_element().max(1e-3) * 1.5;
    let side = (count as f64).sqrt().ceil() as usize;
    scene.history_mut().set_limit(0);
    let base = Trs::of_node(&scene.model().doc.nodes[root]);
    for k in 1..count {
        let r = scene.apply(Edit::Duplicate { node: root })?;
        let copy = r.created_node.context("duplicate made no node")?;
        let mut trs = base;
        trs.translation[0] += (k % side) as f32 * spacing;
        trs.translation[2] += (k / side) as f32 * spacing;
        scene.set_node_trs(copy, trs)?;
    }
    scene.update_world_matrices();
    Ok(scene)
}

/// Per frame: pose and world update (CPU), then the GPU sync split into deformation
/// dispatch, BLAS refit and TLAS update (lucent-render's `bench_deform`).
fn gpu_case(
    ctx: &lucent_vk::Context,
    label: String,
    mut scene: Scene,
    args: &AnimBenchArgs,
) -> Result<Value> {
    let all = AnimationSelection::parse(scene.model(), "all")?;
    scene.set_pose(&all, 0.0)?;
    let mut pose_times = Vec::with_capacity(args.frames);
    let mut pose = |scene: &mut Scene, frame: usize| {
        let t = Instant::now();
        let r = scene.set_pose(&all, frame_time(frame + 1)).map(|_| ());
        pose_times.push(t.elapsed());
        r
    };
    let report = lucent_render::bench_deform(
        ctx,
        &mut scene,
        args.frames,
        false,
        !args.fast_build_blas,
        &mut pose,
    )?;
    let median = |f: fn(&lucent_render::DeformFrame) -> f64| {
        let mut v: Vec<f64> = report.frames.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    Ok(json!({
        "case": label,
        "device": report.device,
        "render_nodes": report.render_nodes,
        "deformations": report.deformations,
        "deformed_vertices": report.deformed_vertices,
        "pose_and_world_update_ms": median_ms(pose_times),
        "deform_dispatch_ms": median(|f| f.dispatch_ms),
        "blas_refit_ms": median(|f| f.blas_ms),
        "tlas_update_ms": median(|f| f.tlas_ms),
        "gpu_sync_ms": median(|f| f.sync_ms),
        // Rebuilds make some frames slower than the median: the worst and the mean show them.
        "blas_ms_max": report.frames.iter().map(|f| f.blas_ms).fold(0.0, f64::max),
        "blas_ms_mean": report.mean_blas_ms,
        "gpu_sync_ms_max": report.frames.iter().map(|f| f.sync_ms).fold(0.0, f64::max),
        "blas_rebuilt_per_frame_max": report.frames.iter().map(|f| f.blas_rebuilt).max(),
        "max_blas_refits_before_rebuild": report.max_blas_refits_before_rebuild,
        "deformed_blas": if args.fast_build_blas { "fast build" } else { "fast trace" },
    }))
}
