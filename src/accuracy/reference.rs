//! The converged picture every accuracy setting is measured against: the f64 CPU reference
//! with the robust methods and no cutoff, its depth and samples per pixel raised until the
//! picture stops changing. Building it is the expensive part of an accuracy run, so it is
//! cached, keyed by the scene's content and everything else that decides it.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::image::Image;
use crate::scene::{write_scene, Features, Numerics, RenderSettings, Scene, MAX_DEPTH};
use crate::trace::{render_with, CpuReference};
use crate::{Error, Result};

/// Bumped whenever what the renderers compute changes, so that cached pictures of an
/// older paprsek are never reused.
const REFERENCE_VERSION: u32 = 1;

/// When the picture has stopped changing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    /// Lowering the cutoff moves no channel by more than this (linear, unclamped).
    pub tree_max_change: f64,
    /// The most rays per pixel (one sample) the cutoff search may trace.
    pub rays_per_pixel: f64,
    /// Four times the samples changes the picture by at most this RMSE (linear).
    pub samples_rmse_change: f64,
    /// The most samples per pixel the search goes to.
    pub max_samples: u32,
}

impl Convergence {
    /// A sixteenth of an 8-bit step for the tree, where changes are few and local; for
    /// samples, an RMSE of 1/2048 (the change concentrates on edges, which converge as
    /// N^-3/4 with stratification) up to 256 samples.
    pub const FULL: Convergence = Convergence {
        tree_max_change: 1.0 / 4096.0,
        rays_per_pixel: 20_000.0,
        samples_rmse_change: 1.0 / 2048.0,
        max_samples: 256,
    };
    /// `--quick`: the same tests, up to 64 samples.
    pub const QUICK: Convergence = Convergence {
        max_samples: 64,
        ..Convergence::FULL
    };

    /// The rule of a full run, or of a `--quick` one.
    pub fn of_run(quick: bool) -> Convergence {
        if quick {
            Convergence::QUICK
        } else {
            Convergence::FULL
        }
    }
}

/// One step of the search: the value tried and how much the next step changed the picture
/// (`None` for the last value tried, when the search stopped at its limit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Step {
    pub value: u32,
    pub change_to_next: Option<f64>,
}

/// One cutoff the search tried.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CutoffStep {
    pub cutoff: f32,
    pub rays_per_pixel: f64,
    pub change_to_next: f64,
}

/// How the reference was decided, and what it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceInfo {
    pub key: String,
    pub width: u32,
    pub height: u32,
    /// The depth, cutoff and samples per pixel of the converged picture.
    pub depth: u32,
    pub cutoff: f32,
    pub samples: u32,
    pub convergence: Convergence,
    /// Whether a hit can spawn two rays: then the cutoff was lowered until the picture
    /// stopped changing (without one, cutoff 0 at the largest depth is the limit).
    pub branching: bool,
    /// Cutoffs tried at 1 sample, each with its rays per pixel and the largest change
    /// lowering it 16 times made.
    pub cutoff_steps: Vec<CutoffStep>,
    /// False when the ray budget stopped the search before the picture stopped changing.
    pub cutoff_converged: bool,
    /// Rays per pixel (per sample) of the converged picture.
    pub rays_per_pixel: f64,
    /// The smallest depth whose 1-sample picture is within 1/255 of the deepest one
    /// everywhere: where the scene stops changing visibly.
    pub visible_depth: u32,
    /// Samples tried at the converged depth, each with the RMSE change of four times more.
    pub sample_steps: Vec<Step>,
    pub samples_converged: bool,
    /// CPU seconds the search took when it was built (0 stays 0 when read from the cache).
    pub build_seconds: f64,
    /// True when it was read from the cache instead of built.
    #[serde(skip)]
    pub cached: bool,
}

