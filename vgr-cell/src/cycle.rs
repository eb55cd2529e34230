//! The cycle of §8.3 as a state machine over the vgr-hal devices:
//! start → find (search) → position → observe and plan → grasp (retry once)
//! → place; and, whatever happened, make safe.
//!
//! Each step returns `Result<_, CycleOutcome>`: an `Err` is the typed end of the
//! cycle, and [`Cycle::make_safe`] runs after every cycle, so a run always
//! ends with the gripper open and the arm at home inside the envelope (when
//! the arm still answers).

use std::sync::Arc;

use vgr_hal::{Arm, Camera, Error as _, ErrorKind, Frame, GripOutcome, Gripper, Opening};
use vgr_kinematics::WorldPose;
use vgr_servo::RunTrace;

use crate::calibration::Calibration;
use crate::classify::{Grade, classify};
use crate::config::CellConfig;
use crate::devices::{Devices, capture_retrying};
use crate::error::{Device, Error};
use crate::geometry::{GraspPose, grasp_pose, nearest_equivalent};
use crate::observer::{CycleObserver, FrameKind};
use crate::perception::{self, Look, Planned};
use crate::position::position;
use crate::positioning::{FrameView, RunObserver};
use crate::record::{
    CycleOutcome, Event, GraspAttempt, GripResult, NoGraspCause, PartFate, PartRecord, SafeState,
    Stage, Station,
};
use crate::search::search_poses;
use crate::tray_state::TrayCycle;

/// Two grasps closer than this (world mm, both contacts' centre) are the same
/// grasp for the retry.
const SAME_GRASP_MM: f64 = 4.0;
/// … when their axes are also within this, rad.
const SAME_GRASP_RAD: f64 = 0.2;
/// How much wider than asked pre-shaped jaws may open, mm: the planner's
/// margin (`gripper.clearance_mm`) is for the arm's error, so a gripper's
/// own must be well below it.
const PRE_SHAPE_TOLERANCE_MM: f64 = 0.5;

/// One cycle in progress: the cell's devices and the record being written.
pub(crate) struct Cycle<'c, E, S, A, G> {
    pub(crate) config: &'c CellConfig,
    pub(crate) calibration: &'c Calibration,
    pub(crate) devices: &'c mut Devices<E, S, A, G>,
    pub(crate) observer: &'c mut dyn CycleObserver,
    pub(crate) record: PartRecord,
    pub(crate) stage: Stage,
    /// The gripper reported holding the part and has not let go of it.
    pub(crate) holding: bool,
    /// The jaws were last opened pre-shaped, not fully.
    pub(crate) jaws_pre_shaped: bool,
    /// For a cycle of [`SortingCell::clear_table`](crate::SortingCell::clear_table):
    /// which parts not to choose, and the chosen one's tracker.
    pub(crate) tray: Option<TrayCycle>,
}

/// The positioning run's observer inside a cycle: frames to the cycle's
/// observer, dropped frames and the trace of an interrupted run into the
/// record.
struct Recording<'a> {
    observer: &'a mut dyn CycleObserver,
    events: &'a mut Vec<Event>,
    trace: &'a mut Option<RunTrace>,
}

impl RunObserver for Recording<'_> {
    fn frame(&mut self, view: FrameView<'_>) {
        self.observer.frame(
            FrameKind::Positioning {
                index: view.index,
                pose: view.pose,
            },
            view.eye,
        );
    }

    fn frame_dropped(&mut self, device: Device) {
        self.events.push(Event::FrameDropped {
            device,
            stage: Stage::Positioning,
        });
    }

    fn interrupted(&mut self, trace: RunTrace) {
        *self.trace = Some(trace);
    }
}

