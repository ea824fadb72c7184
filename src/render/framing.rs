//! From world coordinates to the image: a 2D view rectangle (fitted to the scene by
//! default, or given), or a 3D perspective camera. Both become one `world_to_clip` matrix
//! (Vulkan clip space: y down, depth in [0, 1]) that the shaders apply; pixels are
//! `((clip.xy / clip.w) · 0.5 + 0.5) · (width, height)`, y growing downwards.

use super::options::{Camera, ViewRect};
use glam::{DMat4, DVec2, DVec3, DVec4};

/// An axis-aligned box; empty until a point is added.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest coordinates.
    pub min: DVec3,
    /// Largest coordinates.
    pub max: DVec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Aabb::EMPTY
    }
}

impl Aabb {
    /// The box with no points.
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    /// Grows the box to hold `p` (non-finite points are ignored).
    pub fn extend(&mut self, p: DVec3) {
        if p.is_finite() {
            self.min = self.min.min(p);
            self.max = self.max.max(p);
        }
    }

    /// The smallest box holding both.
    pub fn union(self, other: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Whether no point was added.
    pub fn is_empty(&self) -> bool {
        self.min.x.is_nan() || self.max.x.is_nan() || self.min.x > self.max.x
    }

    /// Centre (the origin when empty).
    pub fn centre(&self) -> DVec3 {
        if self.is_empty() {
            DVec3::ZERO
        } else {
            (self.min + self.max) * 0.5
        }
    }

    /// The eight corners (x varying fastest, then y, then z).
    pub fn corners(&self) -> [DVec3; 8] {
        std::array::from_fn(|k| {
            let pick = |bit: usize, lo: f64, hi: f64| if k & bit == 0 { lo } else { hi };
            DVec3::new(
                pick(1, self.min.x, self.max.x),
                pick(2, self.min.y, self.max.y),
                pick(4, self.min.z, self.max.z),
            )
        })
    }

    /// Edge lengths (zero when empty).
    pub fn size(&self) -> DVec3 {
        if self.is_empty() {
            DVec3::ZERO
        } else {
            self.max - self.min
        }
    }
}

/// The map from world coordinates to clip space and pixels of one image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// World `(x, y, z, 1)` to Vulkan clip space.
    pub world_to_clip: DMat4,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Points with clip `w` at or below this are behind the camera (0 for 2D views).
    pub near_w: f64,
    /// Whether this is a perspective camera (else an orthographic view of the xy plane).
    pub perspective: bool,
}

impl Projection {
    /// Maps `view` exactly onto the image: `(xmin, ymax)` is the top-left corner of the
    /// top-left pixel, `(xmax, ymin)` the bottom-right corner of the bottom-right pixel;
    /// z is ignored.
    pub fn view(view: &ViewRect, width: u32, height: u32) -> Projection {
        let sx = 2.0 / (view.xmax - view.xmin);
        let sy = -2.0 / (view.ymax - view.ymin);
        let world_to_clip = DMat4::from_cols(
            DVec4::new(sx, 0.0, 0.0, 0.0),
            DVec4::new(0.0, sy, 0.0, 0.0),
            DVec4::ZERO,
            DVec4::new(-1.0 - view.xmin * sx, 1.0 - view.ymin * sy, 0.0, 1.0),
        );
        Projection {
            world_to_clip,
            width,
            height,
            near_w: 0.0,
            perspective: false,
        }
    }

    /// The view rectangle that shows `bounds` (its xy extent) centred, at equal scale in x
    /// and y, with `pad_px` pixels free on every side. An empty box shows [-1, 1]²; a box
    /// flat in one direction is sized by the other.
    pub fn fit(bounds: &Aabb, width: u32, height: u32, pad_px: f64) -> Projection {
        Projection::view(&fitted_rect(bounds, width, height, pad_px), width, height)
    }

    /// A perspective camera looking at the centre of `bounds` from the camera's direction,
    /// at the smallest distance from which every corner of the box is in view (with a
    /// margin of 8 % of the field of view).
    pub fn camera(bounds: &Aabb, camera: &Camera, width: u32, height: u32) -> Projection {
        let corners: Vec<DVec3> = bounds
            .corners()
            .into_iter()
            .filter(|p| p.is_finite())
            .collect();
        Projection::camera_fit(&corners, camera, width, height)
    }

