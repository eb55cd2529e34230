//! What closing the jaws does, decided from geometry at the part's true pose.
//!
//! The jaws close symmetrically along the tool's x axis (the grasp axis)
//! through the tool point. The model, in order:
//!
//! 1. **Collision.** If, at the current opening (full, or what
//!    [`vgr_hal::Gripper::open_to`] pre-shaped), a finger's footprint
//!    (`finger_depth` along the axis × `finger_width` across it) overlaps a
//!    part whose top is above the fingertips, the finger came down on the
//!    part; if the body's footprint (the fully open jaws plus a finger depth
//!    each side along the axis × `body_width`) overlaps a part whose top is
//!    above the body's underside (`finger_length` above the fingertips), the
//!    body came down on it. Either way the grasp fails with [`GraspReason::FingerCollision`] and
//!    `close()` reports [`GripOutcome::Empty`] (a recoverable miss rather
//!    than a device fault, so a cell can retry with another grasp).
//! 2. **Contacts.** Each jaw stops at the first crossing of the grasp axis
//!    with a part outline between the jaws: the outermost crossings on
//!    either side (thin-finger model: contact on the axis line).
//! 3. **Friction (Nguyen 1988).** For two contacts the grasp is
//!    force-closure iff the line through them lies inside both friction
//!    cones: the angle between the grasp axis and each contact's surface
//!    normal must not exceed `atan μ`. Otherwise the part squirts out
//!    ([`GraspReason::Slipped`], `Empty`).
//! 4. **Holding.** The symmetric jaws centre the part between them (it
//!    slides along the axis until both touch); it then moves with the tool.

use vgr_hal::GripOutcome;

use crate::geometry::{Crossing, line_crossings, oriented_rect, rect_overlaps};
pub use crate::state::{GraspReason, GraspReport};
use crate::state::{Grip, PartLocation, PartPose};
use crate::world::World;

struct Hit {
    crossing: Crossing,
    part: usize,
}

