use std::sync::Mutex;

use image::GrayImage;
use vgr_kinematics::{ImageState, PinholeCamera, WorldPose};
use vgr_vision::{
    PartsConfig, SideGapConfig, TargetConfig, VisionError, find_parts, find_target,
    measure_side_gap,
};

/// Turns one eye-in-hand frame and one side-camera frame into the image
/// state the positioner regulates.
pub trait StateEstimator {
    /// The image state, or why it could not be measured (no target, a
    /// clipped gripper, an unusable image).
    fn estimate(&self, eye: &GrayImage, side: &GrayImage) -> Result<ImageState, VisionError>;

    /// [`StateEstimator::estimate`] for frames taken with the tool at
    /// `pose`; the positioning loop calls this one. By default the pose is
    /// not needed; an estimator that tracks a part in the world (the
    /// [`TrackingEstimator`]) uses it.
    fn estimate_at(
        &self,
        eye: &GrayImage,
        side: &GrayImage,
        pose: &WorldPose,
    ) -> Result<ImageState, VisionError> {
        let _ = pose;
        self.estimate(eye, side)
    }
}

impl<T: StateEstimator + ?Sized> StateEstimator for std::sync::Arc<T> {
    fn estimate(&self, eye: &GrayImage, side: &GrayImage) -> Result<ImageState, VisionError> {
        (**self).estimate(eye, side)
    }

    fn estimate_at(
        &self,
        eye: &GrayImage,
        side: &GrayImage,
        pose: &WorldPose,
    ) -> Result<ImageState, VisionError> {
        (**self).estimate_at(eye, side, pose)
    }
}

impl<T: StateEstimator + ?Sized> StateEstimator for &T {
    fn estimate(&self, eye: &GrayImage, side: &GrayImage) -> Result<ImageState, VisionError> {
        (**self).estimate(eye, side)
    }

    fn estimate_at(
        &self,
        eye: &GrayImage,
        side: &GrayImage,
        pose: &WorldPose,
    ) -> Result<ImageState, VisionError> {
        (**self).estimate_at(eye, side, pose)
    }
}

/// The vgr-vision estimator: `(u, v)` the target centroid found by
/// [`find_target`] in the eye-in-hand frame, `w` the side-camera gap of
/// [`measure_side_gap`], θ the target's inertial angle.
///
/// θ is turned into the kinematics convention (counter-clockwise as
/// displayed): vision measures from +x toward +y, so `θ = −orientation`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VisionEstimator {
    /// How the eye-in-hand target is found.
    pub eye: TargetConfig,
    /// How the side-camera gap is measured.
    pub side: SideGapConfig,
}

impl Default for VisionEstimator {
    /// vgr-vision's defaults, except the size filter's upper bound: the
    /// thesis' 20 000 px suits its lens, but the default simulated cup fills
    /// about 40 000 px at the grasping height (w = 155 px), so up to 150 000 px
    /// (half the 640×480 frame) is accepted.
    fn default() -> Self {
        let mut eye = TargetConfig::default();
        eye.filter.max_area = 150_000;
        Self {
            eye,
            side: SideGapConfig::default(),
        }
    }
}

impl StateEstimator for VisionEstimator {
    fn estimate(&self, eye: &GrayImage, side: &GrayImage) -> Result<ImageState, VisionError> {
        let target = find_target(eye, &self.eye)?;
        let gap = measure_side_gap(side, &self.side)?;
        let (u, v) = target.blob.centroid;
        Ok(ImageState::new(u, v, gap.w, -target.blob.orientation))
    }
}