    /// A perspective camera looking at the centre of the points' bounding box from the
    /// camera's direction, at the smallest distance from which every point is in view
    /// (with a margin of 8 % of the field of view).
    pub fn camera_fit(points: &[DVec3], camera: &Camera, width: u32, height: u32) -> Projection {
        let mut bounds = Aabb::EMPTY;
        for &p in points {
            bounds.extend(p);
        }
        let centre = bounds.centre();
        let scale = 1.0 + centre.abs().max_element();
        let mut radius = bounds.size().length() * 0.5;
        if radius.is_nan() || radius <= 1e-12 * scale {
            radius = scale.max(1.0) * 0.5;
        }
        let aspect = width as f64 / height as f64;
        let fov_y = camera.fov_y_deg.clamp(1.0, 170.0).to_radians();
        // Tangents of the half fields of view, with 8 % of each left as margin.
        let ty = (fov_y * 0.5).tan() * 0.92;
        let tx = ty * aspect;
        let (az, el) = (
            camera.azimuth_deg.to_radians(),
            camera.elevation_deg.clamp(-89.9, 89.9).to_radians(),
        );
        let dir = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        // The nearest eye on the line centre + d·dir that sees every point: a point at
        // (x, y) across the view and z towards the eye needs
        // |x| ≤ tx·(d − z) and |y| ≤ ty·(d − z).
        let forward = -dir;
        let side = forward.cross(DVec3::Z).try_normalize().unwrap_or(DVec3::X);
        let up = side.cross(forward);
        let mut distance = 0.0f64;
        let mut nearest = f64::NEG_INFINITY;
        for &p in points.iter().chain(bounds.is_empty().then_some(&centre)) {
            let rel = p - centre;
            let (x, y, z) = (rel.dot(side), rel.dot(up), rel.dot(dir));
            distance = distance.max(x.abs() / tx + z).max(y.abs() / ty + z);
            nearest = nearest.max(z);
        }
        let distance = distance.max(nearest + radius * 0.25).max(radius * 0.5);
        let eye = centre + dir * distance;
        let view = look_at(eye, centre, DVec3::Z);
        let near = ((distance - nearest) * 0.5).max(distance * 0.01);
        let far = distance + radius * 1.5;
        let proj = perspective(fov_y, aspect, near, far);
        // The projection has y up; Vulkan's clip space has y down.
        let flip = DMat4::from_diagonal(DVec4::new(1.0, -1.0, 1.0, 1.0));
        Projection {
            world_to_clip: flip * proj * view,
            width,
            height,
            near_w: near * 0.5,
            perspective: true,
        }
    }

    /// Clip coordinates of a world point.
    pub fn clip(&self, p: DVec3) -> DVec4 {
        self.world_to_clip * p.extend(1.0)
    }

    /// Pixel position of a world point; `None` behind the camera.
    pub fn to_pixels(&self, p: DVec3) -> Option<DVec2> {
        let c = self.clip(p);
        if c.w <= self.near_w || c.w <= 0.0 {
            return None;
        }
        Some((DVec2::new(c.x, c.y) / c.w * 0.5 + 0.5) * self.size())
    }

