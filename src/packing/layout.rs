//! The caller's vertex layout: where the uniform kernels write each vertex when they write
//! into a buffer of the caller's ([`crate::gpu::Tessellator::prepare_into`]) rather than
//! into their own canonical outputs. Every attribute is f32; the kernels in f64 round
//! their results to f32 as they store them.
//!
//! ```
//! use curvetess::packing::layout::{Position, VertexLayout};
//! // A renderer's vertex: vec2 position, float t, vec3 tangent, 28 bytes.
//! let layout = VertexLayout {
//!     stride: 28,
//!     position: Position { offset: 0, components: 2 },
//!     param: Some(8),
//!     first_derivative: Some(12),
//!     second_derivative: None,
//! };
//! assert_eq!(layout.derivatives(), 1);
//! assert_eq!(layout.bytes_for(1000), 28_000);
//! let bad = VertexLayout { param: Some(4), ..layout };
//! assert_eq!(bad.check().unwrap_err().to_string(),
//!            "vertex layout: param (bytes 4..8) overlaps position (bytes 0..8)");
//! ```

use super::interface::{LAYOUT_ABSENT, spec};
use thiserror::Error;

/// Where the position goes, and how many f32 it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Position {
    /// Byte offset in the vertex (a multiple of 4).
    pub offset: u32,
    /// 2 (x, y), 3 (x, y, z) or 4 (x, y, z, 1).
    pub components: u8,
}

/// One vertex of the caller's buffer: a stride and the byte offset of each attribute
/// written (each a multiple of 4, inside the stride, none overlapping another). Bytes of
/// a vertex that no attribute covers are left as they are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VertexLayout {
    /// Bytes from one vertex to the next (a multiple of 4).
    pub stride: u32,
    /// The position.
    pub position: Position,
    /// The parameter t (1 f32), if wanted.
    pub param: Option<u32>,
    /// The first derivative (3 f32: dx/dt, dy/dt, dz/dt), if wanted.
    pub first_derivative: Option<u32>,
    /// The second derivative (3 f32), if wanted; needs the first.
    pub second_derivative: Option<u32>,
}

/// Why a layout or the buffer it is for cannot take a batch.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum LayoutError {
    /// The stride is 0 or not a multiple of 4.
    #[error("vertex layout: stride {0} must be a positive multiple of 4")]
    Stride(u32),
    /// An attribute's offset is not a multiple of 4.
    #[error("vertex layout: {attribute} at byte {offset} is not at a multiple of 4")]
    Unaligned {
        /// `position`, `param`, `first_derivative`, `second_derivative`.
        attribute: &'static str,
        /// Its offset.
        offset: u32,
    },
    /// The position has other than 2, 3 or 4 components.
    #[error("vertex layout: position has {0} components (2, 3 or 4)")]
    Components(u8),
    /// An attribute ends past the stride.
    #[error("vertex layout: {attribute} (bytes {start}..{end}) ends past the stride {stride}")]
    PastStride {
        /// The attribute.
        attribute: &'static str,
        /// Its first byte.
        start: u32,
        /// One past its last byte.
        end: u32,
        /// The stride.
        stride: u32,
    },
    /// Two attributes share bytes.
    #[error("vertex layout: {a} (bytes {}..{}) overlaps {b} (bytes {}..{})", a_bytes.0, a_bytes.1, b_bytes.0, b_bytes.1)]
    Overlap {
        /// The later attribute.
        a: &'static str,
        /// Its bytes.
        a_bytes: (u32, u32),
        /// The one it overlaps.
        b: &'static str,
        /// Its bytes.
        b_bytes: (u32, u32),
    },
    /// A second derivative without the first.
    #[error("vertex layout: second_derivative needs first_derivative too")]
    SecondWithoutFirst,
    /// The derivatives asked for are not those the layout has room for.
    #[error("vertex layout: it holds derivatives up to order {layout}, the call asks for {asked}")]
    Derivatives {
        /// What the layout has.
        layout: u8,
        /// What the options ask for.
        asked: u8,
    },
    /// The buffer offset is not a multiple of 4.
    #[error("output buffer: offset {0} is not a multiple of 4")]
    Offset(u64),
    /// The buffer is too small for the batch.
    #[error(
        "output buffer: {vertices} vertices of {stride} bytes from offset {offset} need {needed} bytes, the buffer has {size}"
    )]
    TooSmall {
        /// The batch's vertices.
        vertices: u64,
        /// The layout's stride.
        stride: u32,
        /// The caller's offset.
        offset: u64,
        /// offset + vertices · stride.
        needed: u64,
        /// The buffer's size.
        size: u64,
    },
}

impl VertexLayout {
    /// The canonical position of the kernels' own outputs as a layout: (x, y, z, t) in 16
    /// bytes.
    pub const XYZT: VertexLayout = VertexLayout {
        stride: 16,
        position: Position {
            offset: 0,
            components: 3,
        },
        param: Some(12),
        first_derivative: None,
        second_derivative: None,
    };

