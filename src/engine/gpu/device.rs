//! The process-wide GPU context: instance, adapter, device and queue, created once.
//!
//! Adapter choice (headless, no surface):
//! * `WGPU_BACKEND` (e.g. `vulkan`, `metal`, `dx12`) restricts the backends searched;
//! * `WGPU_ADAPTER_NAME` picks the first adapter whose name contains it (case-insensitive);
//!   no match is an error that lists the adapters found;
//! * otherwise the best adapter by type: discrete > integrated > virtual > other > CPU
//!   (lavapipe / llvmpipe is a `Cpu` adapter and is used when nothing else exists).
//!
//! `--backend auto` asks [`hardware_probe`] first: a `Cpu` adapter (llvmpipe, lavapipe,
//! SwiftShader, WARP) counts as "no GPU" there, and on Linux a machine with no GPU device
//! node (`/dev/dri/renderD*`, `/dev/nvidia*`) is known to have none without creating a
//! wgpu instance at all, so Mesa's driver never starts (and never prints its
//! `XDG_RUNTIME_DIR is invalid` lines). `--backend gpu` still takes a `Cpu` adapter.
//!
//! The device is requested with the adapter's own limits, so chunking (see `chunk.rs`)
//! can use the largest buffers the hardware allows.

use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use crate::{Error, Result};

/// The device, queue and what is known about the adapter.
pub struct GpuContext {
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name, backend, device type...
    pub info: wgpu::AdapterInfo,
    /// The device's limits (= the adapter's).
    pub limits: wgpu::Limits,
    /// How long instance + adapter + device creation took.
    pub setup_time: Duration,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("info", &self.info)
            .field("setup_time", &self.setup_time)
            .finish_non_exhaustive()
    }
}

static CONTEXT: OnceLock<std::result::Result<Arc<GpuContext>, String>> = OnceLock::new();

/// The process-wide context, created on first use (later calls return the same one, or
/// the same error).
pub fn context() -> Result<Arc<GpuContext>> {
    CONTEXT
        .get_or_init(|| create().map(Arc::new))
        .clone()
        .map_err(|message| Error::Gpu { message })
}

fn type_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

/// Why a hardware adapter cannot exist on this machine, from its device nodes alone
/// (Linux: no `/dev/dri/renderD*` and no `/dev/nvidia*`), or `None` when one may exist
/// (or the OS is not Linux).
pub fn no_gpu_device_nodes() -> Option<String> {
    if !cfg!(target_os = "linux") {
        return None;
    }
    let any = |dir: &str, prefix: &str| {
        std::fs::read_dir(dir).is_ok_and(|rd| {
            rd.filter_map(|e| e.ok())
                .any(|e| e.file_name().to_string_lossy().starts_with(prefix))
        })
    };
    if any("/dev/dri", "renderD") || any("/dev", "nvidia") {
        None
    } else {
        Some("no GPU device node (/dev/dri/renderD*, /dev/nvidia*)".into())
    }
}

/// `auto`'s choice among adapters `(name, type)`: the index of the best hardware adapter
/// (by type, as for `--backend gpu`), or why there is none (every adapter is a `Cpu`
/// software rasteriser, or there is no adapter).
pub fn pick_hardware(
    adapters: &[(String, wgpu::DeviceType)],
) -> std::result::Result<usize, String> {
    let best = adapters
        .iter()
        .enumerate()
        .filter(|(_, (_, t))| *t != wgpu::DeviceType::Cpu)
        .min_by_key(|(_, (_, t))| type_rank(*t))
        .map(|(i, _)| i);
    match best {
        Some(i) => Ok(i),
        None if adapters.is_empty() => Err("no GPU adapter found".into()),
        None => Err(format!(
            "only software adapters ({}), which the CPU backend outruns",
            adapters
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        )),
    }
}

/// What `--backend auto` should do: `Ok(name)` of a hardware adapter to use, or
/// `Err(reason)` for the CPU backend. Checks the device nodes first (no instance is
/// created when there are none), then enumerates the adapters without creating a device.
/// `WGPU_ADAPTER_NAME`, when set, is honoured as an explicit choice.
pub fn hardware_probe() -> std::result::Result<String, String> {
    let named = std::env::var("WGPU_ADAPTER_NAME").is_ok_and(|v| !v.is_empty());
    if !named {
        if let Some(why) = no_gpu_device_nodes() {
            return Err(why);
        }
    }
    let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    let backends = desc.backends;
    let instance = wgpu::Instance::new(desc);
    let adapters: Vec<(String, wgpu::DeviceType)> =
        pollster::block_on(instance.enumerate_adapters(backends))
            .iter()
            .map(|a| a.get_info())
            .map(|i| (i.name, i.device_type))
            .collect();
    if named {
        return adapters
            .first()
            .map(|a| a.0.clone())
            .ok_or_else(|| "no GPU adapter found".to_string());
    }
    pick_hardware(&adapters).map(|i| adapters[i].0.clone())
}

fn create() -> std::result::Result<GpuContext, String> {
    let t0 = Instant::now();
    let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    let backends = desc.backends;
    let instance = wgpu::Instance::new(desc);
    let adapters = pollster::block_on(instance.enumerate_adapters(backends));
    if adapters.is_empty() {
        return Err(format!(
            "no GPU adapter found (backends {backends:?}; set WGPU_BACKEND to widen, or install a Vulkan driver such as Mesa lavapipe)"
        ));
    }
    let names: Vec<String> = adapters
        .iter()
        .map(|a| a.get_info())
        .map(|i| format!("{} ({:?}, {:?})", i.name, i.device_type, i.backend))
        .collect();
    let adapter = match std::env::var("WGPU_ADAPTER_NAME") {
        Ok(want) if !want.is_empty() => {
            let w = want.to_lowercase();
            adapters
                .into_iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&w))
                .ok_or_else(|| {
                    format!(
                        "WGPU_ADAPTER_NAME={want} matches no adapter; found: {}",
                        names.join("; ")
                    )
                })?
        }
        _ => adapters
            .into_iter()
            .min_by_key(|a| type_rank(a.get_info().device_type))
            .expect("non-empty"),
    };
    let info = adapter.get_info();
    let limits = adapter.limits();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("sdmp"),
        required_features: wgpu::Features::empty(),
        required_limits: limits.clone(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .map_err(|e| format!("adapter {}: could not create a device: {e}", info.name))?;
    Ok(GpuContext {
        adapter,
        device,
        queue,
        info,
        limits,
        setup_time: t0.elapsed(),
    })
}
