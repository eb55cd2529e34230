//! Every parameter of the sorting cell, with documented defaults.
//!
//! With the `serde` feature a [`CellConfig`] loads from TOML
//! ([`CellConfig::from_toml_str`], [`CellConfig::from_toml_file`]); every
//! section and field may be left out and then takes its default.
//! `examples/cell.toml` is the complete, commented default configuration.

use vgr_grasp::PlannerConfig;
use vgr_kinematics::{PinholeCamera, SideCamera, WorldPose};
use vgr_servo::{Envelope, GainSchedule, ServoConfig, Strategy};
use vgr_vision::{BlobFilter, ShellParams, SideGapConfig, TargetConfig, ThresholdLevel};

use crate::error::Error;

/// The whole configuration of a sorting cell.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CellConfig {
    /// The nominal model of the eye-in-hand camera the cell uses to turn
    /// pixels into millimetres (not the simulator's perturbed truth).
    pub eye_camera: PinholeCamera,
    /// The nominal model of the fixed side camera (for the part's height).
    pub side_camera: SideCamera,
    /// The parallel-jaw gripper, in millimetres.
    pub gripper: GripperConfig,
    /// Finding the part and measuring it.
    pub vision: VisionConfig,
    /// The grasp planner (weights, acceptance, levels, friction, collision).
    pub planner: PlannerConfig,
    /// Getting onto the part: strategy, desired state, servo limits, gains.
    pub positioning: PositioningConfig,
    /// Which planned grasps the cell executes.
    pub grasping: GraspingConfig,
    /// Where the cell moves between stations.
    pub motion: MotionConfig,
    /// The search pattern used when no part is in view.
    pub search: SearchConfig,
    /// The accept and reject bins.
    pub bins: BinsConfig,
    /// The roundness classifier.
    pub classifier: ClassifierConfig,
    /// The arm's safe envelope: the cell never commands a pose outside it.
    /// Default: vgr-sim's arm workspace, x within ±200 mm, y within ±220 mm,
    /// z from 0 to 320 mm, θ within ±π ([`CellConfig::default_envelope`]).
    pub envelope: Envelope,
    /// How often the cell retries a step before it gives up.
    pub retries: RetryConfig,
    /// Clearing a tray of several parts ([`SortingCell::clear_table`](crate::SortingCell::clear_table)).
    pub tray: TrayPolicy,
}

/// Which part of a tray the cell takes next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum PickOrder {
    /// The part farthest from its nearest neighbour first (default): its
    /// grasp has the most room, and taking it changes least what the next
    /// grasps can reach.
    #[default]
    MostIsolated,
    /// The part nearest the centre of the survey view first: the shortest
    /// moves.
    Nearest,
    /// The largest part first.
    Largest,
}

/// How the cell clears a tray.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct TrayPolicy {
    /// Which part next. Default [`PickOrder::MostIsolated`].
    pub order: PickOrder,
    /// Clearance kept between the fingers (and the body) and any neighbour
    /// that reaches them, mm: sideways (the neighbours' mask is grown by it
    /// before planning) and above (a neighbour counts when its top comes
    /// within it of the fingertips, or of the body's underside). Default 4.
    pub clearance_mm: f64,
    /// Most cycles one tray may take, at most [`MAX_TRAY_CYCLES`]: a part
    /// that cannot be cleared is left, not tried for ever. Default 40.
    pub max_cycles: u32,
    /// A part the cell failed to sort is tried again this many times before
    /// it is left with its reason. Default 1.
    pub retries_per_part: u32,
    /// The tallest a neighbour may be, mm: a neighbour whose height the eye
    /// camera could not measure (clipped by the frame's edge, merged with
    /// another, or not found again in the lifted frame) is taken for this
    /// tall, so the fingers and the body keep clear of it. Default 60 (the
    /// library's tallest cup is 58 mm).
    pub tallest_part_mm: f64,
    /// The shallowest grasp the cell takes, mm below the part's top: when no
    /// grasp at `motion.grasp_depth_mm` keeps clear of the neighbours, the
    /// plan is tried again this deep, with fingers and body that much
    /// higher over them. Default 6 (well above the fingers' 1 mm least
    /// engagement, and within the eye camera's ±3 mm on a part's height).
    pub shallowest_grasp_mm: f64,
}

