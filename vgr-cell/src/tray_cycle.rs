//! The tray steps of a cycle (for [`SortingCell::clear_table`](crate::SortingCell::clear_table)):
//! the survey that chooses a part among several, and the part's height from
//! the eye camera's change of scale.

use std::sync::Arc;

use vgr_hal::{Arm, Camera, Frame, Gripper};
use vgr_kinematics::WorldPose;
use vgr_vision::FoundPart;

use crate::cycle::Cycle;
use crate::geometry::{Pixel, camera_over};
use crate::observer::FrameKind;
use crate::perception::{self, Planned};
use crate::positioning::TrackingEstimator;
use crate::record::{CycleOutcome, Event, Station};
use crate::tray_state::SeenPart;

/// How far the tray cycle lifts the eye camera to measure a part's height
/// from its change of scale, mm.
const STEREO_LIFT_MM: f64 = 50.0;

/// Most parts seen only clipped that a survey with nothing to choose looks
/// at from straight above: each view can show new clipped pieces, and
/// this bounds the moves that costs.
const MAX_CLIPPED_LOOKS: usize = 8;

/// How much higher than the grasp height a tray cycle looks again when the
/// part is not seen alone there, mm, in turn.
const ALONE_LIFTS_MM: [f64; 2] = [50.0, 100.0];

