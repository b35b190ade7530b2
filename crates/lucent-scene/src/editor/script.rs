//! The one-line edit syntax of `lucent edit --op`. Each operation has the name of its JSON
//! edit-script form (`{"op": "set_trs", ...}`) and takes that form's fields as words, in the
//! order [`OPERATIONS`] lists them; `lucent edit --help-ops` prints [`help`].
//!
//! NODE is an index, a name, or a `/`-separated path of names; quote names with spaces.
//! A line that starts with `{` is read as one JSON edit-script object instead.

use super::{EditOp, NodeRef, ScriptEdit};

/// One operation of the one-line syntax: its name (the JSON `op`), its words, what it does.
pub struct OpSyntax {
    pub name: &'static str,
    pub words: &'static str,
    pub summary: &'static str,
}

/// Every operation, in the order the help lists them.
pub const OPERATIONS: &[OpSyntax] = &[
    OpSyntax {
        name: "translate",
        words: "NODE X Y Z",
        summary: "move NODE by an offset, in its parent's space (adds)",
    },
    OpSyntax {
        name: "set_trs",
        words: "NODE [translation X Y Z] [rotation X Y Z W] [scale X Y Z]",
        summary: "set the parts given (rotation: a quaternion); the others are kept",
    },
    OpSyntax {
        name: "set_matrix",
        words: "NODE M0 .. M15",
        summary: "set the local matrix (16 numbers, column-major)",
    },
    OpSyntax {
        name: "set_visible",
        words: "NODE true|false",
        summary: "show or hide NODE and its subtree (KHR_node_visibility)",
    },
    OpSyntax {
        name: "rename",
        words: "NODE NAME",
        summary: "give NODE a new name",
    },
    OpSyntax {
        name: "duplicate",
        words: "NODE",
        summary: "copy NODE and its subtree under the same parent",
    },
    OpSyntax {
        name: "delete",
        words: "NODE",
        summary: "remove NODE and its subtree (renumbers the nodes after it)",
    },
    OpSyntax {
        name: "add_node",
        words: "NAME [PARENT]",
        summary: "add an empty node, under PARENT or as a scene root",
    },
    OpSyntax {
        name: "reparent",
        words: "NODE PARENT|root [keep_world]",
        summary: "move NODE under PARENT (keep_world: keep where it is in the world)",
    },
    OpSyntax {
        name: "set_material",
        words: "MATERIAL JSON-MERGE-PATCH",
        summary: "merge a JSON patch (RFC 7386) into material number MATERIAL",
    },
    OpSyntax {
        name: "set_light",
        words: "LIGHT JSON-MERGE-PATCH",
        summary: "merge a JSON patch into KHR_lights_punctual light number LIGHT",
    },
    OpSyntax {
        name: "set_camera",
        words: "CAMERA JSON-MERGE-PATCH",
        summary: "merge a JSON patch into camera number CAMERA",
    },
    OpSyntax {
        name: "assign_material",
        words: "NODE PRIMITIVE MATERIAL|none",
        summary: "give one primitive of NODE another material (splits its mesh)",
    },
    OpSyntax {
        name: "merge_mesh",
        words: "NODE",
        summary: "return NODE's split mesh to an equal existing mesh",
    },
    OpSyntax {
        name: "merge_scene",
        words: "FILE",
        summary: "append another glTF file under a new root node",
    },
    OpSyntax {
        name: "compact",
        words: "",
        summary: "drop unreferenced meshes, materials, textures, accessors and views",
    },
];

/// Old one-line spellings that still mean what they meant: the operation they stand for,
/// and the `set_visible` value they imply.
const SHORTHANDS: &[(&str, &str, Option<&str>)] = &[
    ("hide", "set_visible", Some("false")),
    ("show", "set_visible", Some("true")),
    ("material", "set_material", None),
    ("merge", "merge_scene", None),
];

/// Old spellings whose meaning is ambiguous beside `translate` (they set, not add): refused.
const REFUSED: &[(&str, &str)] = &[
    (
        "move",
        "`move` is gone: write `set_trs NODE translation X Y Z` to set the translation, or `translate NODE X Y Z` to add an offset",
    ),
    (
        "rotate",
        "`rotate` is gone: write `set_trs NODE rotation X Y Z W` to set the rotation (a quaternion)",
    ),
    (
        "scale",
        "`scale` is gone: write `set_trs NODE scale X Y Z` to set the scale",
    ),
];

