//! The kernels compiled by build.rs from `glsl/**/*.comp`.

/// One compute kernel: its name (path under glsl/ without `.comp`), SPIR-V and the
/// workgroup size declared in the shader.
#[derive(Debug)]
pub struct Kernel {
    pub name: &'static str,
    pub spirv: &'static [u32],
    pub workgroup_size: [u32; 3],
}

include!(concat!(env!("OUT_DIR"), "/kernels.rs"));

/// The kernel called `name`, if it was compiled.
pub fn kernel(name: &str) -> Option<&'static Kernel> {
    KERNELS.iter().find(|k| k.name == name)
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
            let k = kernel(name).unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(k.spirv[0], 0x0723_0203, "SPIR-V magic of {name}");
            assert_eq!(k.workgroup_size, [64, 1, 1], "{name}");
        }
        let names: Vec<_> = KERNELS.iter().map(|k| k.name).collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted, "the table is sorted");
    }
}
