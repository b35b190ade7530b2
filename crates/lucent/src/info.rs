//! `lucent info`: counts, hierarchy and render nodes of a scene, as text or JSON.

use std::io::{BufWriter, Write};

use anyhow::Result;
use glam::Vec3;
use lucent_scene::{doc, extensions, Scene};
use serde_json::{json as js, Value};

use crate::inspect;
use crate::source::SceneArgs;

#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Print the node hierarchy of the flattened scene, with meshes, cameras and lights.
    #[arg(long)]
    pub tree: bool,
    /// Print machine-readable JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &InfoArgs) -> Result<()> {
    let scene = args.scene.load()?;
    for w in &scene.model().warnings {
        tracing::warn!("{w}");
        eprintln!("lucent: warning: {}: {w}", args.scene.label());
    }
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    if args.json {
        serde_json::to_writer(&mut out, &to_json(&args.scene.label(), &scene, args.tree))?;
        writeln!(out)?;
    } else {
        write_text(&mut out, &args.scene.label(), &scene, args.tree)?;
    }
    out.flush()?;
    Ok(())
}

struct Counts {
    nodes: usize,
    meshes: usize,
    primitives: usize,
    render_nodes: usize,
    render_primitives: usize,
    materials: usize,
    lights: usize,
    cameras: usize,
    animations: usize,
    skins: usize,
}

fn counts(scene: &Scene) -> Counts {
    let doc = &scene.model().doc;
    Counts {
        nodes: doc.nodes.len(),
        meshes: doc.meshes.len(),
        primitives: doc.meshes.iter().map(|m| m.primitives.len()).sum(),
        render_nodes: scene.render_nodes().len(),
        render_primitives: scene.render_primitives().len(),
        materials: doc.materials.len(),
        lights: extensions::light_count(doc),
        cameras: doc.cameras.len(),
        animations: doc.animations.len(),
        skins: doc.skins.len(),
    }
}

fn opt(v: Option<u32>) -> Value {
    v.map_or(Value::Null, |v| js!(v))
}

/// World-space bounds of render node `i` (the box of its primitive's POSITION min/max,
/// transformed); `null` for deformed geometry, whose box moves with its pose.
fn bounds_json(scene: &Scene, i: usize) -> Value {
    let r = &scene.render_nodes()[i];
    if scene.deformation_of(i as u32).is_some() {
        return Value::Null;
    }
    let Some((lo, hi)) = scene.primitive_bounds(r.render_prim as usize) else {
        return Value::Null;
    };
    let world = r.world.to_affine3a();
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for corner in 0..8 {
        let pick = |bit: usize, a: f32, b: f32| if corner & bit == 0 { a } else { b };
        let p = Vec3::new(
            pick(1, lo.x, hi.x),
            pick(2, lo.y, hi.y),
            pick(4, lo.z, hi.z),
        );
        let w = world.transform_point3(p);
        min = min.min(w);
        max = max.max(w);
    }
    js!({"min": min.to_array(), "max": max.to_array()})
}

fn to_json(label: &str, scene: &Scene, tree: bool) -> Value {
    let c = counts(scene);
    let prims: Vec<Value> = scene
        .render_primitives()
        .iter()
        .map(|p| js!({"mesh": p.mesh, "primitive": p.primitive, "vertex_count": p.vertex_count, "index_count": p.index_count}))
        .collect();
    let nodes: Vec<Value> = scene
        .render_nodes()
        .iter()
        .enumerate()
        .map(|(i, r)| {
            js!({"node": r.node, "name": scene.model().doc.nodes[r.node as usize].name,
                 "primitive": r.primitive, "instance": r.instance, "material": opt(r.material()),
                 "render_prim": r.render_prim, "skin": opt(r.skin()), "visible": r.is_visible(),
                 "world": r.world.to_cols_array().to_vec(), "bounds": bounds_json(scene, i)})
        })
        .collect();
    let mut v = js!({
        "file": label,
        "scene": scene.scene_index(),
        "counts": {"nodes": c.nodes, "meshes": c.meshes, "primitives": c.primitives, "render_nodes": c.render_nodes,
                   "render_primitives": c.render_primitives, "materials": c.materials, "lights": c.lights,
                   "cameras": c.cameras, "animations": c.animations, "skins": c.skins},
        "extensions": inspect::extensions_json(scene.model()),
        "variants": inspect::variants_json(scene.model()),
        "materials": inspect::materials_json(scene.model()),
        "textures": inspect::textures_json(scene.model()),
        "render_primitives": prims,
        "render_nodes": nodes,
        "animations": lucent_scene::anim::summaries(scene.model()).iter().map(|a| js!({
            "index": a.index, "name": a.name, "duration": a.duration, "channels": a.channels,
            "targets": a.targets,
        })).collect::<Vec<_>>(),
        "deformations": scene.deformations().iter().map(|d| js!({
            "render_prim": d.render_prim, "skin": opt((d.skin != lucent_scene::NONE).then_some(d.skin)),
            "morph_weights": d.weights, "render_nodes": d.render_nodes,
        })).collect::<Vec<_>>(),
    });
    if tree {
        v["tree"] = tree_json(scene);
    }
    v
}