/// Keeps to one part among several in view (a tray): each frame, of the
/// parts [`find_parts`] finds, the one whose centroid, back-projected onto
/// the plane `z = plane_z` from the pose the frame was taken at, lies
/// nearest the tracked part's position on the table; that position then
/// follows the part. Not the largest part, nor the one nearest the image
/// centre: a neighbour that the first move brings closer to the centre is
/// not taken for the part.
///
/// World positions do not move with the camera, so no motion has to be
/// predicted. The back-projection uses the nominal eye camera; its error
/// (a mount offset, the parts' heights differing from `plane_z`) shifts
/// every part alike and grows slowly over the run, which the per-frame
/// update absorbs. A part farther than `gate_mm` from the track is never
/// taken for it (the target is then lost, not swapped).
///
/// Touching parts can split in one view and not in the next (a tall part's
/// side, seen in perspective, bridges the gap): the piece nearest the track
/// then jumps to the pair's centroid and back, and the servo chases it. So
/// the part's area, scaled to a common depth, is kept from the last frame
/// that agreed with it; a piece whose scaled area is more than
/// `max_area_ratio` of it, or less than `min_area_ratio`, is not the part
/// alone. For such a frame the state is
/// the track's position projected into the view (θ 0, no turn): the servo
/// keeps closing on where the part was last seen alone.
///
/// For the grasp plan, the piece nearest the track (merged, or of the wrong
/// area) is split again with cores at higher levels of its distance to the
/// background ([`SPLIT_CORE_LEVELS`]): a wide neck that the default level
/// keeps whole falls apart there. A piece of that split nearest the track
/// whose area agrees with the part's is the part, split off
/// ([`TrackingEstimator::sight`]). The cut runs across the neck, so such a
/// piece's area and centroid are not quite the part's: the track does not
/// follow it, and the state of such a frame is the track's, as above.
#[derive(Debug)]
pub struct TrackingEstimator {
    /// How the parts are found in the eye-in-hand frame.
    pub parts: PartsConfig,
    /// How the side-camera gap is measured.
    pub side: SideGapConfig,
    /// The nominal eye camera, for the back-projection.
    pub camera: PinholeCamera,
    /// The height the parts' centroids are back-projected to, mm.
    pub plane_z: f64,
    /// The largest distance, mm, between the track and a part taken for it.
    pub gate_mm: f64,
    /// The largest ratio of a piece's area to the part's (both scaled to a
    /// common depth) for the piece to be the part alone. A touching
    /// neighbour adds at least the smallest library part's area (a plug's,
    /// a fifth of a cup's), while a part alone measured at most 1.02 of
    /// itself between views (every tray frame of the 20-tray run); 1.10
    /// lies between.
    pub max_area_ratio: f64,
    /// The smallest such ratio: a part clipped by the frame's edge, or seen
    /// from another side, shows less of itself (down to 0.72 of itself
    /// over the same run). 1/1.35.
    pub min_area_ratio: f64,
    track: Mutex<Track>,
}

/// The core levels (fractions of a piece's largest distance to the
/// background) at which a piece that is not the part alone is split again,
/// lowest first. The default level, 0.5, keeps whole a single part with a
/// waist; these are tried only on a piece whose area already says it holds
/// more than the part, so a single part is never split by them.
pub const SPLIT_CORE_LEVELS: [f64; 4] = [0.6, 0.7, 0.8, 0.9];

/// What a frame shows of the tracked part: see [`TrackingEstimator::sight`].
#[derive(Debug, Clone)]
pub enum Sighting<'p> {
    /// The part alone: one of the frame's pieces.
    Alone(&'p vgr_vision::FoundPart),
    /// The part alone only once split off the piece where it lies, at a
    /// higher core level: its outline is right where it is free, but the
    /// cut runs across the touching parts' neck, so its shape there is not
    /// the part's. The value of `ratio` is the whole piece's area over the
    /// part's.
    SplitOff {
        /// The part's piece.
        part: vgr_vision::FoundPart,
        /// The piece it was split off: its area over the part's.
        ratio: f64,
    },
    /// The piece where the part lies is not the part alone, and no split
    /// of it is; the value is its area over the part's (both scaled to one
    /// depth).
    NotAlone(f64),
    /// No piece lies within the gate of the track.
    NotSeen,
}

/// Where the tracked part is, and its area as last seen alone.
#[derive(Debug, Clone, Copy)]
struct Track {
    at: [f64; 2],
    /// Area × depth², px·mm², once seen.
    scaled_area: Option<f64>,
}

