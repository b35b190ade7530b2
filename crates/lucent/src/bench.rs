//! `lucent bench`: benchmarks of Lucent's own code paths (never timed assertions in tests).

use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use lucent_scene::synthetic::{synthetic_scene, SyntheticParams};
use lucent_scene::{RenderNode, Scene, Trs};
use serde_json::json;

#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {
    /// Flattening and transform-edit costs on a synthetic scene built in memory.
    Scene(SceneBenchArgs),
    /// GPU mirror costs: BLAS build, TLAS build and update, surgical vs full uploads.
    Gpu(GpuBenchArgs),
    /// Raster ms per frame and path-tracing samples per second.
    Render(crate::bench_render::RenderBenchArgs),
    /// Per-frame animation cost: pose and world update, deformation, BLAS refit, TLAS update.
    Anim(crate::bench_anim::AnimBenchArgs),
    /// Loading a large .glb (read, parse, validate, flatten) against serde_json alone.
    Load(crate::bench_load::LoadBenchArgs),
}

#[derive(clap::Args, Debug)]
pub struct GpuBenchArgs {
    /// Instance (render-node) counts to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "10000,100000,1000000")]
    pub instances: Vec<usize>,
    /// Print JSON lines instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub gpu: crate::gpu::GpuArgs,
}