/// Most cycles a tray may take.
pub const MAX_TRAY_CYCLES: u32 = 200;

impl Default for TrayPolicy {
    fn default() -> Self {
        Self {
            order: PickOrder::MostIsolated,
            clearance_mm: 4.0,
            max_cycles: 40,
            retries_per_part: 1,
            tallest_part_mm: 60.0,
            shallowest_grasp_mm: 6.0,
        }
    }
}

impl Default for CellConfig {
    fn default() -> Self {
        Self {
            eye_camera: PinholeCamera::default(),
            side_camera: SideCamera::default(),
            gripper: GripperConfig::default(),
            vision: VisionConfig::default(),
            planner: PlannerConfig::default(),
            positioning: PositioningConfig::default(),
            grasping: GraspingConfig::default(),
            motion: MotionConfig::default(),
            search: SearchConfig::default(),
            bins: BinsConfig::default(),
            classifier: ClassifierConfig::default(),
            envelope: CellConfig::default_envelope(),
            retries: RetryConfig::default(),
            tray: TrayPolicy::default(),
        }
    }
}

/// The gripper's geometry in millimetres; the cell converts it to pixels at
/// the current height for the image-based planner.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct GripperConfig {
    /// Smallest jaw opening (fully closed), mm. Default 5.
    pub min_opening_mm: f64,
    /// Largest jaw opening (fully open), mm. Default 90.
    pub max_opening_mm: f64,
    /// Finger width (across the grasp axis), mm. Default 14.
    pub finger_width_mm: f64,
    /// Finger thickness (along the grasp axis), mm. Default 10.
    pub finger_depth_mm: f64,
    /// Direction the jaws close along, in the tool frame, rad from tool `+x`.
    /// Default 0 (the jaws close along tool x, as vgr-sim's gripper does).
    pub jaw_axis_rad: f64,
    /// Safety margin around the fingers for the planner, mm: it plans with
    /// the opening narrowed and the finger footprint grown by this on every
    /// side, so a grasp survives the arm's and the camera model's few
    /// millimetres of error. Default 3.
    pub clearance_mm: f64,
    /// How far the fingers reach below the gripper's body, mm: a neighbour
    /// taller than the fingertips plus this could meet the body. Default 45
    /// (vgr-sim's gripper).
    pub finger_length_mm: f64,
    /// The body's width across the grasp axis, mm (it spans the open jaws
    /// along the axis). Default 70 (vgr-sim's gripper).
    pub body_width_mm: f64,
    /// Whether the cell may pre-shape the jaws ([`vgr_hal::Gripper::open_to`]):
    /// a part that no grasp reaches with the jaws fully open (a neighbour,
    /// or the part itself, under a finger's path) is planned again with the
    /// jaws opened, before they come down, to the grasp's width plus
    /// `approach_clearance_mm` each side. A gripper that cannot pre-shape
    /// answers [`vgr_hal::Opening::Full`], and such a part ends its cycle
    /// [`crate::CycleOutcome::CannotPreshape`] before the jaws come down:
    /// nothing is lost against never trying. Default true.
    pub pre_shape: bool,
    /// How far outside the contacts the pre-shaped jaws come down, mm,
    /// besides `clearance_mm` (which the planner's fingers already keep): the
    /// real fingers land this plus `clearance_mm` off the part, twice the
    /// error budget, since a finger that lands on the part's own edge spoils
    /// the grasp. Default 3.
    pub approach_clearance_mm: f64,
}

impl GripperConfig {
    /// The jaw opening, mm, that gives the planner's approach `opening_px`
    /// at `px_per_mm`: the planner's fingers are grown by `clearance_mm`
    /// each side, so the real ones open that much wider on each side to sit
    /// inside them; at most `max_opening_mm`.
    pub fn jaw_opening_mm(&self, opening_px: f64, px_per_mm: f64) -> f64 {
        (opening_px / px_per_mm + 2.0 * self.clearance_mm).min(self.max_opening_mm)
    }

