//! Everything that parameterises the simulated cell, with documented defaults.

use vgr_kinematics::{CameraMount, PinholeCamera, SideCamera, WorldOffset, WorldPose};

use crate::error::{SimError, ensure_finite};

/// The table: a rectangle centred on the world origin, top at `z = 0`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct TableConfig {
    /// Half extent along world x, mm.
    pub half_x: f64,
    /// Half extent along world y, mm.
    pub half_y: f64,
    /// Gray level of the table top under the nominal lighting (eye camera).
    pub gray: u8,
    /// Lighting gradient: relative brightness change per mm along world x
    /// and y (the light is fixed in the world, so the gradient moves across
    /// the image as the camera moves). Brightness is `1 + gx·x + gy·y`.
    pub gradient: [f64; 2],
}

impl Default for TableConfig {
    /// 500 × 500 mm, gray 70, brightness falling 8 % per 100 mm along +x
    /// and rising 5 % per 100 mm along +y.
    fn default() -> Self {
        Self {
            half_x: 250.0,
            half_y: 250.0,
            gray: 70,
            gradient: [-0.0008, 0.0005],
        }
    }
}

/// A sorting bin: a rectangular opening in the table. A part released over
/// it falls in and leaves the scene (neither camera sees it any more).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Bin {
    /// Name (`"accept"`, `"reject"`).
    pub name: String,
    /// Centre on the table, mm.
    pub center: [f64; 2],
    /// Half extents along x and y, mm.
    pub half_size: [f64; 2],
}

impl Bin {
    /// True when the table point `(x, y)` lies over the bin.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        (x - self.center[0]).abs() <= self.half_size[0]
            && (y - self.center[1]).abs() <= self.half_size[1]
    }
}

/// The eye-in-hand camera.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct EyeCameraConfig {
    /// The camera's TRUE parameters (what renders). A controller should use
    /// its own nominal model (e.g. `PinholeCamera::default()`).
    pub camera: PinholeCamera,
    /// Sensor noise standard deviation, gray levels.
    pub noise_sigma: f64,
    /// Brightness of a part's side walls relative to its top face.
    pub wall_shade: f64,
    /// Simulated time per captured frame, s.
    pub frame_time_s: f64,
}

impl EyeCameraConfig {
    /// The default true camera: the nominal [`PinholeCamera::default`]
    /// perturbed as a real mount would be: focal length +1.5 %, principal
    /// point off by (+3.2, −2.1) px, mount offset off by (+1.5, −1.2, +0.8) mm,
    /// 2° misalignment about the optical axis and small tilts.
    pub fn perturbed_camera() -> PinholeCamera {
        let nominal = PinholeCamera::default();
        PinholeCamera {
            focal_px: nominal.focal_px * 1.015,
            cx: nominal.cx + 3.2,
            cy: nominal.cy - 2.1,
            mount: CameraMount {
                offset: [
                    nominal.mount.offset[0] + 1.5,
                    nominal.mount.offset[1] - 1.2,
                    nominal.mount.offset[2] + 0.8,
                ],
                yaw: 2f64.to_radians(),
                pitch: 0.004,
                roll: -0.003,
            },
            ..nominal
        }
    }
}

impl Default for EyeCameraConfig {
    /// [`EyeCameraConfig::perturbed_camera`], noise σ = 2 gray levels, walls
    /// at 80 % of the top's brightness, 1/30 s per frame.
    fn default() -> Self {
        Self {
            camera: Self::perturbed_camera(),
            noise_sigma: 2.0,
            wall_shade: 0.8,
            frame_time_s: 1.0 / 30.0,
        }
    }
}

/// The fixed side camera (bright objects on a dark background).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct SideCameraConfig {
    /// The camera's true parameters.
    pub camera: SideCamera,
    /// Sensor noise standard deviation, gray levels.
    pub noise_sigma: f64,
    /// Background gray level.
    pub background: u8,
    /// Gray level of the table top (as dark as the background, or nearly).
    pub table_gray: u8,
    /// Gray level of the gripper (bright).
    pub gripper_gray: u8,
    /// Gray level floor for parts: a part renders at `max(part.gray, this)`
    /// so it stays a bright silhouette.
    pub min_part_gray: u8,
    /// Simulated time per captured frame, s.
    pub frame_time_s: f64,
}