impl ReferenceInfo {
    /// How the reference was decided, in one paragraph.
    pub fn explain(&self) -> String {
        let samples = self
            .sample_steps
            .iter()
            .map(|s| match s.change_to_next {
                Some(c) => format!("spp {}: {c:.2e}", s.value),
                None => format!("spp {}: the limit", s.value),
            })
            .collect::<Vec<_>>()
            .join(", ");
        let tree = if self.branching {
            let steps = self
                .cutoff_steps
                .iter()
                .map(|s| {
                    format!(
                        "{:e}: {:.1} rays/pixel, {:.2e}",
                        s.cutoff, s.rays_per_pixel, s.change_to_next
                    )
                })
                .collect::<Vec<_>>()
                .join("; ");
            format!(
                "Its hits spawn two rays, so the cutoff was lowered 16 times at a step until \
                 no channel moved by more than {:.2e} ({steps}){}",
                self.convergence.tree_max_change,
                if self.cutoff_converged {
                    ""
                } else {
                    "; stopped by the ray budget before that"
                }
            )
        } else {
            "No hit spawns two rays, so every ray to the largest depth is traced (cutoff 0)"
                .to_owned()
        };
        format!(
            "converged reference: f64 CPU, robust methods, depth {}, cutoff {:e}, {} samples \
             per pixel ({}x{}, {:.1} rays per pixel and sample). {tree}. Samples were \
             quadrupled until the RMSE change fell below {:.2e} ({samples}){}. The picture \
             stops changing visibly (1/255) at depth {}.{}",
            self.depth,
            self.cutoff,
            self.samples,
            self.width,
            self.height,
            self.rays_per_pixel,
            self.convergence.samples_rmse_change,
            if self.samples_converged {
                ""
            } else {
                "; not converged at the most samples"
            },
            self.visible_depth,
            if self.cached {
                " Read from the cache."
            } else {
                ""
            }
        )
    }
}

/// The converged picture and how it was decided.
pub struct Reference {
    pub image: Image,
    pub info: ReferenceInfo,
}

/// The cache key: the scene as the writer spells it (so formatting and comments do not
/// matter), the size, the convergence rule and the reference's version.
pub fn cache_key(scene: &Scene, width: u32, height: u32, convergence: &Convergence) -> String {
    let text = format!(
        "{}\n{width}x{height}\n{convergence:?}\nv{REFERENCE_VERSION}",
        write_scene(scene)
    );
    format!("{:016x}", crate::fnv::hash(text.as_bytes()))
}

/// Where references are cached by default: `$XDG_CACHE_HOME/paprsek/references`, else
/// `~/.cache/paprsek/references`, else a folder under the system's temporary folder.
pub fn default_cache_dir() -> PathBuf {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("paprsek").join("references")
}

/// Largest channel difference, unclamped; NaN counts as infinitely different.
pub fn max_change(a: &Image, b: &Image) -> f64 {
    a.pixels
        .iter()
        .flatten()
        .zip(b.pixels.iter().flatten())
        .map(|(x, y)| {
            let d = f64::from(x - y).abs();
            if d.is_nan() {
                f64::INFINITY
            } else {
                d
            }
        })
        .fold(0.0, f64::max)
}

/// Root mean square channel difference, unclamped.
pub fn rms_change(a: &Image, b: &Image) -> f64 {
    let n = (a.pixels.len() * 3).max(1) as f64;
    let sum: f64 = a
        .pixels
        .iter()
        .flatten()
        .zip(b.pixels.iter().flatten())
        .map(|(x, y)| {
            let d = f64::from(x - y);
            d * d
        })
        .sum();
    (sum / n).sqrt()
}

/// The converged reference of `scene` at `width` x `height`, read from `cache` when it is
/// there (and written to it when it was built). `progress` hears what is being rendered.
pub fn converged_reference(
    scene: &Scene,
    width: u32,
    height: u32,
    convergence: Convergence,
    cache: Option<&Path>,
    progress: &mut dyn FnMut(&str),
) -> Result<Reference> {
    let key = cache_key(scene, width, height, &convergence);
    if let Some(dir) = cache {
        if let Some(found) = read_cached(dir, &key, width, height) {
            return Ok(found);
        }
    }
    let start = Instant::now();
    let mut build = Build {
        scene,
        width,
        height,
        convergence,
        progress,
    };
    // Depth: the deepest there is. Without a cutoff a tree that never branches is cheap at
    // any depth (one ray per level) and its picture is the limit.
    let depth = MAX_DEPTH;
    let full = build.settings(depth);
    let branching = Features::of(scene, &full, 0.0).branching;
    let tree = build.converge_cutoff(depth, branching);
    let rays_per_pixel = tree.rays as f64 / full.pixel_count() as f64;
    let visible_depth = build.visible_depth(&tree);
    let sampled = build.converge_samples(depth, tree.cutoff, rays_per_pixel, tree.image);
    let info = ReferenceInfo {
        key: key.clone(),
        width,
        height,
        depth,
        cutoff: tree.cutoff,
        samples: sampled.samples,
        convergence,
        branching,
        cutoff_steps: tree.steps,
        cutoff_converged: tree.converged,
        rays_per_pixel,
        visible_depth,
        sample_steps: sampled.steps,
        samples_converged: sampled.converged,
        build_seconds: start.elapsed().as_secs_f64(),
        cached: false,
    };
    // A reference cut short by the deadline has black rows: never cache or use it.
    crate::error::check_deadline("building the converged reference")?;
    if let Some(dir) = cache {
        write_cached(dir, &info, &sampled.image)?;
    }
    Ok(Reference {
        image: sampled.image,
        info,
    })
}

