//! The posed copy of the document for material, light and camera targets: the authored
//! document cloned when such channels are posed, and per frame only the animated objects
//! rewritten — each from its authored JSON with the posed numbers set at their pointers.

use super::program::Program;
use super::target::{self, ObjectKind};
use crate::doc::{self, Root, Value};
use crate::extensions;

#[derive(Debug, Clone)]
pub(crate) struct PosedDoc {
    pub root: Root,
    /// Per object of the program: its authored JSON, what each frame starts from.
    base: Vec<Value>,
}

impl PosedDoc {
    /// Clones the authored document for `program`'s objects.
    pub fn new(authored: &Root, program: &Program) -> PosedDoc {
        let base = program
            .objects
            .iter()
            .map(|&(kind, index)| target::object_json(authored, kind, index).unwrap_or(Value::Null))
            .collect();
        PosedDoc {
            root: authored.clone(),
            base,
        }
    }

    /// Rewrites object `object` with its posed fields (`values`: the program's field values).
    pub fn write(&mut self, program: &Program, object: u32, values: &[f32]) -> Result<(), String> {
        let (kind, index) = program.objects[object as usize];
        let mut json = self.base[object as usize].clone();
        for f in program.object_fields(object) {
            let v = &values[f.offset as usize..(f.offset + f.width) as usize];
            set(&mut json, &f.path, v);
        }
        let what = || format!("posed {} {index}", target::kind_name(kind));
        match kind {
            ObjectKind::Material => {
                let m: doc::Material =
                    serde_json::from_value(json).map_err(|e| format!("{}: {e}", what()))?;
                if let Some(slot) = self.root.materials.get_mut(index) {
                    *slot = m;
                }
            }
            ObjectKind::Camera => {
                let c: doc::Camera =
                    serde_json::from_value(json).map_err(|e| format!("{}: {e}", what()))?;
                if let Some(slot) = self.root.cameras.get_mut(index) {
                    *slot = c;
                }
            }
            ObjectKind::Light => {
                if let Some(slot) = extensions::lights_json_mut(&mut self.root).get_mut(index) {
                    *slot = json;
                }
            }
        }
        Ok(())
    }
}

/// Sets the number (one value) or number array at `path` inside `json`, creating the leaf;
/// its enclosing objects exist (the target was resolved against them). A non-finite value
/// leaves the authored one, since JSON cannot hold it.
fn set(json: &mut Value, path: &str, values: &[f32]) {
    let Some((parent, key)) = path.rsplit_once('/') else {
        return;
    };
    let Some(Value::Object(enclosing)) = json.pointer_mut(parent) else {
        return;
    };
    let number = |v: f32| serde_json::Number::from_f64(v as f64).map(Value::Number);
    let value = match values {
        [one] => number(*one),
        many => many
            .iter()
            .map(|&v| number(v))
            .collect::<Option<Vec<_>>>()
            .map(Value::Array),
    };
    if let Some(v) = value {
        enclosing.insert(key.to_owned(), v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_writes_numbers_and_arrays_into_present_objects() {
        let mut v = serde_json::json!({"pbr": {"a": 1}});
        set(&mut v, "/pbr/base", &[0.5, 0.25]);
        set(&mut v, "/pbr/a", &[2.0]);
        set(&mut v, "/missing/x", &[1.0]);
        set(&mut v, "/pbr/nan", &[f32::NAN]);
        assert_eq!(
            v,
            serde_json::json!({"pbr": {"a": 2.0, "base": [0.5, 0.25]}})
        );
    }
}
