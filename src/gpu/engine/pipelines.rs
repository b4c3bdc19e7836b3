//! The pipelines an engine keeps for later frames, and the making of those a frame lacks.
//!
//! A pipeline is known by its kernel variant and the specialization constants that kernel
//! declares: a frame's switches apply to every kernel, but two frames that differ only in
//! a switch a kernel does not read (the compiler removed it) share that kernel's pipeline.
//! On lavapipe a pipeline costs 0.1 to 1 s to make (its NIR is compiled again for every
//! specialization, and the validation layer checks each), so a pipeline made twice is the
//! largest waste a run of many frames can have.
//!
//! The pipelines a frame lacks are made side by side, one thread per core: drivers compile
//! on the calling thread, so a schedule of several kernels (the wavefront's four, the
//! thesis's six) starts in the time of its largest kernel rather than their sum.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crate::gpu::kernels::Kernel;
use crate::vk::{
    ComputePipeline, Context, KernelCode, PipelineCache, PipelineLayout, Specialization,
};
use crate::{Error, Result};

/// Pipelines kept at most, the least recently used going first. Every scene, depth,
/// precision and switch makes its own specializations, and on lavapipe compiled pipelines
/// are large: an accuracy run over thirteen scenes that kept them all was killed for memory
/// at 24 GiB; with this bound it stays under 4 GiB.
const KEPT_PIPELINES: usize = 32;

/// A kernel variant and the values of the specialization constants it declares.
type Key = (&'static str, &'static str, Vec<Specialization>);

/// The pipelines kept, by what tells them apart.
#[derive(Default)]
pub(super) struct Pipelines {
    /// Each with the use count at its last use, for evicting the least recently used.
    kept: HashMap<Key, (Arc<ComputePipeline>, u64)>,
    uses: u64,
    /// The specialization-constant ids each kernel variant declares.
    declared: HashMap<(&'static str, &'static str), Vec<u32>>,
    /// Pipelines made in all (so that the cache on disk may have news).
    pub(super) made: u64,
}

impl Pipelines {
    /// Lets every kept pipeline go.
    pub(super) fn clear(&mut self) {
        self.kept.clear();
    }

    /// The pipelines of `kernels` with `layout`, each specialized by those of `spec` its
    /// kernel declares, in the order asked: kept ones found, the others made (side by side)
    /// and kept.
    pub(super) fn get(
        &mut self,
        ctx: &Context,
        cache: &PipelineCache,
        layout: &Arc<PipelineLayout>,
        kernels: &[&'static Kernel],
        spec: &[Specialization],
    ) -> Result<Vec<Arc<ComputePipeline>>> {
        let keys = kernels
            .iter()
            .map(|&k| self.key(k, spec))
            .collect::<Result<Vec<Key>>>()?;
        self.uses += 1;
        let mut found: Vec<Option<Arc<ComputePipeline>>> = Vec::with_capacity(keys.len());
        let mut missing: Vec<usize> = Vec::new();
        for (i, key) in keys.iter().enumerate() {
            match self.kept.get_mut(key) {
                Some((pipeline, last)) => {
                    *last = self.uses;
                    found.push(Some(pipeline.clone()));
                }
                None => {
                    found.push(None);
                    if !missing.iter().any(|&m| keys[m] == *key) {
                        missing.push(i);
                    }
                }
            }
        }
        let jobs: Vec<Job<'_>> = missing
            .iter()
            .map(|&i| Job {
                code: KernelCode {
                    name: kernels[i].name,
                    spirv: kernels[i].spirv,
                },
                spec: &keys[i].2,
            })
            .collect();
        let made = make_side_by_side(ctx, cache, layout, &jobs)?;
        self.made += made.len() as u64;
        for (&i, pipeline) in missing.iter().zip(made) {
            self.keep(keys[i].clone(), pipeline.clone());
            // The same kernel and specialization asked twice in one frame: one pipeline.
            for (slot, key) in found.iter_mut().zip(&keys) {
                if slot.is_none() && *key == keys[i] {
                    *slot = Some(pipeline.clone());
                }
            }
        }
        Ok(found
            .into_iter()
            .map(|p| p.expect("every key was found or made"))
            .collect())
    }

    /// The key of `kernel` under `spec`: the switches it declares (reflected once).
    fn key(&mut self, kernel: &'static Kernel, spec: &[Specialization]) -> Result<Key> {
        let id = (kernel.name, kernel.variant);
        if let std::collections::hash_map::Entry::Vacant(entry) = self.declared.entry(id) {
            let ids: Vec<u32> = crate::vk::spirv::reflect(kernel.spirv)
                .map_err(|e| Error::Gpu(format!("kernel {}: {e}", kernel.name)))?
                .spec_constants
                .iter()
                .map(|d| d.id)
                .collect();
            entry.insert(ids);
        }
        let declared = &self.declared[&id];
        let used = spec
            .iter()
            .copied()
            .filter(|s| declared.contains(&s.id))
            .collect();
        Ok((kernel.name, kernel.variant, used))
    }

    /// Keeps `pipeline` as used now, letting the least recently used go past the bound
    /// (those of the frame at hand were all used now, so they stay while the bound exceeds
    /// a schedule's kernels).
    fn keep(&mut self, key: Key, pipeline: Arc<ComputePipeline>) {
        while self.kept.len() >= KEPT_PIPELINES {
            let oldest = self
                .kept
                .iter()
                .min_by_key(|(_, (_, used))| *used)
                .map(|(k, _)| k.clone())
                .expect("the map is not empty");
            self.kept.remove(&oldest);
        }
        self.kept.insert(key, (pipeline, self.uses));
    }
}

/// One pipeline to make.
struct Job<'a> {
    code: KernelCode<'a>,
    spec: &'a [Specialization],
}

/// Makes every job's pipeline with `layout`, up to one thread per core at a time, the
/// largest kernels first (so that the last to start is a short one); the results in the
/// jobs' order, or the first job's error that failed.
fn make_side_by_side(
    ctx: &Context,
    cache: &PipelineCache,
    layout: &Arc<PipelineLayout>,
    jobs: &[Job<'_>],
) -> Result<Vec<Arc<ComputePipeline>>> {
    let make = |job: &Job<'_>| -> Result<Arc<ComputePipeline>> {
        Ok(ComputePipeline::new(
            ctx, layout, cache, job.code, job.spec,
        )?)
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(jobs.len());
    if threads <= 1 {
        return jobs.iter().map(make).collect();
    }
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(jobs[i].code.spirv.len()));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Arc<ComputePipeline>>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let made = make(&jobs[i]);
                    results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(made);
                }
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(Error::Gpu("a pipeline's thread did not finish".into()))))
        .collect()
}
