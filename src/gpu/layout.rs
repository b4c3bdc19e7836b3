//! The host/shader interface of every kernel, declared once on the host: the descriptor
//! bindings (number, kind, GLSL block, what the block holds), every struct the kernels
//! share with the host, the push constants and the specialization constants.
//! `glsl/common/layout.glsl` is the GLSL side; the test at the bottom holds each kernel's
//! compiled SPIR-V against these declarations (binding numbers, descriptor kinds, block
//! and struct names, member names, offsets, sizes and array strides), so a field added on
//! one side only fails `cargo test`.

use crate::constants::{
    ACCUMULATOR_PIXEL_WORDS, COUNTER_WORDS, PIXEL_FLOATS, QUEUE_STATE_WORDS, RAY_PRIMARY,
    RAY_REFLECTED, RAY_REFRACTED, RAY_SHADOW, UNIFORM_BLOCK_BYTES,
};
use crate::vk::spirv::{HostMember, HostStruct, ShaderStruct};
use crate::vk::DescriptorKind;

/// Declares a `#[repr(C)]` Pod struct shared with the kernels, with its GLSL name and the
/// member table that the interface test checks.
macro_rules! shader_struct {
    ($(#[$meta:meta])* pub struct $name:ident as $glsl:literal {
        $($(#[$field_meta:meta])* pub $field:ident : $ty:ty,)*
    }) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable, PartialEq)]
        pub struct $name {
            $($(#[$field_meta])* pub $field: $ty,)*
        }

        impl $crate::vk::spirv::ShaderStruct for $name {
            const LAYOUT: $crate::vk::spirv::HostStruct = $crate::vk::spirv::HostStruct {
                glsl_name: $glsl,
                members: &[$($crate::vk::spirv::HostMember {
                    name: stringify!($field),
                    offset: std::mem::offset_of!($name, $field) as u32,
                    size: std::mem::size_of::<$ty>() as u32,
                },)*],
                size: std::mem::size_of::<$name>() as u32,
            };
        }
    };
}

/// For other kernels' interfaces (the window's present kernel).
pub(crate) use shader_struct;

/// The member table of a `#[repr(C)]` struct declared elsewhere (its fields' types are
/// given again here, and the sizes checked against them by the compiler's offsets).
macro_rules! shader_layout {
    ($ty:ty as $glsl:literal { $($field:ident : $fty:ty,)* }) => {
        impl ShaderStruct for $ty {
            const LAYOUT: HostStruct = HostStruct {
                glsl_name: $glsl,
                members: &[$(HostMember {
                    name: stringify!($field),
                    offset: std::mem::offset_of!($ty, $field) as u32,
                    size: std::mem::size_of::<$fty>() as u32,
                },)*],
                size: std::mem::size_of::<$ty>() as u32,
            };
        }
    };
}

// The flattened BVH's node (`BvhNode`): float32 bounds in both precisions.
shader_layout!(crate::bvh::Node as "BvhNode" {
    lo_a: [f32; 3],
    child_a: u32,
    hi_a: [f32; 3],
    count_a: u32,
    lo_b: [f32; 3],
    child_b: u32,
    hi_b: [f32; 3],
    count_b: u32,
});

/// The arithmetic precision of the kernels: GLSL's `real` (glsl/common/layout.glsl) is
/// `float`, or `double` in every kernel's `f64` variant, and the host's buffers follow.
/// Path weights and the frame buffer are float32 in both.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    #[default]
    F32,
    F64,
}