    /// The gripper as the planner sees it, in pixels at `px_per_mm`: the
    /// opening narrowed by the clearance on both sides, the finger footprint
    /// grown by it, so the modelled fingers cover the real ones with margin.
    pub fn planner_gripper(&self, px_per_mm: f64) -> vgr_grasp::Gripper {
        let c = self.clearance_mm;
        vgr_grasp::Gripper::new(
            self.min_opening_mm * px_per_mm,
            (self.max_opening_mm - 2.0 * c) * px_per_mm,
            (self.finger_width_mm + 2.0 * c) * px_per_mm,
            (self.finger_depth_mm + 2.0 * c) * px_per_mm,
        )
    }
}

impl Default for GripperConfig {
    fn default() -> Self {
        Self {
            min_opening_mm: 5.0,
            max_opening_mm: 90.0,
            finger_width_mm: 14.0,
            finger_depth_mm: 10.0,
            jaw_axis_rad: 0.0,
            clearance_mm: 3.0,
            finger_length_mm: 45.0,
            body_width_mm: 70.0,
            pre_shape: true,
            approach_clearance_mm: 3.0,
        }
    }
}

/// The vision settings of the cell.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct VisionConfig {
    /// The eye-in-hand target finder. Default: vgr-vision's (bright part on a
    /// dark table, largest blob) with two changes: a fixed threshold of 130
    /// (Eq. 6) instead of Otsu's, because Otsu splits an empty table along its
    /// lighting gradient and "finds" its brighter half (the thesis assumes
    /// good contrast, §2.1: the simulated table is ~70, parts ~190–215); and
    /// the size filter opened to 100–200 000 px, because a 70 mm cup 220 mm
    /// below the camera covers about 50 000 px.
    pub target: TargetConfig,
    /// The side-camera gap measurement (`w`). Default: vgr-vision's.
    pub side: SideGapConfig,
    /// Boundary-image parameters (smoothing before Sobel, hole filling).
    /// Default: vgr-vision's.
    pub shell: ShellParams,
}

impl Default for VisionConfig {
    fn default() -> Self {
        Self {
            target: TargetConfig {
                level: ThresholdLevel::Fixed(130),
                filter: BlobFilter {
                    max_area: 200_000,
                    ..BlobFilter::default()
                },
                ..TargetConfig::default()
            },
            side: SideGapConfig::default(),
            shell: ShellParams::default(),
        }
    }
}

/// How the cell gets onto the part (thesis §4, §8.3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PositioningConfig {
    /// Default: the neural hybrid, as the thesis' sorting cell (§8.3).
    pub strategy: Strategy,
    /// The side-camera gap to reach, px: the thesis' "155 pixels above the
    /// target". The eye-camera goal is the part centred on the nominal
    /// principal point. Default 155.
    pub desired_w_px: f64,
    /// Tolerances, iteration limit, step limits, and the envelope the servo
    /// keeps to while positioning, which must lie inside the cell's
    /// `envelope` (it is narrower: vgr-servo's default keeps the fingertips
    /// 30 mm above the table). Default: vgr-servo's.
    pub servo: ServoConfig,
    /// The gain schedule; when left out, the strategy's tuned preset
    /// (`GainSchedule::for_strategy`).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub gains: Option<GainSchedule>,
    /// Recaptures when the target is not found before positioning ends with
    /// the part lost, at most [`MAX_LOST_RETRIES`]. Default 1.
    pub lost_retries: usize,
}

impl Default for PositioningConfig {
    fn default() -> Self {
        Self {
            strategy: Strategy::NeuralHybrid,
            desired_w_px: 155.0,
            servo: ServoConfig::default(),
            gains: None,
            lost_retries: 1,
        }
    }
}

/// Which planned grasps the cell executes, and how it re-plans for the retry.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct GraspingConfig {
    /// Execute only grasps whose contact line lies inside both friction
    /// cones (Nguyen's force closure, as the planner reports it). Default true.
    pub require_force_closure: bool,
    /// Plan the retry through every quadtree level (no early stop), so it has
    /// more grasps to choose from than the first plan. Default true.
    pub retry_all_levels: bool,
}

impl Default for GraspingConfig {
    fn default() -> Self {
        Self {
            require_force_closure: true,
            retry_all_levels: true,
        }
    }
}

