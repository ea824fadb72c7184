//! The resolve of the multisampled target into the host-visible readback buffer, and its
//! CPU counterpart (`shaders/resolve.comp`): each pixel is the mean of its samples in
//! linear light, encoded to sRGB bytes, packed RGBA8 with red in the low byte, rows top
//! first, which is the layout the PNG writer takes.
//!
//! Why a compute pass and not `vkCmdResolveImage` and a copy: lavapipe runs the resolve as
//! a blit, 62–66 ms of a 1024×768 frame's 80 ms on the GPU (BENCHMARKS.md, start-up); the
//! kernel writes the readback buffer directly.
//!
//! [`plan_resolve`] decides the dispatches without a device: bands of pixels that one
//! storage-buffer binding holds, and the pixels per invocation.

use super::interface::ResolveParams;
use crate::shader_constants::{RESOLVE_MAX_RUN, RESOLVE_MAX_SAMPLES};

/// Invocations of one resolve workgroup (`local_size_x` of `shaders/resolve.comp`; a test
/// checks it against the reflected module).
pub const RESOLVE_WORKGROUP: u32 = 64;

/// Pixels per invocation on a CPU device (lavapipe): one invocation looping over a run is
/// its fast mapping (DESIGN.md). Other devices take one pixel per invocation, so adjacent
/// lanes write adjacent words.
pub const CPU_DEVICE_RUN: u32 = 64;

/// What the resolve plan depends on, from the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ResolveLimits {
    /// `maxStorageBufferRange`.
    pub max_storage_range: u64,
    /// `minStorageBufferOffsetAlignment` (a power of two).
    pub storage_offset_alignment: u64,
    /// `maxComputeWorkGroupCount[0]`.
    pub max_workgroups_x: u32,
    /// Pixels per invocation the device prefers ([`CPU_DEVICE_RUN`] or 1).
    pub preferred_run: u32,
}

/// One dispatch of the resolve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ResolveBand {
    /// Its push constants.
    pub params: ResolveParams,
    /// Byte offset of the band in the readback buffer (a multiple of the alignment).
    pub offset: u64,
    /// Bytes of the band.
    pub bytes: u64,
    /// Workgroups to dispatch.
    pub workgroups: u32,
}

/// Why a target cannot be resolved with these limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ResolvePlanError {
    /// More samples per pixel than the kernel reads.
    #[error("{samples} samples per pixel, more than the resolve's {RESOLVE_MAX_SAMPLES}")]
    TooManySamples {
        /// The samples asked for.
        samples: u32,
    },
    /// More pixels than 32-bit indices address.
    #[error("{pixels} pixels, more than the resolve's 32-bit indices address")]
    TooManyPixels {
        /// The pixels of the target.
        pixels: u64,
    },
    /// A device whose limits cannot hold even one aligned band.
    #[error("storage buffer range {range} bytes holds no band at alignment {alignment}")]
    NoBand {
        /// `maxStorageBufferRange`.
        range: u64,
        /// `minStorageBufferOffsetAlignment`.
        alignment: u64,
    },
}

/// The dispatches that resolve a `width` × `height` target of `samples` samples per pixel:
/// bands of whole pixels, each within one storage-buffer binding and starting at an
/// aligned offset, each dispatch within the workgroup limit.
pub fn plan_resolve(
    width: u32,
    height: u32,
    samples: u32,
    limits: &ResolveLimits,
) -> Result<Vec<ResolveBand>, ResolvePlanError> {
    if samples > RESOLVE_MAX_SAMPLES {
        return Err(ResolvePlanError::TooManySamples { samples });
    }
    let pixels = width as u64 * height as u64;
    // The kernel's indices (a band's pixels plus one run) stay within u32.
    if pixels > (u32::MAX - RESOLVE_MAX_RUN) as u64 {
        return Err(ResolvePlanError::TooManyPixels { pixels });
    }
    // A band's first pixel must sit at an aligned byte offset; offsets are 4 bytes a pixel.
    let align_pixels = limits.storage_offset_alignment.max(4) / 4;
    let by_range = limits.max_storage_range / 4 / align_pixels * align_pixels;
    let most_run = RESOLVE_MAX_RUN as u64;
    let by_workgroups = limits.max_workgroups_x as u64 * RESOLVE_WORKGROUP as u64 * most_run;
    let band_pixels = by_range.min(by_workgroups / align_pixels * align_pixels);
    if band_pixels == 0 {
        return Err(ResolvePlanError::NoBand {
            range: limits.max_storage_range,
            alignment: limits.storage_offset_alignment,
        });
    }
    let lanes = limits.max_workgroups_x as u64 * RESOLVE_WORKGROUP as u64;
    let mut bands = Vec::new();
    let mut first = 0u64;
    while first < pixels {
        let end = (first + band_pixels).min(pixels);
        let count = end - first;
        // The preferred run, longer where the workgroup limit asks for it.
        let run = (limits.preferred_run.clamp(1, RESOLVE_MAX_RUN) as u64)
            .max(count.div_ceil(lanes))
            .min(most_run);
        let invocations = count.div_ceil(run);
        bands.push(ResolveBand {
            params: ResolveParams {
                width,
                first_pixel: first as u32,
                pixel_end: end as u32,
                run: run as u32,
                samples,
                reserved: [0; 3],
            },
            offset: first * 4,
            bytes: count * 4,
            workgroups: invocations.div_ceil(RESOLVE_WORKGROUP as u64) as u32,
        });
        first = end;
    }
    Ok(bands)
}

