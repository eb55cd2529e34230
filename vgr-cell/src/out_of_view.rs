//! Tray parts out of the planning frame. The grasp is planned on a frame
//! centred on the part from the grasp height, which sees about 50 mm round
//! it on the table; the gripper's body spans the fully open jaws and a
//! finger depth beyond (55 mm either way along the grasp axis, 35 mm
//! across), so its ends and corners reach past the frame's edge, where the
//! planner sees nothing. The survey saw those parts: where they are, and how
//! far each reaches. Their height it cannot tell, so before a grasp whose
//! body comes down lower than the tallest part, the cell looks at each such
//! part that the body could meet from straight above, at two heights, and
//! measures its top by the change of its area.

use vgr_hal::{Arm, Camera, Gripper};
use vgr_kinematics::WorldPose;

use crate::config::CellConfig;
use crate::cycle::Cycle;
use crate::geometry::{GraspPose, camera_over};
use crate::perception;
use crate::record::{CycleOutcome, Event, Station};
use crate::tray_cycle::{same_part, top_from_areas};
use crate::tray_state::SeenPart;

/// How far the camera rises between the two frames that measure a part's
/// top, mm.
const TOP_LIFT_MM: f64 = 50.0;

/// Whether `part` could meet the gripper closing at `pose`: taken for a
/// disc of its reach plus `tray.clearance_mm` (its top `top` mm high), it
/// overlaps the fingers' reach (the open jaws and the band they close
/// over) and comes above the fingertips, or overlaps the body and comes
/// within the clearance of its underside. The disc is tested against each
/// rectangle grown by its radius, corners unrounded: a little conservative.
fn meets(config: &CellConfig, pose: &GraspPose, part: &SeenPart, top: f64) -> bool {
    let g = &config.gripper;
    let r = part.reach_mm + config.tray.clearance_mm;
    let (sin, cos) = pose.axis_angle.sin_cos();
    let (dx, dy) = (part.at[0] - pose.pose.x, part.at[1] - pose.pose.y);
    let along = (dx * cos + dy * sin).abs();
    let across = (-dx * sin + dy * cos).abs();
    let half_len = g.max_opening_mm / 2.0 + g.finger_depth_mm;
    let clearance = config.tray.clearance_mm;
    let fingers = top + clearance > pose.pose.z
        && along <= half_len + r
        && across <= g.finger_width_mm / 2.0 + r;
    let body = top + clearance > pose.pose.z + g.finger_length_mm
        && along <= half_len + r
        && across <= g.body_width_mm / 2.0 + r;
    fingers || body
}

