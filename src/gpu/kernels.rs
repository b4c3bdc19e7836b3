//! The kernels compiled by build.rs from `glsl/**/*.comp`, each in every variant its file
//! declares (`// variant NAME: DEFINE ...`).

/// One compiled kernel variant: its name (path under glsl/ without `.comp`), the variant
/// ("" for the kernel as written) with the macros it was compiled with, its SPIR-V, and the
/// workgroup size it declares (the default, where a specialization constant sets it).
#[derive(Debug)]
pub struct Kernel {
    pub name: &'static str,
    pub variant: &'static str,
    pub defines: &'static [&'static str],
    pub spirv: &'static [u32],
    pub workgroup_size: [u32; 3],
}

include!(concat!(env!("OUT_DIR"), "/kernels.rs"));

/// The kernel called `name`, in `variant` ("" for the kernel as written), if it was
/// compiled.
pub fn kernel(name: &str, variant: &str) -> Option<&'static Kernel> {
    KERNELS
        .iter()
        .find(|k| k.name == name && k.variant == variant)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_six_thesis_kernels_are_compiled_with_their_workgroup_size() {
        for name in [
            "thesis/prim_rays",
            "thesis/find_intersection",
            "thesis/direct_light",
            "thesis/continue_ray",
            "thesis/indirect_light",
            "thesis/final_color",
        ] {
            let k = kernel(name, "").unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(k.spirv[0], 0x0723_0203, "SPIR-V magic of {name}");
            assert_eq!(k.workgroup_size, [64, 1, 1], "{name}");
        }
        let keys: Vec<_> = KERNELS.iter().map(|k| (k.name, k.variant)).collect();
        let mut sorted = keys.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(keys, sorted, "the table is sorted, each variant once");
    }

    #[test]
    fn declared_variants_are_compiled_with_their_macros() {
        let base = kernel("test/probe", "").expect("the probe kernel");
        let wide = kernel("test/probe", "f64").expect("its f64 variant");
        assert!(base.defines.is_empty());
        assert_eq!(wide.defines, ["PROBE_F64=1"]);
        assert_ne!(base.spirv, wide.spirv, "the variant compiles other code");
        // SPIR-V capability Float64 (10) appears only in the variant.
        let has_float64 = |words: &[u32]| words.windows(2).any(|w| w == [0x0002_0011, 10]);
        assert!(has_float64(wide.spirv) && !has_float64(base.spirv));
    }

    #[test]
    fn a_workgroup_size_from_a_specialization_constant_is_read_with_its_default() {
        let probe = kernel("test/probe", "").unwrap();
        assert_eq!(probe.workgroup_size, [32, 1, 1]);
        let r = crate::vk::spirv::reflect(probe.spirv).unwrap();
        assert_eq!(r.workgroup_size.spec_ids, [Some(0), None, None]);
    }
}
