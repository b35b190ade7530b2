//! Conformance over the Khronos glTF-Validator's test assets (`../shared/validator-tests`, read
//! in place): every asset gets an expected outcome — load or refuse — derived from the error
//! codes of the validator's own report by the written rules of `docs/CONFORMANCE.md` (the
//! table [`RULES`] and the exceptions [`EXCEPTIONS`]),
//! and Lucent must agree: no panic, no hang, a load that also flattens (`Scene::new`), or a
//! refusal whose one-line message names what is wrong. A second test saves every asset that
//! loads as `.gltf` and as `.glb`, reloads it, and compares the JSON with the original.

use std::collections::{BTreeMap, BTreeSet};
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use lucent_scene::save::{self, SaveOptions};
use lucent_scene::{LoadOptions, Scene};
use lucent_testdata::ValidatorAsset;
use serde_json::Value;
use Scope::{Under, Within};
use Verdict::{Load, Refuse, RefuseIfRead};

/// What Lucent should do with an asset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Outcome {
    Load,
    Refuse,
}

/// What one error message of a report asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Load,
    Refuse,
    /// Refuse when the accessor, buffer view or buffer the message's pointer names is one
    /// Lucent reads (see [`Needed`]); load otherwise.
    RefuseIfRead,
}

/// Which messages of a code a rule covers, by their JSON pointer.
#[derive(Debug, Clone, Copy)]
enum Scope {
    Any,
    /// The pointer starts with this.
    Under(&'static str),
    /// The pointer contains this.
    Within(&'static str),
}

impl Scope {
    fn matches(self, pointer: &str) -> bool {
        match self {
            Scope::Any => true,
            Scope::Under(prefix) => pointer.starts_with(prefix),
            Scope::Within(part) => pointer.contains(part),
        }
    }

    fn describe(self) -> String {
        match self {
            Scope::Any => "any".into(),
            Scope::Under(prefix) => format!("under `{prefix}`"),
            Scope::Within(part) => format!("within `{part}`"),
        }
    }
}

struct Rule {
    code: &'static str,
    scope: Scope,
    verdict: Verdict,
    why: &'static str,
}

const fn rule(code: &'static str, verdict: Verdict, why: &'static str) -> Rule {
    Rule {
        code,
        scope: Scope::Any,
        verdict,
        why,
    }
}

const fn scoped(code: &'static str, scope: Scope, verdict: Verdict, why: &'static str) -> Rule {
    Rule {
        code,
        scope,
        verdict,
        why,
    }
}

/// Error code (severity 0) → what Lucent does. The first rule whose code and scope match a
/// message decides it; an asset is refused when any of its messages is. Warnings, infos and
/// hints never refuse. `docs/CONFORMANCE.md` lists the same rows (checked below).
const RULES: &[Rule] = &[
    // The file itself.
    rule("INVALID_JSON", Refuse, "the document cannot be parsed"),
    rule("GLB_INVALID_MAGIC", Refuse, "not a GLB container"),
    rule("GLB_INVALID_VERSION", Refuse, "GLB container version is not 2"),
    rule("GLB_LENGTH_TOO_SMALL", Refuse, "the GLB header's length cannot hold a header"),
    rule("GLB_LENGTH_MISMATCH", Refuse, "the GLB header's length is not the file's: the container is damaged"),
    rule("GLB_CHUNK_TOO_BIG", Refuse, "a chunk runs past the container"),
    rule("GLB_CHUNK_LENGTH_UNALIGNED", Refuse, "a chunk length breaks the 4-byte chunk layout"),
    rule("GLB_EMPTY_CHUNK", Refuse, "an empty JSON chunk has no document"),
    rule("GLB_DUPLICATE_CHUNK", Refuse, "two JSON or two BIN chunks: which one is the document or buffer 0 is undefined"),
    rule("GLB_UNEXPECTED_FIRST_CHUNK", Refuse, "the first chunk is not JSON"),
    rule("GLB_UNEXPECTED_BIN_CHUNK", Refuse, "the BIN chunk is not the second chunk"),
    rule("GLB_UNEXPECTED_END_OF_HEADER", Refuse, "the file ends inside the GLB header"),
    rule("GLB_UNEXPECTED_END_OF_CHUNK_HEADER", Refuse, "the file ends inside a chunk header"),
    rule("GLB_UNEXPECTED_END_OF_CHUNK_DATA", Refuse, "the file ends inside a chunk"),
    // The schema.
    rule("TYPE_MISMATCH", Refuse, "a property has the wrong JSON type: its value is undefined"),
    rule("ARRAY_TYPE_MISMATCH", Refuse, "an array element has the wrong JSON type"),
    rule("UNDEFINED_PROPERTY", Refuse, "a required property is missing"),
    scoped("ONE_OF_MISMATCH", Under("/images/"), Load, "an image with neither uri nor bufferView has no data: like an absent image file, a warning, and an error only where a texture needs it"),
    scoped("ONE_OF_MISMATCH", Under("/cameras/"), Load, "`type` names the projection; the other projection object is unused"),
    scoped("PATTERN_MISMATCH", Under("/asset/version"), Refuse, "the version cannot be read, so it is not known to be 2.x"),
    scoped("PATTERN_MISMATCH", Within("/KHR_animation_pointer/pointer"), Refuse, "the channel's pointer is not a JSON pointer: its target is undefined and edits cannot remap it"),
    rule("EMPTY_ENTITY", Load, "an empty array or object means what an absent one means"),
    rule("UNRESOLVED_REFERENCE", Refuse, "an index points past the end of its array"),
    scoped("VALUE_NOT_IN_RANGE", Under("/buffers/"), RefuseIfRead, "a zero byteLength matters only to an accessor that reads the buffer"),
    scoped("VALUE_NOT_IN_RANGE", Under("/bufferViews/"), RefuseIfRead, "a zero byteLength matters only to an accessor that reads the view"),
    scoped("VALUE_NOT_IN_RANGE", Under("/nodes/"), Refuse, "a non-finite transform makes every world matrix below the node undefined"),
    scoped("VALUE_NOT_IN_RANGE", Under("/cameras/"), Load, "a camera's projection is used only when rendering through that camera, which must refuse it there"),
    scoped("VALUE_NOT_IN_RANGE", Within("/KHR_materials_emissive_strength/"), Refuse, "the strength is material data Lucent uploads: a negative one renders negative light"),
    scoped("VALUE_NOT_IN_RANGE", Within("/KHR_materials_anisotropy/"), Load, "kept verbatim; the renderers clamp the strength to [0, 1]"),
    scoped("VALUE_NOT_IN_RANGE", Within("/KHR_materials_dispersion/"), Load, "kept verbatim; the renderers read a negative dispersion as none"),
    scoped("VALUE_NOT_IN_RANGE", Within("/KHR_materials_ior/"), Load, "kept verbatim, not used by Lucent"),
    scoped("VALUE_NOT_IN_RANGE", Within("/KHR_materials_specular/"), Load, "kept verbatim, not used by Lucent"),
    scoped("VALUE_NOT_IN_RANGE", Within("/KHR_materials_volume/"), Load, "kept verbatim; the path tracer reads a negative thickness as 0 (thin-walled) and a non-positive distance as infinite"),
    rule("VALUE_MULTIPLE_OF", Refuse, "a byteStride that is not a multiple of 4 breaks vertex alignment"),
    // Version and extensions.
    rule("UNKNOWN_ASSET_MAJOR_VERSION", Refuse, "asset.version's major is not 2"),
    rule("ASSET_MIN_VERSION_GREATER_THAN_VERSION", Refuse, "minVersion (2.1) is above the 2.0 Lucent implements"),
    rule("UNUSED_EXTENSION_REQUIRED", Refuse, "the required extension is one Lucent does not implement (KHR_extension): it is refused by name"),
    rule("NON_REQUIRED_EXTENSION", Load, "KHR_mesh_quantization is implemented, required or not"),
    rule("DUPLICATE_ELEMENTS", Load, "a repeated extension name changes nothing; the lists are written anew on save"),
    rule("UNDECLARED_EXTENSION", Load, "the extension object is read where it is; extensionsUsed is written on save"),
    rule("UNEXPECTED_EXTENSION_OBJECT", Load, "an extension object where it does not apply is not read, only kept"),
    scoped("UNSATISFIED_DEPENDENCY", Within("/KHR_lights_punctual"), Refuse, "the node's light index points into a light list that does not exist"),
    scoped("UNSATISFIED_DEPENDENCY", Within("/KHR_materials_variants"), Refuse, "the mapping's variant indices point into a variant list that does not exist"),
    scoped("UNSATISFIED_DEPENDENCY", Under("/extensionsRequired"), Load, "extensionsRequired without extensionsUsed; the lists are written anew on save"),
    scoped("UNSATISFIED_DEPENDENCY", Under("/accessors/"), Load, "a byteOffset without bufferView is ignored: the accessor is zeros"),
    scoped("UNSATISFIED_DEPENDENCY", Under("/nodes/"), Load, "skin or weights on a node without a mesh: nothing to skin or morph"),
    scoped("UNSATISFIED_DEPENDENCY", Under("/images/"), Load, "an image in a buffer view without mimeType: its bytes are there; decoding is the renderer's concern"),
    // Buffers and buffer views.
    scoped("IO_ERROR", Under("/buffers/"), RefuseIfRead, "a buffer file that is absent matters only to an accessor that reads it"),
    scoped("IO_ERROR", Under("/images/"), Load, "an absent image file: a warning, an error only where a texture needs it"),
    scoped("INVALID_URI", Under("/buffers/"), RefuseIfRead, "a buffer whose URI cannot be resolved matters only to an accessor that reads it"),
    scoped("INVALID_URI", Under("/images/"), Load, "an image whose URI cannot be resolved: a warning, like an absent image file"),
    rule("BUFFER_MISSING_GLB_DATA", RefuseIfRead, "buffer 0 without a BIN chunk matters only to an accessor that reads it"),
    rule("BUFFER_BYTE_LENGTH_MISMATCH", RefuseIfRead, "data shorter than byteLength matters only to an accessor that reads it"),
    rule("BUFFER_DATA_URI_MIME_TYPE_INVALID", Load, "the base64 payload decodes; its media type is not used"),
    rule("BUFFER_VIEW_TOO_LONG", Refuse, "a buffer view runs past its buffer"),
    rule("BUFFER_VIEW_TOO_BIG_BYTE_STRIDE", Refuse, "a stride larger than the view: elements run past it"),
    rule("BUFFER_VIEW_INVALID_BYTE_STRIDE", Refuse, "a stride where none is allowed (index or sparse data): how to read the bytes is undefined"),
    rule("BUFFER_VIEW_TARGET_OVERRIDE", Load, "one view used as index and vertex data: its bytes are well defined and Lucent uploads its own copies"),
    // Accessors.
    rule("ACCESSOR_TOO_LONG", Refuse, "an accessor runs past its buffer view"),
    rule("ACCESSOR_SMALL_BYTESTRIDE", Refuse, "a stride shorter than one element: elements overlap"),
    rule("ACCESSOR_OFFSET_ALIGNMENT", Refuse, "byteOffset is not a multiple of the component size"),
    rule("ACCESSOR_TOTAL_OFFSET_ALIGNMENT", Refuse, "the accessor's start in the buffer is not aligned to its component size"),
    rule("ACCESSOR_MATRIX_ALIGNMENT", Refuse, "matrix columns are not 4-byte aligned"),
    rule("ACCESSOR_SPARSE_COUNT_OUT_OF_RANGE", Refuse, "a sparse accessor substitutes more elements than the accessor has"),
    rule("ACCESSOR_NORMALIZED_INVALID", Refuse, "normalized on a float accessor: the conversion is undefined"),
    rule("ACCESSOR_INDEX_OOB", Refuse, "an index value at or past the vertex count"),
    rule("ACCESSOR_INDEX_PRIMITIVE_RESTART", Load, "Lucent draws without primitive restart: 255 is just vertex 255, inside the 256 vertices"),
    rule("ACCESSOR_INVALID_FLOAT", RefuseIfRead, "NaN or infinity in data Lucent reads makes bounds, normals and tangents undefined; in an accessor nothing reads, it is only data"),
    rule("ACCESSOR_MIN_MISMATCH", Load, "min/max are hints; a wrong one affects only camera framing"),
    rule("ACCESSOR_MAX_MISMATCH", Load, "min/max are hints; a wrong one affects only camera framing"),
    rule("ACCESSOR_ELEMENT_OUT_OF_MIN_BOUND", Load, "min/max are hints; a wrong one affects only camera framing"),
    rule("ACCESSOR_ELEMENT_OUT_OF_MAX_BOUND", Load, "min/max are hints; a wrong one affects only camera framing"),
    rule("ACCESSOR_NON_CLAMPED", Load, "colours outside 0..1 are values, not structure"),
    rule("ACCESSOR_VECTOR3_NON_UNIT", Load, "non-unit normals or tangents are values, not structure"),
    rule("ACCESSOR_INVALID_SIGN", Load, "a tangent's w other than ±1 is a value, not structure"),
    rule("ACCESSOR_JOINTS_INDEX_OOB", Load, "Lucent does not skin: joint values are kept, never used as indices"),
    rule("ACCESSOR_JOINTS_INDEX_DUPLICATE", Load, "Lucent does not skin: joint values are kept"),
    rule("ACCESSOR_WEIGHTS_NEGATIVE", Load, "Lucent does not skin: weights are kept"),
    rule("ACCESSOR_WEIGHTS_NON_NORMALIZED", Load, "Lucent does not skin: weights are kept"),
    rule("ACCESSOR_INVALID_IBM", Load, "inverse bind matrices are used as stored"),
    rule("ACCESSOR_ANIMATION_INPUT_NEGATIVE", Load, "Lucent does not play animations: keyframes are kept"),
    rule("ACCESSOR_ANIMATION_INPUT_NON_INCREASING", Load, "Lucent does not play animations: keyframes are kept"),
    rule("ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION", Load, "Lucent does not play animations: keyframes are kept"),
    // Animations and skins (kept and remapped by edits, never evaluated).
    rule("ANIMATION_CHANNEL_TARGET_NODE_MATRIX", Load, "Lucent does not play animations"),
    rule("ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS", Load, "Lucent does not play animations"),
    rule("ANIMATION_DUPLICATE_TARGETS", Load, "Lucent does not play animations"),
    rule("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", Load, "Lucent does not play animations (and strided bytes are defined)"),
    rule("ANIMATION_SAMPLER_INPUT_ACCESSOR_INVALID_FORMAT", Load, "Lucent does not play animations"),
    rule("ANIMATION_SAMPLER_INPUT_ACCESSOR_TOO_FEW_ELEMENTS", Load, "Lucent does not play animations"),
    rule("ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", Load, "Lucent does not play animations"),
    rule("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT", Load, "Lucent does not play animations"),
    rule("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT", Load, "Lucent does not play animations"),
    rule("KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_NODE", Load, "Lucent does not play animations; edits remap node and pointer alike"),
    rule("KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_PATH", Load, "Lucent does not play animations"),
    rule("INVALID_IBM_ACCESSOR_COUNT", Refuse, "skinning reads one inverse bind matrix per joint"),
    rule("SKIN_IBM_ACCESSOR_WITH_BYTESTRIDE", Refuse, "skinning reads the inverse bind matrices"),
    rule("SKIN_IBM_INVALID_FORMAT", Refuse, "skinning reads the inverse bind matrices as MAT4"),
    rule("SKIN_NO_COMMON_ROOT", Load, "skinning uses each joint's world matrix; no common root is needed"),
    rule("SKIN_SKELETON_INVALID", Load, "skinning does not read `skeleton`"),
    rule("NODE_SKIN_NO_SCENE", Load, "joints outside the scene are placed from the document's hierarchy"),
    rule("NODE_SKIN_WITH_NON_SKINNED_MESH", Load, "a primitive without JOINTS_0/WEIGHTS_0 is drawn unskinned"),
    // Meshes.
    rule("MESH_PRIMITIVE_ATTRIBUTES_ACCESSOR_INVALID_FORMAT", Refuse, "an attribute Lucent reads has the wrong type (POSITION as VEC4)"),
    scoped("MESH_PRIMITIVE_ATTRIBUTES_ACCESSOR_UNSIGNED_INT", Within("/attributes/_"), Load, "an application-specific attribute: kept, not read"),
    rule("MESH_PRIMITIVE_INDICES_ACCESSOR_INVALID_FORMAT", Refuse, "indices that are not unsigned integers"),
    rule("MESH_PRIMITIVE_INDICES_ACCESSOR_WITH_BYTESTRIDE", Refuse, "index data with a stride: how to read it is undefined"),
    rule("MESH_PRIMITIVE_ACCESSOR_UNALIGNED", Refuse, "vertex data not 4-byte aligned"),
    rule("MESH_PRIMITIVE_ACCESSOR_WITHOUT_BYTESTRIDE", Load, "accessors sharing a view without a stride are each tightly packed from their own offset: defined"),
    rule("MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT", Refuse, "attributes of one primitive with different counts: vertex indices run past the shorter"),
    rule("MESH_PRIMITIVE_INVALID_ATTRIBUTE", Load, "attribute names Lucent does not know are kept, not read"),
    rule("MESH_PRIMITIVE_INDEXED_SEMANTIC_CONTINUITY", Load, "a gap in TEXCOORD_n numbering: sets are looked up by number"),
    rule("MESH_PRIMITIVE_TOO_FEW_TEXCOORDS", Load, "a texture naming a UV set the primitive lacks: the renderer treats it as absent (a warning), never reads past the vertex data"),
    rule("MESH_PRIMITIVE_POSITION_ACCESSOR_WITHOUT_BOUNDS", Load, "bounds are computed from the data"),
    rule("MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH", Load, "Lucent does not skin"),
    rule("MESH_PRIMITIVE_NO_TANGENT_SPACE", Load, "a primitive without tangents whose material needs a tangent frame (normal, clearcoat normal, anisotropy) gets generated ones"),
    rule("MESH_PRIMITIVE_MORPH_TARGET_NO_BASE_ACCESSOR", Load, "Lucent does not morph: targets are kept"),
    rule("MESH_PRIMITIVE_MORPH_TARGET_INVALID_ATTRIBUTE_COUNT", Refuse, "morph targets are geometry: deformation reads them per base vertex"),
    rule("MESH_PRIMITIVES_UNEQUAL_TARGETS_COUNT", Load, "Lucent does not morph: targets are kept"),
    rule("MESH_INVALID_WEIGHTS_COUNT", Load, "Lucent does not morph: weights are kept"),
    rule("NODE_WEIGHTS_INVALID", Load, "Lucent does not morph: weights are kept"),
    // Nodes and scenes.
    rule("NODE_LOOP", Refuse, "the node graph has a cycle: not a forest"),
    rule("NODE_PARENT_OVERRIDE", Refuse, "a node with two parents: not a forest"),
    rule("SCENE_NON_ROOT_NODE", Refuse, "a scene root that is another node's child: its world matrix is ambiguous"),
    rule("NODE_MATRIX_TRS", Refuse, "both matrix and TRS: the local transform is ambiguous"),
    rule("NODE_MATRIX_NON_TRS", Load, "any affine matrix renders; an edit that needs TRS keeps the matrix and says so"),
    rule("ROTATION_NON_UNIT", Load, "a rotation is defined up to normalisation, which readers apply"),
    // Cameras, images, lights, variants.
    rule("CAMERA_XMAG_YMAG_ZERO", Load, "a camera's projection is used only when rendering through that camera, which must refuse it there"),
    rule("CAMERA_ZFAR_LEQUAL_ZNEAR", Load, "a camera's projection is used only when rendering through that camera, which must refuse it there"),
    rule("IMAGE_DATA_INVALID", Load, "images are decoded only to render: a warning, an error only where a texture needs it"),
    rule("IMAGE_UNEXPECTED_EOS", Load, "images are decoded only to render: a warning, an error only where a texture needs it"),
    rule("IMAGE_MIME_TYPE_INVALID", Load, "images are decoded only to render: a warning, an error only where a texture needs it"),
    rule("IMAGE_NON_ENABLED_MIME_TYPE", Load, "images are decoded only to render: a warning, an error only where a texture needs it"),
    rule("IMAGE_BUFFER_VIEW_WITH_BYTESTRIDE", Load, "the image's bytes are the view's bytes; the stride does not apply to them"),
    rule("TEXTURE_INVALID_IMAGE_MIME_TYPE", Load, "images are decoded only to render: a warning, an error only where a texture needs it"),
    rule("KHR_LIGHTS_PUNCTUAL_LIGHT_SPOT_ANGLES", Refuse, "outer cone angle not above the inner one: the spot falloff Lucent uploads is undefined"),
    rule("KHR_MATERIALS_VARIANTS_NON_UNIQUE_VARIANT", Refuse, "two materials for one variant: which one renders is undefined"),
];

/// Assets whose outcome is not what [`RULES`] make of their codes, each with the reason.
const EXCEPTIONS: &[(&str, Outcome, &str)] = &[
    (
        "base/data/root/extensions_non_objects.gltf",
        Outcome::Load,
        "TYPE_MISMATCH only on the payloads of six unknown extensions (KHR_invalid1..6): Lucent keeps unknown extensions verbatim and derives nothing from them",
    ),
    (
        "base/data/asset/min_version_valid.gltf",
        Outcome::Refuse,
        "valid, but its minVersion is 2.1: a file that says it needs glTF 2.1 is refused by name rather than read as 2.0 (issue 10)",
    ),
    (
        "base/data/camera/infinite_znear.gltf",
        Outcome::Refuse,
        "VALUE_NOT_IN_RANGE on a camera, but the value is the JSON number 1e400, beyond f64: it cannot be held, so the document could not be saved as read",
    ),
];

// ---------------------------------------------------------------------------------------
// Reports and documents.

struct Message {
    code: String,
    pointer: String,
}

struct Asset {
    meta: ValidatorAsset,
    errors: Vec<Message>,
    expected: Outcome,
    /// Why: the deciding rule or the exception.
    because: String,
}

impl Asset {
    fn codes(&self) -> BTreeSet<&str> {
        self.errors.iter().map(|m| m.code.as_str()).collect()
    }
}

fn read_report(path: &Path) -> Vec<Message> {
    let report: Value = serde_json::from_slice(&std::fs::read(path).expect("report readable"))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let issues = &report["issues"];
    let messages = issues["messages"]
        .as_array()
        .unwrap_or_else(|| panic!("{}: no issues.messages", path.display()));
    let errors: Vec<Message> = messages
        .iter()
        .filter(|m| m["severity"] == 0)
        .map(|m| Message {
            code: m["code"].as_str().expect("code").to_owned(),
            pointer: m["pointer"].as_str().unwrap_or("").to_owned(),
        })
        .collect();
    assert_eq!(
        Some(errors.len() as u64),
        issues["numErrors"].as_u64(),
        "{}: numErrors",
        path.display()
    );
    errors
}

/// The JSON document of a `.gltf` or `.glb` and whether a GLB has a BIN chunk; `None`
/// when there is no readable document (the report's codes decide those).
fn read_document(path: &Path) -> Option<(Value, bool)> {
    let bytes = std::fs::read(path).expect("asset readable");
    if path.extension().is_some_and(|e| e == "glb") {
        let (json, bin) = glb_chunks(&bytes)?;
        Some((serde_json::from_slice(json).ok()?, bin.is_some()))
    } else {
        Some((serde_json::from_slice(&bytes).ok()?, false))
    }
}

/// The JSON chunk and the BIN chunk (if any) of a well-formed GLB.
fn glb_chunks(bytes: &[u8]) -> Option<(&[u8], Option<&[u8]>)> {
    let u32_at = |at: usize| -> Option<usize> {
        let b = bytes.get(at..at + 4)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    if bytes.get(..4)? != b"glTF" {
        return None;
    }
    let json_len = u32_at(12)?;
    (u32_at(16)? == 0x4E4F_534A).then_some(())?;
    let json = bytes.get(20..20 + json_len)?;
    let next = 20 + json_len;
    let bin = match (u32_at(next), u32_at(next + 4)) {
        (Some(len), Some(0x004E_4942)) => bytes.get(next + 8..next + 8 + len),
        _ => None,
    };
    Some((json, bin))
}

fn index(v: &Value) -> Option<usize> {
    v.as_u64().map(|i| i as usize)
}

fn array<'a>(doc: &'a Value, key: &str) -> &'a [Value] {
    doc.get(key).and_then(Value::as_array).map_or(&[], |a| a)
}

/// The accessors, buffer views and buffers Lucent reads: those of mesh-primitive attributes
/// and indices (of every mesh: all are registered as render primitives) and of
/// `EXT_mesh_gpu_instancing`. Morph targets, skins and animations are kept, not read.
#[derive(Default)]
struct Needed {
    accessors: BTreeSet<usize>,
    views: BTreeSet<usize>,
    buffers: BTreeSet<usize>,
}

impl Needed {
    fn of(doc: &Value) -> Needed {
        let mut needed = Needed::default();
        for mesh in array(doc, "meshes") {
            for prim in array(mesh, "primitives") {
                if let Some(attributes) = prim.get("attributes").and_then(Value::as_object) {
                    needed
                        .accessors
                        .extend(attributes.values().filter_map(index));
                }
                needed.accessors.extend(prim.get("indices").and_then(index));
            }
        }
        for node in array(doc, "nodes") {
            let instancing = &node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
            if let Some(attributes) = instancing.as_object() {
                needed
                    .accessors
                    .extend(attributes.values().filter_map(index));
            }
        }
        let accessors = array(doc, "accessors");
        for &a in &needed.accessors {
            let Some(accessor) = accessors.get(a) else {
                continue;
            };
            let sparse = &accessor["sparse"];
            needed.views.extend(
                [
                    &accessor["bufferView"],
                    &sparse["indices"]["bufferView"],
                    &sparse["values"]["bufferView"],
                ]
                .into_iter()
                .filter_map(index),
            );
        }
        let views = array(doc, "bufferViews");
        for &v in &needed.views {
            needed
                .buffers
                .extend(views.get(v).and_then(|view| index(&view["buffer"])));
        }
        needed
    }

