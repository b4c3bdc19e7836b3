//! The `<Mesh>` block: OBJ files read, placed and shaded; the writer's round trip with the
//! files read; every mistake in the block or its OBJ named with file, line and column (and
//! the scene line), exit code 2; `scene generate --mesh`.

mod common;

use std::path::Path;

use glam::DVec3;

use common::{arg, paprsek, stderr};
use paprsek::scene::{parse_file, write_scene};
use paprsek::trace;

const HEADER: &str = "scene file version 1.0\nNumber of lights: 1\nNumber of objects: 0\n\
    Number of materials: 2\n\
    <Camera>\n position: 0, 0, 5\n look at: 0, 0, 0\n up: 0, 1, 0\n field of view: 40\n<end>\n\
    <Screen>\n width: 40\n height: 30\n depth: 2\n<end>\n\
    <Material>\n shininess: 10\n specular: 20\n reflection: 0\n refraction: 1\n transparency: 0\n<end>\n\
    <Material>\n shininess: 10\n specular: 20\n reflection: 0.5\n refraction: 1\n transparency: 0\n<end>\n\
    <Light>\n position: 3, 4, 5\n color: 1, 1, 1\n<end>\n";

/// A unit square in z = 0 split into two faces (one a quad's fan), in two groups.
const SQUARE: &str = "# a square\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn 0 0 1\n\
    g left\nf 1 2 3\ng right\nf 1/1/1 3//1 -1\n";

fn folder_with(obj: &str, mesh: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("square.obj"), obj).unwrap();
    std::fs::write(
        dir.path().join("scene.txt"),
        format!("{HEADER}<Mesh>\n{mesh}<end>\n"),
    )
    .unwrap();
    dir
}

const MESH: &str = " file: square.obj\n scale: 2, 1, 1\n rotation: 0, 0, 90\n\
    translation: 0, 0, -1\n color: 0.8, 0.2, 0.2\n material: 1\n\
    group: right; 0.1, 0.9, 0.1; 2\n";

#[test]
fn a_mesh_is_read_placed_and_given_its_groups_looks() {
    let dir = folder_with(SQUARE, MESH);
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(scene.meshes[0].triangles, 2);
    assert_eq!(scene.file_triangles().len(), 0);
    // Scaled 2 in x, turned 90 degrees about z, moved 1 back: (-1, -1, 0) -> (1, -2, -1).
    let a = scene.triangles[0].vertices[0];
    assert!((a - DVec3::new(1.0, -2.0, -1.0)).length() < 1e-12, "{a}");
    assert_eq!(scene.triangles[0].material, 0);
    assert_eq!(scene.triangles[1].material, 1);
    assert_eq!(scene.triangles[1].color, DVec3::new(0.1, 0.9, 0.1));
    // Seen from the camera at +z, the square faces it: the winding survives the transform.
    let n = scene.triangles[0].cross();
    assert!(n.z > 0.0, "{n}");
    let image = trace::render(&scene, &scene.settings());
    let lit = image.pixels.iter().filter(|p| p[0] > 0.0).count();
    assert!(lit > 100, "the mesh is seen: {lit} pixels");
}

#[test]
fn the_writer_round_trips_a_mesh_with_its_file_read() {
    let dir = folder_with(SQUARE, MESH);
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    let text = write_scene(&scene);
    assert!(
        text.contains("<Mesh>") && text.contains("group: right;"),
        "{text}"
    );
    assert!(
        !text.contains("<Triangle>"),
        "mesh triangles are not written out"
    );
    std::fs::write(dir.path().join("again.txt"), &text).unwrap();
    let again = parse_file(&dir.path().join("again.txt")).unwrap().scene;
    assert_eq!(again, scene);
    // A mirroring scale keeps the faces facing out.
    let mirrored = folder_with(SQUARE, &MESH.replace("scale: 2, 1, 1", "scale: -2, 1, 1"));
    let m = parse_file(&mirrored.path().join("scene.txt"))
        .unwrap()
        .scene;
    assert!(m.triangles[0].cross().z > 0.0);
}

