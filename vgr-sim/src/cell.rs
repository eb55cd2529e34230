//! The simulated cell and its four device handles.
//!
//! Every handle holds an `Arc<Mutex<World>>` to the same world, so a cell
//! loop can own all four at once (each `&mut`-able independently) while
//! they see one consistent scene: the arm's move changes what both cameras
//! see, a grasp moves the part with the tool. The [`SimCell`] keeps a handle
//! too, for scene control and ground truth.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use nalgebra::{Point3, Rotation3};
use vgr_hal::{Arm, Camera, ErrorType, Frame, GripOutcome, Gripper, Opening};
use vgr_kinematics::{PinholeCamera, SideCamera, WorldPose};

use crate::config::{Faults, SimConfig};
use crate::error::SimError;
use crate::grasp::GraspReport;
use crate::parts::Part;
use crate::render::{render_eye, render_side};
use crate::state::{PartId, PartLocation, PartPose, PartState};
use crate::world::{World, actual_pose, uniform};

type Shared = Arc<Mutex<World>>;

fn lock(world: &Shared) -> MutexGuard<'_, World> {
    // A panic while holding the lock cannot leave the world half-updated in
    // a way later calls would misread (every update is a plain assignment),
    // so recover the guard rather than propagate the poison.
    world.lock().unwrap_or_else(|e| e.into_inner())
}

/// The simulated clock as a `Duration`. The clock only ever adds finite,
/// non-negative step times, but huge ones (a valid `1e300` s per frame) can
/// exceed what a `Duration` holds or sum to infinity: saturate rather than
/// let `Duration::from_secs_f64` panic.
fn clock(seconds: f64) -> Duration {
    Duration::try_from_secs_f64(seconds).unwrap_or(Duration::MAX)
}

/// A simulated vision-guided robot cell: table, parts, bins, an eye-in-hand
/// camera, a side camera, a 4-DOF arm and a parallel-jaw gripper.
///
/// Cloning a `SimCell` (or a device handle) gives another handle to the
/// *same* world, not an independent copy: build a second cell from the same
/// configuration and seed to replay a run.
///
/// ```
/// use vgr_hal::{Arm, Camera, Gripper, WorldPose};
/// use vgr_sim::{LibraryPart, PartPose, SimCell, SimConfig};
///
/// let cell = SimCell::new(SimConfig::default(), 7)?;
/// let cup = cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(10.0, -5.0, 0.0))?;
/// let (mut eye, mut side) = (cell.eye_camera(), cell.side_camera());
/// let (mut arm, mut gripper) = (cell.arm(), cell.gripper());
///
/// let frame = eye.capture()?;
/// assert_eq!((frame.image.width(), frame.image.height()), (640, 480));
/// let _side_frame = side.capture()?;
///
/// // Go down onto the cup (the ground truth says where it is) and grasp it.
/// let truth = cell.part(cup).expect("placed").pose;
/// arm.move_to(WorldPose::new(truth.x, truth.y, 30.0, 0.0))?;
/// assert!(gripper.close()?.is_holding());
/// assert_eq!(cell.held_part().map(|s| s.id), Some(cup));
/// # Ok::<(), vgr_sim::SimError>(())
/// ```
#[derive(Debug, Clone)]
pub struct SimCell {
    world: Shared,
}

impl SimCell {
    /// A cell from a configuration and a seed. The same configuration,
    /// seed and sequence of calls give the same frames, bit for bit.
    pub fn new(config: SimConfig, seed: u64) -> Result<SimCell, SimError> {
        Ok(SimCell {
            world: Arc::new(Mutex::new(World::new(config, seed)?)),
        })
    }

