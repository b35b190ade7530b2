//! `lucent devices`: the Vulkan devices and what they support.

use anyhow::{Context, Result};

#[derive(clap::Args, Debug)]
pub struct DevicesArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &DevicesArgs) -> Result<()> {
    let devices = lucent_vk::list_devices().context("cannot list Vulkan devices")?;
    if devices.is_empty() {
        anyhow::bail!(
            "no Vulkan device found (install a driver, or run scripts/setup.sh for lavapipe)"
        );
    }
    if args.json {
        let list: Vec<serde_json::Value> = devices
            .iter()
            .map(|d| {
                serde_json::json!({
                    "index": d.index, "name": d.name, "type": format!("{:?}", d.device_type),
                    "api_version": d.api_version.to_string(), "driver": d.driver_name,
                    "ray_tracing": d.supports_ray_tracing(), "ray_query": d.ext_ray_query,
                    "missing": d.ray_tracing_missing(), "unsuitable": d.unsuitable_reason(),
                })
            })
            .collect();
        println!("{}", serde_json::Value::Array(list));
    } else {
        for d in &devices {
            println!("{d}");
        }
    }
    Ok(())
}
