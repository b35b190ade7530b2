//! `lucent`: inspect, edit and render glTF 2.0 scenes from the command line.

mod bench;
mod bench_anim;
mod bench_load;
mod bench_render;
mod devices;
mod edit;
mod gpu;
mod info;
mod render;
mod sequence;
mod source;
mod view;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "lucent",
    version,
    about = "Lucent: a glTF 2.0 scene editor and renderer",
    propagate_version = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Show what a glTF file contains and how it flattens into render nodes.
    Info(info::InfoArgs),
    /// Render a scene headless to PNG or EXR (the built-in demo when no file is given).
    Render(Box<render::RenderArgs>),
    /// List the Vulkan devices and what they support.
    Devices(devices::DevicesArgs),
    /// Apply edits to a glTF file and save the result.
    Edit(edit::EditArgs),
    /// Open the interactive editor window (the built-in demo when no file is given).
    View(Box<view::ViewArgs>),
    /// Measure Lucent's own performance.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        eprintln!("lucent: internal error: {info}");
    }));
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_env("LUCENT_LOG"))
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => info::run(&args),
        Command::Edit(args) => edit::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Devices(args) => devices::run(&args),
        Command::View(args) => view::run(&args),
        Command::Bench(cmd) => bench::run(&cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("lucent: error: {}", chain.join(": "));
            ExitCode::FAILURE
        }
    }
}
