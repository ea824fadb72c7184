//! What the machine's Vulkan devices are and offer ([`DeviceInfo`]), read from the
//! physical devices, and the choice among them ([`super::context::DEVICE_ENV`] or the best kind).

use super::error::{GpuError, GpuResult, vk_error};
use ash::vk;

/// What a device is and what it offers.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceInfo {
    /// Index among the instance's physical devices.
    pub index: usize,
    /// `deviceName`.
    pub name: String,
    /// Discrete, integrated, virtual, CPU or other.
    pub device_type: vk::PhysicalDeviceType,
    /// Vulkan version the device supports.
    pub api_version: u32,
    /// Driver name and info, when the device reports them.
    pub driver: String,
    /// `maxStorageBufferRange`: the most bytes one storage-buffer descriptor can see.
    pub max_storage_buffer_range: u64,
    /// `minStorageBufferOffsetAlignment`.
    pub min_storage_buffer_offset_alignment: u64,
    /// `maxComputeWorkGroupCount`.
    pub max_compute_work_group_count: [u32; 3],
    /// `maxComputeWorkGroupInvocations`.
    pub max_compute_work_group_invocations: u32,
    /// `maxPushConstantsSize`.
    pub max_push_constants_size: u32,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period: f32,
    /// Invocations per subgroup (lavapipe: the lanes of one SIMD vector, which share one
    /// loop budget; see [`crate::packing::interface::LOOP_BUDGET`]).
    pub subgroup_size: u32,
    /// `maxMemoryAllocationSize`: the largest single allocation (lavapipe: 2 GiB).
    pub max_memory_allocation_size: u64,
    /// `shaderFloat64`: the f64 kernels can run.
    pub shader_float64: bool,
    /// Queue family with compute support (with graphics too where the device has such a
    /// family, so that the renderer can use it).
    pub compute_queue_family: Option<u32>,
    /// Valid bits of timestamps on that queue (0: no timestamps).
    pub timestamp_valid_bits: u32,
    /// The indirect-draw features the device supports.
    pub indirect_draws: IndirectDrawFeatures,
}

/// Features for drawing the adaptive output's indirect draws
/// ([`super::adaptive::AdaptiveDeviceOutput`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IndirectDrawFeatures {
    /// `multiDrawIndirect`: one `vkCmdDrawIndirect` reads many draws.
    pub multi_draw: bool,
    /// `drawIndirectFirstInstance`: a draw's `firstInstance` (there the curve index) may be
    /// non-zero.
    pub first_instance: bool,
    /// `drawIndirectCount` (Vulkan 1.2): `vkCmdDrawIndirectCount`, the draw count read from
    /// a buffer.
    pub count: bool,
}

impl DeviceInfo {
    fn rank(&self) -> u32 {
        match self.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => 4,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 1,
            _ => 0,
        }
    }

    /// A lavapipe (llvmpipe) software device.
    pub fn is_software(&self) -> bool {
        self.device_type == vk::PhysicalDeviceType::CPU
    }
}

pub(super) fn load_entry() -> GpuResult<ash::Entry> {
    // SAFETY: loading the system Vulkan loader runs its initialisation; ash documents this
    // as sound as long as the library is a conforming loader.
    unsafe { ash::Entry::load() }.map_err(|e| GpuError::Loader(e.to_string()))
}