    /// Whether the object a pointer starts with (`/accessors/N`, `/bufferViews/N`,
    /// `/buffers/N`) is read.
    fn names(&self, pointer: &str) -> bool {
        let mut parts = pointer.split('/').skip(1);
        let (Some(kind), Some(Ok(i))) = (parts.next(), parts.next().map(str::parse::<usize>))
        else {
            panic!("RefuseIfRead applied to pointer {pointer:?}, which names no accessor, buffer view or buffer");
        };
        match kind {
            "accessors" => self.accessors.contains(&i),
            "bufferViews" => self.views.contains(&i),
            "buffers" => self.buffers.contains(&i),
            _ => panic!("RefuseIfRead applied to pointer {pointer:?}"),
        }
    }
}

/// The first rule that covers a message; panics when none does (the table must grow).
fn rule_for(m: &Message) -> &'static Rule {
    RULES
        .iter()
        .find(|r| r.code == m.code && r.scope.matches(&m.pointer))
        .unwrap_or_else(|| {
            panic!(
                "no rule for error {} at {:?}: add one to RULES and docs/CONFORMANCE.md",
                m.code, m.pointer
            )
        })
}

/// The expected outcome of an asset and why.
fn expect(meta: &ValidatorAsset, errors: &[Message]) -> (Outcome, String) {
    if let Some((_, outcome, why)) = EXCEPTIONS.iter().find(|(name, ..)| *name == meta.name) {
        return (*outcome, format!("exception: {why}"));
    }
    let needed = read_document(&meta.path).map(|(doc, bin)| (Needed::of(&doc), doc, bin));
    for m in errors {
        let rule = rule_for(m);
        let refuse = match rule.verdict {
            Verdict::Load => false,
            Verdict::Refuse => true,
            Verdict::RefuseIfRead => needed.as_ref().is_none_or(|(n, ..)| n.names(&m.pointer)),
        };
        if refuse {
            return (
                Outcome::Refuse,
                format!("{} at {:?}: {}", m.code, m.pointer, rule.why),
            );
        }
    }
    // Data absent on purpose (a buffer without bytes) never refuses: it loads with a
    // warning and fails where it is read (`data_absent_on_purpose_fails_where_it_is_read`).
    let why = if errors.is_empty() {
        "valid".to_owned()
    } else {
        "no error concerns what Lucent reads".to_owned()
    };
    (Outcome::Load, why)
}