impl Precision {
    pub const ALL: [Precision; 2] = [Precision::F32, Precision::F64];

    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }

    /// Bytes of one hit-stack node (`Node`).
    pub fn node_bytes(self) -> u64 {
        match self {
            Precision::F32 => std::mem::size_of::<single::GpuNode>() as u64,
            Precision::F64 => std::mem::size_of::<double::GpuNode>() as u64,
        }
    }

    /// Bytes of one colour-stack entry (`real4`: colour and weight).
    pub fn color_bytes(self) -> u64 {
        match self {
            Precision::F32 => 16,
            Precision::F64 => 32,
        }
    }

    /// Bytes of one wavefront queue entry (`QueuedRay`).
    pub fn queued_ray_bytes(self) -> u64 {
        match self {
            Precision::F32 => std::mem::size_of::<single::GpuQueuedRay>() as u64,
            Precision::F64 => std::mem::size_of::<double::GpuQueuedRay>() as u64,
        }
    }

    /// Bytes of one shadow-queue entry (`ShadowRay`).
    pub fn shadow_ray_bytes(self) -> u64 {
        match self {
            Precision::F32 => std::mem::size_of::<single::GpuShadowRay>() as u64,
            Precision::F64 => std::mem::size_of::<double::GpuShadowRay>() as u64,
        }
    }

    /// Bytes of the uniform block `FrameParams`.
    pub fn frame_params_bytes(self) -> u64 {
        match self {
            Precision::F32 => std::mem::size_of::<single::FrameParams>() as u64,
            Precision::F64 => std::mem::size_of::<double::FrameParams>() as u64,
        }
    }

    /// The member tables of the structs with `real` members, at this precision.
    fn layouts(self) -> RealLayouts {
        match self {
            Precision::F32 => single::LAYOUTS,
            Precision::F64 => double::LAYOUTS,
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Where the kernels read the scene's arrays (spheres, triangles, materials, lights, the
/// BVH, the vertex normals) from: storage buffers, or in every kernel's `uniform` variant
/// (`SCENE_IN_UNIFORMS`, a CPU device's) the shapes, the normals and the tree's entries as
/// texels and the materials and lights from uniform blocks (declared `UNIFORM_BLOCK_BYTES`
/// long), and the wavefront's queue entries as texels too (`Binding::kind`). The pictures
/// are the same bits; the speed is the driver's: llvmpipe reads a storage buffer lane by
/// lane with a bounds check per word, a uniform block lane by lane without one, and a texel
/// with one 16-byte load a lane, while a GPU's uniform path serialises lanes that read
/// different addresses. `SceneMemory::choose` decides.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SceneMemory {
    #[default]
    Storage,
    Uniform,
}

impl SceneMemory {
    pub const ALL: [SceneMemory; 2] = [SceneMemory::Storage, SceneMemory::Uniform];

    pub fn name(self) -> &'static str {
        match self {
            SceneMemory::Storage => "storage",
            SceneMemory::Uniform => "uniform",
        }
    }

    /// The memory for a scene of `objects` spheres and triangles whose largest array bound
    /// as a uniform block (the materials or the lights) takes `largest` bytes, on a device
    /// (a CPU one, or not) that binds up to `max_uniform_range` bytes of a uniform buffer:
    /// the `uniform` variant on a CPU device (llvmpipe) when every such array fits a block,
    /// else storage buffers; `asked` overrides the device's preference but never the fit.
    /// A scene large enough for the frugal searches (`gpu::frugal_loops`) is chosen so too:
    /// those kernels are built in both memories, and the number of objects bounds neither
    /// (the spheres and triangles are texels there). (The upload falls back to storage
    /// where an array read as texels outgrows a texel buffer view.)
    pub fn choose(
        asked: Option<SceneMemory>,
        cpu_device: bool,
        largest: u64,
        max_uniform_range: u64,
    ) -> SceneMemory {
        let block = u64::from(UNIFORM_BLOCK_BYTES);
        if largest > block || max_uniform_range < block {
            return SceneMemory::Storage;
        }
        let preferred = if cpu_device {
            SceneMemory::Uniform
        } else {
            SceneMemory::Storage
        };
        asked.unwrap_or(preferred)
    }
}

impl std::str::FromStr for SceneMemory {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        SceneMemory::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("`{s}` is not a scene memory: storage or uniform"))
    }
}

/// The compiled variant of a kernel for `precision` and `memory`, with the searches that
/// spend as few loop turns as they can where `frugal`: "" or an entry of
/// `constants::RENDER_VARIANTS` (a render kernel's `// variants: render` line). Frugal
/// searches are for scenes of `FRUGAL_FROM_OBJECTS` objects or more on a driver that caps
/// loops (`gpu::frugal_loops`).
pub fn kernel_variant(precision: Precision, memory: SceneMemory, frugal: bool) -> &'static str {
    match (precision, memory, frugal) {
        (Precision::F32, SceneMemory::Storage, false) => "",
        (Precision::F64, SceneMemory::Storage, false) => "f64",
        (Precision::F32, SceneMemory::Uniform, false) => "uniform",
        (Precision::F64, SceneMemory::Uniform, false) => "f64_uniform",
        (Precision::F32, SceneMemory::Storage, true) => "frugal",
        (Precision::F64, SceneMemory::Storage, true) => "f64_frugal",
        (Precision::F32, SceneMemory::Uniform, true) => "uniform_frugal",
        (Precision::F64, SceneMemory::Uniform, true) => "f64_uniform_frugal",
    }
}

/// Every (precision, memory, frugal) a kernel variant is built for.
pub const KERNEL_VARIANTS: [(Precision, SceneMemory, bool); 8] = [
    (Precision::F32, SceneMemory::Storage, false),
    (Precision::F64, SceneMemory::Storage, false),
    (Precision::F32, SceneMemory::Uniform, false),
    (Precision::F64, SceneMemory::Uniform, false),
    (Precision::F32, SceneMemory::Storage, true),
    (Precision::F64, SceneMemory::Storage, true),
    (Precision::F32, SceneMemory::Uniform, true),
    (Precision::F64, SceneMemory::Uniform, true),
];

/// The member tables of the structs whose members are `real`, at one precision.
#[derive(Debug, Clone, Copy)]
struct RealLayouts {
    frame: HostStruct,
    sphere: HostStruct,
    triangle: HostStruct,
    material: HostStruct,
    light: HostStruct,
    node: HostStruct,
    queued_ray: HostStruct,
    shadow_ray: HostStruct,
    vertex_normals: HostStruct,
}

