//! Inputs at the edges of what the types allow: never a panic.

use vgr_nn::Dataset;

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