fn assets() -> Option<Vec<Asset>> {
    let tests = lucent_testdata::validator_tests()?;
    let metas = tests.assets();
    // The folder's README: 372 assets at this commit, 129 of them valid.
    assert_eq!(metas.len(), 372, "assets in {}", tests.dir().display());
    let assets: Vec<Asset> = metas
        .into_iter()
        .map(|meta| {
            let errors = read_report(&meta.report);
            let (expected, because) = expect(&meta, &errors);
            Asset {
                meta,
                errors,
                expected,
                because,
            }
        })
        .collect();
    let valid = assets.iter().filter(|a| a.errors.is_empty()).count();
    assert_eq!(valid, 129, "assets without errors");
    Some(assets)
}

// ---------------------------------------------------------------------------------------
// Running Lucent on an asset.

#[derive(Debug)]
enum Actual {
    /// Loaded and flattened.
    Loaded,
    /// Refused by `load`, or by `Scene::new` after a successful load.
    Refused {
        stage: &'static str,
        message: String,
    },
    Panicked(String),
    Hung,
}

const TIME_LIMIT: Duration = Duration::from_secs(60);

/// Runs `f` on its own thread, catching a panic and giving up after [`TIME_LIMIT`].
fn guarded<T: Send + 'static>(
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<Result<T, String>, ()> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let result = panic::catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
            payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "non-string panic".into())
        });
        let _ = send.send(result);
    });
    receive.recv_timeout(TIME_LIMIT).map_err(|_| ())
}

