//! The search pattern: where the arm looks when no part is in view at home.

use vgr_kinematics::WorldPose;

use vgr_servo::Envelope;

use crate::config::SearchConfig;

/// The search poses around `home`, in visiting order: square rings of
/// growing size (ring `r` holds the `8r` grid points at Chebyshev distance
/// `r`), each walked counter-clockwise from its `+x` side. Poses outside the
/// envelope are left out; home itself is not repeated.
pub fn search_poses(
    home: &WorldPose,
    config: &SearchConfig,
    envelope: &Envelope,
) -> Vec<WorldPose> {
    let mut poses = Vec::new();
    if !(config.step_mm.is_finite() && config.step_mm > 0.0) {
        return poses;
    }
    // Every point of ring `r` lies `r·step` from home along x or y; once
    // that is past the envelope's farthest side in both axes, this ring and
    // all larger ones lie outside it, so the walk stops (any ring count
    // costs at most the rings that can reach the envelope).
    let reach = (envelope.max.x - home.x)
        .max(home.x - envelope.min.x)
        .max(envelope.max.y - home.y)
        .max(home.y - envelope.min.y);
    for r in 1..=i64::from(config.rings) {
        if r as f64 * config.step_mm > reach {
            break;
        }
        for (i, j) in ring(r) {
            let pose = WorldPose::new(
                home.x + i as f64 * config.step_mm,
                home.y + j as f64 * config.step_mm,
                home.z,
                home.theta,
            );
            if envelope.contains(&pose) {
                poses.push(pose);
            }
        }
    }
    poses
}

/// Grid points at Chebyshev distance `r` from the origin, counter-clockwise
/// starting at `(r, 0)`.
fn ring(r: i64) -> Vec<(i64, i64)> {
    let mut points = Vec::with_capacity((8 * r) as usize);
    // Right side going up, top going left, left going down, bottom going right,
    // then back up the right side to just below the start.
    for j in 0..=r {
        points.push((r, j));
    }
    for i in (-r..r).rev() {
        points.push((i, r));
    }
    for j in (-r..r).rev() {
        points.push((-r, j));
    }
    for i in (-r + 1)..=r {
        points.push((i, -r));
    }
    for j in (-r + 1)..0 {
        points.push((r, j));
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_visit_each_grid_point_once() {
        for r in 1..5 {
            let pts = ring(r);
            assert_eq!(pts.len(), (8 * r) as usize);
            let mut sorted = pts.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), pts.len(), "duplicates in ring {r}");
            assert!(pts.iter().all(|&(i, j)| i.abs().max(j.abs()) == r));
            // Consecutive points are grid neighbours: the arm walks, never jumps.
            for w in pts.windows(2) {
                let (a, b) = (w[0], w[1]);
                assert!(
                    (a.0 - b.0).abs().max((a.1 - b.1).abs()) == 1,
                    "{a:?} -> {b:?}"
                );
            }
        }
    }

    #[test]
    fn poses_stay_inside_the_envelope() {
        let home = WorldPose::new(150.0, 0.0, 200.0, 0.0);
        let config = SearchConfig {
            step_mm: 60.0,
            rings: 2,
        };
        let envelope = crate::CellConfig::default_envelope();
        let poses = search_poses(&home, &config, &envelope);
        // x = 210 and 270 are outside: ring 1 loses its 3 poses at x = 210,
        // ring 2 its 2 at x = 210 and 5 at x = 270.
        assert_eq!(poses.len(), 24 - 10);
        assert!(poses.iter().all(|p| envelope.contains(p)));
        assert!(poses.iter().all(|p| p.z == 200.0 && p.theta == 0.0));
        assert!(
            search_poses(
                &home,
                &SearchConfig {
                    step_mm: 60.0,
                    rings: 0
                },
                &envelope
            )
            .is_empty()
        );
        assert!(
            search_poses(
                &home,
                &SearchConfig {
                    step_mm: f64::NAN,
                    rings: 2
                },
                &envelope
            )
            .is_empty()
        );
    }

    /// Issue 14, D6: 20,000 rings took 2.8 s to yield the 48 poses inside
    /// the envelope. Rings past the envelope are not walked.
    #[test]
    fn rings_past_the_envelope_are_not_walked() {
        let home = WorldPose::new(0.0, 0.0, 200.0, 0.0);
        let envelope = crate::CellConfig::default_envelope();
        let few = SearchConfig {
            step_mm: 60.0,
            rings: 8,
        };
        let many = SearchConfig {
            rings: 20_000,
            ..few
        };
        let all = search_poses(&home, &many, &envelope);
        assert_eq!(all, search_poses(&home, &few, &envelope));
        assert!(!all.is_empty());
        // The walk stopped at the first ring past the envelope: nothing the
        // envelope allows was left out, checked against a brute-force grid.
        let reach = 20_i64;
        let mut inside = 0;
        for i in -reach..=reach {
            for j in -reach..=reach {
                let p = WorldPose::new(i as f64 * 60.0, j as f64 * 60.0, 200.0, 0.0);
                if (i, j) != (0, 0) && envelope.contains(&p) {
                    inside += 1;
                }
            }
        }
        assert_eq!(all.len(), inside);
    }
}
