//! `KHR_animation_pointer` channel targets: JSON pointers such as `/nodes/3/translation`
//! or `/materials/0/pbrMetallicRoughness/baseColorFactor`. Edits that renumber nodes,
//! meshes, materials, cameras or lights rewrite the index inside each pointer here.

use crate::doc::{self, Channel, Value};
use crate::extensions::KHR_ANIMATION_POINTER;

/// The arrays a pointer can index into, by their pointer prefix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Node,
    Mesh,
    Material,
    Camera,
    Light,
}

impl Kind {
    pub const ALL: [Kind; 5] = [
        Kind::Node,
        Kind::Mesh,
        Kind::Material,
        Kind::Camera,
        Kind::Light,
    ];

    fn prefix(self) -> &'static str {
        match self {
            Kind::Node => "/nodes/",
            Kind::Mesh => "/meshes/",
            Kind::Material => "/materials/",
            Kind::Camera => "/cameras/",
            Kind::Light => "/extensions/KHR_lights_punctual/lights/",
        }
    }
}

/// The pointer of a `KHR_animation_pointer` channel.
pub(crate) fn channel_pointer(c: &Channel) -> Option<&str> {
    doc::extension(&c.target.extensions, KHR_ANIMATION_POINTER)?
        .get("pointer")?
        .as_str()
}

/// The (kind, index, rest) a pointer addresses, when it indexes one of [`Kind`]'s arrays.
pub(crate) fn parse(pointer: &str) -> Option<(Kind, usize, &str)> {
    Kind::ALL.into_iter().find_map(|kind| {
        let rest = pointer.strip_prefix(kind.prefix())?;
        let end = rest.find('/').unwrap_or(rest.len());
        let digits = &rest[..end];
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        Some((kind, digits.parse().ok()?, &rest[end..]))
    })
}

/// The node a channel animates: `target.node`, or a `/nodes/N/…` pointer.
pub(crate) fn channel_node(c: &Channel) -> Option<usize> {
    c.target.node.map(doc::Index::value).or_else(|| {
        let (kind, index, _) = parse(channel_pointer(c)?)?;
        (kind == Kind::Node).then_some(index)
    })
}

/// Renumbers what a channel targets in the arrays of `kind` through `map` (`None`: the
/// target was removed). Returns whether the channel still has a target.
pub(crate) fn remap_channel(
    c: &mut Channel,
    kind: Kind,
    map: &impl Fn(usize) -> Option<usize>,
) -> bool {
    if kind == Kind::Node {
        if let Some(node) = c.target.node {
            match map(node.value()) {
                Some(n) => c.target.node = Some(doc::Index::new(n as u32)),
                None => return false,
            }
        }
    }
    let Some((k, index, rest)) = channel_pointer(c).and_then(parse) else {
        return true;
    };
    if k != kind {
        return true;
    }
    let Some(new) = map(index) else {
        return false;
    };
    let pointer = format!("{}{new}{rest}", kind.prefix());
    if let Some(ext) = c
        .target
        .extensions
        .as_mut()
        .and_then(|e| e.get_mut(KHR_ANIMATION_POINTER))
        .and_then(Value::as_object_mut)
    {
        ext.insert("pointer".to_owned(), Value::String(pointer));
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(pointer: &str) -> Channel {
        serde_json::from_value(serde_json::json!({
            "sampler": 0,
            "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": pointer}}}
        }))
        .expect("channel")
    }

    #[test]
    fn pointers_are_parsed_and_renumbered() {
        assert_eq!(
            parse("/nodes/12/translation"),
            Some((Kind::Node, 12, "/translation"))
        );
        assert_eq!(
            parse("/extensions/KHR_lights_punctual/lights/2/color"),
            Some((Kind::Light, 2, "/color"))
        );
        assert_eq!(parse("/nodes/x/scale"), None);
        assert_eq!(parse("/animations/0"), None);
        let mut c = channel("/materials/3/pbrMetallicRoughness/baseColorFactor");
        assert!(remap_channel(&mut c, Kind::Material, &|m| Some(m + 2)));
        assert_eq!(
            channel_pointer(&c),
            Some("/materials/5/pbrMetallicRoughness/baseColorFactor")
        );
        assert!(
            remap_channel(&mut c, Kind::Node, &|_| None),
            "other kinds are untouched"
        );
        assert!(!remap_channel(&mut c, Kind::Material, &|_| None));
        assert_eq!(channel_node(&channel("/nodes/4/weights")), Some(4));
    }
}