fn run(path: &Path) -> Actual {
    let path = path.to_owned();
    let outcome = guarded(
        move || match lucent_scene::load::load(&path, &LoadOptions::default()) {
            Err(e) => Actual::Refused {
                stage: "load",
                message: e.to_string(),
            },
            Ok(model) => match Scene::new(model) {
                Ok(_) => Actual::Loaded,
                Err(e) => Actual::Refused {
                    stage: "Scene::new",
                    message: e.to_string(),
                },
            },
        },
    );
    match outcome {
        Ok(Ok(actual)) => actual,
        Ok(Err(panic)) => Actual::Panicked(panic),
        Err(()) => Actual::Hung,
    }
}

/// Words of which a refusal's message must contain one (case-insensitively): the object
/// or the problem it names.
const NAMES: &[&str] = &[
    "accessor",
    "buffer",
    "view",
    "node",
    "mesh",
    "primitive",
    "material",
    "texture",
    "image",
    "sampler",
    "skin",
    "animation",
    "camera",
    "scene",
    "light",
    "variant",
    "extension",
    "asset",
    "version",
    "json",
    "glb",
    "uri",
    "chunk",
];

/// Why a refusal's message is not good enough, if it is not.
fn message_problem(message: &str) -> Option<&'static str> {
    let lower = message.to_lowercase();
    if message.trim().is_empty() {
        Some("empty message")
    } else if message.contains('\n') {
        Some("message is more than one line")
    } else if !NAMES.iter().any(|w| lower.contains(w)) {
        Some("message names no object or problem")
    } else {
        None
    }
}

