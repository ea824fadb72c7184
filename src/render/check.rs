//! What a render request must satisfy before a frame is planned.

use super::options::{RenderError, RenderOptions, Sampling};
use super::target::msaa_bytes;
use crate::Curve;
use crate::gpu::GpuContext;
use ash::vk;

/// Refuses what the renderer cannot draw, before anything is planned or allocated: no
/// curves, an image size of zero, beyond the device's limits or whose multisampled target
/// the device cannot allocate at once, stroke widths, miter limit, view, camera and
/// sampling out of range.
pub(super) fn check_request(
    ctx: &GpuContext,
    samples: vk::SampleCountFlags,
    (max_w, max_h): (u32, u32),
    curves: &[Curve],
    options: &RenderOptions,
) -> Result<(), RenderError> {
    let input = |m: String| Err(RenderError::Input(m));
    if curves.is_empty() {
        return input("nothing to draw: no curves".into());
    }
    if options.width == 0 || options.height == 0 {
        return input(format!(
            "image size {}×{}: width and height must be at least 1",
            options.width, options.height
        ));
    }
    if options.width > max_w || options.height > max_h {
        return input(format!(
            "image size {}×{}: this device renders at most {max_w}×{max_h}",
            options.width, options.height
        ));
    }
    check_target_fits(ctx, options.width, options.height, samples)?;
    if !(options.stroke.is_finite() && (0.0..=4096.0).contains(&options.stroke)) {
        return input(format!(
            "stroke width {}: must be from 0 (hairline) to 4096 pixels",
            options.stroke
        ));
    }
    if let Some((i, w)) = options
        .styles
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.width.map(|w| (i, w)))
        .find(|(_, w)| !(w.is_finite() && (0.0..=4096.0).contains(w)))
    {
        return input(format!(
            "styles[{i}]: stroke width {w}: must be from 0 (hairline) to 4096 pixels"
        ));
    }
    if !(options.miter_limit.is_finite() && options.miter_limit >= 1.0) {
        return input(format!(
            "miter limit {}: must be at least 1",
            options.miter_limit
        ));
    }
    if let Some(v) = &options.view {
        v.check().map_err(RenderError::Input)?;
    }
    let cam = &options.camera;
    if ![cam.azimuth_deg, cam.elevation_deg, cam.fov_y_deg]
        .iter()
        .all(|v| v.is_finite())
    {
        return input("camera angles must be finite".into());
    }
    match &options.sampling {
        Sampling::Counts(c) => {
            if c.len() != curves.len() {
                return input(format!(
                    "{} sample counts for {} curves",
                    c.len(),
                    curves.len()
                ));
            }
            if let Some(i) = c.iter().position(|&n| n < 2) {
                return input(format!(
                    "curves[{i}]: {} samples; at least 2 are needed",
                    c[i]
                ));
            }
        }
        Sampling::Tolerance(t) | Sampling::Adaptive(t) => {
            if !(t.is_finite() && *t >= 1e-3) {
                return input(format!("tolerance {t}: must be at least 0.001 pixels"));
            }
        }
    }
    Ok(())
}

/// Refuses a picture whose multisampled target (the largest single allocation) does not fit
/// the device's limit on one allocation, as the device sizes it (tiling padding too),
/// naming the largest square that does.
pub(super) fn check_target_fits(
    ctx: &GpuContext,
    width: u32,
    height: u32,
    samples: vk::SampleCountFlags,
) -> Result<(), RenderError> {
    let max_alloc = ctx.info().max_memory_allocation_size;
    let bytes = |w: u32, h: u32| {
        let extent = vk::Extent2D {
            width: w,
            height: h,
        };
        msaa_bytes(ctx, extent, samples)
    };
    let needed = bytes(width, height)?;
    if needed > max_alloc {
        // The largest square that fits, for the message.
        let (mut lo, mut hi) = (1u32, width.max(height));
        while lo < hi {
            let mid = hi - (hi - lo) / 2;
            if bytes(mid, mid)? <= max_alloc {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        return Err(RenderError::Input(format!(
            "image size {width}×{height}: its {}× multisampled target needs {needed} bytes, \
             more than this device allocates at once ({max_alloc}); {lo}×{lo} fits",
            samples.as_raw(),
        )));
    }
    Ok(())
}
