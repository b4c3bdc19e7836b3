//! Instance, device choice, the compute queue, the allocator, and the validation layer.

use std::ffi::{c_void, CStr};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::error::check;
use super::error::{Error, Result};
use crate::deadline::Deadline;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";
const INSTALL_HINT: &str = "install the Vulkan loader and a driver, for example \
     `sudo apt-get install libvulkan1 mesa-vulkan-drivers` (lavapipe runs on any CPU)";

/// Optional device features: kernels that use them need them enabled, and they are enabled
/// only when asked for (a device without one refuses to open, saying which).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DeviceFeatures {
    /// `shaderFloat64`: double-precision arithmetic in kernels.
    pub float64: bool,
    /// `shaderInt64`: 64-bit integers in kernels.
    pub int64: bool,
    /// `shaderBufferInt64Atomics` (Vulkan 1.2): 64-bit atomics on storage buffers.
    pub int64_atomics: bool,
}

impl DeviceFeatures {
    /// The names of the features in `self` that `available` lacks.
    pub fn missing_from(&self, available: &DeviceFeatures) -> Vec<&'static str> {
        [
            (self.float64, available.float64, "shaderFloat64"),
            (self.int64, available.int64, "shaderInt64"),
            (
                self.int64_atomics,
                available.int64_atomics,
                "shaderBufferInt64Atomics",
            ),
        ]
        .into_iter()
        .filter(|&(wanted, present, _)| wanted && !present)
        .map(|(_, _, name)| name)
        .collect()
    }
}

/// How to open the device.
#[derive(Debug, Clone, Default)]
pub struct ContextOptions {
    /// A device index (as `paprsek devices` lists them) or a case-insensitive part of its
    /// name. `None`: prefer discrete, then integrated, then virtual, then CPU devices.
    pub device: Option<String>,
    /// Enable the Khronos validation layer; its errors fail the work that caused them.
    pub validation: bool,
    /// Optional features to enable; opening fails if the device lacks one.
    pub features: DeviceFeatures,
    /// Optional features to enable where the device has them (`Context::enabled` says
    /// which were).
    pub where_present: DeviceFeatures,
    /// Features treated as absent whatever the device has, so that tests can see how work
    /// that needs them fails.
    pub withhold: DeviceFeatures,
    /// Instance extensions a window surface needs (`Surface::required_extensions`); with
    /// any, the device is opened with `VK_KHR_swapchain` too, to present to it.
    pub surface_extensions: Vec<&'static CStr>,
    /// With validation on, the layer's synchronization validation too: it reports the
    /// read-after-write and layout hazards that plain validation cannot see.
    pub sync_validation: bool,
    /// The moment every wait for the GPU gives up (a caller's time limit on the whole
    /// work): the wait fails with [`Error::Timeout`] and the submission is abandoned.
    pub deadline: Option<Deadline>,
    /// The longest one submission may take when no deadline is set (default
    /// [`DEFAULT_SUBMISSION_LIMIT`]): a driver that never
    /// signals its fence is reported, not waited on forever.
    pub submission_limit: Option<Duration>,
    /// Treat the device as having only this many bytes of memory:
    /// it becomes the device's reported budget, so that
    /// frames plan their tiles within it, and an allocation past it fails as out of device
    /// memory. How the tests provoke running out of memory on a device with plenty.
    pub memory_budget: Option<u64>,
    /// Failures to simulate, for the tests of how they are reported.
    pub faults: Faults,
}

/// The longest one GPU submission may take unless the caller says otherwise.
pub const DEFAULT_SUBMISSION_LIMIT: Duration = Duration::from_secs(600);

/// Failures a driver cannot be made to produce on demand, simulated where they would
/// surface: how the
/// tests check that each gets its message and exit code, and that nothing is written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Faults {
    /// Every wait for a submission reports `VK_ERROR_DEVICE_LOST` (once the work is done).
    pub device_lost: bool,
    /// Every device-local allocation fails with `VK_ERROR_OUT_OF_DEVICE_MEMORY`.
    pub out_of_device_memory: bool,
    /// Every submission fails with `VK_ERROR_OUT_OF_HOST_MEMORY` (before it is made).
    pub out_of_host_memory: bool,
    /// The first present of the process fails (as with `VK_ERROR_OUT_OF_HOST_MEMORY`).
    pub present_fails: bool,
}

