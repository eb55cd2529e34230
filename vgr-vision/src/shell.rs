//! Hole filling and the boundary image of §3.3 (Fig. 4).
//!
//! The pipeline: hole-free mask → a few iterations of a 3×3 binomial smoothing
//! filter → 3×3 Sobel on the boundary pixels → each gradient summed with those
//! of its boundary neighbours → the orientation, folded into `[0, π)`. Everything runs inside the mask's bounding box grown by a
//! margin, which keeps a 640×480 frame with one part well under a millisecond.

use image::GrayImage;

use crate::boundary_image::{BoundaryImage, INTERIOR, encode_orientation};
use crate::error::VisionError;
use crate::window::{Window, fill_local_holes, nonzero_bbox};

/// Upper limit on [`ShellParams::smoothing_iterations`]: beyond this the
/// smoothing washes out every corner and only costs time.
pub const MAX_SMOOTHING_ITERATIONS: u32 = 32;
/// Upper limit on [`ShellParams::normal_radius`].
pub const MAX_NORMAL_RADIUS: u32 = 16;

/// Parameters of [`boundary_image`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct ShellParams {
    /// Iterations of the 3×3 binomial smoothing filter applied to the
    /// hole-free mask before the Sobel operator (§3.3: the gradient is noisy on
    /// a raw digital edge). `0..=`[`MAX_SMOOTHING_ITERATIONS`]. `n` passes act
    /// like a Gaussian with σ = √(n/2) px (default 3: σ ≈ 1.2 px).
    pub smoothing_iterations: u32,
    /// Fill the mask's holes first (§3.3: the planner only grasps the exterior
    /// boundary). Turn off only for masks known to be hole-free.
    pub fill_holes: bool,
    /// Radius (px, `0..=`[`MAX_NORMAL_RADIUS`]) of the disc over which the Sobel
    /// gradients of neighbouring boundary pixels are summed into each pixel's
    /// normal; 0 uses each pixel's own gradient. With the defaults (3
    /// iterations, radius 4) the normal of a digital disc of radius 40 stays
    /// within ~3° of radial and a digital line at any angle within ~3° of its
    /// normal (a 3×3 stencil alone sees the staircase: ~7° at 5° slope), while
    /// corners round over ~6 px.
    pub normal_radius: u32,
}

impl Default for ShellParams {
    fn default() -> Self {
        Self {
            smoothing_iterations: 3,
            fill_holes: true,
            normal_radius: 4,
        }
    }
}

impl ShellParams {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), VisionError> {
        if self.smoothing_iterations > MAX_SMOOTHING_ITERATIONS {
            return Err(VisionError::InvalidParameter {
                name: "smoothing_iterations",
                reason: format!(
                    "{} exceeds the maximum of {MAX_SMOOTHING_ITERATIONS}",
                    self.smoothing_iterations
                ),
            });
        }
        if self.normal_radius > MAX_NORMAL_RADIUS {
            return Err(VisionError::InvalidParameter {
                name: "normal_radius",
                reason: format!(
                    "{} exceeds the maximum of {MAX_NORMAL_RADIUS}",
                    self.normal_radius
                ),
            });
        }
        Ok(())
    }
}

/// Fills the holes of a binary mask (§3.3): every nonzero pixel is part, and
/// so is every zero pixel that is not 4-connected to the image border through
/// zero pixels. Returns 255 for part, 0 for background.
///
/// Parts count as 8-connected, so background regions are 4-connected: a ring
/// closed only by diagonal steps still has an inside to fill.
///
/// ```
/// use image::{GrayImage, Luma};
/// let mut ring = GrayImage::new(5, 5);
/// for (x, y) in [(1, 1), (2, 1), (3, 1), (1, 2), (3, 2), (1, 3), (2, 3), (3, 3)] {
///     ring.put_pixel(x, y, Luma([255]));
/// }
/// let solid = vgr_vision::fill_holes(&ring);
/// assert_eq!(solid.get_pixel(2, 2)[0], 255);
/// assert_eq!(solid.get_pixel(0, 0)[0], 0);
/// ```
pub fn fill_holes(mask: &GrayImage) -> GrayImage {
    let mut out = GrayImage::new(mask.width(), mask.height());
    let Some(bbox) = nonzero_bbox(mask) else {
        return out;
    };
    let window = Window::around(bbox, 1);
    let mut local = window.load_mask(mask);
    fill_local_holes(&mut local, window.width, window.height);
    for p in &mut local {
        *p = if *p != 0 { INTERIOR } else { 0 };
    }
    window.store(&local, &mut out);
    out
}