    fn lock(&self) -> MutexGuard<'_, World> {
        lock(&self.world)
    }

    /// The eye-in-hand camera.
    pub fn eye_camera(&self) -> SimCamera {
        SimCamera {
            world: self.world.clone(),
            which: Which::Eye,
        }
    }

    /// The fixed side camera.
    pub fn side_camera(&self) -> SimCamera {
        SimCamera {
            world: self.world.clone(),
            which: Which::Side,
        }
    }

    /// The arm.
    pub fn arm(&self) -> SimArm {
        SimArm {
            world: self.world.clone(),
        }
    }

    /// The gripper.
    pub fn gripper(&self) -> SimGripper {
        SimGripper {
            world: self.world.clone(),
        }
    }

    // ---- scene control -------------------------------------------------

    /// Puts `part` on the table at `pose` (its centroid). Errors:
    /// [`SimError::NotFinite`] for a NaN pose, [`SimError::OffTable`] when
    /// the outline leaves the table or overlaps a bin.
    pub fn place_part(&self, part: Part, pose: PartPose) -> Result<PartId, SimError> {
        self.lock().place(part, pose)
    }

    /// Moves a part that is on the table to `pose`.
    pub fn move_part(&self, id: PartId, pose: PartPose) -> Result<(), SimError> {
        let mut w = self.lock();
        let part = w.state_mut(id)?.part.clone();
        if w.state_mut(id)?.location != PartLocation::Table {
            return Err(SimError::UnknownPart(id.0));
        }
        w.check_on_table(&part, &pose)?;
        w.state_mut(id)?.pose = pose;
        Ok(())
    }

    /// Takes a part out of the scene (wherever it is); it is then
    /// [`PartLocation::Gone`].
    pub fn remove_part(&self, id: PartId) -> Result<(), SimError> {
        let mut w = self.lock();
        if w.grip.map(|(g, _)| g) == Some(id) {
            w.grip = None;
        }
        w.state_mut(id)?.location = PartLocation::Gone;
        Ok(())
    }

    /// Forgets every part: table, gripper and bins are empty afterwards.
    pub fn clear_parts(&self) {
        let mut w = self.lock();
        w.parts.clear();
        w.grip = None;
    }

    /// Replaces the fault knobs (capture and move counters keep counting).
    pub fn set_faults(&self, faults: Faults) -> Result<(), SimError> {
        let mut w = self.lock();
        let mut cfg = w.cfg.clone();
        cfg.faults = faults;
        cfg.validate()?;
        w.cfg = cfg;
        w.vanished = false;
        Ok(())
    }

    // ---- ground truth --------------------------------------------------

    /// The configuration the cell runs with (true camera parameters included).
    pub fn config(&self) -> SimConfig {
        self.lock().cfg.clone()
    }

    /// Ground truth about one part.
    pub fn part(&self, id: PartId) -> Option<PartState> {
        self.lock().parts.iter().find(|s| s.id == id).cloned()
    }

    /// Every part ever placed, with where it is now, in placement order.
    pub fn parts(&self) -> Vec<PartState> {
        self.lock().parts.clone()
    }

    /// The parts lying on the table.
    pub fn parts_on_table(&self) -> Vec<PartState> {
        self.where_(|l| *l == PartLocation::Table)
    }

    /// The part in the gripper, if any.
    pub fn held_part(&self) -> Option<PartState> {
        self.where_(|l| *l == PartLocation::Held).into_iter().next()
    }

    /// The bins (openings in the table).
    pub fn bins(&self) -> Vec<crate::config::Bin> {
        self.lock().cfg.bins.clone()
    }

    /// The parts that fell into the bin called `name`.
    pub fn bin_contents(&self, name: &str) -> Vec<PartState> {
        self.where_(|l| matches!(l, PartLocation::Bin(b) if b == name))
    }

    fn where_(&self, f: impl Fn(&PartLocation) -> bool) -> Vec<PartState> {
        self.lock()
            .parts
            .iter()
            .filter(|s| f(&s.location))
            .cloned()
            .collect()
    }

    /// Where the tool really is (what the encoders do not know).
    pub fn true_arm_pose(&self) -> WorldPose {
        self.lock().arm.truth
    }

    /// What the arm's encoders report (the last commanded pose).
    pub fn encoder_pose(&self) -> WorldPose {
        self.lock().arm.commanded
    }

    /// The eye-in-hand camera's true parameters.
    pub fn true_eye_camera(&self) -> PinholeCamera {
        self.lock().cfg.eye.camera
    }

    /// The side camera's true parameters.
    pub fn true_side_camera(&self) -> SideCamera {
        self.lock().cfg.side.camera
    }

    /// The eye-in-hand camera's true optical centre and camera-to-world
    /// rotation now.
    pub fn true_eye_camera_pose(&self) -> (Point3<f64>, Rotation3<f64>) {
        let w = self.lock();
        let cam = &w.cfg.eye.camera;
        (
            cam.position_in_world(&w.arm.truth),
            cam.rotation_to_world(&w.arm.truth),
        )
    }

    /// The current jaw separation, mm.
    pub fn gripper_opening(&self) -> f64 {
        self.lock().opening
    }

    /// The record of the last `close()`.
    pub fn last_grasp(&self) -> Option<GraspReport> {
        self.lock().last_grasp
    }

    /// Simulated time since the cell started (saturating at
    /// `Duration::MAX` for absurdly long step times).
    pub fn time(&self) -> Duration {
        clock(self.lock().time)
    }

    /// `move_to` calls so far.
    pub fn moves(&self) -> u64 {
        self.lock().arm.moves
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    Eye,
    Side,
}

