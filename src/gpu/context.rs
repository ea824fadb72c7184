//! The Vulkan context: instance, optional validation messenger, the chosen physical device,
//! a logical device with one compute queue, and the memory allocator. Either owned (created
//! here) or borrowed from an embedding renderer, which keeps ownership of its handles.
//!
//! Destruction order (see [`Drop`]): wait for an owned device to go idle, allocator, then
//! device, then messenger, then instance; borrowed handles are never destroyed, and a
//! borrowed device is never waited on as a whole.

use super::device::{DeviceInfo, IndirectDrawFeatures, choose, describe, load_entry};
use super::error::{GpuError, GpuResult, vk_error};
use super::pipeline_cache::{self, CacheKey, CacheStatus};
use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{
    Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc,
};
use std::ffi::{CStr, c_void};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

/// Environment variable that picks the device: a case-insensitive substring of its name,
/// or its index in `curvetess info`.
pub const DEVICE_ENV: &str = "CURVETESS_DEVICE";
/// Environment variable that turns the validation layer on (`1`).
pub const VALIDATION_ENV: &str = "CURVETESS_VALIDATION";

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How to create a context.
#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Device selection (name substring or index); default: [`DEVICE_ENV`], else the best
    /// device (discrete > integrated > virtual > CPU).
    pub device: Option<String>,
    /// Enable the Khronos validation layer and collect its messages; default:
    /// [`VALIDATION_ENV`] = `1`.
    pub validation: Option<bool>,
    /// The pipeline cache's directory; default: [`pipeline_cache::cache_dir`] (from the
    /// environment); `Some(None)` disables the cache.
    pub pipeline_cache_dir: Option<Option<std::path::PathBuf>>,
}

/// Messages of the validation layer, collected by the debug messenger.
type MessageLog = Mutex<Vec<String>>;

unsafe extern "system" fn collect_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    let important = vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
        | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR;
    if severity.intersects(important) && !data.is_null() && !user.is_null() {
        // SAFETY: the layer passes a valid callback-data struct for the duration of the
        // call, and `user` is the MessageLog boxed in the GpuContext, which outlives the
        // messenger.
        let (data, log) = unsafe { (&*data, &*(user as *const MessageLog)) };
        // SAFETY: the message is a NUL-terminated string the layer keeps for the call.
        let text = unsafe { data.message_as_c_str() }
            .map(|c| c.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let Ok(mut log) = log.lock() {
            log.push(text);
        }
    }
    vk::FALSE
}

struct Messenger {
    loader: ash::ext::debug_utils::Instance,
    handle: vk::DebugUtilsMessengerEXT,
    log: Box<MessageLog>,
}

/// Handles an embedding renderer lends to curvetess. The renderer keeps ownership: none of
/// them is destroyed by curvetess, and they must outlive the [`GpuContext`].
#[derive(Clone)]
pub struct ExternalHandles {
    /// The renderer's loader entry.
    pub entry: ash::Entry,
    /// The renderer's instance.
    pub instance: ash::Instance,
    /// The physical device the renderer's device was created on.
    pub physical_device: vk::PhysicalDevice,
    /// The renderer's device; it must have `shaderFloat64` enabled for f64 kernels.
    pub device: ash::Device,
    /// A queue family with compute support on that device.
    pub queue_family: u32,
    /// A queue of that family, used only by [`super::tessellator::Tessellator::submit`].
    pub queue: vk::Queue,
    /// The renderer's allocator, if it has one to share; else curvetess creates its own.
    pub allocator: Option<Arc<Mutex<Allocator>>>,
}

