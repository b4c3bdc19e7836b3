//! Build script: compiles every `glsl/**/*.comp` to SPIR-V with shaderc and writes
//! `OUT_DIR/kernels.rs`, a table of every kernel variant (name, variant, macro definitions,
//! SPIR-V words, workgroup size reflected from the SPIR-V), sorted by name and variant so
//! the output is deterministic. `#include "x"` resolves beside the including file,
//! `#include <x>` under `glsl/`; every file read is tracked for rebuilds. A GLSL error
//! fails the build with the compiler's file:line message.
//!
//! Variants: a kernel is always compiled as itself (variant ""), and once more for every
//! line `// variant NAME: DEFINE[=VALUE] ...` in its file, with those macros defined. A line
//! `// variants: render` stands for every entry of `constants::RENDER_VARIANTS`, the
//! variants the host picks a render kernel's from.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

// The reflection the library uses, so that the table's workgroup sizes are read exactly as
// the host reads them (a size given by `local_size_x_id` included).
#[allow(dead_code)]
#[path = "src/vk/spirv.rs"]
mod spirv;

// The numbers host and kernels share: each is defined as a macro for every kernel.
#[allow(dead_code)]
#[path = "src/constants.rs"]
mod constants;

// The hash the library keys its pipeline cache files with (`KERNELS_HASH`).
#[allow(dead_code)]
#[path = "src/fnv.rs"]
mod fnv;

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
    let mut kernels_hash = fnv::START;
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

        for (variant, defines) in variants(&text, source) {
            let mut options = shaderc::CompileOptions::new().expect("shaderc options");
            options.set_target_env(
                shaderc::TargetEnv::Vulkan,
                shaderc::EnvVersion::Vulkan1_1 as u32,
            );
            options.set_optimization_level(shaderc::OptimizationLevel::Performance);
            // Keeps the debug names (OpName, OpMemberName) through optimization: the host
            // checks its structs and bindings against them (src/gpu/layout.rs). They carry
            // no semantics; drivers ignore them.
            options.set_generate_debug_info();
            options.set_warnings_as_errors();
            for (macro_name, value) in constants::GLSL_DEFINES {
                options.add_macro_definition(macro_name, Some(&format!("{value}u")));
            }
            for (macro_name, value) in &defines {
                options.add_macro_definition(macro_name, Some(value));
            }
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
                .unwrap_or_else(|e| fail(&format!("{e} (variant `{variant}`)")));
            let words = without_source_lines(artifact.as_binary());
            let words = &words[..];
            kernels_hash = fnv::extend(kernels_hash, name.as_bytes());
            kernels_hash = fnv::extend(kernels_hash, variant.as_bytes());
            for word in words {
                kernels_hash = fnv::extend(kernels_hash, &word.to_le_bytes());
            }
            let reflected = spirv::reflect(words)
                .unwrap_or_else(|e| fail(&format!("{}: {e}", source.display())));
            let size = reflected.workgroup_size.default;
            let defines: Vec<String> = defines.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let _ = writeln!(
                table,
                "    Kernel {{ name: {name:?}, variant: {variant:?}, defines: &{defines:?}, \
                 spirv: &{words:?}, workgroup_size: {size:?} }},"
            );
        }
    }
    for path in read.borrow().iter() {
        println!("cargo:rerun-if-changed={}", path.display());
    }

    let module = format!(
        "/// Every compute kernel variant under glsl/, compiled at build time, sorted by name\n\
         /// and variant.\n\
         pub static KERNELS: &[Kernel] = &[\n{table}];\n\n\
         /// FNV-1a over every kernel's name, variant and SPIR-V (little-endian words), in\n\
         /// the table's order.\n\
         pub const KERNELS_HASH: u64 = {kernels_hash:#018x};\n"
    );
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("kernels.rs");
    std::fs::write(&out, module).unwrap_or_else(|e| fail(&format!("{}: {e}", out.display())));
}

/// `words` without the debug instructions that tie the SPIR-V to its source text
/// (OpSource with the whole text, OpString, OpLine, OpNoLine, OpModuleProcessed): a
/// third of a kernel's words, which every consumer reads again for every pipeline (the
/// validation layer and lavapipe parse the module per specialization). The names
/// (OpName, OpMemberName), which the host checks its layout against, stay. No
/// instruction refers to the ones removed but each other, and none of them has semantics.
fn without_source_lines(words: &[u32]) -> Vec<u32> {
    const HEADER_WORDS: usize = 5;
    const SOURCE_CONTINUED: u32 = 2;
    const SOURCE: u32 = 3;
    const STRING: u32 = 7;
    const LINE: u32 = 8;
    const NO_LINE: u32 = 317;
    const MODULE_PROCESSED: u32 = 330;
    let mut out = words[..HEADER_WORDS.min(words.len())].to_vec();
    let mut at = HEADER_WORDS;
    while at < words.len() {
        let count = (words[at] >> 16) as usize;
        let opcode = words[at] & 0xFFFF;
        if count == 0 || at + count > words.len() {
            fail("shaderc gave malformed SPIR-V: an instruction runs past the module");
        }
        if !matches!(
            opcode,
            SOURCE_CONTINUED | SOURCE | STRING | LINE | NO_LINE | MODULE_PROCESSED
        ) {
            out.extend_from_slice(&words[at..at + count]);
        }
        at += count;
    }
    out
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

/// The variants a kernel file declares: ("", none) first, then one per
/// `// variant NAME: DEFINE[=VALUE] ...` line, sorted by name. A malformed line fails the
/// build with its file and line.
fn variants(text: &str, source: &Path) -> Vec<(String, Vec<(String, String)>)> {
    let mut out = vec![(String::new(), Vec::new())];
    for (number, line) in text.lines().enumerate() {
        let at = format!("{}:{}", source.display(), number + 1);
        if let Some(set) = line.trim().strip_prefix("// variants: ") {
            if set.trim() != "render" || out.len() > 1 {
                fail(&format!(
                    "{at}: expected `// variants: render`, once and before any `// variant` line"
                ));
            }
            for (name, defines) in constants::RENDER_VARIANTS {
                let defines = defines.iter().map(|d| (d.to_string(), "1".to_owned()));
                out.push((name.to_owned(), defines.collect()));
            }
            continue;
        }
        let Some(rest) = line.trim().strip_prefix("// variant ") else {
            continue;
        };
        let (name, defines) = rest
            .split_once(':')
            .unwrap_or_else(|| fail(&format!("{at}: expected `// variant NAME: DEFINE ...`")));
        let name = name.trim();
        let valid =
            |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid(name) || out.iter().any(|(n, _)| n == name) {
            fail(&format!(
                "{at}: variant name `{name}` is empty, not an identifier, or repeated"
            ));
        }
        let defines: Vec<(String, String)> = defines
            .split_whitespace()
            .map(|d| match d.split_once('=') {
                Some((k, v)) => (k.to_owned(), v.to_owned()),
                None => (d.to_owned(), "1".to_owned()),
            })
            .collect();
        if defines.is_empty() || defines.iter().any(|(k, _)| !valid(k)) {
            fail(&format!(
                "{at}: variant `{name}` needs macro names to define"
            ));
        }
        out.push((name.to_owned(), defines));
    }
    out[1..].sort();
    out
}

fn fail(message: &str) -> ! {
    eprintln!("{message}");
    std::process::exit(1);
}
