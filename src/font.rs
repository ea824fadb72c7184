//! Glyph outlines from fonts and text set in them (feature `fonts`): TrueType
//! (quadratic) and CFF/CFF2 (cubic) outlines, composite glyphs included, through
//! ttf-parser; text shaped by rustybuzz (kerning, ligatures, marks), so the glyphs and
//! their positions are the font's own.
//!
//! Outlines come in pixels, y down: a font unit is `size_px / units_per_em` pixels, and
//! the baseline lies the font's ascender below the top of the page.
//!
//! ```no_run
//! let data = std::fs::read("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")?;
//! let font = curvetess::font::Font::new(&data, 0)?;
//! let page = font.text("Wave", 48.0, curvetess::path::Fill::default());
//! assert_eq!(page.shapes.len(), 4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::path::{Fill, Path, Point, Segment, Shape, ShapeScene, Subpath, Transform};
use rustybuzz::ttf_parser;
use thiserror::Error;

/// A font that could not be read.
#[derive(Debug, Error)]
pub enum FontError {
    /// The file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The data is not a font ttf-parser reads, or has no face of that index.
    #[error("the font data is not a font (or has no face {index}): {reason}")]
    Parse {
        /// The face asked for.
        index: u32,
        /// ttf-parser's reason.
        reason: String,
    },
}

/// A font face over borrowed data.
pub struct Font<'a> {
    face: rustybuzz::Face<'a>,
}

/// One glyph's outline in font units, y up.
struct Outline {
    path: Path,
}

impl ttf_parser::OutlineBuilder for Outline {
    fn move_to(&mut self, x: f32, y: f32) {
        self.path.subpaths.push(Subpath {
            start: [x as f64, y as f64],
            segments: Vec::new(),
            closed: false,
        });
    }

    fn line_to(&mut self, x: f32, y: f32) {
        self.push(Segment::Line {
            to: [x as f64, y as f64],
        });
    }

    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        self.push(Segment::Quad {
            ctrl: [x1 as f64, y1 as f64],
            to: [x as f64, y as f64],
        });
    }

    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        self.push(Segment::Cubic {
            ctrl1: [x1 as f64, y1 as f64],
            ctrl2: [x2 as f64, y2 as f64],
            to: [x as f64, y as f64],
        });
    }

    fn close(&mut self) {
        if let Some(last) = self.path.subpaths.last_mut() {
            last.closed = true;
        }
    }
}

impl Outline {
    fn push(&mut self, segment: Segment) {
        if let Some(last) = self.path.subpaths.last_mut() {
            last.segments.push(segment);
        }
    }
}