impl World {
    /// Decides the outcome of closing the jaws now and updates the world.
    pub(crate) fn close_jaws(&mut self) -> GraspReport {
        let g = self.cfg.gripper.clone();
        if let Some((id, _)) = self.grip {
            return GraspReport {
                outcome: GripOutcome::Holding {
                    width_mm: self.opening,
                },
                reason: GraspReason::AlreadyHolding,
                part: Some(id),
                contacts: None,
            };
        }
        let tool = self.arm.truth;
        let d = [tool.theta.cos(), tool.theta.sin()];
        let origin = [tool.x, tool.y];
        let half = self.opening / 2.0;
        let empty = |reason, part, contacts| GraspReport {
            outcome: GripOutcome::Empty,
            reason,
            part,
            contacts,
        };
        let engaged: Vec<usize> = self
            .parts
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                s.location == PartLocation::Table
                    && s.elevation + s.part.height() > tool.z + g.min_engagement
            })
            .map(|(i, _)| i)
            .collect();
        // 1. Fingers (or the body above them) landing on a part.
        let footprint = |along: f64, half: [f64; 2]| {
            oriented_rect(
                [origin[0] + along * d[0], origin[1] + along * d[1]],
                d,
                half,
            )
        };
        let finger_half = [g.finger_depth / 2.0, g.finger_width / 2.0];
        let fingers =
            [1.0, -1.0].map(|sign| footprint(sign * (half + finger_half[0]), finger_half));
        // The body spans the fully open jaws and starts where the fingers end.
        let body = footprint(
            0.0,
            [g.max_opening / 2.0 + g.finger_depth, g.body_width / 2.0],
        );
        let body_z = tool.z + g.finger_length;
        for s in self.parts.iter() {
            if s.location != PartLocation::Table {
                continue;
            }
            let top = s.elevation + s.part.height();
            let r = s.pose.rigid();
            let hits_finger = top > tool.z + g.min_engagement
                && fingers
                    .iter()
                    .any(|f| rect_overlaps(s.part.outline(), &r, f));
            let hits_body = top > body_z && rect_overlaps(s.part.outline(), &r, &body);
            if hits_finger || hits_body {
                self.opening = g.min_opening;
                return empty(
                    GraspReason::FingerCollision { part: s.id },
                    Some(s.id),
                    None,
                );
            }
        }
        // 2. Contacts on the axis between the jaws.
        let mut hits: Vec<Hit> = Vec::new();
        let mut buf = Vec::new();
        for &i in &engaged {
            let s = &self.parts[i];
            buf.clear();
            line_crossings(s.part.outline(), &s.pose.rigid(), origin, d, &mut buf);
            hits.extend(
                buf.iter()
                    .filter(|c| c.t.abs() <= half)
                    .map(|&crossing| Hit { crossing, part: i }),
            );
        }
        let plus = hits
            .iter()
            .max_by(|a, b| a.crossing.t.total_cmp(&b.crossing.t));
        let minus = hits
            .iter()
            .min_by(|a, b| a.crossing.t.total_cmp(&b.crossing.t));
        let (Some(plus), Some(minus)) = (plus, minus) else {
            self.opening = g.min_opening;
            let any_below = self.parts.iter().any(|s| {
                s.location == PartLocation::Table && s.elevation + s.part.height() <= tool.z
            });
            let reason = if engaged.is_empty() && any_below {
                GraspReason::AboveParts
            } else {
                GraspReason::NothingBetweenJaws
            };
            return empty(reason, None, None);
        };
        let at = |t: f64| [origin[0] + t * d[0], origin[1] + t * d[1]];
        let contacts = [at(plus.crossing.t), at(minus.crossing.t)];
        let part_id = self.parts[plus.part].id;
        if plus.part != minus.part {
            self.opening = g.min_opening;
            return empty(GraspReason::TwoParts, Some(part_id), Some(contacts));
        }
        let width = plus.crossing.t - minus.crossing.t;
        if width < g.min_opening {
            self.opening = g.min_opening;
            return empty(
                GraspReason::TooNarrow { width },
                Some(part_id),
                Some(contacts),
            );
        }
        // 3. Nguyen: the contact line (the axis) inside both friction cones.
        let limit = g.friction.atan();
        let np = plus.crossing.normal;
        let nm = minus.crossing.normal;
        let angle_plus = (np[0] * d[0] + np[1] * d[1]).clamp(-1.0, 1.0).acos();
        let angle_minus = (-(nm[0] * d[0] + nm[1] * d[1])).clamp(-1.0, 1.0).acos();
        if angle_plus > limit || angle_minus > limit {
            self.opening = g.min_opening;
            return empty(
                GraspReason::Slipped {
                    angle_plus,
                    angle_minus,
                    limit,
                },
                Some(part_id),
                Some(contacts),
            );
        }
        // 4. Held: the jaws centre the part, then it rides with the tool.
        let shift = (plus.crossing.t + minus.crossing.t) / 2.0;
        let state = &mut self.parts[plus.part];
        state.pose.x -= shift * d[0];
        state.pose.y -= shift * d[1];
        state.location = PartLocation::Held;
        let tool_frame = crate::geometry::Rigid2::new(tool.x, tool.y, tool.theta);
        let rel = tool_frame.inverse_apply([state.pose.x, state.pose.y]);
        let grip = Grip {
            rel: PartPose::new(rel[0], rel[1], state.pose.theta - tool.theta),
            dz: state.elevation - tool.z,
        };
        self.grip = Some((state.id, grip));
        self.opening = width;
        GraspReport {
            outcome: GripOutcome::Holding { width_mm: width },
            reason: GraspReason::Held,
            part: Some(part_id),
            contacts: Some([at(width / 2.0), at(-width / 2.0)]),
        }
    }

    /// Opens the jaws fully; a held part drops at its current (x, y).
    pub(crate) fn open_jaws(&mut self) {
        self.open_jaws_to(self.cfg.gripper.max_opening);
    }

    /// Opens the jaws to `width` (mm, within the gripper's range; finite);
    /// a held part drops at its current (x, y). Returns the opening.
    pub(crate) fn open_jaws_to(&mut self, width: f64) -> f64 {
        let g = &self.cfg.gripper;
        self.opening = width.clamp(g.min_opening, g.max_opening);
        if let Some((id, grip)) = self.grip.take() {
            let (pose, _) = self.held_pose(&grip);
            let location = self.landing(pose.x, pose.y);
            if let Some(s) = self.parts.iter_mut().find(|s| s.id == id) {
                s.pose = pose;
                s.elevation = 0.0;
                s.location = location;
            }
        }
        self.opening
    }
}
