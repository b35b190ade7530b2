//! The two renderers over one GPU mirror: their `id` AOVs agree (render node i ↔ draw i ↔
//! TLAS instance i, renderPrimID ↔ BLAS) on every corpus model and after random edits, and
//! their images match the golden images kept in `tests/golden`.
//!
//! Set `LUCENT_UPDATE_GOLDEN=1` to rewrite the golden images; look at every changed one and
//! say why in the commit.

use std::path::PathBuf;

use lucent_render::view::{Camera, Environment, Frame, NO_HIT};
use lucent_render::GpuScene;
use lucent_scene::synthetic::SplitMix;
use lucent_scene::{Scene, Trs};
use lucent_vk::Context;

fn context() -> Context {
    lucent_vk::testing::validated_context(lucent_vk::testing::validated_config("lucent-tests"))
}

use lucent_vk::testing::finish_clean as assert_clean;

struct Renderers {
    raster: lucent_raster::RasterRenderer,
    pt: Option<lucent_pathtrace::PathTracer>,
}

impl Renderers {
    /// The rasterizer now, the path tracer when a frame first needs it.
    fn new(ctx: &Context) -> Renderers {
        Renderers {
            raster: lucent_raster::RasterRenderer::new(ctx).unwrap(),
            pt: None,
        }
    }

    fn destroy(self, ctx: &Context) {
        self.raster.destroy(ctx);
        if let Some(pt) = self.pt {
            pt.destroy(ctx);
        }
    }
}

fn raster_frame(
    ctx: &Context,
    r: &mut Renderers,
    gpu: &GpuScene,
    scene: &Scene,
    camera: Camera,
    size: (u32, u32),
    msaa: u32,
) -> Frame {
    let settings = lucent_raster::RasterSettings {
        width: size.0,
        height: size.1,
        camera,
        environment: Environment::Sky,
        msaa_samples: msaa,
        shadow_map_size: lucent_raster::DEFAULT_SHADOW_MAP_SIZE,
    };
    r.raster
        .render(ctx, gpu, scene, &settings)
        .expect("raster render")
}

fn traced_frame(
    ctx: &Context,
    r: &mut Renderers,
    gpu: &GpuScene,
    scene: &Scene,
    camera: Camera,
    size: (u32, u32),
    spp: u32,
) -> Frame {
    let pt = r
        .pt
        .get_or_insert_with(|| lucent_pathtrace::PathTracer::new(ctx, gpu).expect("path tracer"));
    let settings = lucent_pathtrace::PathTraceSettings {
        width: size.0,
        height: size.1,
        camera,
        environment: Environment::Sky,
        spp,
        max_bounces: 4,
        firefly_clamp: Some(10.0),
        seed: 7,
        ..Default::default()
    };
    pt.render(ctx, gpu, scene, &settings, &mut |_, _| {})
        .expect("path-traced render")
}

/// Share of covered pixels (either renderer hit something) where both saw the same render
/// node. Pixels where the rasterizer drew points or lines are left out: those have no BLAS.
fn id_agreement(scene: &Scene, a: &Frame, b: &Frame) -> (f64, usize) {
    let triangles = |id: u32| {
        let rp = scene.render_nodes()[id as usize].render_prim as usize;
        matches!(scene.render_primitives()[rp].key.mode, 4..=6)
    };
    let mut covered = 0usize;
    let mut same = 0usize;
    for (x, y) in a.id.iter().zip(&b.id) {
        if *x != NO_HIT && !triangles(*x) {
            continue;
        }
        if *x != NO_HIT || *y != NO_HIT {
            covered += 1;
            if x == y {
                same += 1;
            }
        }
    }
    (
        if covered == 0 {
            1.0
        } else {
            same as f64 / covered as f64
        },
        covered,
    )
}

/// The corpus and a context with ray tracing, for the tests that compare both renderers;
/// `None` (skipped) only where missing test data may skip — in CI a device without ray
/// tracing fails, like a missing corpus.
fn corpus_and_ray_tracing() -> Option<(lucent_testdata::Corpus, Context)> {
    let corpus = lucent_testdata::corpus()?;
    let ctx = context();
    if !ctx.ray_tracing() {
        assert!(
            !lucent_testdata::data_required(),
            "the device has no ray tracing, which these tests require here"
        );
        eprintln!("skipped: the device has no ray tracing");
        return None;
    }
    Some((corpus, ctx))
}

const AGREEMENT: f64 = 0.99;
const SIZE: (u32, u32) = (64, 64);

