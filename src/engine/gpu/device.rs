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
//! can use the largest buffers the hardware allows, and with `Features::PIPELINE_CACHE`
//! when the adapter offers it (Vulkan): the context then holds one `wgpu::PipelineCache`
//! for the process, seeded from and written back to the file of [`super::cache`].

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
    /// The driver's pipeline cache (only when the adapter offers `PIPELINE_CACHE`).
    pub pipeline_cache: Option<wgpu::PipelineCache>,
    /// Where the pipeline cache is persisted (None: not persisted).
    pub pipeline_cache_file: Option<std::path::PathBuf>,
    /// What happened to the pipeline cache at start-up, in words (for `bench`).
    pub pipeline_cache_status: String,
}

impl GpuContext {
    /// Writes the pipeline cache back to its file (after a new pipeline was compiled).
    /// A failure is reported on stderr once and otherwise ignored: the cache only saves
    /// time.
    pub fn save_pipeline_cache(&self) {
        let (Some(cache), Some(path)) = (&self.pipeline_cache, &self.pipeline_cache_file) else {
            return;
        };
        let Some(data) = cache.get_data() else {
            return;
        };
        if let Err(e) = super::cache::store(path, &data) {
            static ONCE: std::sync::Once = std::sync::Once::new();
            ONCE.call_once(|| eprintln!("notice: GPU pipeline cache not saved: {e}"));
        }
    }
}

/// The pipeline cache of a new device, its file and a status line.
fn pipeline_cache(
    device: &wgpu::Device,
    info: &wgpu::AdapterInfo,
) -> (
    Option<wgpu::PipelineCache>,
    Option<std::path::PathBuf>,
    String,
) {
    use super::cache;
    if !device.features().contains(wgpu::Features::PIPELINE_CACHE) {
        return (None, None, "unsupported by the adapter".into());
    }
    let file = if cache::disabled() {
        None
    } else {
        cache::dir().and_then(|d| cache::file_for(&d, info))
    };
    let (data, status) = match &file {
        None => (None, "in memory only (not persisted)".to_string()),
        Some(f) => match cache::load(f) {
            cache::Loaded::Data(d) => {
                let s = format!("loaded {} bytes from {}", d.len(), f.display());
                (Some(d), s)
            }
            cache::Loaded::Missing => (None, format!("new, will be written to {}", f.display())),
            cache::Loaded::Ignored(why) => {
                (None, format!("ignored {} ({why}); rebuilt", f.display()))
            }
        },
    };
    // SAFETY: `data` is either None or the payload of an envelope whose length and hash
    // match (cache::decode), i.e. bytes an earlier `PipelineCache::get_data` returned;
    // wgpu checks its header (device, driver, wgpu version) and `fallback` makes a stale
    // one an empty cache.
    let pc = unsafe {
        device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
            label: Some("sdmp pipelines"),
            data: data.as_deref(),
            fallback: true,
        })
    };
    (Some(pc), file, status)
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
    let features = adapter.features() & wgpu::Features::PIPELINE_CACHE;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("sdmp"),
        required_features: features,
        required_limits: limits.clone(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .map_err(|e| format!("adapter {}: could not create a device: {e}", info.name))?;
    let (pipeline_cache, pipeline_cache_file, pipeline_cache_status) =
        pipeline_cache(&device, &info);
    Ok(GpuContext {
        adapter,
        device,
        queue,
        info,
        limits,
        setup_time: t0.elapsed(),
        pipeline_cache,
        pipeline_cache_file,
        pipeline_cache_status,
    })
}
