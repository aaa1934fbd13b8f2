//! Adapter and device selection for the compute back end, without any window system.

/// A device and queue for compute, with what was chosen.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found{filter}. On a machine without a GPU install Mesa's software Vulkan driver (Debian/Ubuntu: apt-get install mesa-vulkan-drivers libvulkan1) and select it with WGPU_ADAPTER_NAME=llvmpipe; the CPU back end needs no adapter")]
    NoAdapter { filter: String },
    #[error("the adapter `{0}` refused a device: {1}")]
    Device(String, String),
    #[error("GPU back end: {0}")]
    Unsupported(String),
    #[error("GPU read-back failed: {0}")]
    Readback(String),
}

impl GpuContext {
    /// Pick an adapter: `WGPU_ADAPTER_NAME` (substring, case-insensitive) and `WGPU_BACKEND`
    /// are respected; otherwise a discrete GPU is preferred over an integrated one, then any
    /// other (virtual, software).
    pub fn new() -> Result<Self, GpuError> {
        let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let instance = wgpu::Instance::new(desc);
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let wanted = std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .map(|s| s.to_lowercase());
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Other => 3,
            wgpu::DeviceType::Cpu => 4,
        };
        let adapter = adapters
            .into_iter()
            .filter(|a| {
                wanted
                    .as_ref()
                    .is_none_or(|w| a.get_info().name.to_lowercase().contains(w))
            })
            .min_by_key(|a| rank(a.get_info().device_type))
            .ok_or_else(|| GpuError::NoAdapter {
                filter: wanted
                    .as_ref()
                    .map(|w| format!(" matching WGPU_ADAPTER_NAME={w}"))
                    .unwrap_or_default(),
            })?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        if limits.max_storage_buffers_per_shader_stage < 20 {
            return Err(GpuError::Unsupported(format!(
                "adapter `{}` allows {} storage buffers per shader stage; 20 are needed",
                info.name, limits.max_storage_buffers_per_shader_stage
            )));
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("swarf compute"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(info.name.clone(), e.to_string()))?;
        Ok(GpuContext {
            device,
            queue,
            info,
        })
    }

    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?}, driver {} {})",
            self.info.name,
            self.info.device_type,
            self.info.backend,
            self.info.driver,
            self.info.driver_info
        )
    }
}
