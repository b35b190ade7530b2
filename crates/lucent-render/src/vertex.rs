//! Vertex and index data of every render primitive, packed into a few large device buffers,
//! plus the primitive table (`renderPrimitives[renderPrimID]`) that tells shaders where each
//! primitive's streams are.
//!
//! Each chunk buffer holds, per primitive, its attribute streams (positions, normals,
//! tangents, UV0, UV1, COLOR_0; absent ones take no space) followed by its `u32` indices, each
//! stream 16-byte aligned. One buffer serves raster (vertex/index binding with offsets), ray
//! tracing (AS build input) and hit shaders (device addresses).

use std::sync::Arc;

use lucent_scene::geometry::{self, PrimitiveGeometry, Topology};
use lucent_scene::Scene;
use lucent_vk::{vk, Buffer, Context, StagingUploader, TriangleGeometry};

use crate::buffers::{self, GpuArray};
use crate::error::{RenderError, Result};
use crate::gpu_types::{topology, GltfRenderPrimitive, PRIM_HAS_BLAS};

/// A chunk is closed once it holds this many bytes; a larger primitive gets a chunk of its own.
/// Kept below lavapipe's 128 MiB storage-buffer range so a chunk can also be bound whole.
const CHUNK_TARGET: u64 = 64 << 20;

/// Stream alignment inside a chunk (covers vec4 loads and index-buffer offsets).
const STREAM_ALIGN: u64 = 16;

fn align(v: u64) -> u64 {
    v.div_ceil(STREAM_ALIGN) * STREAM_ALIGN
}

/// Byte offsets of one primitive's streams inside its chunk.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PrimitiveLayout {
    /// Which chunk buffer ([`GeometryBuffers::chunk`]).
    pub chunk: u32,
    /// Offset of the `vec3` positions.
    pub positions: u64,
    /// Offset of the `vec3` normals, when present.
    pub normals: Option<u64>,
    /// Offset of the `vec4` tangents, when present.
    pub tangents: Option<u64>,
    /// Offset of the `vec2` UV0, when present.
    pub uv0: Option<u64>,
    /// Offset of the `vec2` UV1, when present.
    pub uv1: Option<u64>,
    /// Offset of the `vec4` colours, when present.
    pub colors: Option<u64>,
    /// Offset of the `u32` indices.
    pub indices: u64,
    /// Vertices.
    pub vertex_count: u32,
    /// Indices (a list: strips and fans were expanded by the scene crate).
    pub index_count: u32,
    /// Points, lines or triangles.
    pub topology: u32,
}

impl PrimitiveLayout {
    /// Whether a BLAS can be built: a non-empty triangle list.
    pub fn traceable(&self) -> bool {
        traceable(self.topology, self.vertex_count, self.index_count)
    }
}

/// Whether a primitive gets a BLAS: a non-empty triangle list.
pub(crate) fn traceable(topology: u32, vertex_count: u32, index_count: u32) -> bool {
    topology == topology::TRIANGLES && index_count >= 3 && vertex_count > 0
}

/// [`crate::gpu_types::topology`] code of a decoded primitive.
pub(crate) fn topology_code(t: Topology) -> u32 {
    match t {
        Topology::Points => topology::POINTS,
        Topology::Lines => topology::LINES,
        Topology::Triangles => topology::TRIANGLES,
    }
}

/// The packed geometry of all render primitives.
pub struct GeometryBuffers {
    chunks: Vec<Buffer>,
    layouts: Vec<PrimitiveLayout>,
    table: GpuArray,
    records: Vec<GltfRenderPrimitive>,
    bytes: u64,
    triangles: u64,
}

/// Decoded geometry: shared when the scene generated it, owned when decoded here.
pub(crate) enum Decoded {
    Shared(Arc<PrimitiveGeometry>),
    Owned(PrimitiveGeometry),
}

impl std::ops::Deref for Decoded {
    type Target = PrimitiveGeometry;
    fn deref(&self) -> &PrimitiveGeometry {
        match self {
            Decoded::Shared(g) => g,
            Decoded::Owned(g) => g,
        }
    }
}

