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

/// Issue 14, D9: a 112-byte model file claiming sizes [16383, 16384] cost
/// 2 GiB and seconds before it was refused, because validation built the
/// network to count its parameters. The count is now arithmetic: the file is
/// refused for its parameter count before anything is allocated.
#[cfg(feature = "serde")]
#[test]
fn a_model_file_claiming_a_huge_network_is_refused_without_building_it() {
    let text = r#"{"sizes":[16383,16384],"params":[],"input_norm":{"offset":[],"scale":[]},"output_norm":{"offset":[],"scale":[]}}"#;
    assert!(text.len() < 130);
    let err = serde_json::from_str::<Mlp>(text).expect_err("refused");
    let message = err.to_string();
    assert!(
        message.contains("parameters") && message.contains("268435456"),
        "{message}"
    );
    // Beyond the bound it is refused as too many parameters.
    let text = r#"{"sizes":[65536,65536],"params":[],"input_norm":{"offset":[],"scale":[]},"output_norm":{"offset":[],"scale":[]}}"#;
    let message = serde_json::from_str::<Mlp>(text)
        .expect_err("refused")
        .to_string();
    assert!(message.contains("too many parameters"), "{message}");
}

/// Issue 14, D11: `forward` checked its inputs but not its outputs, so
/// finite inputs near f64::MAX gave `Ok([-inf])`.
#[test]
fn finite_inputs_that_overflow_are_an_error_not_an_infinite_output() {
    let net = Mlp::new(&[3, 1], 1).expect("valid sizes");
    let result = net.forward(&[f64::MAX; 3]);
    assert!(
        matches!(
            result,
            Err(vgr_nn::NnError::NotFinite { what: "output", .. })
        ),
        "{result:?}"
    );
    // Ordinary inputs still work.
    assert!(
        net.forward(&[1.0, 2.0, 3.0])
            .is_ok_and(|y| y[0].is_finite())
    );
}

/// Issue 14, D11: `standard` gave an infinite offset for a dozen values near
/// f64::MAX (the mean's sum overflowed); `set_normalization` took a scale of
/// 5e-324, after which `forward` returned −∞.
#[test]
fn normalisations_stay_finite_and_degenerate_scales_are_refused() {
    let n = vgr_nn::Normalization::standard(&[f64::MAX; 12], 1).expect("finite data");
    assert!(n.offset[0].is_finite() && n.scale[0].is_finite(), "{n:?}");
    assert!((n.offset[0] / f64::MAX - 1.0).abs() < 1e-12, "{n:?}");
    // Mixed signs at the extremes: mean 0.
    let mixed: Vec<f64> = (0..12)
        .map(|i| if i % 2 == 0 { f64::MAX } else { -f64::MAX })
        .collect();
    let n = vgr_nn::Normalization::standard(&mixed, 1).expect("finite data");
    assert!(
        n.offset[0].abs() < 1e300 && n.scale[0].is_finite() && n.scale[0] > 0.0,
        "{n:?}"
    );
    // Ordinary data: the exact mean.
    let n = vgr_nn::Normalization::standard(&[1.0, 2.0, 3.0, 6.0], 1).expect("finite data");
    assert_eq!(n.offset[0], 3.0);

    let mut net = Mlp::new(&[3, 1], 1).expect("valid sizes");
    for tiny in [5e-324, 0.0, -1e-310] {
        let output = vgr_nn::Normalization {
            offset: vec![0.0],
            scale: vec![tiny],
        };
        let result = net.set_normalization(vgr_nn::Normalization::identity(3), output);
        assert!(
            matches!(
                result,
                Err(vgr_nn::NnError::DegenerateScale { index: 0, .. })
            ),
            "{tiny}: {result:?}"
        );
    }
    assert!(
        net.forward(&[0.1, 0.2, 0.3])
            .is_ok_and(|y| y[0].is_finite())
    );
}
