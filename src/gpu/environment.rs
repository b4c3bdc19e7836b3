//! The device settings a command takes from its environment: validation, simulated
//! failures and limits for the tests, and the process's deadline. The Vulkan layer takes
//! them as options from its caller and reads no variable itself.

use std::time::Duration;

use crate::gpu::layout::SceneMemory;
use crate::gpu::schedule::KernelShape;
use crate::vk::{ContextOptions, DeviceFeatures, Faults};

/// The options every command opens its device with: `PAPRSEK_VALIDATION=1` (validation,
/// with synchronization validation), `PAPRSEK_WITHHOLD=float64,int64,int64_atomics`
/// (features treated as absent), `PAPRSEK_SUBMISSION_LIMIT=SECONDS`,
/// `PAPRSEK_MEMORY_BUDGET=BYTES`,
/// `PAPRSEK_FAULT=device-lost,out-of-device-memory,out-of-host-memory,present-fails`
/// (failures to simulate), and the process's deadline ([`crate::deadline::for_process`]).
pub fn context_options(device: Option<String>) -> ContextOptions {
    let validation = std::env::var("PAPRSEK_VALIDATION").is_ok_and(|v| v == "1");
    ContextOptions {
        device,
        validation,
        features: DeviceFeatures::default(),
        where_present: DeviceFeatures::default(),
        withhold: withheld_from_env(),
        surface_extensions: Vec::new(),
        // Validation is whole or not at all: a missing barrier renders cleanly on a
        // driver that runs one launch at a time, and only this sees it.
        sync_validation: validation,
        deadline: crate::deadline::for_process(),
        submission_limit: env_number("PAPRSEK_SUBMISSION_LIMIT")
            .and_then(|s: f64| Duration::try_from_secs_f64(s).ok()),
        memory_budget: env_number("PAPRSEK_MEMORY_BUDGET"),
        faults: faults_from_env(),
    }
}

/// A number from an environment variable; one that does not parse is reported once and
/// ignored.
fn env_number<T: std::str::FromStr>(name: &str) -> Option<T> {
    let text = std::env::var(name).ok()?;
    let parsed = text.trim().parse().ok();
    if parsed.is_none() {
        eprintln!("warning: {name}={text} is not a number; it is ignored");
    }
    parsed
}

/// The failures `PAPRSEK_FAULT` names (comma-separated); unknown names are reported.
fn faults_from_env() -> Faults {
    let mut faults = Faults::default();
    let names = std::env::var("PAPRSEK_FAULT").unwrap_or_default();
    for name in names.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        match name {
            "device-lost" => faults.device_lost = true,
            "out-of-device-memory" => faults.out_of_device_memory = true,
            "out-of-host-memory" => faults.out_of_host_memory = true,
            "present-fails" => faults.present_fails = true,
            other => eprintln!(
                "warning: PAPRSEK_FAULT names `{other}`, which is not device-lost, \
                 out-of-device-memory, out-of-host-memory or present-fails; it is ignored"
            ),
        }
    }
    faults
}

/// The features `PAPRSEK_WITHHOLD` names; unknown names are ignored.
fn withheld_from_env() -> DeviceFeatures {
    let names = std::env::var("PAPRSEK_WITHHOLD").unwrap_or_default();
    let has = |name: &str| names.split(',').any(|n| n.trim() == name);
    DeviceFeatures {
        float64: has("float64"),
        int64: has("int64"),
        int64_atomics: has("int64_atomics"),
    }
}

/// Where scenes keep their arrays when the caller does not say: `PAPRSEK_SCENE_MEMORY`
/// (`storage` or `uniform`, for measuring and testing both on one device), else None, the
/// device's preference (`SceneMemory::choose`). Another value is reported and ignored.
pub fn scene_memory() -> Option<SceneMemory> {
    env_choice("PAPRSEK_SCENE_MEMORY")
}

/// The kernel shape asked for by `PAPRSEK_KERNEL_SHAPE` (`cpu` or `gpu`, for testing and
/// measuring both on one device), else None, the shape that suits the device
/// (`KernelShape::of`). Another value is reported and ignored.
pub fn kernel_shape() -> Option<KernelShape> {
    env_choice("PAPRSEK_KERNEL_SHAPE")
}

/// One of a setting's named values from an environment variable; a value that names none
/// is reported (with what the names are) and ignored.
fn env_choice<T: std::str::FromStr<Err = String>>(name: &str) -> Option<T> {
    let text = std::env::var(name).ok()?;
    text.trim()
        .parse()
        .inspect_err(|e| eprintln!("warning: {name}: {e}; it is ignored"))
        .ok()
}

/// The folder the pipeline cache is kept in between processes: `PAPRSEK_PIPELINE_CACHE`
/// (`off` keeps none), else `$XDG_CACHE_HOME/paprsek`, else `$HOME/.cache/paprsek`.
pub fn pipeline_cache_dir() -> Option<std::path::PathBuf> {
    let from = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    match from("PAPRSEK_PIPELINE_CACHE") {
        Some(v) if v == "off" => None,
        Some(v) => Some(v.into()),
        None => from("XDG_CACHE_HOME")
            .map(std::path::PathBuf::from)
            .or_else(|| from("HOME").map(|h| std::path::PathBuf::from(h).join(".cache")))
            .map(|base| base.join("paprsek")),
    }
}
