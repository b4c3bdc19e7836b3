//! A suite's goldens: float images (EXR) under `golden/`, with the identity of the device and
//! driver they were blessed on (`golden/blessed.toml`), and per-driver goldens under
//! `golden/drivers/SLUG/` for a driver that needs its own.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::suite::GOLDEN_DIR;
use crate::image::Image;
use crate::{Error, Result};

/// What a golden is keyed on: the device's name (llvmpipe's carries its vector width,
/// which follows the host CPU) and the driver with its version string, as
/// `paprsek devices --json` gives them under `identity`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identity {
    pub device: String,
    pub driver: String,
}

impl Identity {
    /// The identity of a Vulkan device.
    pub fn of_device(device: &crate::vk::DeviceInfo) -> Identity {
        Identity {
            device: device.name.clone(),
            driver: device.driver(),
        }
    }

    /// The identity of the f64 CPU reference, which renders the same bits everywhere.
    pub fn cpu_reference() -> Identity {
        Identity {
            device: "cpu".into(),
            driver: "paprsek f64 reference".into(),
        }
    }

    /// A file-name-safe form, for the folder of this identity's own goldens.
    pub fn slug(&self) -> String {
        format!("{}-{}", self.device, self.driver)
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '-'
                }
            })
            .collect::<String>()
            .split('-')
            .filter(|s| !s.is_empty())
            .collect::<Vec<_>>()
            .join("-")
    }

    /// Whether `pattern` (a skip's `driver`) names this identity.
    pub fn matches(&self, pattern: &str) -> bool {
        self.device.contains(pattern) || self.driver.contains(pattern)
    }

    fn to_toml(&self) -> String {
        // A JSON string is a TOML basic string: the same quotes and escapes.
        let quoted = |s: &str| serde_json::to_string(s).expect("strings serialize");
        format!(
            "# The device and driver the goldens beside this file were blessed on (paprsek test):\n\
             # on them a case must match its golden exactly, elsewhere its checks.\n\
             device = {}\ndriver = {}\n",
            quoted(&self.device),
            quoted(&self.driver)
        )
    }
}

/// Where a golden came from: its file, and whether it was blessed on this very identity
/// (then the render must match it exactly).
#[derive(Debug, Clone, PartialEq)]
pub struct Golden {
    pub path: PathBuf,
    pub exact: bool,
}

/// The goldens of the suite in `dir`.
#[derive(Debug, Clone)]
pub struct Goldens {
    root: PathBuf,
}

const BLESSED: &str = "blessed.toml";

impl Goldens {
    pub fn of_suite(dir: &Path) -> Goldens {
        Goldens {
            root: dir.join(GOLDEN_DIR),
        }
    }

    /// The identity recorded in `folder`'s blessed.toml; none where there is no file.
    fn recorded(folder: &Path) -> Result<Option<Identity>> {
        let path = folder.join(BLESSED);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(Error::Read { path, source }),
        };
        toml::from_str(&text)
            .map(Some)
            .map_err(|e| Error::Invalid(format!("{}: {}", path.display(), e.message())))
    }

    /// The identity the suite's goldens were blessed on.
    pub fn blessed(&self) -> Result<Option<Identity>> {
        Goldens::recorded(&self.root)
    }

    /// The folder of goldens `identity` is held to: its own where it has them, else the
    /// suite's; whether they were blessed on it.
    fn folder_for(&self, identity: &Identity) -> Result<(PathBuf, bool)> {
        let own = self.root.join("drivers").join(identity.slug());
        if Goldens::recorded(&own)?.as_ref() == Some(identity) {
            return Ok((own, true));
        }
        let exact = self.blessed()?.as_ref() == Some(identity);
        Ok((self.root.clone(), exact))
    }

    /// The golden of `case` for a render on `identity`, if there is one.
    pub fn golden(&self, case: &str, identity: &Identity) -> Result<Option<Golden>> {
        let (folder, exact) = self.folder_for(identity)?;
        let path = folder.join(format!("{case}.exr"));
        Ok(path.is_file().then_some(Golden { path, exact }))
    }

    /// Records `image` as `case`'s golden for `identity`: in the suite's goldens where they
    /// are this identity's (or there are none yet), else in the identity's own, so that
    /// blessing on a second driver never rewrites the first one's. Returns the file.
    pub fn bless(&self, case: &str, identity: &Identity, image: &Image) -> Result<PathBuf> {
        let folder = match self.blessed()? {
            Some(blessed) if blessed != *identity => {
                self.root.join("drivers").join(identity.slug())
            }
            _ => self.root.clone(),
        };
        let path = folder.join(format!("{case}.exr"));
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::Write {
                path: parent.to_owned(),
                reason: e.to_string(),
            })?;
        }
        let record = folder.join(BLESSED);
        if !record.exists() {
            crate::image::write_atomically(&record, |out| {
                std::io::Write::write_all(out, identity.to_toml().as_bytes())
                    .map_err(|e| e.to_string())
            })?;
        }
        image.save(&path)?;
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(device: &str) -> Identity {
        Identity {
            device: device.into(),
            driver: "Mesa 22.3.6".into(),
        }
    }

    #[test]
    fn a_second_driver_blesses_its_own_goldens_and_each_is_exact_only_on_its_own() {
        let dir = tempfile::tempdir().unwrap();
        let goldens = Goldens::of_suite(dir.path());
        let image = Image {
            width: 1,
            height: 1,
            pixels: vec![[0.25, 0.5, 2.0]],
        };
        let (first, second) = (id("llvmpipe (LLVM 15.0.6, 256 bits)"), id("other \"gpu\""));
        assert_eq!(goldens.golden("a/b", &first).unwrap(), None);
        let path = goldens.bless("a/b", &first, &image).unwrap();
        assert_eq!(path, dir.path().join("golden/a/b.exr"));
        assert_eq!(goldens.blessed().unwrap(), Some(first.clone()));
        assert!(goldens.golden("a/b", &first).unwrap().unwrap().exact);
        assert!(!goldens.golden("a/b", &second).unwrap().unwrap().exact);
        let own = goldens.bless("a/b", &second, &image).unwrap();
        assert!(
            own.starts_with(dir.path().join("golden/drivers")),
            "{}",
            own.display()
        );
        let theirs = goldens.golden("a/b", &second).unwrap().unwrap();
        assert!(theirs.exact && theirs.path == own);
        assert_eq!(goldens.blessed().unwrap(), Some(first), "the first is kept");
        assert_eq!(Image::load(&own).unwrap().pixels, image.pixels);
    }
}
