//! What a frame gives back: the picture, its sizes and where the time went.

/// Seconds spent in each part of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTimings {
    /// Host: framing, sample counts, overlay.
    pub setup_s: f64,
    /// Host: [`crate::gpu::Tessellator::prepare`] (packing, upload, output buffers, descriptor sets);
    /// with adaptive sampling the whole adaptive tessellation, its GPU passes included.
    pub tessellator_prepare_s: f64,
    /// Host: layers, chunks, uploads, command recording.
    pub record_s: f64,
    /// GPU (timestamps): the tessellation dispatches. `None` with adaptive sampling, whose
    /// passes run in their own submissions, waited for within `tessellator_prepare_s`.
    pub tessellate_s: Option<f64>,
    /// GPU: stroke expansion.
    pub expand_s: Option<f64>,
    /// GPU: the render passes (vertex processing, rasterisation, blending).
    pub raster_s: Option<f64>,
    /// GPU: the resolve into the host buffer.
    pub resolve_s: Option<f64>,
    /// Host: submit until the fence signalled.
    pub gpu_wall_s: f64,
    /// Host: copying the pixels out of the mapped buffer.
    pub readback_s: f64,
}

impl FrameTimings {
    /// GPU time of drawing: expansion, render passes, resolve.
    pub fn draw_s(&self) -> Option<f64> {
        Some(self.expand_s? + self.raster_s? + self.resolve_s?)
    }

    /// The GPU phases from a frame's timestamps (in ticks of `period_ns` nanoseconds):
    /// before and after the tessellation, after each of the `rounds` rounds' expansion and
    /// render pass, after the resolve.
    pub(super) fn set_from_timestamps(&mut self, stamps: &[u64], rounds: usize, period_ns: f32) {
        debug_assert_eq!(stamps.len(), 3 + 2 * rounds);
        let secs = |a: u64, b: u64| b.wrapping_sub(a) as f64 * period_ns as f64 * 1e-9;
        self.tessellate_s = Some(secs(stamps[0], stamps[1]));
        let (mut expand, mut raster) = (0.0, 0.0);
        let mut prev = stamps[1];
        for r in 0..rounds {
            let (expanded, drawn) = (stamps[2 + 2 * r], stamps[3 + 2 * r]);
            expand += secs(prev, expanded);
            raster += secs(expanded, drawn);
            prev = drawn;
        }
        self.expand_s = Some(expand);
        self.raster_s = Some(raster);
        self.resolve_s = Some(secs(prev, stamps[2 + 2 * rounds]));
    }

    /// The GPU phases from a profiled frame's host-timed submissions: the tessellation,
    /// then each round's expansion and render pass, then the resolve.
    pub(super) fn set_from_phases(&mut self, phases: &[f64], rounds: usize) {
        debug_assert_eq!(phases.len(), 2 + 2 * rounds);
        self.tessellate_s = Some(phases[0]);
        self.expand_s = Some((0..rounds).map(|r| phases[1 + 2 * r]).sum());
        self.raster_s = Some((0..rounds).map(|r| phases[2 + 2 * r]).sum());
        self.resolve_s = phases.last().copied();
        self.gpu_wall_s = phases.iter().sum();
    }
}

/// Sizes of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Vertices the tessellator produced.
    pub curve_vertices: u64,
    /// Stroke slots (one per stroked polyline vertex).
    pub stroke_slots: u64,
    /// Triangles and line segments submitted.
    pub primitives: u64,
    /// Stroke-expansion dispatches.
    pub chunks: u32,
    /// Render passes.
    pub rounds: u32,
    /// Samples per pixel.
    pub samples_per_pixel: u32,
}

/// A finished picture: RGBA8, sRGB, straight alpha, top row first.
#[derive(Clone, Debug)]
pub struct RenderedImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width · height · 4` bytes.
    pub pixels: Vec<u8>,
    /// Where the time went.
    pub timings: FrameTimings,
    /// How big the frame was.
    pub stats: FrameStats,
    /// With [`super::Sampling::Adaptive`]: curves that did not get the tolerance (a piece needed
    /// more than [`crate::adaptive::MAX_SEGMENTS_PER_PIECE`] segments).
    pub clamped: Vec<usize>,
    /// With [`super::Sampling::Tolerance`]: the first curve whose corners lie on no grid
    /// of uniform samples, when the frame was drawn with adaptive samples because of it
    /// (see [`super::Sampling::Tolerance`]).
    pub adaptive_for_corners: Option<usize>,
}

impl RenderedImage {
    /// The pixel at column `x`, row `y` (from the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y as usize) * self.width as usize + x as usize) * 4;
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }

    /// The picture as a PNG file's bytes.
    #[cfg(feature = "png")]
    pub fn to_png(&self) -> Result<Vec<u8>, super::RenderError> {
        use image::ImageEncoder;
        use image::codecs::png::{CompressionType, FilterType, PngEncoder};
        let mut out = Vec::new();
        PngEncoder::new_with_quality(&mut out, CompressionType::Best, FilterType::Adaptive)
            .write_image(
                &self.pixels,
                self.width,
                self.height,
                image::ExtendedColorType::Rgba8,
            )
            .map_err(|e| super::RenderError::Encode(e.to_string()))?;
        Ok(out)
    }

    /// Writes the PNG atomically (a temporary file renamed into place).
    #[cfg(feature = "png")]
    pub fn save_png(&self, path: &std::path::Path) -> Result<(), super::RenderError> {
        use std::io::Write;
        let bytes = self.to_png()?;
        crate::output::write_atomically(path, |w| w.write_all(&bytes))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_split_into_phases() {
        // Two rounds; ticks of 2 ns.
        let stamps = [100, 110, 130, 160, 161, 171, 200];
        let mut t = FrameTimings::default();
        t.set_from_timestamps(&stamps, 2, 2.0);
        let close = |a: Option<f64>, b: f64| assert!((a.unwrap() - b).abs() < 1e-15, "{a:?} {b}");
        close(t.tessellate_s, 20e-9);
        close(t.expand_s, (40.0 + 2.0) * 1e-9);
        close(t.raster_s, (60.0 + 20.0) * 1e-9);
        close(t.resolve_s, 58e-9);
        close(t.draw_s(), (42.0 + 80.0 + 58.0) * 1e-9);
        // A wrapped counter still gives the elapsed ticks.
        let mut w = FrameTimings::default();
        w.set_from_timestamps(&[u64::MAX, 4, 5, 6, 7], 1, 1.0);
        close(w.tessellate_s, 5e-9);
    }

    #[test]
    fn profiled_phases_sum_per_kind() {
        let mut t = FrameTimings::default();
        t.set_from_phases(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 2);
        assert_eq!(t.tessellate_s, Some(1.0));
        assert_eq!(t.expand_s, Some(6.0));
        assert_eq!(t.raster_s, Some(8.0));
        assert_eq!(t.resolve_s, Some(6.0));
        assert_eq!(t.gpu_wall_s, 21.0);
    }
}
