//! Prints every Vulkan device with its capabilities (what `lucent devices` will show).

fn main() {
    match lucent_vk::list_devices() {
        Ok(devices) if devices.is_empty() => println!("no Vulkan devices"),
        Ok(devices) => {
            for d in devices {
                println!("{d}");
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