/// Reads a device's properties, limits, features and compute queue.
///
/// # Safety
/// `physical` must come from `instance`.
pub(super) unsafe fn describe(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    index: usize,
) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut maintenance3 = vk::PhysicalDeviceMaintenance3Properties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut driver)
        .push_next(&mut subgroup)
        .push_next(&mut maintenance3);
    // SAFETY: plain queries on a physical device of this instance (the caller's promise).
    let (features, families) = unsafe {
        instance.get_physical_device_properties2(physical, &mut props2);
        (
            instance.get_physical_device_features(physical),
            instance.get_physical_device_queue_family_properties(physical),
        )
    };
    let props = props2.properties;
    // `drawIndirectCount` is a Vulkan 1.2 feature.
    let mut v12 = vk::PhysicalDeviceVulkan12Features::default();
    if props.api_version >= vk::API_VERSION_1_2 {
        let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut v12);
        // SAFETY: as above; the device reports Vulkan 1.2, which has this structure.
        unsafe { instance.get_physical_device_features2(physical, &mut features2) };
    }
    // A family with graphics too where there is one: the renderer records its draws
    // and the tessellator's dispatches on the same queue (every Vulkan device with
    // graphics has such a family); else any compute family.
    let has = |f: &vk::QueueFamilyProperties, flags| f.queue_flags.contains(flags);
    let compute = families
        .iter()
        .position(|f| has(f, vk::QueueFlags::COMPUTE | vk::QueueFlags::GRAPHICS))
        .or_else(|| {
            families
                .iter()
                .position(|f| has(f, vk::QueueFlags::COMPUTE))
        });
    let limits = props.limits;
    let name = props
        .device_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default();
    let driver_name = driver
        .driver_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default();
    let driver_info = driver
        .driver_info_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default();
    DeviceInfo {
        index,
        name,
        device_type: props.device_type,
        api_version: props.api_version,
        driver: format!("{driver_name} {driver_info}").trim().to_string(),
        max_storage_buffer_range: limits.max_storage_buffer_range as u64,
        min_storage_buffer_offset_alignment: limits.min_storage_buffer_offset_alignment,
        max_compute_work_group_count: limits.max_compute_work_group_count,
        max_compute_work_group_invocations: limits.max_compute_work_group_invocations,
        max_push_constants_size: limits.max_push_constants_size,
        timestamp_period: limits.timestamp_period,
        subgroup_size: subgroup.subgroup_size.max(1),
        max_memory_allocation_size: match maintenance3.max_memory_allocation_size {
            // Vulkan 1.1 requires at least 2^30; 0 means the driver did not say.
            0 => 1 << 30,
            n => n,
        },
        shader_float64: features.shader_float64 == vk::TRUE,
        compute_queue_family: compute.map(|i| i as u32),
        timestamp_valid_bits: compute.map_or(0, |i| families[i].timestamp_valid_bits),
        indirect_draws: IndirectDrawFeatures {
            multi_draw: features.multi_draw_indirect == vk::TRUE,
            first_instance: features.draw_indirect_first_instance == vk::TRUE,
            count: v12.draw_indirect_count == vk::TRUE,
        },
    }
}

/// Picks a device: by `selection` (index or name substring), else the highest-ranked one
/// with a compute queue.
pub(super) fn choose(devices: &[DeviceInfo], selection: Option<&str>) -> GpuResult<usize> {
    let usable: Vec<&DeviceInfo> = devices
        .iter()
        .filter(|d| d.compute_queue_family.is_some())
        .collect();
    if usable.is_empty() {
        return Err(GpuError::NoDevice);
    }
    match selection.map(str::trim).filter(|s| !s.is_empty()) {
        Some(sel) => {
            let lower = sel.to_lowercase();
            usable
                .iter()
                .find(|d| {
                    sel.parse::<usize>().ok() == Some(d.index)
                        || d.name.to_lowercase().contains(&lower)
                })
                .map(|d| d.index)
                .ok_or_else(|| GpuError::DeviceNotFound {
                    selection: sel.to_string(),
                    available: devices
                        .iter()
                        .map(|d| format!("{}: {}", d.index, d.name))
                        .collect::<Vec<_>>()
                        .join(", "),
                })
        }
        None => Ok(usable
            .iter()
            .max_by_key(|d| (d.rank(), std::cmp::Reverse(d.index)))
            .map(|d| d.index)
            .unwrap_or(0)),
    }
}

/// Every Vulkan device on this machine (through a short-lived instance).
pub fn list_devices() -> GpuResult<Vec<DeviceInfo>> {
    let entry = load_entry()?;
    let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_2);
    let info = vk::InstanceCreateInfo::default().application_info(&app);
    // SAFETY: a valid create info; the instance is destroyed below before returning.
    let instance =
        unsafe { entry.create_instance(&info, None) }.map_err(vk_error("vkCreateInstance"))?;
    // SAFETY: the instance is valid until destroyed at the end of this function.
    let result = unsafe { instance.enumerate_physical_devices() }
        .map_err(vk_error("vkEnumeratePhysicalDevices"))
        .map(|pds| {
            pds.iter()
                .enumerate()
                // SAFETY: `pd` is a physical device of this instance.
                .map(|(i, &pd)| unsafe { describe(&instance, pd, i) })
                .collect()
        });
    // SAFETY: no object created from this instance outlives it.
    unsafe { instance.destroy_instance(None) };
    result
}
