//! The fastest and the median of many single timed calls, printed beside
//! criterion's figures: on a shared machine criterion's wall-clock means
//! include time the process spent descheduled, and a single call here is far
//! shorter than a scheduler slice, so the fastest call is close to the cost
//! on an idle core.

use std::time::{Duration, Instant};

/// Prints the fastest and the median of `runs` single timed calls of `f`.
pub fn fastest_of(name: &str, runs: usize, mut f: impl FnMut()) {
    let mut times: Vec<Duration> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed()
        })
        .collect();
    times.sort_unstable();
    eprintln!(
        "{name:<40} fastest {:>9.1?}  median {:>9.1?} ({runs} single calls)",
        times[0],
        times[times.len() / 2]
    );
}
