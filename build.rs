//! Build script: compiles every `glsl/**/*.comp` to SPIR-V with shaderc and writes
//! `OUT_DIR/kernels.rs`, a table of every kernel (name, SPIR-V words, workgroup size read
//! back from the SPIR-V), sorted by name so the output is deterministic. `#include "x"`
//! resolves beside the including file, `#include <x>` under `glsl/`; every file read is
//! tracked for rebuilds. A GLSL error fails the build with the compiler's file:line message.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// SPIR-V opcode of OpExecutionMode, and the LocalSize execution mode.
const OP_EXECUTION_MODE: u32 = 16;
const MODE_LOCAL_SIZE: u32 = 17;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let glsl = root.join("glsl");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=glsl");
    // PAPRSEK_NO_GPU=1 marks the GPU tests as ignored (they fail when no device exists).
    println!("cargo:rustc-check-cfg=cfg(paprsek_no_gpu)");
    println!("cargo:rerun-if-env-changed=PAPRSEK_NO_GPU");
    if std::env::var("PAPRSEK_NO_GPU").is_ok_and(|v| v == "1") {
        println!("cargo:rustc-cfg=paprsek_no_gpu");
    }

    let mut sources = Vec::new();
    collect(&glsl, &mut sources);
    sources.sort();

    let compiler = shaderc::Compiler::new().unwrap_or_else(|e| fail(&format!("shaderc: {e}")));
    let read: RefCell<BTreeSet<PathBuf>> = RefCell::new(BTreeSet::new());
    let mut table = String::new();
    for source in &sources {
        let name = source
            .strip_prefix(&glsl)
            .expect("collected under glsl/")
            .with_extension("")
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(source)
            .unwrap_or_else(|e| fail(&format!("{}: {e}", source.display())));
        read.borrow_mut().insert(source.clone());

        let mut options = shaderc::CompileOptions::new().expect("shaderc options");
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_1 as u32,
        );
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_warnings_as_errors();
        options.set_include_callback(|requested, kind, requester, _depth| {
            let base = match kind {
                shaderc::IncludeType::Relative => Path::new(requester)
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| glsl.clone()),
                shaderc::IncludeType::Standard => glsl.clone(),
            };
            let path = base.join(requested);
            let content = std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot include {}: {e}", path.display()))?;
            read.borrow_mut().insert(path.clone());
            Ok(shaderc::ResolvedInclude {
                resolved_name: path.to_string_lossy().into_owned(),
                content,
            })
        });
        let artifact = compiler
            .compile_into_spirv(
                &text,
                shaderc::ShaderKind::Compute,
                &source.to_string_lossy(),
                "main",
                Some(&options),
            )
            .unwrap_or_else(|e| fail(&e.to_string()));
        let words = artifact.as_binary();
        let size = workgroup_size(words).unwrap_or_else(|| {
            fail(&format!(
                "{}: no local_size in the SPIR-V",
                source.display()
            ))
        });
        let _ = writeln!(
            table,
            "    Kernel {{ name: {name:?}, spirv: &{words:?}, workgroup_size: {size:?} }},"
        );
    }
    for path in read.borrow().iter() {
        println!("cargo:rerun-if-changed={}", path.display());
    }

    let module = format!(
        "/// Every compute kernel under glsl/, compiled at build time, sorted by name.\n\
         pub static KERNELS: &[Kernel] = &[\n{table}];\n"
    );
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("kernels.rs");
    std::fs::write(&out, module).unwrap_or_else(|e| fail(&format!("{}: {e}", out.display())));
}

/// Every `.comp` file under `dir`.
fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries =
        std::fs::read_dir(dir).unwrap_or_else(|e| fail(&format!("{}: {e}", dir.display())));
    for entry in entries {
        let path = entry.unwrap_or_else(|e| fail(&e.to_string())).path();
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "comp") {
            out.push(path);
        }
    }
}

/// The LocalSize execution mode's x, y, z, read from the SPIR-V instruction stream.
fn workgroup_size(words: &[u32]) -> Option<[u32; 3]> {
    let mut at = 5; // past the header
    while at < words.len() {
        let count = (words[at] >> 16) as usize;
        let opcode = words[at] & 0xffff;
        if count == 0 {
            return None;
        }
        if opcode == OP_EXECUTION_MODE && count >= 6 && words[at + 2] == MODE_LOCAL_SIZE {
            return Some([words[at + 3], words[at + 4], words[at + 5]]);
        }
        at += count;
    }
    None
}

fn fail(message: &str) -> ! {
    eprintln!("{message}");
    std::process::exit(1);
}