impl Default for SideCameraConfig {
    /// [`SideCamera::default`], σ = 2, background 16, table 24, gripper 235,
    /// parts at least 180, 1/30 s per frame.
    fn default() -> Self {
        Self {
            camera: SideCamera::default(),
            noise_sigma: 2.0,
            background: 16,
            table_gray: 24,
            gripper_gray: 235,
            min_part_gray: 180,
            frame_time_s: 1.0 / 30.0,
        }
    }
}

/// An axis-aligned range of arm poses.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct ArmWorkspace {
    /// Lower bounds (x, y, z mm; theta rad).
    pub min: WorldPose,
    /// Upper bounds.
    pub max: WorldPose,
}

impl Default for ArmWorkspace {
    /// x ∈ [−200, 200], y ∈ [−220, 220], z ∈ [0, 320] mm (fingertips never
    /// below the table), θ ∈ [−π, π].
    fn default() -> Self {
        use std::f64::consts::PI;
        Self {
            min: WorldPose::new(-200.0, -220.0, 0.0, -PI),
            max: WorldPose::new(200.0, 220.0, 320.0, PI),
        }
    }
}

impl ArmWorkspace {
    /// `Ok` when `p` lies inside; else [`SimError::NotFinite`] if any
    /// coordinate is NaN or infinite, or [`SimError::OutOfWorkspace`] naming
    /// the first axis outside its range.
    pub fn check(&self, p: &WorldPose) -> Result<(), SimError> {
        let axes = [
            ("x", p.x, self.min.x, self.max.x),
            ("y", p.y, self.min.y, self.max.y),
            ("z", p.z, self.min.z, self.max.z),
            ("theta", p.theta, self.min.theta, self.max.theta),
        ];
        for (axis, value, _, _) in axes {
            ensure_finite(axis, value)?;
        }
        for (axis, value, min, max) in axes {
            if value < min || value > max {
                return Err(SimError::OutOfWorkspace {
                    axis,
                    value,
                    min,
                    max,
                });
            }
        }
        Ok(())
    }

    /// True when `p` lies inside.
    pub fn contains(&self, p: &WorldPose) -> bool {
        self.check(p).is_ok()
    }
}

/// The 4-DOF Cartesian arm.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct ArmConfig {
    /// Reachable poses.
    pub workspace: ArmWorkspace,
    /// Where the arm starts (commanded pose).
    pub home: WorldPose,
    /// Systematic scale error per axis (x, y, z): true = scale · commanded + offset.
    pub scale: [f64; 3],
    /// Systematic offset (x, y, z mm; theta rad).
    pub offset: WorldOffset,
    /// Random positioning noise per move, σ in mm (x, y, z).
    pub noise_mm: f64,
    /// Random rotation noise per move, σ in rad.
    pub noise_rad: f64,
    /// Simulated time per move, s.
    pub move_time_s: f64,
}

impl Default for ArmConfig {
    /// Home (0, 0, 200, 0); scale (1.008, 0.994, 1.004); offset
    /// (0.8, −0.5, 0.3 mm, 0.004 rad); noise σ 0.15 mm and 0.001 rad; 0.6 s
    /// per move, so one look-and-move iteration (two frames and a move) takes
    /// about 0.67 s (the thesis' 1.5 Hz).
    fn default() -> Self {
        Self {
            workspace: ArmWorkspace::default(),
            home: WorldPose::new(0.0, 0.0, 200.0, 0.0),
            scale: [1.008, 0.994, 1.004],
            offset: WorldOffset::new(0.8, -0.5, 0.3, 0.004),
            noise_mm: 0.15,
            noise_rad: 0.001,
            move_time_s: 0.6,
        }
    }
}