/// A simulated camera (eye-in-hand or side): a [`vgr_hal::Camera`].
#[derive(Debug, Clone)]
pub struct SimCamera {
    world: Shared,
    which: Which,
}

impl ErrorType for SimCamera {
    type Error = SimError;
}

impl Camera for SimCamera {
    fn capture(&mut self) -> Result<Frame, SimError> {
        let mut guard = lock(&self.world);
        let w = &mut *guard;
        let (frame_time, faults, name) = match self.which {
            Which::Eye => (w.cfg.eye.frame_time_s, &w.cfg.faults.eye, "eye"),
            Which::Side => (w.cfg.side.frame_time_s, &w.cfg.faults.side, "side"),
        };
        let stream = match self.which {
            Which::Eye => &mut w.eye,
            Which::Side => &mut w.side,
        };
        stream.captures += 1;
        let sequence = stream.captures;
        w.time += frame_time;
        // Fault draws come from their own stream, two per capture, so noise
        // and faults never shift each other.
        let drop_draw = uniform(&mut stream.faults);
        let burst_draw = uniform(&mut stream.faults);
        if faults.dropped.contains(&sequence) || drop_draw < faults.drop_probability {
            return Err(SimError::Timeout {
                camera: name,
                sequence,
            });
        }
        let burst =
            faults.noise_bursts.contains(&sequence) || burst_draw < faults.burst_probability;
        let burst_sigma = if burst { faults.burst_sigma } else { 0.0 };
        let image = match self.which {
            Which::Eye => {
                if let Some(n) = w.cfg.faults.vanish_at_eye_capture
                    && sequence >= n
                    && !w.vanished
                {
                    w.vanished = true;
                    for s in w.parts.iter_mut() {
                        if s.location == PartLocation::Table {
                            s.location = PartLocation::Gone;
                        }
                    }
                }
                let sigma = w.cfg.eye.noise_sigma.hypot(burst_sigma);
                let occlusion = w
                    .cfg
                    .faults
                    .occlusion
                    .as_ref()
                    .filter(|o| sequence >= o.from_capture);
                render_eye(
                    &mut w.eye.scratch,
                    &w.cfg,
                    &w.parts,
                    &w.arm.truth,
                    sigma,
                    occlusion,
                    &mut w.eye.noise,
                )
            }
            Which::Side => {
                let sigma = w.cfg.side.noise_sigma.hypot(burst_sigma);
                render_side(
                    &mut w.side.scratch,
                    &w.cfg,
                    &w.parts,
                    &w.arm.truth,
                    w.opening,
                    sigma,
                    &mut w.side.noise,
                )
            }
        };
        Ok(Frame {
            image,
            sequence,
            timestamp: Some(clock(w.time)),
        })
    }
}