/// What a device is and can do, as far as paprsek cares.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    /// The PCI vendor id (0x10de NVIDIA, 0x1002 AMD, 0x8086 Intel), or a Khronos vendor id
    /// for a driver of no hardware vendor (0x10005 Mesa: lavapipe).
    pub vendor_id: u32,
    pub device_id: u32,
    /// The driver's identity for its pipeline caches: data saved from a cache of another
    /// UUID is of no use to this driver.
    pub pipeline_cache_uuid: [u8; 16],
    /// "discrete GPU", "integrated GPU", "virtual GPU", "CPU" or "other".
    pub kind: &'static str,
    pub driver_name: String,
    pub driver_info: String,
    pub driver_version: u32,
    pub api_version: u32,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period: f32,
    /// Valid bits of the compute queue's timestamps; 0 means no timestamps.
    pub timestamp_valid_bits: u32,
    /// The optional features the device has.
    pub features: DeviceFeatures,
    /// (size in bytes, device-local) of every memory heap.
    pub heaps: Vec<(u64, bool)>,
    /// Bytes the largest device-local heap can still give this process, as the driver
    /// reports it through `VK_EXT_memory_budget` (or as `ContextOptions::memory_budget`
    /// forces it); `None` where neither says.
    pub memory_budget: Option<u64>,
    pub max_storage_buffer_range: u32,
    pub max_uniform_buffer_range: u32,
    /// Texels one texel buffer view may address (`maxTexelBufferElements`).
    pub max_texel_buffer_elements: u32,
    pub max_workgroup_count_x: u32,
    /// Workgroups one dispatch may have along x, y and z (`maxComputeWorkGroupCount`).
    pub max_workgroup_count: [u32; 3],
    /// Invocations per subgroup (0 when the device does not say: Vulkan 1.0).
    pub subgroup_size: u32,
    /// Compute shaders have subgroup basic, ballot and arithmetic operations (Vulkan 1.1),
    /// which the wavefront's queues use to take their entries one atomic per subgroup.
    pub subgroup_arithmetic: bool,
    /// Index of a queue family with compute.
    queue_family: Option<u32>,
    /// Where the device comes when none is named: discrete, then integrated, virtual, CPU
    /// (then by index).
    kind_rank: u32,
}

impl DeviceInfo {
    /// Whether the device is a CPU driver (lavapipe, SwiftShader): its "GPU" work runs on
    /// the host's cores.
    pub fn is_cpu(&self) -> bool {
        self.kind == "CPU"
    }

    /// The vendor's name, from its id ("unknown" for one this layer does not know).
    pub fn vendor(&self) -> &'static str {
        match self.vendor_id {
            0x10de => "NVIDIA",
            0x1002 => "AMD",
            0x8086 => "Intel",
            0x13b5 => "ARM",
            0x5143 => "Qualcomm",
            0x106b => "Apple",
            0x1010 => "Imagination",
            0x10005 => "Mesa",
            _ => "unknown",
        }
    }

    /// The driver as one string: its name and its information (llvmpipe's names Mesa's
    /// version and LLVM's).
    pub fn driver(&self) -> String {
        format!("{} {}", self.driver_name, self.driver_info)
            .trim()
            .to_owned()
    }

    /// `major.minor.patch` of the Vulkan version the device supports.
    pub fn api_string(&self) -> String {
        let v = self.api_version;
        format!(
            "{}.{}.{}",
            vk::api_version_major(v),
            vk::api_version_minor(v),
            vk::api_version_patch(v)
        )
    }

    pub fn has_timestamps(&self) -> bool {
        self.timestamp_valid_bits > 0
    }

    /// Largest device-local heap.
    pub fn device_local_bytes(&self) -> u64 {
        self.heaps
            .iter()
            .filter(|h| h.1)
            .map(|h| h.0)
            .max()
            .unwrap_or(0)
    }

    /// The memory work on this device may plan to use: the budget where one is known,
    /// else the largest device-local heap.
    pub fn usable_bytes(&self) -> u64 {
        self.memory_budget.map_or(self.device_local_bytes(), |b| {
            b.min(self.device_local_bytes())
        })
    }
}