/// Declares the structs whose GLSL members are `real`, once for each precision: `$real`
/// is the host's type for `real`, and `$pad` is 0 for float32 and 1 for float64, where
/// `dvec3`'s 32-byte alignment and std430's rounding of a struct to its alignment ask for
/// the padding words spelled out as `_pad` members.
macro_rules! real_structs {
    ($module:ident, $real:ty, $pad:literal) => {
        pub mod $module {
            use super::*;

            shader_struct! {
                pub struct GpuSphere as "Sphere" {
                    pub center_radius: [$real; 4],
                    pub color: [$real; 3],
                    pub material: u32,
                    pub _pad: [u32; $pad],
                }
            }

            shader_struct! {
                pub struct GpuTriangle as "Triangle" {
                    pub a: [$real; 4],
                    pub b: [$real; 4],
                    pub c: [$real; 4],
                    /// Unit normal and `d` of `P.N + d = 0`.
                    pub plane: [$real; 4],
                    pub color: [$real; 3],
                    pub material: u32,
                    pub _pad: [u32; $pad],
                }
            }

            shader_struct! {
                /// A triangle's unit vertex normals (`VertexNormals`); `a[3]` is 1 for a
                /// smooth triangle, 0 for a flat one.
                pub struct GpuVertexNormals as "VertexNormals" {
                    pub a: [$real; 4],
                    pub b: [$real; 4],
                    pub c: [$real; 4],
                }
            }

            shader_struct! {
                pub struct GpuMaterial as "Material" {
                    /// wl, wr, wt, ks (docs/shading.md).
                    pub weights: [$real; 4],
                    /// shininess, refractive index, 0, 0.
                    pub optics: [$real; 4],
                }
            }

            shader_struct! {
                pub struct GpuLight as "Light" {
                    pub position: [$real; 4],
                    pub color: [$real; 4],
                }
            }

            shader_struct! {
                /// One node of the per-pixel hit stack (`Node`): the ray that reached a
                /// tree node and what it hit.
                pub struct GpuNode as "Node" {
                    /// Ray origin, weight along the path (0: the ray does not exist).
                    pub origin_weight: [$real; 4],
                    /// Unit direction, distance to the hit.
                    pub direction_t: [$real; 4],
                    pub normal: [$real; 3],
                    /// Index of the object hit (spheres, then triangles), -1 for none.
                    pub object: i32,
                    pub _pad: [u32; $pad],
                }
            }

            shader_struct! {
                /// The uniform block `FrameParams` (std140): camera, counts and constants
                /// of a frame.
                pub struct FrameParams as "FrameParams" {
                    pub origin: [$real; 4],
                    pub forward: [$real; 4],
                    pub right: [$real; 4],
                    pub up: [$real; 4],
                    /// width, height, spheres, triangles
                    pub size: [u32; 4],
                    /// lights, depth traced (the effective depth), samples per pixel, 0
                    pub counts: [u32; 4],
                    /// ambient, background r, g, b
                    pub constants: [$real; 4],
                    /// the contribution cutoff (`scene::traced_weight`), 0, 0, 0
                    pub cutoff: [$real; 4],
                }
            }

            shader_struct! {
                /// A ray waiting in a wavefront queue (`QueuedRay`).
                pub struct GpuQueuedRay as "QueuedRay" {
                    /// Origin, float32 weight along the path.
                    pub origin_weight: [$real; 4],
                    pub direction: [$real; 3],
                    /// The object the ray leaves (-1: none).
                    pub leaving: i32,
                    /// Pixel of the tile the ray's colour goes to.
                    pub pixel: u32,
                    /// `RayKind`, for the counters.
                    pub kind: u32,
                    pub _pad: [u32; 2 + 5 * $pad],
                }
            }

            shader_struct! {
                /// A shadow ray waiting in the wavefront shadow queue (`ShadowRay`): what
                /// its light gives the pixel if nothing stops it.
                pub struct GpuShadowRay as "ShadowRay" {
                    /// Origin, how far the ray goes (short of the light).
                    pub origin_reach: [$real; 4],
                    pub direction: [$real; 3],
                    /// The object the ray leaves.
                    pub leaving: i32,
                    pub _pad_aligns_contribution: [u32; $pad],
                    /// The light's diffuse and specular share, times the path weight.
                    pub contribution: [$real; 3],
                    pub pixel: u32,
                    pub _pad: [u32; $pad],
                }
            }

            pub(super) const LAYOUTS: RealLayouts = RealLayouts {
                frame: FrameParams::LAYOUT,
                sphere: GpuSphere::LAYOUT,
                triangle: GpuTriangle::LAYOUT,
                material: GpuMaterial::LAYOUT,
                light: GpuLight::LAYOUT,
                node: GpuNode::LAYOUT,
                queued_ray: GpuQueuedRay::LAYOUT,
                shadow_ray: GpuShadowRay::LAYOUT,
                vertex_normals: GpuVertexNormals::LAYOUT,
            };
        }
    };
}

real_structs!(single, f32, 0);
real_structs!(double, f64, 1);

shader_struct! {
    /// The push constants `Step`: which step of a schedule a dispatch is.
    pub struct StepParams as "Step" {
        pub slot: u32,
        pub color_pos: u32,
        pub tile_start: u32,
        pub tile_pixels: u32,
        /// Tree level of the rays the dispatch works on (0 = primary), for the counters.
        pub level: u32,
        /// `RayKind` of the node's ray, for the counters.
        pub ray_kind: u32,
        /// Rays one wavefront ray queue holds (0 for other schedules).
        pub queue_capacity: u32,
        /// Rays the wavefront shadow queue holds (0 for other schedules).
        pub shadow_capacity: u32,
        /// Which of the pixel's samples the dispatch traces (`FrameParams::counts[2]` in
        /// all).
        pub sample_index: u32,
        /// Thesis: the node's place in its walk's preorder of the full ray tree (0 = the
        /// primary ray), which numbers its list of live workgroups.
        pub node: u32,
        /// Thesis: the depth of the walk's full tree. A push constant, not a
        /// specialization constant, so that frames of every depth share the pipelines.
        pub tree_depth: u32,
    }
}

