//! Wall-clock median for the Table 6 printouts of `benches/grasp_levels.rs`
//! and `examples/planner_levels.rs` (criterion's own numbers are separate).

use std::time::Instant;

/// Median wall time of `runs` calls of `f`, µs.
pub fn median_us(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}