impl TrackingEstimator {
    /// Tracks the part at `(x, y)` on the table (world mm, e.g. a survey
    /// frame's centroid back-projected with [`TrackingEstimator::locate`]);
    /// parts found as [`VisionEstimator`]'s default target is (up to
    /// 150 000 px), tops near 50 mm, a 35 mm gate, area ratios within
    /// 1/1.35..=1.10.
    pub fn new(at: [f64; 2], camera: PinholeCamera) -> Self {
        let mut parts = PartsConfig::default();
        parts.filter.max_area = 150_000;
        Self {
            parts,
            side: SideGapConfig::default(),
            camera,
            plane_z: 50.0,
            gate_mm: 35.0,
            max_area_ratio: 1.10,
            min_area_ratio: 1.0 / 1.35,
            track: Mutex::new(Track {
                at,
                scaled_area: None,
            }),
        }
    }

    /// This tracker, following the part at `at` (world mm) from now on.
    #[must_use]
    pub fn starting_at(self, at: [f64; 2]) -> Self {
        *self.track.lock().unwrap_or_else(|e| e.into_inner()) = Track {
            at,
            scaled_area: None,
        };
        self
    }

    /// Where the tracked part is now, world mm.
    pub fn position(&self) -> [f64; 2] {
        self.track.lock().unwrap_or_else(|e| e.into_inner()).at
    }

    /// Where the pixel `(u, v)` of a frame taken at `pose` lies on the
    /// plane `z = plane_z`, world mm.
    pub fn locate(&self, pose: &WorldPose, (u, v): (f64, f64)) -> Result<[f64; 2], VisionError> {
        let p = self
            .camera
            .backproject_to_plane(pose, u, v, self.plane_z)
            .map_err(|e| VisionError::InvalidParameter {
                name: "pose",
                reason: format!("cannot back-project onto z = {}: {e}", self.plane_z),
            })?;
        Ok([p.x, p.y])
    }

    /// Of `parts` (found in a frame taken at `pose`), the unmerged one
    /// nearest the track within the gate, with its position; `None` when
    /// none is.
    pub fn nearest<'p>(
        &self,
        parts: &'p [vgr_vision::FoundPart],
        pose: &WorldPose,
    ) -> Result<Option<&'p vgr_vision::FoundPart>, VisionError> {
        Ok(self
            .nearest_at(parts.iter().filter(|p| !p.merged), pose)?
            .map(|(part, _)| part))
    }

    /// The area of `part` (found in a frame taken at `pose`) over the
    /// tracked part's as last seen alone, both scaled to one depth; `None`
    /// before the part has been seen. Outside
    /// `[min_area_ratio, max_area_ratio]` the piece is not the part alone.
    pub fn area_ratio_of(&self, part: &vgr_vision::FoundPart, pose: &WorldPose) -> Option<f64> {
        let track = self.track.lock().unwrap_or_else(|e| e.into_inner());
        track.scaled_area.map(|a| self.scaled_area(part, pose) / a)
    }

    /// The tracked part among `parts` (found in a frame taken at `pose`):
    /// the piece nearest the track within the gate, when it is not marked
    /// merged and its area agrees with the part's (any area does before the
    /// part has been seen alone; until then a merged piece is passed over
    /// for the nearest unmerged one). Otherwise that piece is split again
    /// at each of [`SPLIT_CORE_LEVELS`] in turn, and the first split's
    /// piece nearest the track whose area agrees is the part
    /// ([`Sighting::SplitOff`]). Does not move the track.
    pub fn sight<'p>(
        &self,
        parts: &'p [vgr_vision::FoundPart],
        pose: &WorldPose,
    ) -> Result<Sighting<'p>, VisionError> {
        let Some((piece, _)) = self.nearest_at(parts.iter(), pose)? else {
            return Ok(Sighting::NotSeen);
        };
        let Some(ratio) = self.area_ratio_of(piece, pose) else {
            return Ok(match self.nearest(parts, pose)? {
                Some(part) => Sighting::Alone(part),
                None => Sighting::NotSeen,
            });
        };
        if !piece.merged && self.is_alone(ratio) {
            return Ok(Sighting::Alone(piece));
        }
        for level in SPLIT_CORE_LEVELS {
            let config = PartsConfig {
                polarity: vgr_vision::Polarity::BrightOnDark,
                level: vgr_vision::ThresholdLevel::Fixed(128),
                core_fraction: level,
                ..self.parts
            };
            let pieces = find_parts(&piece.mask, &config)?;
            let split = self.nearest_at(pieces.iter().filter(|p| !p.merged), pose)?;
            if let Some((part, _)) = split
                && self
                    .area_ratio_of(part, pose)
                    .is_some_and(|r| self.is_alone(r))
            {
                return Ok(Sighting::SplitOff {
                    part: part.clone(),
                    ratio,
                });
            }
        }
        Ok(Sighting::NotAlone(ratio))
    }

    /// True when an area ratio (see [`TrackingEstimator::area_ratio_of`])
    /// is the part alone.
    pub fn is_alone(&self, ratio: f64) -> bool {
        (self.min_area_ratio..=self.max_area_ratio).contains(&ratio)
    }

    /// A piece's area times its depth below the camera squared, px·mm².
    fn scaled_area(&self, part: &vgr_vision::FoundPart, pose: &WorldPose) -> f64 {
        let depth = self.camera.position_in_world(pose).z - self.plane_z;
        part.blob.area as f64 * depth * depth
    }

    /// Of `parts`, the one nearest the track within the gate, with its
    /// position.
    fn nearest_at<'p>(
        &self,
        parts: impl Iterator<Item = &'p vgr_vision::FoundPart>,
        pose: &WorldPose,
    ) -> Result<Option<(&'p vgr_vision::FoundPart, [f64; 2])>, VisionError> {
        let track = self.position();
        let mut best: Option<(f64, [f64; 2], &vgr_vision::FoundPart)> = None;
        for part in parts {
            let at = self.locate(pose, part.blob.centroid)?;
            let d = (at[0] - track[0]).hypot(at[1] - track[1]);
            if d <= self.gate_mm && best.as_ref().is_none_or(|b| d < b.0) {
                best = Some((d, at, part));
            }
        }
        Ok(best.map(|(_, at, part)| (part, at)))
    }
}

