//! The main job's table, shared by `sorting_cell` and `replay`.

use vgr::cell::{Grade, PartRecord};

/// Prints the main job's table (one row per part: name, truth, compactness,
/// grade, correct?, positioning moves, grasp cost and level, outcome,
/// simulated seconds) and its totals.
pub fn print_table(rows: &[(String, Grade, PartRecord)]) {
    println!();
    println!(
        "{:<3} {:<28} {:<7} {:>7} {:<7} {:<4} {:>4} {:>6} {:>3} {:<22} {:>6}",
        "#", "part", "truth", "compact", "decided", "ok", "pos", "cost", "lvl", "outcome", "sim s"
    );
    let mut correct = 0;
    let mut sorted = 0;
    let mut grasped = 0;
    let mut time = 0.0;
    let mut iterations = Vec::new();
    for (i, (name, truth, r)) in rows.iter().enumerate() {
        iterations.extend(r.positioning_iterations());
        let ok = r.grade.map(|d| d == *truth);
        if ok == Some(true) && r.outcome.is_sorted() {
            correct += 1;
        }
        if r.outcome.is_sorted() {
            sorted += 1;
        }
        let attempt = r.successful_attempt();
        if attempt.is_some() {
            grasped += 1;
        }
        time += r.time_s.unwrap_or(0.0);
        println!(
            "{:<3} {:<28} {:<7} {:>7} {:<7} {:<4} {:>4} {:>6} {:>3} {:<22} {:>6.1}",
            i + 1,
            name,
            truth.as_str(),
            r.compactness.map_or("-".into(), |c| format!("{c:.3}")),
            r.grade.map_or("-", |d| d.as_str()),
            match ok {
                Some(true) => "yes",
                Some(false) => "NO",
                None => "-",
            },
            r.positioning_iterations()
                .map_or("-".into(), |n| n.to_string()),
            attempt.map_or("-".into(), |a| format!("{:.3}", a.cost)),
            attempt.map_or("-".into(), |a| a.level.to_string()),
            format!(
                "{}{}",
                r.outcome.label(),
                if r.attempts.len() > 1 { " (retry)" } else { "" }
            ),
            r.time_s.unwrap_or(f64::NAN)
        );
        if !r.outcome.is_sorted() {
            println!("      {}; the part: {}", r.outcome, r.fate);
        }
    }
    let n = rows.len().max(1) as f64;
    println!();
    println!(
        "sorting accuracy {}/{} ({:.0} %), grasp success {}/{} ({:.0} %), sorted {}/{}, mean cycle {:.1} s simulated",
        correct,
        rows.len(),
        100.0 * correct as f64 / n,
        grasped,
        rows.len(),
        100.0 * grasped as f64 / n,
        sorted,
        rows.len(),
        time / n
    );
    if !iterations.is_empty() {
        let mean = iterations.iter().sum::<usize>() as f64 / iterations.len() as f64;
        iterations.sort_unstable();
        println!(
            "positioning: mean {mean:.2} moves, median {}, max {} (computed move included)",
            iterations[iterations.len() / 2],
            iterations[iterations.len() - 1]
        );
    }
}
