//! A `VkPipelineCache` kept on disk between runs, so that a command does not compile the
//! pipelines the previous one compiled. One file per device and driver, under
//! `$CURVETESS_PIPELINE_CACHE` (a directory, or `off`), else `$XDG_CACHE_HOME/curvetess`,
//! else `~/.cache/curvetess`. A file is used only when its checksum holds and the
//! driver's own header in it names this device (vendor, device and pipeline-cache UUID);
//! otherwise it is ignored, with a [`CacheStatus::Ignored`] note, and rewritten on exit.
//! Files are written to a temporary name and renamed, so a reader never sees half a file
//! and concurrent writers leave one whole file.
//!
//! Mesa's lavapipe (22.x) implements `vkGetPipelineCacheData` as a header only: there the
//! file stays tiny and start-up depends on Mesa's own shader cache
//! (`MESA_SHADER_CACHE_DIR`); drivers of real GPUs keep compiled pipelines in it.

use ash::vk;
use std::path::{Path, PathBuf};

/// The variable that names the cache directory, or `off` to disable the cache.
pub const PIPELINE_CACHE_ENV: &str = "CURVETESS_PIPELINE_CACHE";

/// What the Vulkan header of pipeline-cache data must say for this device
/// (`VkPipelineCacheHeaderVersionOne`), and the driver version it came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CacheKey {
    /// `vendorID`.
    pub vendor_id: u32,
    /// `deviceID`.
    pub device_id: u32,
    /// `driverVersion` (part of the file name: another driver gets another file).
    pub driver_version: u32,
    /// `pipelineCacheUUID`.
    pub uuid: [u8; vk::UUID_SIZE],
}

impl CacheKey {
    /// The key of a device from its properties.
    pub fn of(props: &vk::PhysicalDeviceProperties) -> CacheKey {
        CacheKey {
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            driver_version: props.driver_version,
            uuid: props.pipeline_cache_uuid,
        }
    }

    /// The cache file of this device and driver in `dir`.
    pub fn path_in(&self, dir: &Path) -> PathBuf {
        let uuid: String = self.uuid.iter().map(|b| format!("{b:02x}")).collect();
        dir.join(format!(
            "pipelines-{:04x}-{:04x}-{:08x}-{uuid}.bin",
            self.vendor_id, self.device_id, self.driver_version
        ))
    }
}

/// What became of the cache file when the context was created.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CacheStatus {
    /// No directory (disabled, or neither `XDG_CACHE_HOME` nor `HOME` is set).
    Disabled,
    /// No file yet; one is written on exit.
    Empty(PathBuf),
    /// The file's pipelines were given to the driver.
    Loaded(PathBuf),
    /// The file was not used, and why (it is rewritten on exit).
    Ignored(PathBuf, String),
}

/// The cache directory from the environment (see the module documentation).
pub fn cache_dir() -> Option<PathBuf> {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    match var(PIPELINE_CACHE_ENV) {
        Some(v) if v == "off" || v == "0" => None,
        Some(v) => Some(PathBuf::from(v)),
        None => var("XDG_CACHE_HOME")
            .map(PathBuf::from)
            .or_else(|| var("HOME").map(|h| PathBuf::from(h).join(".cache")))
            .map(|d| d.join("curvetess")),
    }
}

/// The file's first bytes: what it is and its format version.
const MAGIC: &[u8; 8] = b"CTPCACH1";

/// Bytes before the driver's data: magic, data length, FNV-1a 64 of the data.
const PREFIX: usize = 8 + 8 + 8;

/// FNV-1a, 64 bits: enough to notice a torn or damaged file.
fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The file holding the driver's `data`.
pub fn encode(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(PREFIX + data.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(data.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(data).to_le_bytes());
    out.extend_from_slice(data);
    out
}

/// The driver's data in `file`, if the file is whole and was written for `key`'s device;
/// else why not.
pub fn decode<'a>(file: &'a [u8], key: &CacheKey) -> Result<&'a [u8], String> {
    let word = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().expect("8"));
    if file.len() < PREFIX || &file[..8] != MAGIC {
        return Err("not a curvetess pipeline cache".into());
    }
    let data = &file[PREFIX..];
    if word(file, 8) != data.len() as u64 || word(file, 16) != fnv1a(data) {
        return Err("damaged (length or checksum does not match)".into());
    }
    // VkPipelineCacheHeaderVersionOne: headerSize, headerVersion, vendorID, deviceID, UUID.
    let u32_at = |at: usize| u32::from_le_bytes(data[at..at + 4].try_into().expect("4"));
    if data.len() < 16 + vk::UUID_SIZE {
        return Err("too short for the driver's header".into());
    }
    let header_size = u32_at(0) as usize;
    if header_size < 16 + vk::UUID_SIZE || header_size > data.len() || u32_at(4) != 1 {
        return Err("the driver's header is malformed".into());
    }
    if u32_at(8) != key.vendor_id || u32_at(12) != key.device_id || data[16..32] != key.uuid {
        return Err("written for another device or driver".into());
    }
    Ok(data)
}