/// Heights and stations of the cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct MotionConfig {
    /// Where each cycle starts looking for a part, and where the arm returns
    /// after a fault. Default (0, 0, 200 mm, 0).
    pub home: WorldPose,
    /// Tool height for moves between stations, mm. Default 200.
    pub carry_z_mm: f64,
    /// How far below the part's top face the fingertips close, mm. The cell
    /// never goes deeper than half the part's height. Default 15.
    pub grasp_depth_mm: f64,
    /// The lowest tool height the cell ever commands, mm. Default 3.
    pub min_tool_z_mm: f64,
    /// A correction added to every grasp position, in the tool frame, mm:
    /// the residual of the nominal camera model (mount offset, principal
    /// point) that image-to-arm conversion cannot see.
    /// [`measure_grasp_correction`](super::measure_grasp_correction) measures
    /// it on a part at a known place. Default [0, 0].
    pub grasp_correction_mm: [f64; 2],
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            home: WorldPose::new(0.0, 0.0, 200.0, 0.0),
            carry_z_mm: 200.0,
            grasp_depth_mm: 15.0,
            min_tool_z_mm: 3.0,
            grasp_correction_mm: [0.0, 0.0],
        }
    }
}

/// The square spiral the arm follows when no part is in view at home.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SearchConfig {
    /// Spacing of the search poses, mm (about half the field of view at the
    /// home height, so neighbouring views overlap). Default 60.
    pub step_mm: f64,
    /// Number of square rings around home (ring `r` has `8r` poses), at
    /// most [`MAX_SEARCH_RINGS`]. 0 disables the search. Default 2.
    pub rings: u32,
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self {
            step_mm: 60.0,
            rings: 2,
        }
    }
}

/// A drop-off place.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct BinConfig {
    /// Bin centre, world x, mm.
    pub x_mm: f64,
    /// Bin centre, world y, mm.
    pub y_mm: f64,
    /// Tool height at which the gripper releases the part, mm.
    pub release_z_mm: f64,
    /// Half extents of the bin's opening along world x and y, mm: a part
    /// let go with the tool over it falls in. Only the record uses it, to
    /// say where a part released during recovery went. Default
    /// [`DEFAULT_BIN_HALF_SIZE_MM`].
    #[cfg_attr(feature = "serde", serde(default = "default_bin_half_size"))]
    pub half_size_mm: [f64; 2],
}

/// The bins' default opening half extents, mm: the simulator's 120 × 100 mm
/// bins.
pub const DEFAULT_BIN_HALF_SIZE_MM: [f64; 2] = [60.0, 50.0];

#[cfg(feature = "serde")]
fn default_bin_half_size() -> [f64; 2] {
    DEFAULT_BIN_HALF_SIZE_MM
}

impl BinConfig {
    /// True when the world point `(x, y)` lies over the bin's opening.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        (x - self.x_mm).abs() <= self.half_size_mm[0]
            && (y - self.y_mm).abs() <= self.half_size_mm[1]
    }
}

/// The two bins of §8.3. Seen by an operator facing the robot — the side
/// camera's point of view, looking along world `+x` — right is world `−y`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct BinsConfig {
    /// Round parts go here (right). Default (0, −170 mm), release at 120 mm.
    pub accept: BinConfig,
    /// Everything else goes here (left). Default (0, +170 mm), release at 120 mm.
    pub reject: BinConfig,
}

impl Default for BinsConfig {
    fn default() -> Self {
        Self {
            accept: BinConfig {
                x_mm: 0.0,
                y_mm: -170.0,
                release_z_mm: 120.0,
                half_size_mm: DEFAULT_BIN_HALF_SIZE_MM,
            },
            reject: BinConfig {
                x_mm: 0.0,
                y_mm: 170.0,
                release_z_mm: 120.0,
                half_size_mm: DEFAULT_BIN_HALF_SIZE_MM,
            },
        }
    }
}

/// The roundness test of §8.3.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ClassifierConfig {
    /// A part is accepted as an intact cup when its compactness p²/(4πA)
    /// (Eq. 43, 1 for a circle) is at most this. Default 1.10: midway between
    /// the simulated marginal oval cup (1.01) and the dented cup (1.19).
    pub max_compactness: f64,
}