impl<E, S, A, G> Cycle<'_, E, S, A, G>
where
    E: Camera,
    S: Camera,
    A: Arm,
    G: Gripper,
{
    /// A tray's survey: at home, then along the search pattern, the first
    /// view with a part the cell may choose; the part is chosen by
    /// `tray.order` and tracked from there. When no view has one, the
    /// camera goes straight above each part the views only saw cut by
    /// their edge (a part beside a touching neighbour can be that in every
    /// view of the pattern), and looks again there.
    pub(crate) fn survey(&mut self) -> Result<(), CycleOutcome> {
        let tracker = match self.search(|cycle, frame| {
            let pose = cycle.arm_pose()?;
            cycle.choose(frame, &pose)
        }) {
            Err(none @ CycleOutcome::NoPart { .. }) => match self.look_at_clipped()? {
                Some(tracker) => tracker,
                None => return Err(none),
            },
            other => other?,
        };
        if let Some(tray) = &mut self.tray {
            tray.tracker = Some(Arc::new(tracker));
        }
        Ok(())
    }

    /// Looks straight down at each part the survey saw only clipped by the
    /// frame's edge (at most `MAX_CLIPPED_LOOKS` of them: each view can
    /// show new ones), from the home height, until a view has a part the
    /// cell may choose; `None` when none has. A part the frame's edge still
    /// cuts with the camera above it is kept in `never_whole`.
    fn look_at_clipped(&mut self) -> Result<Option<TrackingEstimator>, CycleOutcome> {
        let home = self.config.motion.home;
        let mut looked: Vec<[f64; 2]> = Vec::new();
        while looked.len() < MAX_CLIPPED_LOOKS {
            let next = self.tray.as_ref().and_then(|t| {
                t.clipped
                    .iter()
                    .copied()
                    .find(|at| !looked.iter().any(|l| same_part(l, at)))
            });
            let Some(at) = next else { return Ok(None) };
            looked.push(at);
            let pose = camera_over(&self.config.eye_camera, at, home.z, home.theta);
            if !self.config.envelope.contains(&pose) {
                continue;
            }
            self.move_to(pose, Station::SearchPose)?;
            self.record.search_poses += 1;
            let frame = self.capture_eye()?;
            let pose = self.arm_pose()?;
            let parts = self.find_parts(&frame)?;
            if let Some(tracker) = self.choose_among(&parts, &pose)? {
                self.record.events.push(Event::FoundBySearch { pose });
                self.observer.frame(FrameKind::Found, &frame.image);
                return Ok(Some(tracker));
            }
            // The part under the camera (its mask holds the principal
            // point), if the frame's edge still cuts it.
            let centre = (
                self.config.eye_camera.cx.round() as u32,
                self.config.eye_camera.cy.round() as u32,
            );
            let under = parts.iter().find(|p| {
                p.mask
                    .get_pixel_checked(centre.0, centre.1)
                    .is_some_and(|px| px[0] != 0)
            });
            let cut = under.is_some_and(|p| p.blob.touches_border && !p.merged);
            if let (true, Some(tray)) = (cut, &mut self.tray) {
                add_part(&mut tray.never_whole, at);
            }
        }
        Ok(None)
    }

    /// The part of `frame` (taken at `pose`) the tray's order picks, as a
    /// tracker on it; `None` when no part may be chosen.
    fn choose(
        &mut self,
        frame: &Frame,
        pose: &WorldPose,
    ) -> Result<Option<TrackingEstimator>, CycleOutcome> {
        let parts = self.find_parts(frame)?;
        self.choose_among(&parts, pose)
    }

    /// The parts of `frame`, found as the cell's trackers find them
    /// ([`perception::parts_config`]).
    pub(crate) fn find_parts(&self, frame: &Frame) -> Result<Vec<FoundPart>, CycleOutcome> {
        vgr_vision::find_parts(&frame.image, &perception::parts_config(&self.config.vision))
            .map_err(|e| self.vision_fault(e.into()))
    }

    /// [`Cycle::choose`] among the `parts` of a frame taken at `pose`.
    fn choose_among(
        &mut self,
        parts: &[FoundPart],
        pose: &WorldPose,
    ) -> Result<Option<TrackingEstimator>, CycleOutcome> {
        let c = self.config;
        // The tracker locates the parts now and follows the chosen one later.
        let tracker = perception::tracker(c, [0.0, 0.0]);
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
        let excluded = parts_named_by(&exclude, &located);
        let reaches: Vec<f64> = parts
            .iter()
            .map(|p| reach_mm(&tracker, pose, p))
            .collect::<Result<_, _>>()
            .map_err(|e| self.vision_fault(e.into()))?;
        if let Some(tray) = &mut self.tray {
            for ((p, &at), &reach) in parts.iter().zip(&located).zip(&reaches) {
                if !tray.seen.iter().any(|s| same_part(s, &at)) {
                    tray.surveyed.push(SeenPart {
                        at,
                        reach_mm: reach,
                        top_mm: None,
                        looked: false,
                    });
                }
                add_part(&mut tray.seen, at);
                if p.merged {
                    add_part(&mut tray.merged, at);
                } else if p.blob.touches_border {
                    add_part(&mut tray.clipped, at);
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
                !parts[i].merged && !parts[i].blob.touches_border && !excluded.contains(&i)
            })
            .collect();
        let best = choosable
            .iter()
            .copied()
            .max_by(|&a, &b| score(a).total_cmp(&score(b)));
        Ok(best.map(|i| tracker.starting_at(located[i])))
    }

    /// Observes the part at `pose` and plans a grasp on it, as
    /// [`Cycle::observe_and_plan`] does; when the part is not seen alone
    /// there (a touching neighbour's side, seen in perspective, bridges the
    /// gap), looks again from `ALONE_LIFTS_MM` higher in turn, since from
    /// higher up the sides subtend less. Returns the pose of the view that
    /// was planned on.
    pub(crate) fn observe_alone(
        &mut self,
        pose: WorldPose,
    ) -> Result<(WorldPose, Planned), CycleOutcome> {
        let mut view = pose;
        let mut lifts = ALONE_LIFTS_MM.into_iter();
        loop {
            match self.observe_and_plan(view, false) {
                Err(e @ CycleOutcome::NotAlone { .. }) => {
                    let higher = lifts
                        .next()
                        .map(|lift| WorldPose::new(pose.x, pose.y, pose.z + lift, pose.theta))
                        .filter(|p| self.config.envelope.contains(p));
                    let Some(higher) = higher else {
                        return Err(e);
                    };
                    self.move_to(higher, Station::ObservationPose)?;
                    view = higher;
                }
                other => return other.map(|planned| (view, planned)),
            }
        }
    }

    /// A tray part's top height from the eye camera alone, and its
    /// neighbours': every part's outline here and `STEREO_LIFT_MM` higher.
    /// The camera rises straight up, so the top face's image shrinks about
    /// the principal point by `s = (Z₀ − h)/(Z₁ − h)` with the optical
    /// centre at heights `Z₀`, `Z₁` and the top at `h`. The part under the
    /// camera hides its sides under its top, so `s` is the square root of
    /// its areas' ratio (`top_from_areas`), and where its centroid went
    /// besides gives the lift's sideways slip. A neighbour's sides show in
    /// perspective, so its area would not do; the parts are taken for
    /// prisms (vertical sides): in any image direction in which the
    /// silhouette reaches out from the principal point, its far edge is the
    /// top face's, so the ratio of the two frames' reaches in that
    /// direction, slip allowed for, is `s`, and `h = (Z₀ − s·Z₁)/(1 − s)`
    /// (`top_from_reaches`). A neighbour the frame's edge cuts has too few
    /// such directions, so it is measured from straight above instead
    /// ([`Cycle::tops_of_clipped`]), and the arm comes back. On a tray the
    /// side camera cannot give the height: it looks along x, and any part
    /// in its line of sight before or behind this one merges with it in its
    /// view. Leaves `part_top_mm` unset (the side camera's value is used)
    /// when the part is not found in both frames or the answer is not a
    /// height between the table and `tray.tallest_part_mm` (plus the
    /// clearance); a neighbour without an answer is left out of
    /// `neighbour_tops` (the planner takes it for the tallest part).
    pub(crate) fn measure_top_by_motion(&mut self) -> Result<(), CycleOutcome> {
        let Some(tracker) = self.tray.as_ref().and_then(|t| t.tracker.clone()) else {
            return Ok(());
        };
        let low = self.arm_pose()?;
        let high = WorldPose::new(low.x, low.y, low.z + STEREO_LIFT_MM, low.theta);
        if !self.config.envelope.contains(&high) {
            return Ok(());
        }
        // The whole, separate parts of a frame taken at `pose`, the one the
        // tracker follows among them, and the separate parts the frame's
        // edge clips.
        type Seen = (Vec<FoundPart>, Option<FoundPart>, Vec<FoundPart>);
        let look = |cycle: &mut Self, pose: &WorldPose| -> Result<Seen, CycleOutcome> {
            let frame = cycle.capture_eye()?;
            let (clipped, found): (Vec<FoundPart>, Vec<FoundPart>) = cycle
                .find_parts(&frame)?
                .into_iter()
                .filter(|p| !p.merged)
                .partition(|p| p.blob.touches_border);
            let target = tracker
                .nearest(&found, pose)
                .map_err(|e| cycle.vision_fault(e.into()))?
                .cloned();
            Ok((found, target, clipped))
        };
        let (seen_low, target, clipped) = look(self, &low)?;
        self.move_to(high, Station::ObservationPose)?;
        let (seen_high, target_high, _) = look(self, &high)?;
        self.move_to(low, Station::ObservationPose)?;
        let camera = &self.config.eye_camera;
        let z0 = camera.position_in_world(&low).z;
        let z1 = camera.position_in_world(&high).z;
        let centre = (camera.cx, camera.cy);
        // The part's own top from its areas (the part is under the camera,
        // its sides hidden by its top, and an area does not change with a
        // sideways slip of the lift); the slip itself from where its
        // centroid went, so the neighbours' reaches can allow for it.
        let (own, slip) = match (&target, &target_high) {
            (Some(a), Some(b)) => match top_from_areas(a.blob.area, b.blob.area, z0, z1) {
                Some(h) => {
                    let predicted = lifted(a.blob.centroid, centre, (0.0, 0.0), h, z0, z1);
                    let slip = (
                        b.blob.centroid.0 - predicted.0,
                        b.blob.centroid.1 - predicted.1,
                    );
                    (Some(h), slip)
                }
                None => (None, (0.0, 0.0)),
            },
            _ => (None, (0.0, 0.0)),
        };
        // A top above the tallest part a tray may hold is a measurement
        // gone wrong (a blob that split differently in the two frames).
        let ceiling = self.config.tray.tallest_part_mm + self.config.tray.clearance_mm;
        let own = own.filter(|&h| h <= ceiling);
        let mut tops = tops_by_motion(&seen_low, &seen_high, centre, slip, z0, z1);
        tops.extend(self.tops_of_clipped(&clipped, &low, &tracker)?);
        tops.retain(|&(_, h)| h <= ceiling);
        if let Some(tray) = &mut self.tray {
            tray.part_top_mm = own;
            tray.neighbour_tops = tops;
        }
        Ok(())
    }

    /// The tops of the parts the edge of the frame taken at `view` clips:
    /// `(centroid px, top mm)`. Such a part shows too few directions of
    /// its outline, all at the frame's edge, for its reaches to measure
    /// it (they err by up to 13 mm on the simulated trays, too much to
    /// tell a cup from the body's underside), so it is measured from
    /// straight above ([`Cycle::measure_top_from_above`]), once per tray
    /// cycle. The piece is the survey's part whose centre projects nearest
    /// the piece's centroid, within that part's reach of it. A piece
    /// no surveyed part explains keeps no top (the tallest part is
    /// assumed). Leaves the arm at `view`.
    fn tops_of_clipped(
        &mut self,
        clipped: &[FoundPart],
        view: &WorldPose,
        tracker: &TrackingEstimator,
    ) -> Result<Vec<(Pixel, f64)>, CycleOutcome> {
        let camera = &self.config.eye_camera;
        let own = tracker.position();
        let scale = crate::geometry::px_per_mm_at_plane(camera, view, tracker.plane_z)
            .map_err(|e| self.vision_fault(e))?;
        let surveyed = self
            .tray
            .as_ref()
            .map(|t| t.surveyed.clone())
            .unwrap_or_default();
        let mut tops = Vec::new();
        let mut moved = false;
        for piece in clipped {
            let (u, v) = piece.blob.centroid;
            let explains = |p: &SeenPart| -> Option<f64> {
                let point = nalgebra::Point3::new(p.at[0], p.at[1], tracker.plane_z);
                let (pu, pv) = camera.project(view, &point).ok()?;
                let d = (pu - u).hypot(pv - v);
                (d <= p.reach_mm * scale).then_some(d)
            };
            let best = surveyed
                .iter()
                .enumerate()
                .filter(|(_, p)| !same_part(&p.at, &own))
                .filter_map(|(k, p)| explains(p).map(|d| (d, k, *p)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let Some((_, k, part)) = best else { continue };
            let known = self
                .tray
                .as_ref()
                .and_then(|t| t.surveyed.get(k))
                .filter(|p| p.looked)
                .map(|p| p.top_mm);
            let top = match known {
                Some(top) => top,
                None => {
                    moved = true;
                    self.measure_top_from_above(k, part, view.theta)?
                }
            };
            if let Some(top) = top {
                tops.push((piece.blob.centroid, top));
            }
        }
        if moved {
            self.move_to(*view, Station::ObservationPose)?;
        }
        Ok(tops)
    }
}

/// Farthest a part's centroid in the lifted frame may lie from where its
/// height predicts it, px (the camera's tilt, the blob's noise, and the
/// sides seen in perspective, which shrink differently from the top).
const STEREO_MATCH_PX: f64 = 15.0;

/// Least reach of a silhouette from the principal point for a direction to
/// measure it by, px (a shorter one is all rounding).
const MIN_REACH_PX: f64 = 20.0;

/// Polar directions about the principal point the reaches are binned in
/// (half a degree each: about one pixel of arc 120 px out).
const REACH_BINS: usize = 720;

/// Fewest directions a height is measured over.
const MIN_REACH_BINS: usize = 10;

/// Every part of `low` with its top height, from its match in `high` (the
/// frame `z1 − z0` higher, with the principal point `centre`, its image
/// moved by `slip` px by the lift's sideways error): `(centroid in low,
/// top mm)`. A pair matches when the height its reaches give also
/// carries the low centroid to the high one (image points scale about the
/// principal point by `(z0 − h)/(z1 − h)`), within `STEREO_MATCH_PX`.
fn tops_by_motion(
    low: &[FoundPart],
    high: &[FoundPart],
    centre: Pixel,
    slip: Pixel,
    z0: f64,
    z1: f64,
) -> Vec<(Pixel, f64)> {
    low.iter()
        .filter_map(|a| {
            high.iter()
                .filter_map(|b| {
                    let h = top_from_reaches(a, b, centre, slip, z0, z1)?;
                    let (pu, pv) = lifted(a.blob.centroid, centre, slip, h, z0, z1);
                    let miss = (pu - b.blob.centroid.0).hypot(pv - b.blob.centroid.1);
                    (miss <= STEREO_MATCH_PX).then_some((miss, h))
                })
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, h)| (a.blob.centroid, h))
        })
        .collect()
}

/// Where pixel `at` of a frame taken with the optical centre at `z0` lies
/// in the frame taken from `z1` straight above, for a point at height `h`:
/// image points scale about the principal point `centre` by
/// `(z0 − h)/(z1 − h)`, then move by the lift's `slip`.
fn lifted(at: Pixel, centre: Pixel, slip: Pixel, h: f64, z0: f64, z1: f64) -> Pixel {
    let s = (z0 - h) / (z1 - h);
    (
        centre.0 + slip.0 + (at.0 - centre.0) * s,
        centre.1 + slip.1 + (at.1 - centre.1) * s,
    )
}

/// The top height of a part seen as `low` from optical-centre height `z0`
/// and as `high` from `z1`, from its silhouette's reaches (see
/// [`Cycle::measure_top_by_motion`]): the median ratio over the polar
/// directions about `centre` (in `high`, about `centre + slip`, where the
/// lift's sideways slip moved it) in which it reaches at least `MIN_REACH_PX`
/// in both frames (at least `MIN_REACH_BINS` of them); `None` unless the
/// height lies between the table and 20 mm below the camera.
fn top_from_reaches(
    low: &FoundPart,
    high: &FoundPart,
    centre: Pixel,
    slip: Pixel,
    z0: f64,
    z1: f64,
) -> Option<f64> {
    let (r0, r1) = (
        reaches(low, centre),
        reaches(high, (centre.0 + slip.0, centre.1 + slip.1)),
    );
    let mut ratios: Vec<f64> = r0
        .iter()
        .zip(&r1)
        .filter(|&(&a, &b)| a >= MIN_REACH_PX && b >= MIN_REACH_PX)
        .map(|(a, b)| b / a)
        .collect();
    if ratios.len() < MIN_REACH_BINS {
        return None;
    }
    ratios.sort_by(f64::total_cmp);
    let s = ratios[ratios.len() / 2];
    let h = (z0 - s * z1) / (1.0 - s);
    (h.is_finite() && h >= 0.0 && h < z0 - 20.0).then_some(h)
}

/// How far the part's silhouette reaches from `centre` along each of
/// `REACH_BINS` polar directions, px (to its pixels' outer edges; negative
/// where it has no pixel). A polar direction about the principal point is
/// the same in both frames, because the camera only rises.
fn reaches(part: &FoundPart, centre: Pixel) -> Vec<f64> {
    let mut reach = vec![f64::NEG_INFINITY; REACH_BINS];
    let bb = part.blob.bbox;
    for y in bb.top..=bb.bottom {
        for x in bb.left..=bb.right {
            if part.mask.get_pixel_checked(x, y).is_none_or(|p| p[0] == 0) {
                continue;
            }
            let (dx, dy) = (f64::from(x) - centre.0, f64::from(y) - centre.1);
            let turn = dy.atan2(dx) / std::f64::consts::TAU + 0.5;
            let bin = ((turn * REACH_BINS as f64) as usize).min(REACH_BINS - 1);
            reach[bin] = reach[bin].max(dx.hypot(dy) + 0.5);
        }
    }
    reach
}

/// The top height that makes a blob of `area_low` px at camera height `z0`
/// one of `area_high` px at `z1`: `√A ∝ 1/(Z − h)`, so with
/// `r = √(A₀/A₁)`, `h = (Z₁ − r·Z₀)/(1 − r)`; `None` unless it lies
/// between the table and 20 mm below the camera.
pub(crate) fn top_from_areas(area_low: u64, area_high: u64, z0: f64, z1: f64) -> Option<f64> {
    let r = (area_low as f64 / area_high as f64).sqrt();
    let h = (z1 - r * z0) / (1.0 - r);
    (h.is_finite() && h >= 0.0 && h < z0 - 20.0).then_some(h)
}

/// How far `part` (found in a frame taken at `pose`) reaches from its
/// centroid, mm on the tracker's plane: its farthest pixel's distance.
fn reach_mm(
    tracker: &TrackingEstimator,
    pose: &WorldPose,
    part: &FoundPart,
) -> Result<f64, vgr_vision::VisionError> {
    let (cx, cy) = part.blob.centroid;
    let b = part.blob.bbox;
    let mut far = (0.0, (cx, cy));
    for y in b.top..=b.bottom {
        for x in b.left..=b.right {
            if part.mask.get_pixel_checked(x, y).is_some_and(|p| p[0] != 0) {
                let (px, py) = (f64::from(x), f64::from(y));
                let d = (px - cx).hypot(py - cy);
                if d > far.0 {
                    far = (d, (px, py));
                }
            }
        }
    }
    let a = tracker.locate(pose, (cx, cy))?;
    let f = tracker.locate(pose, far.1)?;
    Ok((f[0] - a[0]).hypot(f[1] - a[1]))
}

/// The indices of the `located` parts that `positions` name: for each
/// position, the one part located nearest it, if it is the same part
/// ([`same_part`]). One position is one part, so a part touching it (a
/// plug against a crushed cup lies 36 mm from its centre, nearer than
/// [`SAME_PART_MM`]) is not named by it: a part set aside leaves its
/// neighbour choosable, and a part left on the table lists only itself.
pub(crate) fn parts_named_by(positions: &[[f64; 2]], located: &[[f64; 2]]) -> Vec<usize> {
    positions
        .iter()
        .filter_map(|e| {
            located
                .iter()
                .enumerate()
                .filter(|(_, at)| same_part(e, at))
                .map(|(i, at)| (i, (at[0] - e[0]).hypot(at[1] - e[1])))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i)
        })
        .collect()
}