/// The parallel-jaw gripper, mm. The grasp axis is the tool's x axis: at
/// θ = 0 the jaws close along world x.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct JawConfig {
    /// Smallest jaw separation (fully closed), mm.
    pub min_opening: f64,
    /// Largest jaw separation (fully open), mm.
    pub max_opening: f64,
    /// Finger size across the grasp axis, mm.
    pub finger_width: f64,
    /// Finger thickness along the grasp axis, mm.
    pub finger_depth: f64,
    /// Finger length (fingertips to the gripper body), mm.
    pub finger_length: f64,
    /// Width of the gripper body across the grasp axis, mm.
    pub body_width: f64,
    /// Height of the gripper body above the fingers (tall: it leaves the
    /// side camera's image at the top), mm.
    pub body_height: f64,
    /// Coulomb friction coefficient μ between fingers and parts.
    pub friction: f64,
    /// Minimum vertical engagement of the fingers with a part's side, mm.
    pub min_engagement: f64,
    /// Simulated time per open or close, s.
    pub actuation_time_s: f64,
}

impl Default for JawConfig {
    /// Opening 5–90 mm, fingers 14 wide, 10 deep, 45 long, body 70 wide and
    /// 600 tall, μ = 0.5, 1 mm engagement, 0.3 s per action.
    fn default() -> Self {
        Self {
            min_opening: 5.0,
            max_opening: 90.0,
            finger_width: 14.0,
            finger_depth: 10.0,
            finger_length: 45.0,
            body_width: 70.0,
            body_height: 600.0,
            friction: 0.5,
            min_engagement: 1.0,
            actuation_time_s: 0.3,
        }
    }
}

/// Fault injection for one camera. Capture indices count every `capture`
/// call from 1 and equal the sequence number the frame gets (or would have
/// got, for a dropped one).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct CameraFaults {
    /// Captures that time out.
    pub dropped: Vec<u64>,
    /// Probability that any capture times out (seeded).
    pub drop_probability: f64,
    /// Captures with a noise burst.
    pub noise_bursts: Vec<u64>,
    /// Probability that any capture has a noise burst (seeded).
    pub burst_probability: f64,
    /// Noise σ during a burst, gray levels (added to the normal noise).
    pub burst_sigma: f64,
}

/// A rectangle drawn over the eye-in-hand image (something between the
/// camera and the part), from a capture on.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Occlusion {
    /// First eye capture index it appears in.
    pub from_capture: u64,
    /// Pixel rectangle `[u0, v0, u1, v1]`.
    pub rect: [f64; 4],
    /// Its gray level.
    pub gray: u8,
}

/// The table part(s) pushed during the approach.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Nudge {
    /// After which move (counting `move_to` calls from 1, refused ones
    /// included).
    pub at_move: u64,
    /// Displacement, mm.
    pub dx: f64,
    /// Displacement, mm.
    pub dy: f64,
    /// Rotation, rad.
    pub dtheta: f64,
}

/// Every fault knob. The default injects nothing.
///
/// ```
/// use vgr_hal::{Arm, Camera, Error as _, ErrorKind, WorldPose};
/// use vgr_sim::{CameraFaults, Faults, SimCell, SimConfig};
///
/// let mut config = SimConfig::default();
/// config.faults = Faults {
///     eye: CameraFaults { dropped: vec![2], ..Default::default() },
///     arm_fault_at_move: Some(1),
///     ..Default::default()
/// };
/// let cell = SimCell::new(config, 3)?;
/// let mut eye = cell.eye_camera();
/// assert_eq!(eye.capture()?.sequence, 1);
/// assert_eq!(eye.capture().unwrap_err().kind(), ErrorKind::Timeout);
/// assert_eq!(eye.capture()?.sequence, 3);
/// let fault = cell.arm().move_to(WorldPose::new(0.0, 0.0, 150.0, 0.0)).unwrap_err();
/// assert_eq!(fault.kind(), ErrorKind::Fault);
/// # Ok::<(), vgr_sim::SimError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct Faults {
    /// Eye-in-hand camera faults.
    pub eye: CameraFaults,
    /// Side camera faults.
    pub side: CameraFaults,
    /// At this eye capture (or the first delivered one after it, if it is
    /// dropped) every part then on the table is gone; parts placed later
    /// stay visible.
    pub vanish_at_eye_capture: Option<u64>,
    /// An occluder in the eye-in-hand view.
    pub occlusion: Option<Occlusion>,
    /// This `move_to` call (counting from 1, refused ones included) fails
    /// with a `Fault` and the arm does not move; later moves work again. A
    /// target outside the workspace is refused with `OutOfWorkspace` first,
    /// and then no fault fires.
    pub arm_fault_at_move: Option<u64>,
    /// Push the part(s) on the table after a given move (only if that move
    /// succeeds).
    pub nudge: Option<Nudge>,
}