/// The text of `lucent edit --help-ops`.
pub fn help() -> String {
    let mut out =
        String::from("Operations (--op 'NAME ARGS...'; NAME is the \"op\" of the JSON form):\n");
    for op in OPERATIONS {
        let call = format!("{} {}", op.name, op.words);
        out.push_str(&format!("  {call}\n      {}\n", op.summary));
    }
    out.push_str(
        "\nAlso accepted: hide NODE / show NODE (set_visible false / true), material (set_material),
merge (merge_scene), and '-' for '_' in names (add-node, keep-world).

NODE is an index, a name, or a /-separated path of names from a scene root; quote words with
spaces ('Big Car/Wheel'). Edits run one at a time, in order (--script first, then each --op):
each sees the model the edits before it left. `delete` renumbers the nodes after the deleted
ones, so an --op that names such a node by number after a delete is refused; name it by name
or path, or delete the highest numbers first. `compact` renumbers materials, so an --op that
names a material after it is refused: put compact last.

An --op starting with '{' is one JSON edit object, as in --script files, e.g.
  {\"op\": \"set_trs\", \"node\": \"Car\", \"rotation\": [0, 0.7071068, 0, 0.7071068]}
Its fields are the words above: translate has \"offset\", set_trs \"translation\", \"rotation\",
\"scale\", set_matrix \"matrix\", set_visible \"visible\", rename and add_node \"name\" (add_node
\"parent\", null for a root), reparent \"parent\" (null: root) and \"keep_world\", set_material
\"material\" and \"patch\", set_light \"light\" and \"patch\", set_camera \"camera\" and \"patch\", assign_material \"primitive\" and \"material\" (null: none),
merge_scene \"path\".",
    );
    out
}

/// Splits a line into words, honouring double and single quotes and backslash escapes.
fn words(line: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), '\\') => cur.push(chars.next().ok_or("a trailing backslash")?),
            (Some(_), c) => cur.push(c),
            (None, '"' | '\'') => {
                quote = Some(c);
                in_word = true;
            }
            (None, c) if c.is_whitespace() => {
                if in_word {
                    out.push(std::mem::take(&mut cur));
                    in_word = false;
                }
            }
            (None, c) => {
                cur.push(c);
                in_word = true;
            }
        }
    }
    if quote.is_some() {
        return Err("an unclosed quote".into());
    }
    if in_word {
        out.push(cur);
    }
    Ok(out)
}

/// The words after an operation's name, checked against its syntax as they are taken.
struct Args<'a> {
    op: &'static OpSyntax,
    rest: &'a [String],
}

impl<'a> Args<'a> {
    fn usage(&self) -> String {
        format!("usage: {} {}", self.op.name, self.op.words)
    }

    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        let (first, rest) = self
            .rest
            .split_first()
            .ok_or_else(|| format!("`{}` needs {what} ({})", self.op.name, self.usage()))?;
        self.rest = rest;
        Ok(first)
    }

    fn optional(&mut self) -> Option<&'a str> {
        let (first, rest) = self.rest.split_first()?;
        self.rest = rest;
        Some(first)
    }

    fn node(&mut self) -> Result<NodeRef, String> {
        Ok(node(self.next("a NODE")?))
    }

    fn index(&mut self, what: &str) -> Result<usize, String> {
        let w = self.next(what)?;
        w.parse()
            .map_err(|_| format!("{w:?} is not a {what} number ({})", self.usage()))
    }

    /// An index (`what`), then the raw rest of `line` as a JSON merge patch (JSON has quotes
    /// of its own, so it is not split into words).
    fn index_and_patch(
        &mut self,
        line: &str,
        what: &str,
    ) -> Result<(usize, serde_json::Value), String> {
        let index = self.index(what)?;
        let raw = after_words(line, 2);
        if raw.is_empty() {
            return Err(format!(
                "`{}` needs a JSON merge patch ({})",
                self.op.name,
                self.usage()
            ));
        }
        let patch = serde_json::from_str(raw)
            .map_err(|e| format!("bad {} patch: {e}", what.to_lowercase()))?;
        self.rest = &[];
        Ok((index, patch))
    }

    fn floats<const N: usize>(&mut self) -> Result<[f32; N], String> {
        let mut out = [0.0; N];
        for o in &mut out {
            let w = self.next(&format!("{N} numbers"))?;
            *o = number(w)?;
        }
        Ok(out)
    }

    /// Refuses words left over once the operation has taken all it needs.
    fn end(self) -> Result<(), String> {
        match self.rest {
            [] => Ok(()),
            extra => Err(format!(
                "`{}` takes no more words, but {} followed ({})",
                self.op.name,
                extra
                    .iter()
                    .map(|w| format!("{w:?}"))
                    .collect::<Vec<_>>()
                    .join(" "),
                self.usage()
            )),
        }
    }
}

