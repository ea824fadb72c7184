//! What the picture tests share (`tests/svg_corpus.rs`, `tests/glyphs.rs`, and for its
//! renderer `tests/fill.rs`, `tests/strokes.rs`): the
//! comparison with resvg's pictures, resvg's picture of a document, a validated
//! renderer, and the side-by-side report.
//!
//! The metric ([`compare`]): a pixel is *wrong* when some channel of its premultiplied
//! RGBA differs by more than [`CHANNEL_TOLERANCE`] from every pixel of the other
//! picture's 3 × 3 neighbourhood of it, either way round (so a thin line one picture
//! lacks counts as much as a shape). Anti-aliasing alone never does that: 4×
//! multisampling and resvg's analytic coverage disagree by at most about a third of
//! full coverage on an edge pixel, and an edge that moves by under a pixel finds its
//! match next door. A missing, extra or misplaced shape does: its pixels differ fully
//! from all around them. A picture passes when at most [`WRONG_SHARE`] of its pixels are
//! wrong and no 8-connected region of wrong pixels is larger than [`LARGEST_REGION`]
//! pixels.
#![allow(dead_code)] // each test binary uses its own part

use curvetess::gpu::{ContextOptions, GpuContext};
use curvetess::render::Renderer;
use std::path::Path;
use std::sync::Arc;

/// A channel difference (of 255) that anti-aliasing alone stays within.
pub const CHANNEL_TOLERANCE: u8 = 96;
/// The share of wrong pixels a picture may have.
pub const WRONG_SHARE: f64 = 0.01;
/// The largest 8-connected region of wrong pixels a picture may have.
pub const LARGEST_REGION: usize = 4;

/// How one picture compares with resvg's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Comparison {
    /// Wrong pixels (see the module's doc).
    pub wrong: usize,
    /// Pixels of the picture.
    pub pixels: usize,
    /// The largest 8-connected region of wrong pixels.
    pub largest_region: usize,
    /// Pixels with a channel more than 32 off resvg's at the same place (reported, not
    /// judged: anti-aliasing alone makes many).
    pub differing: usize,
    /// The largest channel difference at the same place.
    pub max_difference: u8,
}

impl Comparison {
    pub fn passes(&self) -> bool {
        (self.wrong as f64) <= WRONG_SHARE * self.pixels as f64
            && self.largest_region <= LARGEST_REGION
    }

    /// How bad it is, for ordering the report.
    pub fn badness(&self) -> usize {
        (self.largest_region * 1000 + self.wrong) * 1000 + self.differing
    }
}

/// Compares premultiplied RGBA pictures of `width` × `height`.
pub fn compare(ours: &[u8], theirs: &[u8], width: usize, height: usize) -> Comparison {
    compare_within(ours, theirs, width, height, CHANNEL_TOLERANCE)
}