/// A reference being built: the scene, the size and what convergence asks for.
struct Build<'a> {
    scene: &'a Scene,
    width: u32,
    height: u32,
    convergence: Convergence,
    progress: &'a mut dyn FnMut(&str),
}

/// The tree's search: the picture at the last cutoff tried, its rays, the steps and
/// whether the picture stopped changing.
struct TreeSearch {
    image: Image,
    rays: u64,
    cutoff: f32,
    steps: Vec<CutoffStep>,
    converged: bool,
}

/// The samples' search: the picture with the last samples tried, the steps and whether
/// it stopped changing.
struct SampleSearch {
    image: Image,
    samples: u32,
    steps: Vec<Step>,
    converged: bool,
}

impl Build<'_> {
    fn settings(&self, depth: u32) -> RenderSettings {
        RenderSettings {
            width: self.width,
            height: self.height,
            depth,
        }
    }

    /// The exact CPU reference's picture and rays at `depth`, `cutoff` and `samples`.
    fn render(&self, depth: u32, cutoff: f32, samples: u32) -> (Image, u64) {
        let reference = CpuReference {
            numerics: Numerics::default(),
            cutoff,
            samples,
            accel: crate::bvh::Accel::Bvh,
        };
        let (image, rays) = render_with(self.scene, &self.settings(depth), reference, &|| {});
        (image, rays.total().total())
    }

    /// A branching tree doubles its rays at every level, so there the cutoff is what makes
    /// it finite: it is lowered 16 times at a step until the picture stops changing or the
    /// rays would exceed the budget.
    fn converge_cutoff(&mut self, depth: u32, branching: bool) -> TreeSearch {
        let pixels = self.settings(depth).pixel_count() as f64;
        let budget = self.convergence.rays_per_pixel * pixels;
        let cutoff = if branching { 1.0 / 256.0 } else { 0.0 };
        (self.progress)(&format!(
            "reference: depth {depth}, cutoff {cutoff}, 1 sample"
        ));
        let (image, rays) = self.render(depth, cutoff, 1);
        let mut tree = TreeSearch {
            image,
            rays,
            cutoff,
            steps: Vec::new(),
            converged: !branching,
        };
        // A level holds at most 1/cutoff rays of weight at least the cutoff (their weights
        // sum to 1 at most), so lowering it 16 times multiplies the rays by 16 at worst:
        // the search stops before a step that could pass the budget.
        while branching && tree.rays as f64 * 16.0 <= budget {
            let finer = tree.cutoff / 16.0;
            (self.progress)(&format!(
                "reference: depth {depth}, cutoff {finer:e}, 1 sample"
            ));
            let (next, next_rays) = self.render(depth, finer, 1);
            let change = max_change(&tree.image, &next);
            tree.steps.push(CutoffStep {
                cutoff: tree.cutoff,
                rays_per_pixel: tree.rays as f64 / pixels,
                change_to_next: change,
            });
            (tree.cutoff, tree.image, tree.rays) = (finer, next, next_rays);
            if change <= self.convergence.tree_max_change {
                tree.converged = true;
                break;
            }
        }
        tree
    }

    /// The first depth whose picture is within an 8-bit step of the deepest everywhere;
    /// past the effective depth every picture is the deepest one.
    fn visible_depth(&mut self, tree: &TreeSearch) -> u32 {
        let full = self.settings(MAX_DEPTH);
        let deepest_traced = Features::of(self.scene, &full, tree.cutoff).effective_depth;
        (0..deepest_traced)
            .find(|&d| {
                (self.progress)(&format!("reference: depth {d} for the visible depth"));
                max_change(&self.render(d, tree.cutoff, 1).0, &tree.image) <= 1.0 / 255.0
            })
            .unwrap_or(deepest_traced)
    }

    /// Samples multiplied by 4 until the picture stops changing, the maximum is reached,
    /// or the rays would pass four times the budget.
    fn converge_samples(
        &mut self,
        depth: u32,
        cutoff: f32,
        rays_per_pixel: f64,
        image: Image,
    ) -> SampleSearch {
        let mut search = SampleSearch {
            image,
            samples: 1,
            steps: Vec::new(),
            converged: false,
        };
        let most = self.convergence.max_samples;
        while search.samples < most {
            let next = (search.samples * 4).min(most);
            if rays_per_pixel * f64::from(next) > 4.0 * self.convergence.rays_per_pixel {
                break;
            }
            (self.progress)(&format!(
                "reference: depth {depth}, cutoff {cutoff:e}, {next} samples"
            ));
            let (finer, _) = self.render(depth, cutoff, next);
            let change = rms_change(&search.image, &finer);
            search.steps.push(Step {
                value: search.samples,
                change_to_next: Some(change),
            });
            (search.samples, search.image) = (next, finer);
            if change <= self.convergence.samples_rmse_change {
                search.converged = true;
                break;
            }
        }
        if !search.converged {
            search.steps.push(Step {
                value: search.samples,
                change_to_next: None,
            });
        }
        search
    }
}

