//! The pipeline cache kept on disk between processes, so that a second process finds its
//! kernels compiled: one file per device, driver and build of the kernels, written whole
//! (atomically) and checked before use, so that a truncated, corrupt or foreign file is
//! passed over (and replaced), never handed to a driver.

use std::path::{Path, PathBuf};

use crate::fnv;
use crate::vk::DeviceInfo;

/// What a stored cache file starts with, before its length and checksum.
const MAGIC: &[u8; 8] = b"PAPRSEK\x01";
/// Bytes of the header: the magic, the payload's length and its checksum (u64 each).
const HEADER: usize = 24;

/// A hash of every compiled kernel (name, variant, SPIR-V, in the table's order): a new
/// build of the kernels gets a new file. The build script computes it with the kernels.
fn kernels_hash() -> u64 {
    super::kernels::KERNELS_HASH
}

/// The file of `device`'s cache in `dir`: named by the vendor, device, driver version, the
/// driver's cache UUID and the kernels' hash.
pub fn path_for(dir: &Path, device: &DeviceInfo) -> PathBuf {
    let uuid: String = device
        .pipeline_cache_uuid
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    dir.join(format!(
        "pipelines-{:04x}-{:04x}-{:08x}-{uuid}-{:016x}.bin",
        device.vendor_id,
        device.device_id,
        device.driver_version,
        kernels_hash()
    ))
}

/// The cache data stored in `bytes`, if the file is whole and unchanged.
pub fn unwrap(bytes: &[u8]) -> Option<&[u8]> {
    let header = bytes.get(..HEADER)?;
    let number = |at: usize| u64::from_le_bytes(header[at..at + 8].try_into().expect("8"));
    let payload = &bytes[HEADER..];
    let whole = header[..8] == MAGIC[..]
        && number(8) == payload.len() as u64
        && number(16) == fnv::hash(payload);
    whole.then_some(payload)
}

/// `data` as a cache file stores it.
pub fn wrap(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + data.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(data.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv::hash(data).to_le_bytes());
    out.extend_from_slice(data);
    out
}

/// A fingerprint of cache data, to tell whether it changed since it was read.
pub fn fingerprint(data: &[u8]) -> u64 {
    fnv::hash(data)
}

/// The cache data in the file at `path`, if there is a whole one.
pub fn load(path: &Path) -> Option<Vec<u8>> {
    let bytes = std::fs::read(path).ok()?;
    unwrap(&bytes).map(<[u8]>::to_vec)
}

/// Stores `data` at `path`, whole or not at all; a cache that cannot be written costs the
/// next process its compile time, nothing else, so the failure is only said.
pub fn save(path: &Path, data: &[u8]) {
    let written = path
        .parent()
        .map_or(Ok(()), std::fs::create_dir_all)
        .map_err(|e| e.to_string())
        .and_then(|()| {
            crate::image::write_atomically(path, |out| {
                std::io::Write::write_all(out, &wrap(data)).map_err(|e| e.to_string())
            })
            .map_err(|e| e.to_string())
        });
    if let Err(e) = written {
        eprintln!("warning: the pipeline cache was not saved: {e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernels_hash_is_the_hash_of_the_table() {
        let computed = super::super::kernels::KERNELS
            .iter()
            .fold(fnv::START, |h, k| {
                let h = fnv::extend(h, k.name.as_bytes());
                let h = fnv::extend(h, k.variant.as_bytes());
                k.spirv
                    .iter()
                    .fold(h, |h, w| fnv::extend(h, &w.to_le_bytes()))
            });
        assert_eq!(kernels_hash(), computed);
    }

    #[test]
    fn a_whole_file_is_read_back_and_a_damaged_one_is_passed_over() {
        let data = b"the driver's bytes".to_vec();
        let file = wrap(&data);
        assert_eq!(unwrap(&file), Some(&data[..]));
        assert_eq!(unwrap(&file[..file.len() - 1]), None, "truncated");
        assert_eq!(unwrap(&file[..10]), None, "shorter than its header");
        let mut flipped = file.clone();
        *flipped.last_mut().unwrap() ^= 1;
        assert_eq!(unwrap(&flipped), None, "a changed byte");
        let mut foreign = file.clone();
        foreign[0] = b'X';
        assert_eq!(unwrap(&foreign), None, "another format");
        assert_eq!(unwrap(&wrap(&[])), Some(&[][..]));
    }
}
