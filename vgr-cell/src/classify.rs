//! The roundness classifier of §8.3: compactness (Eq. 43) against a threshold.

use crate::config::ClassifierConfig;

/// What the cell decided about a part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Grade {
    /// Round enough: an intact cup, placed in the accept bin (right).
    Accept,
    /// Not round: a crushed cup or a contaminant, placed in the reject bin (left).
    Reject,
}

impl Grade {
    /// "accept" or "reject".
    pub fn as_str(&self) -> &'static str {
        match self {
            Grade::Accept => "accept",
            Grade::Reject => "reject",
        }
    }
}

impl std::fmt::Display for Grade {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Accepts a part whose compactness p²/(4πA) is at most the configured
/// maximum. A compactness below 1 cannot come from a real shape but does from
/// a digitised circle's perimeter estimate, so it counts as round; a
/// non-finite one (a degenerate blob) is rejected.
pub fn classify(compactness: f64, config: &ClassifierConfig) -> Grade {
    if compactness.is_finite() && compactness <= config.max_compactness {
        Grade::Accept
    } else {
        Grade::Reject
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    /// Compactness of an ellipse with semi-axes a, b (Ramanujan's perimeter).
    fn ellipse_compactness(a: f64, b: f64) -> f64 {
        let h = ((a - b) / (a + b)).powi(2);
        let p = PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()));
        p * p / (4.0 * PI * PI * a * b)
    }

    #[test]
    fn circles_and_mild_ovals_pass_squares_and_slivers_fail() {
        let c = ClassifierConfig::default();
        assert_eq!(classify(ellipse_compactness(30.0, 30.0), &c), Grade::Accept);
        // A cup squeezed to a 10 % oval: compactness ≈ 1.01.
        assert_eq!(classify(ellipse_compactness(33.0, 30.0), &c), Grade::Accept);
        // A square: 16 s² / (4π s²) = 4/π ≈ 1.27.
        assert_eq!(classify(4.0 / PI, &c), Grade::Reject);
        // A flattened cup, 3:1.
        assert_eq!(classify(ellipse_compactness(45.0, 15.0), &c), Grade::Reject);
        assert_eq!(classify(f64::NAN, &c), Grade::Reject);
        assert_eq!(classify(0.97, &c), Grade::Accept);
    }

    #[test]
    fn the_threshold_is_inclusive() {
        let c = ClassifierConfig {
            max_compactness: 1.2,
        };
        assert_eq!(classify(1.2, &c), Grade::Accept);
        assert_eq!(classify(1.2 + 1e-12, &c), Grade::Reject);
    }
}
