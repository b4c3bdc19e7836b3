//! `paprsek profile`: structure, not speed. Launch counts equal what the thesis schedule
//! must dispatch, totals add up to at most the frame, the scene is uploaded once, the JSON
//! has its documented fields, and the trace parses.

mod common;

use common::{arg, paprsek, stderr, stdout};
use paprsek::gpu::thesis::walk::{launches_per_tile, ThesisKernel};
use paprsek::profile::{aggregate, chrome_trace, median, PROFILE_VERSION};
use paprsek::scene::{parse_file, RenderSettings};

#[test]
fn median_of_odd_and_even_counts() {
    assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
    assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
    assert_eq!(median(vec![]), 0.0);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn profiles_count_every_launch_and_add_up() {
    let scene = parse_file("scenes/thesis/test.txt".as_ref()).unwrap().scene;
    let depth = 3;
    let settings = RenderSettings {
        width: 64,
        height: 56,
        depth,
    };
    // The thesis schedule without the cutoff walks the full tree of depth 3.
    let thesis = || {
        common::renderer()
            .with_schedule("thesis")
            .unwrap()
            .with_cutoff(0.0)
    };
    let mut gpu = thesis();
    // A small budget forces several tiles: counts are per tile times tiles.
    let mut tiled = thesis().with_stack_budget(64 * 1024);
    for renderer in [&mut gpu, &mut tiled] {
        let prepared = renderer.prepare(&scene).unwrap();
        let frames: Vec<_> = (0..3)
            .map(|_| renderer.render_prepared(&prepared, &settings).unwrap().1)
            .collect();
        let p = aggregate("test.txt", &settings, &frames, 0, prepared.upload_ms);
        assert_eq!(p.scene_upload_ms, prepared.upload_ms);
        let tiles = p.memory.tiles as usize;
        for k in &p.kernels {
            let kernel = ThesisKernel::from_name(k.name).unwrap();
            assert_eq!(
                k.launches,
                launches_per_tile(kernel, depth) as usize * tiles,
                "{}",
                k.name
            );
        }
        if renderer.device().has_timestamps() {
            assert!(p.timestamps, "a device with timestamps times every frame");
        }
        if p.timestamps {
            // Within each frame the serial launches fit in the frame. The medians of the
            // kernels need not add up to at most the median frame (a median of sums is not
            // a sum of medians), only to at most the longest frame.
            for f in &frames {
                let sum: f64 = f.dispatches.iter().map(|d| d.ms).sum();
                assert!(sum <= f.frame_ms.unwrap() * (1.0 + 1e-9), "{f:?}");
            }
            let longest = p.frame_max_ms.unwrap();
            assert!(p.kernels_ms.unwrap() <= longest * (1.0 + 1e-9), "{p:?}");
            let shares: f64 = p.kernels.iter().map(|k| k.share).sum();
            assert!(
                shares <= longest / p.frame_ms.unwrap() * (1.0 + 1e-9),
                "{shares}"
            );
        }
        assert_eq!(p.rays.primary, 64 * 56);
        assert_eq!(
            p.rays.total,
            p.rays.primary + p.rays.shadow + p.rays.reflected + p.rays.refracted
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_trace_has_one_slice_per_launch() {
    let scene = parse_file("scenes/thesis/house0.txt".as_ref())
        .unwrap()
        .scene;
    let (_, frame) = common::renderer()
        .with_schedule("thesis")
        .unwrap()
        .with_cutoff(0.0)
        .render_profiled(
            &scene,
            &RenderSettings {
                width: 40,
                height: 30,
                depth: 2,
            },
        )
        .unwrap();
    let trace: serde_json::Value = serde_json::from_str(&chrome_trace(&frame)).unwrap();
    let events = trace["traceEvents"].as_array().unwrap();
    let slices: Vec<_> = events
        .iter()
        .filter(|e| e["ph"] == "X" && e["cat"] == "kernel")
        .collect();
    assert_eq!(slices.len(), frame.dispatches.len());
    if frame.frame_ms.is_some() {
        assert_eq!(slices.len(), 1 + 7 + 7 + 3 + 3 + 1);
    }
    for s in &slices {
        assert!(s["name"].as_str().unwrap().contains("(depth "));
    }
    // Slices are in launch order and do not overlap: the schedule is serial.
    for pair in slices.windows(2) {
        let end = pair[0]["ts"].as_f64().unwrap() + pair[0]["dur"].as_f64().unwrap();
        assert!(pair[1]["ts"].as_f64().unwrap() >= end - 1e-6);
    }
}

/// The documented JSON fields (docs/profile.md), with their JSON types.
const FIELDS: [(&str, &str); 42] = [
    ("version", "integer"),
    ("scene", "string"),
    ("schedule", "string"),
    ("ray_counting", "boolean"),
    ("intersect", "string"),
    ("offset", "string"),
    ("precision", "string"),
    ("samples", "integer"),
    ("accel", "string"),
    ("scene_memory", "string"),
    ("kernel_shape", "string"),
    ("bvh", "object"),
    ("width", "integer"),
    ("height", "integer"),
    ("depth", "integer"),
    ("effective_depth", "integer"),
    ("cutoff", "number"),
    ("effects", "object"),
    ("device", "string"),
    ("driver", "string"),
    ("repeats", "integer"),
    ("warmup", "integer"),
    ("timestamps", "boolean"),
    ("kernels", "array"),
    ("frame_ms", "number"),
    ("frame_min_ms", "number"),
    ("frame_max_ms", "number"),
    ("levels", "array"),
    ("useful_share", "number"),
    ("rays_per_invocation", "number"),
    ("kernels_ms", "number"),
    ("scene_upload_ms", "number"),
    ("download_ms", "number"),
    ("host_ms", "number"),
    ("readback_bytes", "integer"),
    ("rays", "object"),
    ("rays_by_level", "array"),
    ("full_tree_rays", "number"),
    ("rays_saved_share", "number"),
    ("rays_per_second", "number"),
    ("regrown", "integer"),
    ("memory", "object"),
];

fn has_type(v: &serde_json::Value, kind: &str) -> bool {
    match kind {
        "integer" => v.is_u64(),
        "string" => v.is_string(),
        "boolean" => v.is_boolean(),
        "array" => v.is_array(),
        "object" => v.is_object(),
        "number" => v.is_number() || v.is_null(),
        _ => false,
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_cli_prints_the_table_and_writes_json_and_trace() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("p.json");
    let trace = dir.path().join("t.json");
    let run = paprsek(&[
        "profile",
        "scenes/thesis/time.txt",
        "--width",
        "48",
        "--height",
        "48",
        "--repeat",
        "3",
        "--warmup",
        "1",
        "--json",
        arg(&json),
        "--trace",
        arg(&trace),
        "--schedule",
        "thesis",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let table = stdout(&run);
    for part in [
        "device: ",
        "kernel ",
        "launches",
        "find_intersection",
        "final_color",
        "frame time",
        "scene upload",
        "once for all 4 frames",
        "depth level",
        "frames min..max",
        "useful work: ",
        "rays: ",
        "level  0: ",
        "rays saved: ",
        "traced to depth 4 of 4",
        "memory: ",
    ] {
        assert!(table.contains(part), "{part:?} not in:\n{table}");
    }
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    check_thesis_profile_json(&p);
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    assert!(t["traceEvents"].as_array().unwrap().len() > 31);
}

/// The JSON profile of `time.txt` at 48x48, depth 4, with the thesis schedule and three
/// measured frames: every documented field and no other, of its type, and the kernels,
/// levels and rays as the full tree of depth 4 makes them.
fn check_thesis_profile_json(p: &serde_json::Value) {
    let object = p.as_object().unwrap();
    assert_eq!(
        object.len(),
        FIELDS.len(),
        "no undocumented fields: {:?}",
        object.keys()
    );
    for (field, kind) in FIELDS {
        assert!(
            has_type(&p[field], kind),
            "{field} should be {kind}: {}",
            p[field]
        );
    }
    assert_eq!(p["version"], PROFILE_VERSION);
    assert_eq!(p["repeats"], 3);
    // Float RGB, 12 bytes a pixel.
    assert_eq!(p["readback_bytes"], 48 * 48 * 12);
    // time.txt's 111 objects fit uniform blocks, which a CPU device takes.
    let cpu = p["device"].as_str().is_some_and(|d| d.contains("llvmpipe"));
    assert_eq!(p["scene_memory"], if cpu { "uniform" } else { "storage" });
    assert_eq!(p["kernel_shape"], if cpu { "cpu" } else { "gpu" });
    let kernels = p["kernels"].as_array().unwrap();
    let names: Vec<_> = kernels
        .iter()
        .map(|k| k["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ThesisKernel::ALL.map(|k| k.name()));
    for k in kernels {
        assert!(k["launches"].is_u64());
        for field in [
            "total_ms",
            "total_min_ms",
            "total_max_ms",
            "share",
            "mean_ms",
            "min_ms",
            "max_ms",
        ] {
            assert!(k[field].is_number(), "{field}");
        }
    }
    // time.txt at depth 4: one level per depth, each with its find_intersection launches
    // (2^level of them), and every pixel an invocation of every launch; in the CPU shape,
    // below the root, whole workgroups where the node has a ray.
    let levels = p["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 5);
    let invocations = kernels
        .iter()
        .find(|k| k["name"] == "find_intersection")
        .unwrap()["invocations"]
        .as_u64()
        .unwrap();
    let traced = p["rays"]["primary"].as_u64().unwrap()
        + p["rays"]["reflected"].as_u64().unwrap()
        + p["rays"]["refracted"].as_u64().unwrap();
    if cpu {
        let below_root = invocations - 48 * 48;
        assert!(below_root % 64 == 0 && below_root > 0, "{invocations}");
        assert!(
            traced <= invocations && invocations < 31 * 48 * 48,
            "{invocations}"
        );
    } else {
        assert_eq!(invocations, 31 * 48 * 48);
    }
    let useful = p["useful_share"].as_f64().unwrap();
    assert!(
        (useful - traced as f64 / invocations as f64).abs() < 1e-12,
        "{useful}"
    );
    assert_eq!(p["rays_per_invocation"], p["useful_share"]);
    assert_eq!(p["schedule"], "thesis");
    assert_eq!(p["ray_counting"], true);
    // The levels' rays add up to the totals.
    let levels = p["rays_by_level"].as_array().unwrap();
    assert_eq!(levels.len(), 5);
    for field in ["primary", "shadow", "reflected", "refracted", "total"] {
        let sum: u64 = levels.iter().map(|l| l[field].as_u64().unwrap()).sum();
        assert_eq!(sum, p["rays"][field].as_u64().unwrap(), "{field}");
    }
    let full = 48.0 * 48.0 * 31.0 * 6.0;
    assert_eq!(p["full_tree_rays"].as_f64().unwrap(), full);
    let saved = p["rays_saved_share"].as_f64().unwrap();
    assert!(
        (saved - (1.0 - p["rays"]["total"].as_u64().unwrap() as f64 / full)).abs() < 1e-12,
        "{saved}"
    );
    assert_eq!(
        (&p["intersect"], &p["offset"]),
        (&"robust".into(), &"robust".into())
    );
    assert_eq!(k_launches(kernels, "find_intersection"), 31);
    for field in ["primary", "shadow", "reflected", "refracted", "total"] {
        assert!(p["rays"][field].is_u64());
    }
}

fn k_launches(kernels: &[serde_json::Value], name: &str) -> u64 {
    kernels.iter().find(|k| k["name"] == name).unwrap()["launches"]
        .as_u64()
        .unwrap()
}

#[test]
fn bad_profile_arguments_exit_2() {
    for args in [
        &["profile", "scenes/thesis/time.txt", "--repeat", "0"][..],
        &["profile", "missing.txt"],
        &[
            "profile",
            "scenes/thesis/time.txt",
            "--schedule",
            "nonesuch",
        ],
        &["render", "scenes/thesis/time.txt", "--schedule", "nonesuch"],
        &["bench", "thesis", "--quick", "--schedule", "nonesuch"],
    ] {
        let run = paprsek(args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_megakernel_reports_rays_per_invocation_not_a_share() {
    let run = paprsek(&[
        "profile",
        "scenes/thesis/example.txt",
        "--width",
        "32",
        "--repeat",
        "1",
        "--warmup",
        "0",
        "--schedule",
        "megakernel",
        "--json",
        "-",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let p: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert!(p["useful_share"].is_null(), "{}", p["useful_share"]);
    let traced = p["rays"]["primary"].as_u64().unwrap()
        + p["rays"]["reflected"].as_u64().unwrap()
        + p["rays"]["refracted"].as_u64().unwrap();
    // One invocation per pixel, each tracing its pixel's whole tree.
    let per = p["rays_per_invocation"].as_f64().unwrap();
    assert!((per - traced as f64 / (32.0 * 24.0)).abs() < 1e-12, "{per}");
    assert!(per > 1.0, "{per}");
    let table = stderr(&run);
    assert!(table.contains("rays per invocation: "), "{table}");
    assert!(!table.contains("useful work"), "{table}");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn png_frames_read_back_a_quarter_of_the_bytes() {
    let run = paprsek(&[
        "profile",
        "scenes/thesis/time.txt",
        "--width",
        "48",
        "--height",
        "48",
        "--repeat",
        "1",
        "--warmup",
        "0",
        "--png",
        "--json",
        "-",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let p: serde_json::Value = serde_json::from_str(&stdout(&run)).unwrap();
    assert_eq!(p["readback_bytes"], 48 * 48 * 3);
    assert!(p["frame_ms"].as_f64().is_some_and(|ms| ms > 0.0));
    assert!(stderr(&run).contains("of 0.01 MB"), "{}", stderr(&run));
}