#[test]
fn the_committed_knot_renders_the_same_with_and_without_the_tree() {
    let scene = parse_file(Path::new("scenes/meshes/knot.txt"))
        .unwrap()
        .scene;
    assert!(scene.triangles.len() > 4000, "{}", scene.triangles.len());
    let settings = paprsek::RenderSettings {
        width: 64,
        height: 48,
        depth: 3,
    };
    let run = |accel| {
        let r = trace::CpuReference {
            accel,
            ..Default::default()
        };
        trace::render_with(&scene, &settings, r, &|| {})
    };
    let (tree, _) = run(paprsek::bvh::Accel::Bvh);
    let (brute, _) = run(paprsek::bvh::Accel::None);
    assert_eq!(common::bits(&tree), common::bits(&brute));
}

/// The message of a failed parse of `mesh` over `obj`, with the folder's path removed.
fn error(obj: &str, mesh: &str) -> String {
    common::record_seed("obj", obj.as_bytes());
    let dir = folder_with(obj, mesh);
    let e = parse_file(&dir.path().join("scene.txt")).unwrap_err();
    e.to_string()
        .replace(&format!("{}/", dir.path().display()), "")
}

#[test]
fn mistakes_in_the_obj_name_its_line_and_the_scene_line() {
    let line = HEADER.lines().count() + 2;
    let e = error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", MESH);
    assert_eq!(
        e,
        format!(
            "square.obj:4:7: expected a vertex number from 1 to 3 (or -1 to -3) of the vertices \
             defined above, found `9`; in the mesh of scene.txt:{line}"
        )
    );
    let e = error("v 0 0 abc\n", MESH);
    assert!(
        e.starts_with("square.obj:1:7: expected a finite coordinate"),
        "{e}"
    );
    let e = error("v 0 0 0\nf 1 1\n", MESH);
    assert!(
        e.contains("square.obj:2:1:") && e.contains("at least 3 corners"),
        "{e}"
    );
    let e = error("v 0 0 0\n", MESH);
    assert!(
        e.contains(&format!("scene.txt:{line}:8:")) && e.contains("without faces"),
        "{e}"
    );
}

/// McGuire's Cornell box's habit: each box's `usemtl` before its faces, its `g` after them.
const USEMTL_THEN_G: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n\
    usemtl matte\nf 1 2 3\ng mirror_box\nusemtl mirror\nf 1 3 4\ng unused\n";

#[test]
fn a_look_selects_an_obj_material_before_a_group_and_says_when_it_selects_nothing() {
    let mesh =
        |looks: &str| format!(" file: square.obj\n color: 0.8, 0.2, 0.2\n material: 1\n{looks}");
    let dir = folder_with(USEMTL_THEN_G, &mesh(" group: mirror; 0.1, 0.9, 0.1; 2\n"));
    let parsed = parse_file(&dir.path().join("scene.txt")).unwrap();
    let t = &parsed.scene.triangles;
    assert_eq!((t[0].material, t[1].material), (0, 1));
    assert_eq!(t[1].color, DVec3::new(0.1, 0.9, 0.1));
    assert!(parsed.warnings.is_empty(), "{:?}", parsed.warnings);
    // The group that follows the matte faces names only the mirror's: a look for both the
    // group and the material gives the face the material's, and the group's look, left
    // with no face, is a warning at its line.
    let dir = folder_with(
        USEMTL_THEN_G,
        &mesh(" group: mirror; 0.1, 0.9, 0.1; 2\n group: mirror_box; 0, 0, 1; 1\n"),
    );
    let parsed = parse_file(&dir.path().join("scene.txt")).unwrap();
    assert_eq!(parsed.scene.triangles[1].color, DVec3::new(0.1, 0.9, 0.1));
    assert_eq!(parsed.warnings.len(), 1, "{:?}", parsed.warnings);
    let w = parsed.warnings[0].to_string();
    assert!(
        w.contains("`mirror_box`, which gives its look to no face"),
        "{w}"
    );
    // A group with no faces at all warns too; a name that is neither is an error that
    // lists both kinds.
    let dir = folder_with(USEMTL_THEN_G, &mesh(" group: unused; 0, 0, 1; 1\n"));
    let parsed = parse_file(&dir.path().join("scene.txt")).unwrap();
    assert_eq!(parsed.warnings.len(), 1);
    let e = error(USEMTL_THEN_G, &mesh(" group: glass; 0, 0, 1; 1\n"));
    assert!(
        e.contains("its groups: `mirror_box`, `unused`; its materials: `matte`, `mirror`"),
        "{e}"
    );
}

/// Two boxes' worth of faces with a material file, as exporters write them.
const WITH_MTL: &str = "mtllib looks.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n\
    usemtl mirror\nf 1 2 3\nusemtl glass\nf 1 3 4\nusemtl unknown\nf 4 3 2\n";
