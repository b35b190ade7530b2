//! The benchmark entry point runs on a small synthetic scene and reports sane numbers.

mod common;

#[test]
fn bench_gpu_reports_builds_and_uploads() {
    let ctx = common::context();
    let report = lucent_render::bench_gpu(&ctx, 600).unwrap();
    let json = serde_json::to_string_pretty(&report).unwrap();
    eprintln!("{json}");
    assert!(
        report.render_nodes.abs_diff(600) <= 60,
        "about 600 render nodes: {}",
        report.render_nodes
    );
    assert!(report.ray_tracing);
    assert_eq!(report.blas_count, report.render_primitives);
    assert!(report.blas_triangles > 0 && report.blas_triangles_per_s > 0.0);
    assert!(report.tlas_build_ms > 0.0 && report.tlas_update_ms > 0.0);
    assert_eq!(report.surgical_edits, 100.min(report.render_nodes / 10));
    assert!(!report.surgical_sync.render_nodes_full);
    assert_eq!(report.full_upload.bytes, report.render_nodes as u64 * 144);
    assert!(report.surgical_upload.bytes < report.full_upload.bytes);
    assert_eq!(
        report.surgical_upload.bytes,
        report.surgical_upload.entries as u64 * 144
    );
    assert_eq!(
        report.surgical_sync.render_node_bytes,
        report.surgical_upload.bytes
    );
    assert_eq!(report.surgical_sync.blas_built, 0);
    common::finish(ctx);
}

/// `bench_deform` on a skinned corpus model posed frame by frame (joint rotations growing with
/// the frame, like an animation leaving the bind pose): every frame deforms, refits (or, past
/// the limit, rebuilds) and updates the TLAS; the refit-versus-rebuild trace costs are measured.
#[test]
fn bench_deform_times_dispatch_refit_and_tlas_per_frame() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let name = std::env::var("LUCENT_BENCH_DEFORM_MODEL").unwrap_or_else(|_| "CesiumMan".into());
    let frames: usize = std::env::var("LUCENT_BENCH_DEFORM_FRAMES")
        .ok()
        .and_then(|f| f.parse().ok())
        .unwrap_or(12);
    let mut scene =
        lucent_scene::Scene::load(&corpus.model(&name).path, &Default::default()).unwrap();
    let joints: Vec<(usize, lucent_scene::Trs)> = scene
        .model()
        .doc
        .skins
        .iter()
        .flat_map(|s| s.joints.iter().map(|j| j.value()))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .map(|n| (n, lucent_scene::Trs::of_node(&scene.model().doc.nodes[n])))
        .collect();
    let mut pose = |scene: &mut lucent_scene::Scene, f: usize| -> lucent_scene::Result<()> {
        for (i, (n, rest)) in joints.iter().enumerate() {
            let axis = [glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z][i % 3];
            let q = glam::Quat::from_array(rest.rotation)
                * glam::Quat::from_axis_angle(axis, 0.06 * (f + 1) as f32);
            scene.set_node_trs(
                *n,
                lucent_scene::Trs {
                    rotation: q.normalize().to_array(),
                    ..*rest
                },
            )?;
        }
        scene.update_world_matrices();
        Ok(())
    };
    let ctx = common::context();
    let report =
        lucent_render::bench_deform(&ctx, &mut scene, frames, true, true, &mut pose).unwrap();
    eprintln!("{}", serde_json::to_string(&report).unwrap());
    assert_eq!(report.frames.len(), frames);
    assert!(report.deformations > 0 && report.deformed_vertices > 0);
    let limit = report.max_blas_refits_before_rebuild as usize;
    for (f, fr) in report.frames.iter().enumerate() {
        assert_eq!(fr.deformed, report.deformations, "frame {f}");
        assert_eq!(fr.vertices, report.deformed_vertices, "frame {f}");
        // The mirror's first build counts as the build: refits 1..=limit, then a rebuild.
        let rebuild = (f + 1) % (limit + 1) == 0;
        let each = report.deformations;
        assert_eq!(
            (fr.blas_refit, fr.blas_rebuilt),
            if rebuild { (0, each) } else { (each, 0) },
            "frame {f}"
        );
        assert_ne!(fr.tlas_op, lucent_render::TlasOp::None, "frame {f}");
        assert!(fr.upload_bytes > 0 && fr.dispatch_ms > 0.0 && fr.blas_ms > 0.0);
    }
    let q = report.quality.as_ref().expect("lavapipe has ray queries");
    assert_eq!(q.refit_only_ms.len(), frames);
    assert_eq!(q.rebuilt_ms.len(), frames);
    for (f, (a, b)) in q.refit_only_ms.iter().zip(&q.rebuilt_ms).enumerate() {
        eprintln!(
            "frame {f}: trace {a:.3} ms refit-only, {b:.3} ms rebuilt ({:.2}x)",
            a / b
        );
    }
    eprintln!(
        "BLAS refit {:.3} ms, rebuild {:.3} ms per frame; dispatch {:.3} ms, TLAS {:.3} ms",
        q.refit_ms, q.rebuild_ms, report.mean_dispatch_ms, report.mean_tlas_ms
    );
    common::finish(ctx);
}
