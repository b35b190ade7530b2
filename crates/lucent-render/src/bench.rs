//! Benchmark entry points (for `lucent bench`): BLAS/TLAS build and update times and
//! surgical versus full render-node uploads on a synthetic scene ([`bench_gpu`]); the
//! per-frame cost of deformation dispatch, deformed-BLAS refit and TLAS update of a given
//! scene, and the trace cost of refit versus rebuilt BLAS ([`bench_deform`]).

use std::time::Instant;

use lucent_scene::synthetic::{synthetic_scene, SyntheticParams};
use lucent_scene::{Scene, Trs};
use lucent_vk::Context;
use serde::Serialize;

use glam::Vec3;

use crate::accel::{BlasSet, TlasOp};
use crate::deform::PhaseTimes;
use crate::error::Result;
use crate::gpu_scene::{GpuScene, GpuSceneOptions};
use crate::probe::{ProbeRay, TlasProbe};
use crate::sync::SyncReport;

/// Leaf edits of the surgical-upload measurement (fewer on small scenes, where 100 edits would
/// pass the all-dirty threshold and turn into a full upload).
const EDITS: usize = 100;

/// One upload measurement.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct UploadTiming {
    /// Render-node entries written.
    pub entries: usize,
    /// Bytes written.
    pub bytes: u64,
    /// Wall time of staging + flush (one submission), milliseconds.
    pub ms: f64,
}

/// What [`bench_gpu`] measured. Times are wall-clock milliseconds of submit-and-wait calls.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpuBenchReport {
    /// Device name.
    pub device: String,
    /// Whether BLAS/TLAS numbers exist.
    pub ray_tracing: bool,
    /// Render nodes asked for.
    pub requested_instances: usize,
    /// glTF nodes of the synthetic scene.
    pub nodes: usize,
    /// Render nodes (= TLAS instances).
    pub render_nodes: usize,
    /// Render primitives (= BLAS).
    pub render_primitives: usize,
    /// Triangles over all BLAS.
    pub blas_triangles: u64,
    /// `GpuScene::new` (decode, upload, BLAS, TLAS).
    pub scene_build_ms: f64,
    /// BLAS built in the BLAS measurement.
    pub blas_count: usize,
    /// One batched build of every BLAS (no compaction).
    pub blas_build_ms: f64,
    /// Triangles per second of that build.
    pub blas_triangles_per_s: f64,
    /// Full TLAS build.
    pub tlas_build_ms: f64,
    /// TLAS refit.
    pub tlas_update_ms: f64,
    /// Upload of every render node.
    pub full_upload: UploadTiming,
    /// Upload of the render nodes `surgical_edits` leaf TRS edits changed.
    pub surgical_upload: UploadTiming,
    /// Leaf nodes edited.
    pub surgical_edits: usize,
    /// The whole `update_scene_changes` after those edits (SSBO + TLAS refit).
    pub surgical_sync_ms: f64,
    /// Its report.
    pub surgical_sync: SyncReport,
    /// Structural edits of one leaf and the sync after each, in this order.
    pub edits: Vec<EditSync>,
}

/// One edit and the `update_scene_changes` after it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EditSync {
    /// What was done.
    pub edit: &'static str,
    /// The edit with the flattening it needs (CPU), milliseconds.
    pub edit_ms: f64,
    /// The sync after it, milliseconds.
    pub sync_ms: f64,
    /// CPU time of the calling thread during the sync (recording, staging, submission; not
    /// the wait for the device, nor work on rayon's pool), milliseconds.
    pub sync_thread_cpu_ms: f64,
    /// CPU time of the whole process during the sync (rayon's pool and the driver's threads
    /// too: on lavapipe, the device's work itself), milliseconds.
    pub sync_process_cpu_ms: f64,
    /// Its report.
    pub sync: SyncReport,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// A synthetic scene with about `instances` render nodes (60% of nodes carry a mesh of one
/// to three primitives, so nodes ≈ instances / 1.2; one correction pass makes it closer).
fn scene_with(instances: usize) -> Result<Scene> {
    let mut nodes = (instances * 10 / 12).max(1);
    let mut scene = Scene::new(synthetic_scene(&SyntheticParams::with_nodes(nodes)))?;
    let got = scene.render_nodes().len().max(1);
    if got.abs_diff(instances) * 10 > instances {
        nodes = (nodes * instances / got).max(1);
        scene = Scene::new(synthetic_scene(&SyntheticParams::with_nodes(nodes)))?;
    }
    Ok(scene)
}

