//! A small dense neural network: sigmoid hidden layers, linear input and
//! output, backpropagation with momentum and delta-bar-delta learning rates
//! (thesis §6.1). No robotics in it.
//!
//! ```
//! use vgr_nn::{Dataset, Mlp, TrainConfig};
//! // Learn y = sin(x) on [−2, 2].
//! let xs: Vec<[f64; 1]> = (0..41).map(|i| [f64::from(i) / 10.0 - 2.0]).collect();
//! let ys: Vec<[f64; 1]> = xs.iter().map(|x| [x[0].sin()]).collect();
//! let data = Dataset::from_rows(&xs, &ys)?;
//! let mut net = Mlp::new(&[1, 10, 1], 1)?;
//! let report = net.train(&data, &TrainConfig::default())?;
//! assert!(report.converged);
//! let y = net.forward(&[0.5])?;
//! assert!((y[0] - 0.5f64.sin()).abs() < 0.1);
//! # Ok::<(), vgr_nn::NnError>(())
//! ```

mod dataset;
mod error;
mod mlp;
mod train;

pub use dataset::Dataset;
pub use error::NnError;
pub use mlp::{MAX_PARAMETERS, Mlp, Normalization, Scratch, sigmoid};
pub use train::{DeltaBarDelta, TrainConfig, TrainMode, TrainReport};

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
