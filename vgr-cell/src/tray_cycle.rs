//! The tray steps of a cycle (for [`SortingCell::clear_table`](crate::SortingCell::clear_table)):
//! the survey that chooses a part among several, and the part's height from
//! the eye camera's change of scale.

use std::sync::Arc;

use vgr_hal::{Arm, Camera, Frame, Gripper};
use vgr_kinematics::WorldPose;

use crate::cycle::Cycle;
use crate::perception;
use crate::positioning::TrackingEstimator;
use crate::record::{CycleOutcome, Station};
use crate::tray::same_part;

/// What a tray cycle knows beyond a single part's.
pub(crate) struct TrayCycle {
    /// Table positions not to choose (parts the cell gave up on), world mm.
    pub(crate) exclude: Vec<[f64; 2]>,
    /// The chosen part's tracker, once the survey has chosen one.
    pub(crate) tracker: Option<Arc<TrackingEstimator>>,
    /// Blobs of touching parts the survey could not separate, world mm.
    pub(crate) merged: Vec<[f64; 2]>,
    /// The part's top height, measured by the eye camera (see
    /// [`Cycle::measure_top_by_motion`]), mm.
    pub(crate) part_top_mm: Option<f64>,
}

/// How far the tray cycle lifts the eye camera to measure a part's height
/// from its change of scale, mm.
const STEREO_LIFT_MM: f64 = 50.0;

