//! Which animations play: all of them, or a list by index or name.

use crate::doc::Root;
use crate::error::{Result, SceneError};
use crate::model::Model;

/// The animations a pose plays. Several play at once; on a target that two of them drive,
/// the later one in the list wins.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AnimationSelection {
    All,
    Only(Vec<usize>),
}

impl AnimationSelection {
    /// Parses `all`, an index (`2`), a name (`Walk`), or a comma-separated list of indices
    /// and names (`0,Run`). A whole string that is a name wins over splitting it at commas.
    pub fn parse(model: &Model, text: &str) -> Result<AnimationSelection> {
        let doc = &model.doc;
        let text = text.trim();
        if text.eq_ignore_ascii_case("all") {
            return Ok(AnimationSelection::All);
        }
        if let Some(i) = by_name(doc, text) {
            return Ok(AnimationSelection::Only(vec![i]));
        }
        text.split(',')
            .map(|item| {
                let item = item.trim();
                by_name(doc, item)
                    .or_else(|| {
                        item.parse()
                            .ok()
                            .filter(|&i: &usize| i < doc.animations.len())
                    })
                    .ok_or_else(|| unknown(doc, item))
            })
            .collect::<Result<Vec<_>>>()
            .map(AnimationSelection::Only)
    }

    /// The animation indices, in play order; an index the model lacks is an error.
    pub fn indices(&self, doc: &Root) -> Result<Vec<usize>> {
        match self {
            AnimationSelection::All => Ok((0..doc.animations.len()).collect()),
            AnimationSelection::Only(list) => {
                if let Some(&bad) = list.iter().find(|&&i| i >= doc.animations.len()) {
                    return Err(unknown(doc, &bad.to_string()));
                }
                Ok(list.clone())
            }
        }
    }
}

fn by_name(doc: &Root, name: &str) -> Option<usize> {
    doc.animations
        .iter()
        .position(|a| a.name.as_deref() == Some(name))
}

/// The error for an unknown animation, listing those there are.
fn unknown(doc: &Root, what: &str) -> SceneError {
    if doc.animations.is_empty() {
        return SceneError::Animation(format!("no animation {what:?}: the model has none"));
    }
    let list: Vec<String> = doc
        .animations
        .iter()
        .enumerate()
        .map(|(i, a)| match &a.name {
            Some(n) => format!("{i} {n:?}"),
            None => format!("{i} (unnamed)"),
        })
        .collect();
    SceneError::Animation(format!(
        "no animation {what:?}; the model has: {}, or \"all\"",
        list.join(", ")
    ))
}