/// Build a synthetic scene of about `instances` render nodes and measure the mirror.
pub fn bench_gpu(ctx: &Context, instances: usize) -> Result<GpuBenchReport> {
    let mut scene = scene_with(instances)?;
    let options = GpuSceneOptions {
        validate_after_sync: false,
        ..Default::default()
    };
    let t = Instant::now();
    let mut gpu = GpuScene::with_options(ctx, &mut scene, options)?;
    let scene_build_ms = ms(t);
    let result = measure(ctx, &mut scene, &mut gpu, instances, scene_build_ms);
    gpu.destroy(ctx);
    result
}

fn measure(
    ctx: &Context,
    scene: &mut Scene,
    gpu: &mut GpuScene,
    instances: usize,
    scene_build_ms: f64,
) -> Result<GpuBenchReport> {
    let mut report = GpuBenchReport {
        device: ctx.info().name.clone(),
        ray_tracing: ctx.ray_tracing(),
        requested_instances: instances,
        nodes: scene.model().doc.nodes.len(),
        render_nodes: scene.render_nodes().len(),
        render_primitives: scene.render_primitives().len(),
        blas_triangles: 0,
        scene_build_ms,
        blas_count: 0,
        blas_build_ms: 0.0,
        blas_triangles_per_s: 0.0,
        tlas_build_ms: 0.0,
        tlas_update_ms: 0.0,
        full_upload: UploadTiming::default(),
        surgical_upload: UploadTiming::default(),
        surgical_edits: 0,
        surgical_sync_ms: 0.0,
        surgical_sync: SyncReport::default(),
        edits: Vec::new(),
    };
    if ctx.ray_tracing() {
        let t = Instant::now();
        let blas = BlasSet::build(ctx, &gpu.geometry, gpu.options.blas_scratch_budget, false)?;
        report.blas_build_ms = ms(t);
        report.blas_count = blas.built();
        report.blas_triangles = blas.triangles();
        blas.destroy(ctx);
        report.blas_triangles_per_s =
            report.blas_triangles as f64 / (report.blas_build_ms / 1e3).max(1e-9);
        if let Some(rt) = &mut gpu.rt {
            let t = Instant::now();
            rt.tlas.force(ctx, TlasOp::Build)?;
            report.tlas_build_ms = ms(t);
            let t = Instant::now();
            rt.tlas.force(ctx, TlasOp::Update)?;
            report.tlas_update_ms = ms(t);
        }
    }

    // Leaf TRS edits: each moves exactly its own render nodes.
    let doc_nodes = scene.model().doc.nodes.len();
    let leaves: Vec<usize> = (0..doc_nodes)
        .filter(|&n| {
            scene.model().doc.nodes[n].children.is_empty()
                && !scene.registry().render_nodes_for_node(n).is_empty()
        })
        .take(EDITS.min(scene.render_nodes().len() / 10).max(1))
        .collect();
    for &n in &leaves {
        let mut trs = Trs::of_node(&scene.model().doc.nodes[n]);
        trs.translation[1] += 0.25;
        scene.set_node_trs(n, trs)?;
    }
    scene.update_world_matrices();
    report.surgical_edits = leaves.len();
    // The edited leaves' render nodes (what the dirty set holds when under the threshold).
    let mut dirty: Vec<u32> = leaves
        .iter()
        .flat_map(|&n| scene.registry().render_nodes_for_node(n))
        .map(|i| i as u32)
        .collect();
    dirty.sort_unstable();
    let t = Instant::now();
    let bytes = gpu.upload_render_nodes(ctx, scene, Some(&dirty))?;
    report.surgical_upload = UploadTiming {
        entries: dirty.len(),
        bytes,
        ms: ms(t),
    };
    let t = Instant::now();
    let bytes = gpu.upload_render_nodes(ctx, scene, None)?;
    report.full_upload = UploadTiming {
        entries: scene.render_nodes().len(),
        bytes,
        ms: ms(t),
    };
    let t = Instant::now();
    report.surgical_sync = gpu.update_scene_changes(ctx, scene)?;
    report.surgical_sync_ms = ms(t);
    report.edits = edit_syncs(ctx, scene, gpu, leaves[0])?;
    Ok(report)
}