fn read_cached(dir: &Path, key: &str, width: u32, height: u32) -> Option<Reference> {
    let text = std::fs::read_to_string(dir.join(format!("{key}.json"))).ok()?;
    let mut info: ReferenceInfo = serde_json::from_str(&text).ok()?;
    let image = Image::load(&dir.join(format!("{key}.pfm"))).ok()?;
    if info.key != key || (image.width, image.height) != (width, height) {
        return None;
    }
    info.cached = true;
    Some(Reference { image, info })
}

/// The picture first, then its description: a reader finds the description only once the
/// picture is whole (each is written atomically).
fn write_cached(dir: &Path, info: &ReferenceInfo, image: &Image) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_owned(),
        reason: e.to_string(),
    })?;
    image.save(&dir.join(format!("{}.pfm", info.key)))?;
    let json = serde_json::to_string_pretty(info).expect("plain data serializes");
    crate::image::write_atomically(&dir.join(format!("{}.json", info.key)), |out| {
        out.write_all(json.as_bytes()).map_err(|e| e.to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parse_str;

    const MATTE: &str = "scenes/thesis/example.txt";

    fn scene(path: &str) -> Scene {
        let text = std::fs::read_to_string(path).unwrap();
        parse_str(&text, path).unwrap().scene
    }

    #[test]
    fn the_key_follows_the_content_not_the_spelling() {
        let s = scene(MATTE);
        let c = Convergence::QUICK;
        let k = cache_key(&s, 8, 6, &c);
        assert_eq!(k, cache_key(&s, 8, 6, &c));
        assert_ne!(k, cache_key(&s, 8, 7, &c));
        assert_ne!(k, cache_key(&s, 8, 6, &Convergence::FULL));
        let mut moved = s.clone();
        moved.lights[0].position.x += 1.0;
        assert_ne!(k, cache_key(&moved, 8, 6, &c));
        // Written out and read back, the same scene has the same key.
        let again = parse_str(&write_scene(&s), "again.txt").unwrap().scene;
        assert_eq!(k, cache_key(&again, 8, 6, &c));
    }

    #[test]
    fn a_reference_is_built_once_then_read_back_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let s = scene("scenes/thesis/test.txt");
        let small = Convergence {
            max_samples: 4,
            ..Convergence::QUICK
        };
        let mut said = Vec::new();
        let built = converged_reference(&s, 12, 10, small, Some(dir.path()), &mut |w| {
            said.push(w.to_owned())
        })
        .unwrap();
        assert!(!built.info.cached && !said.is_empty());
        assert!(built.info.branching, "test.txt has glass");
        assert_eq!(built.info.depth, MAX_DEPTH);
        assert!(built.info.cutoff < 1.0 / 256.0, "the cutoff was lowered");
        assert_eq!(built.info.samples, 4);
        assert!(built.info.visible_depth <= built.info.depth);
        let mut heard = 0;
        let read =
            converged_reference(&s, 12, 10, small, Some(dir.path()), &mut |_| heard += 1).unwrap();
        assert!(read.info.cached && heard == 0, "read from the cache");
        let bits =
            |i: &Image| -> Vec<u32> { i.pixels.iter().flatten().map(|v| v.to_bits()).collect() };
        assert_eq!(bits(&built.image), bits(&read.image));
        assert_eq!(
            ReferenceInfo {
                cached: false,
                ..read.info.clone()
            },
            built.info
        );
        // Built again without the cache: the same bits (the search is deterministic).
        let fresh = converged_reference(&s, 12, 10, small, None, &mut |_| {}).unwrap();
        assert_eq!(bits(&fresh.image), bits(&built.image));
    }

    #[test]
    fn a_tree_that_never_branches_needs_no_cutoff() {
        let s = scene("scenes/bench/time-matte.txt");
        let r = converged_reference(
            &s,
            8,
            8,
            Convergence {
                max_samples: 4,
                ..Convergence::QUICK
            },
            None,
            &mut |_| {},
        )
        .unwrap();
        assert!(!r.info.branching && r.info.cutoff_converged);
        assert_eq!(r.info.cutoff, 0.0);
        assert!(r.info.cutoff_steps.is_empty());
        assert_eq!(r.info.visible_depth, 0, "a matte scene is done at depth 0");
    }
}