/// Bytes of one frame-buffer pixel: linear RGB, `PIXEL_FLOATS` `float`s of `pixels`.
pub const PIXEL_BYTES: u64 = 4 * PIXEL_FLOATS as u64;
/// Bytes of the counters buffer: ray counts by level and kind, then the status word
/// (`constants`).
pub const RAY_COUNTER_BYTES: u64 = 4 * COUNTER_WORDS as u64;
/// Bytes of one pixel's fixed-point sum in the wavefront accumulator (`sums`, u32 words):
/// three channels of two words (a 64-bit integer with 32 fraction bits), padded.
pub const ACCUMULATOR_PIXEL_BYTES: u64 = 4 * ACCUMULATOR_PIXEL_WORDS as u64;

/// The kinds of ray the kernels count; the value is the counter's index (`RAY_*`, from
/// `constants`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum RayKind {
    Primary = RAY_PRIMARY,
    Shadow = RAY_SHADOW,
    Reflected = RAY_REFLECTED,
    Refracted = RAY_REFRACTED,
}

/// Specialization constant `COUNT_RAYS` (bool): false turns the ray counters off, for
/// timing runs.
pub const SPEC_COUNT_RAYS: u32 = 0;
/// Specialization constants `INTERSECT_ROBUST` and `OFFSET_ROBUST` (bool): the robust
/// methods, or the thesis's own when false (`scene::Numerics`).
pub const SPEC_INTERSECT_ROBUST: u32 = 1;
pub const SPEC_OFFSET_ROBUST: u32 = 2;
/// Specialization constants for the effects a frame calls for (`scene::Features`): false
/// compiles the effect out of every kernel.
pub const SPEC_REFLECTION: u32 = 3;
pub const SPEC_REFRACTION: u32 = 4;
pub const SPEC_SHADOWS: u32 = 5;
pub const SPEC_SPECULAR: u32 = 6;
/// Specialization constant `STACK_SIZE` (uint): entries of the megakernel's per-invocation
/// ray stack, the effective depth + 1.
pub const SPEC_STACK_SIZE: u32 = 7;
/// Specialization constant `ACCEL_BVH` (bool): rays traverse the BVH, or test every
/// object when false (`bvh::Accel`).
pub const SPEC_ACCEL_BVH: u32 = 8;
/// Specialization constant `SMOOTH_NORMALS` (bool): some triangle is shaded with its vertex
/// normals (`scene::Features::smooth`); false compiles smooth shading out.
pub const SPEC_SMOOTH_NORMALS: u32 = 10;
/// Specialization constant `OPAQUE_UNIFORMS` (bool): the kernels with subgroup operations
/// read the frame's and the step's values through `subgroupBroadcastFirst`, where the
/// driver would otherwise compile them again at every dispatch for those values
/// (lavapipe's uniform inlining; glsl/common/layout.glsl). Set on CPU devices.
pub const SPEC_OPAQUE_UNIFORMS: u32 = 11;
/// Specialization constants `WALK_BY_STEPS` and `SHADOWS_SORTED_APART` (bool): the BVH's
/// walk takes a loop per kind of step, and the wavefront sorts a shadow ray's crossings in
/// a kernel of its own: shapes that suit a CPU driver and cost a GPU
/// (glsl/common/layout.glsl).
/// Set in the CPU shape (`KernelShape::Cpu`).
pub const SPEC_WALK_BY_STEPS: u32 = 9;
pub const SPEC_SHADOWS_SORTED_APART: u32 = 12;
/// Specialization constant `LIVE_GROUPS` (bool): the thesis schedule launches each node
/// below the root only for the workgroups where its ray was spawned, from lists its
/// kernels keep (glsl/thesis/live_groups.glsl). Set in the CPU shape
/// (`KernelShape::launches_live_groups`).
pub const SPEC_LIVE_GROUPS: u32 = 13;
/// Specialization constant `SHADOWS_BESIDE_TRACE` (bool): the wavefront traces each
/// level's shadow rays in the launch that traces the next level's rays, from a shadow
/// queue with a half per level parity (wavefront/trace_shadow.comp). Set in the GPU shape
/// for frames of up to `SHADOWS_BESIDE_MOST_PIXELS` pixels (`FrameSpec::traces_shadows_beside`).
pub const SPEC_SHADOWS_BESIDE_TRACE: u32 = 14;

/// Every specialization constant the kernels share, by GLSL name.
pub const SPEC_CONSTANTS: [(&str, u32); 15] = [
    ("ACCEL_BVH", SPEC_ACCEL_BVH),
    ("COUNT_RAYS", SPEC_COUNT_RAYS),
    ("INTERSECT_ROBUST", SPEC_INTERSECT_ROBUST),
    ("LIVE_GROUPS", SPEC_LIVE_GROUPS),
    ("OFFSET_ROBUST", SPEC_OFFSET_ROBUST),
    ("OPAQUE_UNIFORMS", SPEC_OPAQUE_UNIFORMS),
    ("REFLECTION", SPEC_REFLECTION),
    ("REFRACTION", SPEC_REFRACTION),
    ("SHADOWS", SPEC_SHADOWS),
    ("SHADOWS_BESIDE_TRACE", SPEC_SHADOWS_BESIDE_TRACE),
    ("SHADOWS_SORTED_APART", SPEC_SHADOWS_SORTED_APART),
    ("SMOOTH_NORMALS", SPEC_SMOOTH_NORMALS),
    ("SPECULAR", SPEC_SPECULAR),
    ("STACK_SIZE", SPEC_STACK_SIZE),
    ("WALK_BY_STEPS", SPEC_WALK_BY_STEPS),
];