/// The Vulkan objects curvetess works with.
pub struct GpuContext {
    allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    device: ash::Device,
    queue: vk::Queue,
    /// Held for every submission to `queue` and every wait for the device to go idle:
    /// Vulkan requires both to be externally synchronised, and one context may be used
    /// from several threads.
    queue_lock: Mutex<()>,
    queue_family: u32,
    physical_device: vk::PhysicalDevice,
    info: DeviceInfo,
    messenger: Option<Messenger>,
    instance: ash::Instance,
    _entry: ash::Entry,
    /// False when the device and instance are borrowed.
    owns_device: bool,
    /// Whether `shaderFloat64` is enabled on the device.
    float64_enabled: bool,
    /// The indirect-draw features enabled on the device.
    indirect_draws: IndirectDrawFeatures,
    /// Every pipeline is created through it; saved on drop (see [`pipeline_cache`]).
    pipeline_cache: vk::PipelineCache,
    pipeline_cache_status: CacheStatus,
}

/// The context's pipeline cache on `device`, filled from its file when there is a valid one
/// (a driver that refuses the data gets an empty cache).
///
/// # Safety
/// `physical_device` belongs to `instance` and `device` was created on it.
unsafe fn create_pipeline_cache(
    instance: &ash::Instance,
    physical_device: vk::PhysicalDevice,
    device: &ash::Device,
    dir: Option<&std::path::Path>,
) -> GpuResult<(vk::PipelineCache, CacheStatus)> {
    // SAFETY: the caller's contract.
    let props = unsafe { instance.get_physical_device_properties(physical_device) };
    let key = CacheKey::of(&props);
    let (data, mut status) = pipeline_cache::load(dir, &key);
    let create = |data: &[u8]| {
        let info = vk::PipelineCacheCreateInfo::default().initial_data(data);
        // SAFETY: a valid device and create info; destroyed in Drop.
        unsafe { device.create_pipeline_cache(&info, None) }
    };
    match create(&data) {
        Ok(cache) => Ok((cache, status)),
        Err(_) if !data.is_empty() => {
            if let CacheStatus::Loaded(path) = status {
                status = CacheStatus::Ignored(path, "refused by the driver".into());
            }
            let cache = create(&[]).map_err(vk_error("vkCreatePipelineCache"))?;
            Ok((cache, status))
        }
        Err(e) => Err(vk_error("vkCreatePipelineCache")(e)),
    }
}

