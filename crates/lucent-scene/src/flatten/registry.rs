//! The render-node registry: the flat array plus node → render-node ranges.

use std::ops::Range;

use super::render::RenderNode;

/// Render nodes of one flattening, and where each glTF node's render nodes lie. A node's
/// render nodes are contiguous (primitive-major, then instance), because each node is
/// visited once.
#[derive(Debug, Clone, Default)]
pub struct RenderNodeRegistry {
    pub(crate) nodes: Vec<RenderNode>,
    /// Per glTF node: first render node and count (count 0 for nodes without any).
    pub(crate) node_start: Vec<u32>,
    pub(crate) node_count: Vec<u32>,
}

impl RenderNodeRegistry {
    pub fn render_nodes(&self) -> &[RenderNode] {
        &self.nodes
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Indices of the render nodes that glTF node `node` produced.
    pub fn render_nodes_for_node(&self, node: usize) -> Range<usize> {
        match (self.node_start.get(node), self.node_count.get(node)) {
            (Some(&s), Some(&c)) => s as usize..(s + c) as usize,
            _ => 0..0,
        }
    }

    /// (node, primitive, instance) of render node `index`.
    pub fn source_of(&self, index: usize) -> Option<(u32, u32, u32)> {
        self.nodes
            .get(index)
            .map(|r| (r.node, r.primitive, r.instance))
    }
}