/// The initial data for the device of `key` from `dir`, and what became of the file.
pub fn load(dir: Option<&Path>, key: &CacheKey) -> (Vec<u8>, CacheStatus) {
    let Some(dir) = dir else {
        return (Vec::new(), CacheStatus::Disabled);
    };
    let path = key.path_in(dir);
    match std::fs::read(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            (Vec::new(), CacheStatus::Empty(path))
        }
        Err(e) => {
            let why = format!("cannot be read: {e}");
            (Vec::new(), CacheStatus::Ignored(path, why))
        }
        Ok(file) => match decode(&file, key) {
            Ok(data) => (data.to_vec(), CacheStatus::Loaded(path)),
            Err(why) => (Vec::new(), CacheStatus::Ignored(path, why)),
        },
    }
}

/// Writes the driver's `data` to `path` atomically (a temporary file in the same
/// directory, then a rename), unless the file already holds exactly that: most runs
/// compile nothing new, and then exit without a write and a sync.
pub fn store(path: &Path, data: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let file = encode(data);
    if std::fs::read(path).is_ok_and(|old| old == file) {
        return Ok(());
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let mut tmp = tempfile::NamedTempFile::new_in(dir)?;
    tmp.write_all(&file)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key() -> CacheKey {
        CacheKey {
            vendor_id: 0x10005,
            device_id: 0,
            driver_version: 1,
            uuid: *b"0123456789abcdef",
        }
    }

    /// Driver data as a driver writes it: its header, then its pipelines.
    fn driver_data(key: &CacheKey, body: &[u8]) -> Vec<u8> {
        let mut d = Vec::new();
        d.extend_from_slice(&32u32.to_le_bytes());
        d.extend_from_slice(&1u32.to_le_bytes());
        d.extend_from_slice(&key.vendor_id.to_le_bytes());
        d.extend_from_slice(&key.device_id.to_le_bytes());
        d.extend_from_slice(&key.uuid);
        d.extend_from_slice(body);
        d
    }

    #[test]
    fn a_written_file_reads_back_for_its_device_only() {
        let data = driver_data(&key(), b"pipelines");
        let file = encode(&data);
        assert_eq!(decode(&file, &key()), Ok(&data[..]));
        let other_uuid = CacheKey {
            uuid: *b"fedcba9876543210",
            ..key()
        };
        assert_eq!(
            decode(&file, &other_uuid),
            Err("written for another device or driver".into())
        );
        let other_device = CacheKey {
            device_id: 7,
            ..key()
        };
        assert!(decode(&file, &other_device).is_err());
    }

    #[test]
    fn damaged_files_are_refused() {
        let file = encode(&driver_data(&key(), b"pipelines"));
        // Torn: every shorter prefix.
        for n in 0..file.len() {
            assert!(decode(&file[..n], &key()).is_err(), "prefix of {n} bytes");
        }
        // One flipped bit anywhere.
        for at in 0..file.len() {
            let mut bad = file.clone();
            bad[at] ^= 0x10;
            assert!(decode(&bad, &key()).is_err(), "bit flipped at {at}");
        }
        // A whole file whose driver header is malformed.
        let mut short_header = driver_data(&key(), b"");
        short_header[0] = 8;
        assert!(decode(&encode(&short_header), &key()).is_err());
    }

    #[test]
    fn store_and_load_round_trip_and_name_what_they_ignore() {
        let dir = tempfile::tempdir().unwrap();
        let k = key();
        let (data, status) = load(Some(dir.path()), &k);
        assert!(data.is_empty());
        assert_eq!(status, CacheStatus::Empty(k.path_in(dir.path())));
        let written = driver_data(&k, b"compiled");
        store(&k.path_in(dir.path()), &written).unwrap();
        let (data, status) = load(Some(dir.path()), &k);
        assert_eq!(data, written);
        assert_eq!(status, CacheStatus::Loaded(k.path_in(dir.path())));
        std::fs::write(k.path_in(dir.path()), b"garbage").unwrap();
        let (data, status) = load(Some(dir.path()), &k);
        assert!(data.is_empty());
        assert!(matches!(status, CacheStatus::Ignored(_, ref why) if why.contains("not a")));
        assert_eq!(load(None, &k), (Vec::new(), CacheStatus::Disabled));
        // Only the cache file is left: the temporary files were renamed.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // Storing what the file holds leaves it alone (the same file, not a new one).
        use std::os::unix::fs::MetadataExt;
        let path = k.path_in(dir.path());
        store(&path, &written).unwrap();
        let inode = std::fs::metadata(&path).unwrap().ino();
        store(&path, &written).unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().ino(), inode);
        assert_eq!(load(Some(dir.path()), &k).0, written);
    }
}
