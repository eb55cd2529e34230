//! Orientation of parts with n-fold symmetry (§3.2.1), where the inertial
//! axis is undefined.
//!
//! Angles are measured like [`Blob::orientation`]: from +x toward +y in pixel
//! coordinates. A polygon's rotation ψ is the direction of one of its side
//! normals, so an axis-aligned square or a hexagon with vertical left and
//! right sides has ψ = 0; ψ is defined modulo 2π/n.

use std::f64::consts::PI;

use crate::blob::Blob;
use crate::error::VisionError;
use crate::label::Labelling;

fn check_sides(sides: u32) -> Result<f64, VisionError> {
    if sides < 3 {
        return Err(VisionError::InvalidParameter {
            name: "sides",
            reason: format!("a polygon needs at least 3 sides, got {sides}"),
        });
    }
    Ok(f64::from(sides))
}

/// Rotation of a regular n-gon from its area and bounding-box width (§3.2.1),
/// folded into `[0, π/n]` for even n and `[0, π/2n]` for odd n.
///
/// Derived relation (the printed Eqs. 8–11 disagree with each other by a
/// factor 4 inside the root): a regular n-gon of circumradius R has area
/// `A = (n/2)·R²·sin(2π/n)`, so `R = √(2A / (n·sin(2π/n)))`. Its x-extent is
/// `R·(cos d₀ + cos d₁)` where d₀, d₁ are the angular distances from the +x and
/// −x directions to the nearest vertices:
/// - even n: d₀ = d₁ = π/n − ψ', so `a = 2R·cos(π/n − ψ')` and
///   `ψ' = π/n − acos(a / 2R)`;
/// - odd n: d₀ + d₁ = π/n, so `a = 2R·cos(π/2n)·cos(π/2n − ψ')` and
///   `ψ' = π/2n − acos(a / (2R·cos(π/2n)))`,
///
/// with ψ' the rotation ψ folded by the symmetries the width cannot see: the
/// n-fold rotation, the mirror image (which has the same bounding box) and,
/// for odd n, the point reflection. The width is stationary at both ends of
/// the fold, so there the angle is only good to about √(Δa/R) rad for a width
/// error Δa; [`polygon_angle_from_moments`] has no such weak spot.
///
/// # Errors
/// [`VisionError::InvalidParameter`] for fewer than 3 sides or a blob without
/// area.
///
/// ```
/// use image::{GrayImage, Luma};
/// // An axis-aligned 41×41 square.
/// let img = GrayImage::from_fn(60, 60, |x, y| Luma([if (10..51).contains(&x) && (10..51).contains(&y) { 255 } else { 0 }]));
/// let blob = &vgr_vision::label_blobs(&img).blobs[0];
/// let psi = vgr_vision::polygon_angle(blob, 4).unwrap();
/// assert!(psi.to_degrees() < 6.0);
/// ```
pub fn polygon_angle(blob: &Blob, sides: u32) -> Result<f64, VisionError> {
    let n = check_sides(sides)?;
    if blob.area == 0 {
        return Err(VisionError::InvalidParameter {
            name: "blob",
            reason: "the blob has no area".into(),
        });
    }
    let radius = (2.0 * blob.area as f64 / (n * (2.0 * PI / n).sin())).sqrt();
    let width = f64::from(blob.bbox.width());
    let angle = if sides.is_multiple_of(2) {
        PI / n - (width / (2.0 * radius)).clamp(-1.0, 1.0).acos()
    } else {
        let c = (PI / (2.0 * n)).cos();
        PI / (2.0 * n) - (width / (2.0 * radius * c)).clamp(-1.0, 1.0).acos()
    };
    Ok(angle.max(0.0))
}

