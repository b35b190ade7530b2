//! A selection of animations compiled once into flat arrays: decoded samplers, one write
//! per channel, and the layout of what they pose (node entries, weight ranges, object
//! fields). Evaluating it per frame then reads no JSON and allocates nothing.

use std::collections::HashMap;

use super::sampler::{Blend, Sampler};
use super::target::{self, NodeProperty, ObjectKind, Target};
use crate::accessor;
use crate::doc::Interpolation;
use crate::flatten::NONE;
use crate::model::Model;

/// `NodeEntry::mask` bits: which components of the node are posed.
pub(crate) const TRANSLATION: u8 = 1;
pub(crate) const ROTATION: u8 = 2;
pub(crate) const SCALE: u8 = 4;
pub(crate) const VISIBLE: u8 = 8;
pub(crate) const WEIGHTS: u8 = 16;

/// One posed node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NodeEntry {
    pub node: u32,
    pub mask: u8,
    /// Its range of the weight values (empty without weights).
    pub weights: (u32, u32),
}

/// One animated number (or vector) of a material, light or camera.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Field {
    /// Index into `Program::objects`.
    pub object: u32,
    pub path: String,
    /// Its range of the field values.
    pub offset: u32,
    pub width: u32,
}

/// Where one channel's value goes.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Dest {
    Translation(u32),
    Rotation(u32),
    Scale(u32),
    Visible(u32),
    /// A range of the weight values.
    Weights(u32, u32),
    /// A range of the field values.
    Field(u32, u32),
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Write {
    pub sampler: u32,
    pub dest: Dest,
}

/// A decoded sampler: where its key times and values lie in `Program::data`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SamplerDef {
    times: (u32, u32),
    values: (u32, u32),
    pub width: u32,
    interpolation: Interpolation,
    blend: Blend,
}

impl SamplerDef {
    /// The sampler over the program's data.
    #[inline]
    pub fn view<'a>(&self, data: &'a [f32]) -> Sampler<'a> {
        let range = |(start, len): (u32, u32)| &data[start as usize..(start + len) as usize];
        Sampler {
            times: range(self.times),
            values: range(self.values),
            width: self.width as usize,
            interpolation: self.interpolation,
            blend: self.blend,
        }
    }
}

/// A compiled selection.
#[derive(Debug, Clone, Default)]
pub(crate) struct Program {
    pub animations: Vec<usize>,
    /// Every sampler's key times and values, in one buffer (shared where accessors are).
    pub data: Vec<f32>,
    pub samplers: Vec<SamplerDef>,
    /// Per sampler: where its value lies in the scratch buffer.
    pub offsets: Vec<u32>,
    pub scratch_len: usize,
    /// In channel order, so that a later animation overwrites an earlier one.
    pub writes: Vec<Write>,
    /// Node → index into `entries` (`NONE` when not posed); empty when no node is posed.
    pub slot: Vec<u32>,
    pub entries: Vec<NodeEntry>,
    pub weight_len: usize,
    pub objects: Vec<(ObjectKind, usize)>,
    pub fields: Vec<Field>,
    pub field_len: usize,
    /// Channels that animate nothing here, and why (reported once, when compiled).
    pub warnings: Vec<String>,
}

/// Decoded accessors: where each lies in the program's data, and its component count.
#[derive(Default)]
struct Decoded {
    by_accessor: HashMap<usize, ((u32, u32), usize)>,
}

impl Decoded {
    fn read(
        &mut self,
        model: &Model,
        index: usize,
        data: &mut Vec<f32>,
    ) -> Result<((u32, u32), usize), String> {
        if let Some(&hit) = self.by_accessor.get(&index) {
            return Ok(hit);
        }
        let (values, components) = accessor::read_f32(model, index).map_err(|e| e.to_string())?;
        let hit = ((data.len() as u32, values.len() as u32), components);
        data.extend_from_slice(&values);
        self.by_accessor.insert(index, hit);
        Ok(hit)
    }
}