impl<E, S, A, G> Cycle<'_, E, S, A, G>
where
    E: Camera,
    S: Camera,
    A: Arm,
    G: Gripper,
{
    /// The parts the survey saw that lie out of the planning frame (taken
    /// at `view`), the tracked part left out.
    fn out_of_view(&self, view: &WorldPose) -> Vec<(usize, SeenPart)> {
        let Some(tray) = &self.tray else {
            return Vec::new();
        };
        let Some(tracker) = tray.tracker.as_ref() else {
            return Vec::new();
        };
        let own = tracker.position();
        let camera = &self.config.eye_camera;
        // The survey's positions lie on the tracker's plane.
        let outside = |at: &[f64; 2]| {
            let point = nalgebra::Point3::new(at[0], at[1], tracker.plane_z);
            camera.project(view, &point).is_ok_and(|(u, v)| {
                u < 0.0 || v < 0.0 || u >= f64::from(camera.width) || v >= f64::from(camera.height)
            })
        };
        tray.surveyed
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, p)| !same_part(&p.at, &own) && outside(&p.at))
            .collect()
    }

    /// Whether the gripper, closing at `pose`, keeps clear of the parts the
    /// survey saw out of the planning frame (taken at `view`), each as tall
    /// as measured, or else as `tray.tallest_part_mm`. True off a tray.
    pub(crate) fn clear_of_parts_out_of_view(&self, pose: &GraspPose, view: &WorldPose) -> bool {
        let tallest = self.config.tray.tallest_part_mm;
        self.out_of_view(view)
            .iter()
            .all(|(_, p)| !meets(self.config, pose, p, p.top_mm.unwrap_or(tallest)))
    }

    /// Measures the top of every part out of the planning frame (taken at
    /// `view`) that the gripper, closing at one of `grasps`, would
    /// meet if it were as tall as `tray.tallest_part_mm`: the camera goes
    /// straight above it, at the home height and `TOP_LIFT_MM` higher, and
    /// the change of its area gives its top. A part not found alone in both
    /// frames keeps no top (the tallest is assumed). The arm ends back at
    /// `view`.
    pub(crate) fn measure_tops_out_of_view(
        &mut self,
        view: WorldPose,
        grasps: &[GraspPose],
    ) -> Result<(), CycleOutcome> {
        let c = self.config;
        let tallest = c.tray.tallest_part_mm;
        let unknown: Vec<(usize, SeenPart)> = self
            .out_of_view(&view)
            .into_iter()
            .filter(|(_, p)| !p.looked)
            .filter(|(_, p)| grasps.iter().any(|g| meets(c, g, p, tallest)))
            .collect();
        if unknown.is_empty() {
            return Ok(());
        }

        for (k, part) in unknown {
            self.measure_top_from_above(k, part, view.theta)?;
        }
        self.move_to(view, Station::ObservationPose)?;
        Ok(())
    }

    /// Measures the top of `part`, the survey's `k`th, from straight above
    /// it: the camera at the home height and `TOP_LIFT_MM` higher, turned
    /// to `theta`, and the change of the part's area between the two
    /// frames. Keeps the answer in the survey (a part not found whole and
    /// on its own in both frames, unclipped and not split off touching
    /// parts, keeps none) and records it
    /// ([`Event::TopMeasured`]). The arm is left above the part; a part
    /// the camera cannot be brought over is left unmeasured and unlooked.
    pub(crate) fn measure_top_from_above(
        &mut self,
        k: usize,
        part: SeenPart,
        theta: f64,
    ) -> Result<Option<f64>, CycleOutcome> {
        let c = self.config;
        let z0 = c.motion.home.z;
        let low = camera_over(&c.eye_camera, part.at, z0, theta);
        let high = WorldPose::new(low.x, low.y, z0 + TOP_LIFT_MM, low.theta);
        if !(c.envelope.contains(&low) && c.envelope.contains(&high)) {
            return Ok(None);
        }
        let tracker = perception::tracker(c, part.at);
        let mut areas = Vec::new();
        for pose in [low, high] {
            self.move_to(pose, Station::ObservationPose)?;
            let frame = self.capture_eye()?;
            let parts = self.find_parts(&frame)?;
            let piece = tracker
                .nearest(&parts, &pose)
                .map_err(|e| self.vision_fault(e.into()))?;
            // A piece split off touching parts has the area of wherever the
            // cut fell, which moves between the two frames.
            areas.push(
                piece
                    .filter(|p| !p.blob.touches_border && p.split_from.is_none())
                    .map(|p| p.blob.area),
            );
        }
        let camera_z = |p: &WorldPose| c.eye_camera.position_in_world(p).z;
        let top_mm = match areas[..] {
            [Some(a), Some(b)] => top_from_areas(a, b, camera_z(&low), camera_z(&high)),
            _ => None,
        };
        if let Some(seen) = self.tray.as_mut().and_then(|t| t.surveyed.get_mut(k)) {
            seen.top_mm = top_mm;
            seen.looked = true;
        }
        self.record.events.push(Event::TopMeasured {
            at: part.at,
            top_mm,
        });
        Ok(top_mm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grasp_at(x: f64, y: f64, z: f64, axis: f64) -> GraspPose {
        GraspPose {
            center: [x, y, z + 10.0],
            axis_angle: axis,
            width_mm: 20.0,
            pose: WorldPose::new(x, y, z, axis),
            opening_mm: None,
        }
    }

    #[test]
    fn a_part_meets_the_body_only_when_it_reaches_under_it_and_up_to_it() {
        let config = CellConfig::default();
        // A low grasp (fingertips at 8 mm, the body's underside at 53 mm)
        // along x: the body spans 55 mm along x and 35 mm across.
        let g = grasp_at(0.0, 0.0, 8.0, 0.0);
        let cup = |x: f64, y: f64| SeenPart {
            at: [x, y],
            reach_mm: 35.0,
            top_mm: None,
            looked: false,
        };
        // 60 mm across the axis a cup reaches 25 mm from it: under the
        // body's side (35 mm), clear of the fingers' (7 mm); 56 mm tall it
        // comes up to the body's underside, 30 mm tall it stays below.
        assert!(meets(&config, &g, &cup(0.0, 60.0), 56.0));
        assert!(!meets(&config, &g, &cup(0.0, 60.0), 30.0));
        // 100 mm across it clears the body.
        assert!(!meets(&config, &g, &cup(0.0, 100.0), 56.0));
        // In the fingers' path, 80 mm along the axis (its edge 45 mm from
        // the tool, under the open finger), a part above the fingertips
        // meets them.
        assert!(meets(&config, &g, &cup(80.0, 0.0), 14.0));
        assert!(!meets(&config, &g, &cup(80.0, 0.0), 3.0));
    }
}
