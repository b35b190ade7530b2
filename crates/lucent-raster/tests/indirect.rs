//! Indirect draws (a few `vkCmdDrawIndexedIndirect` calls per frame) render exactly what one
//! `vkCmdDrawIndexed` per render node renders: colour and every AOV, bit for bit, on models
//! with many render nodes, both facings, double-sided and blended materials, and on the demo,
//! whose sun draws three shadow cascades.

mod common;

use common::Rig;
use lucent_raster::RasterSettings;
use lucent_render::view::Camera;

#[test]
fn indirect_draws_render_the_same_frames_as_one_draw_per_render_node() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let files = [
        "2CylinderEngine/glTF-Binary/2CylinderEngine.glb",
        "SimpleInstancing/glTF-Binary/SimpleInstancing.glb",
        "AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb",
    ];
    let models = files.iter().map(|model| {
        let loaded = lucent_scene::load(corpus.file(model), &Default::default())
            .unwrap_or_else(|e| panic!("{model}: {e}"));
        (*model, loaded)
    });
    let demo = std::iter::once(("demo", lucent_scene::demo::demo_model()));
    for (model, loaded) in models.chain(demo) {
        let mut rig = Rig::new(loaded);
        assert!(
            rig.raster.draws_indirect(&rig.ctx),
            "lavapipe has multiDrawIndirect and drawIndirectFirstInstance"
        );
        let camera = Camera::framing(&rig.scene, 1.5);
        let settings = RasterSettings {
            msaa_samples: 1,
            ..RasterSettings::new(96, 64, camera)
        };
        let indirect = rig.render(&settings);
        rig.raster.set_indirect_draws(false);
        let direct = rig.render(&settings);
        assert!(
            direct.id.iter().any(|&i| i != lucent_render::view::NO_HIT),
            "{model}: the frame shows the model"
        );
        assert_eq!(indirect.id, direct.id, "{model}: id AOV");
        assert_eq!(indirect.material, direct.material, "{model}: material AOV");
        assert_eq!(
            indirect.primitive, direct.primitive,
            "{model}: primitive AOV"
        );
        // Compared as bits: a NaN would make equal frames unequal, and -0 equal to 0.
        let bits = |f: &lucent_render::view::Frame| -> Vec<u32> {
            let colour = f.color.iter().flatten();
            let rest = f.normal.iter().chain(&f.albedo).flatten();
            colour
                .chain(rest)
                .chain(&f.depth)
                .map(|v| v.to_bits())
                .collect()
        };
        assert!(
            bits(&indirect) == bits(&direct),
            "{model}: colour, normal, albedo or depth differ between indirect and direct draws"
        );
        rig.finish();
    }
}