/// Pre-order (node, depth) of the flattened scene, without recursion.
fn walk(scene: &Scene) -> Vec<(usize, usize)> {
    let doc = &scene.model().doc;
    let Some(s) = scene.scene_index() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut stack: Vec<(usize, usize)> = doc.scenes[s]
        .nodes
        .iter()
        .rev()
        .map(|n| (n.value(), 0))
        .collect();
    while let Some((n, depth)) = stack.pop() {
        out.push((n, depth));
        if let children @ [_, ..] = doc.nodes[n].children.as_slice() {
            stack.extend(children.iter().rev().map(|c| (c.value(), depth + 1)));
        }
    }
    out
}

fn tree_json(scene: &Scene) -> Value {
    let doc = &scene.model().doc;
    Value::Array(
        walk(scene)
            .into_iter()
            .map(|(n, depth)| {
                let node = &doc.nodes[n];
                js!({"node": n, "depth": depth, "name": node.name, "mesh": node.mesh.map(|m| m.value()),
                     "camera": node.camera.map(|c| c.value()), "light": extensions::node_light(node),
                     "render_nodes": scene.registry().render_nodes_for_node(n).len()})
            })
            .collect(),
    )
}

fn node_label(doc: &doc::Root, n: usize) -> String {
    match doc.nodes.get(n).and_then(|node| node.name.as_deref()) {
        Some(name) => format!("{n} {name:?}"),
        None => n.to_string(),
    }
}

fn write_text(out: &mut impl Write, label: &str, scene: &Scene, tree: bool) -> Result<()> {
    let doc = &scene.model().doc;
    let c = counts(scene);
    writeln!(out, "file: {label}")?;
    match scene.scene_index() {
        Some(s) => {
            let name = doc.scenes[s]
                .name
                .as_deref()
                .map(|n| format!(" {n:?}"))
                .unwrap_or_default();
            writeln!(out, "scene: {s}{name} (of {})", doc.scenes.len())?
        }
        None => writeln!(out, "scene: none")?,
    }
    writeln!(
        out,
        "nodes {}, meshes {}, primitives {}, render nodes {}, render primitives {}, materials {}, lights {}, cameras {}, animations {}, skins {}",
        c.nodes, c.meshes, c.primitives, c.render_nodes, c.render_primitives, c.materials, c.lights, c.cameras, c.animations, c.skins
    )?;
    if !doc.extensions_used.is_empty() {
        writeln!(out, "extensions: {}", doc.extensions_used.join(", "))?;
    }
    inspect::write_text(out, scene.model())?;
    let animations = lucent_scene::anim::summaries(scene.model());
    if !animations.is_empty() {
        writeln!(out, "animations:")?;
        for a in &animations {
            let name = a
                .name
                .as_deref()
                .map(|n| format!(" {n:?}"))
                .unwrap_or_default();
            writeln!(
                out,
                "  {}{name}: {:.3} s, {} channel(s) — {}",
                a.index, a.duration, a.channels, a.targets
            )?;
        }
    }
    if !scene.deformations().is_empty() {
        let skinned = scene
            .deformations()
            .iter()
            .filter(|d| d.skin != lucent_scene::NONE);
        writeln!(
            out,
            "deformed geometries: {} ({} skinned)",
            scene.deformations().len(),
            skinned.count()
        )?;
    }
    if tree {
        writeln!(out, "hierarchy:")?;
        const MAX_INDENT: usize = 32;
        for (n, depth) in walk(scene) {
            let indent = "  ".repeat(depth.min(MAX_INDENT) + 1);
            let deep = if depth > MAX_INDENT {
                format!("[depth {depth}] ")
            } else {
                String::new()
            };
            let node = &doc.nodes[n];
            let mesh = node
                .mesh
                .map(|m| format!(" mesh {}", m.value()))
                .unwrap_or_default();
            let camera = node
                .camera
                .map(|c| format!(" camera {}", c.value()))
                .unwrap_or_default();
            let light = extensions::node_light(node)
                .map(|l| format!(" light {l}"))
                .unwrap_or_default();
            let rn = scene.registry().render_nodes_for_node(n).len();
            let rn = if rn > 0 {
                format!(" → {rn} render node(s)")
            } else {
                String::new()
            };
            writeln!(
                out,
                "{indent}{deep}{}{mesh}{camera}{light}{rn}",
                node_label(doc, n)
            )?;
        }
    }
    writeln!(out, "render nodes:")?;
    for (i, r) in scene.render_nodes().iter().enumerate() {
        let material = r
            .material()
            .map_or_else(|| "default".to_owned(), |m| m.to_string());
        let instanced =
            lucent_scene::extensions::gpu_instancing(&doc.nodes[r.node as usize]).is_some();
        let instance = if instanced {
            format!(" instance {}", r.instance)
        } else {
            String::new()
        };
        let hidden = if r.is_visible() { "" } else { " hidden" };
        writeln!(
            out,
            "  {i}: node {} primitive {}{instance} material {material} render primitive {}{hidden}",
            node_label(doc, r.node as usize),
            r.primitive,
            r.render_prim
        )?;
    }
    Ok(())
}
