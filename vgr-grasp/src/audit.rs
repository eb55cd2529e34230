//! An independent audit of a planned grasp, computed from the part's mask
//! alone: it shares no code with the planner (no boundary-image normals, no
//! quantised rays), so a planner defect shows up as a failed check.
//!
//! The checks, each with its measured value and limit:
//! - **contacts on the boundary**: each contact lies within 1.5 px of a part
//!   pixel that has a background 8-neighbour;
//! - **segment inside**: sampled every ¼ px, the segment p1 → p2 stays on
//!   part pixels (or between two that touch diagonally) but for at most 1 px
//!   (rounding at its two ends);
//! - **antipodal at each contact**: the grasp line lies inside the friction
//!   cone (`atan μ`, plus 0.15 rad for the disagreement of two normal
//!   estimates) of every surface normal within 3 px of the contact that
//!   faces the finger (from the boundary pixel toward the finger the part
//!   ends within 1.5 px and stays off for 2 px), each normal the gradient of the mask smoothed by a
//!   Gaussian of σ = 2 px (larger σ reaches across thin parts and flips).
//!   Taking every normal near the contact is an honest normal cone: on a
//!   straight or gently curved edge they agree, at a vertex they span the
//!   two edges and the check fails. A boundary pixel behind a thin wall (the
//!   far side of a sliver, the tip of a slit) is no surface the finger
//!   touches, so it is left out;
//! - **width** within the gripper's openings;
//! - **fingers free**: part pixels whose centres lie at least 1 px inside
//!   the fingers at the open jaw or the bands they sweep while closing (the
//!   planner's collision model, rasterised here by pixel centres; the 1 px
//!   leaves out the edge pixels two rasterisations may count differently) at
//!   most `collision_tolerance`.

use image::GrayImage;

use crate::config::PlannerConfig;
use crate::error::GraspError;
use crate::gripper::Gripper;
use crate::report::Grasp;

/// Which property a check is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CheckKind {
    /// Distance from contact p1 to the part's boundary, px.
    FirstContactOnBoundary,
    /// Distance from contact p2 to the part's boundary, px.
    SecondContactOnBoundary,
    /// Longest stretch of the segment p1 → p2 off the part, px.
    SegmentInside,
    /// Largest angle between the grasp line and a normal near p1, rad.
    FirstContactAntipodal,
    /// Largest angle between the grasp line and a normal near p2, rad.
    SecondContactAntipodal,
    /// Contact distance below the minimum opening, px (0 when wide enough).
    WidthAtLeastMinimum,
    /// Contact distance above the maximum opening, px (0 when it fits).
    WidthAtMostMaximum,
    /// Part pixels under the fingers and their closing bands.
    FingersFree,
}

/// One check: what was measured and the limit it is held to (`passed` is
/// `measured <= limit`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AuditCheck {
    /// The property.
    pub kind: CheckKind,
    /// The measured value (units in [`CheckKind`]).
    pub measured: f64,
    /// The largest passing value.
    pub limit: f64,
    /// `measured <= limit`.
    pub passed: bool,
}

/// The result of [`verify_grasp`]: every check, in [`CheckKind`] order.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GraspAudit {
    /// The checks.
    pub checks: Vec<AuditCheck>,
}

impl GraspAudit {
    /// True when every check passed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }

    /// The checks that failed.
    pub fn failures(&self) -> impl Iterator<Item = &AuditCheck> {
        self.checks.iter().filter(|c| !c.passed)
    }

    /// The check of one kind.
    pub fn check(&self, kind: CheckKind) -> Option<&AuditCheck> {
        self.checks.iter().find(|c| c.kind == kind)
    }
}

