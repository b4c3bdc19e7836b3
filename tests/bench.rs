//! `paprsek bench thesis --quick`: the smoke test of the benchmark (it must finish in
//! under two minutes on lavapipe; here it takes seconds). Checks what is written, not speed.

mod common;

use common::{arg, paprsek, stderr};

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_quick_thesis_bench_writes_tables_csv_and_plots() {
    // From a folder with no scenes in it: the appendix scenes are built in.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args(["bench", "thesis", "--quick", "--out", "bench"])
        .current_dir(dir.path())
        .env("PAPRSEK_VALIDATION", "1")
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(!stderr(&run).contains("warning"), "{}", stderr(&run));

    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    for part in [
        "device: ",
        "Table 6.2 and Figure 6.1",
        "| 0 | 20 | 0.566 |",
        "Figure 6.3",
        "Table 6.3 and Figure 6.5",
        "| 0 | 20 | 6.00 | 0.95 |",
        "Figure 6.4",
        "Appendix A",
        "| time | 175x175 | 4 | 111 | 5 | 18.512 |",
        "quick series",
    ] {
        assert!(md.contains(part), "{part:?} not in results.md:\n{md}");
    }
    // A quick run's speed-ups say, in every column, that they are not the thesis's.
    assert_eq!(
        md.matches(" (not comparable: ours at 1/16 of the pixels) |")
            .count(),
        3,
        "{md}"
    );

    let csv = std::fs::read_to_string(out.join("measurements.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "series,scene,objects,lights,width,height,depth,backend,ms,thesis_s"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 26);
    for row in &rows {
        let ms: f64 = row.split(',').nth(8).unwrap().parse().unwrap();
        assert!(ms > 0.0 && ms.is_finite(), "{row}");
    }

    for figure in ["fig6_1", "fig6_3", "fig6_4", "fig6_5"] {
        let png = image::open(out.join(format!("{figure}.png"))).unwrap();
        assert_eq!((png.width(), png.height()), (900, 600));
        let svg = std::fs::read_to_string(out.join(format!("{figure}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("Figure 6."),
            "{figure}"
        );
    }
}

/// `bench plot` redraws a run's figures from its CSV alone: no device is needed.
#[test]
fn the_figures_are_redrawn_from_a_runs_csv() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from(paprsek::bench::csv::HEADER);
    csv.push('\n');
    for depth in 0..=1 {
        for (objects, ms) in [(20, 0.28), (111, 0.44)] {
            csv.push_str(&format!(
                "objects,\"generated\",{objects},1,700,700,{depth},gpu,{ms},\n\
                 lights,\"generated\",111,{objects},700,700,{depth},gpu,{ms},\n\
                 cpu-gpu-objects,\"generated\",{objects},3,700,700,{depth},cpu,{},\n\
                 cpu-gpu-objects,\"generated\",{objects},3,700,700,{depth},gpu,{ms},\n\
                 cpu-gpu-lights,\"generated\",50,{objects},700,700,3,gpu,{ms},\n",
                ms * 50.0
            ));
        }
    }
    let path = dir.path().join("measurements.csv");
    std::fs::write(&path, &csv).unwrap();
    let run = paprsek(&["bench", "plot", arg(&path)]);
    assert!(run.status.success(), "{}", stderr(&run));
    for figure in ["fig6_1", "fig6_3", "fig6_4", "fig6_5"] {
        let png = image::open(dir.path().join(format!("{figure}.png"))).unwrap();
        assert_eq!((png.width(), png.height()), (900, 600));
    }

    // A damaged file is bad input: where and what, exit code 2, and no figures for it.
    let out = dir.path().join("from-bad");
    std::fs::write(&path, csv.replace("cpu-gpu-lights", "cpu-gpu-light")).unwrap();
    let run = paprsek(&["bench", "plot", "--out", arg(&out), arg(&path)]);
    assert_eq!(run.status.code(), Some(2));
    let message = stderr(&run);
    assert!(
        message.contains("measurements.csv:6:1: expected a series name, found `cpu-gpu-light`"),
        "{message}"
    );
    assert!(!out.exists());
}
