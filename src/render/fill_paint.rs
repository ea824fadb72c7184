//! The paints of fill layers: each layer's push constants ([`layer_params`]), the
//! gradient stops buffer ([`stop_records`]), and [`paint_at`], the CPU counterpart of
//! `shaders/render_fill.frag`, so that every pixel's paint can be checked without a device.

use super::interface::{FillParams, GradientStopRecord};
use crate::packing::fill::{FillLayer, LayerPaint, PlannedStop};
use crate::path::{GradientKind, Spread};
use crate::shader_constants::{
    FILL_PAINT_LINEAR, FILL_PAINT_RADIAL, FILL_PAINT_SOLID, FILL_SPREAD_PAD, FILL_SPREAD_REFLECT,
    FILL_SPREAD_REPEAT, RADIAL_FLAT,
};

/// The push constants of one layer: its cover rectangle (its bounds rounded out to whole
/// pixels and cut to the picture) and paint; `None` when the rectangle is empty.
pub fn layer_params(layer: &FillLayer, width: u32, height: u32) -> Option<FillParams> {
    let (w, h) = (width as f64, height as f64);
    let bounds = layer.bounds;
    let rect = [
        bounds[0].floor().clamp(0.0, w),
        bounds[1].floor().clamp(0.0, h),
        bounds[2].ceil().clamp(0.0, w),
        bounds[3].ceil().clamp(0.0, h),
    ];
    if !(rect[0] < rect[2] && rect[1] < rect[3]) {
        return None;
    }
    let mut params = FillParams {
        to_clip: to_clip(width, height),
        rect: rect.map(|v| v as f32),
        ..Default::default()
    };
    match &layer.paint {
        LayerPaint::Solid(colour) => {
            params.colour = *colour;
            params.paint[0] = FILL_PAINT_SOLID;
        }
        LayerPaint::Gradient(g) => {
            let [a, b, c, d, e, f] = g.from_pixels.0.map(|v| v as f32);
            params.from_pixels = [a, b, c, d];
            params.from_pixels_offset = [e, f, 0.0, 0.0];
            let kind = match g.kind {
                GradientKind::Linear { start, end } => {
                    params.geometry = [start[0], start[1], end[0], end[1]].map(|v| v as f32);
                    FILL_PAINT_LINEAR
                }
                GradientKind::Radial {
                    centre,
                    radius,
                    focus,
                    focus_radius,
                } => {
                    params.geometry =
                        [centre[0], centre[1], radius, focus_radius].map(|v| v as f32);
                    params.focus = [focus[0] as f32, focus[1] as f32, 0.0, 0.0];
                    FILL_PAINT_RADIAL
                }
            };
            let spread = match g.spread {
                Spread::Pad => FILL_SPREAD_PAD,
                Spread::Reflect => FILL_SPREAD_REFLECT,
                Spread::Repeat => FILL_SPREAD_REPEAT,
            };
            params.paint = [kind, spread, g.stops.start as u32, g.stops.len() as u32];
        }
    }
    Some(params)
}

/// The stops buffer's records of a plan's stops.
pub fn stop_records(stops: &[PlannedStop]) -> Vec<GradientStopRecord> {
    stops
        .iter()
        .map(|s| GradientStopRecord {
            colour: s.colour.map(|v| v as f32),
            offset: [s.offset as f32, 0.0, 0.0, 0.0],
        })
        .collect()
}

/// The CPU counterpart of `shaders/render_composite.frag` and its blend: a group's layer
/// pixel (the mean of its `samples`, premultiplied, in [0, 1]) at `opacity`, over
/// `below` (premultiplied).
///
/// ```
/// use curvetess::render::fill::composite_pixel;
/// // Opaque blue at half opacity over opaque white.
/// let p = composite_pixel(&[[0.0, 0.0, 1.0, 1.0]; 4], 0.5, [1.0; 4]);
/// assert_eq!(p, [0.5, 0.5, 1.0, 1.0]);
/// ```
pub fn composite_pixel(samples: &[[f32; 4]], opacity: f32, below: [f32; 4]) -> [f32; 4] {
    let n = samples.len().max(1) as f32;
    let mut sum = [0.0f32; 4];
    for s in samples {
        for (total, v) in sum.iter_mut().zip(s) {
            *total += v;
        }
    }
    let src = sum.map(|v| v / n * opacity);
    std::array::from_fn(|c| src[c] + below[c] * (1.0 - src[3]))
}

