//! Nothing crashes, hangs or loses work, whatever comes in (docs/testing.md, "What is
//! guaranteed"): the fuzzers' property on the seed corpus and on every past finding; every
//! failure while rendering provoked (a lost device, no memory, a timeout, a frame too large
//! for its tiles) and answered with its message, exit code 1 (2 for a request that cannot
//! fit) and no output; outputs that cannot be written (a missing, a read-only and a full
//! folder) leaving any existing file as it was.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{arg, stderr};
use paprsek::scene::robustness::{check_obj_bytes, check_scene_bytes};

/// Every file under `dir`, recursively, in a stable order.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for entry in entries {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(files_under(&path));
        } else {
            out.push(path);
        }
    }
    out.sort();
    out
}

#[test]
fn every_committed_scene_and_obj_and_every_past_finding_keep_the_fuzzers_property() {
    let (mut scenes, mut objs) = (0, 0);
    for path in files_under(Path::new("scenes")) {
        let bytes = std::fs::read(&path).unwrap();
        match path.extension().and_then(|e| e.to_str()) {
            Some("txt") => {
                check_scene_bytes(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                scenes += 1;
            }
            Some("obj") => {
                check_obj_bytes(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                objs += 1;
            }
            _ => {}
        }
    }
    assert!(scenes >= 20 && objs >= 1, "{scenes} scenes, {objs} OBJs");
    // The fuzzers' past findings, once fixed (fuzz/regressions/README.md).
    for (target, check) in [
        (
            "scene",
            check_scene_bytes as fn(&[u8]) -> Result<(), String>,
        ),
        ("obj", check_obj_bytes),
    ] {
        for path in files_under(&Path::new("fuzz/regressions").join(target)) {
            let bytes = std::fs::read(&path).unwrap();
            check(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }
}

#[test]
fn the_property_holds_at_the_edges_of_the_input() {
    // Errors must point inside the input: a cut-off file, bytes that are not UTF-8.
    check_scene_bytes(b"scene file version 1.0\nNumber of lights: 1\n").unwrap();
    check_scene_bytes(b"\xff\xfe").unwrap();
    check_scene_bytes(b"").unwrap();
    check_obj_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    check_obj_bytes(b"v 0 0 0\nf 1 2 9\n").unwrap();
    check_obj_bytes(b"v 1e300 0 0\n").unwrap();
    // The mesh scene's transform doubles x: a vertex at the format's limit lands outside
    // it, and that is an error at the scene's mesh, not a triangle out of range.
    check_obj_bytes(b"v 1e30 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n").unwrap();
}

/// A scratch folder for a command's output.
fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("paprsek-robust-")
        .tempdir()
        .unwrap()
}

/// `paprsek` with the validation layer on and `env` set.
fn paprsek_with(env: &[(&str, &str)], args: &[&str]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_paprsek"));
    command.args(args).env("PAPRSEK_VALIDATION", "1");
    for (name, value) in env {
        command.env(name, value);
    }
    command.output().expect("the paprsek binary runs")
}

/// The names in `dir` (temporary files included), sorted.
fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// What every failure while rendering must do: exit `code`, say `says`, and leave the
/// output that was there before exactly as it was, with nothing beside it.
fn assert_failed_cleanly(run: &Output, code: i32, says: &[&str], dir: &Path, before: &[u8]) {
    let message = stderr(run);
    assert_eq!(run.status.code(), Some(code), "{message}");
    for words in says {
        assert!(
            message.contains(words),
            "`{words}` missing from:\n{message}"
        );
    }
    assert!(!message.contains("panicked"), "{message}");
    assert_eq!(std::fs::read(dir.join("out.png")).unwrap(), before);
    assert_eq!(names_in(dir), ["out.png"], "{message}");
}

/// A folder holding an earlier output, `out.png`, and its bytes.
fn folder_with_an_old_output() -> (tempfile::TempDir, Vec<u8>) {
    let dir = scratch();
    let old = b"an earlier render, to be kept".to_vec();
    std::fs::write(dir.path().join("out.png"), &old).unwrap();
    (dir, old)
}

/// `render` of the thesis's example scene to `out.png` in `dir`, at 48 x 32 unless `extra`
/// names a size, with `extra`.
fn run_render(env: &[(&str, &str)], dir: &Path, extra: &[&str]) -> Output {
    let out = dir.join("out.png");
    let mut args = vec!["render", "scenes/thesis/example.txt", "-o", arg(&out)];
    if !extra.contains(&"--width") {
        args.extend(["--width", "48", "--height", "32"]);
    }
    args.extend(extra);
    paprsek_with(env, &args)
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_lost_device_is_reported_with_what_to_try() {
    let (dir, old) = folder_with_an_old_output();
    let run = run_render(&[("PAPRSEK_FAULT", "device-lost")], dir.path(), &[]);
    assert_failed_cleanly(
        &run,
        1,
        &[
            "the GPU device was lost",
            "nothing unfinished was written",
            "--device",
        ],
        dir.path(),
        &old,
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn running_out_of_device_or_host_memory_is_reported_with_what_to_try() {
    for (fault, says) in [
        ("out-of-device-memory", "out of device memory"),
        ("out-of-host-memory", "out of host memory"),
    ] {
        let (dir, old) = folder_with_an_old_output();
        let run = run_render(&[("PAPRSEK_FAULT", fault)], dir.path(), &[]);
        assert_failed_cleanly(
            &run,
            1,
            &[says, "--tile-budget", "another device"],
            dir.path(),
            &old,
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_tiny_memory_budget_makes_small_tiles_and_then_runs_out() {
    // 64 KiB: the frame's bytes (48 x 32 pixels, 4.5 KiB) and the scene fit, and the
    // wavefront's queues are planned in half of it, 24 tiles of 64 pixels: the image is
    // the same as without the budget.
    let plenty = scratch();
    let run = run_render(&[], plenty.path(), &["--schedule", "wavefront"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let tight = scratch();
    let run = run_render(
        &[("PAPRSEK_MEMORY_BUDGET", "65536")],
        tight.path(),
        &["--schedule", "wavefront", "-v"],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let said = format!("{}{}", common::stdout(&run), stderr(&run));
    assert!(said.contains("24 tiles of up to 64 pixels"), "{said}");
    assert_eq!(
        std::fs::read(plenty.path().join("out.png")).unwrap(),
        std::fs::read(tight.path().join("out.png")).unwrap()
    );
    // 16 KiB: not even the megakernel's tile and the PNG's bytes (4.5 KiB, quantized on the
    // GPU) fit; a runtime failure, nothing written.
    let (dir, old) = folder_with_an_old_output();
    let run = run_render(
        &[("PAPRSEK_MEMORY_BUDGET", "16384")],
        dir.path(),
        &["--schedule", "megakernel"],
    );
    assert_failed_cleanly(
        &run,
        1,
        &["out of", "memory", "8-bit frame"],
        dir.path(),
        &old,
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_huge_frame_is_refused_or_runs_out_of_memory_cleanly() {
    // Past the format's limits: bad input, before any work.
    let (dir, old) = folder_with_an_old_output();
    let run = run_render(&[], dir.path(), &["--width", "16384", "--height", "16384"]);
    assert_failed_cleanly(
        &run,
        2,
        &["16384x16384", "at most 67108864"],
        dir.path(),
        &old,
    );
    // The largest legal frame (2^26 pixels, an 805 MB readback) on a device of 256 MiB.
    let (dir, old) = folder_with_an_old_output();
    let run = run_render(
        &[("PAPRSEK_MEMORY_BUDGET", "268435456")],
        dir.path(),
        &["--width", "16384", "--height", "4096"],
    );
    assert_failed_cleanly(
        &run,
        1,
        &["out of", "memory", "a smaller frame"],
        dir.path(),
        &old,
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_frame_whose_smallest_tile_cannot_fit_is_refused_up_front_with_the_numbers() {
    for schedule in ["megakernel", "wavefront", "thesis"] {
        let (dir, old) = folder_with_an_old_output();
        let run = run_render(
            &[],
            dir.path(),
            &["--schedule", schedule, "--tile-budget", "0.0001"],
        );
        assert_failed_cleanly(
            &run,
            2,
            &[
                "one pixel's",
                "bytes",
                "the smallest tile (",
                "memory budget of 104 bytes",
            ],
            dir.path(),
            &old,
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_submission_past_its_limit_is_abandoned_and_reported() {
    // A limit no real frame meets: the wait gives up on the first submission.
    let (dir, old) = folder_with_an_old_output();
    let run = run_render(
        &[("PAPRSEK_SUBMISSION_LIMIT", "0.000001")],
        dir.path(),
        &["--width", "400", "--height", "300", "--depth", "6"],
    );
    assert_failed_cleanly(
        &run,
        1,
        &[
            "did not finish one submission",
            "PAPRSEK_SUBMISSION_LIMIT",
            "nothing unfinished was written",
        ],
        dir.path(),
        &old,
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn timeout_stops_render_profile_bench_and_accuracy_with_exit_1() {
    // render: a frame that takes over 15 s on lavapipe (16 samples a pixel; one sample
    // alone, with the pipelines cached, ends in about 1.5 s, too near the limit), stopped at
    // 1 s (by the GPU's wait, or by the watchdog while a pipeline compiles or a long
    // dispatch runs); the old output stays.
    let (dir, old) = folder_with_an_old_output();
    let run = run_render(
        &[],
        dir.path(),
        &[
            "--width",
            "1600",
            "--height",
            "1200",
            "--depth",
            "8",
            "--spp",
            "16",
            "--timeout",
            "1",
        ],
    );
    assert_failed_cleanly(
        &run,
        1,
        &["--timeout", "nothing unfinished was written"],
        dir.path(),
        &old,
    );
    // render on the CPU: the rows stop at the deadline.
    let (dir, old) = folder_with_an_old_output();
    let run = run_render(
        &[],
        dir.path(),
        &[
            "--backend",
            "cpu",
            "--width",
            "4000",
            "--height",
            "3000",
            "--depth",
            "10",
            "--timeout",
            "0.5",
        ],
    );
    assert_failed_cleanly(
        &run,
        1,
        &["rendering on the CPU", "--timeout"],
        dir.path(),
        &old,
    );

    // profile, bench and accuracy: far more frames than fit in the limit.
    let out = scratch();
    let json = out.path().join("profile.json");
    let bench = out.path().join("bench");
    let accuracy = out.path().join("accuracy");
    let runs: [Vec<&str>; 3] = [
        vec![
            "profile",
            "scenes/thesis/example.txt",
            "--width",
            "64",
            "--height",
            "48",
            "--repeat",
            "10000",
            "--json",
            arg(&json),
            "--timeout",
            "2",
        ],
        vec![
            "bench",
            "thesis",
            "--quick",
            "--repeat",
            "50",
            "--out",
            arg(&bench),
            "--timeout",
            "2",
        ],
        // The full grid, not --quick: the quick one now ends in about 2 s on lavapipe.
        vec![
            "accuracy",
            "scenes/thesis/example.txt",
            "--no-cache",
            "-o",
            arg(&accuracy),
            "--timeout",
            "2",
        ],
    ];
    for args in runs {
        let run = paprsek_with(&[], &args);
        let message = stderr(&run);
        assert_eq!(run.status.code(), Some(1), "{args:?}: {message}");
        assert!(message.contains("--timeout"), "{args:?}: {message}");
        assert!(!message.contains("panicked"), "{message}");
    }
    assert!(!json.exists());
    for folder in [&bench, &accuracy] {
        let written = files_under(folder);
        assert!(written.is_empty(), "{written:?}");
    }
}

#[test]
fn timeout_takes_a_positive_number_of_seconds() {
    for bad in ["0", "-1", "soon", "nan"] {
        let dir = scratch();
        let run = run_render(&[], dir.path(), &["--timeout", bad]);
        assert_eq!(run.status.code(), Some(2), "{bad}: {}", stderr(&run));
        assert!(names_in(dir.path()).is_empty());
    }
}

/// What a run in a small tmpfs left: the run itself, and afterwards the names in the
/// tmpfs and the bytes of the earlier output there.
struct TmpfsRun {
    run: Output,
    names: Vec<String>,
    old: Vec<u8>,
}

/// The earlier output every tmpfs run starts with.
const OLD_OUTPUT: &[u8] = b"an earlier render, to be kept";

/// Runs `paprsek args(disk)` with `disk` a fresh tmpfs of `size` bytes that holds
/// `old_name` (with [`OLD_OUTPUT`]) and is remounted read-only first when `read_only`.
/// It all happens in a user and mount namespace of its own (`unshare`), so no root and no
/// mount rights are needed, and nothing outlives the run.
fn in_tmpfs(
    size: u64,
    read_only: bool,
    old_name: &str,
    args: impl Fn(&Path) -> Vec<String>,
) -> TmpfsRun {
    const SCRIPT: &str = r#"set -e
mount -t tmpfs -o "size=$SIZE,mode=0755" tmpfs "$DISK"
printf '%s' "$OLD" > "$DISK/$OLD_NAME"
if [ "$READ_ONLY" = 1 ]; then mount -o remount,bind,ro "$DISK"; fi
set +e
"$@"
code=$?
ls -A "$DISK" > "$RESULTS/names"
cp "$DISK/$OLD_NAME" "$RESULTS/old"
exit $code"#;
    let disk = scratch();
    let results = scratch();
    let run = Command::new("unshare")
        .args([
            "--user",
            "--map-root-user",
            "--mount",
            "sh",
            "-c",
            SCRIPT,
            "sh",
        ])
        .arg(env!("CARGO_BIN_EXE_paprsek"))
        .args(args(disk.path()))
        .env("PAPRSEK_VALIDATION", "1")
        .env("SIZE", size.to_string())
        .env("DISK", disk.path())
        .env("RESULTS", results.path())
        .env("OLD", std::str::from_utf8(OLD_OUTPUT).unwrap())
        .env("OLD_NAME", old_name)
        .env("READ_ONLY", if read_only { "1" } else { "0" })
        .output()
        .expect("unshare runs");
    let names = std::fs::read_to_string(results.path().join("names")).unwrap_or_else(|_| {
        panic!(
            "mounting a tmpfs in a namespace of its own failed (unshare from util-linux, with \
             user namespaces enabled, is needed): {}",
            stderr(&run)
        )
    });
    TmpfsRun {
        names: names.lines().map(str::to_owned).collect(),
        old: std::fs::read(results.path().join("old")).unwrap(),
        run,
    }
}

#[test]
fn a_full_disk_leaves_the_old_output_and_no_temporary_file() {
    // 64 KiB, and a PFM of 160 x 120 pixels is 230 KB: the write runs out of space.
    let t = in_tmpfs(64 * 1024, false, "out.pfm", |disk| {
        let out = disk.join("out.pfm");
        [
            "render",
            "scenes/thesis/example.txt",
            "--backend",
            "cpu",
            "--width",
            "160",
            "--height",
            "120",
            "-o",
            arg(&out),
        ]
        .map(str::to_owned)
        .to_vec()
    });
    let message = stderr(&t.run);
    assert_eq!(t.run.status.code(), Some(1), "{message}");
    assert!(message.contains("cannot write"), "{message}");
    assert_eq!(t.old, OLD_OUTPUT);
    assert_eq!(t.names, ["out.pfm"]);
}

#[test]
fn a_read_only_or_missing_folder_is_refused_before_the_work() {
    for target in ["out.png", "missing/out.png"] {
        let t = in_tmpfs(1 << 20, true, "out.png", |disk| {
            let out = disk.join(target);
            [
                "render",
                "scenes/thesis/example.txt",
                "--width",
                "16",
                "--height",
                "12",
                "-o",
                arg(&out),
            ]
            .map(str::to_owned)
            .to_vec()
        });
        let message = stderr(&t.run);
        // Bad input, found before the work.
        assert_eq!(t.run.status.code(), Some(2), "{message}");
        assert!(message.contains("cannot write"), "{message}");
        // Refused before rendering: nothing about the render was printed.
        assert!(
            !message.contains("wrote") && !message.contains("backend:"),
            "{message}"
        );
        assert_eq!(t.old, OLD_OUTPUT);
        assert_eq!(t.names, ["out.png"]);
    }
}