/// The geometry of render primitive `p`: the scene's generated geometry when it has some
/// (flat normals, MikkTSpace tangents), else the file's attributes. A pure function of the
/// scene: the validator computes what the GPU must hold with it too.
pub(crate) fn decode(scene: &Scene, p: usize) -> Result<Decoded> {
    if let Some(g) = scene.generated_geometry(p) {
        return Ok(Decoded::Shared(g.clone()));
    }
    let rp = &scene.render_primitives()[p];
    // No generated geometry means the scene decided none was needed: decode without a
    // tangent material so nothing is generated here either.
    geometry::decode(scene.model(), rp.mesh as usize, rp.primitive as usize, None)
        .map(Decoded::Owned)
        .map_err(|source| RenderError::Geometry { prim: p, source })
}

fn stream_len<T>(v: &[T]) -> u64 {
    std::mem::size_of_val(v) as u64
}

impl GeometryBuffers {
    /// Decode, pack and upload every render primitive of `scene`, and write the primitive
    /// table. Data is queued on `up`; the caller flushes before using it.
    pub fn build(ctx: &Context, up: &mut StagingUploader, scene: &Scene) -> Result<Self> {
        let count = scene.render_primitives().len();
        let decoded: Vec<Decoded> = (0..count)
            .map(|p| decode(scene, p))
            .collect::<Result<_>>()?;

        // Lay out streams, closing a chunk once it passes the target size.
        let mut layouts = Vec::with_capacity(count);
        let mut chunk_sizes: Vec<u64> = vec![0];
        let mut triangles = 0u64;
        for g in &decoded {
            let need = [
                stream_len(&g.positions),
                stream_len(&g.normals),
                stream_len(&g.tangents),
                stream_len(&g.uv0),
                stream_len(&g.uv1),
                stream_len(&g.colors),
                stream_len(&g.indices),
            ]
            .iter()
            .map(|&b| align(b))
            .sum::<u64>();
            let last = chunk_sizes.len() - 1;
            if chunk_sizes[last] > 0 && chunk_sizes[last] + need > CHUNK_TARGET {
                chunk_sizes.push(0);
            }
            let chunk = chunk_sizes.len() - 1;
            let at = &mut chunk_sizes[chunk];
            let mut place = |bytes: u64| {
                let o = *at;
                *at += align(bytes);
                o
            };
            let mut optional = |bytes: u64| (bytes > 0).then(|| place(bytes));
            let positions = optional(stream_len(&g.positions)).unwrap_or(0);
            let normals = optional(stream_len(&g.normals));
            let tangents = optional(stream_len(&g.tangents));
            let uv0 = optional(stream_len(&g.uv0));
            let uv1 = optional(stream_len(&g.uv1));
            let colors = optional(stream_len(&g.colors));
            let indices = optional(stream_len(&g.indices)).unwrap_or(0);
            let topo = topology_code(g.topology());
            if topo == topology::TRIANGLES {
                triangles += g.indices.len() as u64 / 3;
            }
            layouts.push(PrimitiveLayout {
                chunk: chunk as u32,
                positions,
                normals,
                tangents,
                uv0,
                uv1,
                colors,
                indices,
                vertex_count: g.positions.len() as u32,
                index_count: g.indices.len() as u32,
                topology: topo,
            });
        }

        let usage = buffers::array_usage(ctx)
            | vk::BufferUsageFlags::VERTEX_BUFFER
            | vk::BufferUsageFlags::INDEX_BUFFER;
        let mut chunks: Vec<Buffer> = Vec::new();
        for (i, &size) in chunk_sizes.iter().enumerate() {
            if size == 0 {
                continue;
            }
            match buffers::create(ctx, &format!("geometry chunk {i}"), size, usage) {
                Ok(b) => chunks.push(b),
                Err(e) => {
                    chunks.into_iter().for_each(|b| b.destroy(ctx));
                    return Err(e);
                }
            }
        }
        let table = match GpuArray::new(
            ctx,
            "render primitives",
            std::mem::size_of::<GltfRenderPrimitive>() as u64,
            count,
        ) {
            Ok(t) => t,
            Err(e) => {
                chunks.into_iter().for_each(|b| b.destroy(ctx));
                return Err(e);
            }
        };
        let mut me = Self {
            chunks,
            layouts,
            table,
            records: Vec::new(),
            bytes: chunk_sizes.iter().sum(),
            triangles,
        };
        if let Err(e) = me.upload(ctx, up, &decoded) {
            me.destroy(ctx);
            return Err(e);
        }
        Ok(me)
    }

