//! The state of the simulated scene as plain values: part identities, poses
//! and locations, the gripper's hold, and the record of the last grasp. The
//! world, the renderer and the grasp model all read these; none of them is
//! defined in terms of another.

use vgr_hal::GripOutcome;

use crate::geometry::Rigid2;
use crate::parts::Part;

/// Identifies a part placed in the cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PartId(pub u64);

/// A planar part pose: the position of the part's centroid on the table and
/// its rotation about world z.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PartPose {
    /// mm.
    pub x: f64,
    /// mm.
    pub y: f64,
    /// rad.
    pub theta: f64,
}

impl PartPose {
    /// A pose from its components.
    pub const fn new(x: f64, y: f64, theta: f64) -> PartPose {
        PartPose { x, y, theta }
    }

    pub(crate) fn rigid(&self) -> Rigid2 {
        Rigid2::new(self.x, self.y, self.theta)
    }
}

/// Where a part is.
#[derive(Debug, Clone, PartialEq)]
pub enum PartLocation {
    /// On the table, visible.
    Table,
    /// In the gripper.
    Held,
    /// Dropped into the named bin.
    Bin(String),
    /// Dropped outside the table.
    Floor,
    /// Removed by the vanishing-part fault or by [`crate::SimCell::remove_part`].
    Gone,
}

/// Ground truth about one part.
#[derive(Debug, Clone, PartialEq)]
pub struct PartState {
    /// Its id.
    pub id: PartId,
    /// The part.
    pub part: Part,
    /// True planar pose (for a held part: where it is now, in the air).
    pub pose: PartPose,
    /// Height of the part's base above the table, mm (0 unless held).
    pub elevation: f64,
    /// Where it is.
    pub location: PartLocation,
}

/// A held part's pose in the tool frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Grip {
    pub rel: PartPose,
    pub dz: f64,
}

/// Why a grasp ended the way it did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GraspReason {
    /// Force closure: the part is held.
    Held,
    /// The gripper already held a part; nothing changed.
    AlreadyHolding,
    /// No part outline crosses the grasp axis between the jaws.
    NothingBetweenJaws,
    /// The fingertips are above every part (or engage it by less than
    /// `min_engagement`).
    AboveParts,
    /// A finger came down on the part, or the gripper body above the fingers
    /// did (the part is taller than the fingertips' height plus
    /// `finger_length` under the body).
    FingerCollision {
        /// The part hit.
        part: PartId,
    },
    /// Contacts outside the friction cone.
    Slipped {
        /// Angle between the axis and the normal at the +x-jaw contact, rad.
        angle_plus: f64,
        /// The same at the other contact, rad.
        angle_minus: f64,
        /// The cone half-angle `atan μ`, rad.
        limit: f64,
    },
    /// The part is narrower than the jaws close.
    TooNarrow {
        /// Its width along the axis, mm.
        width: f64,
    },
    /// The two jaws would touch different parts.
    TwoParts,
}

/// The record of the last `close()`, for tests and reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspReport {
    /// What `close()` returned.
    pub outcome: GripOutcome,
    /// Why.
    pub reason: GraspReason,
    /// The part touched, if any.
    pub part: Option<PartId>,
    /// Contact points in world coordinates (jaw on the +axis side first), mm.
    pub contacts: Option<[[f64; 2]; 2]>,
}