/// Smoothing of the mask for the audit's normals, px.
const NORMAL_SIGMA: f64 = 2.0;
/// How far along the boundary from a contact the normal cone reaches, px.
const CONE_RADIUS: i32 = 3;
/// How far toward the finger a boundary pixel's part may reach and the pixel
/// still face the finger, px: its own half pixel, and one more for a
/// staircase edge seen at a slant.
const FACING_REACH: f64 = 1.5;
/// How far past that the way to the finger must stay off the part, px: a
/// gap up to the normals' σ wide is a slit they do not resolve, no way in
/// for a finger (a wider gap is the fingers-free check's business).
const FACING_CLEAR: f64 = NORMAL_SIGMA;
/// How far the audit's normals may differ from the planner's before a grasp
/// at the edge of the friction cone fails, rad (8.6°): two estimates of a
/// digital boundary's normal disagree by a few degrees (the boundary image
/// sums gradients over 4 px, the audit smooths by σ = 2 px; up to 7.5° on
/// the vendored silhouettes). On parts thinner than 2σ = 4 px the audit's
/// normals mean little, and a grasp across such a sliver may fail here.
const NORMAL_TOLERANCE: f64 = 0.15;
/// How far from the boundary a contact may lie, px.
const CONTACT_TOLERANCE: f64 = 1.5;
/// How much of the segment may lie off the part, px.
const SEGMENT_TOLERANCE: f64 = 1.0;

/// Re-checks `grasp` against the part's mask (nonzero pixels are part: a
/// `vgr_vision` mask, or a `BoundaryImage::as_image()`), for `gripper` and
/// the friction and collision tolerance of `config`. See the module docs
/// for the checks.
///
/// # Errors
/// [`GraspError::InvalidGripper`] / [`GraspError::InvalidConfig`] for bad
/// parameters, [`GraspError::InvalidGrasp`] for a grasp with non-finite
/// contacts.
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_grasp::{Gripper, PlannerConfig, plan_grasp, verify_grasp};
/// use vgr_vision::{ShellParams, boundary_image};
/// // A 30 × 60 px bar.
/// let mask = GrayImage::from_fn(100, 100, |x, y| {
///     Luma([if (35..65).contains(&x) && (20..80).contains(&y) { 255 } else { 0 }])
/// });
/// let gripper = Gripper::new(5.0, 40.0, 6.0, 6.0);
/// let config = PlannerConfig::default();
/// let boundary = boundary_image(&mask, &ShellParams::default())?;
/// let grasp = plan_grasp(&boundary, (49.5, 49.5), &gripper, &config)?.grasp.expect("graspable");
/// assert!(verify_grasp(&grasp, &mask, &gripper, &config)?.passed());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn verify_grasp(
    grasp: &Grasp,
    mask: &GrayImage,
    gripper: &Gripper,
    config: &PlannerConfig,
) -> Result<GraspAudit, GraspError> {
    gripper.validate()?;
    config.validate()?;
    let finite = [grasp.p1.0, grasp.p1.1, grasp.p2.0, grasp.p2.1]
        .iter()
        .all(|v| v.is_finite() && v.abs() < 1e9);
    if !finite {
        return Err(GraspError::InvalidGrasp {
            reason: format!("contacts {:?} and {:?} are not finite", grasp.p1, grasp.p2),
        });
    }
    let part = Mask { mask };
    let (p1, p2) = (grasp.p1, grasp.p2);
    let width = (p2.0 - p1.0).hypot(p2.1 - p1.1);
    let cone = config.friction_angle();
    let check = |kind, measured: f64, limit: f64| AuditCheck {
        kind,
        measured,
        limit,
        passed: measured <= limit,
    };
    let line = (p2.1 - p1.1).atan2(p2.0 - p1.0);
    let fingers = part.under_fingers(grasp, gripper);
    let checks = vec![
        check(
            CheckKind::FirstContactOnBoundary,
            part.distance_to_boundary(p1),
            CONTACT_TOLERANCE,
        ),
        check(
            CheckKind::SecondContactOnBoundary,
            part.distance_to_boundary(p2),
            CONTACT_TOLERANCE,
        ),
        check(
            CheckKind::SegmentInside,
            part.longest_outside(p1, p2),
            SEGMENT_TOLERANCE,
        ),
        check(
            CheckKind::FirstContactAntipodal,
            part.worst_normal_angle(p1, line),
            cone + NORMAL_TOLERANCE,
        ),
        check(
            CheckKind::SecondContactAntipodal,
            part.worst_normal_angle(p2, line + std::f64::consts::PI),
            cone + NORMAL_TOLERANCE,
        ),
        check(
            CheckKind::WidthAtLeastMinimum,
            (gripper.min_opening - width).max(0.0),
            0.0,
        ),
        check(
            CheckKind::WidthAtMostMaximum,
            (width - gripper.max_opening).max(0.0),
            0.0,
        ),
        check(
            CheckKind::FingersFree,
            fingers,
            f64::from(config.collision_tolerance),
        ),
    ];
    Ok(GraspAudit { checks })
}

