//! The pipeline cache kept on disk between processes (`PAPRSEK_PIPELINE_CACHE`): written by
//! a process that compiled pipelines, read by the next, and a damaged or foreign file
//! passed over and replaced, never a failure.

use std::path::Path;
use std::process::{Command, Output};

/// `paprsek render` of a small frame with the cache in `cache` (`off`: none).
fn render(cache: &str, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args([
            "render",
            "scenes/thesis/example.txt",
            "--width",
            "16",
            "--height",
            "12",
        ])
        .arg("-o")
        .arg(out)
        .env("PAPRSEK_VALIDATION", "1")
        .env("PAPRSEK_PIPELINE_CACHE", cache)
        .output()
        .expect("the paprsek binary runs")
}

/// The cache files in `dir`.
fn cache_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    files.retain(|p| {
        p.file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("pipelines-")
    });
    files
}

fn assert_ok(run: &Output) {
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_process_leaves_its_pipelines_for_the_next_and_survives_a_damaged_file() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let out = dir.path().join("a.pfm");
    assert_ok(&render(cache.to_str().unwrap(), &out));
    let files = cache_files(&cache);
    assert_eq!(files.len(), 1, "{files:?}");
    let stored = std::fs::read(&files[0]).unwrap();
    // At least the driver's header: lavapipe (Mesa 22.3) keeps nothing more.
    assert!(stored.starts_with(b"PAPRSEK\x01") && stored.len() >= 24 + 32);
    let first = std::fs::read(&out).unwrap();

    // Warm: the same picture, and the file is kept.
    assert_ok(&render(cache.to_str().unwrap(), &out));
    assert_eq!(std::fs::read(&out).unwrap(), first);

    // Truncated, one byte changed, or a whole file of another device's driver: passed over,
    // the same picture, and a whole file of this device's written again.
    let mut flipped = stored.clone();
    *flipped.last_mut().unwrap() ^= 0xff;
    let mut foreign = stored[..24 + 32].to_vec();
    foreign[24 + 8] ^= 0xff; // the vendor id in the driver's header
    let foreign = {
        // Rewrapped with a right checksum, so that only the driver's header is wrong.
        let payload = &foreign[24..];
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for &b in payload {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        let mut file = b"PAPRSEK\x01".to_vec();
        file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        file.extend_from_slice(&hash.to_le_bytes());
        file.extend_from_slice(payload);
        file
    };
    for damaged in [stored[..stored.len() / 2].to_vec(), flipped, foreign] {
        std::fs::write(&files[0], &damaged).unwrap();
        assert_ok(&render(cache.to_str().unwrap(), &out));
        assert_eq!(std::fs::read(&out).unwrap(), first);
        let again = std::fs::read(&files[0]).unwrap();
        assert!(again.starts_with(b"PAPRSEK\x01") && again.len() >= 24 + 32);
        assert_ne!(again, damaged, "a damaged file is replaced");
    }

    // `off`: no file at all.
    let none = dir.path().join("none");
    std::fs::create_dir_all(&none).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args([
            "render",
            "scenes/thesis/example.txt",
            "--width",
            "16",
            "--height",
            "12",
        ])
        .arg("-o")
        .arg(&out)
        .env("PAPRSEK_PIPELINE_CACHE", "off")
        .env("XDG_CACHE_HOME", &none)
        .env("HOME", &none)
        .output()
        .unwrap();
    assert_ok(&run);
    // (Mesa keeps its own shader cache under XDG_CACHE_HOME; paprsek writes nothing.)
    assert!(!none.join("paprsek").exists() && cache_files(&none).is_empty());
}
