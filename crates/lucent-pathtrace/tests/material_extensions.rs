//! Each material extension the path tracer renders changes the image of the Khronos test model
//! made for it: the model is rendered as it is and with the extension removed from every
//! material, and the two images must differ: the mean absolute difference of their pixels'
//! colours, over the pixels the model covers, relative to their mean luminance, must exceed a
//! stated amount (`lucent_testdata::LEAST_CHANGE`). An extension that is parsed but ignored gives two identical images (the
//! renders are deterministic), so each case fails if its extension stops being used.

mod common;

use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment, Frame, NO_HIT};
use lucent_scene::{doc, Scene};

fn render(ctx: &lucent_vk::Context, scene: Scene, camera: Camera, name: &str) -> Frame {
    let mut rig = common::Rig::new(ctx, scene);
    let settings = PathTraceSettings {
        width: 40,
        height: 40,
        camera,
        environment: Environment::Sky,
        spp: 16,
        max_bounces: 4,
        seed: 3,
        ..Default::default()
    };
    let frame = rig.render(ctx, &settings);
    common::dump(&frame, name);
    rig.destroy(ctx);
    frame
}

#[test]
fn each_rendered_material_extension_changes_its_test_model() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let ctx = common::context();
    let mut failures = Vec::new();
    for &(rel, extension) in lucent_testdata::MATERIAL_EXTENSION_MODELS {
        let path = corpus.file(rel);
        let with = Scene::load(&path, &Default::default()).expect("corpus model loads");
        let camera = Camera::framing(&with, 1.0);
        let mut model = with.model().clone();
        let mut stripped = 0;
        for m in &mut model.doc.materials {
            stripped += doc::remove_extension(&mut m.extensions, extension).is_some() as usize;
        }
        assert!(stripped > 0, "{rel}: no material uses {extension}");
        model.doc.extensions_required.retain(|e| e != extension);
        let without = Scene::new(model).expect("the model without the extension");
        let short = rel.split('/').next().unwrap_or("model");
        let a = render(&ctx, with, camera, &format!("ext_{short}_with"));
        let b = render(&ctx, without, camera, &format!("ext_{short}_without"));
        let change = lucent_testdata::relative_change(&a.color, &b.color, |i| {
            a.id[i] != NO_HIT || b.id[i] != NO_HIT
        });
        eprintln!("{rel}: {extension} changes the image by {change:.4}");
        if change < lucent_testdata::LEAST_CHANGE {
            failures.push(format!(
                "{rel}: {extension} changes the image by {change:.4}"
            ));
        }
        common::assert_clean_so_far(&ctx);
    }
    common::finish(ctx);
    assert!(failures.is_empty(), "{failures:#?}");
}