/// Two sightings this near are the same part, mm: one part seen from
/// views far apart is located this far off at most (its sides in
/// perspective, the plane it is located on). Touching parts can lie nearer
/// (36 mm for a plug against a crushed cup), so where a position must name
/// one part, the nearest is taken ([`parts_named_by`]).
const SAME_PART_MM: f64 = 40.0;

/// Two table positions (world mm) that are one part seen twice.
pub(crate) fn same_part(a: &[f64; 2], b: &[f64; 2]) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) < SAME_PART_MM
}

/// Two positions a cycle ended tracking this near are one chosen part, mm.
/// The track ends with the camera above the part, so a part chosen twice
/// is located within a few mm both times; parts that touch lie farther
/// apart (a crushed cup and a cup against it 37 mm, a plug against a
/// crushed cup 36 mm), nearer than [`SAME_PART_MM`], which must also hold
/// one part seen from views far apart.
const SAME_CHOSEN_PART_MM: f64 = 20.0;

/// Two positions of a chosen part's track (world mm) that are the same
/// part chosen twice.
pub(crate) fn same_chosen_part(a: &[f64; 2], b: &[f64; 2]) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) < SAME_CHOSEN_PART_MM
}

/// Adds `at` to `positions` unless it holds the same part already.
pub(crate) fn add_part(positions: &mut Vec<[f64; 2]>, at: [f64; 2]) {
    if !positions.iter().any(|p| same_part(p, &at)) {
        positions.push(at);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_part_set_aside_is_the_one_located_nearest_not_its_touching_neighbour() {
        // A plug set aside at (2, 1) mm, found again at (0, 0), with a
        // crushed cup touching it 36 mm away and a cup far off.
        let located = [[36.0, 0.0], [0.0, 0.0], [150.0, 0.0]];
        assert_eq!(parts_named_by(&[[2.0, 1.0]], &located), vec![1]);
        // The cup set aside instead: the plug stays choosable.
        assert_eq!(parts_named_by(&[[35.0, 2.0]], &located), vec![0]);
        // A position no part is near anymore sets none aside.
        assert!(parts_named_by(&[[80.0, 80.0]], &located).is_empty());
        assert!(parts_named_by(&[], &located).is_empty());
        assert!(parts_named_by(&[[0.0, 0.0]], &[]).is_empty());
    }
}
