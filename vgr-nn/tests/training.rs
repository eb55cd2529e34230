//! Training behaviour against independently known answers.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vgr_nn::{Dataset, DeltaBarDelta, Mlp, NnError, TrainConfig, TrainMode};

/// A calibration-like problem: the inverse of a pinhole projection with an
/// off-axis camera and a 0.03 rad misalignment, sampled on a two-box plan
/// (inputs u, v, w in pixels, targets x, y, z in mm).
fn calibration_like(samples: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data = Dataset::new(3, 3).expect("widths");
    for i in 0..samples {
        let (x, y, z): (f64, f64, f64) = if i < samples * 2 / 3 {
            (
                rng.random_range(-25.4..25.4),
                rng.random_range(-19.05..19.05),
                rng.random_range(50.8..127.0),
            )
        } else {
            (
                rng.random_range(-9.5..9.5),
                rng.random_range(-9.5..9.5),
                rng.random_range(0.0..127.0),
            )
        };
        let depth = 150.0 + z;
        let a = 0.03f64;
        let (xr, yr) = (a.cos() * x - a.sin() * y, a.sin() * x + a.cos() * y);
        let input = [800.0 * (xr + 40.0) / depth, -800.0 * yr / depth, 1.5 * z];
        data.push(&input, &[x, y, z]).expect("finite");
    }
    data
}

fn smooth(x: &[f64; 3]) -> [f64; 3] {
    [
        x[0].sin() + 0.5 * x[1] * x[2],
        (1.5 * x[1]).cos() - x[0] * x[0],
        (0.5 * x[0] + x[2]).tanh() + 0.3 * x[1],
    ]
}

fn cube(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
        .collect()
}

#[test]
fn learns_xor() {
    let xs = [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]];
    let ys = [[0.0], [1.0], [1.0], [0.0]];
    let data = Dataset::from_rows(&xs, &ys).expect("rows");
    let mut net = Mlp::new(&[2, 4, 1], 11).expect("sizes");
    let report = net
        .train(
            &data,
            &TrainConfig {
                target_error: 0.05,
                max_epochs: 20_000,
                ..TrainConfig::default()
            },
        )
        .expect("trains");
    assert!(report.converged, "final error {}", report.final_error);
    for (x, y) in xs.iter().zip(&ys) {
        let out = net.forward(x).expect("input")[0];
        assert!((out - y[0]).abs() < 0.1, "xor{x:?} = {out}");
    }
}

#[test]
fn fits_a_smooth_3_to_3_function() {
    let xs = cube(600, 1);
    let ys: Vec<[f64; 3]> = xs.iter().map(smooth).collect();
    let data = Dataset::from_rows(&xs, &ys).expect("rows");
    let mut net = Mlp::new(&[3, 25, 3], 2).expect("sizes");
    let report = net
        .train(
            &data,
            &TrainConfig {
                target_error: 0.02,
                ..TrainConfig::default()
            },
        )
        .expect("trains");
    assert!(report.converged, "final error {}", report.final_error);
    assert_eq!(report.history.len(), report.epochs + 1);
    // Held-out points: within 0.05 (raw units; every output spans ≥ 1.5).
    let mut ws = net.workspace();
    let mut out = [0.0; 3];
    let mut worst_rms = 0.0f64;
    let test = cube(300, 99);
    let mut sse = 0.0;
    for x in &test {
        net.forward_into(x, &mut ws, &mut out).expect("input");
        let y = smooth(x);
        sse += out
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>();
    }
    worst_rms = worst_rms.max((sse / (3.0 * test.len() as f64)).sqrt());
    assert!(worst_rms < 0.05, "held-out RMS {worst_rms}");
}

#[test]
fn online_mode_fits_the_calibration_problem() {
    let data = calibration_like(600, 3);
    let mut net = Mlp::new(&[3, 25, 3], 1).expect("sizes");
    let report = net
        .train(
            &data,
            &TrainConfig {
                mode: TrainMode::Online,
                momentum: 0.0,
                delta_bar_delta: None,
                max_epochs: 200,
                ..TrainConfig::default()
            },
        )
        .expect("trains");
    assert!(report.converged, "final error {}", report.final_error);
}

/// Jacobs' rule pays off: fewer epochs to the thesis' 0.02 than momentum
/// alone with the same η and α.
#[test]
fn delta_bar_delta_beats_momentum_alone() {
    let data = calibration_like(500, 4);
    let dbd = TrainConfig::default();
    let momentum = TrainConfig {
        delta_bar_delta: None,
        ..dbd
    };
    let mut a = Mlp::new(&[3, 25, 3], 1).expect("sizes");
    let mut b = a.clone();
    let with = a.train(&data, &dbd).expect("trains");
    let without = b.train(&data, &momentum).expect("trains");
    assert!(with.converged && without.converged);
    assert!(
        2 * with.epochs < without.epochs,
        "delta-bar-delta {} epochs vs momentum {}",
        with.epochs,
        without.epochs
    );
}

