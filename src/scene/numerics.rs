//! Which numerical methods a render uses: the thesis's own (kept for comparison and for
//! the accuracy report) or robust ones (the default). Both renderers honour both, the CPU
//! reference in f64 and the GPU in f32 (docs/shading.md, docs/NUMERICS.md).

/// How rays meet objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum IntersectMethod {
    /// The thesis's geometric sphere test and its plane-and-edge-signs triangle test.
    Thesis,
    /// The stable quadratic of Haines et al. (Ray Tracing Gems ch. 7) with the hit point
    /// reprojected onto the sphere, and the watertight triangle test of Woop, Benthin and
    /// Wald (2013) with the hit point rebuilt from barycentric coordinates.
    #[default]
    Robust,
}

/// Where secondary and shadow rays start, and where shadow rays stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum OffsetMethod {
    /// `1e-4 max(1, |P|)` along the normal, and shadow rays stop that far short of the
    /// light: grows with the coordinates, so a scene far from the origin loses detail.
    Thesis,
    /// A few units in the last place of the hit point along the normal (Waechter and
    /// Binder, Ray Tracing Gems ch. 6), bounded by its rounding error wherever the scene
    /// sits; shadow rays stop short of the light by a relative 1e-4 of their length.
    #[default]
    Robust,
}

/// The numerical methods of one render.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Numerics {
    pub intersect: IntersectMethod,
    pub offset: OffsetMethod,
}

impl Numerics {
    /// The thesis's methods throughout.
    pub const THESIS: Numerics = Numerics {
        intersect: IntersectMethod::Thesis,
        offset: OffsetMethod::Thesis,
    };
}

impl IntersectMethod {
    pub const NAMES: [&'static str; 2] = ["thesis", "robust"];

    pub fn name(self) -> &'static str {
        match self {
            IntersectMethod::Thesis => "thesis",
            IntersectMethod::Robust => "robust",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        [IntersectMethod::Thesis, IntersectMethod::Robust]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

impl OffsetMethod {
    pub fn name(self) -> &'static str {
        match self {
            OffsetMethod::Thesis => "thesis",
            OffsetMethod::Robust => "robust",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        [OffsetMethod::Thesis, OffsetMethod::Robust]
            .into_iter()
            .find(|m| m.name() == name)
    }
}
