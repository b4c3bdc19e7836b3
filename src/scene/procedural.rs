//! Procedural meshes of any size, for the BVH's measurements and for users' tests: a
//! displaced grid (terrain), a latitude-longitude sphere and a subdivided icosahedron with
//! the sphere's exact vertex normals (for smooth shading), as vertex and face lists that
//! can be written as an OBJ file or placed straight into a scene.

use glam::DVec3;

use super::mesh::{Mesh, Normals, DEFAULT_CREASE_DEGREES};
use super::model::{Camera, Light, Material, Scene, Screen, Triangle};
use super::settings::RenderSettings;
use crate::{Error, Result};

/// Most triangles a procedural mesh may have.
pub const MAX_MESH_TRIANGLES: u32 = 4_000_000;

/// Which mesh to make.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshShape {
    /// A square grid over [-1, 1]^2 in x and z, displaced in y by a sum of waves: two
    /// triangles per cell, all of them facing up, filling the view at any size.
    Terrain,
    /// A unit sphere cut into latitude bands and longitude segments.
    Sphere,
    /// A unit icosahedron whose faces are cut in four, again and again, the new vertices
    /// pushed out onto the sphere (20, 80, 320, 1 280, 5 120, ... triangles), with the
    /// sphere's normals at its vertices: its scene shades it smooth.
    Icosphere,
}

impl MeshShape {
    pub fn name(self) -> &'static str {
        match self {
            MeshShape::Terrain => "terrain",
            MeshShape::Sphere => "sphere",
            MeshShape::Icosphere => "icosphere",
        }
    }
}

/// A mesh as positions and faces (0-based vertex numbers, counter-clockwise seen from
/// outside or above).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshData {
    pub positions: Vec<DVec3>,
    pub faces: Vec<[u32; 3]>,
    /// Unit vertex normals, one per position, where the shape gives them (else empty).
    pub normals: Vec<DVec3>,
}

/// The mesh of `shape` closest to `triangles` triangles (at least 2).
pub fn generate_mesh(shape: MeshShape, triangles: u32) -> Result<MeshData> {
    if !(2..=MAX_MESH_TRIANGLES).contains(&triangles) {
        return Err(Error::Invalid(format!(
            "--triangles {triangles}: a mesh has 2 to {MAX_MESH_TRIANGLES} triangles"
        )));
    }
    Ok(match shape {
        MeshShape::Terrain => terrain(((f64::from(triangles) / 2.0).sqrt().round() as u32).max(1)),
        MeshShape::Sphere => {
            // 4 r^2 - 4 r triangles for r bands.
            let r = ((1.0 + (1.0 + f64::from(triangles)).sqrt()) / 2.0).round() as u32;
            sphere(r.max(2))
        }
        MeshShape::Icosphere => {
            // 20 4^k triangles: the k whose count is nearest (on a log scale) and allowed.
            let k = (0..=8u32)
                .filter(|k| 20 * 4u32.pow(*k) <= MAX_MESH_TRIANGLES)
                .min_by(|a, b| {
                    let off = |k: u32| {
                        (f64::from(20 * 4u32.pow(k)) / f64::from(triangles))
                            .ln()
                            .abs()
                    };
                    off(*a).total_cmp(&off(*b))
                })
                .unwrap_or(0);
            icosphere(k)
        }
    })
}

/// The unit icosahedron cut `levels` times: each face into four by its edges' midpoints,
/// pushed out onto the sphere; the normal at each vertex is its position.
fn icosphere(levels: u32) -> MeshData {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut midpoints = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<DVec3>| -> u32 {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push((positions[a as usize] + positions[b as usize]).normalize());
                (positions.len() - 1) as u32
            })
        };
        let mut cut = Vec::with_capacity(4 * faces.len());
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            cut.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = cut;
    }
    let normals = positions.clone();
    MeshData {
        positions,
        faces,
        normals,
    }
}

fn height(x: f64, z: f64) -> f64 {
    0.12 * ((3.1 * x + 0.4).sin() * (2.3 * z).cos())
        + 0.05 * ((7.3 * x).sin() * (6.1 * z + 1.0).sin())
        + 0.02 * ((17.0 * x + 3.0 * z).sin())
}