#[test]
fn training_is_deterministic() {
    let data = calibration_like(200, 5);
    let config = TrainConfig {
        mode: TrainMode::Online,
        max_epochs: 5,
        target_error: 0.0,
        ..TrainConfig::default()
    };
    let mut a = Mlp::new(&[3, 7, 3], 9).expect("sizes");
    let mut b = Mlp::new(&[3, 7, 3], 9).expect("sizes");
    assert_eq!(a.train(&data, &config), b.train(&data, &config));
    assert_eq!(a, b);
}

#[test]
fn bad_training_input_is_a_typed_error() {
    let mut net = Mlp::new(&[3, 4, 3], 0).expect("sizes");
    let empty = Dataset::new(3, 3).expect("widths");
    assert_eq!(
        net.train(&empty, &TrainConfig::default()),
        Err(NnError::EmptyDataset)
    );
    let narrow = Dataset::from_rows(&[[1.0, 2.0]], &[[1.0, 2.0, 3.0]]).expect("rows");
    assert!(matches!(
        net.train(&narrow, &TrainConfig::default()),
        Err(NnError::DimensionMismatch { .. })
    ));
    let mut data = Dataset::new(3, 3).expect("widths");
    assert!(matches!(
        data.push(&[1.0, f64::NAN, 0.0], &[0.0; 3]),
        Err(NnError::NotFinite { index: 1, .. })
    ));
    data.push(&[1.0, 2.0, 3.0], &[0.0; 3]).expect("finite");
    for config in [
        TrainConfig {
            learning_rate: f64::NAN,
            ..TrainConfig::default()
        },
        TrainConfig {
            momentum: 1.0,
            ..TrainConfig::default()
        },
        TrainConfig {
            target_error: f64::INFINITY,
            ..TrainConfig::default()
        },
        TrainConfig {
            delta_bar_delta: Some(DeltaBarDelta {
                decay: -0.1,
                ..DeltaBarDelta::default()
            }),
            ..TrainConfig::default()
        },
    ] {
        assert!(matches!(
            net.train(&data, &config),
            Err(NnError::InvalidConfig { .. })
        ));
    }
    assert!(matches!(
        Mlp::new(&[3, 0, 3], 0),
        Err(NnError::InvalidLayers { .. })
    ));
    assert!(Dataset::new(0, 3).is_err());
}

#[test]
fn a_runaway_learning_rate_is_reported_and_the_weights_restored() {
    let data = calibration_like(50, 6);
    let mut net = Mlp::new(&[3, 5, 3], 0).expect("sizes");
    let before = net.clone();
    let result = net.train(
        &data,
        &TrainConfig {
            learning_rate: 1e150,
            delta_bar_delta: None,
            max_epochs: 50,
            ..TrainConfig::default()
        },
    );
    assert!(
        matches!(result, Err(NnError::Diverged { .. })),
        "{result:?}"
    );
    assert_eq!(net, before);
}

#[cfg(feature = "serde")]
#[test]
fn a_trained_model_survives_json() {
    let data = calibration_like(100, 7);
    let mut net = Mlp::new(&[3, 6, 3], 4).expect("sizes");
    net.train(
        &data,
        &TrainConfig {
            max_epochs: 20,
            ..TrainConfig::default()
        },
    )
    .expect("trains");
    let json = serde_json::to_string(&net).expect("serialise");
    let back: Mlp = serde_json::from_str(&json).expect("deserialise");
    back.validate().expect("valid");
    let x = [300.0, 20.0, 80.0];
    // serde_json parses floats to within an ulp, not always exactly.
    let (a, b) = (
        net.forward(&x).expect("input"),
        back.forward(&x).expect("input"),
    );
    assert!(
        a.iter()
            .zip(&b)
            .all(|(p, q)| (p - q).abs() < 1e-9 * (1.0 + p.abs()))
    );
    assert_eq!(back.sizes(), net.sizes());
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// Any config and any small dataset: a report or a typed error,
        /// never a panic, and a report's history is consistent.
        #[test]
        fn train_never_panics(
            lr in proptest::num::f64::ANY,
            momentum in -0.5..1.5f64,
            target in -1.0..1.0f64,
            online in any::<bool>(),
            rows in proptest::collection::vec(proptest::collection::vec(-1e3..1e3f64, 4), 1..8),
        ) {
            let xs: Vec<[f64; 2]> = rows.iter().map(|r| [r[0], r[1]]).collect();
            let ys: Vec<[f64; 2]> = rows.iter().map(|r| [r[2], r[3]]).collect();
            let data = Dataset::from_rows(&xs, &ys).expect("finite rows");
            let mut net = Mlp::new(&[2, 3, 2], 0).expect("sizes");
            let config = TrainConfig {
                learning_rate: lr,
                momentum,
                target_error: target,
                mode: if online { TrainMode::Online } else { TrainMode::Batch },
                max_epochs: 20,
                ..TrainConfig::default()
            };
            if let Ok(report) = net.train(&data, &config) {
                prop_assert_eq!(report.history.len(), report.epochs + 1);
                prop_assert_eq!(report.converged, report.final_error <= target);
                prop_assert!(report.epochs <= 20);
            }
        }
    }
}
