//! Blob features of §3.2 (items 1–10) and their derived shape measures.

use std::f64::consts::PI;

/// Inclusive pixel bounding box of a blob.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BoundingBox {
    /// Leftmost column.
    pub left: u32,
    /// Rightmost column.
    pub right: u32,
    /// Topmost row (rows grow downward).
    pub top: u32,
    /// Bottommost row.
    pub bottom: u32,
}

impl BoundingBox {
    /// Width in pixels (`right − left + 1`); 0 for a hand-built box with
    /// `right < left`, saturating at `u32::MAX`.
    pub fn width(&self) -> u32 {
        span(self.left, self.right)
    }

    /// Height in pixels (`bottom − top + 1`); 0 for a hand-built box with
    /// `bottom < top`, saturating at `u32::MAX`.
    pub fn height(&self) -> u32 {
        span(self.top, self.bottom)
    }

    /// True if `(x, y)` lies inside the box.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= f64::from(self.left)
            && x <= f64::from(self.right)
            && y >= f64::from(self.top)
            && y <= f64::from(self.bottom)
    }
}

/// Pixels in the inclusive range `lo..=hi` (the fields are public, so a box
/// may come in inverted).
fn span(lo: u32, hi: u32) -> u32 {
    hi.checked_sub(lo).map_or(0, |d| d.saturating_add(1))
}

/// Central second moments of a blob, in px² (sums over its pixels, not
/// normalised by area): `mu20 = Σ(x − x̄)²`, `mu02 = Σ(y − ȳ)²`,
/// `mu11 = Σ(x − x̄)(y − ȳ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CentralMoments {
    /// Σ(x − x̄)².
    pub mu20: f64,
    /// Σ(y − ȳ)².
    pub mu02: f64,
    /// Σ(x − x̄)(y − ȳ).
    pub mu11: f64,
}

/// One 8-connected region and its features (§3.2).
///
/// Pixel coordinates: x (column) grows to the right, y (row) downward; a
/// pixel's centre is at its integer coordinates.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Blob {
    /// Label in the [`Labelling`](crate::Labelling) image (`1..`; 0 is
    /// background).
    pub label: u32,
    /// The blob's first pixel in raster order (topmost row, leftmost in it):
    /// a seed that identifies the blob and lies on its outer contour.
    pub seed: (u32, u32),
    /// Number of pixels (item 1).
    pub area: u64,
    /// Number of boundary pixels (item 2): pixels with a 4-neighbour in the
    /// background or off the image. They form the 8-connected inner boundary,
    /// holes included.
    pub perimeter: u64,
    /// Length of the outer contour in px: the 8-connected chain code through
    /// the outer boundary pixels, with the corrected weights of Vossepoel and
    /// Smeulders (0.980 per axis step, 1.406 per diagonal step, −0.091 per
    /// corner; plain 1 and √2 overestimate by up to 8 %), plus π for the half
    /// pixel between the pixel-centre contour and the true edge (an outward
    /// offset d lengthens a closed curve by 2πd). A digital disc of radius r
    /// reads 2πr within about 0.3 %.
    pub perimeter_length: f64,
    /// Centre of area (x̄, ȳ) (items 4–5).
    pub centroid: (f64, f64),
    /// Central second moments.
    pub moments: CentralMoments,
    /// Inertial angle of the major axis (item 6), `½·atan2(2μ11, μ20 − μ02)`,
    /// in `(−π/2, π/2]`, measured from +x toward +y (clockwise on screen).
    /// `vgr_kinematics::ImageState::theta` measures the other way
    /// (counter-clockwise as displayed), so it is `−orientation`:
    /// `ImageState::theta_from_pixel_angle(blob.orientation)`.
    /// Undefined (0) for shapes with more than two-fold symmetry: see
    /// [`polygon_angle`](crate::polygon_angle).
    pub orientation: f64,
    /// Bounding box (items 7–10).
    pub bbox: BoundingBox,
    /// True if the blob has a pixel in the first or last row or column.
    pub touches_border: bool,
}

impl Blob {
    /// Compactness `p²/(4πA)` (Eq. 43) from [`Blob::perimeter_length`]: 1 for a
    /// disc, larger for anything else. Digital discs read 1.000 ± 0.006; the
    /// isoperimetric inequality says no shape is below 1, so estimator noise
    /// under 1 is clamped to 1.
    pub fn compactness(&self) -> f64 {
        let c = self.perimeter_length * self.perimeter_length / (4.0 * PI * self.area as f64);
        if c.is_nan() { c } else { c.max(1.0) }
    }

    /// Circularity `4πA/p²`, the inverse of [`Blob::compactness`]: 1 for a
    /// disc; §3.2 calls a blob above 0.8 a circle.
    pub fn circularity(&self) -> f64 {
        1.0 / self.compactness()
    }