/// The CPU counterpart of `shaders/render_composite.frag` with `MASK`: how much of a
/// group's layer a mask's pixel (the mean of its `samples`, premultiplied) lets through,
/// in [0, 1], which the mask's step multiplies the layer by.
///
/// ```
/// use curvetess::path::MaskKind;
/// use curvetess::render::fill::mask_value;
/// // Half-transparent white: half by luminance as by alpha.
/// let white = [[0.5, 0.5, 0.5, 0.5]; 4];
/// assert!((mask_value(&white, MaskKind::Luminance) - 0.5).abs() < 1e-6);
/// assert_eq!(mask_value(&[[0.0, 0.0, 0.0, 1.0]], MaskKind::Luminance), 0.0);
/// assert_eq!(mask_value(&[[0.0, 0.0, 0.0, 1.0]], MaskKind::Alpha), 1.0);
/// ```
pub fn mask_value(samples: &[[f32; 4]], kind: crate::path::MaskKind) -> f32 {
    let mean = composite_pixel(samples, 1.0, [0.0; 4]);
    let value = match kind {
        crate::path::MaskKind::Luminance => 0.2126 * mean[0] + 0.7152 * mean[1] + 0.0722 * mean[2],
        crate::path::MaskKind::Alpha => mean[3],
    };
    value.clamp(0.0, 1.0)
}

/// The CPU counterpart of `shaders/render_fill.frag`: the premultiplied paint of the
/// pixel whose centre is `centre`, from the layer's push constants and the stops buffer.
pub fn paint_at(params: &FillParams, stops: &[GradientStopRecord], centre: [f32; 2]) -> [f32; 4] {
    let [kind, spread, first, count] = params.paint.map(|v| v as usize);
    if kind == FILL_PAINT_SOLID as usize {
        return params.colour;
    }
    let [ma, mb, mc, md] = params.from_pixels;
    let [p, q] = centre;
    let g = [
        ma * p + mc * q + params.from_pixels_offset[0],
        mb * p + md * q + params.from_pixels_offset[1],
    ];
    let dot = |u: [f32; 2], v: [f32; 2]| u[0] * v[0] + u[1] * v[1];
    let geo = params.geometry;
    let stops = &stops[first..first + count];
    let premultiply = |[r, g, b, a]: [f32; 4]| [r * a, g * a, b * a, a];
    let t = if kind == FILL_PAINT_LINEAR as usize {
        let d = [geo[2] - geo[0], geo[3] - geo[1]];
        let len2 = dot(d, d);
        if len2 <= 0.0 {
            // A gradient of zero length paints its last stop, whatever the spread.
            return premultiply(stops[count - 1].colour);
        }
        dot([g[0] - geo[0], g[1] - geo[1]], d) / len2
    } else {
        let f = [params.focus[0], params.focus[1]];
        let cd = [geo[0] - f[0], geo[1] - f[1]];
        let (fr, dr) = (geo[3], geo[2] - geo[3]);
        let pd = [g[0] - f[0], g[1] - f[1]];
        let a = dot(cd, cd) - dr * dr;
        let b = dot(pd, cd) + fr * dr;
        let c = dot(pd, pd) - fr * fr;
        // a is a difference of squares: below f32's rounding of them it is 0 (the focal
        // circle touches the end circle), and the one finite root is c / 2b.
        let t = if a.abs() <= RADIAL_FLAT as f32 * dot(cd, cd).max(dr * dr) {
            if b == 0.0 {
                return [0.0; 4];
            }
            c / (2.0 * b)
        } else {
            let disc = b * b - a * c;
            if disc < 0.0 {
                return [0.0; 4];
            }
            // The roots without cancellation: q / a and c / q.
            let q = b + disc.sqrt().copysign(b);
            let (t1, t2) = (q / a, if q != 0.0 { c / q } else { q / a });
            let t = t1.max(t2);
            if fr + t * dr < 0.0 { t1.min(t2) } else { t }
        };
        if fr + t * dr < 0.0 {
            return [0.0; 4];
        }
        t
    };
    let t = match spread as u32 {
        FILL_SPREAD_REFLECT => {
            let m = t.rem_euclid(2.0);
            if m > 1.0 { 2.0 - m } else { m }
        }
        FILL_SPREAD_REPEAT => t - t.floor(),
        _ => t.clamp(0.0, 1.0),
    };
    let colour = if t <= stops[0].offset[0] {
        stops[0].colour
    } else {
        stops
            .windows(2)
            .find(|w| t <= w[1].offset[0])
            .map(|w| {
                let span = w[1].offset[0] - w[0].offset[0];
                let u = if span > 0.0 {
                    (t - w[0].offset[0]) / span
                } else {
                    1.0
                };
                std::array::from_fn(|i| w[0].colour[i] + (w[1].colour[i] - w[0].colour[i]) * u)
            })
            .unwrap_or(stops[count - 1].colour)
    };
    premultiply(colour)
}

