//! Binary opening and closing with a square structuring element on
//! bit-packed rows: 64 pixels a word, and a window of any length built by
//! doubling (a window of `2^k` pixels is two overlapping windows of
//! `2^(k−1)`), so a pass costs `O(log r)` word operations per 64 pixels.
//!
//! A square of half-side `r` is the product of a row segment and a column
//! segment, so each dilation is a horizontal pass then a vertical one; an
//! erosion is the dilation of the complement. (imageproc 0.27's `open` and
//! `close` with the L∞ norm give the same masks through a distance transform;
//! the scene bench compares the two.)

use image::GrayImage;

/// A binary image, one bit per pixel, each row padded to whole 64-bit words;
/// bit `x % 64` of word `x / 64` is pixel `x`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BitMask {
    width: usize,
    height: usize,
    words_per_row: usize,
    words: Vec<u64>,
}

impl BitMask {
    /// The mask of the pixels whose state is 1 (a state's low bit: 0 and 2
    /// are clear).
    pub(crate) fn from_states(states: &[u8], width: u32, height: u32) -> Self {
        let (width, height) = (width as usize, height as usize);
        let words_per_row = width.div_ceil(64);
        let mut words = vec![0u64; words_per_row * height];
        for (y, row) in states.chunks_exact(width.max(1)).take(height).enumerate() {
            let out = &mut words[y * words_per_row..(y + 1) * words_per_row];
            for (chunk, word) in row.chunks(64).zip(out.iter_mut()) {
                let mut packed = 0u64;
                for (k, bytes) in chunk.chunks(8).enumerate() {
                    let mut eight = [0u8; 8];
                    eight[..bytes.len()].copy_from_slice(bytes);
                    packed |= pack8(u64::from_le_bytes(eight)) << (8 * k);
                }
                *word = packed;
            }
        }
        Self {
            width,
            height,
            words_per_row,
            words,
        }
    }

    fn from_gray(mask: &GrayImage) -> Self {
        let states: Vec<u8> = mask.as_raw().iter().map(|&p| u8::from(p != 0)).collect();
        Self::from_states(&states, mask.width(), mask.height())
    }

    /// Pixel states, 1 set and 0 clear.
    pub(crate) fn to_states(&self) -> Vec<u8> {
        let mut out = vec![0u8; self.width * self.height];
        for (row, words) in out
            .chunks_exact_mut(self.width.max(1))
            .zip(self.words.chunks_exact(self.words_per_row.max(1)))
        {
            for (chunk, &word) in row.chunks_mut(64).zip(words) {
                for (k, bytes) in chunk.chunks_mut(8).enumerate() {
                    let eight = UNPACK[((word >> (8 * k)) & 0xFF) as usize].to_le_bytes();
                    bytes.copy_from_slice(&eight[..bytes.len()]);
                }
            }
        }
        out
    }

    fn to_gray(&self) -> GrayImage {
        let raw = self.to_states().into_iter().map(|s| s * 255).collect();
        GrayImage::from_raw(self.width as u32, self.height as u32, raw)
            .unwrap_or_else(|| GrayImage::new(self.width as u32, self.height as u32))
    }

    /// Clears the padding bits past the last column of each row.
    fn clear_padding(&mut self) {
        let tail = self.width % 64;
        if tail == 0 {
            return;
        }
        let keep = (1u64 << tail) - 1;
        for y in 0..self.height {
            self.words[(y + 1) * self.words_per_row - 1] &= keep;
        }
    }

    fn invert(&mut self) {
        for w in &mut self.words {
            *w = !*w;
        }
        self.clear_padding();
    }

    /// Dilation by the square of half-side `radius`; off the image is clear.
    fn dilate(&mut self, radius: usize) {
        if radius == 0 || self.width == 0 || self.height == 0 {
            return;
        }
        let length = 2 * radius + 1;
        let wpr = self.words_per_row;
        let (mut ahead, mut behind, mut scratch) =
            (vec![0u64; wpr], vec![0u64; wpr], vec![0u64; wpr]);
        for y in 0..self.height {
            let row = &mut self.words[y * wpr..(y + 1) * wpr];
            // The window [x − r, x + r] is [x, x + r] ∪ [x − r, x]: two
            // one-sided segments, each reading only pixels that exist.
            ahead.copy_from_slice(row);
            segment_or(&mut ahead, &mut scratch, radius + 1, Direction::Ahead);
            behind.copy_from_slice(row);
            segment_or(&mut behind, &mut scratch, radius + 1, Direction::Behind);
            for ((r, a), b) in row.iter_mut().zip(&ahead).zip(&behind) {
                *r = a | b;
            }
        }
        self.clear_padding();
        self.vertical(length, radius);
    }

