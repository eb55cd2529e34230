//! Scoring grasps the way the grasp-detection literature does: grasp
//! rectangles, their rotated-rectangle Jaccard index, and the Cornell
//! Grasping Dataset's "rectangle metric".
//!
//! A two-finger grasp is drawn as a rectangle centred on the grasp: its
//! length runs along the closing direction and is the jaw opening, its
//! height runs along the jaw plates (GG-CNN's convention: half the length).
//! A predicted rectangle is correct when its angle is within 30° (modulo
//! 180°) of some hand-labelled positive rectangle and their Jaccard index
//! (intersection over union) exceeds 0.25 (Jiang, Moseson, Saxena 2011).
//!
//! ```
//! use vgr_grasp::benchmark::{CornellCriterion, GraspRectangle};
//! let labelled = GraspRectangle::from_corners([(10.0, 10.0), (40.0, 10.0), (40.0, 34.0), (10.0, 34.0)])?;
//! let predicted = GraspRectangle::new((26.0, 23.0), 0.2, 36.0, 18.0)?;
//! assert!((labelled.angle).abs() < 1e-12 && (labelled.length - 30.0).abs() < 1e-12);
//! assert!(CornellCriterion::default().is_correct(&predicted, &[labelled]));
//! # Ok::<(), vgr_grasp::benchmark::BenchmarkError>(())
//! ```

use thiserror::Error;

use crate::report::Grasp;

/// What went wrong reading or building a grasp rectangle.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum BenchmarkError {
    /// A rectangle with a non-finite value, or non-positive sides.
    #[error("invalid rectangle: {0}")]
    InvalidRectangle(String),
    /// A line of a rectangle file that is not two numbers.
    #[error("line {line}: expected two numbers \"x y\", got {text:?}")]
    BadLine {
        /// 1-based line number.
        line: usize,
        /// The line.
        text: String,
    },
    /// A rectangle file whose number of corner lines is not a multiple of 4.
    #[error("{lines} corner lines is not a whole number of rectangles (4 lines each)")]
    Incomplete {
        /// Corner lines read.
        lines: usize,
    },
}

/// An oriented grasp rectangle in image pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GraspRectangle {
    /// Centre (u, v), px.
    pub center: (f64, f64),
    /// Direction of the length (the closing direction), rad, from +u toward
    /// +v, in `[−π/2, π/2)`.
    pub angle: f64,
    /// Side along the closing direction, px.
    pub length: f64,
    /// Side along the jaw plates, px.
    pub height: f64,
}

/// The angle folded modulo π into `[−π/2, π/2)`.
fn fold(angle: f64) -> f64 {
    let pi = std::f64::consts::PI;
    (angle + pi / 2.0).rem_euclid(pi) - pi / 2.0
}

impl GraspRectangle {
    /// A rectangle from its centre, angle (folded modulo π) and sides.
    ///
    /// # Errors
    /// [`BenchmarkError::InvalidRectangle`] for non-finite values or sides
    /// that are not positive.
    pub fn new(
        center: (f64, f64),
        angle: f64,
        length: f64,
        height: f64,
    ) -> Result<Self, BenchmarkError> {
        let finite = [center.0, center.1, angle, length, height]
            .iter()
            .all(|v| v.is_finite());
        if !finite || length <= 0.0 || height <= 0.0 {
            return Err(BenchmarkError::InvalidRectangle(format!(
                "centre {center:?}, angle {angle}, sides {length} × {height}"
            )));
        }
        Ok(Self {
            center,
            angle: fold(angle),
            length,
            height,
        })
    }

    /// The rectangle of a planned grasp for jaws that open `opening` px
    /// before they close (the planner's gripper opens fully first, so pass
    /// its `max_opening`): centred on the grasp, length `opening` along
    /// p1→p2, height half of it.
    ///
    /// # Errors
    /// As [`GraspRectangle::new`].
    pub fn from_grasp(grasp: &Grasp, opening: f64) -> Result<Self, BenchmarkError> {
        Self::new(grasp.center, grasp.angle, opening, opening / 2.0)
    }