/// [`compare`] with another channel tolerance.
pub fn compare_within(
    ours: &[u8],
    theirs: &[u8],
    width: usize,
    height: usize,
    tolerance: u8,
) -> Comparison {
    let at = |img: &[u8], x: usize, y: usize| -> [u8; 4] {
        let i = (y * width + x) * 4;
        [img[i], img[i + 1], img[i + 2], img[i + 3]]
    };
    // Whether pixel (x, y) of `a` has a match in `b`'s 3 × 3 neighbourhood of it.
    let matched = |a: &[u8], b: &[u8], x: usize, y: usize| {
        let mine = at(a, x, y);
        (-1..=1isize).any(|dy| {
            (-1..=1isize).any(|dx| {
                let (nx, ny) = (x as isize + dx, y as isize + dy);
                (0..width as isize).contains(&nx) && (0..height as isize).contains(&ny) && {
                    let other = at(b, nx as usize, ny as usize);
                    mine.iter()
                        .zip(other)
                        .all(|(&p, q)| p.abs_diff(q) <= tolerance)
                }
            })
        })
    };
    // Both ways: a pixel ours has that resvg's lacks nearby, or the other way round (a
    // thin line one of them left out).
    let mut wrong = vec![false; width * height];
    for y in 0..height {
        for x in 0..width {
            wrong[y * width + x] = !matched(ours, theirs, x, y) || !matched(theirs, ours, x, y);
        }
    }
    // The largest 8-connected region, by flood fill.
    let mut seen = vec![false; width * height];
    let mut largest = 0;
    for start in 0..width * height {
        if !wrong[start] || seen[start] {
            continue;
        }
        let mut stack = vec![start];
        seen[start] = true;
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = ((i % width) as isize, (i / width) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if (0..width as isize).contains(&nx) && (0..height as isize).contains(&ny) {
                        let j = ny as usize * width + nx as usize;
                        if wrong[j] && !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        largest = largest.max(size);
    }
    let same_place = ours.chunks(4).zip(theirs.chunks(4)).map(|(a, b)| {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0)
    });
    Comparison {
        wrong: wrong.iter().filter(|&&w| w).count(),
        pixels: width * height,
        largest_region: largest,
        differing: same_place.clone().filter(|&d| d > 32).count(),
        max_difference: same_place.max().unwrap_or(0),
    }
}

/// resvg's picture of `data` at `width` × `height`, fitted as `ShapeScene::fit` fits it,
/// premultiplied RGBA.
pub fn resvg_picture(data: &[u8], width: u32, height: u32) -> Vec<u8> {
    let tree = resvg::usvg::Tree::from_data(data, &Default::default(), &Default::default())
        .expect("resvg parses what curvetess parsed");
    let size = tree.size();
    let scale = (width as f32 / size.width()).min(height as f32 / size.height());
    let transform = resvg::tiny_skia::Transform::from_row(
        scale,
        0.0,
        0.0,
        scale,
        (width as f32 - size.width() * scale) / 2.0,
        (height as f32 - size.height() * scale) / 2.0,
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(width, height).expect("a pixmap");
    resvg::render(&tree, transform, &mut pixmap.as_mut());
    pixmap.data().to_vec()
}

/// One picture compared: its name, its size (square), both pictures.
pub struct Compared {
    /// What it shows.
    pub name: String,
    /// Its width and height.
    pub size: u32,
    /// How it compares.
    pub comparison: Comparison,
    /// Ours, premultiplied RGBA.
    pub ours: Vec<u8>,
    /// resvg's.
    pub theirs: Vec<u8>,
}

/// A renderer on a validated context; fails (never skips) without a device.
pub fn renderer() -> Renderer {
    let ctx = GpuContext::new(&ContextOptions {
        device: None,
        validation: Some(true),
        ..Default::default()
    })
    .unwrap_or_else(|e| {
        panic!("these tests need a Vulkan device (lavapipe: mesa-vulkan-drivers): {e}")
    });
    assert!(
        ctx.validation_enabled(),
        "the validation layer (vulkan-validationlayers)"
    );
    Renderer::new(Arc::new(ctx)).expect("a renderer")
}

/// Writes ours | resvg's side by side, 4× enlarged, unpremultiplied over white.
pub fn write_report(dir: &Path, name: &str, size: u32, ours: &[u8], theirs: &[u8]) {
    let zoom = 4;
    let (w, h) = (size * 2 * zoom + zoom, size * zoom);
    let mut img = image::RgbImage::new(w, h);
    for (panel, pixels) in [ours, theirs].into_iter().enumerate() {
        for y in 0..size {
            for x in 0..size {
                let i = ((y * size + x) * 4) as usize;
                // Premultiplied over white: c + (1 - a)·255.
                let over = |c: u8| (c as u32 + 255 - pixels[i + 3] as u32).min(255) as u8;
                let rgb = image::Rgb([over(pixels[i]), over(pixels[i + 1]), over(pixels[i + 2])]);
                for dy in 0..zoom {
                    for dx in 0..zoom {
                        let px = panel as u32 * (size * zoom + zoom) + x * zoom + dx;
                        img.put_pixel(px, y * zoom + dy, rgb);
                    }
                }
            }
        }
    }
    std::fs::create_dir_all(dir).unwrap();
    img.save(dir.join(format!("{}-{size}.png", name.replace('/', "_"))))
        .unwrap();
}