fn gpu(args: &GpuBenchArgs) -> Result<()> {
    let ctx = args.gpu.context()?;
    let mut failed = 0;
    for &n in &args.instances {
        match lucent_render::bench_gpu(&ctx, n) {
            Ok(report) if args.json => println!("{}", serde_json::to_string(&report)?),
            Ok(r) => {
                println!(
                    "{} — {} render nodes ({} requested), {} BLAS, {} triangles",
                    r.device, r.render_nodes, r.requested_instances, r.blas_count, r.blas_triangles
                );
                println!("  BLAS build {:.2} ms ({:.2} Mtri/s)   TLAS build {:.3} ms   TLAS update {:.3} ms", r.blas_build_ms, r.blas_triangles_per_s / 1e6, r.tlas_build_ms, r.tlas_update_ms);
                println!(
                    "  full upload {} bytes in {:.3} ms   surgical ({} edits) {} bytes in {:.3} ms",
                    r.full_upload.bytes,
                    r.full_upload.ms,
                    r.surgical_edits,
                    r.surgical_upload.bytes,
                    r.surgical_upload.ms
                );
                for e in &r.edits {
                    let s = &e.sync;
                    println!(
                        "  {}: edit {:.2} ms, sync {:.2} ms (CPU: thread {:.2} ms, process {:.2} ms) — {} render-node entries{}, {} TLAS instances, TLAS {:?}, {} bytes staged",
                        e.edit,
                        e.edit_ms,
                        e.sync_ms,
                        e.sync_thread_cpu_ms,
                        e.sync_process_cpu_ms,
                        s.render_node_entries,
                        if s.render_nodes_full { " (full)" } else { "" },
                        s.tlas_instances,
                        s.tlas_op,
                        s.staged_bytes
                    );
                }
            }
            Err(e) => {
                failed += 1;
                eprintln!("lucent: {n} instances: {e}");
            }
        }
    }
    crate::gpu::check_validation(&ctx)
        .or_else(|e| if args.gpu.validate { Err(e) } else { Ok(()) })?;
    if failed == args.instances.len() {
        bail!("every size failed");
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct SceneBenchArgs {
    /// Number of nodes of the synthetic scene.
    #[arg(long, default_value_t = 1_000_000)]
    pub nodes: usize,
    /// Repetitions of each measurement (the median is reported).
    #[arg(long, default_value_t = 15)]
    pub iterations: usize,
    /// Seed of the synthetic scene.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(cmd: &BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Scene(args) => scene(args),
        BenchCommand::Gpu(args) => gpu(args),
        BenchCommand::Render(args) => crate::bench_render::run(args),
        BenchCommand::Anim(args) => crate::bench_anim::run(args),
        BenchCommand::Load(args) => crate::bench_load::run(args),
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort_unstable();
    v[v.len() / 2]
}

fn time<T>(f: impl FnOnce() -> T) -> (Duration, T) {
    let t = Instant::now();
    let r = f();
    (t.elapsed(), r)
}

/// Peak resident memory of this process (VmHWM), in bytes, where Linux reports it.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn scene(args: &SceneBenchArgs) -> Result<()> {
    if args.nodes == 0 || args.iterations == 0 {
        bail!("--nodes and --iterations must be at least 1");
    }
    let params = SyntheticParams {
        seed: args.seed,
        ..SyntheticParams::with_nodes(args.nodes)
    };
    let (build_time, model) = time(|| synthetic_scene(&params));
    let (first_parse, scene) = time(|| Scene::new(model));
    let mut scene = scene?;
    let render_nodes = scene.render_nodes().len();

    let mut parse_times = Vec::with_capacity(args.iterations);
    for _ in 0..args.iterations {
        let (t, r) = time(|| scene.parse_scene());
        r?;
        parse_times.push(t);
    }
    let parse = median(parse_times);

    // The same bytes as the render-node array, copied between two buffers already in memory.
    let bytes = std::mem::size_of_val(scene.render_nodes());
    let src = vec![1u8; bytes.max(1)];
    let mut dst = vec![0u8; bytes.max(1)];
    let mut copy_times = Vec::with_capacity(args.iterations);
    for _ in 0..args.iterations {
        let (t, _) = time(|| dst.copy_from_slice(std::hint::black_box(&src)));
        copy_times.push(t);
    }
    std::hint::black_box(&dst);
    let memcpy = median(copy_times);
    drop((src, dst));

    // Leaf TRS edits: nodes with a mesh and no children, spread over the scene.
    let doc = &scene.model().doc;
    let leaves: Vec<usize> = (0..doc.nodes.len())
        .filter(|&n| doc.nodes[n].mesh.is_some() && doc.nodes[n].children.is_empty())
        .step_by((doc.nodes.len() / 1000).max(1))
        .collect();
    scene.take_dirty();
    let mut edit_times = Vec::with_capacity(leaves.len());
    let mut marked = 0usize;
    for (k, &leaf) in leaves.iter().enumerate() {
        let trs = Trs {
            translation: [k as f32 * 0.001, 1.0, 2.0],
            ..Trs::default()
        };
        let (t, r) = time(|| {
            scene.set_node_trs(leaf, trs)?;
            scene.update_world_matrices();
            Ok::<_, lucent_scene::SceneError>(())
        });
        r?;
        edit_times.push(t);
        marked += scene.dirty().ssbo.count();
        scene.take_dirty();
    }
    let edit = if edit_times.is_empty() {
        Duration::ZERO
    } else {
        median(edit_times)
    };
    let edits = structural_edits(&mut scene)?;
    let peak = peak_rss();

    let result = json!({
        "nodes": args.nodes,
        "render_nodes": render_nodes,
        "render_primitives": scene.render_primitives().len(),
        "build_synthetic_ms": ms(build_time),
        "first_parse_ms": ms(first_parse),
        "parse_scene_ms": ms(parse),
        "memcpy_ms": ms(memcpy),
        "parse_to_memcpy_ratio": parse.as_secs_f64() / memcpy.as_secs_f64().max(1e-12),
        "leaf_edit_update_us": edit.as_secs_f64() * 1e6,
        "leaf_edits": leaves.len(),
        "render_nodes_marked_per_edit": marked as f64 / leaves.len().max(1) as f64,
        "bytes_per_render_node": std::mem::size_of::<RenderNode>(),
        "duplicate_subtree_nodes": edits.duplicate_nodes,
        "duplicate_ms": ms(edits.duplicate),
        "duplicate_first_ms": ms(edits.duplicate_first),
        "delete_ms": ms(edits.delete),
        "undo_duplicate_ms": ms(edits.undo_duplicate),
        "undo_delete_ms": ms(edits.undo_delete),
        "reparent_subtree_nodes": edits.reparent_nodes,
        "reparent_ms": ms(edits.reparent),
        "undo_bytes_per_1000_trs_edits": edits.undo_bytes_1000_trs,
        "peak_memory_bytes": peak,
        "threads": available_threads(),
    });
    if args.json {
        println!("{result}");
    } else {
        println!(
            "synthetic scene: {} nodes → {} render nodes, {} render primitives (built in {:.0} ms)",
            args.nodes,
            render_nodes,
            scene.render_primitives().len(),
            ms(build_time)
        );
        println!(
            "parse_scene (median of {}): {:.2} ms   first parse: {:.2} ms",
            args.iterations,
            ms(parse),
            ms(first_parse)
        );
        println!(
            "memcpy of {} MiB (render-node array): {:.2} ms   ratio parse/memcpy: {:.2}",
            bytes / (1 << 20),
            ms(memcpy),
            parse.as_secs_f64() / memcpy.as_secs_f64().max(1e-12)
        );
        println!(
            "leaf TRS edit + update (median of {}): {:.2} µs, {:.1} render nodes marked per edit",
            leaves.len(),
            edit.as_secs_f64() * 1e6,
            marked as f64 / leaves.len().max(1) as f64
        );
        println!(
            "bytes per render node: {}",
            std::mem::size_of::<RenderNode>()
        );
        println!(
            "duplicate {}-node subtree: {:.2} ms (first one {:.2} ms; undo {:.2} ms)   delete it: {:.2} ms (undo {:.2} ms)   vs parse {:.2} ms",
            edits.duplicate_nodes,
            ms(edits.duplicate),
            ms(edits.duplicate_first),
            ms(edits.undo_duplicate),
            ms(edits.delete),
            ms(edits.undo_delete),
            ms(parse)
        );
        println!(
            "reparent {}-node subtree: {:.3} ms",
            edits.reparent_nodes,
            ms(edits.reparent)
        );
        println!(
            "undo history for 1000 TRS edits: {:.1} KiB",
            edits.undo_bytes_1000_trs as f64 / 1024.0
        );
        match peak {
            Some(p) => println!("peak memory: {:.0} MiB", p as f64 / (1u64 << 20) as f64),
            None => println!("peak memory: unknown"),
        }
    }
    Ok(())
}

struct EditTimes {
    duplicate_nodes: usize,
    /// The first duplicate of the session (arrays grow).
    duplicate_first: Duration,
    duplicate: Duration,
    undo_duplicate: Duration,
    delete: Duration,
    undo_delete: Duration,
    reparent_nodes: usize,
    reparent: Duration,
    undo_bytes_1000_trs: usize,
}

/// Subtree sizes of every node of the flattened scene (post-order, without recursion).
fn subtree_sizes(scene: &Scene) -> Vec<usize> {
    let doc = &scene.model().doc;
    let mut size = vec![1usize; doc.nodes.len()];
    let mut order = Vec::with_capacity(doc.nodes.len());
    let roots = scene
        .scene_index()
        .map(|s| doc.scenes[s].nodes.clone())
        .unwrap_or_default();
    let mut stack: Vec<usize> = roots.iter().map(|r| r.value()).collect();
    while let Some(n) = stack.pop() {
        order.push(n);
        stack.extend(doc.nodes[n].children.iter().map(|c| c.value()));
    }
    for &n in order.iter().rev() {
        size[n] += doc.nodes[n]
            .children
            .iter()
            .map(|c| size[c.value()])
            .sum::<usize>();
    }
    size
}

/// Duplicate and delete of a ~10-node subtree, reparent of a ~1000-node subtree (each
/// including the flattening it needs), and the undo history's size for 1000 TRS edits.
fn structural_edits(scene: &mut Scene) -> Result<EditTimes> {
    use lucent_scene::editor::Edit;
    let sizes = subtree_sizes(scene);
    let closest = |target: usize| {
        (0..sizes.len())
            .min_by_key(|&n| sizes[n].abs_diff(target))
            .unwrap_or(0)
    };
    let small = closest(10);
    // The first copy grows every per-node array past its exact load-time size (a
    // reallocation of each); its undo keeps the capacity, so the second copy is the steady
    // state of an editing session.
    let (duplicate_first, r) = time(|| scene.apply(Edit::Duplicate { node: small }));
    r?;
    scene.undo()?;
    let (duplicate, r) = time(|| scene.apply(Edit::Duplicate { node: small }));
    r?;
    let (undo_duplicate, r) = time(|| scene.undo());
    r?;
    let (delete, r) = time(|| scene.apply(Edit::Delete { node: small }));
    r?;
    let (undo_delete, r) = time(|| scene.undo());
    r?;
    let mut big = closest(1000);
    if sizes[big] < 900 {
        // The synthetic hierarchy has no subtree that large: gather whole root subtrees
        // under one new node until it holds about 1000 nodes (not timed).
        let group = scene
            .apply(Edit::AddNode {
                parent: None,
                name: Some("BenchGroup".into()),
            })?
            .created_node
            .unwrap_or(0);
        let roots: Vec<usize> = scene.model().doc.scenes[scene.scene_index().unwrap_or(0)]
            .nodes
            .iter()
            .map(|r| r.value())
            .collect();
        let mut gathered = 1;
        for r in roots.into_iter().filter(|&r| r != group) {
            if gathered >= 1000 {
                break;
            }
            gathered += sizes.get(r).copied().unwrap_or(1);
            scene.apply(Edit::Reparent {
                node: r,
                parent: Some(group),
                keep_world: false,
            })?;
        }
        big = group;
    }
    let big_size = subtree_sizes(scene)[big];
    let target = reparent_target(scene, big)?;
    let (reparent, r) = time(|| {
        scene.apply(Edit::Reparent {
            node: big,
            parent: Some(target),
            keep_world: false,
        })
    });
    r?;
    scene.undo()?;
    let before = scene.history().approx_bytes();
    let n = scene.model().doc.nodes.len();
    for k in 0..1000 {
        scene.apply(Edit::Translate {
            node: (k * 7919) % n,
            offset: [0.01, 0.0, 0.0],
        })?;
    }
    let undo_bytes_1000_trs = scene.history().approx_bytes() - before;
    Ok(EditTimes {
        duplicate_nodes: sizes[small],
        duplicate_first,
        duplicate,
        undo_duplicate,
        delete,
        undo_delete,
        reparent_nodes: big_size,
        reparent,
        undo_bytes_1000_trs,
    })
}

/// A new parent outside the subtree of `big`: a root of another subtree, or (in a small
/// scene whose roots were all gathered under `big`) an empty root added for it, not timed.
fn reparent_target(scene: &mut Scene, big: usize) -> Result<usize> {
    use lucent_scene::editor::Edit;
    let roots = &scene.model().doc.scenes[scene.scene_index().unwrap_or(0)].nodes;
    let other = roots
        .iter()
        .map(|r| r.value())
        .find(|&r| !is_ancestor(scene, r, big) && !is_ancestor(scene, big, r));
    match other {
        Some(r) => Ok(r),
        None => scene
            .apply(Edit::AddNode {
                parent: None,
                name: Some("BenchTarget".into()),
            })?
            .created_node
            .context("adding a node reports the node"),
    }
}

/// Whether `node` lies in the subtree of `root`.
fn is_ancestor(scene: &Scene, node: usize, root: usize) -> bool {
    let mut at = Some(node);
    while let Some(n) = at {
        if n == root {
            return true;
        }
        at = scene.node_parent(n);
    }
    false
}

fn available_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