/// The mask, read with off-image pixels as background.
struct Mask<'a> {
    mask: &'a GrayImage,
}

impl Mask<'_> {
    fn part(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && x < i64::from(self.mask.width())
            && y < i64::from(self.mask.height())
            && self.mask.get_pixel(x as u32, y as u32)[0] != 0
    }

    fn on_boundary(&self, x: i64, y: i64) -> bool {
        self.part(x, y)
            && (-1..=1)
                .any(|dy| (-1..=1).any(|dx| (dx, dy) != (0, 0) && !self.part(x + dx, y + dy)))
    }

    /// Distance from `p` to the nearest boundary pixel centre, searched up
    /// to 4 px away (∞ beyond).
    fn distance_to_boundary(&self, p: (f64, f64)) -> f64 {
        let (cx, cy) = (p.0.round() as i64, p.1.round() as i64);
        let mut best = f64::INFINITY;
        for y in cy - 4..=cy + 4 {
            for x in cx - 4..=cx + 4 {
                if self.on_boundary(x, y) {
                    best = best.min((x as f64 - p.0).hypot(y as f64 - p.1));
                }
            }
        }
        best
    }

    /// The longest stretch of p1 → p2, sampled every ¼ px, whose nearest
    /// pixel is background, px.
    fn longest_outside(&self, p1: (f64, f64), p2: (f64, f64)) -> f64 {
        let length = (p2.0 - p1.0).hypot(p2.1 - p1.1);
        let steps = (length * 4.0).ceil().max(1.0) as usize;
        let (mut run, mut longest) = (0usize, 0usize);
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            let (x, y) = (p1.0 + t * (p2.0 - p1.0), p1.1 + t * (p2.1 - p1.1));
            // A sample counts as inside on a part pixel, or between two part
            // pixels that touch diagonally (a line cutting a staircase corner).
            let (fx, fy, cx, cy) = (
                x.floor() as i64,
                y.floor() as i64,
                x.ceil() as i64,
                y.ceil() as i64,
            );
            let inside = self.part(x.round() as i64, y.round() as i64)
                || (self.part(fx, fy) && self.part(cx, cy))
                || (self.part(fx, cy) && self.part(cx, fy));
            if inside {
                run = 0;
            } else {
                run += 1;
                longest = longest.max(run);
            }
        }
        longest as f64 * length / steps as f64
    }

    /// The inward normal at (x, y): the gradient of the mask smoothed by a
    /// Gaussian, evaluated at that point (a sum over a 3σ patch).
    fn inward_normal(&self, x: f64, y: f64) -> Option<f64> {
        let r = (3.0 * NORMAL_SIGMA).ceil() as i64;
        let (cx, cy) = (x.round() as i64, y.round() as i64);
        let (mut gx, mut gy) = (0.0, 0.0);
        for qy in cy - r..=cy + r {
            for qx in cx - r..=cx + r {
                if self.part(qx, qy) {
                    let (dx, dy) = (qx as f64 - x, qy as f64 - y);
                    let g = (-(dx * dx + dy * dy) / (2.0 * NORMAL_SIGMA * NORMAL_SIGMA)).exp();
                    // ∇(m * G)(p) = Σ m(q)·(q − p)/σ²·G(q − p): toward the part.
                    gx += dx * g;
                    gy += dy * g;
                }
            }
        }
        (gx.hypot(gy) > 1e-9).then(|| gy.atan2(gx))
    }

    /// Whether the finger, coming to (x, y) along the inward direction
    /// `line`, meets the part there: toward the finger the part ends within
    /// `FACING_REACH` and does not start again within `FACING_CLEAR` (a
    /// slit's far side lies across a gap, behind the wall the finger
    /// touches).
    fn faces_the_finger(&self, x: i64, y: i64, line: f64) -> bool {
        let (dx, dy) = (-line.cos(), -line.sin());
        let on_part = |s: f64| {
            let (qx, qy) = (x as f64 + s * dx, y as f64 + s * dy);
            self.part(qx.round() as i64, qy.round() as i64)
        };
        let quarters = |px: f64| (px * 4.0) as i32;
        let Some(leaves) = (1..=quarters(FACING_REACH)).find(|&k| !on_part(f64::from(k) / 4.0))
        else {
            return false;
        };
        (leaves..=leaves + quarters(FACING_CLEAR)).all(|k| !on_part(f64::from(k) / 4.0))
    }

    /// The largest axial angle between `line` (the inward direction of the
    /// grasp at `p`) and the normals of the boundary pixels within
    /// `CONE_RADIUS` of `p` that face the finger; π/2 when none can be found
    /// (then no finger reaches the contact: a sliver lies across its way).
    fn worst_normal_angle(&self, p: (f64, f64), line: f64) -> f64 {
        let (cx, cy) = (p.0.round() as i64, p.1.round() as i64);
        let r = i64::from(CONE_RADIUS);
        let mut worst: Option<f64> = None;
        for y in cy - r..=cy + r {
            for x in cx - r..=cx + r {
                let near = (x as f64 - p.0).hypot(y as f64 - p.1) <= f64::from(CONE_RADIUS);
                if near
                    && self.on_boundary(x, y)
                    && self.faces_the_finger(x, y, line)
                    && let Some(n) = self.inward_normal(x as f64, y as f64)
                {
                    let d = axial_angle_between(n, line);
                    worst = Some(worst.map_or(d, |w: f64| w.max(d)));
                }
            }
        }
        worst.unwrap_or(std::f64::consts::FRAC_PI_2)
    }

    /// Part pixels whose centres lie at least 1 px inside the fingers'
    /// swept regions (pixels on the regions' edges, which two rasterisations
    /// of the same rectangle may count differently, are left out).
    fn under_fingers(&self, grasp: &Grasp, gripper: &Gripper) -> f64 {
        let (p1, p2) = (grasp.p1, grasp.p2);
        let width = (p2.0 - p1.0).hypot(p2.1 - p1.1);
        if width <= 0.0 {
            return 0.0;
        }
        let a = ((p2.0 - p1.0) / width, (p2.1 - p1.1) / width);
        let c = ((p1.0 + p2.0) / 2.0, (p1.1 + p2.1) / 2.0);
        let s_from = width / 2.0 + 1.0 + 1.0;
        // The approach opening the grasp says (0: fully open).
        let opening = if grasp.opening > 0.0 {
            grasp.opening
        } else {
            gripper.max_opening
        };
        let s_to = opening.max(width) / 2.0 + gripper.finger_depth - 1.0;
        let half_t = gripper.finger_width / 2.0 - 1.0;
        // Nothing beyond the image matters: clip the scan to it.
        let (w, h) = (i64::from(self.mask.width()), i64::from(self.mask.height()));
        let reach = s_to.hypot(half_t).min((w + h) as f64).ceil() as i64 + 1;
        let (x0, x1) = ((c.0 as i64 - reach).max(0), (c.0 as i64 + reach).min(w - 1));
        let (y0, y1) = ((c.1 as i64 - reach).max(0), (c.1 as i64 + reach).min(h - 1));
        let mut inside = 0u64;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 - c.0, y as f64 - c.1);
                let s = (dx * a.0 + dy * a.1).abs();
                let t = (-dx * a.1 + dy * a.0).abs();
                if s > s_from && s <= s_to && t <= half_t && self.part(x, y) {
                    inside += 1;
                }
            }
        }
        inside as f64
    }
}

/// Angle between two axes (directions modulo π), rad, in `[0, π/2]`. Axial,
/// because on a part thinner than the cone the boundary pixels of the far
/// side lie near the contact too, with the opposite inward normal; which
/// way the line runs is the segment check's business.
fn axial_angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d)
}