/// Largest image side either simulated camera renders, px: a frame's
/// buffers are allocated per pixel, so `u32::MAX`-sized images would fail to
/// allocate (a panic) instead of being refused.
pub const MAX_IMAGE_SIDE: u32 = 8192;

/// The whole simulated cell.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct SimConfig {
    /// The table and its lighting.
    pub table: TableConfig,
    /// The sorting bins.
    pub bins: Vec<Bin>,
    /// The eye-in-hand camera.
    pub eye: EyeCameraConfig,
    /// The side camera.
    pub side: SideCameraConfig,
    /// The arm.
    pub arm: ArmConfig,
    /// The gripper.
    pub gripper: JawConfig,
    /// Fault injection.
    pub faults: Faults,
}

impl Default for SimConfig {
    /// Every part's default; bins `"accept"` at (0, −170) (to the right of
    /// the robot, facing it from the side camera) and `"reject"` at (0, 170),
    /// each 120 × 100 mm.
    fn default() -> Self {
        Self {
            table: TableConfig::default(),
            bins: vec![
                Bin {
                    name: "accept".into(),
                    center: [0.0, -170.0],
                    half_size: [60.0, 50.0],
                },
                Bin {
                    name: "reject".into(),
                    center: [0.0, 170.0],
                    half_size: [60.0, 50.0],
                },
            ],
            eye: EyeCameraConfig::default(),
            side: SideCameraConfig::default(),
            arm: ArmConfig::default(),
            gripper: JawConfig::default(),
            faults: Faults::default(),
        }
    }
}

impl SimConfig {
    /// An ideal cell for tests: the nominal (unperturbed) eye camera, no
    /// sensor noise, no lighting gradient, an arm that goes exactly where it
    /// is told. Everything else as the default.
    pub fn ideal() -> SimConfig {
        let mut c = SimConfig::default();
        c.eye.camera = PinholeCamera::default();
        c.eye.noise_sigma = 0.0;
        c.side.noise_sigma = 0.0;
        c.table.gradient = [0.0, 0.0];
        c.arm.scale = [1.0; 3];
        c.arm.offset = WorldOffset::default();
        c.arm.noise_mm = 0.0;
        c.arm.noise_rad = 0.0;
        c
    }

