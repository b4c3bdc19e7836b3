//! Procedural meshes of any size, for the BVH's measurements and for users' tests: a
//! displaced grid (terrain) and a latitude-longitude sphere, as vertex and face lists that
//! can be written as an OBJ file or placed straight into a scene.

use glam::DVec3;

use super::mesh::Mesh;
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
}

impl MeshShape {
    pub fn name(self) -> &'static str {
        match self {
            MeshShape::Terrain => "terrain",
            MeshShape::Sphere => "sphere",
        }
    }
}

/// A mesh as positions and faces (0-based vertex numbers, counter-clockwise seen from
/// outside or above).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshData {
    pub positions: Vec<DVec3>,
    pub faces: Vec<[u32; 3]>,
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
    })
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
    MeshData { positions, faces }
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
    MeshData { positions, faces }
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
        for f in &self.faces {
            let _ = writeln!(out, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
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
    };
    let triangles = mesh
        .faces
        .iter()
        .map(|f| Triangle {
            vertices: f.map(|i| look.place(mesh.positions[i as usize])),
            color,
            material: 0,
        })
        .collect();
    let (position, target) = match shape {
        MeshShape::Terrain => (DVec3::new(0.0, 1.5, 2.1), DVec3::new(0.0, -0.1, 0.0)),
        MeshShape::Sphere => (DVec3::new(0.0, 0.9, 3.2), DVec3::ZERO),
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
