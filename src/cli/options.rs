//! Argument groups that several commands share: sampling, acceleration, numerics, schedule, time limit, tile budget and scene overrides.

use clap::{Args, ValueEnum};

use paprsek::gpu::GpuRenderer;
use paprsek::scene::Overrides;
use paprsek::Result;

/// Samples per pixel and the GPU's arithmetic precision (docs/ACCURACY.md).
#[derive(Args)]
pub(crate) struct SamplingArgs {
    /// Samples per pixel: 1 traces each pixel's centre; more are stratified with a fixed
    /// jitter (the same bits on every run) and box-filtered, in every renderer.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SAMPLES)))]
    pub(crate) spp: u32,
    /// The GPU kernels' arithmetic: f32 (the default) or f64, on devices with
    /// shaderFloat64. The CPU reference is always f64.
    #[arg(long, value_enum)]
    pub(crate) precision: Option<PrecisionArg>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PrecisionArg {
    F32,
    F64,
}

impl SamplingArgs {
    pub(crate) fn precision(&self) -> paprsek::gpu::Precision {
        match self.precision {
            Some(PrecisionArg::F64) => paprsek::gpu::Precision::F64,
            _ => paprsek::gpu::Precision::F32,
        }
    }
}

/// How rays find what they meet, in every renderer (docs/bvh.md).
#[derive(Args)]
pub(crate) struct AccelArgs {
    /// bvh: the bounding volume hierarchy, built on the host and shared by the CPU
    /// reference and every GPU schedule; none: every object for every ray, as the thesis
    /// does (kept for comparison).
    #[arg(long, value_enum, default_value_t = AccelArg::Bvh)]
    pub(crate) accel: AccelArg,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum AccelArg {
    Bvh,
    None,
}

impl AccelArgs {
    pub(crate) fn get(&self) -> paprsek::bvh::Accel {
        match self.accel {
            AccelArg::Bvh => paprsek::bvh::Accel::Bvh,
            AccelArg::None => paprsek::bvh::Accel::None,
        }
    }
}

/// The numerical methods, in every renderer (docs/shading.md).
#[derive(Args)]
pub(crate) struct NumericsArgs {
    /// Ray-object tests: robust (stable sphere quadratic, watertight triangles, corrected
    /// hit points) or the thesis's own.
    #[arg(long, value_enum, default_value_t = Method::Robust)]
    pub(crate) intersect: Method,
    /// Ray offsets: robust (a few units in the last place of the hit point) or the
    /// thesis's 1e-4 max(1, |P|).
    #[arg(long, value_enum, default_value_t = Method::Robust)]
    pub(crate) offset: Method,
    /// Contribution cutoff: a reflected or refracted ray whose weight along its path is
    /// below it is not traced; 0 traces every ray (docs/shading.md).
    #[arg(long, default_value_t = paprsek::scene::DEFAULT_CUTOFF, allow_negative_numbers = true)]
    pub(crate) cutoff: f32,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Method {
    Thesis,
    Robust,
}

impl NumericsArgs {
    /// The cutoff, checked (0 to 1).
    pub(crate) fn cutoff(&self) -> Result<f32> {
        paprsek::scene::check_cutoff(self.cutoff)?;
        Ok(self.cutoff)
    }

    pub(crate) fn get(&self) -> paprsek::scene::Numerics {
        use paprsek::scene::{IntersectMethod, Numerics, OffsetMethod};
        Numerics {
            intersect: match self.intersect {
                Method::Thesis => IntersectMethod::Thesis,
                Method::Robust => IntersectMethod::Robust,
            },
            offset: match self.offset {
                Method::Thesis => OffsetMethod::Thesis,
                Method::Robust => OffsetMethod::Robust,
            },
        }
    }
}

/// The GPU schedule: how a frame's rays are organised into kernel launches.
#[derive(Args)]
pub(crate) struct ScheduleArg {
    /// GPU schedule (the Vulkan backend): auto (the default: picks per frame, see
    /// docs/gpu.md), megakernel, wavefront or thesis.
    #[arg(long = "schedule")]
    pub(crate) given: Option<String>,
}

impl ScheduleArg {
    pub(crate) fn name(&self) -> &str {
        self.given.as_deref().unwrap_or("auto")
    }

