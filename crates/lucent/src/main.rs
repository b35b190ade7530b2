//! `lucent`: inspect, edit and render glTF 2.0 scenes from the command line.

mod bench;
mod bench_anim;
mod bench_load;
mod bench_render;
mod convert;
mod devices;
mod edit;
mod edits;
mod gpu;
mod image_out;
mod info;
mod inspect;
mod progress;
mod render;
mod render_args;
mod render_frames;
mod sequence;
mod source;
mod validate;
mod view;

use std::io::IsTerminal;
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
    /// Render a scene headless to PNG, JPEG or EXR (the built-in demo when no file is given).
    Render(Box<render::RenderArgs>),
    /// List the Vulkan devices and what they support.
    Devices(devices::DevicesArgs),
    /// Apply edits to a glTF file and save the result.
    Edit(edit::EditArgs),
    /// Rewrite a glTF file as .gltf (with its files) or .glb, changing nothing else.
    Convert(convert::ConvertArgs),
    /// Check a file as loading does (warnings, the first error, JSON pointers); exit 1 on error.
    Validate(validate::ValidateArgs),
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
        // Colour codes only for a terminal, not in a redirected log.
        .with_ansi(std::io::stderr().is_terminal())
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => info::run(&args),
        Command::Edit(args) => edit::run(&args),
        Command::Convert(args) => convert::run(&args),
        Command::Validate(args) => validate::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Devices(args) => devices::run(&args),
        Command::View(args) => view::run(&args),
        Command::Bench(cmd) => bench::run(&cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lucent: error: {}", error_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line. A cause whose text its parent already shows (an
/// error type that prints its source) is not repeated.
fn error_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !parts.last().is_some_and(|p| p.ends_with(&text)) {
            parts.push(text);
        }
    }
    parts.join(": ")
}