/// Duplicates `leaf` twice (the first copy may grow the GPU arrays; the second shows the
/// steady state), undoes the second copy, then hides and shows the leaf, syncing after each.
fn edit_syncs(
    ctx: &Context,
    scene: &mut Scene,
    gpu: &mut GpuScene,
    leaf: usize,
) -> Result<Vec<EditSync>> {
    use lucent_scene::editor::Edit;
    type Step = fn(&mut Scene, usize) -> lucent_scene::Result<()>;
    let steps: [(&'static str, Step); 5] = [
        ("duplicate (arrays grow)", |s, n| {
            s.apply(Edit::Duplicate { node: n }).map(drop)
        }),
        ("duplicate", |s, n| {
            s.apply(Edit::Duplicate { node: n }).map(drop)
        }),
        ("undo duplicate", |s, _| s.undo().map(drop)),
        ("hide", |s, n| s.set_node_visible(n, false)),
        ("show", |s, n| s.set_node_visible(n, true)),
    ];
    let mut out = Vec::new();
    for (edit, step) in steps {
        let t = Instant::now();
        step(scene, leaf)?;
        scene.update_world_matrices();
        let edit_ms = ms(t);
        out.push(timed_sync(ctx, scene, gpu, edit, edit_ms)?);
    }
    out.push(drag_frames(ctx, scene, gpu, leaf)?);
    Ok(out)
}

fn timed_sync(
    ctx: &Context,
    scene: &mut Scene,
    gpu: &mut GpuScene,
    edit: &'static str,
    edit_ms: f64,
) -> Result<EditSync> {
    let (t, thread) = (Instant::now(), cpu_time::ThreadTime::now());
    let process = cpu_time::ProcessTime::now();
    let sync = gpu.update_scene_changes(ctx, scene)?;
    Ok(EditSync {
        edit,
        edit_ms,
        sync_ms: ms(t),
        sync_thread_cpu_ms: thread.elapsed().as_secs_f64() * 1e3,
        sync_process_cpu_ms: process.elapsed().as_secs_f64() * 1e3,
        sync,
    })
}

/// Frames of a gizmo drag of `leaf`, as the window does it: each frame undoes the last frame's
/// `SetTrs` and applies the next (one undo step per drag), then syncs. The frame with the
/// median sync time.
fn drag_frames(
    ctx: &Context,
    scene: &mut Scene,
    gpu: &mut GpuScene,
    leaf: usize,
) -> Result<EditSync> {
    use lucent_scene::editor::Edit;
    const FRAMES: usize = 9;
    let start = scene.model().doc.nodes[leaf]
        .translation
        .unwrap_or([0.0; 3]);
    let mut frames = Vec::with_capacity(FRAMES);
    for f in 1..=FRAMES {
        let t = Instant::now();
        if f > 1 {
            scene.undo()?;
        }
        let mut translation = start.map(|v| v as f32);
        translation[0] += 0.01 * f as f32;
        scene.apply(Edit::SetTrs {
            node: leaf,
            translation: Some(translation),
            rotation: None,
            scale: None,
        })?;
        scene.update_world_matrices();
        let edit_ms = ms(t);
        frames.push(timed_sync(
            ctx,
            scene,
            gpu,
            "drag frame (median of 9)",
            edit_ms,
        )?);
    }
    scene.undo()?;
    frames.sort_by(|a, b| a.sync_ms.total_cmp(&b.sync_ms));
    Ok(frames.swap_remove(FRAMES / 2))
}

/// One frame of [`bench_deform`]: the sync after the frame's pose, in fenced phases.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct DeformFrame {
    /// Upload of joint matrices and weights + compute dispatch of the dirty deformations.
    pub dispatch_ms: f64,
    /// Refit/rebuild of their BLAS.
    pub blas_ms: f64,
    /// TLAS sync (instances + update or build).
    pub tlas_ms: f64,
    /// The whole `update_scene_changes` (validation off).
    pub sync_ms: f64,
    /// Deformations dispatched.
    pub deformed: usize,
    /// Vertices they wrote.
    pub vertices: u64,
    /// BLAS refit.
    pub blas_refit: usize,
    /// BLAS rebuilt.
    pub blas_rebuilt: usize,
    /// Joint-matrix and weight bytes uploaded.
    pub upload_bytes: u64,
    /// What happened to the TLAS.
    pub tlas_op: TlasOp,
}