impl<'a> Font<'a> {
    /// Face `index` of the font file in `data` (0 for a single font).
    pub fn new(data: &'a [u8], index: u32) -> Result<Font<'a>, FontError> {
        let face = ttf_parser::Face::parse(data, index).map_err(|e| FontError::Parse {
            index,
            reason: e.to_string(),
        })?;
        Ok(Font {
            face: rustybuzz::Face::from_face(face),
        })
    }

    /// Font units per em.
    pub fn units_per_em(&self) -> f64 {
        self.face.units_per_em() as f64
    }

    /// The number of glyphs.
    pub fn glyph_count(&self) -> u16 {
        self.face.number_of_glyphs()
    }

    /// Glyph `id`'s outline in font units (y up), `None` for glyphs without one (spaces).
    pub fn glyph_outline(&self, id: u16) -> Option<Path> {
        let mut outline = Outline {
            path: Path::default(),
        };
        self.face
            .outline_glyph(ttf_parser::GlyphId(id), &mut outline)?;
        outline.path.subpaths.retain(|s| !s.segments.is_empty());
        (!outline.path.subpaths.is_empty()).then_some(outline.path)
    }

    /// Font units (y up, origin on the baseline) to pixels of a font size of `size_px`,
    /// y down, with the origin at `origin` (pixels).
    pub fn units_to_pixels(&self, size_px: f64, origin: Point) -> Transform {
        let scale = size_px / self.units_per_em();
        Transform([scale, 0.0, 0.0, -scale, origin[0], origin[1]])
    }

    /// The ascender and descender in pixels of a font size of `size_px` (the descender
    /// positive below the baseline).
    pub fn vertical_metrics(&self, size_px: f64) -> (f64, f64) {
        let scale = size_px / self.units_per_em();
        (
            self.face.ascender() as f64 * scale,
            -(self.face.descender() as f64) * scale,
        )
    }

    /// `text` shaped by rustybuzz and set on one line at `size_px`, one shape per glyph
    /// with an outline, filled with `fill`; the page is as wide as the advances and as
    /// tall as the ascender and descender.
    pub fn text(&self, text: &str, size_px: f64, fill: Fill) -> ShapeScene {
        let mut buffer = rustybuzz::UnicodeBuffer::new();
        buffer.push_str(text);
        let glyphs = rustybuzz::shape(&self.face, &[], buffer);
        let scale = size_px / self.units_per_em();
        let (ascender, descender) = self.vertical_metrics(size_px);
        let mut pen = 0.0;
        let mut shapes = Vec::new();
        for (info, pos) in glyphs.glyph_infos().iter().zip(glyphs.glyph_positions()) {
            let id = info.glyph_id as u16;
            if let Some(path) = self.glyph_outline(id) {
                let origin = [
                    pen + pos.x_offset as f64 * scale,
                    ascender - pos.y_offset as f64 * scale,
                ];
                shapes.push(Shape {
                    path,
                    transform: self.units_to_pixels(size_px, origin),
                    fill: Some(fill.clone()),
                    stroke: None,
                    id: Some(format!("glyph {id} (character {})", info.cluster)),
                    clip: None,
                    group: None,
                });
            }
            pen += pos.x_advance as f64 * scale;
        }
        ShapeScene {
            shapes,
            size: [pen.max(1.0), (ascender + descender).max(1.0)],
            skipped: Vec::new(),
        }
    }
}

/// Reads the font file at `path` (its bytes; [`Font::new`] reads a face from them).
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>, FontError> {
    std::fs::read(path).map_err(|source| FontError::Io {
        path: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEJAVU: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

    #[test]
    fn text_is_shaped_with_the_fonts_kerning_and_outlines() {
        let data = read_file(std::path::Path::new(DEJAVU))
            .expect("DejaVu Sans: install Debian's fonts-dejavu-core (./dev.sh does)");
        let font = Font::new(&data, 0).unwrap();
        assert_eq!(font.units_per_em(), 2048.0);
        let page = font.text("AV A", 64.0, Fill::default());
        // The space has no outline.
        assert_eq!(page.shapes.len(), 3);
        // Kerning pulls V towards A: its pen position is less than A's advance.
        let a_advance = font
            .face
            .glyph_hor_advance(font.face.glyph_index('A').unwrap())
            .unwrap() as f64
            * 64.0
            / 2048.0;
        let v_origin = page.shapes[1].transform.0[4];
        assert!(v_origin < a_advance - 1.0, "{v_origin} vs {a_advance}");
        // TrueType outlines are quadratic; every glyph subpath is closed.
        let a = &page.shapes[0].path;
        assert!(a.subpaths.iter().all(|s| s.closed));
        assert!(
            a.subpaths
                .iter()
                .flat_map(|s| &s.segments)
                .all(|s| matches!(s, Segment::Line { .. } | Segment::Quad { .. }))
        );
        // y goes down: A's apex is above its baseline.
        let (ascender, _) = font.vertical_metrics(64.0);
        let top = a.subpaths[0]
            .segments
            .iter()
            .map(|s| page.shapes[0].transform.apply(s.end())[1])
            .fold(f64::INFINITY, f64::min);
        assert!(top < ascender && top > 0.0, "{top}");
        assert!(matches!(
            Font::new(b"not a font", 0),
            Err(FontError::Parse { .. })
        ));
    }
}