impl Default for ClassifierConfig {
    fn default() -> Self {
        Self {
            max_compactness: 1.10,
        }
    }
}

/// Retry limits.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RetryConfig {
    /// Grasp attempts per part: the best grasp, then the next best from a
    /// fresh image; `1..=`[`MAX_GRASP_ATTEMPTS`]. Default 2 (the issue:
    /// "retry once").
    pub grasp_attempts: u32,
    /// How many times a timed-out capture (a dropped frame) is retried before
    /// the cell reports a camera fault, at most [`MAX_CAPTURE_RETRIES`].
    /// Default 2.
    pub capture_retries: u32,
}

impl Default for RetryConfig {
    fn default() -> Self {
        Self {
            grasp_attempts: 2,
            capture_retries: 2,
        }
    }
}

/// Most search rings (4·20·21 = 1,680 poses): every count the cell loops
/// over is bounded, so a cycle always ends. The bounds are far above any
/// useful value and low enough that a cycle at the bound still ends in
/// minutes of simulated time.
pub const MAX_SEARCH_RINGS: u32 = 20;
/// Most recaptures of a lost target.
pub const MAX_LOST_RETRIES: usize = 10;
/// Most retries of a timed-out capture.
pub const MAX_CAPTURE_RETRIES: u32 = 10;
/// Most grasp attempts per part.
pub const MAX_GRASP_ATTEMPTS: u32 = 10;

fn at_most<T: PartialOrd + std::fmt::Display>(name: &str, value: T, max: T) -> Result<(), Error> {
    if value <= max {
        Ok(())
    } else {
        Err(Error::config(
            name,
            format!("must be at most {max}, got {value}"),
        ))
    }
}

fn positive(name: &str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            name,
            format!("must be positive and finite, got {value}"),
        ))
    }
}

fn finite(name: &str, value: f64) -> Result<(), Error> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::config(name, format!("must be finite, got {value}")))
    }
}

impl CellConfig {
    /// The default safe envelope: vgr-sim's arm workspace.
    pub fn default_envelope() -> Envelope {
        use std::f64::consts::PI;
        Envelope {
            min: WorldPose::new(-200.0, -220.0, 0.0, -PI),
            max: WorldPose::new(200.0, 220.0, 320.0, PI),
        }
    }