    /// A rectangle from its four corners in order, the first side (corner 1
    /// → 2) along the closing direction, the second (2 → 3) along a jaw
    /// plate: the Cornell files' convention. The corners need not be an
    /// exact rectangle (labels are hand-drawn): the centre is their mean,
    /// the sides the means of opposite sides.
    ///
    /// # Errors
    /// As [`GraspRectangle::new`].
    pub fn from_corners(c: [(f64, f64); 4]) -> Result<Self, BenchmarkError> {
        let d = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0).hypot(b.1 - a.1);
        let length = (d(c[0], c[1]) + d(c[3], c[2])) / 2.0;
        let height = (d(c[1], c[2]) + d(c[0], c[3])) / 2.0;
        let center = (
            c.iter().map(|p| p.0).sum::<f64>() / 4.0,
            c.iter().map(|p| p.1).sum::<f64>() / 4.0,
        );
        let angle = (c[1].1 - c[0].1).atan2(c[1].0 - c[0].0);
        Self::new(center, angle, length, height)
    }

    /// The corners, counter-clockwise in image coordinates as displayed.
    pub fn corners(&self) -> [(f64, f64); 4] {
        let (c, s) = (self.angle.cos(), self.angle.sin());
        let (hl, hh) = (self.length / 2.0, self.height / 2.0);
        let at = |a: f64, b: f64| (self.center.0 + a * c - b * s, self.center.1 + a * s + b * c);
        [at(-hl, -hh), at(hl, -hh), at(hl, hh), at(-hl, hh)]
    }

    /// The area, px².
    pub fn area(&self) -> f64 {
        self.length * self.height
    }

    /// The angle between the two rectangles' closing directions, modulo π,
    /// in `[0, π/2]`, rad.
    pub fn angle_difference(&self, other: &GraspRectangle) -> f64 {
        fold(self.angle - other.angle).abs()
    }

    /// Intersection over union of the two rotated rectangles, in `[0, 1]`.
    pub fn jaccard(&self, other: &GraspRectangle) -> f64 {
        let inter = signed_area(&clip(&self.corners(), &other.corners())).abs();
        let union = self.area() + other.area() - inter;
        if union <= 0.0 {
            return 0.0;
        }
        (inter / union).clamp(0.0, 1.0)
    }
}

/// Signed polygon area by the shoelace formula (positive for
/// counter-clockwise vertices in a y-up frame); 0 for fewer than 3 vertices.
fn signed_area(p: &[(f64, f64)]) -> f64 {
    let n = p.len();
    if n < 3 {
        return 0.0;
    }
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    twice / 2.0
}

/// Sutherland–Hodgman: `subject` clipped by the convex polygon `clipper`
/// (both convex here, so the result is their exact intersection).
fn clip(subject: &[(f64, f64)], clipper: &[(f64, f64); 4]) -> Vec<(f64, f64)> {
    // Orientation of the clipper, so "inside" is the left or right of each edge.
    let orientation = signed_area(clipper).signum();
    let mut output: Vec<(f64, f64)> = subject.to_vec();
    for i in 0..4 {
        if output.is_empty() {
            break;
        }
        let (a, b) = (clipper[i], clipper[(i + 1) % 4]);
        let side =
            |p: (f64, f64)| orientation * ((b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0));
        let input = std::mem::take(&mut output);
        for j in 0..input.len() {
            let (p, q) = (input[j], input[(j + 1) % input.len()]);
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                output.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let t = sp / (sp - sq);
                output.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
            }
        }
    }
    output
}

/// Reads a Cornell grasp-rectangle file: four `x y` corner lines per
/// rectangle, corners 1 → 2 along the closing direction. Rectangles with a
/// NaN coordinate (some positive files have them) are skipped; blank lines
/// are ignored.
///
/// # Errors
/// [`BenchmarkError::BadLine`] for a line that is not two numbers,
/// [`BenchmarkError::Incomplete`] when the corner lines do not make whole
/// rectangles.
///
/// ```
/// use vgr_grasp::benchmark::parse_cornell_rectangles;
/// let text = "10 10\n40 10\n40 34\n10 34\nNaN NaN\nNaN NaN\nNaN NaN\nNaN NaN\n";
/// let rects = parse_cornell_rectangles(text)?;
/// assert_eq!(rects.len(), 1);
/// assert_eq!(rects[0].center, (25.0, 22.0));
/// # Ok::<(), vgr_grasp::benchmark::BenchmarkError>(())
/// ```
pub fn parse_cornell_rectangles(text: &str) -> Result<Vec<GraspRectangle>, BenchmarkError> {
    let mut corners = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let values: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| BenchmarkError::BadLine {
                line: n + 1,
                text: line.to_string(),
            })?;
        let [x, y] = values[..] else {
            return Err(BenchmarkError::BadLine {
                line: n + 1,
                text: line.to_string(),
            });
        };
        corners.push((x, y));
    }
    if corners.len() % 4 != 0 {
        return Err(BenchmarkError::Incomplete {
            lines: corners.len(),
        });
    }
    Ok(corners
        .chunks_exact(4)
        .filter_map(|c| GraspRectangle::from_corners([c[0], c[1], c[2], c[3]]).ok())
        .collect())
}

/// The rectangle metric's thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CornellCriterion {
    /// Largest angle difference to a positive rectangle, rad (default 30°).
    pub max_angle: f64,
    /// The Jaccard index must exceed this (default 0.25).
    pub min_jaccard: f64,
}

impl Default for CornellCriterion {
    fn default() -> Self {
        Self {
            max_angle: 30f64.to_radians(),
            min_jaccard: 0.25,
        }
    }
}

impl CornellCriterion {
    /// True when `predicted` matches some positive rectangle.
    pub fn is_correct(&self, predicted: &GraspRectangle, positives: &[GraspRectangle]) -> bool {
        positives.iter().any(|p| self.matches(predicted, p))
    }

    /// True when `predicted` matches this one positive rectangle.
    pub fn matches(&self, predicted: &GraspRectangle, positive: &GraspRectangle) -> bool {
        predicted.angle_difference(positive) <= self.max_angle
            && predicted.jaccard(positive) > self.min_jaccard
    }
}