    /// Refuses an unknown name before any device is opened or work is done.
    pub(crate) fn check(&self) -> Result<()> {
        match self.name() {
            "auto" => Ok(()),
            name => paprsek::gpu::schedule(name).map(|_| ()),
        }
    }
}

/// A parser of a whole number from `min` to `max`, inclusive, whose error says in words
/// what was expected and what was found: `--spp -1` reads "expected a whole number from 1
/// to 4096, found -1" where clap alone says "unexpected argument '-1'" (an option that
/// takes it must allow negative numbers), and `--tolerance 0.5` "... found 0.5, which has a
/// fraction" where it says "invalid digit found in string".
pub(crate) fn whole<T>(
    min: u64,
    max: u64,
) -> impl Fn(&str) -> std::result::Result<T, String> + Clone + Send + Sync + 'static
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
{
    move |text: &str| {
        let range = if max == u64::MAX {
            format!("{min} or more")
        } else {
            format!("from {min} to {max}")
        };
        let found = text.trim();
        match found.parse::<u64>() {
            Ok(n) if (min..=max).contains(&n) => {
                T::try_from(n).map_err(|_| format!("{found} does not fit"))
            }
            _ => {
                let why = match found.parse::<f64>() {
                    Ok(x) if x.is_finite() && x.fract() != 0.0 => ", which has a fraction",
                    Ok(x) if x < 0.0 => ", which is negative",
                    Ok(_) => "",
                    Err(_) => ", which is not a number",
                };
                Err(format!(
                    "expected a whole number {range}, found {found}{why}"
                ))
            }
        }
    }
}

/// A time limit on the whole command.
#[derive(Args)]
pub(crate) struct TimeoutArg {
    /// Stop after this many seconds with exit code 1 and nothing unfinished written: every
    /// wait for the GPU gives up at the limit, no GPU work starts after it, and the CPU's
    /// work stops at its next row or frame.
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub(crate) timeout: Option<std::time::Duration>,
}

/// A positive, finite number of seconds.
pub(crate) fn parse_seconds(text: &str) -> std::result::Result<std::time::Duration, String> {
    let seconds: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if !(seconds > 0.0) {
        return Err(format!("{text}: the limit must be more than 0 seconds"));
    }
    std::time::Duration::try_from_secs_f64(seconds).map_err(|_| format!("{text}: too large"))
}

/// The per-tile memory the GPU may plan for.
#[derive(Args)]
pub(crate) struct TileBudgetArg {
    /// Cap the memory of one tile's stacks and queues at MIB mebibytes: smaller tiles,
    /// more of them. Default: half of what the device may use (its VK_EXT_memory_budget
    /// budget where the driver reports one, else its largest device-local heap).
    #[arg(long, value_name = "MIB", value_parser = parse_mebibytes)]
    pub(crate) tile_budget: Option<u64>,
}

impl TileBudgetArg {
    pub(crate) fn apply(&self, renderer: GpuRenderer) -> GpuRenderer {
        match self.tile_budget {
            Some(bytes) => renderer.with_stack_budget(bytes),
            None => renderer,
        }
    }
}

/// A positive number of mebibytes (fractions too: 0.5 is 512 KiB), as bytes.
pub(crate) fn parse_mebibytes(text: &str) -> std::result::Result<u64, String> {
    let mib: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number of mebibytes"))?;
    let bytes = mib * (1u64 << 20) as f64;
    if !(bytes >= 1.0 && bytes <= (1u64 << 50) as f64) {
        return Err(format!("{text}: from 1 byte to 2^30 MiB"));
    }
    Ok(bytes as u64)
}

/// Values that replace the Screen block's.
#[derive(Args)]
pub(crate) struct OverrideArgs {
    /// Image width in pixels (keeps the file's horizontal field of view). Given alone,
    /// the height follows in the Screen block's aspect. Default: the Screen block's.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) width: Option<u32>,
    /// Image height in pixels. Given alone, the width follows in the Screen block's
    /// aspect. Default: the Screen block's.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) height: Option<u32>,
    /// Ray-tracing depth (0 = ray casting). Default: the Screen block's.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(paprsek::scene::MAX_DEPTH)))]
    pub(crate) depth: Option<u32>,
    /// The camera's position, X,Y,Z, as the scene file's look-at form has it. Default:
    /// the scene's; given without --look-at, the camera looks the way it did.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_point)]
    pub(crate) position: Option<glam::DVec3>,
    /// The point the camera looks at, X,Y,Z. Default: straight ahead, as in the scene.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_point)]
    pub(crate) look_at: Option<glam::DVec3>,
    /// Upwards for the camera, X,Y,Z: any vector not along the view. Default: the scene's.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_point)]
    pub(crate) up: Option<glam::DVec3>,
    /// Horizontal field of view in degrees, between 0 and 180. Default: the scene's.
    #[arg(long, value_name = "DEGREES")]
    pub(crate) fov: Option<f64>,
    /// Shade every mesh smooth (its OBJ's vertex normals) or flat (each triangle's own),
    /// whatever its block says. Default: each <Mesh>'s `normals` (flat where it says none).
    #[arg(long, value_enum)]
    pub(crate) normals: Option<NormalsArg>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum NormalsArg {
    /// The OBJ's vertex normals, interpolated across each triangle.
    Smooth,
    /// Each triangle's geometric normal.
    Flat,
}

/// Three finite numbers, `X,Y,Z` (spaces allowed).
pub(crate) fn parse_point(text: &str) -> std::result::Result<glam::DVec3, String> {
    let numbers: Vec<f64> = text
        .split(',')
        .map(|n| n.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| format!("expected three numbers X,Y,Z, found {text}"))?;
    match numbers[..] {
        [x, y, z] if numbers.iter().all(|n| n.is_finite()) => Ok(glam::DVec3::new(x, y, z)),
        [_, _, _] => Err(format!("expected three finite numbers X,Y,Z, found {text}")),
        _ => Err(format!("expected three numbers X,Y,Z, found {text}")),
    }
}

impl OverrideArgs {
    /// The scene at `path` as the options ask: its meshes shaded as `--normals` says, seen
    /// from the camera the camera options give.
    pub(crate) fn load(&self, path: &std::path::Path) -> Result<paprsek::Scene> {
        let normals = self.normals.map(|n| match n {
            NormalsArg::Smooth => paprsek::scene::Normals::Smooth,
            NormalsArg::Flat => paprsek::scene::Normals::Flat,
        });
        let mut scene = super::output::load_with_normals(path, normals)?;
        self.apply_camera(&mut scene)?;
        Ok(scene)
    }

