//! temp
use vgr::cell::scenarios::{Scenario, random_scenarios, thesis_scenarios};
use vgr::cell::*;
use vgr::hal::{ErrorType, GripOutcome, Gripper};
use vgr::positioning::Rig;
use vgr::sim::*;
struct G(SimGripper, SimCell);
impl ErrorType for G {
    type Error = SimError;
}
impl Gripper for G {
    fn open(&mut self) -> Result<(), SimError> {
        self.0.open()
    }
    fn close(&mut self) -> Result<GripOutcome, SimError> {
        let r = self.0.close();
        println!("   close: {:?}", self.1.last_grasp().map(|g| g.reason));
        r
    }
}
fn main() {
    let config = CellConfig::default();
    let sim = SimCell::new(SimConfig::default(), 1).unwrap();
    sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(40.0, 0.0, 0.0))
        .unwrap();
    let mut rig = Rig::new(sim.eye_camera(), sim.side_camera(), sim.arm());
    let (cal, _) = calibrate(&mut rig, &config, &quick_calibration_plan()).unwrap();
    let devices = Devices {
        eye: sim.eye_camera(),
        side: sim.side_camera(),
        arm: sim.arm(),
        gripper: G(sim.gripper(), sim.clone()),
    };
    let mut cell = SortingCell::new(config, devices, cal).unwrap();
    let mut sc: Vec<Scenario> = thesis_scenarios();
    sc.extend(random_scenarios(1, 16));
    for s in &sc {
        s.present(&sim).unwrap();
        let r = cell.sort_one();
        let truth = sim.parts().last().unwrap().pose;
        println!("{} {} truth {:?}", s.name, r.outcome, truth);
        for a in &r.attempts {
            println!(
                "   attempt cost {:.3} pose {:?} width {:.1} axis {:.3} -> {:?}",
                a.cost, a.pose.pose, a.pose.width_mm, a.pose.axis_angle, a.result
            );
        }
        if let Some(o) = &r.observation {
            println!(
                "   obs w {:.1} top {:.1} px/mm {:.3}",
                o.w_px, o.part_top_mm, o.px_per_mm
            );
        }
    }
}
