//! Hooks into modules other work owns: the pose calls them, their owners fill them in.

use crate::scene::Scene;

impl Scene {
    /// A node's posed morph weights changed ([`crate::anim::Pose::weights`]).
    // lead replaces this: the deform module (`deform.rs` on main) defines the real one.
    pub(crate) fn mark_weights_dirty(&mut self, _node: usize) {}
}
