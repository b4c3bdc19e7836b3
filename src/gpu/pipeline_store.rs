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
/// Cache files of one device and driver kept in the folder, the most recently written:
/// every build of the kernels writes its own, which nothing reads once that build is gone,
/// and a few let someone go back and forth between versions without compiling again.
pub const FILES_KEPT_PER_DEVICE: usize = 4;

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
    match written {
        Ok(()) => remove_older_builds(path),
        Err(e) => eprintln!("warning: the pipeline cache was not saved: {e}"),
    }
}

/// Removes the cache files in `path`'s folder of the same device and driver as `path` (its
/// name but the kernels' hash), all but the FILES_KEPT_PER_DEVICE most recently written;
/// never `path` itself. A file that cannot be listed or removed stays: it costs disk, not
/// a picture.
fn remove_older_builds(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name().and_then(|n| n.to_str())) else {
        return;
    };
    let Some((device, _)) = name.rsplit_once('-') else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut others: Vec<(std::time::SystemTime, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n != name && n.ends_with(".bin") && n.rsplit_once('-').is_some_and(|(d, _)| d == device)
        })
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .collect();
    others.sort_by_key(|(written, _)| std::cmp::Reverse(*written));
    for (_, old) in others.iter().skip(FILES_KEPT_PER_DEVICE - 1) {
        let _ = std::fs::remove_file(old);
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
    fn saving_keeps_the_newest_files_of_its_device_and_every_other_devices() {
        let dir = tempfile::tempdir().unwrap();
        let name = |device: &str, build: u32| {
            dir.path()
                .join(format!("pipelines-{device}-{build:016x}.bin"))
        };
        let now = std::time::SystemTime::now();
        // Builds 0 (the oldest) to 5 of this device, and one of another device, oldest of all.
        let other = name("10de-2330-00000002-ff", 9);
        std::fs::write(&other, b"x").unwrap();
        let aged = |path: &Path, age: u64| {
            let file = std::fs::File::options().write(true).open(path).unwrap();
            file.set_modified(now - std::time::Duration::from_secs(age))
                .unwrap();
        };
        aged(&other, 10_000);
        for build in 0..6 {
            std::fs::write(name("10005-0000-00000001-76", build), b"x").unwrap();
            aged(
                &name("10005-0000-00000001-76", build),
                100 * (6 - u64::from(build)),
            );
        }
        let current = name("10005-0000-00000001-76", 6);
        save(&current, b"the driver's bytes");
        let kept = |build| name("10005-0000-00000001-76", build).exists();
        assert_eq!(load(&current).as_deref(), Some(&b"the driver's bytes"[..]));
        assert!(
            other.exists(),
            "another device's file is not this one's to remove"
        );
        assert_eq!(
            (0..6).map(kept).collect::<Vec<_>>(),
            [false, false, false, true, true, true],
            "the newest FILES_KEPT_PER_DEVICE - 1 besides the one written"
        );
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