const LOOKS_MTL: &str = "newmtl mirror\nKd 0.9 0.1 0.1\nKs 0.7 0.7 0.7\nNs 90\nillum 3\n\
    newmtl glass\nKd 1 1 1\nNi 1.5\nd 0.2\nillum 7\n";

#[test]
fn an_objs_material_file_gives_its_faces_their_looks() {
    let mesh = " file: square.obj\n color: 0.8, 0.8, 0.8\n material: 1\n";
    let dir = folder_with(WITH_MTL, mesh);
    std::fs::write(dir.path().join("looks.mtl"), LOOKS_MTL).unwrap();
    let parsed = parse_file(&dir.path().join("scene.txt")).unwrap();
    let scene = &parsed.scene;
    // Two materials made, after the file's two, in the order the OBJ uses them.
    assert_eq!((scene.materials.len(), scene.meshes[0].materials), (4, 2));
    assert_eq!(scene.file_materials().len(), 2);
    let t = &scene.triangles;
    assert_eq!((t[0].material, t[1].material, t[2].material), (2, 3, 0));
    assert_eq!(t[0].color, DVec3::new(0.9, 0.1, 0.1));
    let (mirror, glass) = (&scene.materials[2], &scene.materials[3]);
    assert!((mirror.reflection - 0.7).abs() < 1e-12 && mirror.shininess == 90);
    assert!(glass.refraction == 1.5 && (glass.transparency - 0.8).abs() < 1e-12);
    // The material no file defines keeps the mesh's look, with a warning at its face.
    assert_eq!(parsed.warnings.len(), 1, "{:?}", parsed.warnings);
    let w = parsed.warnings[0].to_string();
    assert!(
        w.contains("square.obj:11:") && w.contains("`unknown`"),
        "{w}"
    );
    // The writer writes the file's own materials, and the scene reads back the same.
    let text = write_scene(scene);
    assert!(text.contains("Number of materials: 2"), "{text}");
    std::fs::write(dir.path().join("again.txt"), &text).unwrap();
    assert_eq!(
        &parse_file(&dir.path().join("again.txt")).unwrap().scene,
        scene
    );
    // A `group:` look naming the material comes before the file's.
    let dir = folder_with(WITH_MTL, &format!("{mesh} group: mirror; 0, 1, 0; 2\n"));
    std::fs::write(dir.path().join("looks.mtl"), LOOKS_MTL).unwrap();
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    assert_eq!(
        (scene.triangles[0].material, scene.triangles[0].color),
        (1, DVec3::Y)
    );
    assert_eq!(scene.meshes[0].materials, 1, "only the glass is made");
    // A material file that is not there is a warning; a mistake in one an error at its line.
    let dir = folder_with(WITH_MTL, mesh);
    let parsed = parse_file(&dir.path().join("scene.txt")).unwrap();
    assert!(
        parsed.warnings[0]
            .to_string()
            .contains("`mtllib looks.mtl`, which cannot be read"),
        "{:?}",
        parsed.warnings
    );
    std::fs::write(dir.path().join("looks.mtl"), "newmtl mirror\nNs many\n").unwrap();
    let e = parse_file(&dir.path().join("scene.txt"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("looks.mtl:2:4:") && e.contains("`many`"), "{e}");
    // And the reference renders the mirror red.
    let dir = folder_with(WITH_MTL, mesh);
    std::fs::write(dir.path().join("looks.mtl"), LOOKS_MTL).unwrap();
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    let image = trace::render(&scene, &scene.settings());
    assert!(image.pixels.iter().any(|p| p[0] > 2.0 * p[1] && p[0] > 0.2));
}

#[test]
fn obj_files_as_exporters_write_them_read_right_or_are_refused() {
    let reference = parse_file(&folder_with(SQUARE, MESH).path().join("scene.txt"))
        .unwrap()
        .scene;
    // A byte-order mark and old-Mac line ends change nothing.
    for variant in [format!("\u{feff}{SQUARE}"), SQUARE.replace('\n', "\r")] {
        let dir = folder_with(&variant, MESH);
        let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
        assert_eq!(scene.triangles, reference.triangles);
    }
    // A scene file with a byte-order mark reads as without it.
    let dir = folder_with(SQUARE, MESH);
    let text = std::fs::read_to_string(dir.path().join("scene.txt")).unwrap();
    std::fs::write(dir.path().join("bom.txt"), format!("\u{feff}{text}")).unwrap();
    assert_eq!(
        parse_file(&dir.path().join("bom.txt"))
            .unwrap()
            .scene
            .triangles,
        reference.triangles
    );
    // A concave face renders as its shape: the L's missing corner stays empty.
    let l = "v 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nv 0 0 0\nv 2 0 0\nf 1 2 3 4 5 6\n";
    let dir = folder_with(l, " file: square.obj\n color: 1, 1, 1\n material: 1\n");
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    let area: f64 = scene
        .triangles
        .iter()
        .map(|t| t.cross().length() / 2.0)
        .sum();
    assert_eq!((scene.triangles.len(), area), (4, 3.0));
    // A face whose edges cross is refused at its line.
    let bow = "v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nv 0.5 2 0\n\nf 1 2 3 4 5\n";
    let e = error(bow, " file: square.obj\n color: 1, 1, 1\n material: 1\n");
    assert!(
        e.starts_with("square.obj:7:1:") && e.contains("edges cross"),
        "{e}"
    );
}

#[test]
fn mistakes_in_the_block_name_their_place() {
    let line = HEADER.lines().count() + 2;
    let e = error(SQUARE, &MESH.replace("group: right", "group: middle"));
    assert!(
        e.contains(&format!("scene.txt:{}:", line + 6))
            && e.contains("its groups: `left`, `right`; it has no materials"),
        "{e}"
    );
    let e = error(SQUARE, &MESH.replace("square.obj", "missing.obj"));
    assert!(
        e.contains(&format!("scene.txt:{line}:8:")) && e.contains("cannot be read"),
        "{e}"
    );
    let e = error(SQUARE, &MESH.replace("scale: 2, 1, 1", "scale: 2, 0, 1"));
    assert!(e.contains("a non-zero scale"), "{e}");
    let e = error(SQUARE, &MESH.replace(" material: 1\n", ""));
    assert!(e.contains("property `material` in the mesh"), "{e}");
    let e = error(SQUARE, &MESH.replace("; 2\n", "; 7\n"));
    assert!(e.contains("a material number from 1 to 2"), "{e}");
    let e = error(SQUARE, &format!("{MESH} group: right; 1, 1, 1; 1\n"));
    assert!(e.contains("each group once per mesh"), "{e}");
}

#[test]
fn the_cli_exits_2_for_a_bad_obj_and_writes_nothing() {
    let dir = folder_with("v 0 0 0\nf 1 2 3\n", MESH);
    let out = dir.path().join("out.png");
    let run = paprsek(&[
        "render",
        arg(&dir.path().join("scene.txt")),
        "--backend",
        "cpu",
        "-o",
        arg(&out),
    ]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(stderr(&run).contains("square.obj:2:5:"), "{}", stderr(&run));
    assert!(!out.exists());
}

#[test]
fn scene_generate_writes_a_mesh_and_its_obj() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("terrain.txt");
    let run = paprsek(&[
        "scene",
        "generate",
        "--mesh",
        "terrain",
        "--triangles",
        "5000",
        "--width",
        "48",
        "--height",
        "36",
        "-o",
        arg(&scene_path),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(dir.path().join("terrain.obj").exists());
    let scene = parse_file(&scene_path).unwrap().scene;
    assert!(
        (4900..=5100).contains(&scene.triangles.len()),
        "{}",
        scene.triangles.len()
    );
    let image = trace::render(&scene, &scene.settings());
    assert!(image.pixels.iter().flatten().all(|v| v.is_finite()));
    // Without an output there is nowhere to put the OBJ.
    let run = paprsek(&["scene", "generate", "--mesh", "sphere"]);
    assert_eq!(run.status.code(), Some(2));
}

/// A scene whose triangles need more than one storage buffer is refused before any upload,
/// with the numbers; at float32 the same scene fits.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_scene_past_one_storage_buffer_is_refused_with_the_limit() {
    use paprsek::gpu::Precision;
    use paprsek::scene::procedural::{generate_mesh, mesh_scene, MeshShape};
    let mut gpu = common::renderer();
    let range = u64::from(gpu.device().max_storage_buffer_range);
    let float64 = gpu.device().features.float64;
    // f64 triangles take 160 bytes: this many overflow the range by a tenth.
    let triangles = range * 11 / 10 / 160;
    if !float64 || triangles > 4_000_000 {
        eprintln!("skipped: the device's range ({range} bytes) needs too big a scene");
        return;
    }
    let settings = paprsek::RenderSettings {
        width: 16,
        height: 12,
        depth: 0,
    };
    let mesh = generate_mesh(MeshShape::Terrain, triangles as u32).unwrap();
    let scene = mesh_scene(MeshShape::Terrain, &mesh, "terrain.obj", &settings).unwrap();
    gpu.options_mut().precision = Precision::F64;
    let e = gpu.prepare(&scene).err().expect("refused");
    let message = e.to_string();
    assert!(e.is_bad_input(), "{message}");
    assert!(
        message.contains("triangles")
            && message.contains(&format!("maxStorageBufferRange {range} bytes"))
            && message.contains("--precision f32"),
        "{message}"
    );
    gpu.options_mut().precision = Precision::F32;
    let (image, _) = gpu.render_profiled(&scene, &settings).unwrap();
    assert!(image.pixels.iter().flatten().all(|v| v.is_finite()));
}

/// `render` says how hits were found, with either backend: the tree's size and build time,
/// or brute force.
#[test]
fn render_reports_the_tree_or_brute_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("knot.png");
    for (accel, says) in [("bvh", "bvh: 4355 objects"), ("none", "accel: none")] {
        let run = paprsek(&[
            "render",
            "scenes/meshes/knot.txt",
            "--backend",
            "cpu",
            "--accel",
            accel,
            "--width",
            "32",
            "--height",
            "24",
            "-v",
            "-o",
            arg(&out),
        ]);
        assert!(run.status.success(), "{}", stderr(&run));
        let text = format!("{}{}", common::stdout(&run), stderr(&run));
        assert!(text.contains(says), "{accel}: {text}");
    }
}

/// A sloped triangle whose corners carry its own normal and two others.
const SLOPED: &str = "v 0 0 0\nv 1 0 0\nv 0 1 1\nvn 0 -1 1\nvn 1 0 0\nf 1//1 2/7/1 3//2\n";

/// [`MESH`] without its group look (the sloped triangle has no groups).
const SLOPED_MESH: &str = " file: square.obj\n scale: 2, 1, 1\n rotation: 0, 0, 90\n\
    translation: 0, 0, -1\n color: 0.8, 0.2, 0.2\n material: 1\n";

#[test]
fn a_smooth_mesh_carries_its_obj_normals_placed_by_the_transform() {
    // Flat by default: the normals are read and left aside.
    let dir = folder_with(SLOPED, SLOPED_MESH);
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    assert_eq!(scene.triangles[0].normals, None);
    let dir = folder_with(SLOPED, &format!("{SLOPED_MESH} normals: smooth\n"));
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    let t = scene.triangles[0];
    let [na, nb, nc] = t.normals.expect("smooth, with a normal at every corner");
    // The corner whose normal is the face's own keeps it across a scale of 2 in x and a
    // turn about z: the inverse transpose keeps it perpendicular to the placed face.
    let face = t.cross().normalize();
    assert!(
        (na - face).length() < 1e-12 && (nb - face).length() < 1e-12,
        "{na} {face}"
    );
    assert!((nc.length() - 1.0).abs() < 1e-12);
    // (1, 0, 0) scaled by 1/2 stays along x, then turns to +y.
    assert!((nc - DVec3::Y).length() < 1e-12, "{nc}");
    // The block writes back with its mode.
    assert!(write_scene(&scene).contains("  normals: smooth\n"));
    // Corners without a normal take their faces': on the flat square, its plane's.
    let dir = folder_with(SQUARE, &format!("{MESH} normals: smooth\n"));
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    for t in &scene.triangles {
        let face = t.cross().normalize();
        assert!(t
            .normals
            .unwrap()
            .iter()
            .all(|n| (*n - face).length() < 1e-12));
    }
}

#[test]
fn mistakes_in_normals_name_their_place() {
    let line = HEADER.lines().count() + 2;
    let e = error(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n",
        MESH,
    );
    assert_eq!(
        e,
        format!(
            "square.obj:5:8: expected a vertex normal number from 1 to 1 (or -1 to -1) of the \
             `vn` statements above, found `2//2`; in the mesh of scene.txt:{line}"
        )
    );
    let e = error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2 3\n", MESH);
    assert!(
        e.contains("square.obj:4:3:") && e.contains("none comes before"),
        "{e}"
    );
    let e = error("v 0 0 0\nvn 0 0\n", MESH);
    assert!(
        e.contains("square.obj:2:") && e.contains("a vertex normal `vn x y z`"),
        "{e}"
    );
    let dir = folder_with(SLOPED, &format!("{SLOPED_MESH} normals: soft\n"));
    let e = parse_file(&dir.path().join("scene.txt"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("scene.txt:{}:", line + 6))
            && e.contains("`smooth` (the OBJ's vertex normals) or `flat`")
            && e.contains("found `soft`"),
        "{e}"
    );
}

#[test]
fn normals_on_the_command_line_override_every_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = dir.path().join("ico.txt");
    let run = paprsek(&[
        "scene",
        "generate",
        "--mesh",
        "icosphere",
        "--triangles",
        "80",
        "--width",
        "48",
        "--height",
        "48",
        "-o",
        arg(&smooth),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let text = std::fs::read_to_string(&smooth).unwrap();
    assert!(text.contains("  normals: smooth\n"), "{text}");
    let flat = dir.path().join("flat.txt");
    std::fs::write(&flat, text.replace("  normals: smooth\n", "")).unwrap();
    let render = |scene: &Path, extra: &[&str], out: &str| {
        let out = dir.path().join(out);
        let mut args = vec![
            "render",
            arg(scene),
            "--backend",
            "cpu",
            "-q",
            "-o",
            arg(&out),
        ];
        args.extend_from_slice(extra);
        let run = paprsek(&args);
        assert!(run.status.success(), "{}", stderr(&run));
        std::fs::read(&out).unwrap()
    };
    let as_written = render(&smooth, &[], "smooth.pfm");
    let forced_flat = render(&smooth, &["--normals", "flat"], "forced-flat.pfm");
    let written_flat = render(&flat, &[], "flat.pfm");
    let forced_smooth = render(&flat, &["--normals", "smooth"], "forced-smooth.pfm");
    assert_eq!(forced_flat, written_flat);
    assert_eq!(forced_smooth, as_written);
    assert_ne!(as_written, written_flat);
    let run = paprsek(&["render", arg(&smooth), "--normals", "soft", "-o", "x.png"]);
    assert_eq!(run.status.code(), Some(2));
}

#[test]
fn a_smooth_mesh_without_normals_takes_them_from_its_faces_within_the_crease_angle() {
    // The 320-triangle icosphere written without its normals: the faces around each vertex
    // give it one within 2 degrees of the sphere's (1.35 at worst, where five faces meet).
    let mut mesh = paprsek::scene::procedural::generate_mesh(
        paprsek::scene::procedural::MeshShape::Icosphere,
        320,
    )
    .unwrap();
    mesh.normals.clear();
    let obj = mesh.to_obj("ico");
    assert!(
        !obj.contains("//") && !obj.contains("vn "),
        "{}",
        &obj[..200]
    );
    let plain = " file: square.obj\n color: 0.8, 0.2, 0.2\n material: 1\n normals: smooth\n";
    let dir = folder_with(&obj, plain);
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    let mut worst: f64 = 0.0;
    for t in &scene.triangles {
        let normals = t.normals.expect("every corner from the faces around it");
        for (v, n) in t.vertices.iter().zip(normals) {
            worst = worst.max(v.normalize().angle_between(n).to_degrees());
        }
    }
    assert!(worst < 2.0, "{worst} degrees");
    // A cube's faces meet at 90 degrees, beyond the default crease of 45: it stays faceted.
    let cube = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
        f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    let dir = folder_with(cube, plain);
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    for t in &scene.triangles {
        let face = t.cross().normalize();
        for n in t.normals.unwrap() {
            assert!((n - face).length() < 1e-12, "{n} {face}");
        }
    }
    // With a crease of 100 degrees its corners are rounded.
    let dir = folder_with(cube, &format!("{plain} crease: 100\n"));
    let scene = parse_file(&dir.path().join("scene.txt")).unwrap().scene;
    let corner = scene.triangles[0].normals.unwrap()[0];
    assert!(
        (corner - DVec3::splat(-1.0).normalize()).length() < 1e-12,
        "{corner}"
    );
    assert!(write_scene(&scene).contains("  crease: 100\n"));
    let dir = folder_with(cube, &format!("{plain} crease: 200\n"));
    let e = parse_file(&dir.path().join("scene.txt"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("a crease angle from 0 to 180 degrees"), "{e}");
}
