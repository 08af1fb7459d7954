//! The on-disk copy of the driver's pipeline cache (`wgpu::PipelineCache`, Vulkan only).
//!
//! Compiling the rollout kernel costs the driver tens to hundreds of milliseconds per
//! problem shape; a warm `VkPipelineCache` makes a later process skip most of it. The
//! context requests `Features::PIPELINE_CACHE` only when the adapter offers it, seeds the
//! cache from the file found here and writes the cache back after each new pipeline.
//!
//! # Where
//!
//! `$SDMP_CACHE_DIR`, else `$XDG_CACHE_HOME/sdmp`, else `$HOME/.cache/sdmp`; the file is
//! `<wgpu::util::pipeline_cache_key>_<h>.bin` where `h` is a 64-bit FNV-1a hash of the
//! adapter name, driver and driver version string, so a driver update starts a fresh
//! file. `SDMP_PIPELINE_CACHE=off` (or `0`) disables reading and writing.
//!
//! # Format and trust
//!
//! The file is an envelope around the bytes of [`wgpu::PipelineCache::get_data`]:
//!
//! ```text
//! magic "SDMPPC01" (8 bytes) | payload length n (u64 LE) | FNV-1a-64 of the payload (u64 LE) | payload (n bytes)
//! ```
//!
//! A file with a wrong magic, length or hash is **ignored** (the kernel is compiled from
//! scratch and the file is rewritten), never an error. The hash matters: wgpu only checks
//! its own header of the payload (device, driver, wgpu version), not the driver's data
//! behind it, and [`wgpu::PipelineCacheDescriptor::data`] must be bytes a previous
//! `get_data` returned. The envelope guarantees that (up to a 2^-64 hash collision, and
//! barring a deliberate forgery, which a local cache directory does not defend against).
//! Writes go through [`crate::io::atomic`], so a crash never leaves half a file.

use std::path::{Path, PathBuf};

/// The envelope's magic bytes.
pub const MAGIC: &[u8; 8] = b"SDMPPC01";
/// Bytes before the payload: magic, length, hash.
pub const HEADER: usize = 24;

/// 64-bit FNV-1a.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The payload wrapped in the envelope.
pub fn encode(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// The payload of an envelope, or why it is not one.
pub fn decode(bytes: &[u8]) -> std::result::Result<&[u8], &'static str> {
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err("not an sdmp pipeline cache file");
    }
    let word = |i: usize| {
        let mut w = [0u8; 8];
        w.copy_from_slice(&bytes[i..i + 8]);
        u64::from_le_bytes(w)
    };
    let payload = &bytes[HEADER..];
    if word(8) != payload.len() as u64 {
        return Err("truncated or extended");
    }
    if word(16) != fnv1a(payload) {
        return Err("corrupt (hash mismatch)");
    }
    Ok(payload)
}

/// Whether persisting is switched off (`SDMP_PIPELINE_CACHE=off` or `0`).
pub fn disabled() -> bool {
    std::env::var("SDMP_PIPELINE_CACHE")
        .is_ok_and(|v| matches!(v.to_ascii_lowercase().as_str(), "off" | "0" | "false"))
}

/// The cache directory (see the module docs), or `None` when no variable names one.
pub fn dir() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("SDMP_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("sdmp")))
        .or_else(|| var("HOME").map(|h| h.join(".cache").join("sdmp")))
}

/// The cache file of adapter `info` in `dir`; `None` for a backend without pipeline
/// caches (everything but Vulkan).
pub fn file_for(dir: &Path, info: &wgpu::AdapterInfo) -> Option<PathBuf> {
    let key = wgpu::util::pipeline_cache_key(info)?;
    let id = format!("{}\n{}\n{}", info.name, info.driver, info.driver_info);
    Some(dir.join(format!("{key}_{:016x}.bin", fnv1a(id.as_bytes()))))
}

/// What reading the cache file gave.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Loaded {
    /// A valid envelope: its payload.
    Data(Vec<u8>),
    /// No file (first run).
    Missing,
    /// A file that is not a valid envelope, and why; it is ignored.
    Ignored(String),
}

/// Reads the cache file at `path` (never an error: see [`Loaded`]).
pub fn load(path: &Path) -> Loaded {
    match std::fs::read(path) {
        Ok(bytes) => match decode(&bytes) {
            Ok(p) => Loaded::Data(p.to_vec()),
            Err(why) => Loaded::Ignored(why.into()),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Loaded::Missing,
        Err(e) => Loaded::Ignored(format!("unreadable: {e}")),
    }
}

/// Writes `payload` to `path` in the envelope, atomically (creating the folder).
pub fn store(path: &Path, payload: &[u8]) -> crate::Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| crate::Error::io(parent, e))?;
    }
    crate::io::atomic::write_bytes(path, &encode(payload))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_round_trip_and_every_corruption_is_refused() {
        let payload: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let enc = encode(&payload);
        assert_eq!(decode(&enc).unwrap(), &payload[..]);
        // empty payload is valid too
        assert_eq!(decode(&encode(&[])).unwrap(), &[] as &[u8]);
        // one flipped bit anywhere is refused
        for i in [0, 9, 17, HEADER, HEADER + 500, enc.len() - 1] {
            let mut bad = enc.clone();
            bad[i] ^= 0x10;
            assert!(decode(&bad).is_err(), "flip at {i} accepted");
        }
        assert!(decode(&enc[..enc.len() - 1]).is_err());
        assert!(decode(&enc[..10]).is_err());
        let mut longer = enc.clone();
        longer.push(0);
        assert!(decode(&longer).is_err());
    }

    #[test]
    fn load_reports_missing_valid_and_corrupt_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub").join("c.bin");
        assert_eq!(load(&p), Loaded::Missing);
        store(&p, b"driver bytes").unwrap();
        assert_eq!(load(&p), Loaded::Data(b"driver bytes".to_vec()));
        std::fs::write(&p, b"garbage that is long enough to have a header").unwrap();
        assert!(matches!(load(&p), Loaded::Ignored(_)));
    }

    #[test]
    fn file_name_depends_on_the_driver() {
        let mut info = wgpu::AdapterInfo {
            name: "llvmpipe".into(),
            vendor: 0x10005,
            device: 0,
            device_type: wgpu::DeviceType::Cpu,
            device_pci_bus_id: String::new(),
            driver: "llvmpipe".into(),
            driver_info: "Mesa 24.0".into(),
            backend: wgpu::Backend::Vulkan,
            subgroup_min_size: 4,
            subgroup_max_size: 64,
            transient_saves_memory: None,
            limit_bucket: None,
        };
        let d = Path::new("/c");
        let a = file_for(d, &info).unwrap();
        info.driver_info = "Mesa 24.1".into();
        let b = file_for(d, &info).unwrap();
        assert_ne!(a, b);
        info.backend = wgpu::Backend::Metal;
        assert_eq!(file_for(d, &info), None);
    }
}
