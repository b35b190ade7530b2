//! The GPU-sync validator: reads back what the GPU holds and compares it with what the
//! [`Scene`] alone says it must hold.
//!
//! **GPU side** (read back, never taken from the mirror's records):
//! - the scene table, its counts against the scene's; through the addresses *it* holds
//!   (resolved to the mirror buffer that contains them, so a stale address is reported, not
//!   dereferenced), as many entries as the scene calls for: the render-node SSBO, the material
//!   SSBO, the lights SSBO and the primitive table;
//! - the bytes of every vertex/index stream the primitive table points at (checksums);
//! - the TLAS instance buffer, each BLAS address mapped back to a render primitive through the
//!   addresses the driver reports for the live BLAS now
//!   (`vkGetAccelerationStructureDeviceAddressKHR`);
//! - the built TLAS itself, by ray queries ([`crate::probe`]): one short ray per render node
//!   through a triangle of its primitive, placed where the scene puts it; the TLAS must report
//!   that instance (with its custom index, the triangle, at the right distance, opaque or not)
//!   exactly when the node is visible, and nothing past the render-node count.
//!
//! **Expected side**, from the scene: its render nodes, render primitives, lights and
//! model. Four conversions are shared with the upload because they are pure functions of the
//! scene (so a mismatch still means the GPU does not hold what the scene calls for):
//! `vertex::decode` (the scene's generated geometry, else `lucent_scene::geometry::decode` of
//! the accessors), `materials::gpu_material` (with texture slots given by the order of
//! `materials::texture_uses`, computed here from the model), `lights::gpu_light` and
//! `accel::material_instance_flags`; the render node's inverse is
//! `GltfRenderNode::from_render_node`'s. Everything else (matrices, IDs, counts, which BLAS,
//! stream sizes, topology) is compared with the scene's values directly.

use std::collections::HashMap;

use glam::{Mat4, Vec3};
use lucent_scene::geometry::PrimitiveGeometry;
use lucent_scene::Scene;
use lucent_vk::{vk, Buffer, Context, TlasInstance};
use serde::Serialize;

use crate::accel::{material_instance_flags, INSTANCE_MASK};
use crate::error::Result;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::{
    primitive_entry, GltfLight, GltfMaterial, GltfRenderNode, GltfRenderPrimitive, GltfSceneTable,
    NO_MATERIAL, PRIM_HAS_BLAS,
};
use crate::materials::{gpu_material, texture_uses};
use crate::probe::{ProbeRay, ProbeResult, TlasProbe, OPACITY_NON_OPAQUE, OPACITY_OPAQUE};
use crate::sync::Retired;
use crate::{lights, vertex};
use lucent_scene::{deform_reference, Deformation};

/// Matrix entries may differ by this much (they are bit-identical when nothing is wrong).
pub const MATRIX_TOLERANCE: f32 = 1e-5;

/// Deformed positions may differ from the CPU reference by this fraction of the diagonal of
/// the reference's deformed bounds (GPU and CPU sum the same float products in other orders).
pub const DEFORM_POSITION_TOLERANCE: f32 = 1e-4;

/// Deformed normals and tangent directions (unit vectors) may differ from the reference by
/// this much per component.
pub const DEFORM_DIRECTION_TOLERANCE: f32 = 1e-3;

/// Stop listing after this many mismatches: one wrong upload can break every entry.
const MAX_REPORTED: usize = 200;

/// Which part of the mirror disagrees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum MismatchKind {
    /// The scene itself is not up to date (node edits not folded into its render nodes).
    Scene,
    /// The scene table (addresses and counts).
    Table,
    /// The render-node SSBO.
    RenderNode,
    /// The primitive table (`renderPrimitives[]`).
    Primitive,
    /// Vertex or index data.
    Geometry,
    /// The set of BLAS.
    Blas,
    /// The TLAS instance buffer.
    TlasInstance,
    /// The built TLAS (what ray queries against it answer).
    Tlas,
    /// The material SSBO or the texture descriptor array.
    Material,
    /// The lights SSBO.
    Light,
    /// The last sync failed; the mirror waits for the next one to redo everything.
    Sync,
    /// The readback itself failed.
    Readback,
}

/// One disagreement between the GPU and the CPU.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    /// Where.
    pub kind: MismatchKind,
    /// Entry index, when the mismatch is about one entry.
    pub index: Option<usize>,
    /// What differs, for people.
    pub message: String,
}

impl Mismatch {
    fn new(kind: MismatchKind, index: Option<usize>, message: String) -> Self {
        Self {
            kind,
            index,
            message,
        }
    }

    pub(crate) fn readback(message: String) -> Self {
        Self::new(MismatchKind::Readback, None, message)
    }
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.index {
            Some(i) => write!(f, "{:?}[{i}]: {}", self.kind, self.message),
            None => write!(f, "{:?}: {}", self.kind, self.message),
        }
    }
}

fn close(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x - y).abs() <= MATRIX_TOLERANCE)
}

/// FNV-1a, 64 bit: enough to tell whether a stream holds the bytes the scene calls for.
fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

struct Collector(Vec<Mismatch>);

impl Collector {
    fn push(&mut self, kind: MismatchKind, index: Option<usize>, message: String) {
        if self.0.len() < MAX_REPORTED {
            self.0.push(Mismatch::new(kind, index, message));
        }
    }
}