/// Collects validation-layer messages; errors are handed to whoever asks next.
#[derive(Default)]
struct ValidationLog {
    errors: Mutex<Vec<String>>,
}

/// What every Vulkan object needs to destroy itself: shared by the context and the
/// objects made from it, destroyed when the last of them is gone.
pub(super) struct Shared {
    pub(super) entry: ash::Entry,
    pub(super) instance: ash::Instance,
    pub(super) physical: vk::PhysicalDevice,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub(super) device: ash::Device,
    pub(super) allocator: ManuallyDrop<Mutex<Allocator>>,
    validation: Option<Box<ValidationLog>>,
    /// A forced memory budget (`ContextOptions::memory_budget`) and the bytes of the
    /// buffers alive now, which it caps.
    pub(super) forced_budget: Option<u64>,
    pub(super) allocated: AtomicU64,
    pub(super) faults: Faults,
    /// Every submission's wait gives up at this moment, or after `submission_limit`.
    pub(super) deadline: Option<Deadline>,
    pub(super) submission_limit: Duration,
    /// A submission was given up on while the GPU may still run it: nothing it uses may
    /// be destroyed, so the device and what it holds are left to the process's end.
    pub(super) abandoned: AtomicBool,
    /// The simulated present failure has happened (`Faults::present_fails`).
    pub(super) present_fault_taken: AtomicBool,
}

impl Shared {
    /// Marks that a submission was abandoned (see [`Shared::abandoned`]).
    pub(super) fn abandon(&self) {
        self.abandoned.store(true, Ordering::SeqCst);
    }

    pub(super) fn is_abandoned(&self) -> bool {
        self.abandoned.load(Ordering::SeqCst)
    }

