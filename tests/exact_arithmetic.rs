//! The exact arithmetic of glsl/common/exact.glsl, run on the device (glsl/test/exact.comp)
//! with the validation layer on: the rounding residue of a square and the sphere test's
//! |f|^2 - r^2, held bit for bit against the same steps on the CPU with a fused
//! multiply-add (`mul_add`, exact there), and against known answers. A driver whose
//! fma() is not fused (llvmpipe in Mesa 22.3 computes it as a rounded product plus the
//! addend) fails here if the kernels lean on fma().

mod common;

use std::sync::Arc;

use paprsek::gpu::kernels::kernel;
use paprsek::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, DescriptorSet, DeviceFeatures, KernelCode,
    MemoryLocation,
};

/// The steps of exact.glsl in `$real`, with the residue from `mul_add`.
macro_rules! twins {
    ($module:ident, $real:ty) => {
        mod $module {
            pub fn residue(x: $real, square: $real) -> $real {
                x.mul_add(x, -square)
            }

            pub fn squares_minus(f: [$real; 3], r: $real) -> $real {
                let squares = f.map(|x| x * x);
                let errors = [0, 1, 2].map(|i| residue(f[i], squares[i]));
                let rr = r * r;
                let err_r = residue(r, rr);
                let largest = squares[0].max(squares[1].max(squares[2]));
                let rest = squares[0] + squares[1] + squares[2] - largest;
                let head = (largest - rr) + rest;
                head + ((errors[0] + errors[1] + errors[2]) - err_r)
            }
        }
    };
}
twins!(single, f32);
twins!(double, f64);

/// A deterministic stream of numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A magnitude spread over many binades, from 10^lo to 10^hi, of either sign.
    fn spread(&mut self, lo: f64, hi: f64) -> f64 {
        let sign = if self.next() < 0.5 { -1.0 } else { 1.0 };
        sign * 10f64.powf(lo + (hi - lo) * self.next())
    }
}

/// Cases (f.xyz, r) where |f| and r nearly cancel, which is what the sphere test meets,
/// over magnitudes from 10^-6 to 10^12; all squares stay in the normal range.
fn cases(n: usize) -> Vec<[f64; 4]> {
    let mut rng = Lcg(0x5eed);
    (0..n)
        .map(|i| {
            let scale = rng.spread(-6.0, 12.0).abs();
            let f = [0, 1, 2].map(|_| scale * rng.spread(-3.0, 0.0));
            let length = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            // Every fourth case far from cancelling, the rest within 10^-9 to 10^-1.
            let r = if i % 4 == 0 {
                length * rng.next()
            } else {
                length * (1.0 + rng.spread(-9.0, -1.0))
            };
            [f[0], f[1], f[2], r]
        })
        .collect()
}

/// exact.comp's device: its layout takes one u32 of push constants.
type Device = common::Kernels;

impl Device {
    fn new(float64: bool) -> Device {
        let features = DeviceFeatures {
            float64,
            ..DeviceFeatures::default()
        };
        Device::open(features, 4)
    }

    /// Runs exact.comp's `variant` over `values` (pairs of entries of 4 reals, `real_bytes`
    /// each: a case, then room for its answers) and returns the buffer as the GPU left it.
    fn run(&mut self, variant: &str, values: &[u8], cases: u32) -> Vec<u8> {
        let k = kernel("test/exact", variant).unwrap();
        let pipeline = ComputePipeline::new(
            &self.ctx,
            &self.layout,
            &self.cache,
            KernelCode {
                name: k.name,
                spirv: k.spirv,
            },
            &[],
        )
        .unwrap();
        let mut buffer = Buffer::new(
            &self.ctx,
            &BufferDesc {
                name: "exact cases",
                size: values.len() as u64,
                usage: vk::BufferUsageFlags::STORAGE_BUFFER,
                location: MemoryLocation::GpuToCpu,
            },
        )
        .unwrap();
        buffer.write(values).unwrap();
        let buffer = Arc::new(buffer);
        let set = DescriptorSet::new(&self.ctx, &self.layout, &[(0, &buffer)]).unwrap();
        let r = &mut self.recorder;
        r.begin().unwrap();
        r.dispatch(
            &pipeline,
            &set,
            &cases.to_ne_bytes(),
            [cases.div_ceil(64), 1, 1],
        )
        .unwrap();
        r.barrier(Access::COMPUTE_READ_WRITE, Access::HOST_READ)
            .unwrap();
        r.submit_and_wait().unwrap();
        let errors = self.ctx.take_validation_errors();
        assert!(
            errors.is_empty(),
            "validation errors:\n{}",
            errors.join("\n")
        );
        buffer.read().unwrap().to_vec()
    }
}