/// What one primitive-table entry must look like, from the scene: a render primitive's, or a
/// deformation's (its geometry the source's with the reference's deformed positions, normals
/// and tangents).
struct ExpectedPrim {
    /// For a deformation's entry: the source render primitive.
    deformed_from: Option<usize>,
    /// `None` when the scene's data does not decode (reported).
    geometry: Option<vertex::Decoded>,
    topology: u32,
    traceable: bool,
    /// The probe's triangle: index and object-space corners.
    probe: Option<(u32, [Vec3; 3])>,
}

/// The best-shaped triangle of a list (largest smallest altitude): its centre is far from its
/// edges, so a ray through it hits it whatever the rounding.
fn probe_triangle(positions: &[[f32; 3]], indices: &[u32]) -> Option<(u32, [Vec3; 3])> {
    let mut best: Option<(f32, u32, [Vec3; 3])> = None;
    for (t, tri) in indices.chunks_exact(3).enumerate() {
        let Some(v) = tri
            .iter()
            .map(|&i| positions.get(i as usize).map(|p| Vec3::from(*p)))
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let [a, b, c] = [v[0], v[1], v[2]];
        let h = min_altitude(a, b, c);
        if h.is_finite() && h > 0.0 && best.as_ref().is_none_or(|(bh, _, _)| h > *bh) {
            best = Some((h, t as u32, [a, b, c]));
        }
    }
    best.map(|(_, t, v)| (t, v))
}

fn min_altitude(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let area2 = (b - a).cross(c - a).length();
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    if longest > 0.0 {
        area2 / longest
    } else {
        0.0
    }
}

/// Ray parameter where `origin + t dir` crosses triangle `v`, if it does (Möller–Trumbore).
fn ray_hits_triangle(origin: Vec3, dir: Vec3, v: [Vec3; 3]) -> Option<f32> {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < f32::MIN_POSITIVE {
        return None;
    }
    let s = origin - v[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let w = dir.dot(q) / det;
    let slack = 1e-4;
    (u >= -slack && w >= -slack && u + w <= 1.0 + slack).then(|| e2.dot(q) / det)
}

/// One probe: the ray, what a hit must look like, and what the scene says about the node.
struct Probe {
    node: usize,
    ray: ProbeRay,
    /// Expected distance of the hit and how far off it may be.
    t: f32,
    tolerance: f32,
    /// The instance must be hit (visible with a BLAS) or must not be (hidden).
    active: bool,
    opaque: bool,
    render_prim: u32,
    triangle: u32,
}

/// The probe ray of render node `i`, or `None` when its triangle is too small (or its world
/// matrix too degenerate) to be probed reliably.
fn probe_for(i: usize, world: &Mat4, v: [Vec3; 3]) -> Option<(ProbeRay, f32, f32)> {
    let [a, b, c] = v.map(|p| world.transform_point3(p));
    let n = (b - a).cross(c - a);
    let centre = (a + b + c) / 3.0;
    let magnitude = centre.abs().max_element().max(1.0);
    let h = min_altitude(a, b, c);
    if !(h.is_finite() && n.is_finite()) || h < 2e-3 * magnitude {
        return None;
    }
    let n = n.normalize();
    // A segment across the plane: a quarter of the smallest altitude on each side.
    let eps = 0.25 * h;
    let tolerance = 1e-3 * eps + 4e-5 * magnitude;
    Some((
        ProbeRay {
            origin: (centre + n * eps).to_array(),
            tmin: 0.0,
            dir: (-n).to_array(),
            tmax: 2.0 * eps,
            instance: i as u32,
            _pad: [0; 3],
        },
        eps,
        tolerance,
    ))
}

/// Rows of the 3×4 instance transform of a world matrix.
fn rows_3x4(m: &Mat4) -> [f32; 12] {
    let mut out = [0.0; 12];
    for r in 0..3 {
        for c in 0..4 {
            out[r * 4 + c] = m.col(c)[r];
        }
    }
    out
}

/// The world matrix of 3×4 instance-transform rows.
fn from_rows_3x4(r: &[f32; 12]) -> Mat4 {
    Mat4::from_cols_array(&[
        r[0], r[4], r[8], 0.0, r[1], r[5], r[9], 0.0, r[2], r[6], r[10], 0.0, r[3], r[7], r[11],
        1.0,
    ])
}

/// Where a device address of the scene table lands among the mirror's buffers.
struct Located<'a> {
    name: &'static str,
    buffer: &'a Buffer,
    offset: u64,
}

fn locate<'a>(address: u64, candidates: &[(&'static str, &'a Buffer)]) -> Option<Located<'a>> {
    candidates.iter().find_map(|&(name, buffer)| {
        let base = buffer.device_address()?;
        (address >= base && address < base + buffer.size()).then(|| Located {
            name,
            buffer,
            offset: address - base,
        })
    })
}

