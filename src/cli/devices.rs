//! `paprsek devices`: the Vulkan devices and what paprsek needs to know of them.

use paprsek::Result;

pub(crate) fn devices() -> Result<()> {
    for d in paprsek::vk::list_devices()? {
        println!("{}: {} ({})", d.index, d.name, d.kind);
        println!(
            "   driver {} {} (version {:#x}), Vulkan {}",
            d.driver_name,
            d.driver_info,
            d.driver_version,
            d.api_string()
        );
        if d.has_timestamps() {
            println!(
                "   timestamps: {} valid bits, period {} ns",
                d.timestamp_valid_bits, d.timestamp_period
            );
        } else {
            println!("   timestamps: not supported on the compute queue");
        }
        println!(
            "   float64: {}; maxStorageBufferRange {} bytes",
            if d.features.float64 { "yes" } else { "no" },
            d.max_storage_buffer_range
        );
        println!(
            "   subgroups: {} invocations; arithmetic and ballot in compute: {}",
            d.subgroup_size,
            if d.subgroup_arithmetic { "yes" } else { "no" }
        );
        for (i, (size, local)) in d.heaps.iter().enumerate() {
            println!(
                "   heap {i}: {:.1} MiB{}",
                *size as f64 / (1024.0 * 1024.0),
                if *local { ", device-local" } else { "" }
            );
        }
        println!(
            "   memory budget: {}",
            match d.memory_budget {
                Some(bytes) => format!(
                    "{:.1} MiB free in the largest device-local heap (VK_EXT_memory_budget)",
                    bytes as f64 / (1024.0 * 1024.0)
                ),
                None => "not reported; tiles are planned from the heap size".into(),
            }
        );
    }
    Ok(())
}
