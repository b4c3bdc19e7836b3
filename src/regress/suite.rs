//! A suite: a folder whose every scene file (`*.txt`, outside `golden/`) is a case, with its
//! manifest's settings; and the selection of cases one run makes (a filter, a shard).

use std::path::{Path, PathBuf};

use super::manifest::{CaseSettings, Manifest, MANIFEST};
use crate::{Error, Result};

/// One case: its name (the scene's path under the suite, `/`-separated, without `.txt`),
/// its scene file and its settings (the manifest's defaults under its own).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub name: String,
    pub scene: PathBuf,
    pub settings: CaseSettings,
}

/// A suite's cases, sorted by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    pub dir: PathBuf,
    pub cases: Vec<Case>,
}

/// The folder of a suite's goldens, which holds no cases.
pub const GOLDEN_DIR: &str = "golden";

/// The `K`th of `N` shards of a suite (1-based): the cases whose position in name order
/// is `K - 1` modulo `N`, so that the shards are disjoint and together the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<Shard, String> {
        let parsed = text
            .split_once('/')
            .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((index, count)) if index >= 1 && index <= count => Ok(Shard { index, count }),
            _ => Err(format!(
                "`{text}`: expected K/N with 1 <= K <= N, such as 1/4"
            )),
        }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Suite {
    /// The suite in `dir`: every scene file under it, and its manifest. A manifest entry
    /// that names no scene of the suite is an error, as a misspelt name would silently
    /// change nothing.
    pub fn open(dir: &Path) -> Result<Suite> {
        if !dir.is_dir() {
            return Err(Error::Invalid(format!(
                "{}: a suite is a folder of scene files",
                dir.display()
            )));
        }
        let manifest = Manifest::read(&dir.join(MANIFEST))?;
        let root = manifest
            .scenes
            .as_ref()
            .map_or(dir.to_owned(), |s| dir.join(s));
        let mut scenes = Vec::new();
        collect_scenes(&root, &root, dir, &mut scenes)?;
        scenes.sort();
        if scenes.is_empty() {
            return Err(Error::Invalid(format!(
                "{}: no scene file (*.txt) in the suite",
                dir.display()
            )));
        }
        let cases: Vec<Case> = scenes
            .into_iter()
            .map(|(name, scene)| {
                let own = manifest.cases.get(&name).cloned().unwrap_or_default();
                Case {
                    settings: own.over(&manifest.defaults),
                    name,
                    scene,
                }
            })
            .collect();
        if let Some(stray) = manifest
            .cases
            .keys()
            .find(|k| !cases.iter().any(|c| &c.name == *k))
        {
            return Err(Error::Invalid(format!(
                "{}: [cases.\"{stray}\"] names no scene of the suite (cases are scene paths \
                 under the suite without .txt, such as {})",
                dir.join(MANIFEST).display(),
                cases[0].name
            )));
        }
        Ok(Suite {
            dir: dir.to_owned(),
            cases,
        })
    }

    /// Keeps the cases whose name contains `filter`, then those of `shard`.
    pub fn select(&mut self, filter: Option<&str>, shard: Option<Shard>) {
        if let Some(f) = filter {
            self.cases.retain(|c| c.name.contains(f));
        }
        if let Some(s) = shard {
            let all = std::mem::take(&mut self.cases);
            self.cases = all
                .into_iter()
                .enumerate()
                .filter(|(i, _)| i % s.count == s.index - 1)
                .map(|(_, c)| c)
                .collect();
        }
    }

    /// The suite's name in reports: its folder's.
    pub fn name(&self) -> String {
        self.dir.file_name().map_or_else(
            || self.dir.display().to_string(),
            |n| n.to_string_lossy().into(),
        )
    }
}

/// Every `*.txt` under `dir`, below `root`, as (case name, path), but none under a hidden
/// folder or the goldens of the suite in `suite`.
fn collect_scenes(
    root: &Path,
    dir: &Path,
    suite: &Path,
    out: &mut Vec<(String, PathBuf)>,
) -> Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|source| Error::Read {
        path: dir.to_owned(),
        source,
    })?;
    for entry in entries {
        let path = entry
            .map_err(|source| Error::Read {
                path: dir.to_owned(),
                source,
            })?
            .path();
        let file = path.file_name().map(|n| n.to_string_lossy().into_owned());
        let file = file.unwrap_or_default();
        if path.is_dir() {
            let skipped = file.starts_with('.') || (dir == suite && file == GOLDEN_DIR);
            if !skipped {
                collect_scenes(root, &path, suite, out)?;
            }
        } else if let Some(stem) = file.strip_suffix(".txt") {
            let relative = path.parent().and_then(|p| p.strip_prefix(root).ok());
            let mut name: Vec<String> = relative
                .map(|r| {
                    r.components()
                        .map(|c| c.as_os_str().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            name.push(stem.to_owned());
            out.push((name.join("/"), path));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_disjoint_and_together_the_suite() {
        let cases: Vec<Case> = (0..7)
            .map(|i| Case {
                name: format!("c{i}"),
                scene: PathBuf::from(format!("c{i}.txt")),
                settings: CaseSettings::default(),
            })
            .collect();
        let suite = Suite {
            dir: PathBuf::from("s"),
            cases,
        };
        let mut seen = Vec::new();
        for index in 1..=3 {
            let mut part = suite.clone();
            part.select(None, Some(Shard { index, count: 3 }));
            seen.extend(part.cases.into_iter().map(|c| c.name));
        }
        seen.sort();
        let all: Vec<String> = suite.cases.iter().map(|c| c.name.clone()).collect();
        assert_eq!(seen, all);
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
