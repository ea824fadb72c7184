//! What a picture shows and from where: each curve's style, the overlay the options ask
//! for, and the projection fitted to both (or the given view or camera).

use super::framing::{Aabb, Projection};
use super::options::{Join, RenderOptions, ResolvedStyle};
use super::overlay::{MarkerSizes, Overlay};
use crate::Curve;
use glam::DVec3;

/// Scenes with at most this many curves are framed by sampling them; larger ones by the
/// control points of their Bézier pieces.
const SAMPLED_BOUNDS_MAX_CURVES: usize = 4096;
/// Samples per curve for framing.
const BOUNDS_SAMPLES: usize = 129;

/// The perspective camera `render` frames on `curves` (without overlays) for a
/// `width`×`height` image.
pub fn scene_camera(
    curves: &[Curve],
    camera: &super::Camera,
    width: u32,
    height: u32,
) -> Projection {
    Projection::camera_fit(&scene_points(curves), camera, width, height)
}

/// The projection [`super::Renderer::render`] draws `curves` with under `options` (framed on the
/// curves and the overlay the options show), e.g. for [`super::sampling::model_tolerances`].
pub fn image_projection(curves: &[Curve], options: &RenderOptions) -> Projection {
    frame_layout(curves, options).2
}

/// Each curve's style, the overlay `options` show, and the projection of the picture.
pub(super) fn frame_layout(
    curves: &[Curve],
    options: &RenderOptions,
) -> (Vec<ResolvedStyle>, Overlay, Projection) {
    let styles: Vec<ResolvedStyle> = (0..curves.len()).map(|i| options.style(i)).collect();
    let overlay = Overlay::build(curves, &styles, options.hull_color);
    let proj = projection(curves, &overlay, options);
    (styles, overlay, proj)
}

/// The projection of a picture: the given view, else a camera for 3D scenes, else the
/// view fitted to the curves and the overlay.
fn projection(curves: &[Curve], overlay: &Overlay, options: &RenderOptions) -> Projection {
    let (w, h) = (options.width, options.height);
    if let Some(v) = &options.view {
        return Projection::view(v, w, h);
    }
    let mut points = scene_points(curves);
    points.extend_from_slice(&overlay.points);
    points.extend(overlay.markers.iter().map(|m| m.at));
    points.extend(overlay.hulls.iter().flat_map(|(p, _)| p.iter().copied()));
    if curves.iter().any(|c| c.dim() == 3) {
        return Projection::camera_fit(&points, &options.camera, w, h);
    }
    let mut bounds = Aabb::EMPTY;
    for &p in &points {
        bounds.extend(p);
    }
    let stroke = options.stroke as f64;
    let sizes = MarkerSizes::for_stroke(stroke.max(1.0));
    let marker = if overlay.markers.is_empty() {
        0.0
    } else {
        sizes.disc.max(sizes.square)
    };
    // Miter tips reach up to miter_limit half widths from the curve.
    let reach = match options.join {
        Join::Round => 1.0,
        Join::Miter => options.miter_limit as f64,
    };
    let pad = 0.05 * w.min(h) as f64 + stroke * 0.5 * reach + marker;
    Projection::fit(&bounds, w, h, pad)
}

/// Points the curves pass near, for framing: samples of each curve (and its breakpoints)
/// for small scenes; for large ones the control points of the (rational) Bézier pieces,
/// whose convex hulls hold the curves.
fn scene_points(curves: &[Curve]) -> Vec<DVec3> {
    let mut points = Vec::new();
    if curves.len() <= SAMPLED_BOUNDS_MAX_CURVES {
        for c in curves {
            let (lo, hi) = c.domain();
            points.extend(c.breakpoints().into_iter().map(|t| c.eval(t)));
            points.extend(
                (0..BOUNDS_SAMPLES)
                    .map(|i| c.eval(lo + (hi - lo) * i as f64 / (BOUNDS_SAMPLES - 1) as f64)),
            );
        }
    } else {
        for c in curves {
            for piece in c.to_bezier_pieces().pieces {
                points.extend(piece.iter().map(|h| DVec3::new(h.x, h.y, h.z) / h.w));
            }
        }
    }
    points.retain(|p| p.is_finite());
    points
}