fn terrain(cells: u32) -> MeshData {
    let n = cells as usize;
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let x = -1.0 + 2.0 * i as f64 / n as f64;
            let z = -1.0 + 2.0 * j as f64 / n as f64;
            positions.push(DVec3::new(x, height(x, z), z));
        }
    }
    let mut faces = Vec::with_capacity(2 * n * n);
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            // Seen from above (+y), counter-clockwise: x to the right, z towards the eye.
            faces.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            faces.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    MeshData {
        positions,
        faces,
        normals: Vec::new(),
    }
}

fn sphere(bands: u32) -> MeshData {
    let (r, s) = (bands as usize, 2 * bands as usize);
    let mut positions = vec![DVec3::Y];
    for b in 1..r {
        let theta = std::f64::consts::PI * b as f64 / r as f64;
        for k in 0..s {
            let phi = std::f64::consts::TAU * k as f64 / s as f64;
            positions.push(DVec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            ));
        }
    }
    positions.push(-DVec3::Y);
    let ring = |b: usize, k: usize| (1 + (b - 1) * s + k % s) as u32;
    let bottom = (positions.len() - 1) as u32;
    let mut faces = Vec::new();
    for k in 0..s {
        faces.push([0, ring(1, k), ring(1, k + 1)]);
    }
    for b in 1..r - 1 {
        for k in 0..s {
            faces.push([ring(b, k), ring(b + 1, k), ring(b + 1, k + 1)]);
            faces.push([ring(b, k), ring(b + 1, k + 1), ring(b, k + 1)]);
        }
    }
    for k in 0..s {
        faces.push([bottom, ring(r - 1, k + 1), ring(r - 1, k)]);
    }
    MeshData {
        positions,
        faces,
        normals: Vec::new(),
    }
}

impl MeshData {
    /// The mesh as Wavefront OBJ text, shortest round-trip numbers.
    pub fn to_obj(&self, comment: &str) -> String {
        use std::fmt::Write;
        let mut out = String::with_capacity(self.positions.len() * 40 + self.faces.len() * 24);
        let _ = writeln!(out, "# {comment}");
        for p in &self.positions {
            let _ = writeln!(out, "v {} {} {}", p.x, p.y, p.z);
        }
        for n in &self.normals {
            let _ = writeln!(out, "vn {} {} {}", n.x, n.y, n.z);
        }
        let with_normals = self.normals.len() == self.positions.len();
        for f in &self.faces {
            let [a, b, c] = f.map(|i| i + 1);
            let _ = if with_normals {
                writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")
            } else {
                writeln!(out, "f {a} {b} {c}")
            };
        }
        out
    }
}

/// A scene that shows `mesh`: a camera from the front and above, one light, one material;
/// the mesh as a `<Mesh>` item naming `file`, its triangles already in place (as if its
/// OBJ had been read), so it renders without the file and writes as its block.
pub fn mesh_scene(
    shape: MeshShape,
    mesh: &MeshData,
    file: &str,
    settings: &RenderSettings,
) -> Result<Scene> {
    settings.check()?;
    let color = DVec3::new(0.75, 0.62, 0.45);
    let look = Mesh {
        file: file.to_owned(),
        scale: DVec3::ONE,
        rotation: DVec3::ZERO,
        translation: DVec3::ZERO,
        color,
        material: 0,
        groups: Vec::new(),
        triangles: mesh.faces.len(),
        materials: 0,
        normals: if mesh.normals.len() == mesh.positions.len() {
            Normals::Smooth
        } else {
            Normals::Flat
        },
        crease: DEFAULT_CREASE_DEGREES,
    };
    let triangles = placed_triangles(&look, mesh);
    let (position, target) = match shape {
        MeshShape::Terrain => (DVec3::new(0.0, 1.5, 2.1), DVec3::new(0.0, -0.1, 0.0)),
        MeshShape::Sphere | MeshShape::Icosphere => (DVec3::new(0.0, 0.9, 3.2), DVec3::ZERO),
    };
    let direction = (target - position).normalize();
    let right = direction.cross(DVec3::Y).normalize();
    let up = right.cross(direction);
    // A horizontal field of view of 50 degrees.
    let zoom = f64::from(settings.width) / 2.0 / 25f64.to_radians().tan();
    Ok(Scene {
        camera: Camera {
            position,
            direction,
            up,
            right,
            zoom,
        },
        screen: Some(Screen {
            width: settings.width,
            height: settings.height,
            depth: settings.depth,
        }),
        lights: vec![Light {
            position: DVec3::new(2.5, 4.0, 3.0),
            color: DVec3::ONE,
        }],
        spheres: Vec::new(),
        triangles,
        materials: vec![Material {
            shininess: 30,
            specular: 25,
            reflection: 0.0,
            refraction: 1.0,
            transparency: 0.0,
        }],
        meshes: vec![look],
    })
}

