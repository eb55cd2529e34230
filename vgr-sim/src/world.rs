//! The simulated world every device shares: the scene, the arm's true and
//! encoder poses, the gripper, the clock and the seeded random streams.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vgr_kinematics::WorldPose;

use crate::config::{Bin, SimConfig};
use crate::error::{SimError, ensure_finite};
use crate::geometry::{Rigid2, rect_overlaps};
use crate::parts::Part;
use crate::render::RenderScratch;
use crate::state::{GraspReport, Grip, PartId, PartLocation, PartPose, PartState};

#[derive(Debug)]
pub(crate) struct Arm {
    pub commanded: WorldPose,
    pub truth: WorldPose,
    pub moves: u64,
    pub rng: ChaCha8Rng,
}

#[derive(Debug)]
pub(crate) struct CameraStream {
    pub captures: u64,
    pub scratch: RenderScratch,
    pub noise: ChaCha8Rng,
    pub faults: ChaCha8Rng,
}

/// The shared state behind every device handle.
#[derive(Debug)]
pub(crate) struct World {
    pub cfg: SimConfig,
    pub time: f64,
    pub arm: Arm,
    pub opening: f64,
    pub last_grasp: Option<GraspReport>,
    /// Every part ever placed, in placement order (deterministic).
    pub parts: Vec<PartState>,
    pub grip: Option<(PartId, Grip)>,
    pub next_id: u64,
    pub eye: CameraStream,
    pub side: CameraStream,
    pub vanished: bool,
}

/// Standard normal from a seeded stream (Box–Muller; the arm draws few).
pub(crate) fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Uniform in [0, 1).
pub(crate) fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn stream(seed: u64, id: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(id);
    r
}

impl World {
    pub fn new(cfg: SimConfig, seed: u64) -> Result<World, SimError> {
        cfg.validate()?;
        let mut arm_rng = stream(seed, 1);
        let home = cfg.arm.home;
        let truth = actual_pose(&cfg, &home, &mut arm_rng, false);
        let opening = cfg.gripper.max_opening;
        Ok(World {
            time: 0.0,
            arm: Arm {
                commanded: home,
                truth,
                moves: 0,
                rng: arm_rng,
            },
            opening,
            last_grasp: None,
            parts: Vec::new(),
            grip: None,
            next_id: 1,
            eye: CameraStream {
                captures: 0,
                scratch: RenderScratch::default(),
                noise: stream(seed, 2),
                faults: stream(seed, 3),
            },
            side: CameraStream {
                captures: 0,
                scratch: RenderScratch::default(),
                noise: stream(seed, 4),
                faults: stream(seed, 5),
            },
            vanished: false,
            cfg,
        })
    }

    /// The pose a held part has now, from the arm's true pose.
    pub fn held_pose(&self, grip: &Grip) -> (PartPose, f64) {
        let t = &self.arm.truth;
        let tool = Rigid2::new(t.x, t.y, t.theta);
        let p = tool.apply([grip.rel.x, grip.rel.y]);
        (
            PartPose::new(p[0], p[1], t.theta + grip.rel.theta),
            (t.z + grip.dz).max(0.0),
        )
    }

    /// Refreshes the pose of the held part (after the arm moved).
    pub fn sync_held(&mut self) {
        if let Some((id, grip)) = self.grip {
            let (pose, elevation) = self.held_pose(&grip);
            if let Some(s) = self.parts.iter_mut().find(|s| s.id == id) {
                s.pose = pose;
                s.elevation = elevation;
            }
        }
    }

    /// Checks that `part` at `pose` lies on the table and clear of the bins.
    pub fn check_on_table(&self, part: &Part, pose: &PartPose) -> Result<(), SimError> {
        ensure_finite("pose.x", pose.x)?;
        ensure_finite("pose.y", pose.y)?;
        ensure_finite("pose.theta", pose.theta)?;
        let t = &self.cfg.table;
        let r = pose.rigid();
        let off = SimError::OffTable {
            x: pose.x,
            y: pose.y,
        };
        for p in part.outline().outer() {
            let w = r.apply(*p);
            if w[0].abs() > t.half_x || w[1].abs() > t.half_y {
                return Err(off);
            }
        }
        if self
            .cfg
            .bins
            .iter()
            .any(|b| rect_overlaps(part.outline(), &r, &bin_corners(b)))
        {
            return Err(off);
        }
        Ok(())
    }

    pub fn place(&mut self, part: Part, pose: PartPose) -> Result<PartId, SimError> {
        self.check_on_table(&part, &pose)?;
        let id = PartId(self.next_id);
        self.next_id += 1;
        self.parts.push(PartState {
            id,
            part,
            pose,
            elevation: 0.0,
            location: PartLocation::Table,
        });
        Ok(id)
    }

    pub fn state_mut(&mut self, id: PartId) -> Result<&mut PartState, SimError> {
        self.parts
            .iter_mut()
            .find(|s| s.id == id)
            .ok_or(SimError::UnknownPart(id.0))
    }

    /// Where a released part lands.
    pub fn landing(&self, x: f64, y: f64) -> PartLocation {
        if let Some(b) = self.cfg.bins.iter().find(|b| b.contains(x, y)) {
            PartLocation::Bin(b.name.clone())
        } else if x.abs() > self.cfg.table.half_x || y.abs() > self.cfg.table.half_y {
            PartLocation::Floor
        } else {
            PartLocation::Table
        }
    }

    /// Moves every table part by the nudge (the part pushed during the approach).
    pub fn nudge_table_parts(&mut self, dx: f64, dy: f64, dtheta: f64) {
        for s in self
            .parts
            .iter_mut()
            .filter(|s| s.location == PartLocation::Table)
        {
            s.pose.x += dx;
            s.pose.y += dy;
            s.pose.theta += dtheta;
        }
    }
}

pub(crate) fn bin_corners(b: &Bin) -> [[f64; 2]; 4] {
    let (c, h) = (b.center, b.half_size);
    [
        [c[0] - h[0], c[1] - h[1]],
        [c[0] + h[0], c[1] - h[1]],
        [c[0] + h[0], c[1] + h[1]],
        [c[0] - h[0], c[1] + h[1]],
    ]
}

/// Where the arm really goes for a commanded pose: systematic scale and
/// offset, plus seeded noise when `noisy`.
pub(crate) fn actual_pose(
    cfg: &SimConfig,
    cmd: &WorldPose,
    rng: &mut ChaCha8Rng,
    noisy: bool,
) -> WorldPose {
    let a = &cfg.arm;
    let mut n = [0.0; 4];
    if noisy {
        for (i, v) in n.iter_mut().enumerate() {
            let sigma = if i < 3 { a.noise_mm } else { a.noise_rad };
            // Draw even when σ = 0 so the stream position depends only on
            // the number of moves.
            *v = sigma * gaussian(rng);
        }
    }
    WorldPose::new(
        a.scale[0] * cmd.x + a.offset.dx + n[0],
        a.scale[1] * cmd.y + a.offset.dy + n[1],
        (a.scale[2] * cmd.z + a.offset.dz + n[2]).max(0.0),
        cmd.theta + a.offset.dtheta + n[3],
    )
}
