//! Every real silhouette vendored in the workspace's `tests/data/silhouettes`: isolate the part
//! (threshold by polarity, largest 8-connected component), scale the gripper
//! to it, plan, and compare with the exhaustive reference.

mod common;

use std::collections::VecDeque;

use common::{check_grasp, shapes, shell};
use image::{GrayImage, Luma};
use vgr_grasp::{Gripper, PlannerConfig, plan_exhaustive, plan_grasp, verify_grasp};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/silhouettes");

/// The largest 8-connected object of a binary picture; the object is
/// whichever polarity the image border is not.
fn isolate(gray: &GrayImage) -> GrayImage {
    let (w, h) = gray.dimensions();
    let border: Vec<u8> = (0..w)
        .flat_map(|x| [gray.get_pixel(x, 0)[0], gray.get_pixel(x, h - 1)[0]])
        .chain((0..h).flat_map(|y| [gray.get_pixel(0, y)[0], gray.get_pixel(w - 1, y)[0]]))
        .collect();
    let bright_border = border.iter().filter(|&&g| g >= 128).count() * 2 > border.len();
    let is_object = |g: u8| (g >= 128) != bright_border;
    let mut seen = vec![false; (w * h) as usize];
    let mut best: Vec<(u32, u32)> = Vec::new();
    for start in 0..w * h {
        let (sx, sy) = (start % w, start / w);
        if seen[start as usize] || !is_object(gray.get_pixel(sx, sy)[0]) {
            continue;
        }
        let mut blob = Vec::new();
        let mut queue = VecDeque::from([(sx, sy)]);
        seen[start as usize] = true;
        while let Some((x, y)) = queue.pop_front() {
            blob.push((x, y));
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                    if nx < 0 || ny < 0 || nx >= i64::from(w) || ny >= i64::from(h) {
                        continue;
                    }
                    let (nx, ny) = (nx as u32, ny as u32);
                    let i = (ny * w + nx) as usize;
                    if !seen[i] && is_object(gray.get_pixel(nx, ny)[0]) {
                        seen[i] = true;
                        queue.push_back((nx, ny));
                    }
                }
            }
        }
        if blob.len() > best.len() {
            best = blob;
        }
    }
    let mut mask = GrayImage::new(w, h);
    for (x, y) in best {
        mask.put_pixel(x, y, Luma([255]));
    }
    mask
}

/// A gripper scaled to the part: opening 60 % of its larger side, fingers
/// 6 % of it (at least 4 px).
fn gripper_for(mask: &GrayImage) -> Gripper {
    let (l, t, r, b) = shapes::bbox(mask);
    let big = f64::from((r - l + 1).max(b - t + 1));
    let finger = (0.06 * big).max(4.0);
    Gripper::new(3.0, 0.6 * big, finger, finger)
}

#[test]
fn every_silhouette_gets_an_acceptable_grasp_or_none_exists() {
    let mut files: Vec<_> = std::fs::read_dir(DIR)
        .expect("tests/data/silhouettes")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 20,
        "expected the silhouette set, found {}",
        files.len()
    );
    let config = PlannerConfig::default();
    let mut ratios = Vec::new();
    for path in files {
        let name = path
            .file_name()
            .expect("file name")
            .to_string_lossy()
            .into_owned();
        let gray = image::open(&path).expect("png").to_luma8();
        let mask = isolate(&gray);
        let img = shell(&mask);
        let gripper = gripper_for(&mask);
        let c = shapes::centroid(&mask);
        let quick = plan_grasp(&img, c, &gripper, &config).expect("valid input");
        let full = plan_exhaustive(&img, c, &gripper, &config).expect("valid input");
        let deep_config = PlannerConfig {
            early_stop: false,
            ..config
        };
        let deep = plan_grasp(&img, c, &gripper, &deep_config).expect("valid input");
        let refine_config = PlannerConfig {
            refine: true,
            ..config
        };
        let refined = plan_grasp(&img, c, &gripper, &refine_config).expect("valid input");
        for g in quick
            .ranked
            .iter()
            .chain(&full.ranked)
            .chain(&deep.ranked)
            .chain(&refined.ranked)
        {
            check_grasp(&img, g, &gripper, &config).unwrap_or_else(|e| panic!("{name}: {e}"));
            let audit = verify_grasp(g, &mask, &gripper, &config).expect("valid grasp");
            assert!(
                audit.passed(),
                "{name}: {g:?} {:?}",
                audit.failures().collect::<Vec<_>>()
            );
        }
        // The exhaustive plan is the reference: nothing is better, and the
        // refinement reaches it.
        for plan in [&quick, &deep, &refined] {
            if let Some(g) = &plan.grasp {
                let f = full.grasp.expect("the reference finds what any plan finds");
                assert!(
                    f.cost <= g.cost + 1e-12,
                    "{name}: {} beats the reference {}",
                    g.cost,
                    f.cost
                );
            }
        }
        assert_eq!(
            refined.grasp.map(|g| g.cost),
            full.grasp.map(|g| g.cost),
            "{name}: the refinement ends at the reference's cost"
        );
        if let (Some(r), Some(q)) = (&refined.grasp, &quick.grasp) {
            assert!(r.cost <= q.cost, "{name}: the refinement is never costlier");
        }
        match (quick.grasp, full.grasp) {
            (Some(q), Some(f)) => {
                assert!(q.cost <= config.accept_cost);
                let d = deep.grasp.expect("a deeper plan keeps what it found");
                assert!(d.cost <= q.cost);
                // Costs near 0 make the ratio explode: floor at 0.01.
                let ratio = q.cost / f.cost.max(0.01);
                eprintln!(
                    "{name:22} early stop: level {} cost {:.3}; all 5 levels: {:.3}; \
                     exhaustive {:.3}; ratio early/exhaustive {ratio:.2}, \
                     level-5/exhaustive {:.2}",
                    q.level,
                    q.cost,
                    d.cost,
                    f.cost,
                    d.cost / f.cost.max(0.01)
                );
                ratios.push(ratio);
            }
            (None, None) => {
                // The reasons agree: whatever stopped the sampled candidates
                // beyond curvature also stops the reference's.
                let (q, f) = (quick.rejections(), full.rejections());
                let beyond_curvature = [
                    (q.too_wide, f.too_wide),
                    (q.too_narrow, f.too_narrow),
                    (q.collision, f.collision),
                    (q.no_opposite, f.no_opposite),
                ];
                let (top, _) = beyond_curvature
                    .iter()
                    .enumerate()
                    .max_by_key(|(_, (n, _))| *n)
                    .expect("four reasons");
                assert!(beyond_curvature[top].1 > 0, "{name}: {q:?} vs {f:?}");
                eprintln!("{name:22} no acceptable grasp; quadtree {q:?}; exhaustive {f:?}");
            }
            (None, Some(f)) => panic!(
                "{name}: quadtree found nothing but exhaustive has {f:?}; {:?}",
                quick.levels
            ),
            (Some(q), None) => panic!("{name}: only the quadtree found {q:?}"),
        }
    }
    assert!(!ratios.is_empty());
}