impl StateEstimator for TrackingEstimator {
    /// Without the pose the part cannot be told from its neighbours:
    /// always an error ([`StateEstimator::estimate_at`] is the estimate).
    fn estimate(&self, _: &GrayImage, _: &GrayImage) -> Result<ImageState, VisionError> {
        Err(VisionError::InvalidParameter {
            name: "pose",
            reason: "a tracking estimate needs the pose the frames were taken at".into(),
        })
    }

    fn estimate_at(
        &self,
        eye: &GrayImage,
        side: &GrayImage,
        pose: &WorldPose,
    ) -> Result<ImageState, VisionError> {
        let found = find_parts(eye, &self.parts)?;
        let sighting = self.sight(&found, pose)?;
        let gap = measure_side_gap(side, &self.side)?;
        // A split-off piece's cut runs across the neck, so its area and
        // centroid are not the part's: the track does not follow it.
        let part = match &sighting {
            Sighting::Alone(part) => Some(*part),
            Sighting::SplitOff { .. } | Sighting::NotAlone(_) | Sighting::NotSeen => None,
        };
        match part {
            Some(part) => {
                let at = self.locate(pose, part.blob.centroid)?;
                let scaled = self.scaled_area(part, pose);
                *self.track.lock().unwrap_or_else(|e| e.into_inner()) = Track {
                    at,
                    scaled_area: Some(scaled),
                };
                let (u, v) = part.blob.centroid;
                return Ok(ImageState::new(u, v, gap.w, -part.blob.orientation));
            }
            None if matches!(sighting, Sighting::NotSeen) => {
                return Err(VisionError::NoTarget { blobs: found.len() });
            }
            None => {}
        }
        // Not the part alone: where the track says it is, in this view.
        let track = self.track.lock().unwrap_or_else(|e| e.into_inner());
        let point = nalgebra::Point3::new(track.at[0], track.at[1], self.plane_z);
        let (u, v) =
            self.camera
                .project(pose, &point)
                .map_err(|e| VisionError::InvalidParameter {
                    name: "pose",
                    reason: format!("cannot project the track into the view: {e}"),
                })?;
        Ok(ImageState::new(u, v, gap.w, 0.0))
    }
}
