//! Decoded triangle lists are in spatial order — the order acceleration structures are built
//! from — and hold exactly the file's triangles: checked on ToyCar, whose file order jumps
//! around the car (the cause of its slow path tracing), against the index accessor read
//! directly.

use glam::Vec3;
use lucent_scene::{accessor, geometry, LoadOptions};

/// Mean distance between the centroids of consecutive triangles, over the diagonal of the
/// positions' bounds: near 0 when the list walks through space, large when it jumps.
fn mean_step(positions: &[[f32; 3]], indices: &[u32]) -> f64 {
    let centroids: Vec<Vec3> = indices
        .chunks_exact(3)
        .map(|t| {
            t.iter()
                .map(|&i| Vec3::from(positions[i as usize]))
                .sum::<Vec3>()
                / 3.0
        })
        .collect();
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(Vec3::from(*p)), hi.max(Vec3::from(*p))),
    );
    let steps: f64 = centroids
        .windows(2)
        .map(|w| f64::from(w[0].distance(w[1])))
        .sum();
    steps / (centroids.len() - 1) as f64 / f64::from((hi - lo).length())
}

/// Each triangle with its corners rotated to start at the smallest index (winding kept).
fn canonical(indices: &[u32]) -> Vec<[u32; 3]> {
    let mut out: Vec<[u32; 3]> = indices
        .chunks_exact(3)
        .map(|t| {
            let k = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect();
    out.sort_unstable();
    out
}

#[test]
fn toy_car_triangles_are_decoded_in_spatial_order_and_none_is_lost() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let model =
        lucent_scene::load(&corpus.model("ToyCar").path, &LoadOptions::default()).expect("loads");
    let mut checked = 0;
    for (m, mesh) in model.doc.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let file = accessor::read_u32(&model, prim.indices.expect("indexed").value())
                .expect("indices read");
            let g = geometry::decode(&model, m, p, None).expect("decodes");
            assert_eq!(
                canonical(&g.indices),
                canonical(&file),
                "mesh {m}: other triangles"
            );
            let (before, after) = (
                mean_step(&g.positions, &file),
                mean_step(&g.positions, &g.indices),
            );
            eprintln!(
                "mesh {m}: {} triangles, mean step {before:.4} in the file, {after:.4} decoded",
                file.len() / 3
            );
            // A walk through space steps 0.004 to 0.011 on these meshes (measured), the
            // file's orders 0.17 to 0.22, as random orders do: 0.03 keeps room for both.
            assert!(
                after < 0.03,
                "mesh {m}: decoded triangles step {after:.4} of the diagonal"
            );
            assert!(
                after <= before,
                "mesh {m}: decoded order {after:.4}, file {before:.4}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 3, "ToyCar's three primitives");
}