    /// True once, for the first present, where `Faults::present_fails` asks for it.
    pub(super) fn take_present_fault(&self) -> bool {
        self.faults.present_fails && !self.present_fault_taken.swap(true, Ordering::SeqCst)
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        if self.is_abandoned() {
            // The GPU may still run the abandoned work: waiting could take as long as the
            // limit that was just enforced, and destroying would free memory in use.
            return;
        }
        // SAFETY: every object made from this device holds an Arc to `Shared`, so none is
        // left; the device is idle once the wait returns.
        unsafe {
            let _ = self.device.device_wait_idle();
            if let Ok(allocator) = self.allocator.lock() {
                let report = allocator.generate_report();
                for leak in &report.allocations {
                    eprintln!(
                        "paprsek: GPU memory leak: `{}` ({} bytes)",
                        leak.name, leak.size
                    );
                }
            }
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some((utils, messenger)) = self.debug.take() {
                utils.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// An open device with one compute queue.
pub struct Context {
    pub(super) shared: Arc<Shared>,
    pub info: DeviceInfo,
    pub(super) queue: vk::Queue,
    pub(super) queue_family: u32,
    /// The optional features enabled on the device: those asked for, and those asked for
    /// where present that the device has.
    pub enabled: DeviceFeatures,
}

unsafe extern "system" fn on_validation_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data; `user` is the ValidationLog that the
    // messenger was created with, which outlives the messenger.
    let message = unsafe {
        data.as_ref()
            .and_then(|d| d.message_as_c_str())
            .map(|m| m.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        // SAFETY: see above.
        if let Some(log) = unsafe { (user as *const ValidationLog).as_ref() } {
            if let Ok(mut errors) = log.errors.lock() {
                errors.push(message);
            }
        }
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        eprintln!("vulkan validation warning: {message}");
    }
    vk::FALSE
}

fn load_entry() -> Result<ash::Entry> {
    // SAFETY: loading the system's Vulkan loader library; nothing else is run.
    unsafe { ash::Entry::load() }.map_err(|e| {
        Error::Unavailable(format!(
            "cannot load the Vulkan loader ({e}); {INSTALL_HINT}"
        ))
    })
}

fn create_instance(
    entry: &ash::Entry,
    validation: bool,
    sync_validation: bool,
    surface_extensions: &[&'static CStr],
) -> Result<ash::Instance> {
    let app = vk::ApplicationInfo::default()
        .application_name(c"paprsek")
        .api_version(vk::API_VERSION_1_2);
    let mut layers = Vec::new();
    let mut extensions: Vec<*const std::ffi::c_char> =
        surface_extensions.iter().map(|e| e.as_ptr()).collect();
    if validation {
        // SAFETY: a plain query of the loader.
        let available = check(
            unsafe { entry.enumerate_instance_layer_properties() },
            "listing Vulkan layers",
        )?;
        let present = available
            .iter()
            .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
        if !present {
            return Err(Error::Unavailable(
                "validation asks for VK_LAYER_KHRONOS_validation, which is not \
                 installed (`sudo apt-get install vulkan-validationlayers`)"
                    .into(),
            ));
        }
        layers.push(VALIDATION_LAYER.as_ptr());
        extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        if sync_validation {
            extensions.push(ash::ext::validation_features::NAME.as_ptr());
        }
    }
    let sync = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&sync);
    let mut info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions);
    // The layer implements VK_EXT_validation_features, which it was checked for above.
    if validation && sync_validation {
        info = info.push_next(&mut features);
    }
    // SAFETY: `info` and everything it points to live until the call returns.
    unsafe { entry.create_instance(&info, None) }.map_err(|result| match result {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
            // Drivers that are installed but fail to load land here too; the loader's own
            // log is the only place that says why.
            Error::Unavailable(format!(
                "no Vulkan driver was found; {INSTALL_HINT}. If a driver is installed, \
                 `VK_LOADER_DEBUG=driver paprsek devices` shows why the loader skipped it"
            ))
        }
        result => Error::Call {
            doing: "creating the Vulkan instance".into(),
            result,
        },
    })
}

fn describe(instance: &ash::Instance, index: usize, pd: vk::PhysicalDevice) -> DeviceInfo {
    // SAFETY: plain queries of a physical device enumerated from this instance.
    unsafe {
        let props = instance.get_physical_device_properties(pd);
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        if props.api_version >= vk::API_VERSION_1_2 {
            let mut props2 = vk::PhysicalDeviceProperties2::default()
                .push_next(&mut driver)
                .push_next(&mut subgroup);
            instance.get_physical_device_properties2(pd, &mut props2);
        } else if props.api_version >= vk::API_VERSION_1_1 {
            let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
            instance.get_physical_device_properties2(pd, &mut props2);
        }
        let subgroup_ops = vk::SubgroupFeatureFlags::BASIC
            | vk::SubgroupFeatureFlags::BALLOT
            | vk::SubgroupFeatureFlags::ARITHMETIC;
        let driver_name = driver
            .driver_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let driver_info = driver
            .driver_info_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let features = instance.get_physical_device_features(pd);
        let mut v12 = vk::PhysicalDeviceVulkan12Features::default();
        if props.api_version >= vk::API_VERSION_1_2 {
            let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut v12);
            instance.get_physical_device_features2(pd, &mut features2);
        }
        let memory = instance.get_physical_device_memory_properties(pd);
        let heaps: Vec<(u64, bool)> = memory
            .memory_heaps_as_slice()
            .iter()
            .map(|h| (h.size, h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL)))
            .collect();
        let memory_budget = reported_budget(instance, pd, props.api_version, &heaps);
        let families = instance.get_physical_device_queue_family_properties(pd);
        let compute = families
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE));
        let (kind, kind_rank) = match props.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => ("discrete GPU", 0),
            vk::PhysicalDeviceType::INTEGRATED_GPU => ("integrated GPU", 1),
            vk::PhysicalDeviceType::VIRTUAL_GPU => ("virtual GPU", 2),
            vk::PhysicalDeviceType::CPU => ("CPU", 3),
            _ => ("other", 4),
        };
        DeviceInfo {
            index,
            name: props
                .device_name_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            kind,
            driver_name,
            driver_info,
            driver_version: props.driver_version,
            api_version: props.api_version,
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            pipeline_cache_uuid: props.pipeline_cache_uuid,
            timestamp_period: props.limits.timestamp_period,
            timestamp_valid_bits: compute.map_or(0, |i| families[i].timestamp_valid_bits),
            features: DeviceFeatures {
                float64: features.shader_float64 == vk::TRUE,
                int64: features.shader_int64 == vk::TRUE,
                int64_atomics: v12.shader_buffer_int64_atomics == vk::TRUE,
            },
            heaps,
            memory_budget,
            max_storage_buffer_range: props.limits.max_storage_buffer_range,
            max_uniform_buffer_range: props.limits.max_uniform_buffer_range,
            max_texel_buffer_elements: props.limits.max_texel_buffer_elements,
            max_workgroup_count_x: props.limits.max_compute_work_group_count[0],
            max_workgroup_count: props.limits.max_compute_work_group_count,
            subgroup_size: subgroup.subgroup_size,
            subgroup_arithmetic: subgroup
                .supported_stages
                .contains(vk::ShaderStageFlags::COMPUTE)
                && subgroup.supported_operations.contains(subgroup_ops),
            queue_family: compute.map(|i| i as u32),
            kind_rank,
        }
    }
}