/// The sRGB transfer function: linear light in [0, 1] to the encoded value, in f32 as the
/// kernel computes it.
pub fn encode_srgb(linear: f32) -> f32 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`encode_srgb`] for a stored byte, correctly rounded to f32: what a
/// fetch from an sRGB image gives (to within the driver's table), and the linear value of
/// a paint.
pub fn decode_srgb(byte: u8) -> f32 {
    let c = byte as f64 / 255.0;
    (if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

/// An encoded value in [0, 1] to its nearest byte.
fn to_byte(v: f32) -> u32 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5).floor() as u32
}

/// The resolve's bands for a target of `extent` with `samples` samples on `ctx`'s device.
pub fn device_resolve_bands(
    ctx: &crate::gpu::GpuContext,
    extent: ash::vk::Extent2D,
    samples: ash::vk::SampleCountFlags,
) -> Result<Vec<ResolveBand>, ResolvePlanError> {
    let info = ctx.info();
    let limits = ResolveLimits {
        max_storage_range: info.max_storage_buffer_range,
        storage_offset_alignment: info.min_storage_buffer_offset_alignment,
        max_workgroups_x: info.max_compute_work_group_count[0],
        preferred_run: if info.is_software() {
            CPU_DEVICE_RUN
        } else {
            1
        },
    };
    plan_resolve(extent.width, extent.height, samples.as_raw(), &limits)
}

/// The mean of a pixel's samples, summed in the kernel's order.
fn mean_of(samples: &[[f32; 4]]) -> [f32; 4] {
    let mut sum = [0f32; 4];
    for s in samples {
        for (acc, v) in sum.iter_mut().zip(s) {
            *acc += v;
        }
    }
    let n = samples.len().max(1) as f32;
    sum.map(|v| v / n)
}

/// One pixel as the kernel resolves it, from its samples as a fetch gives them (linear
/// RGBA): the packed RGBA8 word.
pub fn resolve_pixel(samples: &[[f32; 4]]) -> u32 {
    let mean = mean_of(samples);
    let [r, g, b] = [0, 1, 2].map(|c| to_byte(encode_srgb(mean[c])));
    r | (g << 8) | (b << 16) | (to_byte(mean[3]) << 24)
}