/// Pixel coordinates (y down) to clip space.
/// The push constants of a rectangle's draw without paint (a clip's step): the map of
/// `width` × `height` pixels to clip space; the rectangle is the caller's.
pub fn rect_params(width: u32, height: u32) -> FillParams {
    FillParams {
        to_clip: to_clip(width, height),
        ..Default::default()
    }
}

fn to_clip(width: u32, height: u32) -> [f32; 4] {
    [2.0 / width as f32, 2.0 / height as f32, -1.0, -1.0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::{FillRule, Transform};

    fn layer(bounds: [f64; 4], paint: LayerPaint) -> FillLayer {
        FillLayer {
            shape: 0,
            part: crate::packing::fill::LayerPart::Fill,
            rule: FillRule::NonZero,
            paint,
            subpaths: 0..1,
            bounds,
            stroke: None,
        }
    }

    #[test]
    fn cover_rectangles_round_out_and_stay_in_the_picture() {
        let colour = [0.5, 0.0, 0.0, 0.5];
        let solid = |bounds| layer(bounds, LayerPaint::Solid(colour));
        let p = layer_params(&solid([-3.5, 2.2, 10.1, 70.0]), 64, 48).unwrap();
        assert_eq!(p.rect, [0.0, 2.0, 11.0, 48.0]);
        assert_eq!(p.colour, colour);
        assert_eq!(paint_at(&p, &[], [3.0, 3.0]), colour);
        // Pixel (0, 0) is clip (-1, -1), pixel (64, 48) clip (1, 1).
        let clip = |x: f32, y: f32| {
            [
                x * p.to_clip[0] + p.to_clip[2],
                y * p.to_clip[1] + p.to_clip[3],
            ]
        };
        assert_eq!(clip(0.0, 0.0), [-1.0, -1.0]);
        assert_eq!(clip(64.0, 48.0), [1.0, 1.0]);
        assert!(layer_params(&solid([70.0, 0.0, 80.0, 10.0]), 64, 48).is_none());
        assert!(layer_params(&solid([5.0, 5.0, 5.0, 5.0]), 64, 48).is_none());
    }

    fn gradient_layer(kind: GradientKind, spread: Spread) -> (FillParams, Vec<GradientStopRecord>) {
        let stops = [
            PlannedStop {
                offset: 0.0,
                colour: [1.0, 0.0, 0.0, 1.0],
            },
            PlannedStop {
                offset: 0.5,
                colour: [0.0, 0.0, 1.0, 0.5],
            },
            PlannedStop {
                offset: 1.0,
                colour: [0.0, 1.0, 0.0, 1.0],
            },
        ];
        let paint = LayerPaint::Gradient(crate::packing::fill::LayerGradient {
            kind,
            spread,
            // Pixels are gradient units scaled by 2.
            from_pixels: Transform::scale_translate(0.5, 0.5, 0.0, 0.0),
            stops: 0..3,
        });
        (
            layer_params(&layer([0.0, 0.0, 64.0, 64.0], paint), 64, 64).unwrap(),
            stop_records(&stops),
        )
    }

    #[test]
    fn gradients_interpolate_unpremultiplied_and_spread_as_svg_says() {
        let close = |a: [f32; 4], b: [f32; 4]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
        let linear = GradientKind::Linear {
            start: [0.0, 0.0],
            end: [10.0, 0.0],
        };
        let (p, stops) = gradient_layer(linear, Spread::Pad);
        // Pixel x = 10 is gradient x = 5: the middle stop, premultiplied.
        assert!(close(
            paint_at(&p, &stops, [10.0, 7.0]),
            [0.0, 0.0, 0.5, 0.5]
        ));
        // A quarter: halfway from red to half-transparent blue, then premultiplied.
        assert!(close(
            paint_at(&p, &stops, [5.0, 0.0]),
            [0.375, 0.0, 0.375, 0.75]
        ));
        // Past the end: padded, reflected, repeated.
        assert!(close(
            paint_at(&p, &stops, [30.0, 0.0]),
            [0.0, 1.0, 0.0, 1.0]
        ));
        let (p, stops) = gradient_layer(linear, Spread::Reflect);
        assert!(close(
            paint_at(&p, &stops, [30.0, 0.0]),
            [0.0, 0.0, 0.5, 0.5]
        ));
        let (p, stops) = gradient_layer(linear, Spread::Repeat);
        assert!(close(
            paint_at(&p, &stops, [25.0, 0.0]),
            [0.375, 0.0, 0.375, 0.75]
        ));
        // Radial, focus at the centre: t is the distance over the radius.
        let radial = GradientKind::Radial {
            centre: [10.0, 10.0],
            radius: 8.0,
            focus: [10.0, 10.0],
            focus_radius: 0.0,
        };
        let (p, stops) = gradient_layer(radial, Spread::Pad);
        assert!(
            close(paint_at(&p, &stops, [20.0, 28.0]), [0.0, 0.0, 0.5, 0.5]),
            "t = 1/2"
        );
        assert!(
            close(paint_at(&p, &stops, [20.0, 20.0]), [1.0, 0.0, 0.0, 1.0]),
            "the centre"
        );
        // A focal point off centre: on the end circle t is 1 whichever way.
        let off = GradientKind::Radial {
            centre: [10.0, 10.0],
            radius: 8.0,
            focus: [13.0, 10.0],
            focus_radius: 0.0,
        };
        let (p, stops) = gradient_layer(off, Spread::Pad);
        for angle in [0.0f32, 1.0, 2.0, 3.0, 4.0, 5.0] {
            let at = [
                2.0 * (10.0 + 8.0 * angle.cos()),
                2.0 * (10.0 + 8.0 * angle.sin()),
            ];
            assert!(
                close(paint_at(&p, &stops, at), [0.0, 1.0, 0.0, 1.0]),
                "{angle}"
            );
        }
        assert!(
            close(paint_at(&p, &stops, [26.0, 20.0]), [1.0, 0.0, 0.0, 1.0]),
            "the focus"
        );
        // A focal point on the end circle (as f32 rounds it: a is a few ulps off 0): near
        // the focus t is near 0, not padded to 1 by a root that ran off.
        let (x, y) = (10.0 + 8.0 * 0.7f64.cos(), 10.0 + 8.0 * 0.7f64.sin());
        let edge = GradientKind::Radial {
            centre: [10.0, 10.0],
            radius: 8.0,
            focus: [x, y],
            focus_radius: 0.0,
        };
        let (p, stops) = gradient_layer(edge, Spread::Pad);
        let inside = [
            2.0 * (x as f32 - 0.3 * 0.7f32.cos()),
            2.0 * (y as f32 - 0.3 * 0.7f32.sin()),
        ];
        let colour = paint_at(&p, &stops, inside);
        assert!(colour[0] > 0.8 && colour[1] == 0.0, "{colour:?}");
        // A linear gradient of zero length paints its last stop under every spread.
        for spread in [Spread::Pad, Spread::Reflect, Spread::Repeat] {
            let zero = GradientKind::Linear {
                start: [3.0, 3.0],
                end: [3.0, 3.0],
            };
            let (p, stops) = gradient_layer(zero, spread);
            let c = paint_at(&p, &stops, [1.0, 9.0]);
            assert!(close(c, [0.0, 1.0, 0.0, 1.0]), "{spread:?}");
        }
    }
}
