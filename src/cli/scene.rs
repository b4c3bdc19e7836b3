//! `paprsek scene`: scene files made (generated) or written out again (exported).

use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};

use paprsek::scene::generate::{generate, GenerateOptions};
use paprsek::scene::{self, RenderSettings};
use paprsek::Result;

use super::options::*;
use super::output::*;

#[derive(Subcommand)]
pub(crate) enum SceneCommand {
    /// Generate a deterministic scene for the thesis's measurement series.
    Generate(GenerateArgs),
    /// Write a scene in another renderer's format.
    Export(ExportArgs),
}

#[derive(Args)]
pub(crate) struct ExportArgs {
    /// The scene file (- reads it from standard input).
    pub(crate) scene: PathBuf,
    /// Write POV-Ray 3.7 SDL (the only format for now; docs/scene-format.md lists how its
    /// shading differs).
    #[arg(long, required = true)]
    pub(crate) pov: bool,
    /// Output file; default: standard output.
    #[arg(short, long)]
    pub(crate) output: Option<PathBuf>,
    /// The contribution cutoff, written as POV-Ray's adc_bailout.
    #[arg(long, default_value_t = paprsek::scene::DEFAULT_CUTOFF, allow_negative_numbers = true)]
    pub(crate) cutoff: f32,
    #[command(flatten)]
    pub(crate) overrides: OverrideArgs,
}

#[derive(Args)]
pub(crate) struct GenerateArgs {
    /// Objects (spheres + triangles), the floor included.
    #[arg(long, default_value_t = 111, allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(u32::MAX)))]
    pub(crate) objects: u32,
    /// Point lights.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(u32::MAX)))]
    pub(crate) lights: u32,
    /// Only spheres (the thesis's CPU comparison scenes).
    #[arg(long)]
    pub(crate) spheres_only: bool,
    /// The Screen block's width.
    #[arg(long, default_value_t = 700, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) width: u32,
    /// The Screen block's height.
    #[arg(long, default_value_t = 700, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) height: u32,
    /// The Screen block's depth.
    #[arg(long, default_value_t = 4, allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(paprsek::scene::MAX_DEPTH)))]
    pub(crate) depth: u32,
    /// Seed of the deterministic generator.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = whole::<u64>(0, u64::MAX))]
    pub(crate) seed: u64,
    /// Make a procedural mesh instead: a scene with one <Mesh> item, and its OBJ file
    /// beside the scene (same name, .obj). Needs --output.
    #[arg(long, value_enum, requires = "output")]
    pub(crate) mesh: Option<MeshShapeArg>,
    /// Triangles of the --mesh (the nearest the shape allows).
    #[arg(long, default_value_t = 10_000, requires = "mesh", allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(u32::MAX)))]
    pub(crate) triangles: u32,
    /// Where to write the scene; standard output when left out.
    #[arg(short, long)]
    pub(crate) output: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum MeshShapeArg {
    /// A displaced grid seen from above: fills the view at any size.
    Terrain,
    /// A latitude-longitude sphere.
    Sphere,
    /// A subdivided icosahedron (20 4^k triangles) with the sphere's vertex normals,
    /// shaded smooth.
    Icosphere,
}

pub(crate) fn export_scene(args: &ExportArgs) -> Result<()> {
    debug_assert!(args.pov, "clap requires --pov");
    paprsek::scene::check_cutoff(args.cutoff)?;
    if let Some(path) = &args.output {
        check_output(path)?;
    }
    let scene = args.overrides.load(&args.scene)?;
    let settings = scene.settings_with(&args.overrides.get())?;
    let text = scene::write_pov(&scene, settings.depth, args.cutoff);
    let differing = scene::differs_at_total_reflection(&scene);
    if !differing.is_empty() && settings.depth >= 2 {
        let numbers: Vec<String> = differing.iter().map(ToString::to_string).collect();
        super::say::warn(format_args!(
            "POV-Ray sends all the light of a total internal reflection along the mirror, \
             paprsek only the reflected and refracted shares; where light is totally \
             reflected inside triangles of {} {} the pictures differ (docs/scene-format.md, \
             Export to POV-Ray)",
            if differing.len() == 1 {
                "material"
            } else {
                "materials"
            },
            numbers.join(", ")
        ));
    }
    match &args.output {
        Some(path) => write_text(path, &text)?,
        None => super::say::data(&text),
    }
    Ok(())
}

pub(crate) fn generate_scene(args: &GenerateArgs) -> Result<()> {
    if let Some(path) = &args.output {
        if args.mesh.is_some() && is_stdout(path) {
            return Err(paprsek::Error::Invalid(
                "--mesh writes an OBJ file beside the scene file: give -o a file, not -".into(),
            ));
        }
        check_output(path)?;
    }
    let options = GenerateOptions {
        objects: args.objects,
        lights: args.lights,
        spheres_only: args.spheres_only,
        settings: RenderSettings {
            width: args.width,
            height: args.height,
            depth: args.depth,
        },
        seed: args.seed,
    };
    if let (Some(shape), Some(path)) = (args.mesh, &args.output) {
        use paprsek::scene::procedural::{generate_mesh, mesh_scene, MeshShape};
        let shape = match shape {
            MeshShapeArg::Terrain => MeshShape::Terrain,
            MeshShapeArg::Sphere => MeshShape::Sphere,
            MeshShapeArg::Icosphere => MeshShape::Icosphere,
        };
        let mesh = generate_mesh(shape, args.triangles)?;
        let obj_path = path.with_extension("obj");
        let obj_name = obj_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let scene = mesh_scene(shape, &mesh, &obj_name, &options.settings)?;
        let comment = format!(
            "paprsek scene generate --mesh {} --triangles {}: {} triangles",
            shape.name(),
            args.triangles,
            mesh.faces.len()
        );
        // The OBJ first: a scene is never written without the file it names.
        write_text(&obj_path, &mesh.to_obj(&comment))?;
        return write_text(path, &scene::write_scene(&scene));
    }
    let text = scene::write_scene(&generate(&options)?);
    match &args.output {
        Some(path) => write_text(path, &text)?,
        None => super::say::data(&text),
    }
    Ok(())
}