    /// The vertical pass of a dilation: row y becomes the OR of rows
    /// `y − radius ..= y + radius` (rows off the image are clear).
    fn vertical(&mut self, length: usize, radius: usize) {
        let (h, wpr) = (self.height, self.words_per_row);
        // Extended rows: `radius` clear rows above the image, then the image.
        // acc[k] = OR over extended rows [k, k + span − 1], by doubling.
        let mut acc = vec![0u64; (radius + h) * wpr];
        acc[radius * wpr..].copy_from_slice(&self.words);
        let rows = radius + h;
        let mut span = 1;
        while 2 * span <= length {
            for k in 0..rows.saturating_sub(span) {
                let (head, tail) = acc.split_at_mut((k + span) * wpr);
                for (a, b) in head[k * wpr..(k + 1) * wpr].iter_mut().zip(&tail[..wpr]) {
                    *a |= *b;
                }
            }
            span *= 2;
        }
        // Output row y covers extended rows [y, y + 2·radius]: two windows of
        // `span` (≥ radius + 1) rows, at y and at y + 2·radius + 1 − span.
        let second = length - span;
        for y in 0..h {
            let out = &mut self.words[y * wpr..(y + 1) * wpr];
            let (a, b) = (y * wpr, (y + second) * wpr);
            for (i, o) in out.iter_mut().enumerate() {
                *o = acc[a + i] | acc.get(b + i).copied().unwrap_or(0);
            }
        }
    }
}

/// Eight 0/1 bytes (little-endian in `v`) as eight bits, byte k → bit k:
/// the multiply gathers each byte's low bit into the top byte.
fn pack8(v: u64) -> u64 {
    (v & 0x0101_0101_0101_0101).wrapping_mul(0x0102_0408_1020_4080) >> 56
}

/// Byte `b` as eight 0/1 bytes, bit k → byte k.
const UNPACK: [u64; 256] = {
    let mut table = [0u64; 256];
    let mut b = 0;
    while b < 256 {
        let mut k = 0;
        while k < 8 {
            if b & (1 << k) != 0 {
                table[b] |= 1 << (8 * k);
            }
            k += 1;
        }
        b += 1;
    }
    table
};

/// Which neighbours a one-sided segment reaches.
#[derive(Clone, Copy)]
enum Direction {
    /// Pixel x reaches x + k.
    Ahead,
    /// Pixel x reaches x − k.
    Behind,
}

/// In place: pixel x becomes the OR of the `length` pixels from x on in
/// `direction` (pixels off the row are clear), by doubling.
fn segment_or(row: &mut [u64], scratch: &mut [u64], length: usize, direction: Direction) {
    let mut span = 1;
    while 2 * span <= length {
        scratch.copy_from_slice(row);
        or_shifted(row, scratch, span, direction);
        span *= 2;
    }
    let rest = length - span;
    if rest > 0 {
        scratch.copy_from_slice(row);
        or_shifted(row, scratch, rest, direction);
    }
}

/// `row |= source` shifted by `s` pixels: pixel x receives source pixel
/// x + s (`Ahead`) or x − s (`Behind`); off the row reads clear.
fn or_shifted(row: &mut [u64], source: &[u64], s: usize, direction: Direction) {
    let (q, b) = (s / 64, s % 64);
    let word = |i: Option<usize>| i.and_then(|i| source.get(i)).copied().unwrap_or(0);
    for (i, out) in row.iter_mut().enumerate() {
        let v = match direction {
            Direction::Ahead => {
                let (lo, hi) = (word(Some(i + q)), word(Some(i + q + 1)));
                if b == 0 {
                    lo
                } else {
                    (lo >> b) | (hi << (64 - b))
                }
            }
            Direction::Behind => {
                let (hi, lo) = (word(i.checked_sub(q)), word(i.checked_sub(q + 1)));
                if b == 0 {
                    hi
                } else {
                    (hi << b) | (lo >> (64 - b))
                }
            }
        };
        *out |= v;
    }
}

/// Opening by the square of half-side `radius` on a bit mask.
pub(crate) fn open_bits(mask: &mut BitMask, radius: u32) {
    let r = radius as usize;
    // Erosion = complement of the dilation of the complement (off the image
    // stays set for the erosion: a part clipped by the frame is not eaten
    // from the edge).
    mask.invert();
    mask.dilate(r);
    mask.invert();
    mask.dilate(r);
}

/// Closing by the square of half-side `radius` on a bit mask.
pub(crate) fn close_bits(mask: &mut BitMask, radius: u32) {
    let r = radius as usize;
    mask.dilate(r);
    mask.invert();
    mask.dilate(r);
    mask.invert();
}

/// Opening (erode, then dilate) by a square of half-side `radius` px:
/// removes specks and strands thinner than `2·radius + 1` px, keeps the rest
/// of each shape. Off the image counts as part for the erosion, so a shape
/// clipped by the frame is not eaten from the edge. `radius` 0 returns the
/// mask unchanged.
///
/// ```
/// use image::{GrayImage, Luma};
/// let mut mask = GrayImage::new(40, 40);
/// for y in 10..30 { for x in 10..30 { mask.put_pixel(x, y, Luma([255])); } }
/// mask.put_pixel(2, 2, Luma([255])); // a speck
/// let opened = vgr_vision::open(&mask, 1);
/// assert_eq!(opened.get_pixel(2, 2)[0], 0);
/// assert_eq!(opened.pixels().filter(|p| p[0] != 0).count(), 400);
/// ```
pub fn open(mask: &GrayImage, radius: u32) -> GrayImage {
    let mut bits = BitMask::from_gray(mask);
    open_bits(&mut bits, radius);
    bits.to_gray()
}

/// Closing (dilate, then erode) by a square of half-side `radius` px: fills
/// gaps and notches narrower than `2·radius + 1` px. Off the image counts as
/// background for the dilation and as part for the erosion. `radius` 0
/// returns the mask unchanged.
pub fn close(mask: &GrayImage, radius: u32) -> GrayImage {
    let mut bits = BitMask::from_gray(mask);
    close_bits(&mut bits, radius);
    bits.to_gray()
}