    /// The attributes written: name, first byte, bytes.
    fn attributes(&self) -> impl Iterator<Item = (&'static str, u32, u32)> {
        [
            Some((
                "position",
                self.position.offset,
                4 * self.position.components as u32,
            )),
            self.param.map(|o| ("param", o, 4)),
            self.first_derivative.map(|o| ("first_derivative", o, 12)),
            self.second_derivative.map(|o| ("second_derivative", o, 12)),
        ]
        .into_iter()
        .flatten()
    }

    /// The derivative order the layout holds (0, 1 or 2).
    pub fn derivatives(&self) -> u8 {
        match (self.first_derivative, self.second_derivative) {
            (None, _) => 0,
            (Some(_), None) => 1,
            (Some(_), Some(_)) => 2,
        }
    }

    /// Checks the layout on its own.
    pub fn check(&self) -> Result<(), LayoutError> {
        if self.stride == 0 || !self.stride.is_multiple_of(4) {
            return Err(LayoutError::Stride(self.stride));
        }
        if !(2..=4).contains(&self.position.components) {
            return Err(LayoutError::Components(self.position.components));
        }
        if self.second_derivative.is_some() && self.first_derivative.is_none() {
            return Err(LayoutError::SecondWithoutFirst);
        }
        let attributes: Vec<_> = self.attributes().collect();
        for (i, &(name, start, len)) in attributes.iter().enumerate() {
            if !start.is_multiple_of(4) {
                return Err(LayoutError::Unaligned {
                    attribute: name,
                    offset: start,
                });
            }
            let end = start.saturating_add(len);
            if end > self.stride {
                return Err(LayoutError::PastStride {
                    attribute: name,
                    start,
                    end,
                    stride: self.stride,
                });
            }
            for &(other, o_start, o_len) in &attributes[..i] {
                if start < o_start + o_len && o_start < end {
                    return Err(LayoutError::Overlap {
                        a: name,
                        a_bytes: (start, end),
                        b: other,
                        b_bytes: (o_start, o_start + o_len),
                    });
                }
            }
        }
        Ok(())
    }

    /// Checks the layout, that it holds exactly the `derivatives` asked for, and that a
    /// buffer of `size` bytes holds `vertices` of them from byte `offset`.
    pub fn check_for(
        &self,
        derivatives: u8,
        vertices: u64,
        offset: u64,
        size: u64,
    ) -> Result<(), LayoutError> {
        self.check()?;
        if self.derivatives() != derivatives {
            return Err(LayoutError::Derivatives {
                layout: self.derivatives(),
                asked: derivatives,
            });
        }
        if !offset.is_multiple_of(4) {
            return Err(LayoutError::Offset(offset));
        }
        let needed = vertices
            .checked_mul(self.stride as u64)
            .and_then(|b| b.checked_add(offset));
        if needed.is_none_or(|n| n > size) {
            return Err(LayoutError::TooSmall {
                vertices,
                stride: self.stride,
                offset,
                // Past u64: more than any buffer has.
                needed: needed.unwrap_or(u64::MAX),
                size,
            });
        }
        Ok(())
    }

    /// Bytes `vertices` vertices take.
    pub fn bytes_for(&self, vertices: u64) -> u64 {
        vertices * self.stride as u64
    }

    /// The kernels' specialisation constants for this layout: (constant id, value).
    pub fn spec_constants(&self) -> [(u32, u32); 7] {
        let words = |o: Option<u32>| o.map_or(LAYOUT_ABSENT, |o| o / 4);
        [
            (spec::OUTPUT_LAYOUT, 1),
            (spec::LAYOUT_STRIDE, self.stride / 4),
            (spec::LAYOUT_POSITION, self.position.offset / 4),
            (
                spec::LAYOUT_POSITION_COMPONENTS,
                self.position.components as u32,
            ),
            (spec::LAYOUT_PARAM, words(self.param)),
            (spec::LAYOUT_D1, words(self.first_derivative)),
            (spec::LAYOUT_D2, words(self.second_derivative)),
        ]
    }

