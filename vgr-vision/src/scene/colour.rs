//! The colour background model: how far each pixel is from the table's
//! colour, in chromaticity and in brightness separately.

use image::RgbImage;

use super::input::border_pixels;
use crate::target::Region;

/// Where the table's colour comes from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TableColour {
    /// The most common colour of the photo: the mean of the fullest cell of
    /// a 16 × 16 × 16 RGB histogram. Right when the table fills most of the
    /// view, even if the frame edge shows the floor around it.
    #[default]
    Dominant,
    /// The per-channel median of the image border: right when the border is
    /// table.
    Border,
    /// The per-channel median over a region known to be table.
    Region(Region),
    /// A known colour.
    Given([u8; 3]),
}

/// Parameters of the colour model. A pixel is part when any of the three
/// tests says it is not table colour.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct ColourModel {
    /// Where the table colour comes from.
    pub table: TableColour,
    /// Largest chromaticity distance of table pixels: the distance, in 8-bit
    /// RGB units, between the table colour and the pixel's colour scaled to
    /// the table's brightness by the ratio of their channel sums, so a shadow
    /// or a lighting gradient on the table, which darken all channels alike,
    /// stays table. Default 24 (the best of 16, 20, 24 and 28 on the
    /// Cornell development scenes): print, coloured plastic, wood and carpet
    /// lie well beyond it, camera noise and white-balance drift on a white
    /// board within it.
    pub max_chroma_distance: f64,
    /// A pixel darker than this fraction of the table's brightness is part
    /// (default 0.55: a soft shadow on a white board keeps more than 60 %).
    pub min_brightness_ratio: f64,
    /// A pixel brighter than this multiple of the table's brightness is part
    /// (default 1.25: a bright part on a dull table; specular highlights on
    /// a part too).
    pub max_brightness_ratio: f64,
}

impl Default for ColourModel {
    fn default() -> Self {
        Self {
            table: TableColour::Dominant,
            max_chroma_distance: 24.0,
            min_brightness_ratio: 0.55,
            max_brightness_ratio: 1.25,
        }
    }
}

/// The table colour of `photo` as `source` says.
pub(crate) fn table_colour(photo: &RgbImage, source: TableColour) -> [f64; 3] {
    let (w, h) = photo.dimensions();
    let median_of = |pixels: &mut dyn Iterator<Item = [u8; 3]>| {
        let mut channels: [Vec<u8>; 3] = Default::default();
        for p in pixels {
            for (c, v) in channels.iter_mut().zip(p) {
                c.push(v);
            }
        }
        channels.map(|mut c| {
            if c.is_empty() {
                return 0.0;
            }
            let mid = c.len() / 2;
            f64::from(*c.select_nth_unstable(mid).1)
        })
    };
    match source {
        TableColour::Given(c) => c.map(f64::from),
        TableColour::Border => {
            let mut border = border_pixels(w, h).map(|(x, y)| photo.get_pixel(x, y).0);
            median_of(&mut border)
        }
        TableColour::Region(r) => {
            let clamp = |v: f64, max: u32| v.clamp(0.0, f64::from(max - 1)) as u32;
            let (x0, x1) = (clamp(r.left, w), clamp(r.right, w));
            let (y0, y1) = (clamp(r.top, h), clamp(r.bottom, h));
            let mut inside = (y0..=y1)
                .flat_map(|y| (x0..=x1).map(move |x| (x, y)))
                .map(|(x, y)| photo.get_pixel(x, y).0);
            median_of(&mut inside)
        }
        TableColour::Dominant => {
            let mut counts = vec![0u32; 4096];
            let mut sums = vec![[0u64; 3]; 4096];
            // Every other pixel of every other row: the mode of a table
            // that fills most of the view does not need them all.
            let row = photo.width() as usize * 3;
            let sampled = photo
                .as_raw()
                .chunks_exact(row.max(3))
                .step_by(2)
                .flat_map(|r| r.chunks_exact(3).step_by(2));
            for p in sampled {
                let cell = (usize::from(p[0] >> 4) << 8)
                    | (usize::from(p[1] >> 4) << 4)
                    | usize::from(p[2] >> 4);
                counts[cell] += 1;
                for (s, &v) in sums[cell].iter_mut().zip(p) {
                    *s += u64::from(v);
                }
            }
            let (best, &n) = counts
                .iter()
                .enumerate()
                .max_by_key(|&(i, &n)| (n, std::cmp::Reverse(i)))
                .unwrap_or((0, &0));
            let n = f64::from(n.max(1));
            sums[best].map(|s| s as f64 / n)
        }
    }
}

/// 1 where the pixel is not table colour.
///
/// With `S` a pixel's channel sum and `S_t` the table's, the colour scaled
/// to the table's brightness is `c·S_t/S`, so the chroma test
/// `|c·S_t/S − t|² > D²` is evaluated as `|c·S_t − t·S|² > D²·S²`, without
/// a division (f32 is exact enough: the terms stay below 2·10⁵).
pub(crate) fn foreground(photo: &RgbImage, table: [f64; 3], model: &ColourModel) -> Vec<u8> {
    let table_sum = (table[0] + table[1] + table[2]).max(3.0) as f32;
    let dark = (model.min_brightness_ratio * f64::from(table_sum)) as f32;
    let bright = (model.max_brightness_ratio * f64::from(table_sum)) as f32;
    let d2 = (model.max_chroma_distance * model.max_chroma_distance) as f32;
    let t = table.map(|v| v as f32);
    let mut out = vec![0u8; photo.as_raw().len() / 3];
    // Branch-free, so the loop vectorises.
    for (o, p) in out.iter_mut().zip(photo.as_raw().chunks_exact(3)) {
        let c = [f32::from(p[0]), f32::from(p[1]), f32::from(p[2])];
        let sum = c[0] + c[1] + c[2];
        let e0 = c[0] * table_sum - t[0] * sum;
        let e1 = c[1] * table_sum - t[1] * sum;
        let e2 = c[2] * table_sum - t[2] * sum;
        let off_chroma = e0 * e0 + e1 * e1 + e2 * e2 > d2 * sum * sum;
        *o = u8::from((sum < dark) | (sum > bright) | off_chroma);
    }
    out
}