/// What a binding's block holds, as the host sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockContents {
    /// The block is this struct (a uniform block of members).
    Struct(HostStruct),
    /// One array member `member` of `T` (a struct) or of `bytes`-sized plain values;
    /// `length: None` for a runtime-sized array.
    Array {
        member: &'static str,
        element: Element,
        length: Option<u32>,
    },
    /// No block: texels of four 32-bit words (`DescriptorKind::UniformTexels`) that the
    /// kernels read through the GLSL variable `variable`. The tree's entries are read so,
    /// four texels an entry (`bvh_entry` in glsl/common/layout.glsl), with the layout that
    /// the storage variants' block is checked for.
    Texels { variable: &'static str },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    Struct(HostStruct),
    Plain { bytes: u32 },
}

impl Element {
    /// Bytes of one element: the array's stride.
    pub fn bytes(self) -> u32 {
        match self {
            Element::Struct(s) => s.size,
            Element::Plain { bytes } => bytes,
        }
    }
}

/// The descriptor bindings of set 0, shared by every kernel; the value is the binding
/// number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Binding {
    Frame = 0,
    Spheres = 1,
    Triangles = 2,
    Materials = 3,
    Lights = 4,
    HitStack = 5,
    ColorStack = 6,
    FrameBuffer = 7,
    RayCounters = 8,
    RayQueues = 9,
    ShadowQueue = 10,
    QueueState = 11,
    Accumulator = 12,
    BvhEntries = 13,
    ShadingNormals = 14,
    ShadowsToSort = 15,
    /// The thesis schedule's lists of the workgroups with a ray at each node of its walk,
    /// and their dispatch sizes (glsl/thesis/live_groups.glsl); used in the CPU shape.
    LiveGroups = 16,
    /// RayQueues again, as texels, for the kernels that drain the ray queues in the
    /// `uniform` variant (`queued_ray` in glsl/common/layout.glsl); only in that layout,
    /// whose last bindings the texel views are.
    RayQueueTexels = 17,
    /// ShadowQueue again, as texels (`shadow_ray`), as RayQueueTexels.
    ShadowQueueTexels = 18,
    /// The thesis schedule's hit stack again, as texels (`node_at`), as RayQueueTexels.
    HitStackTexels = 19,
    /// Its colour stack again, as texels (`color_at`), as RayQueueTexels.
    ColorStackTexels = 20,
}

impl Binding {
    /// Every binding, in binding order.
    pub const ALL: [Binding; 21] = [
        Binding::Frame,
        Binding::Spheres,
        Binding::Triangles,
        Binding::Materials,
        Binding::Lights,
        Binding::HitStack,
        Binding::ColorStack,
        Binding::FrameBuffer,
        Binding::RayCounters,
        Binding::RayQueues,
        Binding::ShadowQueue,
        Binding::QueueState,
        Binding::Accumulator,
        Binding::BvhEntries,
        Binding::ShadingNormals,
        Binding::ShadowsToSort,
        Binding::LiveGroups,
        Binding::RayQueueTexels,
        Binding::ShadowQueueTexels,
        Binding::HitStackTexels,
        Binding::ColorStackTexels,
    ];

    pub fn number(self) -> u32 {
        self as u32
    }

    /// Whether the binding is one of the scene's arrays, which `SceneMemory` places.
    pub fn is_scene(self) -> bool {
        matches!(
            self,
            Binding::Spheres
                | Binding::Triangles
                | Binding::Materials
                | Binding::Lights
                | Binding::BvhEntries
                | Binding::ShadingNormals
        )
    }

    /// The buffer binding whose buffer this one views as texels, for the bindings that
    /// only give another's buffer a second kind of descriptor.
    pub fn texels_of(self) -> Option<Binding> {
        match self {
            Binding::RayQueueTexels => Some(Binding::RayQueues),
            Binding::ShadowQueueTexels => Some(Binding::ShadowQueue),
            Binding::HitStackTexels => Some(Binding::HitStack),
            Binding::ColorStackTexels => Some(Binding::ColorStack),
            _ => None,
        }
    }

    /// Whether the pipeline layout for `memory` has the binding: the texel views of the
    /// queues and stacks only in the `uniform` variant's.
    pub fn in_layout(self, memory: SceneMemory) -> bool {
        self.texels_of().is_none() || memory == SceneMemory::Uniform
    }

    /// Whether some layout reads the binding's buffer as texels too (its buffer must allow
    /// it, and fit a texel view).
    pub fn read_as_texels(self) -> bool {
        Binding::ALL.iter().any(|b| b.texels_of() == Some(self))
    }

    pub fn kind(self, memory: SceneMemory) -> DescriptorKind {
        match self {
            Binding::Frame => DescriptorKind::UniformBuffer,
            // Read as texels on a CPU device: llvmpipe fetches a texel with one 16-byte
            // load a lane, where it reads a uniform block word by word, and a texel buffer
            // has no 64 KiB bound. The materials and lights stay blocks: a loop over the
            // lights reads every lane's same word, which llvmpipe loads once.
            Binding::BvhEntries
            | Binding::Spheres
            | Binding::Triangles
            | Binding::ShadingNormals
                if memory == SceneMemory::Uniform =>
            {
                DescriptorKind::UniformTexels
            }
            Binding::RayQueueTexels
            | Binding::ShadowQueueTexels
            | Binding::HitStackTexels
            | Binding::ColorStackTexels => DescriptorKind::UniformTexels,
            b if b.is_scene() && memory == SceneMemory::Uniform => DescriptorKind::UniformBuffer,
            _ => DescriptorKind::StorageBuffer,
        }
    }