/// The boundary image of §3.3 (Fig. 4) for a mask (nonzero = part).
///
/// Background pixels are 0 and interior pixels 255. A part pixel is a boundary
/// pixel when at least one of its 8 neighbours is background (pixels outside
/// the image count as background); it carries the orientation `θ ∈ [0, π)` of
/// the surface normal, encoded by [`encode_orientation`]. The normal is the
/// gradient of the smoothed hole-free mask: in pixel coordinates (x right,
/// y down) the normal is ±(cos θ, sin θ). Where the gradient vanishes (a lone
/// pixel) θ is 0.
///
/// Boundary pixels defined this way form a closed shell: every 8-connected
/// digital path from an interior pixel to the background (or off the image)
/// steps on a boundary pixel, because its last part pixel has a background
/// 8-neighbour.
///
/// # Errors
/// [`VisionError::EmptyImage`] for a 0-pixel mask,
/// [`VisionError::InvalidParameter`] for too many smoothing iterations.
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_vision::{ShellParams, boundary_image};
/// let mask = GrayImage::from_fn(64, 64, |x, y| {
///     let (dx, dy) = (x as f32 - 32.0, y as f32 - 32.0);
///     Luma([if dx * dx + dy * dy <= 400.0 { 255 } else { 0 }])
/// });
/// let shell = boundary_image(&mask, &ShellParams::default()).unwrap();
/// assert!(shell.is_interior(32, 32));
/// // The rightmost pixel of the disc: its normal is horizontal.
/// let theta = shell.normal_at(52, 32).unwrap();
/// assert!(theta.min(std::f32::consts::PI - theta) < 0.05);
/// ```
pub fn boundary_image(
    mask: &GrayImage,
    params: &ShellParams,
) -> Result<BoundaryImage, VisionError> {
    params.validate()?;
    if mask.width() == 0 || mask.height() == 0 {
        return Err(VisionError::EmptyImage {
            width: mask.width(),
            height: mask.height(),
        });
    }
    let mut out = GrayImage::new(mask.width(), mask.height());
    let Some(bbox) = nonzero_bbox(mask) else {
        return Ok(BoundaryImage::from_encoded(out));
    };
    let iterations = params.smoothing_iterations as usize;
    // The part stays `iterations + 2` pixels from the window frame, so the
    // smoothed field is exactly zero on the frame and the Sobel stencil of a
    // boundary pixel never leaves the window.
    let window = Window::around(
        bbox,
        (iterations + 2).max(params.normal_radius as usize + 1),
    );
    let (w, h) = (window.width, window.height);
    let mut local = window.load_mask(mask);
    if params.fill_holes {
        fill_local_holes(&mut local, w, h);
    }
    let field = smoothed(&local, w, h, iterations);

    // Pass 1: classify, and keep the Sobel gradient of every boundary pixel.
    // Boundary pixels come out in raster order; `row_start[y]` indexes the
    // first one in row y.
    let mut encoded = vec![0u8; local.len()];
    let mut boundary: Vec<(usize, usize)> = Vec::new();
    let mut gradient: Vec<[f32; 2]> = Vec::new();
    let mut row_start = Vec::with_capacity(h + 1);
    row_start.push(0); // row 0: the frame, never part
    // A part pixel is interior when its whole 3×3 neighbourhood is part: a
    // vertical AND of three rows, then a horizontal AND of three columns.
    // Written as plain slice loops so they vectorise.
    let mut vertical = vec![0u8; w];
    for y in 1..h - 1 {
        row_start.push(boundary.len());
        let (above, rest) = local[(y - 1) * w..].split_at(w);
        let (centre, below) = rest.split_at(w);
        for (((v, &a), &c), &b) in vertical.iter_mut().zip(above).zip(centre).zip(&below[..w]) {
            *v = a & c & b;
        }
        let out_row = &mut encoded[y * w..][..w];
        for x in 1..w - 1 {
            let interior = vertical[x - 1] & vertical[x] & vertical[x + 1];
            out_row[x] = interior * INTERIOR;
        }
        for x in 1..w - 1 {
            if centre[x] != 0 && out_row[x] == 0 {
                let i = y * w + x;
                gradient.push(sobel(&field, w, i));
                boundary.push((x, y));
            }
        }
    }
    row_start.extend([boundary.len(); 2]); // row h − 1 (frame) and the end
    // Pass 2: average the gradients of the boundary pixels within
    // `normal_radius` that face the same way (positive dot product, so the far
    // side of a thin part does not cancel the sum). Along a shallow digital
    // line this spans the staircase steps that a 3×3 stencil on a lightly
    // smoothed mask cannot see past. Neighbours are found row by row in the
    // raster-ordered list, which stays small and cache-resident.
    let r = params.normal_radius as usize;
    let half_widths: Vec<usize> = (0..=r).map(|dy| (r * r - dy * dy).isqrt()).collect();
    for (k, &(x, y)) in boundary.iter().enumerate() {
        let [cx, cy] = gradient[k];
        let (mut sx, mut sy) = (0f32, 0f32);
        for ny in y.saturating_sub(r)..=(y + r).min(h - 1) {
            let hw = half_widths[ny.abs_diff(y)];
            let row = &boundary[row_start[ny]..row_start[ny + 1]];
            let first = row.partition_point(|&(bx, _)| bx + hw < x);
            for (j, &(bx, _)) in row.iter().enumerate().skip(first) {
                if bx > x + hw {
                    break;
                }
                let [gx, gy] = gradient[row_start[ny] + j];
                if gx * cx + gy * cy > 0.0 {
                    sx += gx;
                    sy += gy;
                }
            }
        }
        let theta = if sx == 0.0 && sy == 0.0 {
            0.0
        } else {
            sy.atan2(sx)
        };
        encoded[y * w + x] = encode_orientation(theta);
    }
    window.store(&encoded, &mut out);
    Ok(BoundaryImage::from_encoded(out))
}

