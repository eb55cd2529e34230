//! The thesis' sorting scenarios (§8.3, Figs. 41–45) and seeded random
//! batches on the simulated cell, shared by the main example and the tests.

use vgr_sim::{
    Faults, LibraryPart, PartClass, PartPose, SimArm, SimCamera, SimCell, SimError, SimGripper,
};

use vgr_cell::{
    Calibration, CalibrationPlan, CalibrationReport, CellConfig, Devices, Grade, PartRecord,
    calibrate, quick_calibration_plan,
};

/// One part presented to the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// A name for reports.
    pub name: String,
    /// Which library part.
    pub part: LibraryPart,
    /// Where it lies on the table.
    pub pose: PartPose,
    /// Faults injected while it is sorted.
    pub faults: Faults,
}

impl Scenario {
    /// A scenario with no faults.
    pub fn new(name: impl Into<String>, part: LibraryPart, pose: PartPose) -> Self {
        Self {
            name: name.into(),
            part,
            pose,
            faults: Faults::default(),
        }
    }

    /// The decision the ground truth calls for: accept intact cups only.
    pub fn expected(&self) -> Grade {
        if self.part.part().class() == PartClass::IntactCup {
            Grade::Accept
        } else {
            Grade::Reject
        }
    }

    /// Puts this scenario's part on the table (removing any others) and sets
    /// its faults.
    pub fn present(&self, sim: &SimCell) -> Result<vgr_sim::PartId, SimError> {
        sim.clear_parts();
        sim.set_faults(self.faults.clone())?;
        sim.place_part(self.part.part(), self.pose)
    }
}

/// The five scenarios of thesis §8.3, in its order: a good cup (Fig. 41), a
/// dented cup (Fig. 42), a badly crushed cup lying far to the side so the
/// first view is strongly perspective (Fig. 43), a marginal oval cup
/// (Fig. 44) and a plug contaminant (Fig. 45).
pub fn thesis_scenarios() -> Vec<Scenario> {
    vec![
        Scenario::new(
            "good cup",
            LibraryPart::GoodCup,
            PartPose::new(25.0, -20.0, 0.0),
        ),
        Scenario::new(
            "dented cup",
            LibraryPart::DentedCup,
            PartPose::new(-30.0, 25.0, 0.7),
        ),
        Scenario::new(
            "badly crushed cup",
            LibraryPart::BadlyCrushedCup,
            PartPose::new(95.0, 40.0, 1.1),
        ),
        Scenario::new(
            "marginal oval cup",
            LibraryPart::OvalCup,
            PartPose::new(-20.0, -40.0, 0.4),
        ),
        Scenario::new(
            "plug contaminant",
            LibraryPart::Plug,
            PartPose::new(45.0, 35.0, -0.5),
        ),
    ]
}

/// The parts of the sorting batch: the cups in every condition and the plug.
pub const SORTING_PARTS: [LibraryPart; 6] = LibraryPart::SORTING;

/// `n` random sorting parts at random poses inside the home view, from
/// `seed` (SplitMix64: the same seed gives the same batch on every machine).
pub fn random_scenarios(seed: u64, n: usize) -> Vec<Scenario> {
    let mut rng = SplitMix(seed ^ 0x5EED_CE11_5EED_CE11);
    let mut next = move || rng.unit();
    (0..n)
        .map(|i| {
            let part = SORTING_PARTS
                [((next() * SORTING_PARTS.len() as f64) as usize).min(SORTING_PARTS.len() - 1)];
            // Inside the view from home (the camera looks 40 mm ahead of the
            // tool along +x) and clear of the bins at y = ±170.
            let x = -30.0 + 120.0 * next();
            let y = -50.0 + 100.0 * next();
            let theta = std::f64::consts::PI * (2.0 * next() - 1.0);
            Scenario::new(
                format!("random {} ({})", i + 1, part.name()),
                part,
                PartPose::new(x, y, theta),
            )
        })
        .collect()
}

/// The number (from 1, counted within the cycle) of the arm move that
/// brought the jaws over the first grasp: home, the search poses, the
/// positioning moves, then the approach. A simulator nudge at that move
/// (`Faults::nudge`) pushes the part after the grasp was planned and before
/// the jaws come down: the failed first grasp the retry must recover from.
pub fn approach_move(record: &PartRecord) -> Option<u64> {
    let positioning = record.positioning_iterations()?;
    record.attempts.first()?;
    Some(1 + record.search_poses as u64 + positioning as u64 + 1)
}

/// The four devices of a simulated cell.
pub fn sim_devices(sim: &SimCell) -> Devices<SimCamera, SimCamera, SimArm, SimGripper> {
    Devices {
        eye: sim.eye_camera(),
        side: sim.side_camera(),
        arm: sim.arm(),
        gripper: sim.gripper(),
    }
}

/// A smaller calibration plan than [`quick_calibration_plan`], for tests
/// and quick runs: a 5 × 3 × 3 grid, 150 + 75 two-box samples, at most
/// 4,000 training epochs.
pub fn small_calibration_plan() -> CalibrationPlan {
    let mut plan = quick_calibration_plan();
    plan.grid.points = [5, 3, 3];
    plan.two_box.upper.count = 150;
    plan.two_box.lower.count = 75;
    plan.neural.train.max_epochs = 4000;
    plan
}

/// Fits the cell's calibration with `plan` on a fresh simulated cell (the
/// default simulator, seeded with `seed`), on a good cup at (40, 0) mm.
pub fn calibrate_on_fresh_sim(
    seed: u64,
    config: &CellConfig,
    plan: &CalibrationPlan,
) -> Result<Calibration, vgr_cell::Error> {
    Ok(calibration_run_on_fresh_sim(seed, config, plan)?.calibration)
}

/// [`calibrate_on_fresh_sim`], returning the whole run (the typed models,
/// the samples).
pub fn calibration_run_on_fresh_sim(
    seed: u64,
    config: &CellConfig,
    plan: &CalibrationPlan,
) -> Result<CalibrationReport, vgr_cell::Error> {
    let refused = |e: SimError| vgr_cell::Error::InvalidConfig {
        name: "simulator".into(),
        reason: e.to_string(),
    };
    let sim = SimCell::new(vgr_sim::SimConfig::default(), seed).map_err(refused)?;
    sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(40.0, 0.0, 0.0))
        .map_err(refused)?;
    let mut rig = Devices::new(sim.eye_camera(), sim.side_camera(), sim.arm(), ());
    calibrate(&mut rig, config, plan)
}

/// SplitMix64: the same draws on every machine, no dependency.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    /// Stream `stream` of `seed`: independent draws per cycle.
    pub(crate) fn stream(seed: u64, stream: u64) -> Self {
        let mut s = SplitMix(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        s.next_u64();
        s
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `0..n` (`n > 0`).
    pub(crate) fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }

    pub(crate) fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_batches_are_seeded_and_fit_the_table() {
        let a = random_scenarios(3, 20);
        assert_eq!(a, random_scenarios(3, 20));
        assert_ne!(a, random_scenarios(4, 20));
        let sim = SimCell::new(vgr_sim::SimConfig::default(), 1).expect("default sim");
        for s in a.iter().chain(&thesis_scenarios()) {
            s.present(&sim)
                .unwrap_or_else(|e| panic!("{}: {e}", s.name));
        }
    }

    #[test]
    fn thesis_scenarios_expect_the_thesis_decisions() {
        let d: Vec<Grade> = thesis_scenarios().iter().map(Scenario::expected).collect();
        use Grade::{Accept, Reject};
        assert_eq!(d, vec![Accept, Reject, Reject, Accept, Reject]);
    }
}