/// One pixel as the `RESOLVE_UNORM` kernel (the fill target's) resolves it: the mean of
/// the stored values, not encoded again.
pub fn resolve_pixel_unorm(samples: &[[f32; 4]]) -> u32 {
    let [r, g, b, a] = mean_of(samples).map(to_byte);
    r | (g << 8) | (b << 16) | (a << 24)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shaders;

    fn lavapipe() -> ResolveLimits {
        ResolveLimits {
            max_storage_range: 1 << 27,
            storage_offset_alignment: 16,
            max_workgroups_x: 65_535,
            preferred_run: CPU_DEVICE_RUN,
        }
    }

    /// Every pixel lies in exactly one band and one invocation's run, within the limits.
    fn check_covers(width: u32, height: u32, limits: &ResolveLimits) -> Vec<ResolveBand> {
        let bands = plan_resolve(width, height, 4, limits).unwrap();
        let mut next = 0u64;
        for b in &bands {
            let p = &b.params;
            assert_eq!(p.first_pixel as u64, next);
            assert!(p.pixel_end > p.first_pixel);
            assert_eq!(b.offset, p.first_pixel as u64 * 4);
            assert_eq!(b.offset % limits.storage_offset_alignment, 0);
            assert_eq!(b.bytes, (p.pixel_end - p.first_pixel) as u64 * 4);
            assert!(b.bytes <= limits.max_storage_range);
            assert!(b.workgroups >= 1 && b.workgroups <= limits.max_workgroups_x);
            assert!(p.run >= 1 && p.run <= RESOLVE_MAX_RUN);
            let lanes = b.workgroups as u64 * RESOLVE_WORKGROUP as u64;
            assert!(lanes * p.run as u64 >= (p.pixel_end - p.first_pixel) as u64);
            assert_eq!(p.width, width);
            next = p.pixel_end as u64;
        }
        assert_eq!(next, width as u64 * height as u64);
        bands
    }

    #[test]
    fn the_workgroup_size_is_the_kernels() {
        assert_eq!(
            shaders::RENDER_RESOLVE.workgroup_size,
            [RESOLVE_WORKGROUP, 1, 1]
        );
    }

    #[test]
    fn one_band_for_ordinary_targets() {
        let bands = check_covers(1024, 768, &lavapipe());
        assert_eq!(bands.len(), 1);
        assert_eq!(bands[0].params.run, CPU_DEVICE_RUN);
        assert_eq!(bands[0].workgroups, 1024 * 768 / 64 / 64);
        let gpu = ResolveLimits {
            preferred_run: 1,
            ..lavapipe()
        };
        let bands = check_covers(1920, 1080, &gpu);
        assert_eq!((bands.len(), bands[0].params.run), (1, 1));
        assert_eq!(bands[0].workgroups, (1920 * 1080u32).div_ceil(64));
    }

    #[test]
    fn large_targets_split_at_the_binding_range() {
        // 16384 × 8192 × 4 bytes = 512 MiB: four bands of 128 MiB.
        let bands = check_covers(16_384, 8_192, &lavapipe());
        assert_eq!(bands.len(), 4);
        // Odd sizes, a small range and a coarse alignment.
        let tight = ResolveLimits {
            max_storage_range: 1000,
            storage_offset_alignment: 256,
            max_workgroups_x: 3,
            preferred_run: 1,
        };
        let bands = check_covers(37, 29, &tight);
        assert!(bands.iter().all(|b| b.bytes <= 768), "{bands:?}");
        // Few workgroups: longer runs per invocation instead of more bands.
        let few = ResolveLimits {
            max_workgroups_x: 2,
            ..lavapipe()
        };
        let bands = check_covers(1024, 768, &few);
        assert!(bands.iter().all(|b| b.params.run > CPU_DEVICE_RUN));
    }

    #[test]
    fn impossible_targets_are_refused() {
        assert_eq!(
            plan_resolve(8, 8, 32, &lavapipe()),
            Err(ResolvePlanError::TooManySamples { samples: 32 })
        );
        assert!(matches!(
            plan_resolve(u32::MAX, 2, 4, &lavapipe()),
            Err(ResolvePlanError::TooManyPixels { .. })
        ));
        let none = ResolveLimits {
            max_storage_range: 8,
            storage_offset_alignment: 64,
            ..lavapipe()
        };
        assert!(matches!(
            plan_resolve(8, 8, 4, &none),
            Err(ResolvePlanError::NoBand { .. })
        ));
    }

    #[test]
    fn srgb_bytes_round_trip() {
        for byte in 0..=255u8 {
            assert_eq!(
                to_byte(encode_srgb(decode_srgb(byte))),
                byte as u32,
                "{byte}"
            );
        }
        // Known values: linear 0.5 is byte 188; byte 128 is linear 0.21586.
        assert_eq!(to_byte(encode_srgb(0.5)), 188);
        assert!((decode_srgb(128) - 0.215_860_5).abs() < 1e-7);
        assert_eq!(to_byte(encode_srgb(0.215_86)), 128);
    }

    #[test]
    fn a_pixel_is_the_mean_in_linear_light() {
        let white = [1.0; 4];
        let black = [0.0, 0.0, 0.0, 1.0];
        assert_eq!(resolve_pixel(&[white; 4]), u32::MAX);
        assert_eq!(resolve_pixel(&[black; 4]), 0xff00_0000);
        // Half covered: linear 0.5, not the encoded mean 128.
        let half = resolve_pixel(&[white, black, white, black]);
        assert_eq!(half, 0xff00_0000 | 188 << 16 | 188 << 8 | 188);
        // Alpha is linear: two of four samples transparent.
        let clear = [0.0; 4];
        assert_eq!(resolve_pixel(&[white, white, clear, clear]) >> 24, 128);
    }
}
