//! A rectangular working window around the part pixels of a mask.
//!
//! Hole filling, smoothing and Sobel only need the part and a thin margin of
//! background around it, so they run on a local buffer cut out of the image
//! instead of on the whole frame. The window may reach past the image edges;
//! pixels outside the image read as background (zero padding), which is what
//! makes a part touching the image edge get a boundary there.

use image::GrayImage;

use crate::bytes::{first_byte_with, word};
use crate::label::burn_runs;

/// A window in image coordinates; `x0`/`y0` may be negative.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Window {
    pub x0: i64,
    pub y0: i64,
    pub width: usize,
    pub height: usize,
}

/// Inclusive bounding box `(left, top, right, bottom)` of the nonzero pixels,
/// `None` when there are none.
pub(crate) fn nonzero_bbox(image: &GrayImage) -> Option<(u32, u32, u32, u32)> {
    let width = image.width() as usize;
    if width == 0 {
        return None;
    }
    let mut bbox: Option<(u32, u32, u32, u32)> = None;
    for (y, row) in image.as_raw().chunks_exact(width).enumerate() {
        let Some(first) = first_nonzero(row) else {
            continue;
        };
        let last = last_nonzero(row).unwrap_or(first);
        let (first, last, y) = (first as u32, last as u32, y as u32);
        bbox = Some(match bbox {
            None => (first, y, last, y),
            Some((l, t, r, _)) => (l.min(first), t, r.max(last), y),
        });
    }
    bbox
}

fn first_nonzero(row: &[u8]) -> Option<usize> {
    first_byte_with(row, u8::MAX)
}

fn last_nonzero(row: &[u8]) -> Option<usize> {
    let mut chunks = row.rchunks_exact(16);
    let mut end = row.len();
    for chunk in &mut chunks {
        let w = word(chunk);
        if w != 0 {
            return Some(end - 1 - w.leading_zeros() as usize / 8);
        }
        end -= 16;
    }
    chunks.remainder().iter().rposition(|&p| p != 0)
}

impl Window {
    /// The bounding box grown by `margin` on every side.
    pub fn around(bbox: (u32, u32, u32, u32), margin: usize) -> Self {
        let (l, t, r, b) = bbox;
        let m = margin as i64;
        Self {
            x0: i64::from(l) - m,
            y0: i64::from(t) - m,
            width: (r - l) as usize + 1 + 2 * margin,
            height: (b - t) as usize + 1 + 2 * margin,
        }
    }

    /// Number of pixels in the window.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// The window's pixels as 0 (background) / 1 (part: nonzero in `image`).
    pub fn load_mask(&self, image: &GrayImage) -> Vec<u8> {
        let mut local = vec![0u8; self.len()];
        self.for_each_overlap_row(image, |src, dst_start, local_row| {
            let dst = &mut local[local_row * self.width + dst_start..][..src.len()];
            for (d, &s) in dst.iter_mut().zip(src) {
                *d = u8::from(s != 0);
            }
        });
        local
    }

    /// Writes the window's `local` values into `out` where window and image
    /// overlap.
    pub fn store(&self, local: &[u8], out: &mut GrayImage) {
        let (iw, ih) = (i64::from(out.width()), i64::from(out.height()));
        let x_start = self.x0.max(0);
        let x_end = (self.x0 + self.width as i64).min(iw);
        if x_start >= x_end {
            return;
        }
        let iw = iw as usize;
        let raw: &mut [u8] = out;
        for ly in 0..self.height {
            let y = self.y0 + ly as i64;
            if y < 0 || y >= ih {
                continue;
            }
            let src = &local[ly * self.width + (x_start - self.x0) as usize..]
                [..(x_end - x_start) as usize];
            raw[y as usize * iw + x_start as usize..][..src.len()].copy_from_slice(src);
        }
    }

    /// Calls `f(image_row_slice, local_x_start, local_row)` for every row of
    /// the window that overlaps the image.
    fn for_each_overlap_row(&self, image: &GrayImage, mut f: impl FnMut(&[u8], usize, usize)) {
        let (iw, ih) = (i64::from(image.width()), i64::from(image.height()));
        let x_start = self.x0.max(0);
        let x_end = (self.x0 + self.width as i64).min(iw);
        if x_start >= x_end {
            return;
        }
        let raw = image.as_raw();
        for ly in 0..self.height {
            let y = self.y0 + ly as i64;
            if y < 0 || y >= ih {
                continue;
            }
            let row = &raw[y as usize * iw as usize..][..iw as usize];
            f(
                &row[x_start as usize..x_end as usize],
                (x_start - self.x0) as usize,
                ly,
            );
        }
    }
}

/// Fills the holes of a local 0/1 mask in place: background pixels that are
/// not 4-connected to the window frame become part (1).
///
/// Background uses 4-connectivity because the parts are 8-connected: that is
/// the dual pairing for which a ring of diagonal steps encloses its inside.
/// The window frame must be all background (margin ≥ 1).
pub(crate) fn fill_local_holes(mask: &mut [u8], width: usize, height: usize) {
    if width == 0 || height == 0 || mask.len() != width * height {
        return;
    }
    // Background becomes the "unburnt" state (1) and part 0, then the
    // 4-connected fire from the frame burns (2) every background pixel it
    // reaches; what it does not reach is part or hole.
    for p in mask.iter_mut() {
        *p = u8::from(*p == 0);
    }
    let mut stack = Vec::new();
    let frame = (0..width)
        .flat_map(|x| [(x, 0), (x, height - 1)])
        .chain((0..height).flat_map(|y| [(0, y), (width - 1, y)]));
    for (x, y) in frame {
        if mask[y * width + x] == 1 {
            burn_runs(
                mask,
                width,
                height,
                (x, y),
                false,
                &mut stack,
                |_, _, _, _| {},
            );
        }
    }
    for p in mask.iter_mut() {
        *p = u8::from(*p != 2);
    }
}