/// An eye 1 above the top of a sphere of radius 10^5: |f|^2 - r^2 = 100001^2 - 10^10 =
/// 200001 exactly, where the rounded squares alone give 199680; the square's residue is
/// 10000200001 - 10000199680 = 321.
const EYE_ABOVE_HUGE_SPHERE: [f64; 4] = [0.0, -100001.0, 0.0, 1e5];

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn float32_residues_and_differences_of_squares_are_exact_on_the_device() {
    let mut all = vec![EYE_ABOVE_HUGE_SPHERE, [-100001.0, 0.0, 0.0, 1e5]];
    all.extend(cases(4096));
    let cases: Vec<[f32; 4]> = all.iter().map(|c| c.map(|x| x as f32)).collect();
    let values: Vec<[f32; 4]> = cases.iter().flat_map(|&c| [c, [0.0; 4]]).collect();
    let mut device = Device::new(false);
    let out = device.run("", bytemuck::cast_slice(&values), cases.len() as u32);
    let out: &[[f32; 4]] = bytemuck::cast_slice(&out);
    let answers: Vec<[f32; 4]> = out.iter().skip(1).step_by(2).copied().collect();
    assert_eq!(
        answers[0][0], 200001.0,
        "|f|^2 - r^2 for the eye above the sphere"
    );
    assert_eq!(answers[1][1], 321.0, "the residue of 100001^2");
    let mut wrong = Vec::new();
    for (c, a) in cases.iter().zip(&answers) {
        let f = [c[0], c[1], c[2]];
        let expected = [
            single::squares_minus(f, c[3]),
            single::residue(c[0], c[0] * c[0]),
        ];
        if a[0].to_bits() != expected[0].to_bits() || a[1].to_bits() != expected[1].to_bits() {
            wrong.push(format!("{c:?}: device {:?}, exact {expected:?}", &a[..2]));
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} cases differ from the exact steps, first: {}",
        wrong.len(),
        cases.len(),
        wrong[0]
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn float64_residues_and_differences_of_squares_are_exact_on_the_device() {
    if !Device::new(false).ctx.info.features.float64 {
        eprintln!("this device has no shaderFloat64: nothing to run");
        return;
    }
    let mut all = vec![EYE_ABOVE_HUGE_SPHERE, [-100001.0, 0.0, 0.0, 1e5]];
    // 10^15 + 1 above a sphere of radius 10^15: 2 10^15 + 1, which the rounded squares
    // lose in float64 as 200001 is lost in float32.
    all.push([0.0, -1.000_000_000_000_001e15, 0.0, 1e15]);
    all.extend(cases(4096).into_iter().map(|c| c.map(|x| x * 1e3)));
    let values: Vec<[f64; 4]> = all.iter().flat_map(|&c| [c, [0.0; 4]]).collect();
    let mut device = Device::new(true);
    let out = device.run("f64", bytemuck::cast_slice(&values), all.len() as u32);
    let out: &[[f64; 4]] = bytemuck::cast_slice(&out);
    let answers: Vec<[f64; 4]> = out.iter().skip(1).step_by(2).copied().collect();
    assert_eq!(answers[0][0], 200001.0);
    assert_eq!(answers[1][1], 0.0, "100001^2 is exact in float64");
    assert_eq!(answers[2][0], 2_000_000_000_000_001.0);
    let wrong: Vec<String> = all
        .iter()
        .zip(&answers)
        .filter(|(c, a)| {
            let expected = [
                double::squares_minus([c[0], c[1], c[2]], c[3]),
                double::residue(c[0], c[0] * c[0]),
            ];
            a[0].to_bits() != expected[0].to_bits() || a[1].to_bits() != expected[1].to_bits()
        })
        .map(|(c, a)| format!("{c:?}: device {:?}", &a[..2]))
        .collect();
    assert!(
        wrong.is_empty(),
        "{} of {} cases differ from the exact steps, first: {}",
        wrong.len(),
        all.len(),
        wrong[0]
    );
}
