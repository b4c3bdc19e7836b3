//! The command line: exit codes (0 ok, 2 bad input, 1 runtime failure), messages that
//! point at the problem, and output files that are written whole or not at all.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{arg, paprsek, stderr, stdout};

/// A fresh folder for one test's files.
fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// Nothing but `expected` is left in `dir` (no partial or temporary files).
fn assert_only(dir: &Path, expected: &[&str]) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, expected);
}

fn bad_scene(dir: &Path) -> PathBuf {
    let path = dir.join("bad.txt");
    let text = std::fs::read_to_string("scenes/thesis/example.txt")
        .unwrap()
        .replace("radius: 50", "radius: fifty");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn time_renders_on_the_cpu_at_700x700() {
    let dir = scratch();
    let out = dir.path().join("time.png");
    let run = paprsek(&[
        "render",
        "scenes/thesis/time.txt",
        "--backend",
        "cpu",
        "-o",
        arg(&out),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("700x700, depth 4"),
        "{}",
        stderr(&run)
    );
    let image = image::open(&out).unwrap();
    assert_eq!((image.width(), image.height()), (700, 700));
    assert_only(dir.path(), &["time.png"]);
}

#[test]
fn overrides_change_the_resolution() {
    let dir = scratch();
    let out = dir.path().join("small.png");
    // The CPU backend: this test needs no GPU (the Vulkan default has its own test).
    let run = paprsek(&[
        "render",
        "scenes/thesis/example.txt",
        "--backend",
        "cpu",
        "--width",
        "40",
        "--height",
        "30",
        "--depth",
        "1",
        "-o",
        arg(&out),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let image = image::open(&out).unwrap();
    assert_eq!((image.width(), image.height()), (40, 30));
}

#[test]
fn the_default_output_is_named_after_the_scene() {
    let dir = scratch();
    let scene = std::fs::canonicalize("scenes/thesis/example.txt").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args([
            "render",
            arg(&scene),
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "6",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    assert_only(dir.path(), &["example.png"]);
}

#[test]
fn a_bad_scene_exits_2_with_file_line_column_and_writes_nothing() {
    let dir = scratch();
    let scene = bad_scene(dir.path());
    let out = dir.path().join("out.png");
    let run = paprsek(&["render", arg(&scene), "-o", arg(&out)]);
    assert_eq!(run.status.code(), Some(2));
    let message = stderr(&run);
    assert!(
        message.contains(&format!(
            "{}:31:11: expected a number, found `fifty`",
            scene.display()
        )),
        "{message}"
    );
    assert_only(dir.path(), &["bad.txt"]);
}

#[test]
fn a_failed_render_leaves_an_existing_output_untouched() {
    let dir = scratch();
    let scene = bad_scene(dir.path());
    let out = dir.path().join("out.png");
    std::fs::write(&out, b"previous result").unwrap();
    let run = paprsek(&["render", arg(&scene), "-o", arg(&out)]);
    assert_eq!(run.status.code(), Some(2));
    assert_eq!(std::fs::read(&out).unwrap(), b"previous result");
    assert_only(dir.path(), &["bad.txt", "out.png"]);
}

#[test]
fn a_missing_scene_file_is_bad_input() {
    let run = paprsek(&["render", "no/such/scene.txt", "-o", "/tmp/never.png"]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        stderr(&run).contains("cannot read no/such/scene.txt"),
        "{}",
        stderr(&run)
    );
}

#[test]
fn bad_arguments_exit_2() {
    for args in [
        &["render", "scenes/thesis/example.txt", "--width", "0"][..],
        &["render", "scenes/thesis/example.txt", "--width", "wide"],
        &["render", "scenes/thesis/example.txt", "--depth", "65"],
        &[
            "render",
            "scenes/thesis/example.txt",
            "--width",
            "16384",
            "--height",
            "16384",
        ],
        &["render", "scenes/thesis/example.txt", "--backend", "opengl"],
        &["render"],
        &["frobnicate"],
    ] {
        let run = paprsek(args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
        assert!(!stderr(&run).is_empty(), "{args:?}");
    }
}

#[test]
fn an_unknown_output_format_is_refused_before_rendering() {
    let dir = scratch();
    let out = dir.path().join("out.jpg");
    let run = paprsek(&["render", "scenes/thesis/example.txt", "-o", arg(&out)]);
    assert_eq!(run.status.code(), Some(2));
    assert!(stderr(&run).contains(".png"), "{}", stderr(&run));
    assert_only(dir.path(), &[]);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn vulkan_is_the_default_backend_and_reports_frame_time_and_device() {
    let dir = scratch();
    let out = dir.path().join("gpu.png");
    let run = paprsek(&[
        "render",
        "scenes/thesis/time.txt",
        "--width",
        "70",
        "--height",
        "70",
        "-o",
        arg(&out),
        "-v",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let text = stderr(&run);
    assert!(
        text.contains("backend: vulkan, wavefront schedule (auto), f32; device "),
        "{text}"
    );
    assert!(
        text.contains("frame time") && text.contains("trace "),
        "{text}"
    );
    // Counts of one are singular.
    assert!(
        text.contains("generate") && text.contains("(1 launch)"),
        "{text}"
    );
    // What ran and what it saved.
    assert!(text.contains("effects: reflection, refraction, shadows, specular"));
    assert!(
        text.contains("of the full tree's") && text.contains("level  4: "),
        "{text}"
    );
    assert!(!text.contains("(1 launches)"), "{text}");
    let image = image::open(&out).unwrap();
    assert_eq!((image.width(), image.height()), (70, 70));
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn devices_lists_what_the_renderer_needs_to_know() {
    let run = paprsek(&["devices"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let text = stdout(&run);
    for part in [
        "0: ",
        "driver ",
        "Vulkan 1.",
        "timestamps",
        "float64",
        "heap 0",
    ] {
        assert!(text.contains(part), "{part:?} not in:\n{text}");
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn devices_json_lists_every_device_with_its_identity() {
    let run = paprsek(&["devices", "--json"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let all: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let all = all.as_array().expect("an array of devices");
    assert!(!all.is_empty());
    for d in all {
        for field in [
            "index",
            "name",
            "kind",
            "vendor",
            "vendor_id",
            "device_id",
            "driver_name",
            "driver_info",
            "driver_version",
            "vulkan",
            "identity",
            "timestamps",
            "float64",
            "subgroup_size",
            "subgroup_arithmetic",
            "max_storage_buffer_range",
            "heaps",
            "memory_budget",
        ] {
            assert!(d.get(field).is_some(), "no {field} in {d}");
        }
        assert_eq!(d["identity"]["device"], d["name"]);
        let driver = format!(
            "{} {}",
            d["driver_name"].as_str().unwrap(),
            d["driver_info"].as_str().unwrap()
        );
        assert_eq!(d["identity"]["driver"], driver.trim());
        assert!(d["vulkan"].as_str().unwrap().starts_with("1."));
    }
    // lavapipe, where it is installed, is Mesa's.
    if let Some(lavapipe) = all
        .iter()
        .find(|d| d["name"].as_str().unwrap().starts_with("llvmpipe"))
    {
        assert_eq!(lavapipe["vendor"], "Mesa");
        assert_eq!(lavapipe["vendor_id"], 0x10005);
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn an_unknown_device_is_bad_input() {
    let run = paprsek(&[
        "render",
        "scenes/thesis/example.txt",
        "--device",
        "no-such-gpu",
        "-o",
        "/tmp/never.png",
    ]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        stderr(&run).contains("no Vulkan device matches `no-such-gpu`"),
        "{}",
        stderr(&run)
    );
}

#[test]
fn no_vulkan_driver_is_a_clear_runtime_failure() {
    let dir = scratch();
    let out = dir.path().join("out.png");
    let run = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args(["render", "scenes/thesis/example.txt", "-o", arg(&out)])
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("mesa-vulkan-drivers"),
        "{}",
        stderr(&run)
    );
    assert_only(dir.path(), &[]);
}

#[test]
fn a_missing_output_folder_is_bad_input() {
    let dir = scratch();
    let out = dir.path().join("missing-folder").join("out.png");
    let run = paprsek(&[
        "render",
        "scenes/thesis/example.txt",
        "--width",
        "8",
        "--height",
        "6",
        "-o",
        arg(&out),
    ]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(stderr(&run).contains("cannot write"), "{}", stderr(&run));
    assert_only(dir.path(), &[]);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn check_reports_counts_memory_and_effects() {
    let run = paprsek(&["check", "scenes/thesis/example.txt"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let text = stdout(&run);
    // Three objects: on a GPU too few for the wavefront's queues to pay; on a CPU device,
    // which runs both sides of every branch, the wavefront is the faster still.
    let picked = if text.contains(" (CPU): ") {
        "GPU: auto picks the wavefront schedule on "
    } else {
        "GPU: auto picks the megakernel schedule on "
    };
    for part in [
        "objects: 3 (1 sphere, 2 triangles); lights: 1; materials: 2",
        "800x600, depth 3 (no Screen block: defaults)",
        "bounds: (-90, -100, -150) to (100, 10, -50)",
        "effects: reflection, refraction, shadows, specular; depth 3 traced of 3 asked",
        // The schedule that will run, its tiles and a time from a sample on the device.
        picked,
        "1 tile of up to 480000 pixels",
        "ms a frame (a 200x150 sample took ",
        // SPEC section 2: about 153 MB at 800x600, depth 3.
        "336 B; 153.8 MiB in all",
        "15 segments per pixel",
        // The cost: the CPU reference's time from a sample, the rays, the thesis launches.
        "cost, CPU reference: about ",
        "(480.0 k primary,",
        "cost, thesis schedule (with --schedule thesis): 46 kernel launches per tile; 316 B",
        "segments and up to 7.20 M shadow rays",
    ] {
        assert!(text.contains(part), "{part:?} not in:\n{text}");
    }
    // Each extra level adds about 40 MB (SPEC section 2).
    let deeper = stdout(&paprsek(&[
        "check",
        "scenes/thesis/example.txt",
        "--depth",
        "4",
    ]));
    assert!(deeper.contains("424 B; 194.1 MiB in all"), "{deeper}");
    let deep = stdout(&paprsek(&[
        "check",
        "scenes/thesis/example.txt",
        "--depth",
        "13",
        "--cutoff",
        "0",
    ]));
    assert!(
        deep.contains("thesis schedule traces depths up to 12"),
        "{deep}"
    );
    let flat = stdout(&paprsek(&[
        "check",
        "scenes/thesis/example.txt",
        "--depth",
        "0",
    ]));
    assert!(
        flat.contains(
            "effects: shadows, specular; switched off: reflection, refraction; depth 0 traced"
        ),
        "{flat}"
    );
}

#[test]
fn check_prints_warnings_with_their_position() {
    let dir = scratch();
    let path = dir.path().join("flat.txt");
    let text = std::fs::read_to_string("scenes/thesis/example.txt")
        .unwrap()
        .replace(
            "30, -100, -150; 100, -100, -100; 30, 0, -150",
            "0, 0, 0; 1, 1, 1; 2, 2, 2",
        );
    std::fs::write(&path, text).unwrap();
    let run = paprsek(&["check", arg(&path)]);
    assert!(run.status.success());
    assert!(
        stderr(&run).contains(&format!("warning: {}:20:13:", path.display())),
        "{}",
        stderr(&run)
    );
    assert!(stderr(&run).contains("zero area"));
}

#[test]
fn check_of_a_bad_scene_exits_2() {
    let dir = scratch();
    let run = paprsek(&["check", arg(&bad_scene(dir.path()))]);
    assert_eq!(run.status.code(), Some(2));
}

#[test]
fn generate_writes_the_same_scene_to_a_file_and_to_stdout() {
    let dir = scratch();
    let file = dir.path().join("gen.txt");
    let args = [
        "scene",
        "generate",
        "--objects",
        "40",
        "--lights",
        "2",
        "--seed",
        "9",
    ];
    let to_file = paprsek(&[&args[..], &["-o", arg(&file)]].concat());
    assert!(to_file.status.success(), "{}", stderr(&to_file));
    let to_stdout = paprsek(&args);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), stdout(&to_stdout));
    // No negative zero: `right direction: 1, 0, 0`, not `1, -0, 0`.
    let text = stdout(&to_stdout);
    let negative_zero = text
        .split([',', ';', '\n', ':'])
        .map(str::trim)
        .any(|n| n == "-0");
    assert!(!negative_zero, "{text}");
    assert!(text.contains("right direction: 1, 0, 0"), "{text}");
    let check = paprsek(&["check", arg(&file)]);
    assert!(stdout(&check).contains("objects: 40"), "{}", stdout(&check));
    assert!(stdout(&check).contains("lights: 2"));
    let spheres = paprsek(&[
        "scene",
        "generate",
        "--objects",
        "30",
        "--spheres-only",
        "--lights",
        "3",
    ]);
    assert!(stdout(&spheres).contains("Number of objects: 30"));
    assert!(!stdout(&spheres).contains("<Triangle>"));
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    // Far more than a pipe holds, so the writer meets the closed pipe.
    let run = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' scene generate --objects 20000 | head -c 10 > /dev/null",
            env!("CARGO_BIN_EXE_paprsek")
        ))
        .output()
        .unwrap();
    assert!(run.status.success());
    assert_eq!(stderr(&run), "", "nothing on stderr, no panic");
}

#[test]
fn outputs_are_checked_before_the_work_and_named_as_given() {
    let dir = scratch();
    let not_a_folder = dir.path().join("file");
    std::fs::write(&not_a_folder, "x").unwrap();
    let a_folder = dir.path().join("folder.png");
    std::fs::create_dir(&a_folder).unwrap();
    for out in [
        dir.path().join("missing").join("folder").join("x.png"),
        not_a_folder.join("x.png"),
        a_folder.clone(),
    ] {
        let run = paprsek(&[
            "render",
            "scenes/thesis/test.txt",
            "--backend",
            "cpu",
            "-o",
            arg(&out),
        ]);
        let err = stderr(&run);
        assert_eq!(run.status.code(), Some(2), "{}: {err}", out.display());
        assert!(
            err.contains(&format!("cannot write {}", out.display())),
            "{err}"
        );
        assert!(
            !err.contains(".paprsek-"),
            "the temporary file is not the user's: {err}"
        );
        assert!(
            !stderr(&run).contains("render time"),
            "the render ran first: {}",
            stderr(&run)
        );
    }
    assert_only(dir.path(), &["file", "folder.png"]);
    // The same for profile's, bench's and generate's outputs.
    let missing = dir.path().join("missing").join("p.json");
    for args in [
        vec!["profile", "scenes/thesis/time.txt", "--json", arg(&missing)],
        vec!["bench", "thesis", "--quick", "--out", arg(&missing)],
        vec!["scene", "generate", "-o", arg(&missing)],
    ] {
        let run = paprsek(&args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
        assert!(stderr(&run).contains("does not exist"), "{}", stderr(&run));
    }
}

#[test]
fn gpu_options_with_the_cpu_backend_are_refused_not_ignored() {
    for extra in [["--device", "0"], ["--schedule", "thesis"]] {
        let run = paprsek(&[
            "render",
            "scenes/thesis/example.txt",
            "--backend",
            "cpu",
            extra[0],
            extra[1],
        ]);
        assert_eq!(run.status.code(), Some(2), "{extra:?}: {}", stderr(&run));
        assert!(
            stderr(&run).contains("do not apply to --backend cpu"),
            "{}",
            stderr(&run)
        );
    }
}

#[test]
fn a_scene_can_come_from_standard_input() {
    use std::io::Write;
    let dir = scratch();
    let out = dir.path().join("piped.png");
    let mut child = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args([
            "render",
            "-",
            "--backend",
            "cpu",
            "--width",
            "40",
            "--height",
            "30",
            "-o",
        ])
        .arg(&out)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let text = std::fs::read_to_string("scenes/thesis/example.txt").unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let run = child.wait_with_output().unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stderr(&run).contains("<stdin>: 40x30"), "{}", stderr(&run));
    assert!(out.exists());
    // Errors in it are located as <stdin>:line:column, exit 2.
    let mut child = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args(["check", "-"])
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.replace("radius: 50", "radius: fifty").as_bytes())
        .unwrap();
    let run = child.wait_with_output().unwrap();
    assert_eq!(run.status.code(), Some(2));
    assert!(stderr(&run).contains("<stdin>:"), "{}", stderr(&run));
}

/// Runs the binary under a pseudo-terminal (util-linux `script`), as a user at a
/// terminal would: stderr is a terminal, so progress is drawn.
fn at_a_terminal(args: &str) -> String {
    let run = Command::new("script")
        .args([
            "-qec",
            &format!("'{}' {args}", env!("CARGO_BIN_EXE_paprsek")),
            "/dev/null",
        ])
        .output()
        .expect("util-linux script runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stdout)
    );
    String::from_utf8_lossy(&run.stdout).into_owned()
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn long_work_shows_progress_at_a_terminal_and_nowhere_else() {
    let dir = scratch();
    let out = dir.path().join("p.png");
    let gpu = format!(
        "render scenes/thesis/time.txt --width 300 --height 300 --schedule thesis -o '{}'",
        out.display()
    );
    let shown = at_a_terminal(&gpu);
    assert!(
        shown.contains("94/94 launches") && shown.contains("left"),
        "{shown}"
    );
    // The device line comes before the work.
    let device = shown.find("backend: vulkan").unwrap();
    assert!(device < shown.find("launches,").unwrap(), "{shown}");
    let cpu = at_a_terminal(&format!(
        "render scenes/thesis/time.txt --backend cpu -o '{}'",
        out.display()
    ));
    assert!(cpu.contains("/700 rows") && cpu.contains("left"), "{cpu}");
    let quiet = at_a_terminal(&format!("{gpu} --quiet"));
    assert!(!quiet.contains("left"), "{quiet}");
    // Not at a terminal: no progress either.
    let args: Vec<String> = gpu
        .split_whitespace()
        .map(|a| a.trim_matches('\'').to_owned())
        .collect();
    let run = paprsek(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(!stderr(&run).contains("left"), "{}", stderr(&run));
}

#[test]
fn dash_writes_the_png_to_standard_output_and_the_messages_to_stderr() {
    let run = paprsek(&[
        "render",
        "scenes/thesis/example.txt",
        "--backend",
        "cpu",
        "--width",
        "40",
        "--height",
        "30",
        "-o",
        "-",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let png = image::load_from_memory_with_format(&run.stdout, image::ImageFormat::Png)
        .expect("standard output is one PNG");
    assert_eq!((png.width(), png.height()), (40, 30));
    assert!(stderr(&run).contains("backend: cpu"), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("a PNG to standard output"),
        "{}",
        stderr(&run)
    );
}

#[test]
fn export_writes_pov_ray_sdl_and_refuses_bad_input() {
    let dir = scratch();
    let file = dir.path().join("time.pov");
    let run = paprsek(&[
        "scene",
        "export",
        "--pov",
        "scenes/thesis/time.txt",
        "--depth",
        "2",
        "-o",
        arg(&file),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let pov = std::fs::read_to_string(&file).unwrap();
    assert!(
        pov.contains("max_trace_level 3 adc_bailout 0.00390625"),
        "{pov}"
    );
    assert_eq!(pov.matches("sphere {").count(), 37);
    assert_eq!(pov.matches("triangle {").count(), 74);
    // The same text on standard output.
    let out = paprsek(&[
        "scene",
        "export",
        "--pov",
        "scenes/thesis/time.txt",
        "--depth",
        "2",
    ]);
    assert_eq!(stdout(&out), pov);
    // Bad input: exit 2 and nothing written.
    let bad = bad_scene(dir.path());
    let target = dir.path().join("bad.pov");
    let run = paprsek(&["scene", "export", "--pov", arg(&bad), "-o", arg(&target)]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(stderr(&run).contains("bad.txt:"), "{}", stderr(&run));
    assert!(!target.exists());
    let run = paprsek(&["scene", "export", "scenes/thesis/time.txt"]);
    assert_eq!(run.status.code(), Some(2), "--pov is required");
}

#[test]
fn the_pov_export_warns_of_glass_triangles_that_povray_reflects_otherwise() {
    // The knot's glass sphere is never totally reflected: no warning.
    let run = paprsek(&["scene", "export", "--pov", "scenes/meshes/knot.txt"]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(!stderr(&run).contains("warning"), "{}", stderr(&run));
    // The knot made of the glass: its faces totally reflect light.
    let dir = scratch();
    let text = std::fs::read_to_string("scenes/meshes/knot.txt").unwrap();
    let glass = text.replace("  material: 2\n  group", "  material: 4\n  group");
    assert_ne!(glass, text);
    let scene = dir.path().join("knot.txt");
    std::fs::write(&scene, glass).unwrap();
    std::fs::copy("scenes/meshes/knot.obj", dir.path().join("knot.obj")).unwrap();
    let run = paprsek(&["scene", "export", "--pov", arg(&scene)]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("warning: POV-Ray sends all the light of a total internal")
            && stderr(&run).contains("triangles of material 4 the pictures differ"),
        "{}",
        stderr(&run)
    );
    assert!(!stdout(&run).contains("warning"), "the SDL stays clean");
    // At depth 1 no refracted ray is reflected again.
    let run = paprsek(&["scene", "export", "--pov", arg(&scene), "--depth", "1"]);
    assert!(!stderr(&run).contains("warning"), "{}", stderr(&run));
}

#[test]
fn a_cutoff_outside_zero_to_one_is_refused_before_any_work() {
    let dir = scratch();
    let out = dir.path().join("x.png");
    for args in [
        &[
            "render",
            "scenes/thesis/example.txt",
            "--cutoff",
            "2",
            "-o",
            arg(&out),
        ][..],
        &[
            "render",
            "scenes/thesis/example.txt",
            "--backend",
            "cpu",
            "--cutoff",
            "-0.5",
            "-o",
            arg(&out),
        ],
        &["check", "scenes/thesis/example.txt", "--cutoff", "NaN"],
        &[
            "scene",
            "export",
            "--pov",
            "scenes/thesis/example.txt",
            "--cutoff",
            "1.5",
        ],
    ] {
        let run = paprsek(args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
        assert!(stderr(&run).contains("cutoff"), "{}", stderr(&run));
    }
    assert!(!out.exists());
}

#[test]
fn the_cpu_reference_prints_its_rays_by_level_and_honours_the_cutoff() {
    let dir = scratch();
    let out = dir.path().join("t.exr");
    let counts = |cutoff: &str| {
        let run = paprsek(&[
            "render",
            "-v",
            "scenes/thesis/test.txt",
            "--backend",
            "cpu",
            "--width",
            "40",
            "--height",
            "35",
            "--cutoff",
            cutoff,
            "-o",
            arg(&out),
        ]);
        assert!(run.status.success(), "{}", stderr(&run));
        stderr(&run)
    };
    let all = counts("0");
    let cut = counts("0.5");
    assert!(
        all.contains("level  6: ") && all.contains("depth 6 traced of 6"),
        "{all}"
    );
    // The strongest weight is 0.85: 0.85^5 < 0.5 < 0.85^4, so depth 4 remains.
    assert!(cut.contains("depth 4 traced of 6"), "{cut}");
    assert!(
        cut.contains("level  1: ") && !cut.contains("level  5: "),
        "{cut}"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn float64_without_the_feature_fails_at_run_time_and_writes_nothing() {
    let dir = scratch();
    let out = dir.path().join("f64.png");
    let run = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args([
            "render",
            "scenes/thesis/example.txt",
            "--width",
            "16",
            "--precision",
            "f64",
        ])
        .args(["-o", arg(&out)])
        .env("PAPRSEK_VALIDATION", "1")
        .env("PAPRSEK_WITHHOLD", "float64")
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
    assert!(stderr(&run).contains("shaderFloat64"), "{}", stderr(&run));
    assert_only(dir.path(), &[]);
    // With the feature, the same command renders and says so.
    let run = paprsek(&[
        "render",
        "scenes/thesis/example.txt",
        "--width",
        "16",
        "--precision",
        "f64",
        "--spp",
        "4",
        "-o",
        arg(&out),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stderr(&run).contains(", f64;") && stderr(&run).contains("4 samples per pixel"));
}

#[test]
fn samples_and_precision_are_checked_before_any_work() {
    let dir = scratch();
    let out = dir.path().join("x.png");
    for args in [
        vec!["--spp", "0"],
        vec!["--spp", "5000"],
        vec!["--precision", "f16"],
        vec!["--backend", "cpu", "--precision", "f64"],
    ] {
        let mut all = vec!["render", "scenes/thesis/example.txt", "-o", arg(&out)];
        all.extend(args.iter().copied());
        let run = paprsek(&all);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
    }
    assert_only(dir.path(), &[]);
    // The CPU reference takes samples too.
    let run = paprsek(&[
        "render",
        "scenes/thesis/example.txt",
        "--backend",
        "cpu",
        "--width",
        "16",
        "--spp",
        "3",
        "-o",
        arg(&out),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("3 samples per pixel"),
        "{}",
        stderr(&run)
    );
}

#[test]
fn messages_go_to_stderr_as_much_as_quiet_and_verbose_ask() {
    let dir = scratch();
    let out = dir.path().join("e.png");
    let render = |extra: &[&str]| {
        let mut args = vec![
            "render",
            "scenes/thesis/example.txt",
            "--backend",
            "cpu",
            "--width",
            "40",
            "-o",
            arg(&out),
        ];
        args.extend(extra);
        let run = paprsek(&args);
        assert!(run.status.success(), "{extra:?}: {}", stderr(&run));
        // A render prints no data: stdout stays empty at every verbosity.
        assert_eq!(stdout(&run), "", "{extra:?}");
        stderr(&run)
    };
    let normal = render(&[]);
    assert!(normal.contains("backend: cpu"), "{normal}");
    assert!(normal.contains("40x30, depth 3"), "{normal}");
    assert!(!normal.contains("level  0:"), "{normal}");
    let quiet = render(&["-q"]);
    assert_eq!(quiet, "", "-q leaves errors and warnings only");
    let verbose = render(&["-v"]);
    for part in [
        "effects: ",
        "bvh: 3 objects, 1 node,",
        "rays: ",
        "level  0:",
    ] {
        assert!(verbose.contains(part), "{part:?} not in:\n{verbose}");
    }
    // Warnings stay with -q: an OBJ whose material file is missing.
    let obj = std::fs::read_to_string("scenes/meshes/knot.obj").unwrap();
    std::fs::write(
        dir.path().join("knot.obj"),
        format!("mtllib gone.mtl\n{obj}"),
    )
    .unwrap();
    std::fs::copy("scenes/meshes/knot.txt", dir.path().join("knot.txt")).unwrap();
    let run = paprsek(&["check", "-q", arg(&dir.path().join("knot.txt"))]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("warning: ") && stderr(&run).contains("gone.mtl"),
        "{}",
        stderr(&run)
    );
    // -q and -v together are refused.
    let run = paprsek(&["render", "scenes/thesis/example.txt", "-q", "-v"]);
    assert_eq!(run.status.code(), Some(2));
}

#[test]
fn a_reader_that_hangs_up_ends_the_data_not_the_work() {
    let dir = scratch();
    let out = dir.path().join("p.png");
    let json = dir.path().join("p.json");
    let bin = env!("CARGO_BIN_EXE_paprsek");
    // render prints nothing on stdout; profile's table is cut short by head, and its JSON
    // is written all the same.
    let script = format!(
        "set -o pipefail; '{bin}' render scenes/thesis/example.txt --backend cpu --width 40 \
         -o '{}' | head -1; echo render=$?; '{bin}' profile scenes/thesis/example.txt \
         --width 16 --repeat 1 --warmup 0 --json '{}' | head -1 > /dev/null; echo profile=$?",
        out.display(),
        json.display()
    );
    let run = Command::new("bash").args(["-c", &script]).output().unwrap();
    let said = stdout(&run);
    assert!(said.contains("render=0"), "{said}{}", stderr(&run));
    assert!(out.exists());
    if !cfg!(paprsek_no_gpu) {
        assert!(said.contains("profile=0"), "{said}{}", stderr(&run));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert!(v.is_object());
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn profile_json_dash_writes_json_to_stdout_and_the_table_to_stderr() {
    let run = paprsek(&[
        "profile",
        "scenes/thesis/example.txt",
        "--width",
        "16",
        "--repeat",
        "1",
        "--warmup",
        "0",
        "--json",
        "-",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("stdout is JSON");
    assert!(v.is_object());
    assert!(stderr(&run).contains("frame time"), "{}", stderr(&run));
    assert!(!Path::new("-").exists(), "no file named -");
    let both = paprsek(&[
        "profile",
        "scenes/thesis/example.txt",
        "--json",
        "-",
        "--trace",
        "-",
    ]);
    assert_eq!(both.status.code(), Some(2), "{}", stderr(&both));
}

#[test]
fn one_side_alone_keeps_the_aspect_in_every_command() {
    let dir = scratch();
    let out = dir.path().join("a.png");
    // example.txt has no Screen block: 800x600.
    for (args, size) in [
        (["--width", "320"], (320, 240)),
        (["--height", "60"], (80, 60)),
    ] {
        let mut all = vec![
            "render",
            "scenes/thesis/example.txt",
            "--backend",
            "cpu",
            "-o",
            arg(&out),
        ];
        all.extend(args);
        let run = paprsek(&all);
        assert!(run.status.success(), "{}", stderr(&run));
        let image = image::open(&out).unwrap();
        assert_eq!((image.width(), image.height()), size, "{args:?}");
        let check = paprsek(&["check", "scenes/thesis/example.txt", args[0], args[1]]);
        let text = stdout(&check);
        assert!(
            text.contains(&format!("{}x{}", size.0, size.1)),
            "check {args:?}: {text}"
        );
    }
}

#[test]
fn every_command_refuses_a_missing_output_folder_with_exit_2_before_the_work() {
    let dir = scratch();
    let missing = dir.path().join("missing").join("deeper");
    let file = missing.join("x.png");
    let json = missing.join("x.json");
    let folder = missing.join("out");
    let runs: Vec<Vec<&str>> = vec![
        vec!["render", "scenes/thesis/example.txt", "-o", arg(&file)],
        vec!["profile", "scenes/thesis/example.txt", "--json", arg(&json)],
        vec![
            "profile",
            "scenes/thesis/example.txt",
            "--trace",
            arg(&json),
        ],
        vec![
            "compare",
            "scenes/thesis/example.txt",
            "scenes/thesis/example.txt",
            "--diff",
            arg(&file),
        ],
        vec![
            "accuracy",
            "scenes/thesis/example.txt",
            "--quick",
            "-o",
            arg(&folder),
        ],
        vec!["bench", "thesis", "--quick", "--out", arg(&folder)],
        vec!["bench", "meshes", "--out", arg(&folder)],
        vec![
            "bench",
            "plot",
            "docs/bench/h100/measurements.csv",
            "--out",
            arg(&folder),
        ],
        vec!["scene", "generate", "-o", arg(&file)],
        vec![
            "scene",
            "export",
            "scenes/thesis/example.txt",
            "--pov",
            "-o",
            arg(&file),
        ],
        vec!["test", "tests/golden", "--json", arg(&json)],
        vec!["test", "tests/golden", "--junit", arg(&json)],
        vec!["test", "tests/golden", "--report", arg(&folder)],
        vec![
            "view",
            "scenes/thesis/example.txt",
            "--screenshot",
            arg(&file),
        ],
    ];
    for args in runs {
        let run = paprsek(&args);
        let said = stderr(&run);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {said}");
        assert!(said.contains("does not exist"), "{args:?}: {said}");
    }
    assert_only(dir.path(), &[]);
}

#[test]
fn the_camera_from_the_command_line_is_the_look_at_form() {
    let dir = scratch();
    let text = std::fs::read_to_string("scenes/thesis/example.txt").unwrap();
    let start = text.find("<Camera>").unwrap();
    let end = start + text[start..].find("<end>").unwrap();
    let look_at = format!(
        "{}<Camera>\n  position: 30, 40, 900\n  look at: 0, -20, -100\n  up: 0, 1, 0\n  field of view: 20\n{}",
        &text[..start],
        &text[end..]
    );
    let file = dir.path().join("look.txt");
    std::fs::write(&file, look_at).unwrap();
    let render = |scene: &Path, extra: &[&str], out: &str| {
        let out = dir.path().join(out);
        let mut args = vec![
            "render",
            arg(scene),
            "--backend",
            "cpu",
            "--width",
            "40",
            "-o",
            arg(&out),
        ];
        args.extend(extra);
        let run = paprsek(&args);
        assert!(run.status.success(), "{extra:?}: {}", stderr(&run));
        std::fs::read(out).unwrap()
    };
    let from_file = render(&file, &[], "file.pfm");
    let options = [
        "--position",
        "30,40,900",
        "--look-at",
        "0, -20, -100",
        "--up",
        "0,1,0",
        "--fov",
        "20",
    ];
    let from_options = render(
        Path::new("scenes/thesis/example.txt"),
        &options,
        "options.pfm",
    );
    assert_eq!(from_file, from_options, "the same camera, the same bits");
    let original = render(Path::new("scenes/thesis/example.txt"), &[], "original.pfm");
    assert_ne!(original, from_options);
    // Only the field of view: the camera stays where it was, looking the same way.
    let narrow = render(
        Path::new("scenes/thesis/example.txt"),
        &["--fov", "5"],
        "narrow.pfm",
    );
    assert_ne!(narrow, original);
    for (args, said) in [
        (
            vec!["--fov", "200"],
            "--fov: expected a horizontal field of view between 0 and 180",
        ),
        (
            vec!["--look-at", "0,0,1000"],
            "--look-at: expected a point other than",
        ),
        (
            vec!["--up", "0,0,-1"],
            "--up: expected a vector that is not along the view",
        ),
        (
            vec!["--position", "1,2"],
            "expected three numbers X,Y,Z, found 1,2",
        ),
    ] {
        let mut all = vec!["render", "scenes/thesis/example.txt", "-o", "x.png"];
        all.extend(&args);
        let run = paprsek(&all);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
        assert!(stderr(&run).contains(said), "{args:?}: {}", stderr(&run));
    }
    assert!(!Path::new("x.png").exists());
}