fn number(w: &str) -> Result<f32, String> {
    match w.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{w:?} is not a finite number")),
        Err(_) => Err(format!("{w:?} is not a number")),
    }
}

fn node(s: &str) -> NodeRef {
    match s.parse() {
        Ok(r) => r,
        Err(never) => match never {},
    }
}

/// The operation a name (or an accepted old spelling) stands for, and the words it implies.
fn lookup(name: &str) -> Result<(&'static OpSyntax, Option<&'static str>), String> {
    if let Some((_, hint)) = REFUSED.iter().find(|(old, _)| *old == name) {
        return Err((*hint).to_owned());
    }
    let mut canonical = name.replace('-', "_");
    let mut implied = None;
    if let Some((_, op, value)) = SHORTHANDS.iter().find(|(s, _, _)| *s == canonical) {
        canonical = (*op).to_owned();
        implied = *value;
    }
    OPERATIONS
        .iter()
        .find(|op| op.name == canonical)
        .map(|op| (op, implied))
        .ok_or_else(|| {
            let names: Vec<&str> = OPERATIONS.iter().map(|op| op.name).collect();
            format!(
                "unknown operation {name:?}; the operations are {} (see lucent edit --help-ops)",
                names.join(", ")
            )
        })
}

/// Parses one `--op` line into an edit.
pub fn parse_op(line: &str) -> Result<ScriptEdit, String> {
    let line = line.trim();
    if line.starts_with('{') {
        return serde_json::from_str(line).map_err(|e| format!("bad JSON edit: {e}"));
    }
    let w = words(line)?;
    let (name, rest) = w.split_first().ok_or("an empty operation")?;
    let (op, implied) = lookup(name)?;
    let mut args = Args { op, rest };
    let edit = match op.name {
        "translate" => EditOp::Translate {
            node: args.node()?,
            offset: args.floats::<3>()?,
        },
        "set_trs" => set_trs(&mut args)?,
        "set_matrix" => EditOp::SetMatrix {
            node: args.node()?,
            matrix: args.floats::<16>()?,
        },
        "set_visible" => {
            let node = args.node()?;
            let visible = match implied {
                Some(v) => v,
                None => args.next("true or false")?,
            };
            EditOp::SetVisible {
                node,
                visible: match visible {
                    "true" => true,
                    "false" => false,
                    other => {
                        return Err(format!("{other:?} is not true or false ({})", args.usage()))
                    }
                },
            }
        }
        "rename" => EditOp::Rename {
            node: args.node()?,
            name: Some(args.next("a NAME")?.to_owned()),
        },
        "duplicate" => EditOp::Duplicate { node: args.node()? },
        "delete" => EditOp::Delete { node: args.node()? },
        "add_node" => EditOp::AddNode {
            name: Some(args.next("a NAME")?.to_owned()),
            parent: args.optional().map(node),
        },
        "reparent" => {
            let node_ref = args.node()?;
            let parent = args.next("a PARENT (or root)")?;
            let keep_world = match args.optional() {
                None => false,
                Some("keep_world" | "keep-world") => true,
                Some(other) => {
                    return Err(format!(
                        "unknown reparent option {other:?} ({})",
                        args.usage()
                    ))
                }
            };
            EditOp::Reparent {
                node: node_ref,
                parent: (parent != "root").then(|| node(parent)),
                keep_world,
            }
        }
        "set_material" => {
            let (material, patch) = args.index_and_patch(line, "MATERIAL")?;
            return Ok(EditOp::SetMaterial { material, patch });
        }
        "set_light" => {
            let (light, patch) = args.index_and_patch(line, "LIGHT")?;
            return Ok(EditOp::SetLight { light, patch });
        }
        "set_camera" => {
            let (camera, patch) = args.index_and_patch(line, "CAMERA")?;
            return Ok(EditOp::SetCamera { camera, patch });
        }
        "assign_material" => {
            let node_ref = args.node()?;
            let primitive = args.index("PRIMITIVE")?;
            let material = match args.next("a MATERIAL (or none)")? {
                "none" => None,
                m => Some(
                    m.parse()
                        .map_err(|_| format!("{m:?} is not a material number or none"))?,
                ),
            };
            EditOp::AssignMaterial {
                node: node_ref,
                primitive,
                material,
            }
        }
        "merge_mesh" => EditOp::MergeMesh { node: args.node()? },
        "merge_scene" => EditOp::MergeScene {
            path: args.next("a FILE")?.into(),
        },
        "compact" => EditOp::Compact,
        other => unreachable!("{other} is listed in OPERATIONS but not parsed"),
    };
    args.end()?;
    Ok(edit)
}

