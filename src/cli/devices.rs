//! `paprsek devices`: the Vulkan devices and what paprsek needs to know of them.

use clap::Args;

use super::say::data_line;
use paprsek::vk::DeviceInfo;
use paprsek::Result;

#[derive(Args)]
pub(crate) struct DevicesArgs {
    /// Print the devices as a JSON array (docs/regression-testing.md lists the fields).
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn devices(args: &DevicesArgs) -> Result<()> {
    let devices = paprsek::vk::list_devices()?;
    if args.json {
        let all: Vec<serde_json::Value> = devices.iter().map(as_json).collect();
        let text = serde_json::to_string_pretty(&all).expect("plain data serializes");
        data_line(&text);
        return Ok(());
    }
    for d in devices {
        data_line(format_args!("{}: {} ({})", d.index, d.name, d.kind));
        data_line(format_args!(
            "   driver {} {} (version {:#x}), Vulkan {}",
            d.driver_name,
            d.driver_info,
            d.driver_version,
            d.api_string()
        ));
        if d.has_timestamps() {
            data_line(format_args!(
                "   timestamps: {} valid bits, period {} ns",
                d.timestamp_valid_bits, d.timestamp_period
            ));
        } else {
            data_line("   timestamps: not supported on the compute queue");
        }
        data_line(format_args!(
            "   float64: {}; maxStorageBufferRange {} bytes",
            if d.features.float64 { "yes" } else { "no" },
            d.max_storage_buffer_range
        ));
        data_line(format_args!(
            "   subgroups: {} invocations; arithmetic and ballot in compute: {}",
            d.subgroup_size,
            if d.subgroup_arithmetic { "yes" } else { "no" }
        ));
        for (i, (size, local)) in d.heaps.iter().enumerate() {
            data_line(format_args!(
                "   heap {i}: {:.1} MiB{}",
                *size as f64 / (1024.0 * 1024.0),
                if *local { ", device-local" } else { "" }
            ));
        }
        data_line(format_args!(
            "   memory budget: {}",
            match d.memory_budget {
                Some(bytes) => format!(
                    "{:.1} MiB free in the largest device-local heap (VK_EXT_memory_budget)",
                    bytes as f64 / (1024.0 * 1024.0)
                ),
                None => "not reported; tiles are planned from the heap size".into(),
            }
        ));
    }
    Ok(())
}

/// A device as `devices --json` gives it. `identity` is what a golden image is keyed on:
/// the device's name (llvmpipe's names its vector width, which follows the host CPU) and
/// the driver with its version string.
fn as_json(d: &DeviceInfo) -> serde_json::Value {
    let heaps: Vec<serde_json::Value> = d
        .heaps
        .iter()
        .map(|&(bytes, local)| serde_json::json!({ "bytes": bytes, "device_local": local }))
        .collect();
    serde_json::json!({
        "index": d.index,
        "name": d.name,
        "kind": d.kind,
        "vendor": d.vendor(),
        "vendor_id": d.vendor_id,
        "device_id": d.device_id,
        "driver_name": d.driver_name,
        "driver_info": d.driver_info,
        "driver_version": d.driver_version,
        "vulkan": d.api_string(),
        "identity": { "device": d.name, "driver": d.driver() },
        "timestamps": d.has_timestamps().then(|| serde_json::json!({
            "valid_bits": d.timestamp_valid_bits,
            "period_ns": d.timestamp_period,
        })),
        "float64": d.features.float64,
        "subgroup_size": d.subgroup_size,
        "subgroup_arithmetic": d.subgroup_arithmetic,
        "max_storage_buffer_range": d.max_storage_buffer_range,
        "heaps": heaps,
        "memory_budget": d.memory_budget,
    })
}