/// Rotation ψ in `[0, 2π/n)` of a part with n-fold symmetry from its n-th
/// order complex moment `Cₙ = Σ (z − z̄)ⁿ`, `z = x + iy` over the blob's
/// pixels.
///
/// For an n-fold symmetric shape every lower non-zero-order moment of this
/// kind vanishes, while `Cₙ` turns by `nφ` when the shape turns by φ; for a
/// regular n-gon the far vertices dominate, so `arg Cₙ = n·(ψ + π/n)`
/// (a vertex sits at ψ + π/n). Unlike [`polygon_angle`] this sees the sign
/// of the rotation and is well conditioned at every angle.
///
/// # Errors
/// [`VisionError::InvalidParameter`] for fewer than 3 sides or a label with
/// no blob; [`VisionError::NoOrientation`] when `|Cₙ|` is negligible (a
/// disc, or a shape without n-fold structure).
///
/// ```
/// use image::{GrayImage, Luma};
/// // A 41×41 square turned by 10° (+x toward +y) about (50, 50).
/// let (s, c) = 10f64.to_radians().sin_cos();
/// let img = GrayImage::from_fn(100, 100, |x, y| {
///     let (dx, dy) = (f64::from(x) - 50.0, f64::from(y) - 50.0);
///     let (a, b) = (c * dx + s * dy, -s * dx + c * dy);
///     Luma([if a.abs() <= 20.5 && b.abs() <= 20.5 { 255 } else { 0 }])
/// });
/// let labelling = vgr_vision::label_blobs(&img);
/// let psi = vgr_vision::polygon_angle_from_moments(&labelling, 1, 4)?;
/// assert!((psi.to_degrees() - 10.0).abs() < 1.0);
/// # Ok::<(), vgr_vision::VisionError>(())
/// ```
pub fn polygon_angle_from_moments(
    labelling: &Labelling,
    label: u32,
    sides: u32,
) -> Result<f64, VisionError> {
    let n = check_sides(sides)?;
    let blob = labelling
        .blob(label)
        .ok_or_else(|| VisionError::InvalidParameter {
            name: "label",
            reason: format!("no blob has label {label}"),
        })?;
    let (cx, cy) = blob.centroid;
    let (w, h) = labelling.labels.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::NoOrientation { sides });
    }
    // The blob's box clipped to the label image: the fields are public, so
    // box and image need not agree.
    let bb = blob.bbox;
    let (right, bottom) = (bb.right.min(w - 1), bb.bottom.min(h - 1));
    // Radii relative to the farthest box corner (≥ every pixel's radius), so
    // rⁿ stays in [0, 1] for any n instead of overflowing to ∞ (NaN angles at
    // large n); the common factor cancels in arg Cₙ and in |Cₙ| / Σ rⁿ.
    let corner = |x: u32, y: u32| (f64::from(x) - cx).hypot(f64::from(y) - cy);
    let r_max = [
        corner(bb.left, bb.top),
        corner(right, bb.top),
        corner(bb.left, bottom),
        corner(right, bottom),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    if !(r_max > 0.0 && r_max.is_finite()) {
        return Err(VisionError::NoOrientation { sides });
    }
    let (mut re, mut im, mut norm) = (0f64, 0f64, 0f64);
    let width = w as usize;
    let raw = labelling.labels.as_raw();
    for y in bb.top..=bottom {
        let row = &raw[y as usize * width..][..width];
        for x in bb.left..=right {
            if row[x as usize] != label {
                continue;
            }
            let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
            // hypot, not √(dx² + dy²): a centroid far off (the fields are
            // public) squares to ∞ and the angle to NaN.
            let (r, phi) = (dx.hypot(dy) / r_max, dy.atan2(dx));
            let rn = r.powf(n);
            re += rn * (n * phi).cos();
            im += rn * (n * phi).sin();
            norm += rn;
        }
    }
    // |Cₙ| relative to Σ rⁿ: about 0.1–0.3 for polygons, ≲ 0.01 for a disc.
    if !(norm > 0.0 && norm.is_finite() && re.hypot(im) >= 0.02 * norm) {
        return Err(VisionError::NoOrientation { sides });
    }
    let vertex = im.atan2(re) / n;
    let period = 2.0 * PI / n;
    let angle = (vertex - PI / n).rem_euclid(period);
    if !angle.is_finite() {
        return Err(VisionError::NoOrientation { sides });
    }
    // rem_euclid can round up to the period itself: that is angle 0.
    Ok(if angle >= period { 0.0 } else { angle })
}