/// The 0/1 mask as a field smoothed by `iterations` passes of the separable
/// 3×3 binomial filter (1 2 1)/4 ⊗ (1 2 1)/4. The outermost rows and columns
/// stay zero, which is exact given the window margin.
fn smoothed(mask: &[u8], w: usize, h: usize, iterations: usize) -> Vec<f32> {
    let mut field: Vec<f32> = mask.iter().map(|&p| f32::from(p)).collect();
    let mut tmp = vec![0f32; field.len()];
    for _ in 0..iterations {
        for (src, dst) in field.chunks_exact(w).zip(tmp.chunks_exact_mut(w)) {
            for x in 1..w - 1 {
                dst[x] = 0.25 * (src[x - 1] + src[x + 1]) + 0.5 * src[x];
            }
        }
        for y in 1..h - 1 {
            let (above, rest) = tmp[(y - 1) * w..].split_at(w);
            let (centre, below) = rest.split_at(w);
            let dst = &mut field[y * w..][..w];
            for x in 0..w {
                dst[x] = 0.25 * (above[x] + below[x]) + 0.5 * centre[x];
            }
        }
    }
    field
}

/// The 3×3 Sobel gradient `[gx, gy]` of `field` at index `i` (not on the
/// window frame).
fn sobel(field: &[f32], w: usize, i: usize) -> [f32; 2] {
    let p = |j: usize| field[j];
    let gx = (p(i - w + 1) + 2.0 * p(i + 1) + p(i + w + 1))
        - (p(i - w - 1) + 2.0 * p(i - 1) + p(i + w - 1));
    let gy = (p(i + w - 1) + 2.0 * p(i + w) + p(i + w + 1))
        - (p(i - w - 1) + 2.0 * p(i - w) + p(i - w + 1));
    [gx, gy]
}