    /// The GLSL block type name.
    pub fn block(self) -> &'static str {
        match self {
            Binding::Frame => "FrameParams",
            Binding::Spheres => "Spheres",
            Binding::Triangles => "Triangles",
            Binding::Materials => "Materials",
            Binding::Lights => "Lights",
            Binding::HitStack => "HitStack",
            Binding::ColorStack => "ColorStack",
            Binding::FrameBuffer => "FrameBuffer",
            Binding::RayCounters => "RayCounters",
            Binding::RayQueues => "RayQueues",
            Binding::ShadowQueue => "ShadowQueue",
            Binding::QueueState => "QueueState",
            Binding::Accumulator => "Accumulator",
            Binding::BvhEntries => "BvhEntries",
            Binding::ShadingNormals => "ShadingNormals",
            Binding::ShadowsToSort => "ShadowsToSort",
            Binding::RayQueueTexels => "RayQueueTexels",
            Binding::ShadowQueueTexels => "ShadowQueueTexels",
            Binding::HitStackTexels => "HitStackTexels",
            Binding::ColorStackTexels => "ColorStackTexels",
            Binding::LiveGroups => "LiveGroups",
        }
    }

    /// What the block holds when the kernels compute in `precision` with the scene in
    /// `memory`: a uniform block's arrays fill `UNIFORM_BLOCK_BYTES`.
    pub fn contents(self, precision: Precision, memory: SceneMemory) -> BlockContents {
        let real = precision.layouts();
        let uniform = self.is_scene() && memory == SceneMemory::Uniform;
        let array = |member, element: Element| BlockContents::Array {
            member,
            element,
            length: uniform.then(|| UNIFORM_BLOCK_BYTES / element.bytes()),
        };
        let bvh_node = Element::Struct(<crate::bvh::Node as ShaderStruct>::LAYOUT);
        if self.kind(memory) == DescriptorKind::UniformTexels {
            return BlockContents::Texels {
                variable: self.texel_variable(),
            };
        }
        match self {
            Binding::Frame => BlockContents::Struct(real.frame),
            Binding::Spheres => array("spheres", Element::Struct(real.sphere)),
            Binding::Triangles => array("triangles", Element::Struct(real.triangle)),
            Binding::Materials => array("materials", Element::Struct(real.material)),
            Binding::Lights => array("lights", Element::Struct(real.light)),
            Binding::HitStack => array("nodes", Element::Struct(real.node)),
            Binding::ColorStack => array(
                "colors",
                Element::Plain {
                    bytes: precision.color_bytes() as u32,
                },
            ),
            Binding::FrameBuffer => array("pixels", Element::Plain { bytes: 4 }),
            Binding::RayCounters => BlockContents::Array {
                member: "ray_counts",
                element: Element::Plain { bytes: 4 },
                length: Some(COUNTER_WORDS),
            },
            Binding::RayQueues => array("queued", Element::Struct(real.queued_ray)),
            Binding::ShadowQueue => array("shadows", Element::Struct(real.shadow_ray)),
            Binding::QueueState => BlockContents::Array {
                member: "queue_state",
                element: Element::Plain { bytes: 4 },
                length: Some(QUEUE_STATE_WORDS),
            },
            Binding::Accumulator => array("sums", Element::Plain { bytes: 4 }),
            Binding::BvhEntries => array("bvh_entries", bvh_node),
            Binding::ShadingNormals => {
                array("vertex_normals", Element::Struct(real.vertex_normals))
            }
            Binding::ShadowsToSort => array("to_sort", Element::Plain { bytes: 4 }),
            Binding::LiveGroups => array("live_groups", Element::Plain { bytes: 4 }),
            Binding::RayQueueTexels
            | Binding::ShadowQueueTexels
            | Binding::HitStackTexels
            | Binding::ColorStackTexels => BlockContents::Texels {
                variable: self.texel_variable(),
            },
        }
    }

    /// The GLSL variable of the binding where it is read as texels.
    fn texel_variable(self) -> &'static str {
        match self {
            Binding::RayQueueTexels => "queued_texels",
            Binding::ShadowQueueTexels => "shadow_texels",
            Binding::HitStackTexels => "node_texels",
            Binding::ColorStackTexels => "color_texels",
            Binding::Spheres => "sphere_texels",
            Binding::Triangles => "triangle_texels",
            Binding::ShadingNormals => "normal_texels",
            _ => "bvh_texels",
        }
    }

    /// The descriptor kinds in binding order: the pipeline layout.
    pub fn layout(memory: SceneMemory) -> Vec<DescriptorKind> {
        Binding::ALL
            .iter()
            .filter(|b| b.in_layout(memory))
            .map(|b| b.kind(memory))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    /// Each variant the host picks is built with the macros its precision, memory and
    /// searches call for, and every built render variant is one the host can pick.
    #[test]
    fn the_variants_the_host_picks_are_the_ones_built() {
        use crate::constants::RENDER_VARIANTS;
        let mut picked = Vec::new();
        for (precision, memory, frugal) in super::KERNEL_VARIANTS {
            let name = super::kernel_variant(precision, memory, frugal);
            let wanted: Vec<&str> = [
                (precision == super::Precision::F64, "PRECISION_F64"),
                (memory == super::SceneMemory::Uniform, "SCENE_IN_UNIFORMS"),
                (frugal, "FRUGAL_SEARCHES"),
            ]
            .into_iter()
            .filter_map(|(on, define)| on.then_some(define))
            .collect();
            let built = RENDER_VARIANTS
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(&[][..], |(_, defines)| *defines);
            assert_eq!(built, &wanted[..], "variant `{name}`");
            assert!(!picked.contains(&name), "`{name}` picked twice");
            picked.push(name);
        }
        assert!(RENDER_VARIANTS.iter().all(|(n, _)| picked.contains(n)));
    }

    use super::*;
    use crate::gpu::kernels::KERNELS;
    use crate::vk::spirv::{reflect, BindingLayout, StructLayout, TypeLayout};

    /// The kernels that use the common layout: all but the vk layer's own test kernels,
    /// the loop-cap probe (gpu::loop_cap), the 8-bit output kernel (gpu::engine's rgb8)
    /// and the window's present kernel (src/view/present.rs checks its own); the pipelines
    /// of those check their own layouts when they are made.
    fn render_kernels() -> impl Iterator<Item = &'static crate::gpu::kernels::Kernel> {
        KERNELS.iter().filter(|k| {
            !["test/", "view/", "probe/", "output/"]
                .iter()
                .any(|p| k.name.starts_with(p))
        })
    }

    fn struct_differences(host: &HostStruct, reflected: &StructLayout) -> Vec<String> {
        let mut out = host.differences(reflected);
        if reflected.name != host.glsl_name {
            out.push(format!(
                "struct `{}` on the host, `{}` in the kernel",
                host.glsl_name, reflected.name
            ));
        }
        out
    }

    fn binding_differences(
        b: Binding,
        (precision, memory): (Precision, SceneMemory),
        r: &BindingLayout,
    ) -> Vec<String> {
        let mut out = Vec::new();
        if r.kind != b.kind(memory) {
            out.push(format!(
                "{b:?}: {:?} on the host, {:?} in the kernel",
                b.kind(memory),
                r.kind
            ));
        }
        let contents = b.contents(precision, memory);
        if !matches!(contents, BlockContents::Texels { .. }) && r.block.name != b.block() {
            out.push(format!(
                "{b:?}: block `{}` on the host, `{}` in the kernel",
                b.block(),
                r.block.name
            ));
        }
        match contents {
            BlockContents::Texels { variable } => {
                if r.block.name != variable {
                    out.push(format!(
                        "{b:?}: texels `{variable}` on the host, `{}` in the kernel",
                        r.block.name
                    ));
                }
            }
            BlockContents::Struct(host) => out.extend(struct_differences(&host, &r.block)),
            BlockContents::Array {
                member,
                element,
                length,
            } => out.extend(array_differences(b, (member, element, length), r)),
        }
        out
    }

    /// How a kernel's array block `r` differs from the host's one array of `element`s.
    fn array_differences(
        b: Binding,
        (member, element, length): (&str, Element, Option<u32>),
        r: &BindingLayout,
    ) -> Vec<String> {
        let mut out = Vec::new();
        let [m] = r.block.members.as_slice() else {
            out.push(format!(
                "{b:?}: the kernel's block has {} members, the host one array",
                r.block.members.len()
            ));
            return out;
        };
        if m.name != member {
            out.push(format!(
                "{b:?}: member `{member}` on the host, `{}` in the kernel",
                m.name
            ));
        }
        let TypeLayout::Array {
            element: kernel_element,
            length: kernel_length,
            stride,
        } = &m.layout
        else {
            out.push(format!("{b:?}: `{}` is not an array in the kernel", m.name));
            return out;
        };
        if *kernel_length != length {
            out.push(format!(
                "{b:?}: length {length:?} on the host, {kernel_length:?} in the kernel"
            ));
        }
        let host_stride = match element {
            Element::Struct(s) => {
                match kernel_element.as_ref() {
                    TypeLayout::Struct(k) => out.extend(struct_differences(&s, k)),
                    other => out.push(format!(
                        "{b:?}: a struct on the host, {other:?} in the kernel"
                    )),
                }
                s.size
            }
            Element::Plain { bytes } => bytes,
        };
        if *stride != Some(host_stride) {
            out.push(format!(
                "{b:?}: stride {host_stride} on the host, {stride:?} in the kernel"
            ));
        }
        out
    }

    #[test]
    fn every_kernel_agrees_with_the_host_interface() {
        let mut problems = Vec::new();
        let mut bound = std::collections::BTreeSet::new();
        let mut checked = 0;
        let mut variants = std::collections::BTreeSet::new();
        for k in render_kernels() {
            let r = reflect(k.spirv).unwrap();
            let (precision, memory, _) = KERNEL_VARIANTS
                .into_iter()
                .find(|&(p, m, f)| kernel_variant(p, m, f) == k.variant)
                .unwrap_or_else(|| panic!("{} variant `{}`: which precision?", k.name, k.variant));
            variants.insert(k.variant);
            for b in &r.bindings {
                let Some(&host) = Binding::ALL.get(b.binding as usize).filter(|_| b.set == 0)
                else {
                    problems.push(format!(
                        "{}: set {} binding {} has no host binding",
                        k.name, b.set, b.binding
                    ));
                    continue;
                };
                bound.insert(host);
                problems.extend(
                    binding_differences(host, (precision, memory), b)
                        .into_iter()
                        .map(|p| format!("{} ({precision}, {}): {p}", k.name, memory.name())),
                );
            }
            if let Some(push) = &r.push_constants {
                problems.extend(
                    struct_differences(&StepParams::LAYOUT, push)
                        .into_iter()
                        .map(|p| format!("{}: {p}", k.name)),
                );
            }
            for s in &r.spec_constants {
                match SPEC_CONSTANTS.iter().find(|(name, _)| *name == s.name) {
                    Some(&(_, id)) if id == s.id => {}
                    Some(&(_, id)) => problems.push(format!(
                        "{}: {} has id {}, the host says {id}",
                        k.name, s.name, s.id
                    )),
                    None => problems.push(format!(
                        "{}: specialization constant {} (id {}) is not declared on the host",
                        k.name, s.name, s.id
                    )),
                }
            }
            checked += 1;
        }
        assert!(checked >= 6, "only {checked} kernels checked");
        assert_eq!(
            variants.len(),
            KERNEL_VARIANTS.len(),
            "both precisions are checked, with the scene in either memory, frugal too"
        );
        // A binding the host declares that no kernel uses is a host-only addition.
        for b in Binding::ALL {
            if !bound.contains(&b) {
                problems.push(format!(
                    "{b:?} is declared on the host and bound by no kernel"
                ));
            }
        }
        assert!(
            problems.is_empty(),
            "host and kernels disagree:\n{}",
            problems.join("\n")
        );
    }

    /// The check itself must be able to fail: a field the kernels lack, a reordered member,
    /// and a struct of the wrong size are each reported.
    #[test]
    fn the_interface_check_sees_a_one_sided_change() {
        let sphere = render_kernels()
            .filter(|k| k.variant.is_empty())
            .find_map(|k| reflect(k.spirv).unwrap().struct_named("Sphere").cloned())
            .expect("some kernel reads spheres");
        assert!(struct_differences(&single::GpuSphere::LAYOUT, &sphere).is_empty());

        const EXTRA: [HostMember; 4] = [
            single::GpuSphere::LAYOUT.members[0],
            single::GpuSphere::LAYOUT.members[1],
            single::GpuSphere::LAYOUT.members[2],
            HostMember {
                name: "emission",
                offset: 32,
                size: 4,
            },
        ];
        let added = HostStruct {
            members: &EXTRA,
            size: 48,
            ..single::GpuSphere::LAYOUT
        };
        let problems = struct_differences(&added, &sphere);
        assert!(
            problems
                .iter()
                .any(|p| p.contains("emission") && p.contains("host only")),
            "{problems:?}"
        );

        let mut kernel_added = sphere.clone();
        kernel_added.members.push(kernel_added.members[2].clone());
        kernel_added.members[3].name = "emission".into();
        let problems = struct_differences(&single::GpuSphere::LAYOUT, &kernel_added);
        assert!(
            problems
                .iter()
                .any(|p| p.contains("emission") && p.contains("kernel only")),
            "{problems:?}"
        );

        const SWAPPED: [HostMember; 3] = [
            single::GpuSphere::LAYOUT.members[0],
            HostMember {
                name: "material",
                offset: 16,
                size: 4,
            },
            HostMember {
                name: "color",
                offset: 20,
                size: 12,
            },
        ];
        let swapped = HostStruct {
            members: &SWAPPED,
            ..single::GpuSphere::LAYOUT
        };
        assert!(!struct_differences(&swapped, &sphere).is_empty());

        let binding = render_kernels()
            .filter(|k| k.variant.is_empty())
            .find_map(|k| {
                reflect(k.spirv)
                    .unwrap()
                    .binding(0, Binding::Spheres.number())
                    .cloned()
            })
            .unwrap();
        let f32_storage = (Precision::F32, SceneMemory::Storage);
        assert!(binding_differences(Binding::Spheres, f32_storage, &binding).is_empty());
        assert!(!binding_differences(Binding::Triangles, f32_storage, &binding).is_empty());
    }

    /// The tree's texels in the uniform variant: a block where the host says texels, or
    /// texels under another name, is reported.
    #[test]
    fn the_interface_check_sees_texels_where_a_block_should_be_and_misnamed() {
        let f32_storage = (Precision::F32, SceneMemory::Storage);
        let texels = render_kernels()
            .filter(|k| k.variant == "uniform")
            .find_map(|k| {
                reflect(k.spirv)
                    .unwrap()
                    .binding(0, Binding::BvhEntries.number())
                    .cloned()
            })
            .expect("some kernel walks the tree");
        assert_eq!(texels.kind, DescriptorKind::UniformTexels);
        let f32_uniform = (Precision::F32, SceneMemory::Uniform);
        assert!(binding_differences(Binding::BvhEntries, f32_uniform, &texels).is_empty());
        assert!(!binding_differences(Binding::BvhEntries, f32_storage, &texels).is_empty());
        let mut renamed = texels.clone();
        renamed.block.name = "bvh_other".into();
        assert!(!binding_differences(Binding::BvhEntries, f32_uniform, &renamed).is_empty());
    }
}
