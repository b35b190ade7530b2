//! Helpers shared by the rasterizer's integration tests: validated contexts, the clean-teardown
//! check, small scene builders. The corpus comes from `lucent_testdata`.
#![allow(dead_code, unused_imports)]

use glam::Vec3;
use lucent_raster::{RasterRenderer, RasterSettings};
use lucent_render::view::{Camera, Environment, Frame};
use lucent_render::GpuScene;
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::{doc, Model, Scene};
use lucent_vk::{Context, ContextConfig, ValidationMessage};

/// A validated context (synchronization validation too unless LUCENT_SYNC_VALIDATE=0).
pub fn context() -> Context {
    lucent_vk::testing::validated_context(lucent_vk::testing::validated_config(
        "lucent-raster-tests",
    ))
}

pub use lucent_vk::testing::assert_clean_so_far;

pub use lucent_vk::testing::finish_clean as finish;

/// Everything a test needs to render a scene.
pub struct Rig {
    pub ctx: Context,
    pub scene: Scene,
    pub gpu: GpuScene,
    pub raster: RasterRenderer,
}

impl Rig {
    pub fn new(model: Model) -> Rig {
        let ctx = context();
        let mut scene = Scene::new(model).expect("scene flattens");
        let gpu = GpuScene::new(&ctx, &mut scene).expect("GPU scene");
        let raster = RasterRenderer::new(&ctx).expect("rasterizer");
        Rig {
            ctx,
            scene,
            gpu,
            raster,
        }
    }

    pub fn render(&mut self, settings: &RasterSettings) -> Frame {
        self.raster
            .render(&self.ctx, &self.gpu, &self.scene, settings)
            .expect("render")
    }

    /// Push scene edits to the GPU.
    pub fn sync(&mut self) {
        self.scene.update_world_matrices();
        self.gpu
            .update_scene_changes(&self.ctx, &mut self.scene)
            .expect("sync");
    }

    /// Tear down and assert a clean context.
    pub fn finish(self) {
        self.raster.destroy(&self.ctx);
        self.gpu.destroy(&self.ctx);
        finish(self.ctx);
    }
}

/// Settings with a plain environment and no MSAA (exact per-pixel values).
pub fn settings(w: u32, h: u32, camera: Camera, env: Environment) -> RasterSettings {
    RasterSettings {
        width: w,
        height: h,
        camera,
        environment: env,
        msaa_samples: 1,
        shadow_map_size: lucent_raster::DEFAULT_SHADOW_MAP_SIZE,
    }
}

/// Add a material from glTF JSON; returns its index.
pub fn add_material(b: &mut ModelBuilder, m: serde_json::Value) -> u32 {
    let doc = b.doc_mut();
    doc.materials
        .push(serde_json::from_value(m).expect("valid material"));
    (doc.materials.len() - 1) as u32
}

/// Add KHR_lights_punctual lights (JSON definitions) placed by new root nodes with the given
/// TRS; returns the node indices.
pub fn add_lights(
    b: &mut ModelBuilder,
    lights: &[(serde_json::Value, lucent_scene::Trs)],
) -> Vec<u32> {
    let mut nodes = Vec::new();
    for (i, (_, trs)) in lights.iter().enumerate() {
        let n = b.add_node(&format!("Light{i}"), None, *trs);
        b.doc_mut().nodes[n as usize].extensions = Some(
            serde_json::from_value(serde_json::json!({ "KHR_lights_punctual": { "light": i } }))
                .expect("node light"),
        );
        nodes.push(n);
    }
    let defs: Vec<_> = lights.iter().map(|(d, _)| d.clone()).collect();
    let doc = b.doc_mut();
    doc.extensions = Some(
        serde_json::from_value(serde_json::json!({ "KHR_lights_punctual": { "lights": defs } }))
            .expect("lights"),
    );
    doc.extensions_used.push("KHR_lights_punctual".to_owned());
    nodes
}

/// A plane mesh of half size `half` facing +Y with material `material`.
pub fn add_plane(b: &mut ModelBuilder, half: f32, material: Option<u32>) -> u32 {
    let geo = b.add_mesh_geometry(&MeshData::plane(half));
    b.add_mesh("Plane", &[(geo, material)])
}

/// An orthographic camera at `eye` looking at `target`, showing `half` units each side.
pub fn ortho(eye: Vec3, target: Vec3, half: f32) -> Camera {
    let c = Camera::look_at(eye, target, 1.0, 0.01, Some(100.0));
    Camera {
        projection: lucent_render::view::Projection::Orthographic {
            xmag: half,
            ymag: half,
            znear: 0.01,
            zfar: 100.0,
        },
        ..c
    }
}

/// Pixel index of (x, y).
pub fn px(frame: &Frame, x: u32, y: u32) -> usize {
    (y * frame.width + x) as usize
}

/// The JSON root type (re-exported for tests that edit documents).
pub type Root = doc::Root;

/// With `LUCENT_RASTER_DUMP=dir`, write the frame's colour (clamped, sRGB-ish gamma) as a PNG.
pub fn dump(frame: &Frame, name: &str) {
    let Ok(dir) = std::env::var("LUCENT_RASTER_DUMP") else {
        return;
    };
    let bytes: Vec<u8> = frame
        .color
        .iter()
        .flat_map(|c| {
            let g = |v: f32| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8;
            [g(c[0]), g(c[1]), g(c[2]), 255]
        })
        .collect();
    let path = std::path::Path::new(&dir).join(format!("{name}.png"));
    image::save_buffer(
        &path,
        &bytes,
        frame.width,
        frame.height,
        image::ColorType::Rgba8,
    )
    .expect("write png");
}