impl<E, S, A, G> Cycle<'_, E, S, A, G>
where
    E: Camera,
    S: Camera,
    A: Arm,
    G: Gripper,
{
    /// The whole cycle; `Ok` only when the part is in its bin.
    pub(crate) fn run(&mut self) -> Result<Grade, CycleOutcome> {
        self.stage = Stage::Start;
        self.open_gripper()?;
        let home = self.config.motion.home;
        self.move_to(home, Station::Home)?;

        self.stage = Stage::Search;
        self.find()?;

        self.stage = Stage::Positioning;
        self.position()?;

        self.stage = Stage::Planning;
        let (observe_pose, mut planned) = if self.tray.is_some() {
            self.measure_top_by_motion()?;
            let pose = self.arm_pose()?;
            self.observe_alone(pose)?
        } else {
            let pose = self.arm_pose()?;
            (pose, self.observe_and_plan(pose, false)?)
        };
        // A part seen alone only split off its neighbours is not graded by
        // that outline: it is set apart, to be graded once seen whole.
        let set_apart = match planned.split_off {
            Some(area_ratio) => match self.free_spot(observe_pose)? {
                Some(spot) => Some(spot),
                None => return Err(CycleOutcome::NotAlone { area_ratio }),
            },
            None => None,
        };
        let grade = classify(planned.compactness, &self.config.classifier);
        if set_apart.is_none() {
            self.record.compactness = Some(planned.compactness);
            self.record.grade = Some(grade);
        }

        self.stage = Stage::Grasping;
        let attempts = self.config.retries.grasp_attempts as usize;
        let mut tried: Vec<GraspPose> = Vec::new();
        for attempt in 1..=attempts {
            if attempt > 1 {
                // A fresh look from the same pose: if the part moved, the new
                // plan sees it where it is now; if not, the failed grasp is
                // skipped and the next best is used.
                self.stage = Stage::Planning;
                self.move_to(observe_pose, Station::ObservationPose)?;
                planned = self.observe_and_plan(observe_pose, true)?;
                self.stage = Stage::Grasping;
            }
            let mut choice = self.choose_grasp(&planned, &tried)?;
            if choice.is_none()
                && attempt == 1
                && self.config.grasping.retry_all_levels
                && planned.plan.final_level() < self.config.planner.max_level
            {
                // The early stop left nothing executable (e.g. no ranked grasp
                // in force closure): plan again through every level.
                self.record.events.push(Event::ReplannedAllLevels);
                planned = self.observe_and_plan(observe_pose, true)?;
                choice = self.choose_grasp(&planned, &tried)?;
            }
            let Some((grasp, pose)) = choice else {
                if attempt == 1 {
                    return Err(CycleOutcome::NoGrasp {
                        cause: NoGraspCause::of(&planned.plan),
                    });
                }
                self.record.events.push(Event::NoOtherGrasp {
                    cause: NoGraspCause::of(&planned.plan),
                });
                break;
            };
            tried.push(pose);
            let approach = pose.approach(observe_pose.z);
            self.move_to(approach, Station::GraspApproach)?;
            self.snapshot(&format!("TURNED #{attempt}"));
            // Above the parts, the jaws take the opening the plan is for.
            if pose.opening_mm.is_some() || self.jaws_pre_shaped {
                self.open_for(&pose)?;
            }
            self.move_to(pose.pose, Station::GraspPose)?;
            let result = self.close_gripper()?;
            self.record.attempts.push(GraspAttempt {
                contacts: [grasp.p1, grasp.p2],
                cost: grasp.cost,
                level: grasp.level,
                pose,
                opening_px: grasp.opening,
                result,
            });
            if matches!(result, GripResult::Holding { .. }) {
                self.holding = true;
                break;
            }
            self.record.events.push(Event::GraspEmpty { attempt });
            // Down among the parts the jaws open no wider than they came.
            self.open_for(&pose)?;
            self.move_to(approach, Station::LiftAfterEmptyGrasp)?;
        }
        if !self.holding {
            return Err(CycleOutcome::GraspFailed {
                attempts: self.record.attempts.len(),
            });
        }

        self.stage = Stage::Placing;
        if let Some(at) = set_apart {
            let grasp = tried
                .last()
                .copied()
                .ok_or(CycleOutcome::GraspFailed { attempts: 0 })?;
            self.set_down(at, &grasp)?;
            return Err(CycleOutcome::SetApart { at });
        }
        self.place(grade)?;
        Ok(grade)
    }

    /// Looks at home, then along the search pattern, until a part is in view
    /// (for a tray: until a part it may choose is, and chooses it).
    fn find(&mut self) -> Result<(), CycleOutcome> {
        if self.tray.is_some() {
            return self.survey();
        }
        self.search(|cycle, frame| Ok(cycle.look(frame)?.map(|_| ())))
    }

    /// Captures an eye frame at home, then at each pose of the search
    /// pattern, until `seen` finds what it looks for in one; records the
    /// poses visited, the pose that found it and the frame. Ends
    /// [`CycleOutcome::NoPart`] when no view has it.
    pub(crate) fn search<T>(
        &mut self,
        mut seen: impl FnMut(&mut Self, &Frame) -> Result<Option<T>, CycleOutcome>,
    ) -> Result<T, CycleOutcome> {
        let c = self.config;
        let views = std::iter::once(None).chain(
            search_poses(&c.motion.home, &c.search, &c.envelope)
                .into_iter()
                .map(Some),
        );
        for view in views {
            if let Some(pose) = view {
                self.move_to(pose, Station::SearchPose)?;
                self.record.search_poses += 1;
            }
            let frame = self.capture_eye()?;
            if let Some(found) = seen(self, &frame)? {
                if let Some(pose) = view {
                    self.record.events.push(Event::FoundBySearch { pose });
                }
                self.observer.frame(FrameKind::Found, &frame.image);
                return Ok(found);
            }
        }
        Err(CycleOutcome::NoPart {
            poses_searched: self.record.search_poses,
        })
    }

    fn look(&self, frame: &Frame) -> Result<Option<Look>, CycleOutcome> {
        perception::look(&frame.image, &self.config.vision).map_err(|e| self.vision_fault(e.into()))
    }

    /// The positioning run onto the part, recorded.
    fn position(&mut self) -> Result<(), CycleOutcome> {
        let observer = Recording {
            observer: &mut *self.observer,
            events: &mut self.record.events,
            trace: &mut self.record.positioning,
        };
        let tracker = self.tray.as_ref().and_then(|t| t.tracker.clone());
        let positioned = position(
            self.devices,
            self.config,
            self.calibration,
            observer,
            tracker,
        );
        if positioned.trace.is_some() {
            self.record.positioning = positioned.trace;
        }
        if let Some(cause) = positioned.lost_because {
            self.record.events.push(Event::TargetNotMeasured {
                stage: Stage::Positioning,
                cause,
            });
        }
        match positioned.end {
            Ok(()) => Ok(()),
            Err(Error::NotConverged(vgr_servo::PositioningOutcome::TargetLost { .. })) => {
                Err(CycleOutcome::PartLost {
                    stage: Stage::Positioning,
                })
            }
            Err(e @ Error::Hardware { .. }) => Err(CycleOutcome::HardwareFault {
                stage: Stage::Positioning,
                cause: Arc::new(e),
            }),
            Err(e) => Err(CycleOutcome::PositioningFailed { cause: Arc::new(e) }),
        }
    }

    /// Captures both cameras at `pose`, measures the part and plans a grasp
    /// (for a retry, through every level when so configured).
    pub(crate) fn observe_and_plan(
        &mut self,
        pose: WorldPose,
        retry: bool,
    ) -> Result<Planned, CycleOutcome> {
        let eye = self.capture_eye()?;
        let side = self.capture_side()?;
        let mut planner = self.config.planner;
        if retry && self.config.grasping.retry_all_levels {
            planner.early_stop = false;
        }
        let tray = self.tray.as_ref().and_then(|t| {
            Some(perception::TrayView {
                tracker: t.tracker.as_deref()?,
                part_top_mm: t.part_top_mm,
                neighbour_tops: &t.neighbour_tops,
            })
        });
        let planned = perception::observe_and_plan(
            &eye.image,
            &side.image,
            &pose,
            self.config,
            &planner,
            tray,
        )
        .map_err(|e| self.vision_fault(e))?;
        let planned = match planned {
            perception::Observed::Planned(planned) => *planned,
            perception::Observed::NotSeen => {
                return Err(CycleOutcome::PartLost { stage: self.stage });
            }
            perception::Observed::NotAlone(area_ratio) => {
                return Err(CycleOutcome::NotAlone { area_ratio });
            }
        };
        if let (Some(o), Some(p)) = (self.record.measurement.take(), self.record.plan.take()) {
            self.record.earlier_plans.push((o, p));
        }
        self.record.measurement = Some(planned.measurement);
        self.record.gripper_px = Some(planned.gripper);
        self.record.plan = Some(planned.plan.clone());
        self.observer.frame(FrameKind::GraspPlanned, &eye.image);
        self.observer.frame(FrameKind::SideAtGrasp, &side.image);
        Ok(planned)
    }

    /// The arm pose that executes each ranked grasp the cell may take (in
    /// force closure, unless `grasping.require_force_closure` is off), in
    /// rank order.
    fn executable(
        &self,
        planned: &Planned,
    ) -> Result<Vec<(vgr_grasp::Grasp, GraspPose)>, CycleOutcome> {
        let c = self.config;
        let obs = &planned.measurement;
        let grasp_z = (obs.part_top_mm - obs.grasp_depth_mm).max(c.motion.min_tool_z_mm);
        let closure = c.grasping.require_force_closure;
        let mut poses = Vec::new();
        for grasp in planned
            .plan
            .ranked
            .iter()
            .filter(|g| g.force_closure || !closure)
        {
            let mut pose = grasp_pose(
                &c.eye_camera,
                &obs.pose,
                [grasp.p1, grasp.p2],
                grasp.center,
                obs.part_top_mm,
                c.gripper.jaw_axis_rad,
                grasp_z,
            )
            .map_err(|e| self.vision_fault(e))?;
            if planned.pre_shape {
                pose.opening_mm = Some(c.gripper.jaw_opening_mm(grasp.opening, obs.px_per_mm));
            }
            // The hand-eye residual, measured in the tool frame at the
            // observation heading.
            let [cx, cy] = c.motion.grasp_correction_mm;
            let (sin, cos) = obs.pose.theta.sin_cos();
            pose.pose.x += cos * cx - sin * cy;
            pose.pose.y += sin * cx + cos * cy;
            poses.push((*grasp, pose));
        }
        Ok(poses)
    }

    /// The best ranked grasp that is not (near) one already tried, and on
    /// a tray keeps clear of the parts out of the planning frame, with the
    /// arm pose that executes it. On a tray, the tops of those parts that
    /// could be in the way are measured first.
    fn choose_grasp(
        &mut self,
        planned: &Planned,
        tried: &[GraspPose],
    ) -> Result<Option<(vgr_grasp::Grasp, GraspPose)>, CycleOutcome> {
        let c = self.config;
        let view = planned.measurement.pose;
        let fresh: Vec<(vgr_grasp::Grasp, GraspPose)> = self
            .executable(planned)?
            .into_iter()
            .filter(|(_, pose)| {
                !tried.iter().any(|t| {
                    let d = (t.center[0] - pose.center[0]).hypot(t.center[1] - pose.center[1]);
                    let da = nearest_equivalent(
                        t.axis_angle - pose.axis_angle,
                        0.0,
                        std::f64::consts::PI,
                    );
                    d < SAME_GRASP_MM && da.abs() < SAME_GRASP_RAD
                })
            })
            .collect();
        if self.tray.is_some() {
            let poses: Vec<GraspPose> = fresh.iter().map(|(_, p)| *p).collect();
            self.measure_tops_out_of_view(view, &poses)?;
        }
        let mut unreachable = None;
        for (grasp, pose) in fresh {
            if !self.clear_of_parts_out_of_view(&pose, &view) {
                continue;
            }
            // A grasp the arm cannot reach (near the envelope's edge, or at
            // a heading past its limits) gives way to the next one; when
            // none is left on the first attempt, the first such pose is the
            // cycle's outcome (on a retry: no other grasp).
            let out_of_reach = [
                (Station::GraspApproach, pose.approach(view.z)),
                (Station::GraspPose, pose.pose),
            ]
            .into_iter()
            .find(|(_, p)| !(p.is_finite() && c.envelope.contains(p)));
            match out_of_reach {
                Some(first) => {
                    unreachable.get_or_insert(first);
                }
                None => return Ok(Some((grasp, pose))),
            }
        }
        match unreachable {
            Some((station, pose)) if tried.is_empty() => {
                Err(CycleOutcome::Unreachable { station, pose })
            }
            _ => Ok(None),
        }
    }

    /// Lift, carry to the bin, release, lift.
    fn place(&mut self, grade: Grade) -> Result<(), CycleOutcome> {
        let c = self.config;
        let bin = match grade {
            Grade::Accept => c.bins.accept,
            Grade::Reject => c.bins.reject,
        };
        let carry_z = c.motion.carry_z_mm;
        let here = self.arm_pose()?;
        self.move_to(
            WorldPose::new(here.x, here.y, carry_z, here.theta),
            Station::Lift,
        )?;
        self.snapshot("LIFTED");
        let over_bin = WorldPose::new(bin.x_mm, bin.y_mm, carry_z, here.theta);
        self.move_to(over_bin, Station::OverBin)?;
        self.move_to(
            WorldPose::new(bin.x_mm, bin.y_mm, bin.release_z_mm, here.theta),
            Station::ReleaseHeight,
        )?;
        self.open_gripper()?;
        self.holding = false;
        self.record.fate = PartFate::Placed { bin: grade };
        self.snapshot("RELEASED");
        self.move_to(over_bin, Station::LiftFromBin)?;
        Ok(())
    }

    /// Opens the gripper and sends the arm home (lifting first), whatever
    /// state the cycle left them in; reports what it achieved.
    ///
    /// A part still held is let go where the arm stands (the safe state
    /// has the gripper open), and the record says where that was
    /// ([`PartFate`]). Each recovery move that fails is tried once more,
    /// since a transient fault (a following error, a dropped message) often
    /// clears; an arm that refuses twice is left where it stopped, and
    /// [`SafeState::at_home`] says so.
    pub(crate) fn make_safe(&mut self) -> SafeState {
        self.stage = Stage::Recovery;
        let before = match self.devices.arm.pose() {
            Ok(p) => Some(p),
            Err(e) => {
                self.recovery_problem(Device::Arm, e);
                None
            }
        };
        let gripper_open = match self.devices.gripper.open() {
            Ok(()) => true,
            Err(e) => {
                self.recovery_problem(Device::Gripper, e);
                false
            }
        };
        if self.holding {
            self.record.fate = match (gripper_open, before) {
                (false, _) => PartFate::StillHeld,
                (true, None) => PartFate::DroppedSomewhere,
                (true, Some(pose)) => self.dropped_at(pose),
            };
            self.holding = !gripper_open;
        }
        let c = self.config;
        let (home, carry_z, envelope) = (c.motion.home, c.motion.carry_z_mm, c.envelope);
        if let Some(p) = before {
            // Go up before going across, so nothing is swept off the table.
            let up = WorldPose::new(p.x, p.y, carry_z.max(p.z), p.theta);
            let mut moves = Vec::new();
            if envelope.contains(&up) && (up.z - p.z).abs() > 1e-6 {
                moves.push(up);
            }
            moves.push(home);
            'moves: for target in moves {
                for attempt in 1..=2 {
                    match self.devices.arm.move_to(target) {
                        Ok(()) => break,
                        Err(e) => {
                            self.recovery_problem(Device::Arm, e);
                            if attempt == 2 {
                                break 'moves;
                            }
                        }
                    }
                }
            }
        }
        let arm_pose = self.devices.arm.pose().ok();
        SafeState {
            gripper_open,
            arm_pose,
            inside_envelope: arm_pose.is_some_and(|p| envelope.contains(&p)),
            at_home: arm_pose.is_some_and(|p| {
                (p.x - home.x).hypot(p.y - home.y).hypot(p.z - home.z) <= 0.5
                    && (p.theta - home.theta).abs() <= 0.01
            }),
        }
    }

    /// Where a part let go with the tool at `pose` went.
    fn dropped_at(&self, pose: WorldPose) -> PartFate {
        let bins = &self.config.bins;
        [(Grade::Accept, bins.accept), (Grade::Reject, bins.reject)]
            .into_iter()
            .find(|(_, bin)| bin.contains(pose.x, pose.y))
            .map_or(PartFate::DroppedAt { pose }, |(bin, _)| {
                PartFate::DroppedInBin { bin, pose }
            })
    }

    fn recovery_problem<D: vgr_hal::Error>(&mut self, device: Device, error: D) {
        self.record.events.push(Event::RecoveryProblem {
            cause: Arc::new(Error::hardware(device, error)),
        });
    }

    /// An eye-camera frame for the observer only: a failed capture does
    /// not stop the cycle (a dropped frame is still recorded).
    fn snapshot(&mut self, label: &str) {
        match self.devices.eye.capture() {
            Ok(frame) => self
                .observer
                .frame(FrameKind::Snapshot { label }, &frame.image),
            Err(e) if e.kind() == ErrorKind::Timeout => {
                self.record.events.push(Event::FrameDropped {
                    device: Device::EyeCamera,
                    stage: self.stage,
                });
            }
            Err(e) => self.record.events.push(Event::SnapshotFailed {
                cause: Arc::new(Error::hardware(Device::EyeCamera, e)),
            }),
        }
    }

    // --- device access with typed outcomes -------------------------------

    fn fault<D: vgr_hal::Error>(&self, device: Device, error: D) -> CycleOutcome {
        self.hardware_fault(Error::hardware(device, error))
    }

    fn hardware_fault(&self, cause: Error) -> CycleOutcome {
        CycleOutcome::HardwareFault {
            stage: self.stage,
            cause: Arc::new(cause),
        }
    }

    pub(crate) fn vision_fault(&self, cause: Error) -> CycleOutcome {
        CycleOutcome::VisionFault {
            stage: self.stage,
            cause: Arc::new(cause),
        }
    }

    pub(crate) fn capture_eye(&mut self) -> Result<Frame, CycleOutcome> {
        let (retries, stage) = (self.config.retries.capture_retries as usize, self.stage);
        let events = &mut self.record.events;
        capture_retrying(&mut self.devices.eye, Device::EyeCamera, retries, || {
            events.push(Event::FrameDropped {
                device: Device::EyeCamera,
                stage,
            });
        })
        .map_err(|e| self.hardware_fault(e))
    }

    pub(crate) fn capture_side(&mut self) -> Result<Frame, CycleOutcome> {
        let (retries, stage) = (self.config.retries.capture_retries as usize, self.stage);
        let events = &mut self.record.events;
        capture_retrying(&mut self.devices.side, Device::SideCamera, retries, || {
            events.push(Event::FrameDropped {
                device: Device::SideCamera,
                stage,
            });
        })
        .map_err(|e| self.hardware_fault(e))
    }

    pub(crate) fn arm_pose(&mut self) -> Result<WorldPose, CycleOutcome> {
        self.devices
            .arm
            .pose()
            .map_err(|e| self.fault(Device::Arm, e))
    }

    /// Moves the arm, refusing (without sending) any pose outside the envelope.
    pub(crate) fn move_to(
        &mut self,
        pose: WorldPose,
        station: Station,
    ) -> Result<(), CycleOutcome> {
        if !(pose.is_finite() && self.config.envelope.contains(&pose)) {
            return Err(CycleOutcome::Unreachable { station, pose });
        }
        self.devices
            .arm
            .move_to(pose)
            .map_err(|e| self.fault(Device::Arm, e))
    }

    fn open_gripper(&mut self) -> Result<(), CycleOutcome> {
        self.jaws_pre_shaped = false;
        self.devices
            .gripper
            .open()
            .map_err(|e| self.fault(Device::Gripper, e))
    }

    /// Opens the jaws as wide as `pose` comes down with: pre-shaped to its
    /// [`GraspPose::opening_mm`], or fully. A gripper that opens wider than
    /// asked (it cannot pre-shape) ends the cycle
    /// [`CycleOutcome::CannotPreshape`].
    pub(crate) fn open_for(&mut self, pose: &GraspPose) -> Result<(), CycleOutcome> {
        let Some(asked_mm) = pose.opening_mm else {
            return self.open_gripper();
        };
        self.jaws_pre_shaped = true;
        let opened_mm = match self.devices.gripper.open_to(asked_mm) {
            Ok(Opening::Width { width_mm }) => Some(width_mm),
            Ok(Opening::Full) => None,
            Err(e) => return Err(self.fault(Device::Gripper, e)),
        };
        match opened_mm {
            Some(w) if w <= asked_mm + PRE_SHAPE_TOLERANCE_MM => Ok(()),
            _ => Err(CycleOutcome::CannotPreshape {
                asked_mm,
                opened_mm,
            }),
        }
    }

    fn close_gripper(&mut self) -> Result<GripResult, CycleOutcome> {
        match self.devices.gripper.close() {
            Ok(GripOutcome::Holding { width_mm }) => Ok(GripResult::Holding { width_mm }),
            Ok(GripOutcome::Empty) => Ok(GripResult::Empty),
            Err(e) => Err(self.fault(Device::Gripper, e)),
        }
    }
}