#[test]
fn raster_and_ray_traced_ids_agree_on_every_corpus_model_and_after_edits() {
    let Some((corpus, ctx)) = corpus_and_ray_tracing() else {
        return;
    };
    let mut r = Renderers::new(&ctx);
    let mut failures = Vec::new();
    let mut rng = SplitMix::new(42);
    for (k, m) in corpus.loadable().enumerate() {
        let (name, path) = (&m.name, &m.path);
        let mut scene = Scene::load(path, &Default::default()).unwrap();
        let camera = Camera::framing(&scene, 1.0);
        let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        let check = |label: &str,
                     r: &mut Renderers,
                     gpu: &GpuScene,
                     scene: &Scene,
                     failures: &mut Vec<String>| {
            let a = raster_frame(&ctx, r, gpu, scene, camera, SIZE, 1);
            let b = traced_frame(&ctx, r, gpu, scene, camera, SIZE, 1);
            let (share, covered) = id_agreement(scene, &a, &b);
            if share < AGREEMENT {
                failures.push(format!(
                    "{name} ({label}): ids agree on {:.2}% of {covered} covered pixels",
                    share * 100.0
                ));
            }
        };
        check("as loaded", &mut r, &gpu, &scene, &mut failures);
        // A few models again after random transform/visibility edits, synced through the one path.
        if k % 6 == 0 {
            let nodes = scene.model().doc.nodes.len();
            for _ in 0..5 {
                let n = rng.below(nodes as u64) as usize;
                let t = [
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                ];
                let base = lucent_scene::flatten::Trs::of_node(&scene.model().doc.nodes[n]);
                scene
                    .set_node_trs(
                        n,
                        Trs {
                            translation: [
                                base.translation[0] + t[0],
                                base.translation[1] + t[1],
                                base.translation[2] + t[2],
                            ],
                            ..base
                        },
                    )
                    .unwrap();
                if rng.below(4) == 0 {
                    scene.set_node_visible(n, false).unwrap();
                }
            }
            scene.update_world_matrices();
            gpu.update_scene_changes(&ctx, &mut scene).unwrap();
            check("after edits", &mut r, &gpu, &scene, &mut failures);
        }
        gpu.destroy(&ctx);
    }
    r.destroy(&ctx);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_clean(ctx);
}

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// Compares a frame with its golden file (`lucent_testdata::golden`'s rule).
fn check_golden(name: &str, frame: &Frame, tolerance: f64, failures: &mut Vec<String>) {
    let rgba = lucent_render::output::to_rgba8(frame, Default::default(), 0.0);
    let path = golden_dir().join(format!("{name}.png"));
    if let Err(e) =
        lucent_testdata::golden::check(&path, &rgba, frame.width, frame.height, tolerance)
    {
        failures.push(e);
    }
}

const GOLDEN_MODELS: &[&str] = &[
    "Box",
    "MetalRoughSpheresNoTextures",
    "AlphaBlendModeTest",
    "NormalTangentTest",
    "TextureTransformTest",
    "SimpleInstancing",
];

#[test]
fn images_match_the_golden_images() {
    let ctx = context();
    let mut r = Renderers::new(&ctx);
    let mut failures = Vec::new();
    let mut scenes: Vec<(String, Scene)> = vec![(
        "demo".into(),
        Scene::new(lucent_scene::demo::demo_model()).unwrap(),
    )];
    if let Some(corpus) = lucent_testdata::corpus() {
        // Every golden model must be in the corpus: a missing one fails.
        for name in GOLDEN_MODELS {
            let path = &corpus.model(name).path;
            let scene =
                Scene::load(path, &Default::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
            scenes.push((name.to_string(), scene));
        }
    }
    for (name, mut scene) in scenes {
        let size = (128, 96);
        let camera = Camera::from_scene(&scene, 0)
            .unwrap_or_else(|| Camera::framing(&scene, size.0 as f32 / size.1 as f32));
        let gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        let raster = raster_frame(&ctx, &mut r, &gpu, &scene, camera, size, 4);
        check_golden(&format!("{name}-raster"), &raster, 3.0, &mut failures);
        if ctx.ray_tracing() {
            let traced = traced_frame(&ctx, &mut r, &gpu, &scene, camera, size, 4);
            check_golden(&format!("{name}-pathtrace"), &traced, 3.0, &mut failures);
        }
        gpu.destroy(&ctx);
    }
    r.destroy(&ctx);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_clean(ctx);
}

/// Animated models at a time inside their animation, posed (skinned, morphed) in both
/// renderers: the deformation reaches the images (licenses as for [`GOLDEN_MODELS`]).
const POSED_GOLDEN: &[(&str, f32)] = &[("RiggedSimple", 0.75), ("AnimatedMorphCube", 1.25)];

#[test]
fn posed_models_match_the_golden_images() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let ctx = context();
    let mut r = Renderers::new(&ctx);
    let mut failures = Vec::new();
    for &(name, time) in POSED_GOLDEN {
        let path = &corpus.model(name).path;
        let mut scene = Scene::load(path, &Default::default()).unwrap();
        let size = (128, 96);
        // Framed in the bind pose, so the pose shows as movement within the frame.
        let camera = Camera::framing(&scene, size.0 as f32 / size.1 as f32);
        scene
            .set_pose(&lucent_scene::anim::AnimationSelection::All, time)
            .unwrap();
        let gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        assert!(!scene.deformations().is_empty(), "{name} deforms");
        let raster = raster_frame(&ctx, &mut r, &gpu, &scene, camera, size, 4);
        check_golden(&format!("{name}-posed-raster"), &raster, 3.0, &mut failures);
        if ctx.ray_tracing() {
            let traced = traced_frame(&ctx, &mut r, &gpu, &scene, camera, size, 4);
            check_golden(
                &format!("{name}-posed-pathtrace"),
                &traced,
                3.0,
                &mut failures,
            );
        }
        gpu.destroy(&ctx);
    }
    r.destroy(&ctx);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_clean(ctx);
}