    /// The model-space tolerance that keeps a curve whose (rational) Bézier control points
    /// span `bounds` within `tol_px` pixels on this image: `tol_px / L`, with `L` a bound on
    /// how much the projection stretches any displacement inside the box (the largest
    /// singular value of its Jacobian there). A curve and its chords stay inside the box
    /// (the convex hull of the control points, weights positive), and the projection maps
    /// segments in front of the camera to segments, so a polyline within `δ` of the curve
    /// in the model is within `L·δ` of it on the image. `None` when part of the box is not
    /// in front of the camera (`w` at or below [`Projection::near_w`]).
    ///
    /// With pixel rows `r_X`, `r_Y`, `r_W` (linear parts) the Jacobian at a point with clip
    /// `w` and pixel `p` is `([r_X; r_Y] − p·r_Wᵀ)/w`; over the box `w` is smallest at a
    /// corner and `p` stays in the convex hull of the corners' pixels, so
    /// `L = (‖[r_X; r_Y] − p_c·r_Wᵀ‖ + max_corner |p − p_c|·|r_W|) / min_corner w` for any
    /// `p_c` (here the corners' mean).
    pub fn model_tolerance(&self, bounds: &Aabb, tol_px: f64) -> Option<f64> {
        if bounds.is_empty() {
            return Some(f64::INFINITY);
        }
        let corners = bounds.corners();
        let mut pixels = Vec::with_capacity(8);
        let mut w_min = f64::INFINITY;
        for c in &corners {
            let h = self.pixel_homogeneous(c.extend(1.0));
            if !(h.z > self.near_w && h.z > 0.0) {
                return None;
            }
            w_min = w_min.min(h.z);
            pixels.push(DVec2::new(h.x, h.y) / h.z);
        }
        let centre = pixels.iter().copied().sum::<DVec2>() / 8.0;
        let spread = pixels
            .iter()
            .map(|p| (*p - centre).length())
            .fold(0.0, f64::max);
        // The linear parts of the pixel rows: images of the unit vectors (w = 0).
        let axes = [DVec4::X, DVec4::Y, DVec4::Z].map(|e| self.pixel_homogeneous(e));
        let r_x = DVec3::new(axes[0].x, axes[1].x, axes[2].x);
        let r_y = DVec3::new(axes[0].y, axes[1].y, axes[2].y);
        let r_w = DVec3::new(axes[0].z, axes[1].z, axes[2].z);
        let (a, b) = (r_x - r_w * centre.x, r_y - r_w * centre.y);
        // Largest singular value of the 2×3 matrix [a; b]: the larger eigenvalue of
        // [[a·a, a·b], [a·b, b·b]].
        let (aa, ab, bb) = (a.dot(a), a.dot(b), b.dot(b));
        let half = 0.5 * (aa - bb);
        let largest = (0.5 * (aa + bb) + (half * half + ab * ab).sqrt()).sqrt();
        let stretch = (largest + spread * r_w.length()) / w_min;
        Some(if stretch > 0.0 {
            tol_px / stretch
        } else {
            f64::INFINITY
        })
    }

    /// Image size in pixels.
    pub fn size(&self) -> DVec2 {
        DVec2::new(self.width as f64, self.height as f64)
    }

    /// Normalised device coordinates of a pixel position.
    pub fn pixels_to_ndc(&self, px: DVec2) -> [f32; 2] {
        let ndc = px / self.size() * 2.0 - 1.0;
        [ndc.x as f32, ndc.y as f32]
    }

    /// The matrix for the shaders (f32, column-major).
    pub fn matrix_f32(&self) -> [[f32; 4]; 4] {
        self.world_to_clip.as_mat4().to_cols_array_2d()
    }

    /// The image of a homogeneous world point `(w·x, w·y, w·z, w)` in homogeneous pixel
    /// coordinates `(X, Y, W)`, the pixel being `(X/W, Y/W)`. Linear, so a (rational) Bézier
    /// curve in the world is a rational Bézier curve in pixels with these control points.
    pub fn pixel_homogeneous(&self, h: DVec4) -> DVec3 {
        let c = self.world_to_clip * h;
        DVec3::new(
            (0.5 * c.x + 0.5 * c.w) * self.width as f64,
            (0.5 * c.y + 0.5 * c.w) * self.height as f64,
            c.w,
        )
    }
}

