mod common;
use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment};
use lucent_scene::Scene;

fn rate(ctx: &lucent_vk::Context, scene: Scene, label: &str, bounces: u32) -> f64 {
    let camera = Camera::framing(&scene, 1.0);
    let mut rig = common::Rig::new(ctx, scene);
    let s = PathTraceSettings { width: 32, height: 32, camera, environment: Environment::Sky, spp: 1, max_bounces: bounces, ..Default::default() };
    let _ = rig.render(ctx, &s);
    let f = rig.render(ctx, &s);
    common::dump(&f, label);
    let r = rig.pt.last_stats().samples_per_second;
    eprintln!("RESULT {label} bounces {bounces}: {r:.0}");
    rig.destroy(ctx);
    r
}

#[test]
fn scratch() {
    let corpus = lucent_testdata::corpus().unwrap();
    let ctx = common::context();
    let which = std::env::var("WHICH").unwrap_or_default();
    for name in which.split(',') {
        let (name, variant) = name.split_once(':').unwrap_or((name, ""));
        let mut model = lucent_scene::load(&corpus.model(name).path, &Default::default()).unwrap();
        match variant {
            "unscaled" => for n in &mut model.doc.nodes { if n.mesh.is_some() { n.scale = Some([1.0,1.0,1.0]); } },
            "nomat" => for m in &mut model.doc.meshes { for p in &mut m.primitives { p.material = None; } },
            "body" => { model.doc.scenes[0].nodes.retain(|n| n.value() == 0); },
            _ => {}
        }
        let scene = Scene::new(model).unwrap();
        for b in [0, 1, 4] { rate(&ctx, Scene::new(scene.model().clone()).unwrap(), &format!("{name}-{variant}"), b); }
    }
    common::finish(ctx);
}
