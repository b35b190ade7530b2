//! One line per animation for `lucent info`: name, length, channels, what they drive.

use std::collections::BTreeSet;

use super::target::{self, NodeProperty, ObjectKind, Target};
use crate::accessor;
use crate::doc::Root;
use crate::model::Model;

#[derive(Debug, Clone, PartialEq)]
pub struct AnimationSummary {
    pub index: usize,
    pub name: Option<String>,
    /// The largest key time of its samplers, in seconds (0 without readable keys).
    pub duration: f32,
    pub channels: usize,
    /// What the channels drive, e.g. `12 nodes: translation, rotation; 1 material`.
    pub targets: String,
}

/// Summaries of every animation of the model.
pub fn summaries(model: &Model) -> Vec<AnimationSummary> {
    let doc = &model.doc;
    doc.animations
        .iter()
        .enumerate()
        .map(|(index, anim)| {
            let duration = anim
                .samplers
                .iter()
                .filter_map(|s| last_time(model, s.input.value()))
                .fold(0.0f32, f32::max);
            AnimationSummary {
                index,
                name: anim.name.clone(),
                duration,
                channels: anim.channels.len(),
                targets: describe(doc, index),
            }
        })
        .collect()
}

/// The largest time of an input accessor: its `max` when given, else from its data.
fn last_time(model: &Model, input: usize) -> Option<f32> {
    let acc = model.doc.accessors.get(input)?;
    if let Some(&[max]) = acc.max.as_deref() {
        return Some(max as f32);
    }
    let (times, _) = accessor::read_f32(model, input).ok()?;
    times.into_iter().reduce(f32::max)
}

fn describe(doc: &Root, animation: usize) -> String {
    let mut nodes = BTreeSet::new();
    let mut properties = BTreeSet::new();
    let mut objects: BTreeSet<(ObjectKind, usize)> = BTreeSet::new();
    let mut unsupported = 0;
    for c in &doc.animations[animation].channels {
        match target::resolve(doc, c) {
            Ok(Target::Node { node, property }) => {
                nodes.insert(node);
                properties.insert(property);
            }
            Ok(Target::Object { kind, index, .. }) => {
                objects.insert((kind, index));
            }
            Err(_) => unsupported += 1,
        }
    }
    let mut parts = Vec::new();
    if !nodes.is_empty() {
        let props: Vec<&str> = properties.iter().map(|p: &NodeProperty| p.name()).collect();
        parts.push(format!(
            "{} {}: {}",
            nodes.len(),
            plural(nodes.len(), "node"),
            props.join(", ")
        ));
    }
    for kind in [ObjectKind::Material, ObjectKind::Light, ObjectKind::Camera] {
        let n = objects.iter().filter(|(k, _)| *k == kind).count();
        if n > 0 {
            parts.push(format!("{n} {}", plural(n, target::kind_name(kind))));
        }
    }
    if unsupported > 0 {
        parts.push(format!(
            "{unsupported} unsupported {}",
            plural(unsupported, "channel")
        ));
    }
    if parts.is_empty() {
        "nothing".to_owned()
    } else {
        parts.join("; ")
    }
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        word.to_owned()
    } else {
        format!("{word}s")
    }
}