impl GpuContext {
    /// Creates an instance, picks a device, creates a logical device with one compute queue.
    pub fn new(options: &ContextOptions) -> GpuResult<GpuContext> {
        let entry = load_entry()?;
        let validation = options
            .validation
            .unwrap_or_else(|| std::env::var(VALIDATION_ENV).is_ok_and(|v| v == "1"));
        let app = vk::ApplicationInfo::default()
            .application_name(c"curvetess")
            .api_version(vk::API_VERSION_1_2);
        let layers = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            Vec::new()
        };
        let extensions = if validation {
            vec![
                ash::ext::debug_utils::NAME.as_ptr(),
                ash::ext::validation_features::NAME.as_ptr(),
            ]
        } else {
            Vec::new()
        };
        // With validation, synchronization validation too (hazards between dispatches,
        // copies and host access).
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if validation {
            info = info.push_next(&mut features);
        }
        // SAFETY: valid create info with static strings; destroyed in Drop (or below on error).
        let instance = unsafe { entry.create_instance(&info, None) }.map_err(|e| match e {
            vk::Result::ERROR_LAYER_NOT_PRESENT | vk::Result::ERROR_EXTENSION_NOT_PRESENT => {
                GpuError::Unsupported {
                    device: "the Vulkan loader".into(),
                    feature: "VK_LAYER_KHRONOS_validation (install vulkan-validationlayers)",
                }
            }
            e => vk_error("vkCreateInstance")(e),
        })?;
        let mut guard = InstanceGuard {
            instance: Some(instance),
            messenger: None,
        };
        if validation {
            let instance = guard.instance.as_ref().expect("instance exists");
            let loader = ash::ext::debug_utils::Instance::new(&entry, instance);
            let log: Box<MessageLog> = Box::default();
            let create = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                        | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(collect_message))
                .user_data(&*log as *const MessageLog as *mut c_void);
            // SAFETY: the callback and its user data (boxed, owned by the context) outlive the
            // messenger, which Drop destroys before the instance.
            let handle = unsafe { loader.create_debug_utils_messenger(&create, None) }
                .map_err(vk_error("vkCreateDebugUtilsMessengerEXT"))?;
            guard.messenger = Some(Messenger {
                loader,
                handle,
                log,
            });
        }
        let instance = guard.instance.as_ref().expect("instance exists");
        // SAFETY: plain queries on a valid instance.
        let physicals = unsafe { instance.enumerate_physical_devices() }
            .map_err(vk_error("vkEnumeratePhysicalDevices"))?;
        let devices: Vec<DeviceInfo> = physicals
            .iter()
            .enumerate()
            // SAFETY: `pd` is a physical device of this instance.
            .map(|(i, &pd)| unsafe { describe(instance, pd, i) })
            .collect();
        let selection = options
            .device
            .clone()
            .or_else(|| std::env::var(DEVICE_ENV).ok());
        let chosen = choose(&devices, selection.as_deref())?;
        let info = devices[chosen].clone();
        let physical_device = physicals[chosen];
        let queue_family = info.compute_queue_family.ok_or(GpuError::NoDevice)?;

        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let on = |supported: bool| if supported { vk::TRUE } else { vk::FALSE };
        let indirect = info.indirect_draws;
        let features = vk::PhysicalDeviceFeatures {
            shader_float64: on(info.shader_float64),
            multi_draw_indirect: on(indirect.multi_draw),
            draw_indirect_first_instance: on(indirect.first_instance),
            ..Default::default()
        };
        let mut v12 = vk::PhysicalDeviceVulkan12Features::default().draw_indirect_count(true);
        let mut create = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_features(&features);
        if indirect.count {
            create = create.push_next(&mut v12);
        }
        // SAFETY: valid physical device of this instance and a valid create info; the device
        // is destroyed in Drop before the instance.
        let device = unsafe { instance.create_device(physical_device, &create, None) }
            .map_err(vk_error("vkCreateDevice"))?;
        // SAFETY: family and index 0 were requested at device creation.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = match Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        }) {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: nothing was created on the device yet.
                unsafe { device.destroy_device(None) };
                return Err(GpuError::Allocation {
                    what: "the allocator",
                    source,
                });
            }
        };
        let cache_dir = options
            .pipeline_cache_dir
            .clone()
            .unwrap_or_else(pipeline_cache::cache_dir);
        let cache_dir = cache_dir.as_deref();
        // SAFETY: the device was just created on this physical device of this instance.
        let (pipeline_cache, pipeline_cache_status) =
            match unsafe { create_pipeline_cache(instance, physical_device, &device, cache_dir) } {
                Ok(c) => c,
                Err(e) => {
                    drop(allocator);
                    // SAFETY: nothing else was created on the device yet.
                    unsafe { device.destroy_device(None) };
                    return Err(e);
                }
            };
        let (instance, messenger) = guard.release();
        Ok(GpuContext {
            pipeline_cache,
            pipeline_cache_status,
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
            device,
            queue,
            queue_family,
            physical_device,
            float64_enabled: info.shader_float64,
            indirect_draws: info.indirect_draws,
            info,
            messenger,
            instance,
            _entry: entry,
            owns_device: true,
            queue_lock: Mutex::new(()),
        })
    }

    /// Wraps a renderer's device. Nothing the renderer lent is destroyed by curvetess.
    /// `float64_enabled` says whether the renderer enabled `shaderFloat64`.
    ///
    /// # Safety
    /// The handles must be valid, belong together, and outlive the returned context and
    /// everything created from it.
    pub unsafe fn from_external(
        handles: ExternalHandles,
        float64_enabled: bool,
    ) -> GpuResult<GpuContext> {
        // SAFETY: the caller guarantees the physical device belongs to the instance.
        let mut info = unsafe { describe(&handles.instance, handles.physical_device, 0) };
        info.compute_queue_family = Some(handles.queue_family);
        let allocator = match handles.allocator {
            Some(a) => a,
            None => Arc::new(Mutex::new(
                Allocator::new(&AllocatorCreateDesc {
                    instance: handles.instance.clone(),
                    device: handles.device.clone(),
                    physical_device: handles.physical_device,
                    debug_settings: Default::default(),
                    buffer_device_address: false,
                    allocation_sizes: Default::default(),
                })
                .map_err(|source| GpuError::Allocation {
                    what: "the allocator",
                    source,
                })?,
            )),
        };
        // SAFETY: the caller guarantees the handles belong together.
        let (pipeline_cache, pipeline_cache_status) = unsafe {
            create_pipeline_cache(
                &handles.instance,
                handles.physical_device,
                &handles.device,
                pipeline_cache::cache_dir().as_deref(),
            )?
        };
        Ok(GpuContext {
            pipeline_cache,
            pipeline_cache_status,
            allocator: ManuallyDrop::new(allocator),
            device: handles.device,
            queue: handles.queue,
            queue_family: handles.queue_family,
            physical_device: handles.physical_device,
            float64_enabled: float64_enabled && info.shader_float64,
            // Unknown on a borrowed device until declared (with_indirect_draws).
            indirect_draws: IndirectDrawFeatures::default(),
            info,
            messenger: None,
            instance: handles.instance,
            _entry: handles.entry,
            owns_device: false,
            queue_lock: Mutex::new(()),
        })
    }

    /// The logical device.
    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// The pipeline cache every pipeline of this context is created through.
    pub fn pipeline_cache(&self) -> vk::PipelineCache {
        self.pipeline_cache
    }

    /// Whether the pipeline cache came from its file, and which file.
    pub fn pipeline_cache_status(&self) -> &CacheStatus {
        &self.pipeline_cache_status
    }

    /// Writes the pipeline cache to its file now (it is also written when the context is
    /// dropped); nothing to do when the cache is disabled.
    pub fn save_pipeline_cache(&self) -> std::io::Result<()> {
        let path = match &self.pipeline_cache_status {
            CacheStatus::Disabled => return Ok(()),
            CacheStatus::Empty(p) | CacheStatus::Loaded(p) | CacheStatus::Ignored(p, _) => p,
        };
        // SAFETY: the cache was created on this device and is not destroyed before drop.
        let data = unsafe { self.device.get_pipeline_cache_data(self.pipeline_cache) }
            .map_err(|e| std::io::Error::other(format!("vkGetPipelineCacheData: {e:?}")))?;
        pipeline_cache::store(path, &data)
    }

    /// The instance.
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }

    /// The physical device.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }

    /// The compute queue and its family.
    pub fn queue(&self) -> (vk::Queue, u32) {
        (self.queue, self.queue_family)
    }

    /// Submits to the context's queue, serialised with every other submission and idle
    /// wait made through this context. (A renderer that lent its queue must not submit to
    /// it from another thread at the same time: Vulkan requires queue access to be
    /// externally synchronised.)
    ///
    /// # Safety
    /// The command buffers of `submits` must be fully recorded, and everything they use
    /// must stay alive until `fence` (or a later wait) says they finished.
    pub unsafe fn submit(&self, submits: &[vk::SubmitInfo<'_>], fence: vk::Fence) -> GpuResult<()> {
        let _queue = self.queue_lock.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: the caller's contract; the lock gives the queue's external synchronisation.
        unsafe { self.device.queue_submit(self.queue, submits, fence) }
            .map_err(vk_error("vkQueueSubmit"))
    }

    /// Resets `cmd` and begins recording it for one submission.
    ///
    /// # Safety
    /// `cmd` was allocated from a pool of this device created with
    /// `RESET_COMMAND_BUFFER`, and no submission of it is pending.
    pub unsafe fn begin_one_time(&self, cmd: vk::CommandBuffer) -> GpuResult<()> {
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the caller's contract.
        unsafe {
            self.device
                .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .map_err(vk_error("vkResetCommandBuffer"))?;
            self.device
                .begin_command_buffer(cmd, &begin)
                .map_err(vk_error("vkBeginCommandBuffer"))
        }
    }

    /// Ends `cmd` and submits it alone, `fence` (reset first) signalling its end.
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass; no submission waiting on `fence` is
    /// pending; everything `cmd` uses stays alive until `fence` says it finished.
    pub unsafe fn end_and_submit(&self, cmd: vk::CommandBuffer, fence: vk::Fence) -> GpuResult<()> {
        let cmds = [cmd];
        // SAFETY: the caller's contract.
        unsafe {
            self.device
                .end_command_buffer(cmd)
                .map_err(vk_error("vkEndCommandBuffer"))?;
            self.device
                .reset_fences(&[fence])
                .map_err(vk_error("vkResetFences"))?;
            self.submit(&[vk::SubmitInfo::default().command_buffers(&cmds)], fence)
        }
    }

    /// [`GpuContext::end_and_submit`], then waits for `fence`.
    ///
    /// # Safety
    /// As [`GpuContext::end_and_submit`].
    pub unsafe fn end_submit_and_wait(
        &self,
        cmd: vk::CommandBuffer,
        fence: vk::Fence,
    ) -> GpuResult<()> {
        // SAFETY: the caller's contract; the wait ends the submission's use of `cmd`.
        unsafe {
            self.end_and_submit(cmd, fence)?;
            self.device
                .wait_for_fences(&[fence], true, u64::MAX)
                .map_err(vk_error("vkWaitForFences"))
        }
    }

    /// Waits until a device this context owns is idle (errors are ignored: it is used
    /// before destroying objects, where nothing else can be done), holding the queue lock
    /// as vkDeviceWaitIdle requires. On a borrowed device it does nothing:
    /// vkDeviceWaitIdle needs every queue of the device externally synchronised, and the
    /// renderer owns those; curvetess waits for its own submissions on their fences.
    pub fn wait_idle(&self) {
        if !self.owns_device {
            return;
        }
        let _queue = self.queue_lock.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: a device this context created, whose only queue is `queue`, which the
        // lock synchronises.
        let _ = unsafe { self.device.device_wait_idle() };
    }

    /// A descriptor pool for `sets` sets of up to `buffers_per_set` storage buffers each
    /// (the only descriptors the kernels use). The caller destroys it once no submission
    /// that uses its sets is pending.
    pub fn storage_descriptor_pool(
        &self,
        sets: u32,
        buffers_per_set: u32,
    ) -> GpuResult<vk::DescriptorPool> {
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_BUFFER,
            descriptor_count: sets * buffers_per_set,
        }];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(sets)
            .pool_sizes(&sizes);
        // SAFETY: a valid device and create info.
        unsafe { self.device.create_descriptor_pool(&info, None) }
            .map_err(vk_error("vkCreateDescriptorPool"))
    }

    /// Allocates memory for a resource with `requirements` (`linear`: a buffer or linear
    /// image) from the context's allocator.
    pub fn allocate(
        &self,
        name: &'static str,
        requirements: vk::MemoryRequirements,
        location: MemoryLocation,
        linear: bool,
    ) -> GpuResult<Allocation> {
        let poisoned = || GpuError::Allocation {
            what: name,
            source: gpu_allocator::AllocationError::Internal("allocator mutex poisoned".into()),
        };
        self.allocator
            .lock()
            .map_err(|_| poisoned())?
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| GpuError::Allocation { what: name, source })
    }

    /// Returns an allocation to the allocator (errors are ignored: it is used while
    /// destroying, where nothing else can be done).
    pub fn free(&self, allocation: Allocation) {
        if let Ok(mut allocator) = self.allocator.lock() {
            let _ = allocator.free(allocation);
        }
    }

    /// Bytes of the allocations made through this context's allocator that are still
    /// live (with a lent allocator, the renderer's too): what a leak would leave behind.
    pub fn allocated_bytes(&self) -> u64 {
        self.allocator
            .lock()
            .map_or(0, |a| a.generate_report().total_allocated_bytes)
    }

    /// What the device is and offers.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// Whether the f64 kernels can run.
    pub fn float64_enabled(&self) -> bool {
        self.float64_enabled
    }

    /// Declares the indirect-draw features a renderer enabled on the device it lent
    /// ([`GpuContext::from_external`] assumes none); each is kept only where the device
    /// supports it. [`crate::render::Sampling::Adaptive`] needs `first_instance`.
    ///
    /// # Safety
    /// The features must be enabled on the borrowed device, as declared.
    pub unsafe fn with_indirect_draws(mut self, enabled: IndirectDrawFeatures) -> GpuContext {
        let supported = self.info.indirect_draws;
        self.indirect_draws = IndirectDrawFeatures {
            multi_draw: enabled.multi_draw && supported.multi_draw,
            first_instance: enabled.first_instance && supported.first_instance,
            count: enabled.count && supported.count,
        };
        self
    }

    /// The indirect-draw features enabled on the device (on a borrowed device, those
    /// declared with [`GpuContext::with_indirect_draws`]).
    pub fn indirect_draws(&self) -> IndirectDrawFeatures {
        self.indirect_draws
    }

    /// Takes the validation messages collected so far (empty without validation).
    pub fn take_validation_messages(&self) -> Vec<String> {
        self.messenger
            .as_ref()
            .and_then(|m| m.log.lock().ok().map(|mut l| std::mem::take(&mut *l)))
            .unwrap_or_default()
    }

    /// With validation on: the messages reported since the last check, as an error.
    pub fn check_validation(&self) -> GpuResult<()> {
        let messages = self.take_validation_messages();
        if messages.is_empty() {
            Ok(())
        } else {
            Err(GpuError::Validation(messages))
        }
    }

    /// Whether the validation layer is on.
    pub fn validation_enabled(&self) -> bool {
        self.messenger.is_some()
    }
}