/// The budget `VK_EXT_memory_budget` reports for the largest device-local heap: what
/// this process can allocate there without the driver paging or failing (its heap size
/// less what other processes hold). `None` where the device lacks the extension.
fn reported_budget(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    api_version: u32,
    heaps: &[(u64, bool)],
) -> Option<u64> {
    if api_version < vk::API_VERSION_1_1 {
        return None;
    }
    // SAFETY: plain queries of a physical device of this instance; the budget struct is
    // chained only when the device has the extension.
    unsafe {
        let extensions = instance.enumerate_device_extension_properties(pd).ok()?;
        let has_budget = extensions
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(ash::ext::memory_budget::NAME));
        if !has_budget {
            return None;
        }
        let mut budget = vk::PhysicalDeviceMemoryBudgetPropertiesEXT::default();
        let mut memory = vk::PhysicalDeviceMemoryProperties2::default().push_next(&mut budget);
        instance.get_physical_device_memory_properties2(pd, &mut memory);
        let (largest, _) = heaps
            .iter()
            .enumerate()
            .filter(|(_, h)| h.1)
            .max_by_key(|(_, h)| h.0)?;
        let usage = budget.heap_usage[largest];
        Some(budget.heap_budget[largest].saturating_sub(usage))
    }
}

fn enumerate(instance: &ash::Instance) -> Result<Vec<(vk::PhysicalDevice, DeviceInfo)>> {
    // SAFETY: a plain query of the instance.
    let devices = check(
        unsafe { instance.enumerate_physical_devices() },
        "listing Vulkan devices",
    )?;
    Ok(devices
        .into_iter()
        .enumerate()
        .map(|(i, pd)| (pd, describe(instance, i, pd)))
        .collect())
}

/// Every Vulkan device on this machine.
pub fn list_devices() -> Result<Vec<DeviceInfo>> {
    let entry = load_entry()?;
    let instance = create_instance(&entry, false, false, &[])?;
    let devices = enumerate(&instance);
    // SAFETY: nothing was created from the instance.
    unsafe { instance.destroy_instance(None) };
    Ok(devices?.into_iter().map(|(_, info)| info).collect())
}

