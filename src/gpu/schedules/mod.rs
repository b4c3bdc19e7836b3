//! The schedules, and the registry that constructs them by the name `--schedule` takes.
//! Each schedule is a folder of its own that imports only `gpu::schedule` (the trait and
//! what it records into) and the host/shader interface; a new one is a folder here and
//! one line in [`REGISTRY`].

mod auto;
pub mod megakernel;
pub mod thesis;
pub mod wavefront;

pub use auto::{
    frugal_loops, megakernel_turns, pick, AUTO_WAVEFRONT_DEPTH, AUTO_WAVEFRONT_OBJECTS,
    FRUGAL_FROM_OBJECTS,
};

use super::schedule::Schedule;
use crate::{Error, Result};

/// Makes a schedule.
type Constructor = fn() -> Box<dyn Schedule>;

/// Every schedule by its name, with its constructor.
const REGISTRY: [(&str, Constructor); 3] = [
    ("megakernel", || Box::new(megakernel::MegakernelSchedule)),
    ("wavefront", || Box::new(wavefront::WavefrontSchedule)),
    ("thesis", || Box::new(thesis::ThesisSchedule)),
];

/// The names `--schedule` accepts; `auto` picks one of the others for each frame
/// ([`pick`]).
pub const SCHEDULES: [&str; 4] = ["auto", "megakernel", "wavefront", "thesis"];

/// The schedule called `name` (not `auto`, which the renderer resolves per frame).
pub fn schedule(name: &str) -> Result<Box<dyn Schedule>> {
    match REGISTRY.iter().find(|(n, _)| *n == name) {
        Some((_, make)) => Ok(make()),
        None => Err(Error::Invalid(format!(
            "unknown schedule `{name}`; the schedules are {}",
            SCHEDULES.join(", ")
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constants::WORKGROUP_WIDTH;
    use crate::gpu::kernels::kernel;
    use crate::gpu::layout::{kernel_variant, KERNEL_VARIANTS};

    #[test]
    fn every_schedule_is_registered_once_under_its_name() {
        let names: Vec<&str> = REGISTRY.iter().map(|(n, _)| *n).collect();
        assert_eq!(
            ["auto"].iter().chain(&names).copied().collect::<Vec<_>>(),
            SCHEDULES
        );
        for (name, make) in REGISTRY {
            assert_eq!(make().name(), name);
        }
    }

    #[test]
    fn every_declared_kernel_is_compiled_in_every_precision_at_the_shared_width() {
        for (name, make) in REGISTRY {
            let schedule = make();
            let kernels = schedule.kernels();
            assert!(
                kernels.iter().any(|k| k.is(schedule.ray_kernel())),
                "{name}'s ray kernel is one of its kernels"
            );
            for (i, k) in kernels.iter().enumerate() {
                assert!(
                    kernels[..i]
                        .iter()
                        .all(|other| !other.is(k) && other.path != k.path),
                    "{} twice in {name}",
                    k.path
                );
                for (precision, memory, frugal) in KERNEL_VARIANTS {
                    let compiled = kernel(k.path, kernel_variant(precision, memory, frugal))
                        .unwrap_or_else(|| panic!("{} ({precision}) was not built", k.path));
                    // What the tile planner and the dispatch sizes count in (the SPIR-V's
                    // own workgroup size, as reflected at build time).
                    assert_eq!(
                        compiled.workgroup_size,
                        [WORKGROUP_WIDTH, 1, 1],
                        "{}",
                        k.path
                    );
                }
                assert!(
                    k.writes.iter().all(|b| !k.reads.contains(b)),
                    "{}: a buffer it writes is not also listed as only read",
                    k.path
                );
            }
        }
    }

    #[test]
    fn every_wavefront_kernel_can_hide_its_uniforms_from_the_driver() {
        // Without OPAQUE_UNIFORMS, lavapipe compiles the kernel again at every dispatch
        // (glsl/common/layout.glsl); the host's switch would do nothing, and nothing else
        // would tell.
        use crate::gpu::layout::SPEC_OPAQUE_UNIFORMS;
        for k in wavefront::WavefrontSchedule.kernels() {
            for (precision, memory, frugal) in KERNEL_VARIANTS {
                let variant = kernel_variant(precision, memory, frugal);
                let compiled = kernel(k.path, variant).expect("every variant is built");
                let declared = crate::vk::spirv::reflect(compiled.spirv)
                    .unwrap()
                    .spec_constants;
                assert!(
                    declared.iter().any(|c| c.id == SPEC_OPAQUE_UNIFORMS),
                    "{} ({variant}) does not declare OPAQUE_UNIFORMS",
                    k.path
                );
            }
        }
    }

    #[test]
    fn the_thesis_kernels_table_follows_the_enum() {
        use thesis::walk::ThesisKernel;
        for (i, k) in ThesisKernel::ALL.into_iter().enumerate() {
            assert_eq!(k as usize, i);
            assert_eq!(k.decl().path, format!("thesis/{}", k.name()));
            assert_eq!(ThesisKernel::from_name(k.name()), Some(k));
        }
    }
}