/// Destroys a partly built instance when [`GpuContext::new`] fails half way.
struct InstanceGuard {
    instance: Option<ash::Instance>,
    messenger: Option<Messenger>,
}

impl InstanceGuard {
    fn release(mut self) -> (ash::Instance, Option<Messenger>) {
        (
            self.instance.take().expect("instance exists"),
            self.messenger.take(),
        )
    }
}

impl Drop for InstanceGuard {
    fn drop(&mut self) {
        if let Some(m) = self.messenger.take() {
            // SAFETY: the messenger was created from this instance and is not used again.
            unsafe { m.loader.destroy_debug_utils_messenger(m.handle, None) };
        }
        if let Some(i) = self.instance.take() {
            // SAFETY: nothing else was created from this instance.
            unsafe { i.destroy_instance(None) };
        }
    }
}

impl Drop for GpuContext {
    fn drop(&mut self) {
        // Every object created from the context (buffers, pipelines, pools) is owned by a
        // value that holds an Arc of the context (a buffer, a Tessellator, a Renderer) and
        // waited for its submissions, so it is gone by now. The device goes idle before the
        // allocator frees its memory blocks, and the allocator before the device.
        self.wait_idle();
        // A cache that cannot be written costs the next run its compile time, nothing else.
        let _ = self.save_pipeline_cache();
        // SAFETY: created on this device; no pipeline creation is in flight (the context is
        // being dropped, so nothing else holds it).
        unsafe {
            self.device
                .destroy_pipeline_cache(self.pipeline_cache, None)
        };
        // SAFETY: nothing allocated from the allocator is live (see above) and the allocator
        // is not used again; a lent allocator only loses this reference.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        // SAFETY: the device and instance were created by this context, and nothing created
        // from them is live (see above).
        unsafe {
            if self.owns_device {
                self.device.destroy_device(None);
                if let Some(m) = self.messenger.take() {
                    m.loader.destroy_debug_utils_messenger(m.handle, None);
                }
                self.instance.destroy_instance(None);
            }
        }
    }
}