/// A right-handed view matrix: the eye at the origin looking down −z, `up` towards +y.
fn look_at(eye: DVec3, target: DVec3, up: DVec3) -> DMat4 {
    let f = (target - eye).normalize();
    let mut s = f.cross(up);
    if s.length_squared() < 1e-24 {
        s = f.cross(DVec3::Y);
    }
    let s = s.normalize();
    let u = s.cross(f);
    DMat4::from_cols(
        DVec4::new(s.x, u.x, -f.x, 0.0),
        DVec4::new(s.y, u.y, -f.y, 0.0),
        DVec4::new(s.z, u.z, -f.z, 0.0),
        DVec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// A right-handed perspective projection with depth in [0, 1] (`near` → 0, `far` → 1),
/// clip `w` the distance in front of the eye, y up.
fn perspective(fov_y: f64, aspect: f64, near: f64, far: f64) -> DMat4 {
    let f = 1.0 / (0.5 * fov_y).tan();
    let a = far / (near - far);
    DMat4::from_cols(
        DVec4::new(f / aspect, 0.0, 0.0, 0.0),
        DVec4::new(0.0, f, 0.0, 0.0),
        DVec4::new(0.0, 0.0, a, -1.0),
        DVec4::new(0.0, 0.0, near * a, 0.0),
    )
}

/// The rectangle [`Projection::fit`] maps onto the image.
pub fn fitted_rect(bounds: &Aabb, width: u32, height: u32, pad_px: f64) -> ViewRect {
    let (centre, size) = if bounds.is_empty() {
        (DVec2::ZERO, DVec2::splat(2.0))
    } else {
        (bounds.centre().truncate(), bounds.size().truncate())
    };
    let scale_of = |extent: f64, pixels: f64| {
        let free = (pixels - 2.0 * pad_px).max(pixels * 0.25).max(1.0);
        if extent > 0.0 {
            free / extent
        } else {
            f64::INFINITY
        }
    };
    let (w, h) = (width as f64, height as f64);
    let mut scale = scale_of(size.x, w).min(scale_of(size.y, h));
    if !scale.is_finite() {
        // A single point: one world unit across the smaller side.
        scale = w.min(h) / (1.0 + centre.abs().max_element()).max(1.0);
    }
    let half = DVec2::new(w, h) / (2.0 * scale);
    ViewRect {
        xmin: centre.x - half.x,
        ymin: centre.y - half.y,
        xmax: centre.x + half.x,
        ymax: centre.y + half.y,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `model_tolerance` bounds the stretch of every displacement inside the box: finite
    /// differences at random points and directions never exceed `tol_px / δ`.
    #[test]
    fn model_tolerance_bounds_the_projections_stretch() {
        let mut next = crate::test_uniforms(17);
        let mut scene = Aabb::EMPTY;
        scene.extend(DVec3::new(-1.0, -2.0, -0.5));
        scene.extend(DVec3::new(3.0, 1.0, 2.0));
        let view = ViewRect {
            xmin: 0.0,
            ymin: 0.0,
            xmax: 10.0,
            ymax: 1.0,
        };
        let projections = [
            Projection::camera(&scene, &Camera::default(), 640, 480),
            Projection::camera(
                &scene,
                &Camera {
                    azimuth_deg: 200.0,
                    elevation_deg: -40.0,
                    fov_y_deg: 60.0,
                },
                300,
                900,
            ),
            // Not the image's aspect: 64 pixels per unit in x, 480 in y.
            Projection::view(&view, 640, 480),
        ];
        for p in &projections {
            for _ in 0..50 {
                let lo = scene.min + (scene.max - scene.min) * DVec3::new(next(), next(), next());
                let size = (scene.max - scene.min) * 0.3 * DVec3::new(next(), next(), next());
                let mut b = Aabb::EMPTY;
                b.extend(lo);
                b.extend(lo + size);
                let delta = p.model_tolerance(&b, 1.0).expect("in front of the camera");
                for _ in 0..40 {
                    let x = b.min + (b.max - b.min) * DVec3::new(next(), next(), next());
                    let d = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
                    let eps = 1e-6 * (b.max - b.min).length().max(1e-3);
                    let (a, c) = (p.to_pixels(x).unwrap(), p.to_pixels(x + d * eps).unwrap());
                    let stretch = (c - a).length() / eps;
                    assert!(stretch * delta <= 1.0 + 1e-5, "{stretch} × {delta}");
                }
            }
        }
        // The anisotropic view is bounded by its larger scale, exactly.
        let mut b = Aabb::EMPTY;
        b.extend(DVec3::new(1.0, 0.2, 0.0));
        b.extend(DVec3::new(2.0, 0.4, 0.0));
        let delta = projections[2].model_tolerance(&b, 1.0).unwrap();
        assert!((delta - 1.0 / 480.0).abs() < 1e-12, "{delta}");
        // A box reaching behind the camera has no pixel tolerance.
        let mut behind = scene;
        behind.extend(DVec3::new(-1.0e3, 1.0e3, 0.0));
        behind.extend(DVec3::new(1.0e3, -1.0e3, 0.0));
        assert_eq!(projections[0].model_tolerance(&behind, 1.0), None);
    }

    #[test]
    fn a_view_maps_its_corners_to_the_image_corners() {
        let v = ViewRect {
            xmin: -2.0,
            ymin: 1.0,
            xmax: 6.0,
            ymax: 5.0,
        };
        let p = Projection::view(&v, 320, 240);
        let close = |a: DVec2, b: DVec2| (a - b).length() < 1e-9;
        assert!(close(
            p.to_pixels(DVec3::new(-2.0, 5.0, 0.0)).unwrap(),
            DVec2::ZERO
        ));
        assert!(close(
            p.to_pixels(DVec3::new(6.0, 1.0, 7.0)).unwrap(),
            DVec2::new(320.0, 240.0)
        ));
        assert!(close(
            p.to_pixels(DVec3::new(2.0, 3.0, 0.0)).unwrap(),
            DVec2::new(160.0, 120.0)
        ));
        // Homogeneous image of a weighted point is the same pixel.
        let h = p.pixel_homogeneous(DVec4::new(2.0 * 0.5, 3.0 * 0.5, 0.0, 0.5));
        assert!(close(
            DVec2::new(h.x / h.z, h.y / h.z),
            DVec2::new(160.0, 120.0)
        ));
    }

    #[test]
    fn fitting_keeps_the_aspect_and_the_padding() {
        let mut b = Aabb::EMPTY;
        b.extend(DVec3::new(0.0, 0.0, 0.0));
        b.extend(DVec3::new(4.0, 1.0, 0.0));
        let r = fitted_rect(&b, 400, 300, 20.0);
        // x is the limiting direction: 4 units over 360 pixels.
        let scale = 400.0 / (r.xmax - r.xmin);
        assert!((scale - 90.0).abs() < 1e-9);
        assert!(((r.ymax - r.ymin) * scale - 300.0).abs() < 1e-9);
        assert!(((r.xmin + r.xmax) * 0.5 - 2.0).abs() < 1e-12);
        // Flat and empty boxes still give a proper rectangle.
        let mut flat = Aabb::EMPTY;
        flat.extend(DVec3::new(0.0, 1.0, 0.0));
        flat.extend(DVec3::new(2.0, 1.0, 0.0));
        let r = fitted_rect(&flat, 100, 100, 10.0);
        assert!(r.xmax > r.xmin && r.ymax > r.ymin);
        let r = fitted_rect(&Aabb::EMPTY, 100, 50, 0.0);
        assert!(r.xmax > r.xmin && r.ymax > r.ymin);
    }

    #[test]
    fn the_camera_sees_the_whole_box() {
        let mut b = Aabb::EMPTY;
        b.extend(DVec3::new(-1.0, -2.0, 0.0));
        b.extend(DVec3::new(3.0, 1.0, 2.0));
        let p = Projection::camera(&b, &Camera::default(), 320, 240);
        let mut extent = 0.0f64;
        for i in 0..8 {
            let corner = DVec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            let px = p.to_pixels(corner).expect("in front of the camera");
            assert!(
                px.x > 0.0 && px.x < 320.0 && px.y > 0.0 && px.y < 240.0,
                "{px}"
            );
            extent = extent.max(
                ((px.x - 160.0) / 160.0)
                    .abs()
                    .max(((px.y - 120.0) / 120.0).abs()),
            );
            let c = p.clip(corner);
            assert!(c.z > 0.0 && c.z < c.w, "depth inside the clip volume");
        }
        // Tight: the outermost corner at the 8 % margin.
        assert!((extent - 0.92).abs() < 1e-6, "{extent}");
        // z is up: a point above the centre is higher in the image (smaller pixel y).
        let up = p.to_pixels(b.centre() + DVec3::Z).unwrap();
        let mid = p.to_pixels(b.centre()).unwrap();
        assert!(up.y < mid.y);
    }
}
