//! Inputs at the edges of what the types allow: never a panic.

use vgr_nn::{Dataset, Mlp, TrainConfig};

#[test]
fn sample_accessors_take_any_index() {
    let data = Dataset::from_rows(&[[0.0, 1.0], [1.0, 0.0]], &[[1.0], [0.5]]).expect("valid rows");
    assert_eq!(data.input(1), Some(&[1.0, 0.0][..]));
    assert_eq!(data.target(1), Some(&[0.5][..]));
    for i in [2, usize::MAX / 2, usize::MAX - 1, usize::MAX] {
        assert_eq!(data.input(i), None, "input({i})");
        assert_eq!(data.target(i), None, "target({i})");
    }
}

/// A saved model is data from outside: a file edited by hand or written by
/// another version must fail to load, not panic later in `forward`/`train`.
#[cfg(feature = "serde")]
#[test]
fn a_malformed_saved_model_is_refused_on_load() {
    let net = Mlp::new(&[3, 4, 2], 1).expect("valid sizes");
    let good = serde_json::to_value(&net).expect("serialises");
    let loaded: Mlp = serde_json::from_value(good.clone()).expect("round trip");
    assert_eq!(loaded, net);
    let edits: [(&str, serde_json::Value); 5] = [
        ("sizes", serde_json::json!([])),
        ("sizes", serde_json::json!([3])),
        ("sizes", serde_json::json!([3, 0, 2])),
        ("sizes", serde_json::json!([3, 5, 2])),
        ("params", serde_json::json!([0.5])),
    ];
    for (field, value) in edits {
        let mut bad = good.clone();
        bad[field] = value.clone();
        let result = serde_json::from_value::<Mlp>(bad);
        assert!(result.is_err(), "{field} = {value} loaded: {result:?}");
    }
    // Normalisation of the wrong width.
    let mut bad = good.clone();
    bad["input_norm"]["offset"] = serde_json::json!([0.0]);
    assert!(serde_json::from_value::<Mlp>(bad).is_err());
    // A loaded model still trains and runs.
    let data = Dataset::from_rows(&[[0.0, 0.1, 0.2]], &[[1.0, 2.0]]).expect("valid rows");
    let mut loaded = loaded;
    let config = TrainConfig {
        max_epochs: 2,
        ..TrainConfig::default()
    };
    assert!(loaded.train(&data, &config).is_ok());
    assert_eq!(loaded.forward(&[0.0; 3]).expect("runs").len(), 2);
}

/// Finite data whose spread overflows (±1e300: the variance is ∞) must not
/// give a zero normalisation scale, which `validate` forbids and which turns
/// every output into ∞ / NaN.
#[test]
fn normalisation_of_data_near_the_float_limit_stays_invertible() {
    use vgr_nn::Normalization;
    let rows = [1e300, 2.0, -1e300, 3.0, 5e299, 4.0];
    for norm in [
        Normalization::standard(&rows, 2).expect("finite rows"),
        Normalization::min_max(&rows, 2).expect("finite rows"),
    ] {
        assert!(
            norm.scale.iter().all(|&s| s.is_finite() && s > 0.0),
            "{norm:?}"
        );
        let mut net = Mlp::new(&[2, 3, 2], 4).expect("valid sizes");
        assert!(net.set_normalization(norm.clone(), norm).is_ok());
    }
    let xs = [[1e300, 0.0], [-1e300, 1.0], [0.0, 2.0]];
    let ys = [[1e300, 0.5], [-1e300, 0.25], [0.0, 0.0]];
    let data = Dataset::from_rows(&xs, &ys).expect("finite rows");
    let mut net = Mlp::new(&[2, 3, 2], 4).expect("valid sizes");
    let config = TrainConfig {
        max_epochs: 5,
        ..TrainConfig::default()
    };
    if net.train(&data, &config).is_ok() {
        assert!(net.validate().is_ok(), "{:?}", net.output_normalization());
        let y = net.forward(&[0.0, 1.0]).expect("runs");
        assert!(y.iter().all(|v| v.is_finite()), "{y:?}");
    }
}