    /// Squareness `4√A / p` (§3.2: for a square √A equals a quarter of the
    /// perimeter): 1 for a square, 2/√π ≈ 1.13 for a disc, smaller for
    /// elongated shapes.
    pub fn squareness(&self) -> f64 {
        4.0 * (self.area as f64).sqrt() / self.perimeter_length
    }

    /// Perimeter count over area: the shape filter's measure (§3.1), large
    /// for ragged specular artefacts.
    pub fn perimeter_ratio(&self) -> f64 {
        self.perimeter as f64 / self.area as f64
    }

    /// Lengths (px) of the major and minor semi-axes of the ellipse with the
    /// same area and second moments.
    pub fn axes(&self) -> (f64, f64) {
        let n = self.area as f64;
        let (a, b, c) = (
            self.moments.mu20 / n,
            self.moments.mu02 / n,
            self.moments.mu11 / n,
        );
        let common = ((a - b) * (a - b) + 4.0 * c * c).sqrt();
        let major = (2.0 * (a + b + common)).max(0.0).sqrt();
        let minor = (2.0 * (a + b - common)).max(0.0).sqrt();
        (major, minor)
    }
}

/// Accumulates a blob's features while the brushfire visits its pixels.
/// Sums are relative to the seed and kept in `i128`, so they are exact for
/// any image that fits in memory.
#[derive(Debug, Clone)]
pub(crate) struct Accumulator {
    seed: (u32, u32),
    area: u64,
    perimeter: u64,
    sx: i128,
    sy: i128,
    sxx: i128,
    syy: i128,
    sxy: i128,
    bbox: BoundingBox,
    touches_border: bool,
}

impl Accumulator {
    pub fn new(seed: (u32, u32)) -> Self {
        Self {
            seed,
            area: 0,
            perimeter: 0,
            sx: 0,
            sy: 0,
            sxx: 0,
            syy: 0,
            sxy: 0,
            bbox: BoundingBox {
                left: seed.0,
                right: seed.0,
                top: seed.1,
                bottom: seed.1,
            },
            touches_border: false,
        }
    }

    /// Adds the run of pixels `xl..=xr` in row `y`, `boundary` of which are
    /// boundary pixels. Power sums of the run in closed form.
    pub fn add_run(&mut self, y: u32, xl: u32, xr: u32, boundary: u64, on_border: bool) {
        // Σ_{i=a}^{b} i² = P(b) − P(a − 1) with P(k) = k(k + 1)(2k + 1)/6, an
        // identity for every integer k, negative included.
        fn p2(k: i128) -> i128 {
            k * (k + 1) * (2 * k + 1) / 6
        }
        let a = i128::from(xl) - i128::from(self.seed.0);
        let b = i128::from(xr) - i128::from(self.seed.0);
        let dy = i128::from(y) - i128::from(self.seed.1);
        let n = b - a + 1;
        let sum_x = (a + b) * n / 2;
        self.area += n as u64;
        self.perimeter += boundary;
        self.sx += sum_x;
        self.sy += n * dy;
        self.sxx += p2(b) - p2(a - 1);
        self.syy += n * dy * dy;
        self.sxy += sum_x * dy;
        self.bbox.left = self.bbox.left.min(xl);
        self.bbox.right = self.bbox.right.max(xr);
        self.bbox.bottom = self.bbox.bottom.max(y);
        self.touches_border |= on_border;
    }

    pub fn finish(self, label: u32, perimeter_length: f64) -> Blob {
        let n = self.area as f64;
        let (mx, my) = (self.sx as f64 / n, self.sy as f64 / n);
        let mu20 = self.sxx as f64 - self.sx as f64 * mx;
        let mu02 = self.syy as f64 - self.sy as f64 * my;
        let mu11 = self.sxy as f64 - self.sx as f64 * my;
        Blob {
            label,
            seed: self.seed,
            area: self.area,
            perimeter: self.perimeter,
            perimeter_length,
            centroid: (f64::from(self.seed.0) + mx, f64::from(self.seed.1) + my),
            moments: CentralMoments { mu20, mu02, mu11 },
            orientation: inertial_angle(mu20, mu02, mu11),
            bbox: self.bbox,
            touches_border: self.touches_border,
        }
    }
}

/// `½·atan2(2μ11, μ20 − μ02)` folded into `(−π/2, π/2]`; 0 when the second
/// moments are isotropic.
fn inertial_angle(mu20: f64, mu02: f64, mu11: f64) -> f64 {
    let angle = 0.5 * (2.0 * mu11).atan2(mu20 - mu02);
    if angle <= -PI / 2.0 {
        angle + PI
    } else {
        angle
    }
}
