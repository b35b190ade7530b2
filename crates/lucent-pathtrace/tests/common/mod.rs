//! Helpers shared by the integration tests: a validated ray-tracing context, the clean
//! teardown check, rendering, a UV sphere, the CPU sky. The corpus comes from `lucent_testdata`.
#![allow(dead_code, unused_imports)]

use std::path::PathBuf;
use std::time::Instant;

use glam::{Mat4, Vec3, Vec4};
use lucent_pathtrace::{PathTraceSettings, PathTracer};
use lucent_render::view::Frame;
use lucent_render::GpuScene;
use lucent_scene::builder::MeshData;
use lucent_scene::Scene;
use lucent_vk::{Context, ContextConfig, ValidationMessage};

/// A validated context (synchronization validation too unless LUCENT_SYNC_VALIDATE=0).
pub fn context() -> Context {
    lucent_vk::testing::validated_context(lucent_vk::testing::validated_config(
        "lucent-pathtrace-tests",
    ))
}

pub use lucent_vk::testing::assert_clean_so_far;

pub use lucent_vk::testing::finish_clean as finish;

/// A scene mirrored on the GPU with a path tracer, torn down together.
pub struct Rig {
    pub scene: Scene,
    pub gpu: GpuScene,
    pub pt: PathTracer,
}

impl Rig {
    pub fn new(ctx: &Context, mut scene: Scene) -> Rig {
        let gpu = GpuScene::new(ctx, &mut scene).expect("GPU scene");
        let pt = PathTracer::new(ctx, &gpu).expect("path tracer");
        Rig { scene, gpu, pt }
    }

    pub fn render(&mut self, ctx: &Context, settings: &PathTraceSettings) -> Frame {
        let t = Instant::now();
        let frame = self
            .pt
            .render(ctx, &self.gpu, &self.scene, settings, &mut |_, _| {})
            .expect("render");
        let s = self.pt.last_stats();
        eprintln!(
            "rendered {}x{} @ {} spp in {:.2?} ({:.0} samples/s, {} batch(es))",
            settings.width,
            settings.height,
            settings.spp,
            t.elapsed(),
            s.samples_per_second,
            s.batches
        );
        assert_frame_sane(&frame, settings);
        frame
    }

    pub fn destroy(self, ctx: &Context) {
        self.pt.destroy(ctx);
        self.gpu.destroy(ctx);
    }
}

/// Shape and finiteness of every channel.
/// One render of `scene` on a fresh validated context, checked clean before and after the
/// teardown.
pub fn render_once(scene: Scene, settings: &PathTraceSettings) -> Frame {
    let ctx = context();
    let mut rig = Rig::new(&ctx, scene);
    let frame = rig.render(&ctx, settings);
    assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    finish(ctx);
    frame
}

pub fn assert_frame_sane(frame: &Frame, s: &PathTraceSettings) {
    let n = (s.width * s.height) as usize;
    assert_eq!((frame.width, frame.height), (s.width, s.height));
    for v in [
        frame.color.len(),
        frame.id.len(),
        frame.material.len(),
        frame.primitive.len(),
        frame.normal.len(),
        frame.albedo.len(),
        frame.depth.len(),
    ] {
        assert_eq!(v, n);
    }
    for (i, c) in frame.color.iter().enumerate() {
        assert!(
            c.iter().all(|x| x.is_finite() && *x >= 0.0),
            "pixel {i}: colour {c:?}"
        );
    }
}

