//! Addressing nodes by index, by name, or by a `/`-separated path of names.

use serde::{Deserialize, Serialize};

use crate::error::{Result, SceneError};
use crate::scene::Scene;

/// A node named the way a user or a script names it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum NodeRef {
    Index(usize),
    /// A name, or a path of names from a scene root (`Car/Wheels/WheelFL`).
    Name(String),
}

impl std::fmt::Display for NodeRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NodeRef::Index(i) => write!(f, "{i}"),
            NodeRef::Name(n) => write!(f, "{n:?}"),
        }
    }
}

impl std::str::FromStr for NodeRef {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Ok(match s.parse::<usize>() {
            Ok(i) => NodeRef::Index(i),
            Err(_) => NodeRef::Name(s.to_owned()),
        })
    }
}

fn not_found(r: &NodeRef, why: &str) -> SceneError {
    SceneError::Edit(format!("node {r}: {why}"))
}

impl Scene {
    /// Finds the node a reference names. A plain name must be unique; a path starts at a
    /// root of any scene and follows children by name.
    pub fn resolve_node(&self, r: &NodeRef) -> Result<usize> {
        let doc = &self.model.doc;
        match r {
            NodeRef::Index(i) if *i < doc.nodes.len() => Ok(*i),
            NodeRef::Index(_) => Err(not_found(r, "does not exist")),
            NodeRef::Name(name) if !name.contains('/') => {
                let mut hits = doc
                    .nodes
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| n.name.as_deref() == Some(name.as_str()));
                match (hits.next(), hits.next()) {
                    (Some((i, _)), None) => Ok(i),
                    (None, _) => Err(not_found(r, "no node has this name")),
                    (Some(_), Some(_)) => Err(not_found(
                        r,
                        "several nodes have this name; use an index or a path",
                    )),
                }
            }
            NodeRef::Name(path) => {
                let parts: Vec<&str> = path.trim_matches('/').split('/').collect();
                let named = |i: usize, part: &str| doc.nodes[i].name.as_deref() == Some(part);
                let mut current: Vec<usize> = doc
                    .scenes
                    .iter()
                    .flat_map(|s| s.nodes.iter().map(|n| n.value()))
                    .filter(|&i| named(i, parts[0]))
                    .collect();
                current.dedup();
                for part in &parts[1..] {
                    current = current
                        .iter()
                        .flat_map(|&i| doc.nodes[i].children.iter().map(|c| c.value()))
                        .filter(|&c| named(c, part))
                        .collect();
                }
                match current.as_slice() {
                    [one] => Ok(*one),
                    [] => Err(not_found(r, "no node at this path")),
                    _ => Err(not_found(r, "several nodes match this path")),
                }
            }
        }
    }
}
