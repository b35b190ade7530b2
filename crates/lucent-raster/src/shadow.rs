//! Shadow maps of the punctual lights: which lights get layers of the shadow depth array and
//! each layer's light-space matrix (`ShadowBlock` in `shaders/shadow_block.glsl`, std140).
//!
//! - A directional light gets [`CASCADES`] orthographic layers, one per slice of the camera's
//!   view depth (split between logarithmic and uniform, as in practical split schemes), each
//!   fitted to its slice of the frustum and to the scene's world bounds, with the depth range
//!   of the whole scene so every caster is in it.
//! - A spot light gets one perspective layer down its cone; a point light six 90° faces.
//!   Their far plane is the light's range, or the farthest corner of the scene bounds.
//! - The first [`MAX_SHADOW_LIGHTS`] light indices may cast shadows, while layers last
//!   ([`MAX_SHADOW_LAYERS`]); the rest light unshadowed.

use std::mem::size_of;

use bytemuck::{Pod, Zeroable};
use glam::camera::rh::{proj::directx, view::look_to_mat4};
use glam::{Mat4, Vec3, Vec4Swizzles};
use lucent_render::gpu_types::light_type;
use lucent_render::GltfLight;

/// Lights (by index) that may cast shadows.
pub(crate) const MAX_SHADOW_LIGHTS: usize = 8;
/// Layers of the shadow depth array.
pub(crate) const MAX_SHADOW_LAYERS: usize = 24;
/// Cascades of a directional light.
pub(crate) const CASCADES: usize = 3;
/// The axes of a point light's cube faces, in layer order: `shadowLayer` in
/// `shaders/lighting.glsl` picks face 0..5 by the major axis of P − light in this order.
const CUBE_FACES: [Vec3; 6] = [
    Vec3::X,
    Vec3::NEG_X,
    Vec3::Y,
    Vec3::NEG_Y,
    Vec3::Z,
    Vec3::NEG_Z,
];
/// Weight of the logarithmic split against the uniform one.
const LOG_SPLIT: f32 = 0.75;

/// One layer: world to light clip space (depth 0..1) and its texel size.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct ShadowLayer {
    pub view_proj: [f32; 16],
    /// x: world size of a texel (orthographic) or its size per unit of distance
    /// (perspective); y: 1 for perspective.
    pub texel: [f32; 4],
}

/// Mirror of `ShadowBlock`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct ShadowUniforms {
    /// View depth where each cascade ends.
    pub cascade_ends: [f32; 4],
    /// x: map size; y: layers in use.
    pub info: [u32; 4],
    /// Per light index: first layer, layer count (0: unshadowed).
    pub lights: [[i32; 4]; MAX_SHADOW_LIGHTS],
    pub layers: [ShadowLayer; MAX_SHADOW_LAYERS],
}

const _: () =
    assert!(size_of::<ShadowUniforms>() == 32 + 16 * MAX_SHADOW_LIGHTS + 80 * MAX_SHADOW_LAYERS);

impl ShadowUniforms {
    /// Layers the frame renders.
    pub fn layer_count(&self) -> u32 {
        self.info[1]
    }
}

/// What the camera sees, for fitting cascades.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraView {
    pub view_proj: Mat4,
    pub position: Vec3,
    pub forward: Vec3,
    pub znear: f32,
    pub zfar: Option<f32>,
}

/// Plan the layers of `lights` over a scene within `bounds` (world min, max) for maps of
/// `size` texels.
pub(crate) fn plan(
    lights: &[GltfLight],
    bounds: Option<(Vec3, Vec3)>,
    camera: &CameraView,
    size: u32,
) -> ShadowUniforms {
    let mut u = ShadowUniforms::zeroed();
    u.info[0] = size;
    let (Some(bounds), true) = (bounds, size > 0) else {
        return u;
    };
    let corners = box_corners(bounds);
    let mut used = 0usize;
    for (i, l) in lights.iter().enumerate().take(MAX_SHADOW_LIGHTS) {
        if l.visible == 0 || l.intensity <= 0.0 {
            continue;
        }
        let layers: Vec<ShadowLayer> = match l.light_type {
            light_type::DIRECTIONAL => {
                let (layers, ends) = cascades(Vec3::from(l.direction), &corners, camera, size);
                u.cascade_ends = ends;
                layers
            }
            light_type::SPOT => vec![spot(l, &corners, size)],
            light_type::POINT => point_faces(l, &corners, size),
            _ => Vec::new(),
        };
        if layers.is_empty() || used + layers.len() > MAX_SHADOW_LAYERS {
            continue;
        }
        u.lights[i] = [used as i32, layers.len() as i32, 0, 0];
        u.layers[used..used + layers.len()].copy_from_slice(&layers);
        used += layers.len();
    }
    u.info[1] = used as u32;
    u
}