/// The rows of the docs' rule table, as the docs must have them.
fn documented_row(r: &Rule) -> String {
    let verdict = match r.verdict {
        Verdict::Load => "load",
        Verdict::Refuse => "refuse",
        Verdict::RefuseIfRead => "refuse if read",
    };
    format!(
        "| `{}` | {} | {verdict} | {} |",
        r.code,
        r.scope.describe(),
        r.why
    )
}

fn docs() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/CONFORMANCE.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

// ---------------------------------------------------------------------------------------
// The tests.

/// Runs everywhere (no asset needed): the table and the docs agree, row for row, and no
/// code/scope pair is listed twice.
#[test]
fn the_rule_table_is_the_documented_one() {
    let docs = docs();
    let documented: BTreeSet<&str> = docs.lines().filter(|l| l.starts_with("| `")).collect();
    let rows: Vec<String> = RULES.iter().map(documented_row).collect();
    let missing: Vec<&String> = rows
        .iter()
        .filter(|r| !documented.contains(r.as_str()))
        .collect();
    let extra: Vec<&&str> = documented
        .iter()
        .filter(|d| !rows.iter().any(|r| r == *d))
        .collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "docs/CONFORMANCE.md and RULES differ.\nnot in the docs:\n{}\nonly in the docs:\n{}",
        missing
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n"),
        extra.iter().map(|s| **s).collect::<Vec<_>>().join("\n")
    );
    let mut seen = BTreeSet::new();
    for r in RULES {
        assert!(
            seen.insert((r.code, r.scope.describe())),
            "{} {} listed twice",
            r.code,
            r.scope.describe()
        );
    }
    for (name, _, why) in EXCEPTIONS {
        assert!(
            docs.contains(&format!("`{name}`")),
            "exception {name} not in the docs"
        );
        assert!(docs.contains(why), "the docs' reason for {name} differs");
    }
}