/// Decodes sampler `def` for `target` (or finds it decoded), returning its id.
fn add_sampler(
    p: &mut Program,
    decoded: &mut Decoded,
    model: &Model,
    def: &crate::doc::AnimationSampler,
    target: &Target,
    ids: &mut HashMap<(usize, usize, Blend), u32>,
    (animation, sampler): (usize, usize),
) -> Result<u32, String> {
    let (values, components) = decoded.read(model, def.output.value(), &mut p.data)?;
    let (width, blend) = shape(model, target, components)?;
    let key = (animation, sampler, blend);
    if let Some(&id) = ids.get(&key) {
        return if p.samplers[id as usize].width as usize == width {
            Ok(id)
        } else {
            Err("the sampler is shared by targets of different sizes".into())
        };
    }
    let (times, tc) = decoded.read(model, def.input.value(), &mut p.data)?;
    if tc != 1 {
        return Err("the input is not SCALAR".into());
    }
    let interpolation = def.interpolation.unwrap_or_default();
    let candidate = SamplerDef {
        times,
        values,
        width: width as u32,
        interpolation,
        blend,
    };
    // Checks the shape: one element per key (three for CUBICSPLINE).
    if Sampler::new(
        candidate.view(&p.data).times,
        candidate.view(&p.data).values,
        width,
        interpolation,
        blend,
    )
    .is_none()
    {
        let per_key = if interpolation == Interpolation::Cubicspline {
            3
        } else {
            1
        };
        return Err(format!(
            "{} input keys need {} output values of width {width}, the output has {}",
            times.1,
            times.1 as usize * per_key,
            values.1 as usize / width.max(1)
        ));
    }
    let id = p.samplers.len() as u32;
    p.offsets.push(p.scratch_len as u32);
    p.scratch_len += width;
    p.samplers.push(candidate);
    ids.insert(key, id);
    Ok(id)
}

/// How many floats a target takes, and how its sampler blends.
fn shape(model: &Model, target: &Target, components: usize) -> Result<(usize, Blend), String> {
    let expect = |want: usize, blend: Blend| {
        if components == want {
            Ok((want, blend))
        } else {
            Err(format!(
                "the output has {components} components per element, expected {want}"
            ))
        }
    };
    match target {
        Target::Node { property, node } => match property {
            NodeProperty::Translation | NodeProperty::Scale => expect(3, Blend::Plain),
            NodeProperty::Rotation => expect(4, Blend::Rotation),
            NodeProperty::Visible => expect(1, Blend::Discrete),
            NodeProperty::Weights => match target::morph_targets(&model.doc, *node) {
                Some(n) if n > 0 && components == 1 => Ok((n, Blend::Plain)),
                Some(n) if n > 0 => Err("weights need a SCALAR output".into()),
                _ => Err(format!("node {node} has no mesh with morph targets")),
            },
        },
        Target::Object { width, .. } => match width {
            Some(w) => expect(*w, Blend::Plain),
            None if (1..=4).contains(&components) => Ok((components, Blend::Plain)),
            None => Err(format!("{components} components cannot animate a number")),
        },
    }
}

