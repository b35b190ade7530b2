//! Each material extension the rasterizer renders changes the image of the Khronos test model
//! made for it: the model is rendered as it is and with the extension removed from every
//! material, and the two images must differ: the mean absolute difference of their pixels'
//! colours, over the pixels the model covers, relative to their mean luminance, must exceed a
//! stated amount (`lucent_testdata::LEAST_CHANGE`). An extension that is parsed but ignored gives two identical images (the
//! renders are deterministic), so each case fails if its extension stops being used.

mod common;

use lucent_raster::RasterSettings;
use lucent_render::view::{Camera, Frame, NO_HIT};
use lucent_scene::{doc, Scene};

fn render(scene: Scene, camera: Camera, name: &str) -> Frame {
    let mut rig = common::Rig::new(scene.model().clone());
    let frame = rig.render(&RasterSettings::new(64, 64, camera));
    common::dump(&frame, name);
    rig.finish();
    frame
}

#[test]
fn each_rendered_material_extension_changes_its_test_model() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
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
        let a = render(with, camera, &format!("ext_{short}_with"));
        let b = render(without, camera, &format!("ext_{short}_without"));
        let change = lucent_testdata::relative_change(&a.color, &b.color, |i| {
            a.id[i] != NO_HIT || b.id[i] != NO_HIT
        });
        eprintln!("{rel}: {extension} changes the image by {change:.4}");
        if change < lucent_testdata::LEAST_CHANGE {
            failures.push(format!(
                "{rel}: {extension} changes the image by {change:.4}"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A cylinder lying along X under the sky, seen from the side, with `material`.
fn cylinder_with(material: serde_json::Value) -> lucent_scene::Model {
    let mut b = lucent_scene::builder::ModelBuilder::new();
    let mat = common::add_material(&mut b, material);
    let geo = b.add_mesh_geometry(&lucent_scene::builder::MeshData::cylinder_x(1.0, 1.0, 64));
    let mesh = b.add_mesh("Cylinder", &[(geo, Some(mat))]);
    let node = b.add_node("Cylinder", Some(mesh), lucent_scene::Trs::default());
    b.add_scene("Scene", &[node]);
    b.build()
}

fn render_cylinder(material: serde_json::Value) -> Frame {
    let mut rig = common::Rig::new(cylinder_with(material));
    let camera = common::ortho(glam::Vec3::new(0.0, 1.0, 4.0), glam::Vec3::ZERO, 1.3);
    let frame = rig.render(&common::settings(
        48,
        48,
        camera,
        lucent_render::view::Environment::Sky,
    ));
    rig.finish();
    frame
}

fn max_difference(a: &Frame, b: &Frame) -> f32 {
    a.color
        .iter()
        .zip(&b.color)
        .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
        .fold(0.0, f32::max)
}

/// KHR_materials_pbrSpecularGlossiness with F0 0.04 is the metallic-roughness dielectric with
/// roughness = 1 - glossiness (the extension's own definition): the two render alike. A
/// brighter specular colour then changes the picture.
#[test]
fn specular_glossiness_renders_as_its_metallic_roughness_equivalent() {
    let diffuse = [0.8, 0.2, 0.1, 1.0];
    let spec_gloss = |specular: f32| {
        serde_json::json!({"extensions": {"KHR_materials_pbrSpecularGlossiness": {
            "diffuseFactor": diffuse, "specularFactor": [specular, specular, specular],
            "glossinessFactor": 0.6}}})
    };
    let metal_rough = serde_json::json!({"pbrMetallicRoughness": {
        "baseColorFactor": diffuse, "metallicFactor": 0.0, "roughnessFactor": 0.4}});
    let a = render_cylinder(spec_gloss(0.04));
    let b = render_cylinder(metal_rough);
    let c = render_cylinder(spec_gloss(0.5));
    let same = max_difference(&a, &b);
    let brighter = max_difference(&a, &c);
    eprintln!(
        "specular-glossiness vs metallic-roughness: {same}; specular 0.5 vs 0.04: {brighter}"
    );
    assert!(same < 1e-3, "{same}");
    assert!(brighter > 0.1, "{brighter}");
}