    /// The kernels' store, on the CPU: writes one vertex — `p` (x, y, z, t) and the
    /// derivatives `d1`, `d2` (x, y, z) the layout has — into `vertex` (its `stride`
    /// bytes), as f32 in native byte order, leaving the bytes no attribute covers.
    pub fn write_vertex(&self, vertex: &mut [u8], p: [f64; 4], d1: [f64; 3], d2: [f64; 3]) {
        let mut put = |at: u32, values: &[f64]| {
            for (k, &v) in values.iter().enumerate() {
                let i = at as usize + 4 * k;
                vertex[i..i + 4].copy_from_slice(&(v as f32).to_ne_bytes());
            }
        };
        let n = self.position.components as usize;
        let position = [p[0], p[1], p[2], 1.0];
        put(self.position.offset, &position[..n]);
        if let Some(at) = self.param {
            put(at, &p[3..4]);
        }
        if let Some(at) = self.first_derivative {
            put(at, &d1);
        }
        if let Some(at) = self.second_derivative {
            put(at, &d2);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> VertexLayout {
        VertexLayout {
            stride: 40,
            position: Position {
                offset: 4,
                components: 2,
            },
            param: Some(12),
            first_derivative: Some(16),
            second_derivative: Some(28),
        }
    }

    #[test]
    fn a_layout_is_checked_attribute_by_attribute() {
        assert_eq!(layout().check(), Ok(()));
        assert_eq!(VertexLayout::XYZT.check(), Ok(()));
        let cases = [
            (
                VertexLayout {
                    stride: 38,
                    ..layout()
                },
                "vertex layout: stride 38 must be a positive multiple of 4",
            ),
            (
                VertexLayout {
                    stride: 0,
                    ..layout()
                },
                "vertex layout: stride 0 must be a positive multiple of 4",
            ),
            (
                VertexLayout {
                    param: Some(13),
                    ..layout()
                },
                "vertex layout: param at byte 13 is not at a multiple of 4",
            ),
            (
                VertexLayout {
                    position: Position {
                        offset: 0,
                        components: 5,
                    },
                    ..layout()
                },
                "vertex layout: position has 5 components (2, 3 or 4)",
            ),
            (
                VertexLayout {
                    second_derivative: Some(32),
                    ..layout()
                },
                "vertex layout: second_derivative (bytes 32..44) ends past the stride 40",
            ),
            (
                VertexLayout {
                    first_derivative: Some(8),
                    ..layout()
                },
                "vertex layout: first_derivative (bytes 8..20) overlaps position (bytes 4..12)",
            ),
            (
                VertexLayout {
                    first_derivative: None,
                    ..layout()
                },
                "vertex layout: second_derivative needs first_derivative too",
            ),
            (
                VertexLayout {
                    param: Some(u32::MAX - 3),
                    ..layout()
                },
                "vertex layout: param (bytes 4294967292..4294967295) ends past the stride 40",
            ),
        ];
        for (l, message) in cases {
            assert_eq!(l.check().unwrap_err().to_string(), message);
        }
    }

    #[test]
    fn the_buffer_must_hold_the_batch() {
        let l = layout();
        assert_eq!(l.check_for(2, 10, 8, 408), Ok(()));
        assert_eq!(
            l.check_for(2, 10, 12, 408).unwrap_err().to_string(),
            "output buffer: 10 vertices of 40 bytes from offset 12 need 412 bytes, the buffer has 408"
        );
        assert_eq!(l.check_for(2, 10, 6, 1000), Err(LayoutError::Offset(6)));
        assert_eq!(
            l.check_for(1, 10, 0, 1000),
            Err(LayoutError::Derivatives {
                layout: 2,
                asked: 1
            })
        );
        assert!(matches!(
            l.check_for(2, u64::MAX, 0, u64::MAX),
            Err(LayoutError::TooSmall { .. })
        ));
    }

    #[test]
    fn constants_are_words_and_the_cpu_store_fills_only_attributes() {
        let l = layout();
        assert_eq!(
            l.spec_constants(),
            [
                (spec::OUTPUT_LAYOUT, 1),
                (spec::LAYOUT_STRIDE, 10),
                (spec::LAYOUT_POSITION, 1),
                (spec::LAYOUT_POSITION_COMPONENTS, 2),
                (spec::LAYOUT_PARAM, 3),
                (spec::LAYOUT_D1, 4),
                (spec::LAYOUT_D2, 7),
            ]
        );
        let mut v = [0xAAu8; 40];
        l.write_vertex(
            &mut v,
            [1.0, 2.0, 3.0, 0.5],
            [4.0, 5.0, 6.0],
            [7.0, 8.0, 9.0],
        );
        let f = |i: usize| f32::from_ne_bytes(v[i..i + 4].try_into().unwrap());
        assert_eq!(v[..4], [0xAA; 4]);
        assert_eq!((f(4), f(8), f(12)), (1.0, 2.0, 0.5));
        assert_eq!(
            (f(16), f(20), f(24), f(28), f(36)),
            (4.0, 5.0, 6.0, 7.0, 9.0)
        );
        let four = VertexLayout {
            stride: 16,
            position: Position {
                offset: 0,
                components: 4,
            },
            param: None,
            first_derivative: None,
            second_derivative: None,
        };
        let mut v = [0u8; 16];
        four.write_vertex(&mut v, [1.0, 2.0, 3.0, 0.5], [0.0; 3], [0.0; 3]);
        let f = |i: usize| f32::from_ne_bytes(v[i..i + 4].try_into().unwrap());
        assert_eq!((f(0), f(4), f(8), f(12)), (1.0, 2.0, 3.0, 1.0));
    }
}