/// Compiles the channels of `animations` (in order) into a program.
pub(crate) fn compile(model: &Model, animations: &[usize]) -> Program {
    let doc = &model.doc;
    let mut p = Program {
        animations: animations.to_vec(),
        ..Default::default()
    };
    let mut decoded = Decoded::default();
    let mut sampler_ids: HashMap<(usize, usize, Blend), u32> = HashMap::new();
    let mut object_ids: HashMap<(ObjectKind, usize), u32> = HashMap::new();
    let mut field_ids: HashMap<(u32, String), u32> = HashMap::new();
    for &a in animations {
        let Some(anim) = doc.animations.get(a) else {
            continue;
        };
        for (c, channel) in anim.channels.iter().enumerate() {
            let skip = |why: String| format!("animation {a} channel {c}: {why}; skipped");
            let target = match target::resolve(doc, channel) {
                Ok(t) => t,
                Err(why) => {
                    p.warnings.push(skip(why));
                    continue;
                }
            };
            let s = channel.sampler.value();
            let Some(def) = anim.samplers.get(s) else {
                p.warnings.push(skip(format!("sampler {s} does not exist")));
                continue;
            };
            let result = add_sampler(
                &mut p,
                &mut decoded,
                model,
                def,
                &target,
                &mut sampler_ids,
                (a, s),
            );
            let sampler = match result {
                Ok(id) => id,
                Err(why) => {
                    p.warnings.push(skip(why));
                    continue;
                }
            };
            let width = p.samplers[sampler as usize].width;
            let dest = match target {
                Target::Node { node, property } => {
                    match p.node_dest(doc.nodes.len(), node, property, width) {
                        Some(d) => d,
                        None => {
                            p.warnings.push(skip(
                                "the node's weights are posed with another count".into(),
                            ));
                            continue;
                        }
                    }
                }
                Target::Object {
                    kind, index, path, ..
                } => {
                    let object = *object_ids.entry((kind, index)).or_insert_with(|| {
                        p.objects.push((kind, index));
                        p.objects.len() as u32 - 1
                    });
                    let id = match field_ids.get(&(object, path.clone())) {
                        Some(&id) => id,
                        None => {
                            let id = p.fields.len() as u32;
                            p.fields.push(Field {
                                object,
                                path: path.clone(),
                                offset: p.field_len as u32,
                                width,
                            });
                            p.field_len += width as usize;
                            field_ids.insert((object, path), id);
                            id
                        }
                    };
                    let f = &p.fields[id as usize];
                    if f.width != width {
                        p.warnings
                            .push(skip("the property is posed with another size".into()));
                        continue;
                    }
                    Dest::Field(f.offset, width)
                }
            };
            p.writes.push(Write { sampler, dest });
        }
    }
    p
}

impl Program {
    /// Whether `other` poses the same things in the same places, so that values evaluated
    /// under one can be compared with values evaluated under the other.
    pub fn same_layout(&self, other: &Program) -> bool {
        self.entries == other.entries
            && self.weight_len == other.weight_len
            && self.objects == other.objects
            && self.fields == other.fields
            && self.field_len == other.field_len
    }

    /// The entry of `node`, created on first use with every component unposed.
    fn entry(&mut self, node_count: usize, node: usize) -> usize {
        if self.slot.is_empty() {
            self.slot = vec![NONE; node_count];
        }
        if self.slot[node] == NONE {
            self.slot[node] = self.entries.len() as u32;
            self.entries.push(NodeEntry {
                node: node as u32,
                mask: 0,
                weights: (0, 0),
            });
        }
        self.slot[node] as usize
    }

    fn node_dest(
        &mut self,
        node_count: usize,
        node: usize,
        property: NodeProperty,
        width: u32,
    ) -> Option<Dest> {
        let e = self.entry(node_count, node);
        let entry = &mut self.entries[e];
        let e = e as u32;
        Some(match property {
            NodeProperty::Translation => {
                entry.mask |= TRANSLATION;
                Dest::Translation(e)
            }
            NodeProperty::Rotation => {
                entry.mask |= ROTATION;
                Dest::Rotation(e)
            }
            NodeProperty::Scale => {
                entry.mask |= SCALE;
                Dest::Scale(e)
            }
            NodeProperty::Visible => {
                entry.mask |= VISIBLE;
                Dest::Visible(e)
            }
            NodeProperty::Weights => {
                if entry.mask & WEIGHTS == 0 {
                    entry.mask |= WEIGHTS;
                    entry.weights = (self.weight_len as u32, width);
                    self.weight_len += width as usize;
                } else if entry.weights.1 != width {
                    return None;
                }
                Dest::Weights(entry.weights.0, width)
            }
        })
    }

    /// The fields of object `object`.
    pub fn object_fields(&self, object: u32) -> impl Iterator<Item = &Field> {
        self.fields.iter().filter(move |f| f.object == object)
    }
}