/// The triangles of `mesh` placed by `look`, in its colour and material 0, with their placed
/// vertex normals where `look` is smooth.
fn placed_triangles(look: &Mesh, mesh: &MeshData) -> Vec<Triangle> {
    mesh.faces
        .iter()
        .map(|f| Triangle {
            vertices: f.map(|i| look.place(mesh.positions[i as usize])),
            color: look.color,
            material: 0,
            normals: match look.normals {
                Normals::Smooth => {
                    let placed = f.map(|i| look.place_normal(mesh.normals[i as usize]));
                    match placed {
                        [Some(a), Some(b), Some(c)] => Some([a, b, c]),
                        _ => None,
                    }
                }
                Normals::Flat => None,
            },
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_come_close_to_what_is_asked() {
        for target in [100, 1000, 10_000, 100_000] {
            for shape in [MeshShape::Terrain, MeshShape::Sphere] {
                let n = generate_mesh(shape, target).unwrap().faces.len() as f64;
                let ratio = n / f64::from(target);
                // The sphere's sizes step by 8 r: coarse at a hundred triangles.
                let within = if target < 1000 { 0.25 } else { 0.1 };
                assert!((ratio - 1.0).abs() < within, "{shape:?} {target}: {n}");
            }
        }
        assert!(generate_mesh(MeshShape::Terrain, 1).is_err());
    }

    #[test]
    fn the_icosphere_is_closed_faces_out_and_carries_the_spheres_normals() {
        for (asked, made) in [(2, 20), (80, 80), (1000, 1280), (1500, 1280), (4000, 5120)] {
            let m = generate_mesh(MeshShape::Icosphere, asked).unwrap();
            assert_eq!(m.faces.len(), made, "{asked}");
            assert_eq!(m.normals.len(), m.positions.len());
            let mut edges = std::collections::HashMap::new();
            for f in &m.faces {
                let [a, b, c] = f.map(|i| m.positions[i as usize]);
                assert!(
                    (b - a).cross(c - a).dot(a + b + c) > 0.0,
                    "a face points inwards"
                );
                for (x, y) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                    *edges.entry((x.min(y), x.max(y))).or_insert(0) += 1;
                }
            }
            assert!(
                edges.values().all(|&n| n == 2),
                "every edge shared by two faces"
            );
            for (p, n) in m.positions.iter().zip(&m.normals) {
                assert!((p.length() - 1.0).abs() < 1e-15 && (*p - *n).length() == 0.0);
            }
        }
        let obj = generate_mesh(MeshShape::Icosphere, 20)
            .unwrap()
            .to_obj("ico");
        assert_eq!(obj.matches("\nvn ").count(), 12);
        assert!(obj.contains("\nf 1//1 12//12 6//6\n"), "{obj}");
    }

    #[test]
    fn the_sphere_is_closed_and_faces_out() {
        let m = generate_mesh(MeshShape::Sphere, 500).unwrap();
        let mut edges = std::collections::HashMap::new();
        for f in &m.faces {
            let [a, b, c] = f.map(|i| m.positions[i as usize]);
            let normal = (b - a).cross(c - a);
            assert!(normal.dot(a + b + c) > 0.0, "a face points inwards");
            for (x, y) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                *edges.entry((x.min(y), x.max(y))).or_insert(0) += 1;
            }
        }
        assert!(
            edges.values().all(|&n| n == 2),
            "every edge shared by two faces"
        );
    }
}