/// `set_trs NODE [translation X Y Z] [rotation X Y Z W] [scale X Y Z]`.
fn set_trs(args: &mut Args<'_>) -> Result<ScriptEdit, String> {
    let node = args.node()?;
    let (mut translation, mut rotation, mut scale) = (None, None, None);
    while let Some(part) = args.optional() {
        let twice = match part {
            "translation" => translation.replace(args.floats::<3>()?).is_some(),
            "rotation" => rotation.replace(args.floats::<4>()?).is_some(),
            "scale" => scale.replace(args.floats::<3>()?).is_some(),
            other => {
                return Err(format!(
                    "{other:?} is not translation, rotation or scale ({})",
                    args.usage()
                ))
            }
        };
        if twice {
            return Err(format!("`set_trs` got {part} twice"));
        }
    }
    if translation.is_none() && rotation.is_none() && scale.is_none() {
        return Err(format!(
            "`set_trs` needs at least one part ({})",
            args.usage()
        ));
    }
    Ok(EditOp::SetTrs {
        node,
        translation,
        rotation,
        scale,
    })
}

/// The raw text of `line` after its first `n` whitespace-separated words.
fn after_words(line: &str, n: usize) -> &str {
    let mut rest = line.trim_start();
    for _ in 0..n {
        let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
        rest = rest[end..].trim_start();
    }
    rest.trim()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_documented_forms() {
        assert_eq!(
            parse_op(r#"duplicate "Wheel""#).unwrap(),
            EditOp::Duplicate {
                node: NodeRef::Name("Wheel".into())
            }
        );
        assert_eq!(
            parse_op("delete 12").unwrap(),
            EditOp::Delete {
                node: NodeRef::Index(12)
            }
        );
        assert_eq!(
            parse_op(r#"translate "Car" 1 0 -2.5"#).unwrap(),
            EditOp::Translate {
                node: NodeRef::Name("Car".into()),
                offset: [1.0, 0.0, -2.5]
            }
        );
        assert_eq!(
            parse_op("reparent 'Big Car/Wheel' root keep_world").unwrap(),
            EditOp::Reparent {
                node: NodeRef::Name("Big Car/Wheel".into()),
                parent: None,
                keep_world: true
            }
        );
        assert_eq!(
            parse_op(r#"set_material 2 {"doubleSided": true}"#).unwrap(),
            EditOp::SetMaterial {
                material: 2,
                patch: serde_json::json!({"doubleSided": true})
            }
        );
        assert_eq!(
            parse_op("set_trs Car scale 2 2 2 rotation 0 0 0 1").unwrap(),
            EditOp::SetTrs {
                node: NodeRef::Name("Car".into()),
                translation: None,
                rotation: Some([0.0, 0.0, 0.0, 1.0]),
                scale: Some([2.0; 3]),
            }
        );
        assert_eq!(parse_op(r#"{"op": "compact"}"#).unwrap(), EditOp::Compact);
    }

    #[test]
    fn old_unambiguous_spellings_still_work() {
        assert_eq!(
            parse_op("hide 3").unwrap(),
            parse_op("set_visible 3 false").unwrap()
        );
        assert_eq!(
            parse_op("show 3").unwrap(),
            parse_op("set_visible 3 true").unwrap()
        );
        assert_eq!(
            parse_op("add-node Group 2").unwrap(),
            EditOp::AddNode {
                name: Some("Group".into()),
                parent: Some(NodeRef::Index(2))
            }
        );
        assert_eq!(
            parse_op(r#"material 0 {"doubleSided": true}"#).unwrap(),
            parse_op(r#"set_material 0 {"doubleSided": true}"#).unwrap()
        );
    }

    /// The one-line name of every operation is the `op` its JSON form serializes to.
    #[test]
    fn one_line_names_are_the_json_names() {
        let lines = [
            "translate 1 1 2 3",
            "set_trs 1 translation 1 2 3",
            "set_matrix 1 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1",
            "set_visible 1 false",
            "rename 1 Foo",
            "duplicate 1",
            "delete 1",
            "add_node Foo",
            "reparent 1 root",
            r#"set_material 0 {"doubleSided": true}"#,
            r#"set_light 0 {"intensity": 2}"#,
            r#"set_camera 0 {"name": "c"}"#,
            "assign_material 1 0 none",
            "merge_mesh 1",
            "merge_scene other.glb",
            "compact",
        ];
        assert_eq!(lines.len(), OPERATIONS.len());
        for (line, op) in lines.iter().zip(OPERATIONS) {
            let edit = parse_op(line).unwrap_or_else(|e| panic!("{line}: {e}"));
            let json = serde_json::to_value(&edit).unwrap();
            assert_eq!(json["op"], op.name, "{line}");
            assert!(line.starts_with(op.name));
        }
    }

    #[test]
    fn extra_words_are_refused() {
        for line in [
            "delete 80 79",
            "duplicate Car Car",
            "translate Car 1 0 0 5",
            "hide Car now",
            "rename Car A B",
            "compact now",
            "reparent 1 root keep_world 3",
            "add_node A 1 2",
            "merge_scene a.glb b.glb",
        ] {
            let err = parse_op(line).unwrap_err();
            assert!(err.contains("takes no more words"), "{line}: {err}");
        }
        assert!(parse_op(r#"set_material 0 {"a": 1} 3"#).is_err());
    }

    #[test]
    fn ambiguous_old_verbs_are_refused_with_a_hint() {
        for (line, hint) in [
            ("rotate Car 0 0 0 1", "set_trs NODE rotation"),
            ("move Car 1 2 3", "set_trs NODE translation"),
            ("scale Car 2 2 2", "set_trs NODE scale"),
        ] {
            let err = parse_op(line).unwrap_err();
            assert!(err.contains(hint), "{line}: {err}");
        }
    }

    #[test]
    fn bad_operations_name_the_problem() {
        let unknown = parse_op("explode 3").unwrap_err();
        assert!(unknown.contains("explode"), "{unknown}");
        for op in OPERATIONS {
            assert!(unknown.contains(op.name), "{unknown}");
        }
        assert!(parse_op("translate Car 1 0")
            .unwrap_err()
            .contains("needs 3 numbers"));
        assert!(parse_op("translate Car 1 0 x")
            .unwrap_err()
            .contains("\"x\""));
        assert!(parse_op("translate Car 1 0 nan")
            .unwrap_err()
            .contains("finite"));
        assert!(parse_op("set_trs Car")
            .unwrap_err()
            .contains("at least one"));
        assert!(parse_op("set_trs Car scale 1 1 1 scale 2 2 2")
            .unwrap_err()
            .contains("twice"));
        assert!(parse_op("rename \"open").unwrap_err().contains("quote"));
        assert!(parse_op("").is_err());
    }
}
