//! Setting a tray part apart. A part the vision sees alone only once split
//! off the parts it touches ([`Sighting::SplitOff`](crate::positioning::Sighting))
//! has an outline good enough to grasp it by, where it is free, but not to
//! grade it: the cut across the neck is no part of its shape (an oval cup
//! split off a dented one measured 1.12 for its 1.01). So the cell grasps
//! it, sets it down alone on a free spot of the table, and the next survey
//! sees it whole.
//!
//! A free spot is one no part lies near. The survey's list of the parts it
//! saw proposes spots; a look from straight above each, in turn, confirms
//! it: the frame of a spot must hold no part within
//! [`SPOT_CLEARANCE_MM`] of it.

use vgr_hal::{Arm, Camera, Gripper};
use vgr_kinematics::WorldPose;

use crate::config::CellConfig;
use crate::cycle::Cycle;
use crate::geometry::{GraspPose, camera_over};
use crate::perception;
use crate::record::{CycleOutcome, PartFate, Station};

/// Distances from the part at which a spot is proposed, mm, nearest first.
const SPOT_RADII_MM: [f64; 4] = [100.0, 130.0, 160.0, 190.0];
/// Directions per radius.
const SPOT_DIRECTIONS: u32 = 24;
/// Least distance from a spot to any part's centre, mm: the library's widest
/// parts reach 45 mm from theirs, so two of them keep 10 mm between them.
pub const SPOT_CLEARANCE_MM: f64 = 100.0;
/// Least distance from a spot to the edge of a bin's opening, mm (the
/// widest part's reach, and 5 mm).
const BIN_CLEARANCE_MM: f64 = 50.0;
/// How far inside the envelope's x and y a spot lies, mm.
const ENVELOPE_MARGIN_MM: f64 = 50.0;
/// Spots looked at, at most, before the part is left where it is.
const SPOT_LOOKS: usize = 3;

