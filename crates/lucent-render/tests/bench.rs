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