/// Read `count` entries of `T` that the scene table says live at `address` (`what` must be
/// the buffer that holds them). Entries that do not fit are reported and not read.
fn read_table_array<T: bytemuck::Pod>(
    ctx: &Context,
    out: &mut Collector,
    candidates: &[(&'static str, &Buffer)],
    what: &'static str,
    address: u64,
    count: usize,
) -> Result<Vec<T>> {
    let stride = std::mem::size_of::<T>() as u64;
    let Some(at) = locate(address, candidates) else {
        out.push(
            MismatchKind::Table,
            None,
            format!("{what} address {address:#x} lies in no buffer of the mirror"),
        );
        return Ok(Vec::new());
    };
    if at.name != what {
        out.push(
            MismatchKind::Table,
            None,
            format!(
                "{what} address {address:#x} points into the {} buffer",
                at.name
            ),
        );
        return Ok(Vec::new());
    }
    let room = ((at.buffer.size() - at.offset) / stride) as usize;
    if room < count {
        out.push(
            MismatchKind::Table,
            None,
            format!("the {what} buffer has room for {room} entries, {count} are needed"),
        );
    }
    let n = count.min(room);
    let bytes = ctx.read_buffer(at.buffer, at.offset, n as u64 * stride)?;
    Ok(bytes
        .chunks_exact(stride as usize)
        .map(bytemuck::pod_read_unaligned)
        .collect())
}

/// Named differences between two material entries.
fn material_diff(g: &GltfMaterial, w: &GltfMaterial) -> String {
    let mut d: Vec<String> = Vec::new();
    macro_rules! field {
        ($($f:ident),*) => {$(
            if g.$f != w.$f {
                d.push(format!("{} {:?} != {:?}", stringify!($f), g.$f, w.$f));
            }
        )*};
    }
    field!(
        base_color_factor,
        emissive_factor,
        emissive_strength,
        metallic_factor,
        roughness_factor,
        normal_scale,
        occlusion_strength,
        alpha_cutoff,
        alpha_mode,
        double_sided,
        flags,
        base_color_texture,
        metallic_roughness_texture,
        normal_texture,
        occlusion_texture,
        emissive_texture
    );
    d.join("; ")
}

impl GpuScene {
    /// Read back what the GPU holds — scene table, render-node SSBO, primitive table, vertex
    /// and index data, materials, lights, TLAS instances and the TLAS itself — and list every
    /// way it differs from what `scene` calls for (see the module documentation). Empty means
    /// in sync.
    pub fn validate(&self, ctx: &Context, scene: &Scene) -> Result<Vec<Mismatch>> {
        let mut out = Collector(Vec::new());
        if !scene.dirty_nodes().is_empty() {
            out.push(
                MismatchKind::Scene,
                None,
                format!(
                    "{} node edit(s) not folded into the render nodes yet (update_world_matrices)",
                    scene.dirty_nodes().len()
                ),
            );
        }
        if let Some(why) = &self.failed_sync {
            out.push(
                MismatchKind::Sync,
                None,
                format!("the last sync failed ({why}); the next one redoes everything"),
            );
        }
        let prims = self.expected_primitives(ctx, scene, &mut out);
        let table = self.validate_table(ctx, scene, &mut out)?;
        let candidates = [
            ("render nodes", self.render_nodes.buffer()),
            ("materials", self.materials.buffer()),
            ("lights", self.lights.buffer()),
            ("primitive table", self.geometry.table()),
        ];
        let nodes: Vec<GltfRenderNode> = read_table_array(
            ctx,
            &mut out,
            &candidates,
            "render nodes",
            table.render_nodes,
            scene.render_nodes().len(),
        )?;
        validate_render_nodes(scene, &nodes, &mut out);
        let records: Vec<GltfRenderPrimitive> = read_table_array(
            ctx,
            &mut out,
            &candidates,
            "primitive table",
            table.primitives,
            prims.len(),
        )?;
        self.validate_primitives(ctx, &prims, &records, &mut out)?;
        let materials: Vec<GltfMaterial> = read_table_array(
            ctx,
            &mut out,
            &candidates,
            "materials",
            table.materials,
            scene.model().doc.materials.len() + 1,
        )?;
        self.validate_materials(scene, &materials, &mut out);
        let gpu_lights: Vec<GltfLight> = read_table_array(
            ctx,
            &mut out,
            &candidates,
            "lights",
            table.lights,
            scene.lights().len(),
        )?;
        let light_defs = lucent_scene::extensions::lights(scene.render_doc());
        for (i, l) in scene.lights().iter().enumerate() {
            let want = lights::gpu_light(&light_defs, l);
            match gpu_lights.get(i) {
                Some(g) if *g == want => {}
                Some(g) => out.push(MismatchKind::Light, Some(i), format!("{g:?} != {want:?}")),
                None => {}
            }
        }
        self.validate_tlas(ctx, scene, &prims, &mut out)?;
        Ok(out.0)
    }

    /// Decode every render primitive the scene has, as the GPU must hold it, then every
    /// deformation's entry (the CPU reference of its deformed vertices).
    fn expected_primitives(
        &self,
        ctx: &Context,
        scene: &Scene,
        out: &mut Collector,
    ) -> Vec<ExpectedPrim> {
        let prims = (0..scene.render_primitives().len())
            .map(|p| match vertex::decode(scene, p) {
                Ok(g) => {
                    let topology = vertex::topology_code(g.topology());
                    let traceable = ctx.ray_tracing()
                        && vertex::traceable(
                            topology,
                            g.positions.len() as u32,
                            g.indices.len() as u32,
                        );
                    let probe = traceable
                        .then(|| probe_triangle(&g.positions, &g.indices))
                        .flatten();
                    ExpectedPrim {
                        deformed_from: None,
                        geometry: Some(g),
                        topology,
                        traceable,
                        probe,
                    }
                }
                Err(e) => {
                    out.push(
                        MismatchKind::Primitive,
                        Some(p),
                        format!("the scene's data does not decode: {e}"),
                    );
                    ExpectedPrim {
                        deformed_from: None,
                        geometry: None,
                        topology: 0,
                        traceable: false,
                        probe: None,
                    }
                }
            })
            .collect::<Vec<_>>();
        let deformed: Vec<ExpectedPrim> = scene
            .deformations()
            .iter()
            .enumerate()
            .map(|(d, def)| expected_deformed(scene, &prims, d, def, out))
            .collect();
        let mut prims = prims;
        prims.extend(deformed);
        prims
    }

    /// Read the scene table back and check its counts (its addresses are checked by the
    /// readbacks they lead to). The rasterizer's copy of it must be the same.
    fn validate_table(
        &self,
        ctx: &Context,
        scene: &Scene,
        out: &mut Collector,
    ) -> Result<GltfSceneTable> {
        let bytes = ctx.read_buffer(
            &self.scene_table,
            0,
            std::mem::size_of::<GltfSceneTable>() as u64,
        )?;
        let gpu: GltfSceneTable = bytemuck::pod_read_unaligned(&bytes);
        for (what, got, want) in [
            (
                "render nodes",
                gpu.render_node_count as usize,
                scene.render_nodes().len(),
            ),
            (
                "materials",
                gpu.material_count as usize,
                scene.model().doc.materials.len(),
            ),
            ("lights", gpu.light_count as usize, scene.lights().len()),
            (
                "primitive-table entries (render primitives + deformations)",
                gpu.primitive_count as usize,
                scene.render_primitives().len() + scene.deformations().len(),
            ),
        ] {
            if got != want {
                out.push(
                    MismatchKind::Table,
                    None,
                    format!("the scene table counts {got} {what}, the scene has {want}"),
                );
            }
        }
        if *self.scene_table_contents() != gpu {
            out.push(
                MismatchKind::Table,
                None,
                format!(
                    "the copy handed to the rasterizer {:?} differs from the GPU's {gpu:?}",
                    self.scene_table_contents()
                ),
            );
        }
        Ok(gpu)
    }

    /// Primitive-table entries and the vertex/index bytes they point at.
    fn validate_primitives(
        &self,
        ctx: &Context,
        prims: &[ExpectedPrim],
        records: &[GltfRenderPrimitive],
        out: &mut Collector,
    ) -> Result<()> {
        use MismatchKind::{Geometry as G, Primitive as P};
        let chunks: Vec<&Buffer> = (0..self.geometry.chunk_count())
            .filter_map(|c| self.geometry.chunk(c))
            .collect();
        let mut contents: Vec<Option<Vec<u8>>> = vec![None; chunks.len()];
        let mut deformed: Option<Vec<u8>> = None;
        for (p, (want, got)) in prims.iter().zip(records).enumerate() {
            let Some(g) = &want.geometry else { continue };
            if let Some(src) = want.deformed_from {
                self.validate_deformed_streams(ctx, p, src, g, got, records, &mut deformed, out)?;
            }
            let flags = if want.traceable { PRIM_HAS_BLAS } else { 0 };
            for (what, got, want) in [
                ("vertex count", got.vertex_count, g.positions.len() as u32),
                ("index count", got.index_count, g.indices.len() as u32),
                ("topology", got.topology, want.topology),
                ("flags", got.flags, flags),
            ] {
                if got != want {
                    out.push(P, Some(p), format!("{what} {got} != {want}"));
                }
            }
            let streams: [(&str, u64, &[u8]); 7] = [
                (
                    "positions",
                    got.positions,
                    bytemuck::cast_slice(&g.positions),
                ),
                ("normals", got.normals, bytemuck::cast_slice(&g.normals)),
                ("tangents", got.tangents, bytemuck::cast_slice(&g.tangents)),
                ("uv0", got.uv0, bytemuck::cast_slice(&g.uv0)),
                ("uv1", got.uv1, bytemuck::cast_slice(&g.uv1)),
                ("colors", got.colors, bytemuck::cast_slice(&g.colors)),
                ("indices", got.indices, bytemuck::cast_slice(&g.indices)),
            ];
            for (what, address, bytes) in streams {
                if want.deformed_from.is_some()
                    && matches!(what, "positions" | "normals" | "tangents")
                {
                    continue;
                }
                if bytes.is_empty() {
                    if address != 0 {
                        out.push(
                            P,
                            Some(p),
                            format!("{what} at {address:#x}, the scene has none"),
                        );
                    }
                    continue;
                }
                if address == 0 {
                    out.push(
                        P,
                        Some(p),
                        format!("no {what}, the scene has {} bytes", bytes.len()),
                    );
                    continue;
                }
                let found = chunks.iter().enumerate().find_map(|(c, b)| {
                    let base = b.device_address()?;
                    (address >= base && address < base + b.size()).then(|| (c, address - base))
                });
                let Some((c, offset)) = found else {
                    out.push(
                        P,
                        Some(p),
                        format!("{what} address {address:#x} lies in no geometry buffer"),
                    );
                    continue;
                };
                let end = offset + bytes.len() as u64;
                if end > chunks[c].size() {
                    out.push(
                        G,
                        Some(p),
                        format!(
                            "{what}: {} bytes at offset {offset} run past geometry buffer {c} ({} bytes)",
                            bytes.len(),
                            chunks[c].size()
                        ),
                    );
                    continue;
                }
                if contents[c].is_none() {
                    contents[c] = Some(ctx.read_buffer(chunks[c], 0, chunks[c].size())?);
                }
                let held =
                    &contents[c].as_ref().expect("read above")[offset as usize..end as usize];
                let (got_sum, want_sum) = (checksum(held), checksum(bytes));
                if got_sum != want_sum {
                    out.push(
                        G,
                        Some(p),
                        format!(
                            "{what} checksum {got_sum:#018x} != {want_sum:#018x} ({} bytes)",
                            bytes.len()
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// The entry of a deformation: its UV, colour and index streams are the source entry's
    /// (same addresses), its positions, normals and tangents lie in the deformed-vertex buffer
    /// and hold the reference's values within [`DEFORM_POSITION_TOLERANCE`] ×
    /// bounds diagonal (positions) or [`DEFORM_DIRECTION_TOLERANCE`] (unit vectors).
    #[allow(clippy::too_many_arguments)]
    fn validate_deformed_streams(
        &self,
        ctx: &Context,
        p: usize,
        src: usize,
        g: &PrimitiveGeometry,
        got: &GltfRenderPrimitive,
        records: &[GltfRenderPrimitive],
        held: &mut Option<Vec<u8>>,
        out: &mut Collector,
    ) -> Result<()> {
        use MismatchKind::{Geometry as G, Primitive as P};
        if let Some(s) = records.get(src) {
            for (what, a, b) in [
                ("uv0", got.uv0, s.uv0),
                ("uv1", got.uv1, s.uv1),
                ("colors", got.colors, s.colors),
                ("indices", got.indices, s.indices),
            ] {
                if a != b {
                    out.push(
                        P,
                        Some(p),
                        format!("{what} at {a:#x}, the source primitive {src}'s are at {b:#x}"),
                    );
                }
            }
        }
        let Some(buffer) = self.deform.as_ref().map(|d| d.outputs()) else {
            out.push(
                P,
                Some(p),
                "a deformation's entry, but the mirror holds no deformed vertices".to_owned(),
            );
            return Ok(());
        };
        let diagonal = bounds_diagonal(&g.positions);
        let streams: [(&str, u64, &[f32], f32); 3] = [
            (
                "positions",
                got.positions,
                bytemuck::cast_slice(&g.positions),
                DEFORM_POSITION_TOLERANCE * diagonal,
            ),
            (
                "normals",
                got.normals,
                bytemuck::cast_slice(&g.normals),
                DEFORM_DIRECTION_TOLERANCE,
            ),
            (
                "tangents",
                got.tangents,
                bytemuck::cast_slice(&g.tangents),
                DEFORM_DIRECTION_TOLERANCE,
            ),
        ];
        for (what, address, want, tolerance) in streams {
            if want.is_empty() != (address == 0) {
                out.push(
                    P,
                    Some(p),
                    format!(
                        "deformed {what} at {address:#x}, the reference has {} values",
                        want.len()
                    ),
                );
                continue;
            }
            if want.is_empty() {
                continue;
            }
            let Some(at) = locate(address, &[("deformed vertices", buffer)]) else {
                out.push(
                    P,
                    Some(p),
                    format!(
                        "deformed {what} at {address:#x} lie outside the deformed-vertex buffer"
                    ),
                );
                continue;
            };
            let end = at.offset + std::mem::size_of_val(want) as u64;
            if end > buffer.size() {
                out.push(
                    G,
                    Some(p),
                    format!("deformed {what} run past the deformed-vertex buffer"),
                );
                continue;
            }
            if held.is_none() {
                *held = Some(ctx.read_buffer(buffer, 0, buffer.size())?);
            }
            let bytes = &held.as_ref().expect("read above")[at.offset as usize..end as usize];
            let gpu: Vec<f32> = bytes
                .chunks_exact(4)
                .map(bytemuck::pod_read_unaligned)
                .collect();
            let (error, at) = max_abs_error(&gpu, want);
            if error > tolerance {
                let comps = if what == "tangents" { 4 } else { 3 };
                out.push(
                    G,
                    Some(p),
                    format!(
                        "deformed {what}: vertex {} is off by {error:e} (tolerance {tolerance:e}): GPU {} != reference {}",
                        at / comps,
                        gpu[at],
                        want[at]
                    ),
                );
            }
        }
        Ok(())
    }

    fn validate_materials(&self, scene: &Scene, gpu: &[GltfMaterial], out: &mut Collector) {
        let doc = scene.render_doc();
        // The descriptor array holds one texture per (texture, colour space) the materials
        // sample, in `texture_uses` order.
        let uses = texture_uses(doc);
        let slot = |t: u32, srgb: bool| uses.binary_search(&(t, srgb)).map_or(-1, |i| i as i32);
        let want = doc
            .materials
            .iter()
            .map(|m| gpu_material(m, &slot))
            .chain(std::iter::once(GltfMaterial::default()));
        for (i, (g, w)) in gpu.iter().zip(want).enumerate() {
            if *g != w {
                out.push(MismatchKind::Material, Some(i), material_diff(g, &w));
            }
        }
        if self.textures().len() != uses.len() {
            out.push(
                MismatchKind::Material,
                None,
                format!(
                    "the texture descriptor array has {} entries, the materials sample {}",
                    self.textures().len(),
                    uses.len()
                ),
            );
        }
    }

    /// TLAS instances (read back, BLAS mapped to render primitives) and the built TLAS.
    fn validate_tlas(
        &self,
        ctx: &Context,
        scene: &Scene,
        prims: &[ExpectedPrim],
        out: &mut Collector,
    ) -> Result<()> {
        use MismatchKind::{Blas as B, Tlas as T, TlasInstance as K};
        let Some(rt) = &self.rt else { return Ok(()) };
        let nodes = scene.render_nodes();

        // The live BLAS, by the address the driver reports for each.
        let mut blas_of: HashMap<u64, usize> = HashMap::new();
        let mut has_blas = vec![false; prims.len()];
        // BLAS a failed sync replaced are still alive (and may still be referenced).
        let mut retired_of: HashMap<u64, usize> = HashMap::new();
        let shared = scene.render_primitives().len();
        for r in &self.retired {
            if let Retired::Blas(set) = r {
                for (p, s) in set.structures() {
                    retired_of.insert(s.query_address(ctx)?, p);
                }
            }
            if let Retired::Deform(set) = r {
                for (d, s) in set.structures() {
                    retired_of.insert(s.query_address(ctx)?, shared + d);
                }
            }
        }
        let deformed_blas = self
            .deform
            .iter()
            .flat_map(|d| d.structures())
            .map(|(d, s)| (shared + d, s));
        for (p, s) in rt.blas.structures().chain(deformed_blas) {
            blas_of.insert(s.query_address(ctx)?, p);
            match has_blas.get_mut(p) {
                Some(h) => *h = true,
                None => out.push(
                    B,
                    Some(p),
                    format!(
                        "a BLAS exists for primitive entry {p}, the scene has {}",
                        prims.len()
                    ),
                ),
            }
        }
        for (p, (want, has)) in prims.iter().zip(&has_blas).enumerate() {
            if want.geometry.is_some() && want.traceable != *has {
                out.push(
                    B,
                    Some(p),
                    if *has {
                        "a BLAS exists for a primitive without triangles".to_owned()
                    } else {
                        "the triangle primitive has no BLAS".to_owned()
                    },
                );
            }
        }

        // The instance buffer.
        let buffer = rt.tlas.instance_buffer();
        let stride = std::mem::size_of::<TlasInstance>() as u64;
        let room = (buffer.size() / stride) as usize;
        if room < nodes.len() {
            out.push(
                K,
                None,
                format!(
                    "the instance buffer has room for {room} instances, the scene has {} render nodes",
                    nodes.len()
                ),
            );
        }
        let n = nodes.len().min(room);
        let bytes = ctx.read_buffer(buffer, 0, n as u64 * stride)?;
        let instances: Vec<TlasInstance> = bytes
            .chunks_exact(stride as usize)
            .map(bytemuck::pod_read_unaligned)
            .collect();
        let doc = scene.render_doc();
        let mut probes: Vec<Probe> = Vec::new();
        for (i, (g, rn)) in instances.iter().zip(nodes).enumerate() {
            let world = rn.world.to_mat4();
            let mut flags = material_instance_flags(doc, rn.material());
            // The same determinant the upload uses (`accel::instance_of`): on a singular
            // matrix two ways of computing it may round to different signs.
            if rn.world.determinant() < 0.0 {
                flags |= vk::GeometryInstanceFlagsKHR::TRIANGLE_FLIP_FACING;
            }
            // A deformed node reads its deformation's entry and BLAS, a static one its render
            // primitive's (shared) BLAS.
            let entry = primitive_entry(scene, i);
            let prim = prims.get(entry as usize);
            let traceable = prim.is_some_and(|p| p.traceable);
            // Hidden instances keep their BLAS; their mask (0) keeps rays away.
            let active = rn.is_visible() && traceable;
            let want_blas = traceable.then_some(entry as usize);
            let got_blas = (g.blas_address != 0).then(|| blas_of.get(&g.blas_address).copied());
            match got_blas {
                Some(None) if retired_of.contains_key(&g.blas_address) => out.push(
                    K,
                    Some(i),
                    format!(
                        "references the retired BLAS of primitive entry {} (kept alive after a failed sync)",
                        retired_of[&g.blas_address]
                    ),
                ),
                Some(None) => out.push(
                    K,
                    Some(i),
                    format!(
                        "references {:#x}, which is no live BLAS (freed, or never built); expected {}",
                        g.blas_address,
                        want_blas.map_or("none".to_owned(), |p| format!("the BLAS of render primitive {p}"))
                    ),
                ),
                Some(Some(p)) if want_blas != Some(p) => out.push(
                    K,
                    Some(i),
                    format!(
                        "references the BLAS of primitive entry {p}, expected {} (visible: {})",
                        want_blas.map_or("none".to_owned(), |p| p.to_string()),
                        rn.is_visible()
                    ),
                ),
                None if want_blas.is_some() => out.push(
                    K,
                    Some(i),
                    format!(
                        "references no BLAS, expected the one of primitive entry {entry}"
                    ),
                ),
                _ => {}
            }
            if g.custom_index() != entry {
                out.push(
                    K,
                    Some(i),
                    format!("custom index {} != renderPrimID {entry}", g.custom_index()),
                );
            }
            if g.flags() != flags {
                out.push(K, Some(i), format!("flags {:?} != {flags:?}", g.flags()));
            }
            let want_mask = if rn.is_visible() { INSTANCE_MASK } else { 0 };
            if g.mask() != want_mask {
                out.push(
                    K,
                    Some(i),
                    format!(
                        "mask {:#x} != {want_mask:#x} (visible: {})",
                        g.mask(),
                        rn.is_visible()
                    ),
                );
            }
            if g.sbt_offset() != 0 {
                out.push(K, Some(i), format!("SBT offset {} != 0", g.sbt_offset()));
            }
            let transform = rows_3x4(&world);
            if !close(&g.transform, &transform) {
                out.push(
                    K,
                    Some(i),
                    format!("transform {:?} != {transform:?}", g.transform),
                );
            }
            let Some(target) = prim.and_then(|p| p.probe) else {
                continue;
            };
            // Through a singular instance transform (a zero scale) a ray tracer may hit
            // nothing at all: such an instance is not probed.
            let linear = rn.world.to_affine3a().matrix3;
            let size = linear
                .x_axis
                .length()
                .max(linear.y_axis.length())
                .max(linear.z_axis.length());
            if active && linear.determinant().abs() <= 1e-6 * size * size * size {
                continue;
            }
            // An active instance must be where the scene puts it; an inactive one must be
            // absent, in particular where its instance entry would put it.
            let placement = if active {
                world
            } else {
                from_rows_3x4(&g.transform)
            };
            if let Some((ray, t, tolerance)) = probe_for(i, &placement, target.1) {
                probes.push(Probe {
                    node: i,
                    ray,
                    t,
                    tolerance,
                    active,
                    opaque: flags.contains(vk::GeometryInstanceFlagsKHR::FORCE_OPAQUE),
                    render_prim: entry,
                    triangle: target.0,
                });
            }
        }

        // The TLAS itself.
        let Some(tlas) = rt.tlas.accel() else {
            if !nodes.is_empty() {
                out.push(T, None, "no TLAS was built".to_owned());
            }
            return Ok(());
        };
        let Some(probe) = self.probe(ctx)? else {
            return Ok(());
        };
        let rays: Vec<ProbeRay> = probes.iter().map(|p| p.ray).collect();
        let results = probe.run(ctx, tlas, &rays, nodes.len() as u32)?;
        let mut stray = 0;
        for (p, r) in probes.iter().zip(&results) {
            stray += r.stray;
            self.check_probe(scene, prims, p, r, out);
        }
        if stray > 0 {
            out.push(
                T,
                None,
                format!(
                    "the TLAS holds instances past the {} render nodes ({stray} probe hits)",
                    nodes.len()
                ),
            );
        }
        Ok(())
    }

    fn check_probe(
        &self,
        scene: &Scene,
        prims: &[ExpectedPrim],
        p: &Probe,
        r: &ProbeResult,
        out: &mut Collector,
    ) {
        use MismatchKind::Tlas as T;
        let i = Some(p.node);
        if !p.active {
            if r.hits > 0 {
                out.push(
                    T,
                    i,
                    "a ray query hits this render node, which is hidden".to_owned(),
                );
            }
            return;
        }
        if r.hits == 0 {
            out.push(
                T,
                i,
                format!(
                    "a ray through triangle {} of render primitive {} where the scene places it misses the instance",
                    p.triangle, p.render_prim
                ),
            );
            return;
        }
        if (r.t - p.t).abs() > p.tolerance {
            out.push(
                T,
                i,
                format!(
                    "the instance is hit at t = {}, the scene puts the surface at t = {} (± {})",
                    r.t, p.t, p.tolerance
                ),
            );
        }
        if r.custom_index != p.render_prim {
            out.push(
                T,
                i,
                format!(
                    "the TLAS reports custom index {}, the renderPrimID is {}",
                    r.custom_index, p.render_prim
                ),
            );
        }
        if r.primitive != p.triangle {
            // Another triangle of the same primitive may lie in the same spot: only a hit on a
            // triangle the ray does not cross is wrong.
            let rn = &scene.render_nodes()[p.node];
            let world = rn.world.to_mat4();
            let origin = Vec3::from(p.ray.origin);
            let dir = Vec3::from(p.ray.dir);
            let crosses = prims
                .get(p.render_prim as usize)
                .and_then(|e| e.geometry.as_ref())
                .and_then(|g| {
                    let tri = g
                        .indices
                        .get(r.primitive as usize * 3..r.primitive as usize * 3 + 3)?;
                    let v: Vec<Vec3> = tri
                        .iter()
                        .map(|&k| {
                            g.positions
                                .get(k as usize)
                                .map(|q| world.transform_point3((*q).into()))
                        })
                        .collect::<Option<_>>()?;
                    ray_hits_triangle(origin, dir, [v[0], v[1], v[2]])
                })
                .is_some_and(|t| (t - r.t).abs() <= p.tolerance);
            if !crosses {
                out.push(
                    T,
                    i,
                    format!(
                        "the TLAS reports triangle {} of the BLAS, the ray crosses triangle {} of the scene's primitive",
                        r.primitive, p.triangle
                    ),
                );
            }
        }
        let want = if p.opaque {
            OPACITY_OPAQUE
        } else {
            OPACITY_NON_OPAQUE
        };
        if r.opacity != 0 && r.opacity != want {
            out.push(
                T,
                i,
                format!(
                    "the TLAS treats the instance as {}, its material makes it {}",
                    if r.opacity & OPACITY_OPAQUE != 0 {
                        "opaque"
                    } else {
                        "non-opaque"
                    },
                    if p.opaque {
                        "opaque (FORCE_OPAQUE)"
                    } else {
                        "non-opaque"
                    }
                ),
            );
        }
    }

    /// The ray-query probe (created on first use; `None` without ray queries).
    fn probe(&self, ctx: &Context) -> Result<Option<&TlasProbe>> {
        if self.probe.get().is_none() {
            let made = TlasProbe::new(ctx)?;
            if let Err(Some(unused)) = self.probe.set(made) {
                unused.destroy(ctx);
            }
        }
        Ok(self.probe.get().and_then(|p| p.as_ref()))
    }
}

/// The entry of deformation `d`: the source primitive's geometry with the deformed positions,
/// normals and tangents of the scene's CPU reference (`lucent_scene::deform_reference`, from
/// the deformation's weights and its skin's joint matrices).
fn expected_deformed(
    scene: &Scene,
    prims: &[ExpectedPrim],
    d: usize,
    def: &Deformation,
    out: &mut Collector,
) -> ExpectedPrim {
    let src = def.render_prim as usize;
    let entry = Some(scene.render_primitives().len() + d);
    let mut want = ExpectedPrim {
        deformed_from: Some(src),
        geometry: None,
        topology: 0,
        traceable: false,
        probe: None,
    };
    let Some((g, source)) = prims
        .get(src)
        .and_then(|p| p.geometry.as_ref().map(|g| (g, p)))
    else {
        // An undecodable source is reported as such; a missing one here.
        if prims.get(src).is_none() {
            out.push(
                MismatchKind::Primitive,
                entry,
                format!("deformation {d} names render primitive {src}, which does not exist"),
            );
        }
        return want;
    };
    let inputs = match scene.deform_inputs(def.render_prim) {
        Ok(i) => i,
        Err(e) => {
            out.push(
                MismatchKind::Primitive,
                entry,
                format!("the inputs of deformation {d} do not decode: {e}"),
            );
            return want;
        }
    };
    let joints = (def.skin != lucent_scene::flatten::NONE).then(|| scene.joint_matrices(def.skin));
    let r = deform_reference(g, &inputs, &def.weights, joints);
    let geometry = lucent_scene::geometry::PrimitiveGeometry {
        positions: r.positions,
        normals: r.normals,
        tangents: r.tangents,
        ..PrimitiveGeometry::clone(g)
    };
    want.topology = source.topology;
    want.traceable = source.traceable;
    want.probe = source
        .traceable
        .then(|| probe_triangle(&geometry.positions, &geometry.indices))
        .flatten();
    want.geometry = Some(vertex::Decoded::Owned(geometry));
    want
}

/// Largest difference between deformed vertex data read back and the reference.
fn max_abs_error(got: &[f32], want: &[f32]) -> (f32, usize) {
    got.iter()
        .zip(want)
        .enumerate()
        .map(|(i, (a, b))| {
            let e = (a - b).abs();
            (if e.is_nan() { f32::INFINITY } else { e }, i)
        })
        .fold((0.0, 0), |m, x| if x.0 > m.0 { x } else { m })
}

/// Diagonal of the bounds of `positions` (0 when empty).
fn bounds_diagonal(positions: &[[f32; 3]]) -> f32 {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for p in positions {
        lo = lo.min(Vec3::from(*p));
        hi = hi.max(Vec3::from(*p));
    }
    if positions.is_empty() {
        0.0
    } else {
        (hi - lo).length()
    }
}

fn validate_render_nodes(scene: &Scene, gpu: &[GltfRenderNode], out: &mut Collector) {
    use MismatchKind::RenderNode as K;
    for (i, (g, rn)) in gpu.iter().zip(scene.render_nodes()).enumerate() {
        let material = rn.material().map_or(NO_MATERIAL, |m| m as i32);
        if g.material_id != material {
            out.push(
                K,
                Some(i),
                format!("materialID {} != {material}", g.material_id),
            );
        }
        let entry = primitive_entry(scene, i) as i32;
        if g.render_prim_id != entry {
            out.push(
                K,
                Some(i),
                if entry == rn.render_prim as i32 {
                    format!("renderPrimID {} != {entry}", g.render_prim_id)
                } else {
                    format!(
                        "renderPrimID {} != {entry} (the entry of its deformation)",
                        g.render_prim_id
                    )
                },
            );
        }
        let world = rn.world.to_mat4().to_cols_array();
        if !close(&g.object_to_world, &world) {
            out.push(
                K,
                Some(i),
                format!("objectToWorld {:?} != {world:?}", g.object_to_world),
            );
        }
        let inverse = GltfRenderNode::from_render_node(rn).world_to_object;
        if !close(&g.world_to_object, &inverse) {
            out.push(
                K,
                Some(i),
                format!("worldToObject {:?} != {inverse:?}", g.world_to_object),
            );
        }
    }
}
