//! Benchmark entry point (for `lucent bench`): BLAS/TLAS build and update times and
//! surgical versus full render-node uploads on a synthetic scene.

use std::time::Instant;

use lucent_scene::synthetic::{synthetic_scene, SyntheticParams};
use lucent_scene::{Scene, Trs};
use lucent_vk::Context;
use serde::Serialize;

use crate::accel::{BlasSet, TlasOp};
use crate::error::Result;
use crate::gpu_scene::{GpuScene, GpuSceneOptions};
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
    Ok(report)
}