fn choose(
    devices: Vec<(vk::PhysicalDevice, DeviceInfo)>,
    wanted: Option<&str>,
) -> Result<(vk::PhysicalDevice, DeviceInfo)> {
    let names = devices
        .iter()
        .map(|(_, d)| format!("{}: {}", d.index, d.name))
        .collect::<Vec<_>>()
        .join(", ");
    let usable: Vec<_> = devices
        .into_iter()
        .filter(|(_, d)| d.queue_family.is_some())
        .collect();
    if usable.is_empty() {
        return Err(Error::Unavailable(format!(
            "no Vulkan device with a compute queue was found; {INSTALL_HINT}"
        )));
    }
    let found = match wanted {
        None => usable
            .into_iter()
            .min_by_key(|(_, d)| (d.kind_rank, d.index)),
        Some(w) => match w.parse::<usize>() {
            Ok(index) => usable.into_iter().find(|(_, d)| d.index == index),
            Err(_) => {
                let w = w.to_lowercase();
                usable
                    .into_iter()
                    .find(|(_, d)| d.name.to_lowercase().contains(&w))
            }
        },
    };
    found.ok_or_else(|| {
        Error::Unsupported(format!(
            "no Vulkan device matches `{}`; the devices are {names}",
            wanted.unwrap_or_default()
        ))
    })
}

/// The messenger that passes validation messages to a log.
type Messenger = (ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT);

/// Destroys what was made of a context that could not be finished, in reverse order.
///
/// # Safety
/// Nothing else may have been made from `device` or `instance`.
unsafe fn tear_down(
    instance: &ash::Instance,
    debug: &Option<Messenger>,
    device: Option<&ash::Device>,
) {
    // SAFETY: the caller's promise; the messenger and device come from the instance.
    unsafe {
        if let Some(device) = device {
            device.destroy_device(None);
        }
        if let Some((utils, messenger)) = debug {
            utils.destroy_debug_utils_messenger(*messenger, None);
        }
        instance.destroy_instance(None);
    }
}

/// A messenger for errors and warnings of the validation layer into `log`.
fn create_messenger(
    entry: &ash::Entry,
    instance: &ash::Instance,
    log: &ValidationLog,
) -> Result<Messenger> {
    let utils = ash::ext::debug_utils::Instance::new(entry, instance);
    let create = vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(on_validation_message))
        .user_data(log as *const ValidationLog as *mut c_void);
    // SAFETY: the log is boxed and kept in `Shared`, after the messenger dies.
    let messenger =
        unsafe { utils.create_debug_utils_messenger(&create, None) }.map_err(|result| {
            Error::Call {
                doing: "creating the validation messenger".into(),
                result,
            }
        })?;
    Ok((utils, messenger))
}

/// The device of `physical` with one queue of `queue_family`, the `wanted` features, and
/// the swapchain extension where it `presents`.
fn create_device(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    queue_family: u32,
    wanted: DeviceFeatures,
    presents: bool,
) -> Result<ash::Device> {
    let priorities = [1.0];
    let queue_info = vk::DeviceQueueCreateInfo::default()
        .queue_family_index(queue_family)
        .queue_priorities(&priorities);
    let core = vk::PhysicalDeviceFeatures::default()
        .shader_float64(wanted.float64)
        .shader_int64(wanted.int64);
    let mut v12 = vk::PhysicalDeviceVulkan12Features::default().shader_buffer_int64_atomics(true);
    let device_extensions = [ash::khr::swapchain::NAME.as_ptr()];
    let mut device_info = vk::DeviceCreateInfo::default()
        .queue_create_infos(std::slice::from_ref(&queue_info))
        .enabled_features(&core)
        .enabled_extension_names(if presents { &device_extensions } else { &[] });
    // Only chained when asked for: a Vulkan 1.1 device does not know the struct.
    if wanted.int64_atomics {
        device_info = device_info.push_next(&mut v12);
    }
    // SAFETY: `physical` comes from this instance; the infos live through the call.
    unsafe { instance.create_device(physical, &device_info, None) }.map_err(|result| Error::Call {
        doing: "creating the Vulkan device".into(),
        result,
    })
}