/// Spots around `from` (world mm) at least [`SPOT_CLEARANCE_MM`] from every
/// part in `seen` other than the one at `from`, off the bins, inside the
/// envelope and inside the region the parts were seen in (their bounding
/// box, grown by the clearance); nearest first.
fn proposed_spots(from: [f64; 2], seen: &[[f64; 2]], config: &CellConfig) -> Vec<[f64; 2]> {
    let others: Vec<[f64; 2]> = seen
        .iter()
        .copied()
        .filter(|p| !crate::tray_cycle::same_part(p, &from))
        .collect();
    let (mut lo, mut hi) = (from, from);
    for p in &others {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    let (emin, emax) = (config.envelope.min, config.envelope.max);
    let inside = |p: &[f64; 2]| {
        let m = ENVELOPE_MARGIN_MM;
        (emin.x + m..=emax.x - m).contains(&p[0])
            && (emin.y + m..=emax.y - m).contains(&p[1])
            && (lo[0] - SPOT_CLEARANCE_MM..=hi[0] + SPOT_CLEARANCE_MM).contains(&p[0])
            && (lo[1] - SPOT_CLEARANCE_MM..=hi[1] + SPOT_CLEARANCE_MM).contains(&p[1])
    };
    let off_bins = |p: &[f64; 2]| {
        [config.bins.accept, config.bins.reject].iter().all(|b| {
            (p[0] - b.x_mm).abs() > b.half_size_mm[0] + BIN_CLEARANCE_MM
                || (p[1] - b.y_mm).abs() > b.half_size_mm[1] + BIN_CLEARANCE_MM
        })
    };
    let clear = |p: &[f64; 2]| {
        others
            .iter()
            .all(|o| (o[0] - p[0]).hypot(o[1] - p[1]) >= SPOT_CLEARANCE_MM)
    };
    SPOT_RADII_MM
        .iter()
        .flat_map(|&r| {
            (0..SPOT_DIRECTIONS).map(move |k| {
                let a = f64::from(k) * std::f64::consts::TAU / f64::from(SPOT_DIRECTIONS);
                [from[0] + r * a.cos(), from[1] + r * a.sin()]
            })
        })
        .filter(|p| inside(p) && off_bins(p) && clear(p))
        .collect()
}

impl<E, S, A, G> Cycle<'_, E, S, A, G>
where
    E: Camera,
    S: Camera,
    A: Arm,
    G: Gripper,
{
    /// A free spot of the table for the tracked part, confirmed by a look
    /// from the home height straight above it (the eye camera's optical
    /// axis through it); `None` when no proposed spot is confirmed. The
    /// arm ends back at `back`.
    pub(crate) fn free_spot(&mut self, back: WorldPose) -> Result<Option<[f64; 2]>, CycleOutcome> {
        let Some(tray) = &self.tray else {
            return Ok(None);
        };
        let Some(from) = tray.tracker.as_ref().map(|t| t.position()) else {
            return Ok(None);
        };
        let c = self.config;
        let spots = proposed_spots(from, &tray.seen, c);
        let z = c.motion.home.z;
        let looks = spots
            .into_iter()
            .map(|s| (s, camera_over(&c.eye_camera, s, z, back.theta)))
            .filter(|(_, tool)| c.envelope.contains(tool))
            .take(SPOT_LOOKS);
        let mut found = None;
        for (spot, tool) in looks.collect::<Vec<_>>() {
            self.move_to(tool, Station::ObservationPose)?;
            let frame = self.capture_eye()?;
            let tracker = perception::tracker(c, spot);
            let parts = self.find_parts(&frame)?;
            let mut free = true;
            for p in &parts {
                let at = tracker
                    .locate(&tool, p.blob.centroid)
                    .map_err(|e| self.vision_fault(e.into()))?;
                free &= (at[0] - spot[0]).hypot(at[1] - spot[1]) >= SPOT_CLEARANCE_MM;
            }
            if free {
                found = Some(spot);
                break;
            }
        }
        self.move_to(back, Station::ObservationPose)?;
        Ok(found)
    }

    /// Carries the part held by `grasp` to `spot` at the carry height, sets
    /// it down with the tool at the grasp's height (the part's underside
    /// at the table, as where it was grasped), opens the jaws as the grasp
    /// came with, and lifts.
    pub(crate) fn set_down(
        &mut self,
        spot: [f64; 2],
        grasp: &GraspPose,
    ) -> Result<(), CycleOutcome> {
        let carry_z = self.config.motion.carry_z_mm;
        let here = self.arm_pose()?;
        self.move_to(
            WorldPose::new(here.x, here.y, carry_z, here.theta),
            Station::Lift,
        )?;
        let over = WorldPose::new(spot[0], spot[1], carry_z, here.theta);
        self.move_to(over, Station::OverFreeSpot)?;
        let down = WorldPose::new(spot[0], spot[1], grasp.pose.z, here.theta);
        self.move_to(down, Station::SetDownHeight)?;
        self.open_for(grasp)?;
        self.holding = false;
        self.record.fate = PartFate::SetDown { pose: down };
        self.move_to(over, Station::LiftFromFreeSpot)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spots_keep_clear_of_every_other_part_and_of_the_bins() {
        let config = CellConfig::default();
        let from = [0.0, 0.0];
        let seen = [from, [60.0, 0.0], [-40.0, 60.0], [0.0, -100.0]];
        let spots = proposed_spots(from, &seen, &config);
        assert!(!spots.is_empty());
        for s in &spots {
            for o in &seen[1..] {
                assert!((o[0] - s[0]).hypot(o[1] - s[1]) >= SPOT_CLEARANCE_MM);
            }
            for b in [config.bins.accept, config.bins.reject] {
                assert!(!b.contains(s[0], s[1]));
            }
        }
        // Nearest first: the first spot is on the innermost ring that has one.
        let d = |s: &[f64; 2]| s[0].hypot(s[1]);
        assert!(spots.windows(2).all(|w| d(&w[0]) <= d(&w[1]) + 1e-9));
        // A part ringed closely on every side has no spot near it.
        let ring: Vec<[f64; 2]> = (0..12)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 12.0;
                [120.0 * a.cos(), 120.0 * a.sin()]
            })
            .chain(std::iter::once(from))
            .collect();
        assert!(proposed_spots(from, &ring, &config).is_empty());
    }
}