fn box_corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    std::array::from_fn(|c| {
        Vec3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// An up vector not parallel to `dir`.
fn up_for(dir: Vec3) -> Vec3 {
    if dir.cross(Vec3::Y).length_squared() < 1e-6 {
        Vec3::Z
    } else {
        Vec3::Y
    }
}

/// The view depths where cascades end, between the nearest and farthest scene depth the
/// camera can see.
fn cascade_ends(corners: &[Vec3; 8], camera: &CameraView) -> (f32, f32, [f32; CASCADES]) {
    let depths = corners.map(|c| (c - camera.position).dot(camera.forward));
    let dmin = depths.iter().copied().fold(f32::INFINITY, f32::min);
    let dmax = depths.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let near = dmin.max(camera.znear).max(1e-4);
    let far = dmax
        .min(camera.zfar.unwrap_or(f32::INFINITY))
        .max(near * 1.001);
    let ends = std::array::from_fn(|i| {
        let t = (i + 1) as f32 / CASCADES as f32;
        let log = near * (far / near).powf(t);
        let uniform = near + (far - near) * t;
        LOG_SPLIT * log + (1.0 - LOG_SPLIT) * uniform
    });
    (near, far, ends)
}

/// The four corners of the camera frustum at view depth `depth`: along the corner rays
/// through NDC z = 0 and z = 0.5 (finite for infinite far planes too), on which view depth
/// is linear.
fn frustum_slice(camera: &CameraView, depth: f32) -> [Vec3; 4] {
    let inv = camera.view_proj.inverse();
    let unproject = |x: f32, y: f32, z: f32| {
        let p = inv * glam::Vec4::new(x, y, z, 1.0);
        p.xyz() / p.w
    };
    let depth_of = |p: Vec3| (p - camera.position).dot(camera.forward);
    [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)].map(|(x, y)| {
        let a = unproject(x, y, 0.0);
        let b = unproject(x, y, 0.5);
        let (da, db) = (depth_of(a), depth_of(b));
        if (db - da).abs() < 1e-12 {
            return a;
        }
        a + (b - a) * ((depth - da) / (db - da))
    })
}

fn cascades(
    dir: Vec3,
    scene: &[Vec3; 8],
    camera: &CameraView,
    size: u32,
) -> (Vec<ShadowLayer>, [f32; 4]) {
    let dir = dir.normalize_or(Vec3::NEG_Y);
    let view = look_to_mat4(Vec3::ZERO, dir, up_for(dir));
    let in_light = scene.map(|c| view.transform_point3(c));
    let (slo, shi) = bounds_of(&in_light);
    let (near, _, ends) = cascade_ends(scene, camera);
    let mut start = near;
    let mut layers = Vec::with_capacity(CASCADES);
    for end in ends {
        let slice: Vec<Vec3> = frustum_slice(camera, start)
            .into_iter()
            .chain(frustum_slice(camera, end))
            .map(|c| view.transform_point3(c))
            .collect();
        let (lo, hi) = bounds_of(&slice);
        // Only where the slice meets the scene; all of the scene's depth, so every caster
        // between the light and the slice is drawn.
        let (mut lo, mut hi) = (lo.max(slo), hi.min(shi));
        if lo.x >= hi.x || lo.y >= hi.y {
            (lo, hi) = (slo, shi);
        }
        let (lo, hi, texel) = snapped_window(lo, hi, size);
        let depth_pad = (shi.z - slo.z).max(1e-4) * 0.01;
        let proj = directx::orthographic(
            lo.x,
            hi.x,
            lo.y,
            hi.y,
            -shi.z - depth_pad,
            -slo.z + depth_pad,
        );
        layers.push(ShadowLayer {
            view_proj: (proj * view).to_cols_array(),
            texel: [texel, 0.0, 0.0, 0.0],
        });
        start = end;
    }
    let mut out = [f32::INFINITY; 4];
    out[..CASCADES].copy_from_slice(&ends);
    // The last cascade reaches as far as anything can be seen.
    out[CASCADES - 1] = f32::INFINITY;
    (layers, out)
}

/// The light-space window (x and y) of a cascade that holds `lo..hi` with at least two
/// texels of margin for the filter, and its texel size. Steadier as the camera moves: the
/// side is rounded up to a step of 2^(1/4), so the texel size changes only when the slice
/// grows or shrinks past a step (then the map's resolution pops once), and the window's
/// corner lies on the texel grid, so shadow edges do not crawl between steps.
fn snapped_window(lo: Vec3, hi: Vec3, size: u32) -> (Vec3, Vec3, f32) {
    let extent = (hi.x - lo.x).max(hi.y - lo.y).max(1e-6);
    // Four texels of extent each side at the slice's own texel size: at least two of margin
    // remain after the snap and the step's rounding.
    let needed = extent * (1.0 + 8.0 / size as f32);
    let side = (needed.log2() * 4.0).ceil() * 0.25;
    let side = side.exp2();
    let texel = side / size as f32;
    let centre = (lo + hi) * 0.5;
    let corner = ((centre - Vec3::splat(side * 0.5)) / texel).floor() * texel;
    let far = corner + Vec3::splat(side);
    (corner, far, texel)
}

fn bounds_of(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// Near and far distances of a light at `pos` over the scene: far is the range, or the
/// farthest scene corner.
fn near_far(l: &GltfLight, pos: Vec3, scene: &[Vec3; 8]) -> (f32, f32) {
    let farthest = scene.iter().map(|c| c.distance(pos)).fold(0.0f32, f32::max);
    let far = if l.range > 0.0 {
        l.range.min(farthest * 1.01)
    } else {
        farthest * 1.01
    }
    .max(1e-3);
    (far * 1e-4, far)
}

fn perspective_layer(
    pos: Vec3,
    dir: Vec3,
    fov: f32,
    near: f32,
    far: f32,
    size: u32,
) -> ShadowLayer {
    let view = look_to_mat4(pos, dir, up_for(dir));
    let proj = directx::perspective(fov, 1.0, near, far);
    ShadowLayer {
        view_proj: (proj * view).to_cols_array(),
        texel: [2.0 * (fov * 0.5).tan() / size as f32, 1.0, 0.0, 0.0],
    }
}

fn spot(l: &GltfLight, scene: &[Vec3; 8], size: u32) -> ShadowLayer {
    let pos = Vec3::from(l.position);
    let dir = Vec3::from(l.direction).normalize_or(Vec3::NEG_Z);
    let (near, far) = near_far(l, pos, scene);
    // The cone plus two texels; a perspective cannot reach 180°.
    let half = l.outer_cone_angle.clamp(1e-3, 1.48);
    let fov = 2.0 * (half.tan() * (1.0 + 4.0 / size as f32)).atan();
    perspective_layer(pos, dir, fov, near, far, size)
}

/// The [`CUBE_FACES`], each a little wider than 90° so the filter footprint stays inside at
/// the seams.
fn point_faces(l: &GltfLight, scene: &[Vec3; 8], size: u32) -> Vec<ShadowLayer> {
    let pos = Vec3::from(l.position);
    let (near, far) = near_far(l, pos, scene);
    let fov = 2.0 * (1.0 + 4.0 / size as f32).atan();
    CUBE_FACES
        .into_iter()
        .map(|axis| perspective_layer(pos, axis, fov, near, far, size))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3Swizzles;

    fn light(kind: i32, position: Vec3, direction: Vec3) -> GltfLight {
        GltfLight {
            position: position.to_array(),
            intensity: 1.0,
            direction: direction.to_array(),
            range: 0.0,
            color: [1.0; 3],
            light_type: kind,
            inner_cone_angle: 0.0,
            outer_cone_angle: 0.6,
            visible: 1,
            _pad: 0,
        }
    }

    fn camera() -> CameraView {
        let cam = lucent_render::view::Camera::look_at(
            Vec3::new(0.0, 2.0, 6.0),
            Vec3::ZERO,
            0.8,
            0.1,
            None,
        );
        CameraView {
            view_proj: cam.projection_matrix(1.0) * cam.view(),
            position: cam.position(),
            forward: (Vec3::ZERO - cam.position()).normalize(),
            znear: 0.1,
            zfar: None,
        }
    }

    fn project(layer: &ShadowLayer, p: Vec3) -> Vec3 {
        let c = Mat4::from_cols_array(&layer.view_proj) * p.extend(1.0);
        c.xyz() / c.w
    }

    const BOUNDS: (Vec3, Vec3) = (Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 1.0, 2.0));

    /// Every corner of the scene lands inside the depth range of each cascade (so every
    /// caster is drawn), and the cascades end in increasing depth order.
    #[test]
    fn directional_cascades_hold_every_caster() {
        let u = plan(
            &[light(
                light_type::DIRECTIONAL,
                Vec3::ZERO,
                Vec3::new(0.3, -1.0, 0.2),
            )],
            Some(BOUNDS),
            &camera(),
            1024,
        );
        assert_eq!(u.lights[0][..2], [0, CASCADES as i32]);
        assert_eq!(u.layer_count(), CASCADES as u32);
        assert!(u.cascade_ends[0] < u.cascade_ends[1]);
        for layer in &u.layers[..CASCADES] {
            for c in box_corners(BOUNDS) {
                let z = project(layer, c).z;
                assert!((0.0..=1.0).contains(&z), "corner {c} at depth {z}");
            }
        }
        // Every scene point the camera sees is inside the cascade the shader picks for its
        // view depth.
        let cam = camera();
        let mut seen = 0;
        for i in 0..=20 {
            for j in 0..=10 {
                for k in 0..=20 {
                    let t = Vec3::new(i as f32 / 20.0, j as f32 / 10.0, k as f32 / 20.0);
                    let p = BOUNDS.0 + (BOUNDS.1 - BOUNDS.0) * t;
                    let c = cam.view_proj * p.extend(1.0);
                    let ndc = c.xyz() / c.w;
                    if c.w <= 0.0 || ndc.x.abs() > 1.0 || ndc.y.abs() > 1.0 {
                        continue;
                    }
                    seen += 1;
                    let depth = (p - cam.position).dot(cam.forward);
                    let cascade = (0..CASCADES - 1)
                        .find(|&c| depth <= u.cascade_ends[c])
                        .unwrap_or(CASCADES - 1);
                    let q = project(&u.layers[cascade], p);
                    assert!(
                        q.x.abs() <= 1.0 && q.y.abs() <= 1.0,
                        "{p} in cascade {cascade}: {q}"
                    );
                }
            }
        }
        assert!(seen > 1000, "{seen} points seen");
    }

    /// A camera that moves less than a step keeps each cascade's texel size, and moves its
    /// window by whole texels: a fixed point keeps its place within its texel.
    #[test]
    fn cascades_move_by_whole_texels() {
        let sun = [light(
            light_type::DIRECTIONAL,
            Vec3::ZERO,
            Vec3::new(0.3, -1.0, 0.2),
        )];
        let size = 1024;
        let at = |shift: Vec3| {
            let mut cam = camera();
            cam.position += shift;
            cam.view_proj *= Mat4::from_translation(-shift);
            plan(&sun, Some(BOUNDS), &cam, size)
        };
        let (a, b) = (at(Vec3::ZERO), at(Vec3::new(0.0137, 0.0, -0.0091)));
        let p = Vec3::new(0.4, 0.2, -0.3);
        for c in 0..CASCADES {
            let (la, lb) = (&a.layers[c], &b.layers[c]);
            assert_eq!(
                la.texel[0], lb.texel[0],
                "cascade {c}: the texel size changed"
            );
            let texel_of = |l: &ShadowLayer| (project(l, p).xy() * 0.5 + 0.5) * size as f32;
            let moved = texel_of(la) - texel_of(lb);
            let off = (moved - moved.round()).abs().max_element();
            assert!(off < 0.02, "cascade {c}: moved {moved} texels");
        }
    }

    /// Each point-light face sees the points whose major axis it looks along.
    #[test]
    fn point_faces_cover_their_axes() {
        let pos = Vec3::new(0.0, 3.0, 0.0);
        let u = plan(
            &[light(light_type::POINT, pos, Vec3::NEG_Y)],
            Some(BOUNDS),
            &camera(),
            512,
        );
        assert_eq!(u.lights[0][..2], [0, 6]);
        for (face, d) in CUBE_FACES.iter().enumerate() {
            let p = project(&u.layers[face], pos + *d + d.any_orthonormal_vector() * 0.9);
            assert!(
                p.x.abs() < 1.0 && p.y.abs() < 1.0 && (0.0..1.0).contains(&p.z),
                "{p}"
            );
        }
    }

    /// Lights past the layer budget (or the index limit) light unshadowed.
    #[test]
    fn layers_run_out_in_light_order() {
        let lights: Vec<GltfLight> = (0..10)
            .map(|i| {
                light(
                    light_type::POINT,
                    Vec3::new(i as f32, 3.0, 0.0),
                    Vec3::NEG_Y,
                )
            })
            .collect();
        let u = plan(&lights, Some(BOUNDS), &camera(), 256);
        let shadowed = u.lights.iter().filter(|l| l[1] > 0).count();
        assert_eq!(shadowed, MAX_SHADOW_LAYERS / 6);
        assert_eq!(u.layer_count() as usize, MAX_SHADOW_LAYERS);
    }

    #[test]
    fn nothing_visible_means_no_layers() {
        let u = plan(
            &[light(light_type::SPOT, Vec3::ZERO, Vec3::NEG_Y)],
            None,
            &camera(),
            1024,
        );
        assert_eq!(u.layer_count(), 0);
    }
}
