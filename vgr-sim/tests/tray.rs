//! Trays: parts laid out with the ground truth a tray test relies on,
//! checked against the simulator's own world.

use vgr_sim::{SimCell, SimConfig, TOUCH_GAP_MM, TrayConfig, lay_out_tray};

/// True when part `a`'s material and part `b`'s share a point, by sampling
/// `a` on a 2 mm grid in its own frame.
fn overlap(sim: &SimCell, a: vgr_sim::PartId, b: vgr_sim::PartId) -> bool {
    let (sa, sb) = (sim.part(a).expect("placed"), sim.part(b).expect("placed"));
    let (w, h) = sa.part.outline().extent();
    let r = w.max(h);
    let steps = r as i32;
    (0..=steps).any(|i| {
        (0..=steps).any(|j| {
            let p = [2.0 * f64::from(i) - r, 2.0 * f64::from(j) - r];
            if !sa.part.outline().contains(p) {
                return false;
            }
            // a's frame → world → b's frame.
            let (c, s) = (sa.pose.theta.cos(), sa.pose.theta.sin());
            let world = [
                sa.pose.x + c * p[0] - s * p[1],
                sa.pose.y + s * p[0] + c * p[1],
            ];
            let (dx, dy) = (world[0] - sb.pose.x, world[1] - sb.pose.y);
            let (c, s) = (sb.pose.theta.cos(), sb.pose.theta.sin());
            sb.part
                .outline()
                .contains([c * dx + s * dy, -s * dx + c * dy])
        })
    })
}

#[test]
fn a_tray_has_its_parts_apart_or_touching_and_never_overlapping() {
    let sim = SimCell::new(SimConfig::default(), 3).expect("default sim");
    let config = TrayConfig {
        touching: 0.5,
        ..TrayConfig::default()
    };
    let mut touching = 0;
    for seed in 0..4 {
        let tray = lay_out_tray(&sim, &config, seed).expect("fits");
        assert_eq!(tray.parts.len(), 8);
        let on_table = sim.parts_on_table();
        assert_eq!(on_table.len(), 8);
        for p in &tray.parts {
            let truth = sim.part(p.id).expect("placed");
            assert_eq!(truth.pose, p.pose);
            let [x0, x1, y0, y1] = config.area;
            assert!((x0..=x1).contains(&p.pose.x) && (y0..=y1).contains(&p.pose.y));
        }
        let pairs = tray.touching_pairs();
        touching += pairs.len();
        for i in 0..8 {
            for j in i + 1..8 {
                let (a, b) = (tray.parts[i].id, tray.parts[j].id);
                assert!(
                    !overlap(&sim, a, b) && !overlap(&sim, b, a),
                    "seed {seed}: {i} and {j} overlap"
                );
                let g = tray.gaps[i][j];
                assert!(
                    g > 0.0 && (g <= TOUCH_GAP_MM || g >= config.min_gap_mm),
                    "seed {seed}: gap {g}"
                );
                assert_eq!(g, tray.gaps[j][i]);
            }
        }
    }
    assert!(
        touching >= 4,
        "half the parts are set touching: {touching} pairs over 4 trays"
    );
}

#[test]
fn the_same_seed_lays_out_the_same_tray() {
    let sim = SimCell::new(SimConfig::default(), 3).expect("default sim");
    let a = lay_out_tray(&sim, &TrayConfig::default(), 9).expect("fits");
    let b = lay_out_tray(&sim, &TrayConfig::default(), 9).expect("fits");
    let poses = |t: &vgr_sim::Tray| t.parts.iter().map(|p| (p.part, p.pose)).collect::<Vec<_>>();
    assert_eq!(poses(&a), poses(&b));
    let c = lay_out_tray(&sim, &TrayConfig::default(), 10).expect("fits");
    assert_ne!(poses(&a), poses(&c));
}

#[test]
fn bad_trays_are_typed_errors() {
    let sim = SimCell::new(SimConfig::default(), 3).expect("default sim");
    for config in [
        TrayConfig {
            parts: 0,
            ..TrayConfig::default()
        },
        TrayConfig {
            parts: 33,
            ..TrayConfig::default()
        },
        TrayConfig {
            touching: 1.5,
            ..TrayConfig::default()
        },
        TrayConfig {
            area: [0.0, f64::NAN, 0.0, 1.0],
            ..TrayConfig::default()
        },
        TrayConfig {
            min_gap_mm: 0.0,
            ..TrayConfig::default()
        },
        TrayConfig {
            library: Vec::new(),
            ..TrayConfig::default()
        },
        // 32 cups do not fit a 100 mm square.
        TrayConfig {
            parts: 32,
            area: [0.0, 100.0, 0.0, 100.0],
            touching: 0.0,
            ..TrayConfig::default()
        },
    ] {
        assert!(lay_out_tray(&sim, &config, 1).is_err(), "{config:?}");
    }
}
