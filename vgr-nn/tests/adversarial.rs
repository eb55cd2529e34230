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