/// Trace cost of deformed BLAS that were only refit since the bind pose versus rebuilt every
/// frame, at the same poses: wall time of one all-candidates ray-query pass (the validator's
/// probe kernel, which visits every triangle a ray crosses) over a grid of rays through the
/// scene's deformed bounds — on a software tracer such as lavapipe a direct measure of BVH
/// quality.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RefitQuality {
    /// Rays per measurement.
    pub rays: usize,
    /// Per frame: milliseconds with refits only (no rebuild since the first build).
    pub refit_only_ms: Vec<f64>,
    /// Per frame: milliseconds with a rebuild every frame.
    pub rebuilt_ms: Vec<f64>,
    /// Mean BLAS refit time per frame (all deformations).
    pub refit_ms: f64,
    /// Mean BLAS rebuild time per frame (all deformations).
    pub rebuild_ms: f64,
}

/// What [`bench_deform`] measured (fenced wall-clock milliseconds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeformBenchReport {
    /// Device name.
    pub device: String,
    /// Render nodes.
    pub render_nodes: usize,
    /// Deformations.
    pub deformations: usize,
    /// Vertices over all deformations.
    pub deformed_vertices: u64,
    /// The refit limit in use (`GpuSceneOptions::max_blas_refits_before_rebuild`).
    pub max_blas_refits_before_rebuild: u32,
    /// Every frame.
    pub frames: Vec<DeformFrame>,
    /// Mean over frames of dispatch, BLAS, TLAS and the whole sync.
    pub mean_dispatch_ms: f64,
    /// See `mean_dispatch_ms`.
    pub mean_blas_ms: f64,
    /// See `mean_dispatch_ms`.
    pub mean_tlas_ms: f64,
    /// See `mean_dispatch_ms`.
    pub mean_sync_ms: f64,
    /// Refit-versus-rebuild trace cost (`None` without ray queries or with `quality` off).
    pub quality: Option<RefitQuality>,
}

/// Time the deformation path of `scene`: for each of `frames` frames, `pose(scene, frame)`
/// changes it (an animation time, joint TRS edits, morph weights), then one
/// `update_scene_changes` runs with its phases fenced apart: upload + dispatch, BLAS
/// refit/rebuild, TLAS. With `quality`, the same poses are replayed twice more (refits only;
/// a rebuild every frame) to measure trace cost ([`RefitQuality`]).
pub fn bench_deform(
    ctx: &Context,
    scene: &mut Scene,
    frames: usize,
    quality: bool,
    deformed_blas_fast_trace: bool,
    pose: &mut dyn FnMut(&mut Scene, usize) -> lucent_scene::Result<()>,
) -> Result<DeformBenchReport> {
    let options = GpuSceneOptions {
        validate_after_sync: false,
        deformed_blas_fast_trace,
        ..Default::default()
    };
    let mut gpu = GpuScene::with_options(ctx, scene, options)?;
    let result = deform_frames(ctx, scene, &mut gpu, frames, pose);
    gpu.destroy(ctx);
    let (frames_out, deformations, vertices) = result?;
    let mean = |f: fn(&DeformFrame) -> f64| {
        frames_out.iter().map(f).sum::<f64>() / frames_out.len().max(1) as f64
    };
    let mut report = DeformBenchReport {
        device: ctx.info().name.clone(),
        render_nodes: scene.render_nodes().len(),
        deformations,
        deformed_vertices: vertices,
        max_blas_refits_before_rebuild: options.max_blas_refits_before_rebuild,
        mean_dispatch_ms: mean(|f| f.dispatch_ms),
        mean_blas_ms: mean(|f| f.blas_ms),
        mean_tlas_ms: mean(|f| f.tlas_ms),
        mean_sync_ms: mean(|f| f.sync_ms),
        frames: frames_out,
        quality: None,
    };
    if quality && ctx.ray_tracing() && ctx.enabled_features().ray_query {
        report.quality = Some(refit_quality(ctx, scene, frames, pose)?);
    }
    Ok(report)
}

