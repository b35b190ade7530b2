//! `lucent view [FILE]`: the interactive editor window (the demo scene without a file).

use std::path::PathBuf;

use anyhow::{Context as _, Result};

use crate::gpu::GpuArgs;
use crate::render::parse_size_arg;
use crate::source::SceneArgs;

#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Run these steps (input events, waits, screenshots, assertions) and quit after the last;
    /// a failed assertion exits non-zero.
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Write the window's edits as a `lucent edit --script` file when it closes.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Quit without asking, even with unsaved changes.
    #[arg(long)]
    pub no_prompt: bool,
    /// Window size, WIDTHxHEIGHT (logical pixels).
    #[arg(long, default_value = "1280x720", value_parser = parse_size_arg)]
    pub size: (u32, u32),
    /// Present without waiting for vertical blank (MAILBOX or IMMEDIATE where offered).
    #[arg(long)]
    pub no_vsync: bool,
    /// Time this many frames, each re-rendering the viewport (the camera orbits a little
    /// between them), print the frame rate and quit.
    #[arg(long, value_name = "FRAMES")]
    pub bench_frames: Option<u32>,
    /// With --bench-frames: drag a leaf node each frame (as the gizmo does) instead of
    /// orbiting, and also time the edit and the sync.
    #[arg(long, requires = "bench_frames")]
    pub bench_drag: bool,
    /// Show the viewport through a CPU readback, CPU tone mapping and an upload (the first
    /// version's path), to compare with the GPU display pass.
    #[arg(long, hide = true)]
    pub cpu_display: bool,
    /// Open a synthetic scene of this many nodes (as `lucent bench scene` builds) instead of
    /// a file or the demo.
    #[arg(long, value_name = "NODES", conflicts_with = "file")]
    pub synthetic: Option<usize>,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

pub fn run(args: &ViewArgs) -> Result<()> {
    let scene = match args.synthetic {
        Some(n) => {
            let params = lucent_scene::synthetic::SyntheticParams::with_nodes(n);
            lucent_scene::Scene::new(lucent_scene::synthetic::synthetic_scene(&params))
                .context("synthetic scene")?
        }
        None => args.scene.load()?,
    };
    let script = match &args.script {
        Some(p) => Some(lucent_view::script::load(p)?),
        None => None,
    };
    lucent_view::run(lucent_view::ViewOptions {
        scene,
        path: args.scene.file.clone(),
        label: match args.synthetic {
            Some(n) => format!("(synthetic, {n} nodes)"),
            None => args.scene.label(),
        },
        device: args.gpu.selector(),
        validate: args.gpu.validate,
        ray_tracing: !args.gpu.no_ray_tracing,
        script,
        record: args.record.clone(),
        no_prompt: args.no_prompt || args.script.is_some() || args.bench_frames.is_some(),
        size: args.size,
        vsync: !args.no_vsync,
        bench_frames: args.bench_frames,
        bench_drag: args.bench_drag,
        cpu_display: args.cpu_display,
        env_loader: Some(Box::new(|path| {
            crate::render::load_equirect(path).map_err(|e| format!("{e:#}"))
        })),
    })
    .context("lucent view")
}
