//! Fast read access to a boundary image's bytes, and the orientation table.
//!
//! The planner reads single pixels millions of times; going through the raw
//! row-major slice with one bounds check (off-image reads are background)
//! keeps that cheap.

use vgr_vision::{BACKGROUND, BoundaryImage, INTERIOR};

/// Borrowed view of an encoded boundary image.
#[derive(Clone, Copy)]
pub(crate) struct Raster<'a> {
    data: &'a [u8],
    pub width: i32,
    pub height: i32,
}

impl<'a> Raster<'a> {
    pub fn new(image: &'a BoundaryImage) -> Self {
        let img = image.as_image();
        Self {
            data: img.as_raw(),
            // Dimensions come from a `GrayImage` whose buffer fits in memory;
            // larger-than-i32 sides are refused by the planner before this.
            width: i32::try_from(img.width()).unwrap_or(i32::MAX),
            height: i32::try_from(img.height()).unwrap_or(i32::MAX),
        }
    }

    /// The gray level at (x, y); background outside the image.
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> u8 {
        if x < 0 || y < 0 || x >= self.width || y >= self.height {
            return BACKGROUND;
        }
        self.data[(y as usize) * (self.width as usize) + x as usize]
    }

    #[inline]
    pub fn is_part(&self, x: i32, y: i32) -> bool {
        self.get(x, y) != BACKGROUND
    }

    #[inline]
    pub fn is_boundary(&self, x: i32, y: i32) -> bool {
        is_boundary_level(self.get(x, y))
    }

    /// One image row (y must be in range).
    pub fn row(&self, y: i32) -> &'a [u8] {
        let w = self.width as usize;
        let start = y as usize * w;
        &self.data[start..start + w]
    }
}

/// True for the gray levels that code a boundary normal (1..=254).
#[inline]
pub(crate) fn is_boundary_level(g: u8) -> bool {
    g != BACKGROUND && g != INTERIOR
}

/// Per gray level: the decoded normal angle θ and the doubled-angle unit
/// vector (cos 2θ, sin 2θ) used by the axial (mod π) circular statistics.
pub(crate) struct OrientationTable {
    pub angle: [f64; 256],
    pub cos2: [f64; 256],
    pub sin2: [f64; 256],
}

impl OrientationTable {
    /// Built by a rotation recurrence rather than 508 calls to `cos`/`sin`:
    /// the table is rebuilt on every plan and must cost well under a
    /// microsecond. The bin centres are those of `decode_orientation`,
    /// `θ_g = (g − ½)·π/254`; the recurrence drifts by about 1e-14.
    pub fn new() -> Self {
        let mut t = Self {
            angle: [0.0; 256],
            cos2: [0.0; 256],
            sin2: [0.0; 256],
        };
        let bin = std::f64::consts::PI / 254.0;
        let (step_s, step_c) = (2.0 * bin).sin_cos();
        // 2θ at g = 1 is one bin.
        let (mut s, mut c) = bin.sin_cos();
        for g in 1..=254usize {
            t.angle[g] = (g as f64 - 0.5) * bin;
            t.cos2[g] = c;
            t.sin2[g] = s;
            (c, s) = (c * step_c - s * step_s, s * step_c + c * step_s);
        }
        t
    }
}

/// Axial circular statistics of normals: the doubled-angle sums.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AxialSum {
    pub n: u32,
    pub cos2: f64,
    pub sin2: f64,
}

impl AxialSum {
    #[inline]
    pub fn add(&mut self, table: &OrientationTable, g: u8) {
        self.n += 1;
        self.cos2 += table.cos2[usize::from(g)];
        self.sin2 += table.sin2[usize::from(g)];
    }

    /// Circular standard deviation of the axial data, rad: with R the mean
    /// resultant length of the doubled angles, `sqrt(-2 ln R) / 2`. Zero for a
    /// straight segment; R = 0 (e.g. a square's corner: half 0, half π/2)
    /// reads as R = 1e-9, a finite but huge spread.
    pub fn std_dev(&self) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let r = (self.resultant() / f64::from(self.n)).clamp(1e-9, 1.0);
        // At R = 1, −2·ln R is −0.0, whose sqrt would print as "-0.000".
        let v = -2.0 * r.ln();
        if v > 0.0 { v.sqrt() / 2.0 } else { 0.0 }
    }

    /// Length of the doubled-angle resultant (plain sqrt: `hypot` is a slow
    /// libm call and the sums are far from overflow).
    #[inline]
    fn resultant(&self) -> f64 {
        (self.cos2 * self.cos2 + self.sin2 * self.sin2).sqrt()
    }

    /// Mean axial angle in `[0, π)`, or `None` when the normals cancel out.
    #[cfg(test)]
    pub fn mean(&self) -> Option<f64> {
        if self.n == 0 || self.resultant() < 1e-9 * f64::from(self.n) {
            return None;
        }
        Some((self.sin2.atan2(self.cos2) / 2.0).rem_euclid(std::f64::consts::PI))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vgr_vision::decode_orientation;

    #[test]
    fn table_matches_decode_orientation() {
        let t = OrientationTable::new();
        for g in 1..=254u8 {
            let theta = f64::from(decode_orientation(g).expect("boundary level"));
            assert!((t.angle[usize::from(g)] - theta).abs() < 1e-6);
            assert!((t.cos2[usize::from(g)] - (2.0 * theta).cos()).abs() < 1e-6);
            assert!((t.sin2[usize::from(g)] - (2.0 * theta).sin()).abs() < 1e-6);
        }
    }

    #[test]
    fn axial_statistics_treat_zero_and_pi_alike() {
        let t = OrientationTable::new();
        let mut s = AxialSum::default();
        // Levels 1 and 254 are the bins either side of 0 ≡ π.
        for _ in 0..10 {
            s.add(&t, 1);
            s.add(&t, 254);
        }
        assert!(s.std_dev() < 0.01, "{}", s.std_dev());
        let mut line = AxialSum::default();
        line.add(&t, 77);
        line.add(&t, 77);
        assert!(line.std_dev().is_sign_positive() && line.std_dev() < 1e-6);
        let m = s.mean().expect("mean");
        assert!(m.min(std::f64::consts::PI - m) < 0.01, "{m}");
        // Uniform over two bins π/2 apart: a corner, huge spread.
        let mut corner = AxialSum::default();
        corner.add(&t, 1);
        corner.add(&t, 128);
        assert!(corner.std_dev() > 1.0);
        // A spread of ±0.1 rad around π/2: σ of two points ±δ is about δ.
        let mut arc = AxialSum::default();
        let at = |a: f64| vgr_vision::encode_orientation(a as f32);
        arc.add(&t, at(std::f64::consts::FRAC_PI_2 - 0.1));
        arc.add(&t, at(std::f64::consts::FRAC_PI_2 + 0.1));
        assert!((arc.std_dev() - 0.1).abs() < 0.01, "{}", arc.std_dev());
    }
}