/// Share of interior pixels — where the rasterizer sees the same render node (or nothing) at
/// the pixel and its four neighbours, so silhouette rounding is left out — on which both
/// renderers saw the same render node; and how many interior pixels some renderer covered.
fn interior_agreement(a: &Frame, b: &Frame) -> (f64, usize) {
    let (w, h) = (a.width as usize, a.height as usize);
    let (mut covered, mut same) = (0usize, 0usize);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            let id = a.id[i];
            if [i - 1, i + 1, i - w, i + w].iter().any(|&j| a.id[j] != id) {
                continue;
            }
            if id != NO_HIT || b.id[i] != NO_HIT {
                covered += 1;
                same += usize::from(id == b.id[i]);
            }
        }
    }
    (same as f64 / covered.max(1) as f64, covered)
}

/// Turn every skin joint from its rest rotation (an axis per joint, angle growing with `k`).
fn pose_skins(scene: &mut Scene, k: usize) {
    let joints: std::collections::BTreeSet<usize> = scene
        .model()
        .doc
        .skins
        .iter()
        .flat_map(|s| s.joints.iter().map(|j| j.value()))
        .collect();
    for (i, n) in joints.into_iter().enumerate() {
        let trs = Trs::of_node(&scene.model().doc.nodes[n]);
        let axis = [glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z][i % 3];
        let q = glam::Quat::from_array(trs.rotation)
            * glam::Quat::from_axis_angle(axis, 0.2 * k as f32);
        scene
            .set_node_trs(
                n,
                Trs {
                    rotation: q.normalize().to_array(),
                    ..trs
                },
            )
            .unwrap();
    }
    scene.update_world_matrices();
}

/// A posed skinned character: both renderers read the deformed vertices (the rasterizer
/// through the render node's renderPrimID, the path tracer through the instance's custom index
/// and the refit BLAS), so their id AOVs agree on the posed silhouette, not the bind pose.
#[test]
fn raster_and_ray_traced_ids_agree_on_posed_skinned_models() {
    let Some((corpus, ctx)) = corpus_and_ray_tracing() else {
        return;
    };
    let mut r = Renderers::new(&ctx);
    let mut failures = Vec::new();
    for name in ["CesiumMan", "RiggedSimple"] {
        let mut scene = Scene::load(&corpus.model(name).path, &Default::default()).unwrap();
        let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        // Frame what the GPU holds in the bind pose (skinned vertices are in world space).
        let (lo, hi) = gpu.deformed_bounds(&ctx, &scene).unwrap();
        let centre = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(1e-3);
        let distance = radius / (22.5f32.to_radians()).sin() * 1.05;
        let eye = centre + glam::Vec3::new(0.55, 0.35, 1.0).normalize() * distance;
        let camera = Camera::look_at(
            eye,
            centre,
            45f32.to_radians(),
            (distance - radius) * 0.5,
            Some(distance + 4.0 * radius),
        );
        let mut bind_coverage: Vec<bool> = Vec::new();
        for k in [0, 1, 3] {
            if k > 0 {
                pose_skins(&mut scene, k);
                let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
                assert!(report.deformed > 0, "{name}: {report:?}");
            }
            let a = raster_frame(&ctx, &mut r, &gpu, &scene, camera, SIZE, 1);
            let b = traced_frame(&ctx, &mut r, &gpu, &scene, camera, SIZE, 1);
            let (share, covered) = interior_agreement(&a, &b);
            // The pose shows: the posed silhouette is not the bind pose's.
            let coverage: Vec<bool> = a.id.iter().map(|&i| i != NO_HIT).collect();
            if k == 0 {
                bind_coverage = coverage;
            } else {
                let changed = coverage
                    .iter()
                    .zip(&bind_coverage)
                    .filter(|(x, y)| x != y)
                    .count();
                if changed < 20 {
                    failures.push(format!(
                        "{name} pose {k}: only {changed} pixels differ from the bind pose"
                    ));
                }
            }
            eprintln!(
                "{name} pose {k}: ids agree on {:.2}% of {covered} interior pixels",
                share * 100.0
            );
            if share < AGREEMENT || covered < 100 {
                failures.push(format!(
                    "{name} pose {k}: ids agree on {:.2}% of {covered} interior pixels",
                    share * 100.0
                ));
            }
        }
        gpu.destroy(&ctx);
    }
    r.destroy(&ctx);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_clean(ctx);
}
