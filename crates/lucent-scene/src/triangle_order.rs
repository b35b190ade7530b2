//! The order in which a primitive's triangles reach the GPU: along a Morton (Z-order) curve
//! through their centroids, so that triangles near each other in the list are near each other
//! in space.
//!
//! Why: a driver builds a bottom-level acceleration structure from the triangles in the order
//! it is given them, and how good the tree is can depend on that order. Mesa's lavapipe builds
//! trees so poor from an order that jumps around the mesh that rays test most of it: ToyCar's
//! car body, whose file order is incoherent, traced about 100 times slower than the same
//! triangles sorted (`docs/BENCHMARKS.md`), and shuffling DamagedHelmet's triangles made it
//! 12 times slower. Sorting every triangle list once, on the CPU, makes the path tracer's cost
//! independent of how an exporter happened to order its triangles.
//!
//! Only the order of whole triangles changes: each keeps its three corners in order (its
//! winding, so its facing), vertices keep their indices, and the sort is stable, so equal codes
//! keep the file's order and the result is the same on every run.

/// Bits per axis of the Morton code (3 × 21 = 63 bits).
const BITS: u32 = 21;

/// `indices` (a triangle list) with its triangles sorted along the Morton curve of their
/// centroids over the centroids' bounds. A triangle naming a vertex that does not exist, or
/// whose centroid is not finite, cannot be placed: it takes the first code (with the triangles
/// at the low corner). A trailing partial triangle is dropped, as a triangle list has none.
pub fn spatially_ordered(positions: &[[f32; 3]], indices: &[u32]) -> Vec<u32> {
    let triangles: Vec<[u32; 3]> = indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    let centroids: Vec<Option<glam::Vec3>> =
        triangles.iter().map(|t| centroid(positions, t)).collect();
    let (lo, hi) = bounds(centroids.iter().flatten());
    let mut keyed: Vec<(u64, usize)> = centroids
        .iter()
        .enumerate()
        .map(|(i, c)| (c.map_or(0, |c| morton(c, lo, hi)), i))
        .collect();
    // (code, file position) pairs are all distinct: an unstable sort of them is stable in code.
    keyed.sort_unstable();
    keyed.iter().flat_map(|&(_, i)| triangles[i]).collect()
}

fn centroid(positions: &[[f32; 3]], t: &[u32; 3]) -> Option<glam::Vec3> {
    let mut sum = glam::Vec3::ZERO;
    for &i in t {
        sum += glam::Vec3::from(*positions.get(i as usize)?);
    }
    let c = sum / 3.0;
    c.is_finite().then_some(c)
}

fn bounds<'a>(points: impl Iterator<Item = &'a glam::Vec3>) -> (glam::Vec3, glam::Vec3) {
    points.fold(
        (glam::Vec3::splat(f32::MAX), glam::Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The Morton code of `p` in the box `lo..hi` (a flat axis maps to 0).
fn morton(p: glam::Vec3, lo: glam::Vec3, hi: glam::Vec3) -> u64 {
    let cells = ((1u32 << BITS) - 1) as f32;
    let axis = |v: f32, lo: f32, hi: f32| {
        let extent = hi - lo;
        let unit = if extent > 0.0 { (v - lo) / extent } else { 0.0 };
        spread((unit.clamp(0.0, 1.0) * cells) as u64)
    };
    (axis(p.x, lo.x, hi.x) << 2) | (axis(p.y, lo.y, hi.y) << 1) | axis(p.z, lo.z, hi.z)
}

/// The low 21 bits of `v` spread out to every third bit.
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_puts_each_bit_three_places_apart() {
        for bit in 0..BITS {
            assert_eq!(spread(1 << bit), 1 << (3 * bit), "bit {bit}");
        }
        assert_eq!(spread(u64::MAX), 0x1249_2492_4924_9249);
    }

    #[test]
    fn triangles_along_a_line_come_out_in_order_with_their_corners() {
        // Four triangles along +X, given out of order: 2, 0, 3, 1.
        let mut positions = Vec::new();
        for x in [2.0, 0.0, 3.0, 1.0] {
            positions.extend([[x, 0.0, 0.0], [x + 0.5, 0.0, 0.0], [x, 0.5, 0.0]]);
        }
        let indices: Vec<u32> = (0..12).collect();
        let ordered = spatially_ordered(&positions, &indices);
        assert_eq!(ordered, vec![3, 4, 5, 9, 10, 11, 0, 1, 2, 6, 7, 8]);
    }

    #[test]
    fn unplaceable_triangles_go_to_the_start_and_nothing_is_lost() {
        // A far out, C with a vertex that is not finite, B at the origin, D naming a vertex
        // that does not exist, and a partial triangle.
        let positions = [
            [5.0, 0.0, 0.0],
            [6.0, 0.0, 0.0],
            [5.0, 1.0, 0.0],
            [f32::NAN; 3],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let indices = [0, 1, 2, 0, 1, 3, 4, 5, 6, 4, 5, 9, 2, 1];
        let ordered = spatially_ordered(&positions, &indices);
        assert_eq!(ordered, vec![0, 1, 3, 4, 5, 6, 4, 5, 9, 0, 1, 2]);
        assert!(spatially_ordered(&positions, &[]).is_empty());
    }
}