impl<E, S, A, G> Cycle<'_, E, S, A, G>
where
    E: Camera,
    S: Camera,
    A: Arm,
    G: Gripper,
{
    /// A tray's survey: at home, then along the search pattern, the first
    /// view with a part the cell may choose; the part is chosen by
    /// `tray.order` and tracked from there.
    pub(crate) fn survey(&mut self) -> Result<(), CycleOutcome> {
        let tracker = self.search(|cycle, frame| {
            let pose = cycle.arm_pose()?;
            cycle.choose(frame, &pose)
        })?;
        if let Some(tray) = &mut self.tray {
            tray.tracker = Some(Arc::new(tracker));
        }
        Ok(())
    }

    /// The part of `frame` (taken at `pose`) the tray's order picks, as a
    /// tracker on it; `None` when no part may be chosen.
    fn choose(
        &mut self,
        frame: &Frame,
        pose: &WorldPose,
    ) -> Result<Option<TrackingEstimator>, CycleOutcome> {
        let c = self.config;
        // The tracker locates the parts now and follows the chosen one later.
        let tracker = perception::tracker(c, [0.0, 0.0]);
        let parts = vgr_vision::find_parts(&frame.image, &tracker.parts)
            .map_err(|e| self.vision_fault(e.into()))?;
        let located: Vec<[f64; 2]> = parts
            .iter()
            .map(|p| tracker.locate(pose, p.blob.centroid))
            .collect::<Result<_, _>>()
            .map_err(|e| self.vision_fault(e.into()))?;
        let exclude = self
            .tray
            .as_ref()
            .map(|t| t.exclude.clone())
            .unwrap_or_default();
        let near_excluded = |at: &[f64; 2]| exclude.iter().any(|e| same_part(e, at));
        if let Some(tray) = &mut self.tray {
            for (p, at) in parts.iter().zip(&located) {
                if p.merged && !tray.merged.iter().any(|m| same_part(m, at)) {
                    tray.merged.push(*at);
                }
            }
        }
        let isolation = |i: usize| {
            located
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, b)| (b[0] - located[i][0]).hypot(b[1] - located[i][1]))
                .fold(f64::INFINITY, f64::min)
        };
        // The side camera measures the height of the part under the tool
        // as the top of the largest blob below the gripper in its view: a
        // part nearer it (smaller x) that overlaps our part's y range hides
        // it. Parts with a clear side view go first; the others clear as
        // the parts in front of them are taken.
        let mm_per_px = {
            let depth = c.eye_camera.position_in_world(pose).z - tracker.plane_z;
            depth.max(1.0) / c.eye_camera.focal_px
        };
        let radius =
            |i: usize| (parts[i].blob.area as f64 / std::f64::consts::PI).sqrt() * mm_per_px;
        let side_clear = |i: usize| {
            (0..parts.len()).all(|j| {
                j == i
                    || located[j][0] >= located[i][0]
                    || (located[j][1] - located[i][1]).abs() > radius(i) + radius(j)
            })
        };
        let (cx, cy) = (c.eye_camera.cx, c.eye_camera.cy);
        let score = |i: usize| -> f64 {
            let p = &parts[i];
            match c.tray.order {
                crate::config::PickOrder::MostIsolated => isolation(i),
                crate::config::PickOrder::Nearest => {
                    -(p.blob.centroid.0 - cx).hypot(p.blob.centroid.1 - cy)
                }
                crate::config::PickOrder::Largest => p.blob.area as f64,
            }
        };
        let choosable: Vec<usize> = (0..parts.len())
            .filter(|&i| {
                !parts[i].merged && !parts[i].blob.touches_border && !near_excluded(&located[i])
            })
            .collect();
        let clear: Vec<usize> = choosable
            .iter()
            .copied()
            .filter(|&i| side_clear(i))
            .collect();
        let pool = if clear.is_empty() { &choosable } else { &clear };
        let best = pool
            .iter()
            .copied()
            .max_by(|&a, &b| score(a).total_cmp(&score(b)));
        Ok(best.map(|i| tracker.starting_at(located[i])))
    }

    /// A tray part's top height from the eye camera alone: its blob's area
    /// here and `STEREO_LIFT_MM` higher. A part's image scales as one over
    /// its depth below the camera, so with the camera's optical centre at
    /// heights `Z₀` and `Z₁` and the areas `A₀`, `A₁`, the top is at
    /// `h = (Z₁ − r·Z₀) / (1 − r)`, `r = √(A₀/A₁)` (derived from
    /// `√A ∝ 1/(Z − h)`). On a tray the side camera cannot give it: it looks
    /// along x, and any part in its line of sight before or behind this one
    /// merges with it in its view. Leaves `part_top_mm` unset (the side
    /// camera's value is used) when the part is not found in both frames
    /// or the answer is not a height between the table and the camera.
    pub(crate) fn measure_top_by_motion(&mut self) -> Result<(), CycleOutcome> {
        let Some(tracker) = self.tray.as_ref().and_then(|t| t.tracker.clone()) else {
            return Ok(());
        };
        let low = self.arm_pose()?;
        let high = WorldPose::new(low.x, low.y, low.z + STEREO_LIFT_MM, low.theta);
        if !self.config.envelope.contains(&high) {
            return Ok(());
        }
        let area_at = |cycle: &mut Self, pose: &WorldPose| -> Result<Option<f64>, CycleOutcome> {
            let frame = cycle.capture_eye()?;
            let found = vgr_vision::find_parts(&frame.image, &tracker.parts)
                .map_err(|e| cycle.vision_fault(e.into()))?;
            Ok(tracker
                .nearest(&found, pose)
                .map_err(|e| cycle.vision_fault(e.into()))?
                .filter(|p| !p.blob.touches_border)
                .map(|p| p.blob.area as f64))
        };
        let a_low = area_at(self, &low)?;
        self.move_to(high, Station::ObservationPose)?;
        let a_high = area_at(self, &high)?;
        self.move_to(low, Station::ObservationPose)?;
        let (Some(a0), Some(a1)) = (a_low, a_high) else {
            return Ok(());
        };
        let z0 = self.config.eye_camera.position_in_world(&low).z;
        let z1 = self.config.eye_camera.position_in_world(&high).z;
        let r = (a0 / a1).sqrt();
        let h = (z1 - r * z0) / (1.0 - r);
        if h.is_finite()
            && h >= 0.0
            && h < z0 - 20.0
            && let Some(tray) = &mut self.tray
        {
            tray.part_top_mm = Some(h);
        }
        Ok(())
    }
}