    /// The scene seen from the camera the options ask for (the look-at form's rules, in
    /// the options' words); the scene as it was when none is given.
    pub(crate) fn apply_camera(&self, scene: &mut paprsek::Scene) -> Result<()> {
        if self.position.is_none()
            && self.look_at.is_none()
            && self.up.is_none()
            && self.fov.is_none()
        {
            return Ok(());
        }
        let bad = |text: String| Err(paprsek::Error::Invalid(text));
        let camera = scene.camera;
        let width = scene.screen().width;
        let position = self.position.unwrap_or(camera.position);
        let target = self
            .look_at
            .unwrap_or(position + camera.direction.normalize());
        let up = self.up.unwrap_or(camera.up);
        let degrees = self.fov.unwrap_or_else(|| camera.field_of_view(width));
        let view = target - position;
        if !(view.length_squared() > 0.0) {
            return bad("--look-at: expected a point other than the camera's position".into());
        }
        let sine = view.normalize().cross(up.normalize_or_zero()).length();
        if !(sine > paprsek::scene::CAMERA_COSINE_TOLERANCE) {
            return bad("--up: expected a vector that is not along the view (from the position to the point looked at)".into());
        }
        if !(degrees > 0.0 && degrees < 180.0) {
            return bad(format!(
                "--fov: expected a horizontal field of view between 0 and 180 degrees, found {degrees}"
            ));
        }
        scene.camera = paprsek::scene::Camera::looking_at(position, target, up, degrees, width);
        Ok(())
    }

    pub(crate) fn get(&self) -> Overrides {
        Overrides {
            width: self.width,
            height: self.height,
            depth: self.depth,
        }
    }
}