    fn upload(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        decoded: &[Decoded],
    ) -> Result<()> {
        let mut records = Vec::with_capacity(decoded.len());
        for (g, l) in decoded.iter().zip(&self.layouts) {
            let Some(chunk) = self.chunks.get(l.chunk as usize) else {
                // Every stream of this primitive is empty: nothing to write or address.
                records.push(GltfRenderPrimitive {
                    topology: l.topology,
                    ..Default::default()
                });
                continue;
            };
            let base = chunk.address()?;
            let mut put = |offset: Option<u64>, bytes: &[u8]| -> Result<u64> {
                match offset {
                    Some(o) if !bytes.is_empty() => {
                        up.write(ctx, chunk, o, bytes)?;
                        Ok(base + o)
                    }
                    _ => Ok(0),
                }
            };
            let has = |n: usize| (n > 0).then_some(());
            let positions = put(
                has(g.positions.len()).map(|_| l.positions),
                bytemuck::cast_slice(&g.positions),
            )?;
            let normals = put(l.normals, bytemuck::cast_slice(&g.normals))?;
            let tangents = put(l.tangents, bytemuck::cast_slice(&g.tangents))?;
            let uv0 = put(l.uv0, bytemuck::cast_slice(&g.uv0))?;
            let uv1 = put(l.uv1, bytemuck::cast_slice(&g.uv1))?;
            let colors = put(l.colors, bytemuck::cast_slice(&g.colors))?;
            let indices = put(
                has(g.indices.len()).map(|_| l.indices),
                bytemuck::cast_slice(&g.indices),
            )?;
            records.push(GltfRenderPrimitive {
                positions,
                normals,
                tangents,
                uv0,
                uv1,
                colors,
                indices,
                vertex_count: l.vertex_count,
                index_count: l.index_count,
                topology: l.topology,
                flags: if l.traceable() && ctx.ray_tracing() {
                    PRIM_HAS_BLAS
                } else {
                    0
                },
            });
        }
        self.table.write(ctx, up, 0, &records)?;
        self.records = records;
        Ok(())
    }

    /// Write the deformations' primitive-table entries after the render primitives' (entry
    /// `layouts().len() + d`), replacing any written before. The table buffer may be
    /// re-created (its address changes: the scene table follows it).
    pub(crate) fn set_deformed_records(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        deformed: &[GltfRenderPrimitive],
    ) -> Result<()> {
        let base = self.layouts.len();
        self.records.truncate(base);
        self.records.extend_from_slice(deformed);
        // A re-created table frees the old buffer: writes queued for it must land first.
        up.flush(ctx)?;
        if self.table.resize(ctx, self.records.len())? {
            self.table.write(ctx, up, 0, &self.records)?;
        } else {
            self.table.write(ctx, up, base, deformed)?;
        }
        Ok(())
    }

    /// BLAS input of render primitive `p`, `None` for points, lines and empty primitives.
    pub fn triangle_geometry(&self, p: usize) -> Option<TriangleGeometry> {
        let l = self.layouts.get(p)?;
        let r = self.records.get(p)?;
        l.traceable().then_some(TriangleGeometry {
            vertex_address: r.positions,
            vertex_stride: 12,
            vertex_count: l.vertex_count,
            index_address: r.indices,
            index_count: l.index_count,
            // Opacity is decided per instance (FORCE_OPAQUE from the material), so alpha-masked
            // instances of a shared BLAS can still run any-hit shaders.
            opaque: false,
        })
    }

    /// Stream offsets of every render primitive.
    pub fn layouts(&self) -> &[PrimitiveLayout] {
        &self.layouts
    }

    /// The primitive-table records as uploaded: the render primitives', then the
    /// deformations'.
    pub fn records(&self) -> &[GltfRenderPrimitive] {
        &self.records
    }

    /// Chunk buffer `i` (for binding vertex/index buffers with the layout's offsets).
    pub fn chunk(&self, i: usize) -> Option<&Buffer> {
        self.chunks.get(i)
    }

    /// Number of chunk buffers.
    pub fn chunk_count(&self) -> usize {
        self.chunks.len()
    }

    /// The primitive table buffer.
    pub fn table(&self) -> &Buffer {
        self.table.buffer()
    }

    pub(crate) fn table_address(&self) -> u64 {
        self.table.address()
    }

    /// Bytes of vertex and index data (with alignment padding).
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Triangles over all triangle primitives.
    pub fn triangles(&self) -> u64 {
        self.triangles
    }

    /// Destroy every buffer. The GPU must be done with them.
    pub fn destroy(self, ctx: &Context) {
        self.chunks.into_iter().for_each(|b| b.destroy(ctx));
        self.table.destroy(ctx);
    }
}