    /// Checks every parameter; the cell refuses to run on an invalid config.
    pub fn validate(&self) -> Result<(), Error> {
        self.eye_camera
            .validate()
            .map_err(|e| Error::config("eye_camera", e.to_string()))?;
        self.side_camera
            .validate()
            .map_err(|e| Error::config("side_camera", e.to_string()))?;
        let g = &self.gripper;
        positive("gripper.min_opening_mm", g.min_opening_mm)?;
        positive("gripper.max_opening_mm", g.max_opening_mm)?;
        positive("gripper.finger_width_mm", g.finger_width_mm)?;
        positive("gripper.finger_depth_mm", g.finger_depth_mm)?;
        positive("gripper.finger_length_mm", g.finger_length_mm)?;
        positive("gripper.body_width_mm", g.body_width_mm)?;
        finite("gripper.jaw_axis_rad", g.jaw_axis_rad)?;
        if !(g.clearance_mm.is_finite() && g.clearance_mm >= 0.0) {
            return Err(Error::config(
                "gripper.clearance_mm",
                format!("must be finite and non-negative, got {}", g.clearance_mm),
            ));
        }
        if !(g.approach_clearance_mm.is_finite() && g.approach_clearance_mm >= 0.0) {
            return Err(Error::config(
                "gripper.approach_clearance_mm",
                format!(
                    "must be finite and non-negative, got {}",
                    g.approach_clearance_mm
                ),
            ));
        }
        if g.min_opening_mm >= g.max_opening_mm - 2.0 * g.clearance_mm {
            return Err(Error::config(
                "gripper.min_opening_mm",
                format!(
                    "must be below max_opening_mm less twice the clearance ({} >= {} - 2·{})",
                    g.min_opening_mm, g.max_opening_mm, g.clearance_mm
                ),
            ));
        }
        self.envelope
            .validate()
            .map_err(|e| Error::config("envelope", e.to_string()))?;
        if !self
            .envelope
            .contains_envelope(&self.positioning.servo.envelope)
        {
            return Err(Error::config(
                "positioning.servo.envelope",
                format!(
                    "must lie inside the cell's envelope {:?}, got {:?}",
                    self.envelope, self.positioning.servo.envelope
                ),
            ));
        }
        let m = &self.motion;
        if !(m.home.is_finite() && self.envelope.contains(&m.home)) {
            return Err(Error::config(
                "motion.home",
                format!("must lie inside the envelope, got {:?}", m.home),
            ));
        }
        positive("motion.grasp_depth_mm", m.grasp_depth_mm)?;
        positive("motion.min_tool_z_mm", m.min_tool_z_mm)?;
        for v in m.grasp_correction_mm {
            if !(v.is_finite() && v.abs() <= 50.0) {
                return Err(Error::config(
                    "motion.grasp_correction_mm",
                    format!(
                        "must be finite and within ±50 mm, got {:?}",
                        m.grasp_correction_mm
                    ),
                ));
            }
        }
        for (name, z) in [
            ("motion.carry_z_mm", m.carry_z_mm),
            ("bins.accept.release_z_mm", self.bins.accept.release_z_mm),
            ("bins.reject.release_z_mm", self.bins.reject.release_z_mm),
        ] {
            if !(z.is_finite() && z >= m.min_tool_z_mm && z <= self.envelope.max.z) {
                return Err(Error::config(
                    name,
                    format!("must lie between motion.min_tool_z_mm and the envelope top, got {z}"),
                ));
            }
        }
        for (name, bin) in [
            ("bins.accept", self.bins.accept),
            ("bins.reject", self.bins.reject),
        ] {
            let pose = WorldPose::new(bin.x_mm, bin.y_mm, m.carry_z_mm, m.home.theta);
            if !(pose.is_finite() && self.envelope.contains(&pose)) {
                return Err(Error::config(
                    name,
                    format!(
                        "must lie inside the envelope, got ({}, {})",
                        bin.x_mm, bin.y_mm
                    ),
                ));
            }
        }
        positive("search.step_mm", self.search.step_mm)?;
        at_most("search.rings", self.search.rings, MAX_SEARCH_RINGS)?;
        at_most(
            "positioning.lost_retries",
            self.positioning.lost_retries,
            MAX_LOST_RETRIES,
        )?;
        at_most(
            "retries.capture_retries",
            self.retries.capture_retries,
            MAX_CAPTURE_RETRIES,
        )?;
        at_most(
            "retries.grasp_attempts",
            self.retries.grasp_attempts,
            MAX_GRASP_ATTEMPTS,
        )?;
        at_most("tray.max_cycles", self.tray.max_cycles, MAX_TRAY_CYCLES)?;
        at_most("tray.retries_per_part", self.tray.retries_per_part, 10)?;
        finite("tray.tallest_part_mm", self.tray.tallest_part_mm)?;
        positive("tray.shallowest_grasp_mm", self.tray.shallowest_grasp_mm)?;
        if !(self.tray.clearance_mm.is_finite() && (0.0..=20.0).contains(&self.tray.clearance_mm)) {
            return Err(Error::config(
                "tray.clearance_mm",
                format!("must be within 0..=20 mm, got {}", self.tray.clearance_mm),
            ));
        }
        for (name, bin) in [
            ("bins.accept.half_size_mm", self.bins.accept),
            ("bins.reject.half_size_mm", self.bins.reject),
        ] {
            positive(name, bin.half_size_mm[0])?;
            positive(name, bin.half_size_mm[1])?;
        }
        self.vision
            .target
            .validate()
            .map_err(|e| Error::config("vision.target", e.to_string()))?;
        self.vision
            .shell
            .validate()
            .map_err(|e| Error::config("vision.shell", e.to_string()))?;
        self.planner
            .validate()
            .map_err(|e| Error::config("planner", e.to_string()))?;
        positive("positioning.desired_w_px", self.positioning.desired_w_px)?;
        self.positioning
            .servo
            .validate()
            .map_err(|e| Error::config("positioning.servo", e.to_string()))?;
        if let Some(g) = &self.positioning.gains {
            g.validate()
                .map_err(|e| Error::config("positioning.gains", e.to_string()))?;
        }
        positive(
            "classifier.max_compactness",
            self.classifier.max_compactness,
        )?;
        if self.retries.grasp_attempts == 0 {
            return Err(Error::config(
                "retries.grasp_attempts",
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// Parses a TOML configuration; missing sections and fields take their
    /// defaults. The result is validated.
    #[cfg(feature = "serde")]
    pub fn from_toml_str(text: &str) -> Result<Self, Error> {
        let config: CellConfig = toml::from_str(text)?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and parses a TOML configuration file (see [`CellConfig::from_toml_str`]).
    #[cfg(feature = "serde")]
    pub fn from_toml_file(path: impl AsRef<std::path::Path>) -> Result<Self, Error> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// The configuration as TOML text.
    #[cfg(feature = "serde")]
    pub fn to_toml_string(&self) -> Result<String, Error> {
        toml::to_string_pretty(self).map_err(|e| Error::config("(serialize)", e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        CellConfig::default().validate().expect("defaults valid");
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = CellConfig::default();
        c.gripper.min_opening_mm = 100.0;
        let e = c.validate().expect_err("min above max");
        assert!(e.to_string().contains("gripper.min_opening_mm"), "{e}");

        let mut c = CellConfig::default();
        c.motion.home.x = 1e4;
        assert!(
            c.validate()
                .expect_err("home outside")
                .to_string()
                .contains("motion.home")
        );

        let mut c = CellConfig::default();
        c.envelope.max.z = f64::NAN;
        assert!(c.validate().is_err());

        let mut c = CellConfig::default();
        c.retries.grasp_attempts = 0;
        assert!(c.validate().is_err());
    }

    #[test]
    fn the_planner_gripper_covers_the_real_fingers_with_the_clearance() {
        let g = GripperConfig::default();
        let p = g.planner_gripper(2.0);
        // 90 mm opening less 2 × 3 mm, at 2 px/mm.
        assert_eq!(p.max_opening, 168.0);
        assert_eq!(p.min_opening, 10.0);
        // Modelled finger from (84/2) to (84/2 + 16) mm covers the real one
        // from 45 to 55 mm with 3 mm on each side.
        assert_eq!(p.finger_depth, 32.0);
        assert_eq!(p.finger_width, 40.0);
        let inner = p.max_opening / 2.0 / 2.0;
        let outer = inner + p.finger_depth / 2.0;
        assert!(inner <= g.max_opening_mm / 2.0 - 3.0 + 1e-12);
        assert!(outer >= g.max_opening_mm / 2.0 + g.finger_depth_mm + 3.0 - 1e-12);
    }

    #[test]
    fn envelope_bounds_are_inclusive_and_the_servo_box_must_fit_inside() {
        let e = CellConfig::default_envelope();
        assert!(e.contains(&WorldPose::new(200.0, -220.0, 0.0, 0.0)));
        assert!(!e.contains(&WorldPose::new(200.1, 0.0, 10.0, 0.0)));
        assert!(!e.contains(&WorldPose::new(0.0, 0.0, f64::NAN, 0.0)));
        let mut c = CellConfig::default();
        c.positioning.servo.envelope.max.z = 400.0;
        let err = c.validate().expect_err("servo box above the cell's");
        assert!(
            err.to_string().contains("positioning.servo.envelope"),
            "{err}"
        );
    }

    #[cfg(feature = "serde")]
    #[test]
    fn toml_round_trips_and_partial_files_take_defaults() {
        let c = CellConfig::default();
        let text = c.to_toml_string().expect("serializes");
        assert_eq!(CellConfig::from_toml_str(&text).expect("parses"), c);

        let partial = CellConfig::from_toml_str("[classifier]\nmax_compactness = 1.3\n")
            .expect("partial config");
        assert_eq!(partial.classifier.max_compactness, 1.3);
        assert_eq!(partial.gripper, GripperConfig::default());

        assert!(CellConfig::from_toml_str("[classifier]\nmax_compactnes = 1.3\n").is_err());
        assert!(CellConfig::from_toml_str("[gripper]\nmin_opening_mm = -1.0\n").is_err());
    }
}