pub fn luminance(c: [f32; 4]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// A UV sphere of radius `r`: `rings` latitude bands, `segments` longitude segments,
/// counter-clockwise seen from outside (glTF front faces out), smooth normals.
pub fn uv_sphere(r: f32, rings: u32, segments: u32) -> MeshData {
    let mut m = MeshData::default();
    for i in 0..=rings {
        let theta = i as f32 / rings as f32 * std::f32::consts::PI;
        for j in 0..=segments {
            let phi = j as f32 / segments as f32 * std::f32::consts::TAU;
            let n = [
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            ];
            m.positions.push(n.map(|x| x * r));
            m.normals.push(n);
            m.uvs
                .push([j as f32 / segments as f32, i as f32 / rings as f32]);
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let a = i * row + j;
            let b = a + row;
            // a (top-left), b (below), a+1 (right): seen from outside this is CCW.
            if i != 0 {
                m.indices.extend([a, b, a + 1]);
            }
            if i != rings - 1 {
                m.indices.extend([a + 1, b, b + 1]);
            }
        }
    }
    m
}

/// lucent-render's `shaders/sky.glsl` on the CPU.
pub fn sky(dir: Vec3) -> [f32; 3] {
    let zenith = Vec3::new(0.32, 0.52, 0.92);
    let horizon = Vec3::new(0.85, 0.90, 0.98);
    let ground = Vec3::new(0.30, 0.28, 0.26);
    let y = dir.y.clamp(-1.0, 1.0);
    let c = if y >= 0.0 {
        horizon.lerp(zenith, y.sqrt())
    } else {
        horizon.lerp(ground, (-y * 8.0).clamp(0.0, 1.0))
    };
    c.to_array()
}

/// The primary ray through sub-pixel position (px, py) (pixels from the top-left), as the
/// ray generation shader computes it.
pub fn camera_ray(s: &PathTraceSettings, px: f32, py: f32) -> (Vec3, Vec3) {
    let aspect = s.width as f32 / s.height as f32;
    let inv: Mat4 = (s.camera.projection_matrix(aspect) * s.camera.view()).inverse();
    let ndc_x = px / s.width as f32 * 2.0 - 1.0;
    let ndc_y = py / s.height as f32 * 2.0 - 1.0;
    let a = inv * Vec4::new(ndc_x, ndc_y, 0.0, 1.0);
    let b = inv * Vec4::new(ndc_x, ndc_y, 0.5, 1.0);
    let a = a.truncate() / a.w;
    let b = b.truncate() / b.w;
    (a, (b - a).normalize())
}

/// With `LUCENT_PT_DUMP=dir`, writes the colour (Reinhard-free: clamped, sRGB-ish gamma) as
/// a binary PPM for eyeballing.
pub fn dump(frame: &Frame, name: &str) {
    let Ok(dir) = std::env::var("LUCENT_PT_DUMP") else {
        return;
    };
    let mut out = format!("P6\n{} {}\n255\n", frame.width, frame.height).into_bytes();
    for c in &frame.color {
        for v in &c[..3] {
            out.push((v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8);
        }
    }
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(PathBuf::from(dir).join(format!("{name}.ppm")), out);
}

/// The path tracer's reflective BSDF × cos (shaders/brdf.glsl) on the CPU, for a normal +Z.
pub fn brdf_cos(base: f32, metallic: f32, roughness: f32, v: Vec3, l: Vec3) -> f32 {
    let (nl, nv) = (l.z, v.z);
    if nl <= 0.0 || nv <= 0.0 {
        return 0.0;
    }
    let h = (v + l).normalize();
    let alpha = (roughness * roughness).max(1e-3);
    let a2 = alpha * alpha;
    let f0 = 0.04 * (1.0 - metallic) + base * metallic;
    let f = f0 + (1.0 - f0) * (1.0 - v.dot(h).clamp(0.0, 1.0)).powi(5);
    let nh = h.z.max(0.0);
    let dd = nh * nh * (a2 - 1.0) + 1.0;
    let d = a2 / (std::f32::consts::PI * dd * dd);
    let gv = nl * (nv * nv * (1.0 - a2) + a2).sqrt();
    let gl = nv * (nl * nl * (1.0 - a2) + a2).sqrt();
    let vis = 0.5 / (gv + gl);
    let spec = d * vis * f;
    let diffuse = (1.0 - f) * (1.0 - metallic) * base / std::f32::consts::PI;
    (spec + diffuse) * nl
}

/// Directional albedo ∫ f cos dω of that BSDF for a view at cos θ = `mu`: midpoint rule over
/// (cos θ, φ), in f64.
pub fn directional_albedo(base: f32, metallic: f32, roughness: f32, mu: f32) -> f32 {
    let v = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let n = 192;
    let mut sum = 0f64;
    for i in 0..n {
        let ct = (i as f32 + 0.5) / n as f32;
        let st = (1.0 - ct * ct).sqrt();
        for j in 0..2 * n {
            let phi = (j as f32 + 0.5) / (2 * n) as f32 * std::f32::consts::TAU;
            let l = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
            // f cos dω = (f cos / cos) · cos dθ... with d(cos θ) dφ = dω / sin... here
            // dω = d(cos θ) dφ, so the integrand is f cos.
            sum += brdf_cos(base, metallic, roughness, v, l) as f64;
        }
    }
    (sum * (1.0 / n as f64) * (std::f64::consts::TAU / (2 * n) as f64)) as f32
}

/// Adds `KHR_lights_punctual` light definitions (JSON objects) to a built model and places
/// light `i` on node `nodes[i]`.
pub fn add_lights(model: &mut lucent_scene::Model, lights: &[(u32, serde_json::Value)]) {
    let defs: Vec<serde_json::Value> = lights.iter().map(|(_, l)| l.clone()).collect();
    let doc = &mut model.doc;
    doc.extensions = Some(
        serde_json::from_value(serde_json::json!({ "KHR_lights_punctual": { "lights": defs } }))
            .expect("valid lights"),
    );
    for (i, (node, _)) in lights.iter().enumerate() {
        doc.nodes[*node as usize].extensions = Some(
            serde_json::from_value(serde_json::json!({ "KHR_lights_punctual": { "light": i } }))
                .expect("valid node light"),
        );
    }
    doc.extensions_used.push("KHR_lights_punctual".to_owned());
}

/// Adds a material given as glTF JSON; returns its index.
pub fn add_material_json(b: &mut lucent_scene::builder::ModelBuilder, m: serde_json::Value) -> u32 {
    let doc = b.doc_mut();
    doc.materials
        .push(serde_json::from_value(m).expect("valid material"));
    (doc.materials.len() - 1) as u32
}

/// An orthographic camera at `eye` looking straight down (−Y), image up = world −Z, covering
/// ±`half` world units.
pub fn top_down_camera(eye: Vec3, half: f32) -> lucent_render::view::Camera {
    let world_from_camera = Mat4::from_cols(
        Vec4::new(1.0, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 0.0, -1.0, 0.0),
        Vec4::new(0.0, 1.0, 0.0, 0.0),
        eye.extend(1.0),
    );
    lucent_render::view::Camera {
        world_from_camera,
        projection: lucent_render::view::Projection::Orthographic {
            xmag: half,
            ymag: half,
            znear: 0.01,
            zfar: 100.0,
        },
    }
}

/// World XZ of the pixel centre (x, y) under a top-down camera.
pub fn ground_xz(s: &PathTraceSettings, x: u32, y: u32) -> (f32, f32) {
    let (o, _) = camera_ray(s, x as f32 + 0.5, y as f32 + 0.5);
    (o.x, o.z)
}
