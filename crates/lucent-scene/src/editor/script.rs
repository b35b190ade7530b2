//! The one-line edit syntax of `lucent edit --op`:
//!
//! ```text
//! translate NODE X Y Z        move NODE X Y Z          rotate NODE X Y Z W     scale NODE X Y Z
//! hide NODE                   show NODE                rename NODE NAME
//! duplicate NODE              delete NODE              add-node NAME [PARENT]
//! reparent NODE PARENT|root [keep-world]               material INDEX JSON-MERGE-PATCH
//! assign-material NODE PRIMITIVE MATERIAL|none         merge-mesh NODE
//! merge FILE                  compact
//! ```
//!
//! NODE is an index, a name, or a `/`-separated path of names; quote names with spaces.
//! A line that starts with `{` is read as one JSON edit-script object instead.

use super::{EditOp, NodeRef, ScriptEdit};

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

fn floats<const N: usize>(args: &[String], what: &str) -> Result<[f32; N], String> {
    if args.len() != N {
        return Err(format!("{what} needs {N} numbers"));
    }
    let mut out = [0.0; N];
    for (o, a) in out.iter_mut().zip(args) {
        *o = a.parse().map_err(|_| format!("{a:?} is not a number"))?;
    }
    Ok(out)
}

fn node(s: &str) -> NodeRef {
    s.parse().expect("infallible")
}

/// Parses one `--op` line into an edit.
pub fn parse_op(line: &str) -> Result<ScriptEdit, String> {
    let line = line.trim();
    if line.starts_with('{') {
        return serde_json::from_str(line).map_err(|e| format!("bad JSON edit: {e}"));
    }
    let w = words(line)?;
    let (op, args) = w.split_first().ok_or("an empty operation")?;
    let need = |n: usize| -> Result<(), String> {
        if args.len() < n {
            Err(format!("`{op}` needs {n} argument(s)"))
        } else {
            Ok(())
        }
    };
    let edit = match op.as_str() {
        "translate" => {
            need(4)?;
            EditOp::Translate {
                node: node(&args[0]),
                offset: floats::<3>(&args[1..], "translate")?,
            }
        }
        "move" => {
            need(4)?;
            EditOp::SetTrs {
                node: node(&args[0]),
                translation: Some(floats::<3>(&args[1..], "move")?),
                rotation: None,
                scale: None,
            }
        }
        "rotate" => {
            need(5)?;
            EditOp::SetTrs {
                node: node(&args[0]),
                translation: None,
                rotation: Some(floats::<4>(&args[1..], "rotate")?),
                scale: None,
            }
        }
        "scale" => {
            need(4)?;
            EditOp::SetTrs {
                node: node(&args[0]),
                translation: None,
                rotation: None,
                scale: Some(floats::<3>(&args[1..], "scale")?),
            }
        }
        "hide" | "show" => {
            need(1)?;
            EditOp::SetVisible {
                node: node(&args[0]),
                visible: op == "show",
            }
        }
        "rename" => {
            need(2)?;
            EditOp::Rename {
                node: node(&args[0]),
                name: Some(args[1].clone()),
            }
        }
        "duplicate" => {
            need(1)?;
            EditOp::Duplicate {
                node: node(&args[0]),
            }
        }
        "delete" => {
            need(1)?;
            EditOp::Delete {
                node: node(&args[0]),
            }
        }
        "add-node" => {
            need(1)?;
            EditOp::AddNode {
                parent: args.get(1).map(|p| node(p)),
                name: Some(args[0].clone()),
            }
        }
        "reparent" => {
            need(2)?;
            let parent = (args[1] != "root").then(|| node(&args[1]));
            let keep_world = match args.get(2).map(String::as_str) {
                None => false,
                Some("keep-world") => true,
                Some(other) => {
                    return Err(format!(
                        "unknown reparent option {other:?} (expected keep-world)"
                    ))
                }
            };
            EditOp::Reparent {
                node: node(&args[0]),
                parent,
                keep_world,
            }
        }
        "material" => {
            need(2)?;
            let material = args[0]
                .parse()
                .map_err(|_| format!("{:?} is not a material index", args[0]))?;
            // The patch is the raw rest of the line: JSON has quotes of its own.
            let rest = line[op.len()..].trim_start();
            let raw = rest[rest.find(char::is_whitespace).unwrap_or(rest.len())..].trim();
            let patch =
                serde_json::from_str(raw).map_err(|e| format!("bad material patch: {e}"))?;
            EditOp::SetMaterial { material, patch }
        }
        "assign-material" => {
            need(3)?;
            let primitive = args[1]
                .parse()
                .map_err(|_| format!("{:?} is not a primitive index", args[1]))?;
            let material = match args[2].as_str() {
                "none" => None,
                m => Some(
                    m.parse()
                        .map_err(|_| format!("{m:?} is not a material index"))?,
                ),
            };
            EditOp::AssignMaterial {
                node: node(&args[0]),
                primitive,
                material,
            }
        }
        "merge-mesh" => {
            need(1)?;
            EditOp::MergeMesh {
                node: node(&args[0]),
            }
        }
        "merge" => {
            need(1)?;
            EditOp::MergeScene {
                path: args[0].clone().into(),
            }
        }
        "compact" => EditOp::Compact,
        other => return Err(format!("unknown operation {other:?}")),
    };
    Ok(edit)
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
            parse_op("reparent 'Big Car/Wheel' root keep-world").unwrap(),
            EditOp::Reparent {
                node: NodeRef::Name("Big Car/Wheel".into()),
                parent: None,
                keep_world: true
            }
        );
        assert_eq!(
            parse_op(r#"material 2 {"doubleSided": true}"#).unwrap(),
            EditOp::SetMaterial {
                material: 2,
                patch: serde_json::json!({"doubleSided": true})
            }
        );
        assert_eq!(parse_op(r#"{"op": "compact"}"#).unwrap(), EditOp::Compact);
    }

    #[test]
    fn bad_operations_name_the_problem() {
        assert!(parse_op("explode 3").unwrap_err().contains("explode"));
        assert!(parse_op("translate Car 1 0")
            .unwrap_err()
            .contains("needs 4"));
        assert!(parse_op("translate Car 1 0 x")
            .unwrap_err()
            .contains("\"x\""));
        assert!(parse_op("rename \"open").unwrap_err().contains("quote"));
        assert!(parse_op("").is_err());
    }
}
