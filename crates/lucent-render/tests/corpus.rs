//! Every loadable corpus model gets a GPU mirror that the validator finds in sync, with one
//! TLAS instance per render node and BLAS only for triangle primitives.

mod common;

use std::time::Instant;

use lucent_render::gpu_types::topology;
use lucent_render::GpuScene;
use lucent_scene::Scene;

#[test]
fn every_corpus_model_builds_a_validated_mirror() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let models: Vec<_> = corpus.loadable().collect();
    assert!(
        models.len() >= 40,
        "manifest lists {} loadable models",
        models.len()
    );
    let ctx = common::context();
    let start = Instant::now();
    let mut failures = Vec::new();
    for m in models.iter().copied() {
        let t = Instant::now();
        let mut scene = Scene::load(&m.path, &Default::default()).expect("loads");
        let load_ms = t.elapsed().as_millis();
        let t = Instant::now();
        let gpu = match GpuScene::new(&ctx, &mut scene) {
            Ok(g) => g,
            Err(e) => {
                failures.push(format!("{}: GpuScene::new failed: {e}", m.name));
                continue;
            }
        };
        let build_ms = t.elapsed().as_millis();
        let mismatches = gpu.validate(&ctx, &scene).expect("validate");
        if !mismatches.is_empty() {
            failures.push(format!(
                "{}: {} mismatches, first: {}",
                m.name,
                mismatches.len(),
                mismatches[0]
            ));
        }
        let instances = gpu.read_tlas_instances(&ctx).expect("read instances");
        if instances.len() != scene.render_nodes().len() || instances.len() != m.render_nodes {
            failures.push(format!(
                "{}: {} instances, {} render nodes, manifest {}",
                m.name,
                instances.len(),
                scene.render_nodes().len(),
                m.render_nodes
            ));
        }
        // Points and lines stay out of the BLAS; hidden nodes have mask 0.
        let records = gpu.geometry().records();
        for (i, (inst, rn)) in instances.iter().zip(scene.render_nodes()).enumerate() {
            let r = &records[rn.render_prim as usize];
            let traceable = r.topology == topology::TRIANGLES && r.index_count >= 3;
            if (inst.blas_address != 0) != traceable || (inst.mask() != 0) != rn.is_visible() {
                failures.push(format!(
                    "{}: instance {i} BLAS {:#x} mask {:#x}, topology {}, visible {}",
                    m.name,
                    inst.blas_address,
                    inst.mask(),
                    r.topology,
                    rn.is_visible()
                ));
            }
        }
        eprintln!(
            "{:<32} {:>5} render nodes {:>4} prims {:>3} textures  load {load_ms:>5} ms  gpu {build_ms:>5} ms{}",
            m.name,
            scene.render_nodes().len(),
            scene.render_primitives().len(),
            gpu.textures().len(),
            if gpu.warnings().is_empty() {
                String::new()
            } else {
                format!("  warnings: {:?}", gpu.warnings())
            }
        );
        gpu.destroy(&ctx);
        common::assert_clean_so_far(&ctx);
    }
    eprintln!(
        "corpus: {} models in {:.1} s",
        models.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "failures:\n{}", failures.join("\n"));
    common::finish(ctx);
}