impl ContextOptions {
    /// The features the device has, less those withheld.
    fn present(&self, has: &DeviceFeatures) -> DeviceFeatures {
        let withhold = &self.withhold;
        DeviceFeatures {
            float64: has.float64 && !withhold.float64,
            int64: has.int64 && !withhold.int64,
            int64_atomics: has.int64_atomics && !withhold.int64_atomics,
        }
    }

    /// The features to enable on a device with `present`: those asked for, and those
    /// wanted where present.
    fn wanted(&self, present: &DeviceFeatures) -> DeviceFeatures {
        let (needed, extra) = (&self.features, &self.where_present);
        DeviceFeatures {
            float64: needed.float64 || (extra.float64 && present.float64),
            int64: needed.int64 || (extra.int64 && present.int64),
            int64_atomics: needed.int64_atomics || (extra.int64_atomics && present.int64_atomics),
        }
    }
}

impl Context {
    pub fn new(options: &ContextOptions) -> Result<Context> {
        let entry = load_entry()?;
        let instance = create_instance(
            &entry,
            options.validation,
            options.sync_validation,
            &options.surface_extensions,
        )?;
        // From here on, `Shared` is built step by step; on an error the partly made
        // objects are destroyed by hand.
        let fail = |instance: &ash::Instance, e: Error| {
            // SAFETY: nothing was made from the instance yet.
            unsafe { tear_down(instance, &None, None) };
            e
        };
        let (physical, mut info) = enumerate(&instance)
            .and_then(|d| choose(d, options.device.as_deref()))
            .map_err(|e| fail(&instance, e))?;
        let queue_family = info.queue_family.expect("chosen devices have compute");
        let present = options.present(&info.features);
        let missing = options.features.missing_from(&present);
        if !missing.is_empty() {
            let why = format!(
                "{} lacks {}, which this work needs",
                info.name,
                missing.join(" and ")
            );
            return Err(fail(&instance, Error::Unsupported(why)));
        }
        let validation = options.validation.then(Box::<ValidationLog>::default);
        let debug = match &validation {
            Some(log) => {
                Some(create_messenger(&entry, &instance, log).map_err(|e| fail(&instance, e))?)
            }
            None => None,
        };
        let wanted = options.wanted(&present);
        let presents = !options.surface_extensions.is_empty();
        let device = create_device(&instance, physical, queue_family, wanted, presents)
            // SAFETY: only the messenger was made from the instance.
            .inspect_err(|_| unsafe { tear_down(&instance, &debug, None) })?;
        // SAFETY: the queue family was requested with one queue.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| {
            // SAFETY: nothing was made from the device yet.
            unsafe { tear_down(&instance, &debug, Some(&device)) };
            Error::Refused(format!("creating the memory allocator: {e}"))
        })?;
        if let Some(forced) = options.memory_budget {
            info.memory_budget = Some(info.memory_budget.map_or(forced, |b| b.min(forced)));
        }
        let shared = Shared {
            entry,
            instance,
            physical,
            debug,
            device,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            validation,
            forced_budget: options.memory_budget,
            allocated: AtomicU64::new(0),
            faults: options.faults,
            deadline: options.deadline,
            submission_limit: options.submission_limit.unwrap_or(DEFAULT_SUBMISSION_LIMIT),
            abandoned: AtomicBool::new(false),
            present_fault_taken: AtomicBool::new(false),
        };
        Ok(Context {
            shared: Arc::new(shared),
            info,
            queue,
            queue_family,
            enabled: wanted,
        })
    }

    pub(super) fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    /// Validation errors reported since the last call (empty when validation is off).
    pub fn take_validation_errors(&self) -> Vec<String> {
        match &self.shared.validation {
            Some(log) => log
                .errors
                .lock()
                .map(|mut e| std::mem::take(&mut *e))
                .unwrap_or_default(),
            None => Vec::new(),
        }
    }

    pub fn validation_enabled(&self) -> bool {
        self.shared.validation.is_some()
    }
}
