//! Without ray tracing the path tracer refuses with a typed error the CLI can report.

mod common;

use lucent_pathtrace::{PathTraceError, PathTracer};
use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::{Context, ContextConfig};

#[test]
fn a_context_without_ray_tracing_is_a_clear_error() {
    let ctx = Context::new(&ContextConfig {
        app_name: "lucent-pathtrace-tests".into(),
        validation: true,
        ray_tracing: false,
        ..Default::default()
    })
    .unwrap();
    assert!(!ctx.ray_tracing());
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    match PathTracer::new(&ctx, &gpu) {
        Err(e @ PathTraceError::RayTracingUnavailable(_)) => {
            let msg = e.to_string();
            assert!(msg.contains("ray tracing"), "{msg}");
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(pt) => {
            pt.destroy(&ctx);
            panic!("a path tracer without ray tracing");
        }
    }
    gpu.destroy(&ctx);
    common::finish(ctx);
}