/// The simulated 4-DOF arm: a [`vgr_hal::Arm`].
///
/// `move_to` checks the workspace (refusing with
/// [`SimError::OutOfWorkspace`] and not moving), then goes to
/// `scale · target + offset + noise` (seeded); [`Arm::pose`] reports the
/// encoder pose, the commanded target. Each move advances the clock by
/// `move_time_s`.
#[derive(Debug, Clone)]
pub struct SimArm {
    world: Shared,
}

impl ErrorType for SimArm {
    type Error = SimError;
}

impl Arm for SimArm {
    fn pose(&mut self) -> Result<WorldPose, SimError> {
        Ok(lock(&self.world).arm.commanded)
    }

    fn move_to(&mut self, target: WorldPose) -> Result<(), SimError> {
        let mut guard = lock(&self.world);
        let w = &mut *guard;
        w.arm.moves += 1;
        let n = w.arm.moves;
        w.cfg.arm.workspace.check(&target)?;
        if w.cfg.faults.arm_fault_at_move == Some(n) {
            return Err(SimError::Fault {
                device: "arm",
                reason: format!("controller fault on move {n}"),
            });
        }
        let truth = actual_pose(&w.cfg, &target, &mut w.arm.rng, true);
        w.arm.commanded = target;
        w.arm.truth = truth;
        w.time += w.cfg.arm.move_time_s;
        w.sync_held();
        if let Some(nudge) = w.cfg.faults.nudge
            && nudge.at_move == n
        {
            w.nudge_table_parts(nudge.dx, nudge.dy, nudge.dtheta);
        }
        Ok(())
    }
}

/// The simulated parallel-jaw gripper: a [`vgr_hal::Gripper`]. See
/// [`crate::grasp`] for how `close()` decides.
#[derive(Debug, Clone)]
pub struct SimGripper {
    world: Shared,
}

impl ErrorType for SimGripper {
    type Error = SimError;
}

impl Gripper for SimGripper {
    fn open(&mut self) -> Result<(), SimError> {
        let mut w = lock(&self.world);
        w.time += w.cfg.gripper.actuation_time_s;
        w.open_jaws();
        Ok(())
    }

    fn close(&mut self) -> Result<GripOutcome, SimError> {
        let mut w = lock(&self.world);
        w.time += w.cfg.gripper.actuation_time_s;
        let report = w.close_jaws();
        w.last_grasp = Some(report);
        Ok(report.outcome)
    }

    /// The simulated jaws pre-shape to any width in
    /// `gripper.min_opening..=max_opening`.
    fn open_to(&mut self, width_mm: f64) -> Result<Opening, SimError> {
        if !width_mm.is_finite() {
            return Err(SimError::NotFinite {
                name: "gripper opening",
                value: width_mm,
            });
        }
        let mut w = lock(&self.world);
        w.time += w.cfg.gripper.actuation_time_s;
        let width_mm = w.open_jaws_to(width_mm);
        Ok(Opening::Width { width_mm })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SimConfig;

    #[test]
    fn a_poisoned_world_still_serves_every_device() {
        let cell = SimCell::new(SimConfig::ideal(), 1).unwrap();
        let world = cell.world.clone();
        let panicked = std::thread::spawn(move || {
            let _guard = world.lock().unwrap();
            panic!("a panic while the world is locked");
        })
        .join();
        assert!(panicked.is_err() && cell.world.is_poisoned());
        let target = WorldPose::new(10.0, 0.0, 150.0, 0.0);
        cell.arm().move_to(target).unwrap();
        assert_eq!(cell.arm().pose().unwrap(), target);
        assert_eq!(cell.eye_camera().capture().unwrap().sequence, 1);
        assert_eq!(cell.side_camera().capture().unwrap().sequence, 1);
        assert_eq!(cell.gripper().close().unwrap(), GripOutcome::Empty);
        assert!(cell.time() > Duration::ZERO);
    }
}