/// Also runs while the conformance test below waits for the loader: every error code the
/// reports contain has a rule, every rule and exception is used, and every valid asset is
/// expected to load unless an exception refuses it.
#[test]
fn every_reported_error_has_a_rule_and_every_rule_is_used() {
    let Some(assets) = assets() else {
        return;
    };
    let mut used = BTreeSet::new();
    for a in &assets {
        for m in &a.errors {
            let r = rule_for(m);
            used.insert((r.code, r.scope.describe()));
        }
    }
    let unused: Vec<String> = RULES
        .iter()
        .filter(|r| !used.contains(&(r.code, r.scope.describe())))
        .map(|r| format!("{} ({})", r.code, r.scope.describe()))
        .collect();
    assert!(unused.is_empty(), "rules no asset uses: {unused:?}");
    for (name, ..) in EXCEPTIONS {
        assert!(
            assets.iter().any(|a| a.meta.name == *name),
            "exception for a missing asset: {name}"
        );
    }
    for a in assets.iter().filter(|a| a.errors.is_empty()) {
        assert!(
            a.expected == Outcome::Load || a.because.starts_with("exception"),
            "{}: valid but expected {:?} ({})",
            a.meta.name,
            a.expected,
            a.because
        );
    }
    let refused = assets
        .iter()
        .filter(|a| a.expected == Outcome::Refuse)
        .count();
    eprintln!(
        "{} assets: {} expected to load, {refused} to be refused",
        assets.len(),
        assets.len() - refused
    );
}