fn deform_frames(
    ctx: &Context,
    scene: &mut Scene,
    gpu: &mut GpuScene,
    frames: usize,
    pose: &mut dyn FnMut(&mut Scene, usize) -> lucent_scene::Result<()>,
) -> Result<(Vec<DeformFrame>, usize, u64)> {
    let deformations = gpu.deform.as_ref().map_or(0, |d| d.len());
    let vertices = gpu.deform.as_ref().map_or(0, |d| d.vertex_total());
    let mut out = Vec::with_capacity(frames);
    for f in 0..frames {
        pose(scene, f)?;
        gpu.phase_times = Some(PhaseTimes::default());
        let t = Instant::now();
        let r = gpu.update_scene_changes(ctx, scene)?;
        let sync_ms = ms(t);
        let p = gpu.phase_times.take().unwrap_or_default();
        out.push(DeformFrame {
            dispatch_ms: p.dispatch_ms,
            blas_ms: p.blas_ms,
            tlas_ms: p.tlas_ms,
            sync_ms,
            deformed: r.deformed,
            vertices: r.deformed_vertices,
            blas_refit: r.deformed_blas_refit,
            blas_rebuilt: r.deformed_blas_rebuilt,
            upload_bytes: r.deform_upload_bytes,
            tlas_op: r.tlas_op,
        });
    }
    Ok((out, deformations, vertices))
}

/// Replay the poses with refits only, then with a rebuild every frame, tracing after each.
fn refit_quality(
    ctx: &Context,
    scene: &mut Scene,
    frames: usize,
    pose: &mut dyn FnMut(&mut Scene, usize) -> lucent_scene::Result<()>,
) -> Result<RefitQuality> {
    let mut q = RefitQuality {
        rays: 0,
        refit_only_ms: Vec::new(),
        rebuilt_ms: Vec::new(),
        refit_ms: 0.0,
        rebuild_ms: 0.0,
    };
    for max_refits in [u32::MAX, 0] {
        let options = GpuSceneOptions {
            validate_after_sync: false,
            max_blas_refits_before_rebuild: max_refits,
            ..Default::default()
        };
        pose(scene, 0)?;
        let mut gpu = GpuScene::with_options(ctx, scene, options)?;
        let run = trace_frames(ctx, scene, &mut gpu, frames, pose);
        gpu.destroy(ctx);
        let (times, blas_ms, rays) = run?;
        q.rays = rays;
        let mean = blas_ms.iter().sum::<f64>() / blas_ms.len().max(1) as f64;
        if max_refits == 0 {
            q.rebuilt_ms = times;
            q.rebuild_ms = mean;
        } else {
            q.refit_only_ms = times;
            q.refit_ms = mean;
        }
    }
    Ok(q)
}

/// Rays along -Z on a 64 × 64 grid over the XY extent of `lo..hi`.
fn grid_rays(lo: Vec3, hi: Vec3) -> Vec<ProbeRay> {
    const N: usize = 64;
    let pad = (hi - lo).max(Vec3::splat(1e-3)) * 0.05;
    let (lo, hi) = (lo - pad, hi + pad);
    let mut rays = Vec::with_capacity(N * N);
    for y in 0..N {
        for x in 0..N {
            let u = (x as f32 + 0.5) / N as f32;
            let v = (y as f32 + 0.5) / N as f32;
            rays.push(ProbeRay {
                origin: [lo.x + u * (hi.x - lo.x), lo.y + v * (hi.y - lo.y), hi.z],
                tmin: 0.0,
                dir: [0.0, 0.0, -1.0],
                tmax: hi.z - lo.z,
                instance: 0,
                _pad: [0; 3],
            });
        }
    }
    rays
}

/// Per frame: pose, sync, then the best of three traces of the ray grid.
fn trace_frames(
    ctx: &Context,
    scene: &mut Scene,
    gpu: &mut GpuScene,
    frames: usize,
    pose: &mut dyn FnMut(&mut Scene, usize) -> lucent_scene::Result<()>,
) -> Result<(Vec<f64>, Vec<f64>, usize)> {
    let Some(probe) = TlasProbe::new(ctx)? else {
        return Ok((Vec::new(), Vec::new(), 0));
    };
    let result = (|| {
        let mut times = Vec::with_capacity(frames);
        let mut blas = Vec::with_capacity(frames);
        let mut rays = 0;
        for f in 0..frames {
            pose(scene, f)?;
            gpu.phase_times = Some(PhaseTimes::default());
            gpu.update_scene_changes(ctx, scene)?;
            blas.push(gpu.phase_times.take().unwrap_or_default().blas_ms);
            let (lo, hi) = gpu.deformed_bounds(ctx, scene)?;
            let grid = grid_rays(lo, hi);
            rays = grid.len();
            let Some(tlas) = gpu.tlas() else { break };
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                let t = Instant::now();
                probe.run(ctx, tlas, &grid, scene.render_nodes().len() as u32)?;
                best = best.min(ms(t));
            }
            times.push(best);
        }
        Ok((times, blas, rays))
    })();
    probe.destroy(ctx);
    result
}
