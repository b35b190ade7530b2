//! Creating the Vulkan context from command-line options.

use anyhow::{Context as _, Result};
use lucent_vk::{Context, ContextConfig, DeviceSelector};

/// Options every GPU command takes.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GpuArgs {
    /// Vulkan device: an index or part of its name (see `lucent devices`).
    #[arg(long)]
    pub device: Option<String>,
    /// Turn on the Khronos validation layer and fail on any message it reports.
    #[arg(long)]
    pub validate: bool,
    /// Leave ray tracing off even where the device has it (raster only), as on a device
    /// without it.
    #[arg(long)]
    pub no_ray_tracing: bool,
}

impl GpuArgs {
    pub fn selector(&self) -> DeviceSelector {
        match &self.device {
            None => DeviceSelector::Auto,
            Some(d) => match d.parse::<usize>() {
                Ok(i) => DeviceSelector::Index(i),
                Err(_) => DeviceSelector::Name(d.clone()),
            },
        }
    }

    pub fn context(&self) -> Result<Context> {
        let config = ContextConfig {
            validation: self.validate,
            device: self.selector(),
            ray_tracing: !self.no_ray_tracing,
            ..Default::default()
        };
        let ctx = Context::new(&config).context("cannot start Vulkan")?;
        if let Some(why) = ctx.ray_tracing_unavailable_reason() {
            tracing::info!("ray tracing is off on {}: {why}", ctx.info().name);
        }
        Ok(ctx)
    }
}

/// Fails when the validation layer reported warnings or errors (with `--validate`).
pub fn check_validation(ctx: &Context) -> Result<()> {
    let problems: Vec<String> = ctx
        .validation_messages()
        .into_iter()
        .filter(|m| m.is_problem())
        .map(|m| format!("{} {}", m.id_name, m.text))
        .collect();
    if !problems.is_empty() {
        anyhow::bail!(
            "the validation layer reported {} problem(s); first: {}",
            problems.len(),
            problems[0]
        );
    }
    Ok(())
}
