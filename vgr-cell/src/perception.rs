//! What the cell sees: the target in the eye view, the image state for the
//! positioner, and — at the grasp height — the measurements, the roundness
//! and the grasp plan.

use image::GrayImage;
use vgr_grasp::{Gripper, Obstacles, PlanReport, plan_grasp, plan_grasp_among};
use vgr_kinematics::WorldPose;
use vgr_vision::{
    FoundPart, PartsConfig, VisionError, boundary_image, fill_holes, find_parts, find_target,
    label_blobs, measure_side_gap,
};

use crate::positioning::{Sighting, TrackingEstimator};

use crate::config::{CellConfig, VisionConfig};
use crate::error::Error;
use crate::geometry::{Pixel, part_top_height, px_per_mm_at_plane};
use crate::record::PartMeasurement;

/// The part as one eye-camera frame shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// Centroid, px.
    pub centroid: Pixel,
    /// Area, px.
    pub area_px: u64,
    /// Compactness p²/(4πA) of the blob as seen (holes not filled).
    pub compactness: f64,
    /// Major-axis angle in the image, rad.
    pub orientation: f64,
    /// The blob touches the image border (it may be clipped).
    pub touches_border: bool,
}

/// Finds the part in an eye-camera frame: `Ok(None)` when nothing passes the
/// target filter, `Err` only for an unusable image or configuration.
pub fn look(image: &GrayImage, config: &VisionConfig) -> Result<Option<Look>, VisionError> {
    match find_target(image, &config.target) {
        Ok(t) => Ok(Some(Look {
            centroid: t.blob.centroid,
            area_px: t.blob.area,
            compactness: t.blob.compactness(),
            orientation: t.blob.orientation,
            touches_border: t.blob.touches_border,
        })),
        Err(VisionError::NoTarget { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

/// Compactness p²/(4πA) (Eq. 43) of the largest blob of a mask after its
/// holes are filled: the roundness of the part's outline, whatever is inside
/// it. `None` for an empty mask.
pub fn compactness_of_mask(mask: &GrayImage) -> Option<f64> {
    let filled = fill_holes(mask);
    label_blobs(&filled)
        .blobs
        .iter()
        .max_by_key(|b| b.area)
        .map(|b| b.compactness())
}

/// The [`PartsConfig`] that finds parts as the cell's target finder does:
/// its polarity, threshold level and filter.
pub(crate) fn parts_config(vision: &VisionConfig) -> PartsConfig {
    PartsConfig {
        polarity: vision.target.polarity,
        level: vision.target.level,
        filter: vision.target.filter,
        ..PartsConfig::default()
    }
}

/// A tracker of the part at `at` (world mm) that finds parts and measures
/// the side gap as the cell's vision does.
pub(crate) fn tracker(config: &CellConfig, at: [f64; 2]) -> TrackingEstimator {
    let mut tracker = TrackingEstimator::new(at, config.eye_camera);
    tracker.parts = parts_config(&config.vision);
    tracker.side = config.vision.side;
    tracker
}

/// Everything in `image` the target finder's threshold calls part, except
/// the pixels of `part`: the neighbours, whatever their size.
fn foreground_except(image: &GrayImage, vision: &VisionConfig, part: &GrayImage) -> GrayImage {
    let level = match vision.target.level {
        vgr_vision::ThresholdLevel::Fixed(t) => t,
        vgr_vision::ThresholdLevel::Otsu => vgr_vision::otsu_level(image),
    };
    let polarity = vision.target.polarity;
    GrayImage::from_fn(image.width(), image.height(), |x, y| {
        let own = part.get_pixel_checked(x, y).is_some_and(|p| p[0] != 0);
        let fg = polarity.is_part(image.get_pixel(x, y)[0], level);
        image::Luma([if fg && !own { 255 } else { 0 }])
    })
}

/// What a tray cycle knows when it plans: the part's tracker and the
/// heights the eye camera measured.
#[derive(Clone, Copy)]
pub(crate) struct TrayView<'a> {
    /// Follows the part among its neighbours.
    pub(crate) tracker: &'a TrackingEstimator,
    /// The part's top, when the eye camera measured it, mm.
    pub(crate) part_top_mm: Option<f64>,
    /// The measured tops in view: `(centroid px, top mm)`.
    pub(crate) neighbour_tops: &'a [(Pixel, f64)],
}

/// What the frames at the grasp height showed.
pub(crate) enum Observed {
    /// The part, measured, with a plan.
    Planned(Box<Planned>),
    /// The eye camera does not see it.
    NotSeen,
    /// On a tray, the piece where the part lies is not the part alone; the
    /// value is its area over the part's (see
    /// [`TrackingEstimator::area_ratio_of`]).
    NotAlone(f64),
}

/// Everything measured and planned at the grasp height.
#[derive(Debug, Clone)]
pub(crate) struct Planned {
    pub(crate) measurement: PartMeasurement,
    pub(crate) compactness: f64,
    pub(crate) gripper: Gripper,
    pub(crate) plan: PlanReport,
    /// Whether the plan is for pre-shaped jaws (each grasp's
    /// [`vgr_grasp::Grasp::opening`]), not fully open ones.
    pub(crate) pre_shape: bool,
    /// On a tray, the part was seen alone only split off touching parts
    /// ([`Sighting::SplitOff`]): its outline is good for a grasp but not
    /// for its grade. The value is the whole piece's area over the part's.
    pub(crate) split_off: Option<f64>,
}

/// Measures the part at `pose` and plans a grasp on it.
///
/// With `tray` (a tray's part), the part is the one its tracker sights
/// (see [`TrackingEstimator::sight`]): the piece alone, or split off the
/// parts it touches (then [`Planned::split_off`] says so), and every
/// neighbour that reaches above the fingertips (or the body's underside)
/// is an obstacle the fingers (or the body) keep `tray.clearance_mm` away
/// from; see [`Neighbours`]. When no grasp is clear at the configured
/// depth, the plan is tried again at `tray.shallowest_grasp_mm`, which
/// lifts fingers and body over more neighbours; and for any part whose
/// plan the fingers' path spoiled, with the jaws pre-shaped
/// (`gripper.pre_shape`). The tray's measured top replaces the side
/// camera's.
pub(crate) fn observe_and_plan(
    eye: &GrayImage,
    side: &GrayImage,
    pose: &WorldPose,
    config: &CellConfig,
    planner: &vgr_grasp::PlannerConfig,
    tray: Option<TrayView<'_>>,
) -> Result<Observed, Error> {
    let tracker = tray.map(|t| t.tracker);
    let mut split_off = None;
    let (part_mask, neighbours) = match tracker {
        None => match find_target(eye, &config.vision.target) {
            Ok(t) => (t.mask(eye)?, None),
            Err(VisionError::NoTarget { .. }) => return Ok(Observed::NotSeen),
            Err(e) => return Err(e.into()),
        },
        Some(tracker) => {
            let parts = find_parts(eye, &parts_config(&config.vision))?;
            let sighting = tracker.sight(&parts, pose)?;
            let part = match &sighting {
                Sighting::Alone(part) => *part,
                Sighting::SplitOff { part, ratio } => {
                    split_off = Some(*ratio);
                    part
                }
                Sighting::NotAlone(ratio) => return Ok(Observed::NotAlone(*ratio)),
                Sighting::NotSeen => return Ok(Observed::NotSeen),
            };
            let tops = tray.map_or(&[][..], |t| t.neighbour_tops);
            let neighbours = Neighbours::new(eye, &config.vision, part, &parts, tops);
            (part.mask.clone(), Some(neighbours))
        }
    };
    let w_px = measure_side_gap(side, &config.vision.side)?.w;
    let part_top_mm = match tray.and_then(|t| t.part_top_mm) {
        Some(h) => h,
        None => part_top_height(&config.side_camera, &config.eye_camera, pose, w_px)?,
    };
    let px_per_mm = px_per_mm_at_plane(&config.eye_camera, pose, part_top_mm)?;
    let gripper = config.gripper.planner_gripper(px_per_mm);
    // The planner and the classifier see the outline: holes filled (§3.3).
    let mask = fill_holes(&part_mask);
    let labelling = label_blobs(&mask);
    let blob = labelling
        .blobs
        .iter()
        .max_by_key(|b| b.area)
        .ok_or(VisionError::NoTarget { blobs: 0 })?;
    let boundary = boundary_image(&mask, &config.vision.shell)?;
    let depth = config.motion.grasp_depth_mm.min(part_top_mm / 2.0);
    let plan_at = |depth: f64, planner: &vgr_grasp::PlannerConfig| match &neighbours {
        None => plan_grasp(&boundary, blob.centroid, &gripper, planner),
        Some(neighbours) => {
            let obstacles = neighbours.obstacles(config, part_top_mm, depth, px_per_mm);
            plan_grasp_among(&boundary, blob.centroid, &gripper, planner, &obstacles)
        }
    };
    // The jaws fully open at the configured depth first (the thesis' grasp);
    // then, for a tray part whose neighbours are in the way, shallower; then
    // with the jaws pre-shaped, at each of those depths. Only a plan the
    // fingers' path spoiled can gain from another try.
    let shallow = config.tray.shallowest_grasp_mm;
    let depths: &[f64] = if neighbours.is_some() && shallow < depth {
        &[depth, shallow]
    } else {
        &[depth]
    };
    let pre_shaped = vgr_grasp::PlannerConfig {
        approach_clearance: Some(config.gripper.approach_clearance_mm * px_per_mm),
        ..*planner
    };
    let shapes: &[bool] = if config.gripper.pre_shape {
        &[false, true]
    } else {
        &[false]
    };
    let mut tried = None;
    'tries: for &pre_shape in shapes {
        for &d in depths {
            let plan = plan_at(d, if pre_shape { &pre_shaped } else { planner })?;
            let blocked = plan.rejections().neighbour > 0 || plan.rejections().collision > 0;
            let done = plan.grasp.is_some() || !blocked;
            tried = Some((plan, pre_shape, d));
            if done {
                break 'tries;
            }
        }
    }
    // (Never: both lists have an entry.)
    let Some((plan, pre_shape, grasp_depth_mm)) = tried else {
        return Ok(Observed::NotSeen);
    };
    Ok(Observed::Planned(Box::new(Planned {
        measurement: PartMeasurement {
            pose: *pose,
            w_px,
            part_top_mm,
            grasp_depth_mm,
            px_per_mm,
            centroid: blob.centroid,
            area_px: blob.area as f64,
        },
        compactness: blob.compactness(),
        gripper,
        plan,
        pre_shape,
        split_off,
    })))
}

/// Farthest a part of the plan's frame may lie from a part of the frame its
/// height was measured in and still be taken for it, px.
const SAME_BLOB_PX: f64 = 15.0;

/// The neighbours of a tray part in the plan's frame, with the heights
/// the eye camera measured for them.
pub(crate) struct Neighbours {
    /// Everything the threshold calls part, except the part's own pixels.
    foreground: GrayImage,
    /// Each neighbour found as a part whose top was measured: its mask and
    /// its top, mm. The rest of `foreground` (clipped, merged or unmeasured
    /// parts, specks) is taken for as tall as `tray.tallest_part_mm`.
    measured: Vec<(GrayImage, f64)>,
}

impl Neighbours {
    fn new(
        eye: &GrayImage,
        vision: &VisionConfig,
        part: &FoundPart,
        parts: &[FoundPart],
        tops: &[(Pixel, f64)],
    ) -> Self {
        let measured = parts
            .iter()
            .filter(|p| !std::ptr::eq(*p, part))
            .filter_map(|p| {
                let (u, v) = p.blob.centroid;
                let (_, top) = tops
                    .iter()
                    .map(|&(c, top)| ((c.0 - u).hypot(c.1 - v), top))
                    .filter(|&(d, _)| d <= SAME_BLOB_PX)
                    .min_by(|a, b| a.0.total_cmp(&b.0))?;
                Some((p.mask.clone(), top))
            })
            .collect();
        Self {
            foreground: foreground_except(eye, vision, &part.mask),
            measured,
        }
    }

    /// The neighbours' pixels that may reach above `z` mm (`clearance`
    /// included): the whole foreground, less the measured parts whose top
    /// is lower. Empty when even the tallest part stays below.
    fn above(&self, z: f64, tallest: f64) -> GrayImage {
        if tallest <= z {
            // Only measured parts could be taller than the tallest allowed.
            let mut mask = GrayImage::new(self.foreground.width(), self.foreground.height());
            for (m, _) in self.measured.iter().filter(|(_, top)| *top > z) {
                for (out, px) in mask.pixels_mut().zip(m.pixels()) {
                    out[0] |= px[0];
                }
            }
            return mask;
        }
        let mut mask = self.foreground.clone();
        for (m, _) in self.measured.iter().filter(|(_, top)| *top <= z) {
            for (out, px) in mask.pixels_mut().zip(m.pixels()) {
                if px[0] != 0 {
                    out[0] = 0;
                }
            }
        }
        mask
    }

    /// The obstacles of a grasp `depth` mm below the part's top at
    /// `part_top_mm`: for the fingers, the neighbours above the fingertips;
    /// for the body (`gripper.finger_length_mm` higher), those above its
    /// underside; each less `tray.clearance_mm`, and grown by it.
    fn obstacles(
        &self,
        config: &CellConfig,
        part_top_mm: f64,
        depth: f64,
        px_per_mm: f64,
    ) -> Obstacles {
        let clearance = config.tray.clearance_mm;
        let tallest = config.tray.tallest_part_mm;
        let g = &config.gripper;
        let fingertips = part_top_mm - depth;
        let body_underside = fingertips + g.finger_length_mm;
        let grow = (clearance * px_per_mm).ceil() as u32;
        Obstacles::from_mask(&self.above(fingertips - clearance, tallest), grow).with_body_among(
            &self.above(body_underside - clearance, tallest),
            (g.max_opening_mm / 2.0 + g.finger_depth_mm) * px_per_mm,
            g.body_width_mm / 2.0 * px_per_mm,
        )
    }
}

#[cfg(test)]
mod tests {
    use image::Luma;

    use super::*;

    fn disc(cx: f64, cy: f64, r: f64) -> GrayImage {
        GrayImage::from_fn(640, 480, |x, y| {
            let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
            Luma([if dx * dx + dy * dy <= r * r { 210 } else { 60 }])
        })
    }

    #[test]
    fn look_finds_a_drawn_disc_and_reports_nothing_on_an_empty_table() {
        let config = VisionConfig::default();
        let l = look(&disc(300.0, 200.0, 100.0), &config)
            .expect("usable image")
            .expect("a disc is a target");
        assert!((l.centroid.0 - 300.0).abs() < 0.1 && (l.centroid.1 - 200.0).abs() < 0.1);
        assert!(l.compactness < 1.06, "{}", l.compactness);
        assert!(!l.touches_border);
        let empty = GrayImage::from_pixel(640, 480, Luma([60]));
        assert_eq!(look(&empty, &config).expect("usable"), None);
    }

    /// Three drawn discs: the part at x = 60, a neighbour whose top the
    /// eye camera measured at 14 mm at x = 160, one it did not at x = 260.
    #[test]
    fn neighbours_count_for_the_fingers_and_the_body_only_when_they_reach_them() {
        let image = GrayImage::from_fn(320, 120, |x, y| {
            let inside = |cx: f64| (f64::from(x) - cx).hypot(f64::from(y) - 60.0) <= 30.0;
            Luma([if inside(60.0) || inside(160.0) || inside(260.0) {
                210
            } else {
                60
            }])
        });
        let config = CellConfig::default();
        let parts = find_parts(&image, &parts_config(&config.vision)).expect("valid");
        assert_eq!(parts.len(), 3);
        let at = |x: f64| {
            parts
                .iter()
                .find(|p| (p.blob.centroid.0 - x).abs() < 1.0)
                .expect("drawn")
        };
        let low = at(160.0).blob.centroid;
        // Measured a few pixels off, as between two frames.
        let tops = [((low.0 + 3.0, low.1 - 2.0), 14.0)];
        let n = Neighbours::new(&image, &config.vision, at(60.0), &parts, &tops);
        let lit = |mask: &GrayImage, x: u32| mask.get_pixel(x, 60)[0] != 0;
        let tallest = config.tray.tallest_part_mm;
        // Below 14 mm both neighbours reach; above, only the unmeasured
        // one (taken for the tallest part); above the tallest, none. The
        // part itself never.
        for (z, measured, unmeasured) in [
            (10.0, true, true),
            (20.0, false, true),
            (70.0, false, false),
        ] {
            let mask = n.above(z, tallest);
            assert!(!lit(&mask, 60), "z {z}");
            assert_eq!(lit(&mask, 160), measured, "z {z}");
            assert_eq!(lit(&mask, 260), unmeasured, "z {z}");
        }
        // A cup 58 mm tall grasped 15 mm down: fingertips at 43 mm, above
        // the measured neighbour less the 4 mm clearance; the body's
        // underside 45 mm higher, above every neighbour.
        let obstacles = n.obstacles(&config, 58.0, 15.0, 1.0);
        assert!(!obstacles.is_occupied(160, 60));
        assert!(obstacles.is_occupied(260, 60));
        assert!(!obstacles.is_body_occupied(260, 60));
        // A 22 mm part grasped 11 mm down: the fingertips at 11 mm meet both,
        // and the body's underside at 56 mm meets the unmeasured one.
        let obstacles = n.obstacles(&config, 22.0, 11.0, 1.0);
        assert!(obstacles.is_occupied(160, 60) && obstacles.is_occupied(260, 60));
        assert!(!obstacles.is_body_occupied(160, 60));
        assert!(obstacles.is_body_occupied(260, 60));
    }

    #[test]
    fn filled_ring_reads_as_round_a_square_does_not() {
        let ring = GrayImage::from_fn(200, 200, |x, y| {
            let d = (f64::from(x) - 100.0).hypot(f64::from(y) - 100.0);
            Luma([if (40.0..=70.0).contains(&d) { 255 } else { 0 }])
        });
        let c = compactness_of_mask(&ring).expect("one blob");
        assert!((0.95..1.06).contains(&c), "{c}");
        let square = GrayImage::from_fn(200, 200, |x, y| {
            Luma([if (50..150).contains(&x) && (50..150).contains(&y) {
                255
            } else {
                0
            }])
        });
        let c = compactness_of_mask(&square).expect("one blob");
        // A true square has 4/π ≈ 1.27; vgr-vision's chain-code perimeter is
        // scaled for the mean over edge orientations, so axis-aligned edges
        // read 5 % short and the square about 1.14 — still far from round.
        assert!((1.10..1.30).contains(&c), "{c}");
        assert_eq!(compactness_of_mask(&GrayImage::new(10, 10)), None);
    }
}
