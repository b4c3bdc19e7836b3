//! `parse(write(scene)) == scene` for generated scenes, and the writer's output is stable.

use glam::DVec3;
use proptest::prelude::*;

use paprsek::scene::{
    parse_str, write_scene, Camera, GroupLook, Light, Material, Mesh, Normals, Scene, Screen,
    Sphere, Triangle,
};

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e30..=1e30f64,
        -1.0..=1.0f64,
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        Just(1e-300),
    ]
}

fn vector() -> impl Strategy<Value = DVec3> {
    (number(), number(), number()).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn unit_color() -> impl Strategy<Value = DVec3> {
    (0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn camera() -> impl Strategy<Value = Camera> {
    (
        vector(),
        0.0..std::f64::consts::TAU,
        1e-3..1e3f64,
        1e-6..1e6f64,
    )
        .prop_map(|(position, angle, scale, zoom)| {
            let direction = DVec3::new(angle.cos(), 0.0, angle.sin());
            let up = DVec3::Y;
            Camera {
                position,
                direction: direction * scale,
                up: up * 2.0,
                right: direction.cross(up),
                zoom,
            }
        })
}

fn material() -> impl Strategy<Value = Material> {
    (
        0..=100_000u32,
        0..=100u32,
        0.0..=1.0f64,
        1e-3..10.0f64,
        0.0..=1.0f64,
    )
        .prop_map(
            |(shininess, specular, reflection, refraction, transparency)| Material {
                shininess,
                specular,
                reflection,
                refraction,
                transparency,
            },
        )
}

prop_compose! {
    fn scene()(materials in prop::collection::vec(material(), 1..4))(
        camera in camera(),
        screen in prop::option::of((1..=4096u32, 1..=4096u32, 0..=64u32)),
        lights in prop::collection::vec((vector(), (0.0..1e3f64, 0.0..1e3f64, 0.0..1e3f64)), 0..4),
        spheres in prop::collection::vec((vector(), 1e-300..1e30f64, unit_color(), 0..materials.len()), 0..4),
        triangles in prop::collection::vec((vector(), vector(), vector(), unit_color(), 0..materials.len()), 0..4),
        meshes in prop::collection::vec((
            "[a-zA-Z0-9_./ -]{0,12}[a-zA-Z0-9_.]", vector(), vector(), vector(), unit_color(), 0..materials.len(),
            prop::collection::vec(("[a-zA-Z0-9_-]{1,8}", unit_color(), 0..materials.len()), 0..3),
            any::<bool>(),
        ), 0..3),
        materials in Just(materials),
    ) -> Scene {
        Scene {
            camera,
            screen: screen.map(|(width, height, depth)| Screen { width, height, depth }),
            lights: lights.into_iter().map(|(position, (r, g, b))| Light { position, color: DVec3::new(r, g, b) }).collect(),
            spheres: spheres.into_iter().map(|(center, radius, color, material)| Sphere { center, radius, color, material }).collect(),
            triangles: triangles.into_iter().map(|(a, b, c, color, material)| Triangle { vertices: [a, b, c], color, material, normals: None }).collect(),
            materials,
            meshes: meshes.into_iter().map(|(file, scale, rotation, translation, color, material, groups, smooth)| {
                // Each group once per mesh; a scale never 0 on an axis.
                let mut looks: Vec<GroupLook> = Vec::new();
                for (name, color, material) in groups {
                    if !looks.iter().any(|l| l.name == name) {
                        looks.push(GroupLook { name, color, material });
                    }
                }
                let scale = DVec3::select(scale.cmpeq(DVec3::ZERO), DVec3::ONE, scale);
                Mesh { file: file.trim().to_owned(), scale, rotation, translation, color, material, groups: looks, triangles: 0, materials: 0, normals: if smooth { Normals::Smooth } else { Normals::Flat }, crease: if smooth { 30.0 } else { paprsek::scene::DEFAULT_CREASE_DEGREES } }
            }).collect(),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn parse_of_write_is_identity(scene in scene()) {
        let text = write_scene(&scene);
        let parsed = parse_str(&text, "generated.txt").map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&parsed.scene, &scene);
        // Writing again gives the same text.
        prop_assert_eq!(write_scene(&parsed.scene), text);
    }
}

#[test]
fn every_committed_scene_round_trips() {
    for entry in walk("scenes") {
        let text = std::fs::read_to_string(&entry).unwrap();
        let scene = parse_str(&text, &entry).unwrap().scene;
        let again = parse_str(&write_scene(&scene), &entry).unwrap().scene;
        assert_eq!(again, scene, "{entry}");
    }
}

fn walk(dir: &str) -> Vec<String> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(walk(path.to_str().unwrap()));
        } else if path.extension().is_some_and(|e| e == "txt") {
            out.push(path.to_str().unwrap().to_owned());
        }
    }
    out.sort();
    out
}

/// Pieces of the format, shuffled into near-miss files: the parser must answer every one
/// with a scene or an error, never a panic.
fn fragment() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "scene file version 1.0\n",
        "Number of lights: 1\n",
        "Number of objects: 1\n",
        "Number of materials: 1\n",
        "Number of objects: 99999999999999999999\n",
        "<Camera>\n",
        "<Sphere>\n",
        "<Triangle>\n",
        "<Light>\n",
        "<Material>\n",
        "<Screen>\n",
        "<Mesh>\n",
        "file: a.obj\n",
        "group: g; 1, 1, 1; 1\n",
        "group: ; 1, 1\n",
        "scale: 0, 1, 1\n",
        "rotation: 0, 90, 0\n",
        "<next>\n",
        "<end>\n",
        "<",
        ">",
        "position: 0, 0, 10\n",
        "direction: 0, 0, -1\n",
        "up direction: 0, 1, 0\n",
        "right direction: 1, 0, 0\n",
        "zoom: 100\n",
        "radius: 1\n",
        "radius: -1\n",
        "color: 0.5, 0.5, 0.5\n",
        "material: 1\n",
        "material: 0\n",
        "vertices: 0, 0, 0; 1, 0, 0; 0, 1, 0\n",
        "vertices: 1; 2\n",
        "shininess: 10\n",
        "specular: 50\n",
        "reflection: 0.5\n",
        "refraction: 1.5\n",
        "transparency: 0\n",
        "width: 8\n",
        "height: 8\n",
        "depth: 2\n",
        "nan",
        "1e999",
        ",",
        ";",
        ":",
        " ",
        "\n",
        "# comment\n",
        "\r\n",
        "ž",
        "\t",
    ])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn no_sequence_of_fragments_panics(
        with_header in any::<bool>(),
        parts in prop::collection::vec(fragment(), 0..60),
    ) {
        // Half the files start with a valid header, so the blocks get parsed too.
        let header = "scene file version 1.0\nNumber of lights: 1\nNumber of objects: 1\nNumber of materials: 1\n";
        let text = format!("{}{}", if with_header { header } else { "" }, parts.concat());
        if let Err(e) = parse_str(&text, "fuzz.txt") {
            let d = e.diagnostic();
            prop_assert!(d.line >= 1 && d.column >= 1);
            prop_assert!(!d.expected.is_empty() && !d.found.is_empty());
        }
    }
}