#[test]
fn validator_assets_load_or_are_refused_as_their_reports_say() {
    let Some(assets) = assets() else {
        return;
    };
    // (expected, actual kind) → count
    let mut table: BTreeMap<(Outcome, &'static str), usize> = BTreeMap::new();
    let mut mismatches = Vec::new();
    for a in &assets {
        let actual = run(&a.meta.path);
        let (kind, problem): (&'static str, Option<String>) = match (&actual, a.expected) {
            (Actual::Loaded, Outcome::Load) => ("loaded", None),
            (Actual::Loaded, Outcome::Refuse) => ("loaded", Some("loaded, must be refused".into())),
            (Actual::Refused { message, .. }, Outcome::Refuse) => (
                "refused",
                message_problem(message).map(|p| format!("refused as expected, but {p}")),
            ),
            (Actual::Refused { stage, .. }, Outcome::Load) => {
                ("refused", Some(format!("refused by {stage}, must load")))
            }
            (Actual::Panicked(_), _) => ("panicked", Some("panicked".into())),
            (Actual::Hung, _) => ("hung", Some(format!("did not finish in {TIME_LIMIT:?}"))),
        };
        *table.entry((a.expected, kind)).or_default() += 1;
        eprintln!(
            "{:<7} {kind:<9} {}: {}",
            format!("{:?}", a.expected),
            a.meta.name,
            match &actual {
                Actual::Refused { stage, message } => format!("{stage}: {message}"),
                _ => String::new(),
            }
        );
        if let Some(problem) = problem {
            let text = match &actual {
                Actual::Loaded => "loaded".into(),
                Actual::Refused { stage, message } => format!("{stage}: {message}"),
                Actual::Panicked(p) => format!("panic: {p}"),
                Actual::Hung => "hung".into(),
            };
            mismatches.push(format!(
                "{}\n    codes: {:?}\n    expected: {:?} ({})\n    actual: {problem}\n    text: {text}",
                a.meta.name,
                a.codes(),
                a.expected,
                a.because
            ));
        }
    }
    eprintln!("expected  actual    assets");
    for ((expected, kind), n) in &table {
        eprintln!("{:<9} {kind:<9} {n}", format!("{expected:?}"));
    }
    eprintln!("{} of {} assets mismatch", mismatches.len(), assets.len());
    assert!(
        mismatches.is_empty(),
        "mismatches:\n{}",
        mismatches.join("\n")
    );
}

// ---------------------------------------------------------------------------------------
// Saving.

/// A folder of its own under the system's temporary folder.
fn scratch_dir() -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let dir =
        std::env::temp_dir().join(format!("lucent-conformance-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    dir
}

/// The JSON document of a saved or original file.
fn document_of(path: &Path) -> Result<Value, String> {
    read_document(path)
        .map(|(doc, _)| doc)
        .ok_or_else(|| format!("{}: no readable JSON document", path.display()))
}

/// Differences between two JSON values, by value: objects by key (order ignored), arrays
/// element by element, numbers as f64 (`1` equals `1.0`; 0.075 does not equal
/// 0.07500000298023224). Each difference is `pointer: left → right`.
fn json_differences(left: &Value, right: &Value, at: &str, out: &mut Vec<String>) {
    match (left, right) {
        (Value::Number(a), Value::Number(b)) => {
            if a.as_f64() != b.as_f64() {
                out.push(format!("{at}: {a} → {b}"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (key, value) in a {
                let path = format!("{at}/{}", key.replace('~', "~0").replace('/', "~1"));
                match b.get(key) {
                    Some(other) => json_differences(value, other, &path, out),
                    None => out.push(format!("{path}: {} → absent", short(value))),
                }
            }
            for (key, value) in b {
                if !a.contains_key(key) {
                    let path = format!("{at}/{}", key.replace('~', "~0").replace('/', "~1"));
                    out.push(format!("{path}: absent → {}", short(value)));
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                json_differences(x, y, &format!("{at}/{i}"), out);
            }
            if a.len() != b.len() {
                out.push(format!("{at}: {} elements → {}", a.len(), b.len()));
            }
        }
        _ => {
            if left != right {
                out.push(format!("{at}: {} → {}", short(left), short(right)));
            }
        }
    }
}

fn short(v: &Value) -> String {
    let text = v.to_string();
    if text.chars().count() > 60 {
        format!("{}…", text.chars().take(60).collect::<String>())
    } else {
        text
    }
}

/// Where bytes are stored is the container's business; what they are is not. Both documents
/// are brought to the same layout before comparing:
/// - everywhere: `extensionsUsed`/`extensionsRequired` are sets (sorted);
/// - `.gltf`: a buffer or image that was a `data:` URI (or, for buffers, the GLB BIN chunk)
///   may get a file URI of the saver's choosing, so those URIs are dropped on both sides;
///   every other URI must be kept as it was;
/// - `.glb`: buffers are merged into the BIN chunk and images move into buffer views, so
///   `buffers`, buffer views' `buffer`/`byteOffset`, and images' `uri`/`bufferView` are
///   dropped, a `mimeType` the saver had to add is dropped, and buffer views the saver
///   appended for images are dropped.
fn normalize(original: &Value, saved: &Value, glb: bool) -> (Value, Value) {
    let (mut a, mut b) = (original.clone(), saved.clone());
    for doc in [&mut a, &mut b] {
        for key in ["extensionsUsed", "extensionsRequired"] {
            if let Some(Value::Array(list)) = doc.get_mut(key) {
                list.sort_by_key(|v| v.to_string());
            }
        }
    }
    if glb {
        let original_views = array(original, "bufferViews").len();
        let image_views: BTreeSet<usize> = array(saved, "images")
            .iter()
            .filter_map(|i| index(&i["bufferView"]))
            .collect();
        if let Some(Value::Array(views)) = b.get_mut("bufferViews") {
            let appended: Vec<usize> = (original_views..views.len()).collect();
            if appended.iter().all(|i| image_views.contains(i)) {
                views.truncate(original_views);
            }
        }
        if array(&b, "bufferViews").is_empty() && original.get("bufferViews").is_none() {
            strip(&mut b, "bufferViews");
        }
        let had_mime: Vec<bool> = array(original, "images")
            .iter()
            .map(|i| i.get("mimeType").is_some())
            .collect();
        for doc in [&mut a, &mut b] {
            strip(doc, "buffers");
            for view in array_mut(doc, "bufferViews") {
                strip(view, "buffer");
                strip(view, "byteOffset");
            }
        }
        for (i, image) in array_mut(&mut b, "images").iter_mut().enumerate() {
            if !had_mime.get(i).copied().unwrap_or(true) {
                strip(image, "mimeType");
            }
        }
        for doc in [&mut a, &mut b] {
            for image in array_mut(doc, "images") {
                strip(image, "uri");
                strip(image, "bufferView");
            }
        }
    } else {
        let movable = |v: &Value, buffer: bool| match v.get("uri").and_then(Value::as_str) {
            None => buffer,
            Some(uri) => uri.starts_with("data:"),
        };
        for (key, buffer) in [("buffers", true), ("images", false)] {
            let free: Vec<bool> = array(original, key)
                .iter()
                .map(|v| movable(v, buffer))
                .collect();
            for doc in [&mut a, &mut b] {
                for (i, item) in array_mut(doc, key).iter_mut().enumerate() {
                    if free.get(i).copied().unwrap_or(false) {
                        strip(item, "uri");
                    }
                }
            }
        }
    }
    (a, b)
}

fn strip(v: &mut Value, key: &str) {
    if let Value::Object(map) = v {
        map.shift_remove(key);
    }
}

fn array_mut<'a>(doc: &'a mut Value, key: &str) -> &'a mut [Value] {
    match doc.get_mut(key) {
        Some(Value::Array(items)) => items,
        _ => &mut [],
    }
}

/// Saves `model`, reloads the file, saves the reloaded model again: the first file's JSON
/// must equal `original` (up to [`normalize`]), and the second file's must equal the first's.
/// Saves, reloads and saves again. A valid asset's first save must equal the original
/// document (by value, container differences normalized); an asset with errors may be
/// mended by the first save (an empty array dropped, a missing extension declared), so
/// there only the second save must equal the first. Both must reload.
fn round_trip(
    model: &lucent_scene::Model,
    original: &Value,
    dir: &Path,
    stem: &str,
    ext: &str,
    valid: bool,
) -> Result<(), String> {
    let first = dir.join(format!("{ext}-1")).join(format!("{stem}.{ext}"));
    let second = dir.join(format!("{ext}-2")).join(format!("{stem}.{ext}"));
    match save::save(model, &first, &SaveOptions::default()) {
        // A buffer with neither bytes nor URI has no place in a GLB; the save says so.
        Err(save::SaveError::NotInGlb(_)) if ext == "glb" => return Ok(()),
        Err(e) => return Err(format!("save: {e}")),
        Ok(_) => {}
    }
    let reloaded = lucent_scene::load::load(&first, &LoadOptions::default())
        .map_err(|e| format!("reload: {e}"))?;
    save::save(&reloaded, &second, &SaveOptions::default())
        .map_err(|e| format!("save of the reloaded model: {e}"))?;
    let saved = document_of(&first)?;
    let mut differences = Vec::new();
    if valid {
        let (a, b) = normalize(original, &saved, ext == "glb");
        json_differences(&a, &b, "", &mut differences);
    }
    lucent_scene::load::load(&second, &LoadOptions::default())
        .map_err(|e| format!("reload of the second save: {e}"))?;
    let mut again = Vec::new();
    json_differences(&saved, &document_of(&second)?, "", &mut again);
    differences.extend(again.into_iter().map(|d| format!("second save {d}")));
    if differences.is_empty() {
        return Ok(());
    }
    let shown = differences.len().min(6);
    Err(format!(
        "{} difference(s): {}{}",
        differences.len(),
        differences[..shown].join("; "),
        if differences.len() > shown {
            "; …"
        } else {
            ""
        }
    ))
}

#[test]
fn every_loadable_validator_asset_saves_and_reloads_to_an_equal_document() {
    let Some(assets) = assets() else {
        return;
    };
    let dir = scratch_dir();
    let mut failures = Vec::new();
    let (mut loaded, mut kept) = (0, 0);
    for (i, a) in assets.iter().enumerate() {
        let path = a.meta.path.clone();
        let here = dir.join(i.to_string());
        let valid = a.errors.is_empty();
        // `None`: the asset does not load (the test above judges that).
        let result = guarded(move || {
            let model = lucent_scene::load::load(&path, &LoadOptions::default()).ok()?;
            let original = document_of(&path).expect("it loaded, so it has a document");
            let stem = path
                .file_stem()
                .expect("stem")
                .to_string_lossy()
                .into_owned();
            Some(
                ["gltf", "glb"]
                    .map(|ext| (ext, round_trip(&model, &original, &here, &stem, ext, valid))),
            )
        });
        match result {
            Ok(Ok(None)) => {}
            Ok(Ok(Some(trips))) => {
                loaded += 1;
                for (ext, trip) in trips {
                    match trip {
                        Ok(()) => kept += 1,
                        Err(problem) => failures.push(format!("{} .{ext}: {problem}", a.meta.name)),
                    }
                }
            }
            Ok(Err(panic)) => failures.push(format!("{}: panicked: {panic}", a.meta.name)),
            Err(()) => failures.push(format!("{}: did not finish in {TIME_LIMIT:?}", a.meta.name)),
        }
    }
    eprintln!(
        "{loaded} assets load; {kept} of {} round trips kept the document, {} did not",
        loaded * 2,
        failures.len()
    );
    if failures.is_empty() {
        let _ = std::fs::remove_dir_all(&dir);
    } else {
        eprintln!("saved files kept in {}", dir.display());
    }
    assert!(loaded > 0, "no asset loads");
    assert!(
        failures.is_empty(),
        "round-trip failures:\n{}",
        failures.join("\n")
    );
}