    /// Checks every parameter; the cell refuses to start on an invalid one
    /// (camera images are at most [`MAX_IMAGE_SIDE`] pixels per side).
    pub fn validate(&self) -> Result<(), SimError> {
        let bad =
            |name: &'static str, reason: String| Err(SimError::InvalidConfig { name, reason });
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bad(name, format!("must be finite and positive, got {v}"))
            }
        };
        let non_negative = |name: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bad(name, format!("must be finite and ≥ 0, got {v}"))
            }
        };
        let probability = |name: &'static str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                bad(name, format!("must be a probability in [0, 1], got {v}"))
            }
        };
        positive("table.half_x", self.table.half_x)?;
        positive("table.half_y", self.table.half_y)?;
        for g in self.table.gradient {
            ensure_finite("table.gradient", g)?;
        }
        for b in &self.bins {
            ensure_finite("bin.center", b.center[0])?;
            ensure_finite("bin.center", b.center[1])?;
            positive("bin.half_size", b.half_size[0])?;
            positive("bin.half_size", b.half_size[1])?;
        }
        self.eye.camera.validate()?;
        let size = |name: &'static str, w: u32, h: u32| {
            if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
                bad(
                    name,
                    format!("{w}×{h} exceeds the simulator's {MAX_IMAGE_SIDE} px per side"),
                )
            } else {
                Ok(())
            }
        };
        size(
            "eye.camera size",
            self.eye.camera.width,
            self.eye.camera.height,
        )?;
        non_negative("eye.noise_sigma", self.eye.noise_sigma)?;
        non_negative("eye.wall_shade", self.eye.wall_shade)?;
        non_negative("eye.frame_time_s", self.eye.frame_time_s)?;
        let s = &self.side.camera;
        positive("side.camera.focal_px", s.focal_px)?;
        for (name, v) in [
            ("side.camera.cx", s.cx),
            ("side.camera.cy", s.cy),
            ("side.camera.position", s.position[0]),
            ("side.camera.position", s.position[1]),
            ("side.camera.position", s.position[2]),
        ] {
            ensure_finite(name, v)?;
        }
        if s.width == 0 || s.height == 0 {
            return bad("side.camera size", "must be non-zero".into());
        }
        size("side.camera size", s.width, s.height)?;
        if s.position[0] >= -self.table.half_x {
            return bad(
                "side.camera.position",
                "must lie in front of the table (x < −table.half_x)".into(),
            );
        }
        non_negative("side.noise_sigma", self.side.noise_sigma)?;
        non_negative("side.frame_time_s", self.side.frame_time_s)?;
        let a = &self.arm;
        if !a.workspace.min.is_finite() || !a.workspace.max.is_finite() {
            return bad("arm.workspace", "bounds must be finite".into());
        }
        for (axis, lo, hi) in [
            ("x", a.workspace.min.x, a.workspace.max.x),
            ("y", a.workspace.min.y, a.workspace.max.y),
            ("z", a.workspace.min.z, a.workspace.max.z),
            ("theta", a.workspace.min.theta, a.workspace.max.theta),
        ] {
            if lo > hi {
                return bad("arm.workspace", format!("{axis}: min {lo} > max {hi}"));
            }
        }
        if a.workspace.min.z < 0.0 {
            return bad("arm.workspace", "z must not go below the table (0)".into());
        }
        a.workspace
            .check(&a.home)
            .map_err(|e| SimError::InvalidConfig {
                name: "arm.home",
                reason: e.to_string(),
            })?;
        for v in a.scale {
            positive("arm.scale", v)?;
        }
        if !a.offset.is_finite() {
            return bad("arm.offset", "must be finite".into());
        }
        non_negative("arm.noise_mm", a.noise_mm)?;
        non_negative("arm.noise_rad", a.noise_rad)?;
        non_negative("arm.move_time_s", a.move_time_s)?;
        let g = &self.gripper;
        positive("gripper.min_opening", g.min_opening)?;
        positive("gripper.max_opening", g.max_opening)?;
        if g.min_opening >= g.max_opening {
            return bad("gripper.opening", "min must be below max".into());
        }
        positive("gripper.finger_width", g.finger_width)?;
        positive("gripper.finger_depth", g.finger_depth)?;
        positive("gripper.finger_length", g.finger_length)?;
        positive("gripper.body_width", g.body_width)?;
        positive("gripper.body_height", g.body_height)?;
        non_negative("gripper.friction", g.friction)?;
        non_negative("gripper.min_engagement", g.min_engagement)?;
        non_negative("gripper.actuation_time_s", g.actuation_time_s)?;
        for (name, f) in [
            ("faults.eye", &self.faults.eye),
            ("faults.side", &self.faults.side),
        ] {
            probability(name, f.drop_probability)?;
            probability(name, f.burst_probability)?;
            non_negative(name, f.burst_sigma)?;
        }
        if let Some(o) = &self.faults.occlusion
            && o.rect.iter().any(|v| !v.is_finite())
        {
            return bad("faults.occlusion", "rectangle must be finite".into());
        }
        if let Some(n) = &self.faults.nudge {
            for v in [n.dx, n.dy, n.dtheta] {
                ensure_finite("faults.nudge", v)?;
            }
        }
        Ok(())
    }
}
