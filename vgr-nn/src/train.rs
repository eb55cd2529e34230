//! Backpropagation training (thesis §6.1): gradient descent with momentum
//! (Eq. 41) and, optionally, Jacobs' (1988) delta-bar-delta per-weight
//! learning rates, online or in batch.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::dataset::Dataset;
use crate::error::{NnError, ensure_len};
use crate::mlp::{Mlp, Normalization};

/// When the weights change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TrainMode {
    /// After every sample, visiting the samples in a seeded random order
    /// each epoch.
    Online,
    /// Once per epoch, along the mean gradient over all samples.
    #[default]
    Batch,
}

/// Jacobs' delta-bar-delta rule: every weight has its own learning rate,
/// grown by `increment` while its gradient keeps the sign of the running
/// average `δ̄ ← (1 − smoothing)·δ + smoothing·δ̄`, and multiplied by
/// `1 − decay` when the sign flips.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DeltaBarDelta {
    /// κ: additive rate increase per agreeing step.
    pub increment: f64,
    /// φ: fraction of the rate removed on a sign flip, in `[0, 1)`.
    pub decay: f64,
    /// θ: weight of the old average in `δ̄`, in `[0, 1)`.
    pub smoothing: f64,
    /// Upper bound on any weight's rate (keeps a long agreeing run finite).
    pub max_rate: f64,
}

impl Default for DeltaBarDelta {
    /// κ = 0.05, φ = 0.3, θ = 0.7, rates capped at 10: tuned on the
    /// calibration problem in batch mode (mean gradient), where they reach
    /// the thesis' 0.02 in about 250 epochs against about 3500 for momentum
    /// alone.
    fn default() -> Self {
        Self {
            increment: 0.05,
            decay: 0.3,
            smoothing: 0.7,
            max_rate: 10.0,
        }
    }
}

/// How to train.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrainConfig {
    /// η, the (initial) learning rate; 0.15 in the thesis.
    pub learning_rate: f64,
    /// α of Eq. 41, in `[0, 1)`.
    pub momentum: f64,
    /// Per-weight adaptive rates; `None` for a fixed `learning_rate`.
    pub delta_bar_delta: Option<DeltaBarDelta>,
    /// Online or batch updates.
    pub mode: TrainMode,
    /// Stop once the RMS error over the dataset, in normalised output units,
    /// is at most this (the thesis reached 0.02).
    pub target_error: f64,
    /// Stop after this many epochs at the latest.
    pub max_epochs: usize,
    /// Fit the normalisation to the data before training (every input and
    /// output standardised to zero mean and unit standard deviation, see
    /// [`Normalization::standard`]); otherwise keep the model's own.
    pub normalize: bool,
    /// Seed of the sample order in online mode.
    pub shuffle_seed: u64,
}

impl Default for TrainConfig {
    /// η = 0.15 (thesis), α = 0.5, default delta-bar-delta, batch mode,
    /// target 0.02, at most 20 000 epochs, normalisation fitted to the data.
    fn default() -> Self {
        Self {
            learning_rate: 0.15,
            momentum: 0.5,
            delta_bar_delta: Some(DeltaBarDelta::default()),
            mode: TrainMode::Batch,
            target_error: 0.02,
            max_epochs: 20_000,
            normalize: true,
            shuffle_seed: 0,
        }
    }
}

/// What training did.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrainReport {
    /// RMS error (normalised output units) after `i` epochs, `history[0]`
    /// before any training: the convergence profile of Fig. 19.
    pub history: Vec<f64>,
    /// Epochs of weight updates performed.
    pub epochs: usize,
    /// The RMS error when training stopped.
    pub final_error: f64,
    /// True when `final_error <= target_error`.
    pub converged: bool,
}

fn positive(name: &'static str, value: f64) -> Result<(), NnError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(NnError::InvalidConfig {
            name,
            reason: format!("must be positive and finite, got {value}"),
        })
    }
}

fn fraction(name: &'static str, value: f64) -> Result<(), NnError> {
    if (0.0..1.0).contains(&value) {
        Ok(())
    } else {
        Err(NnError::InvalidConfig {
            name,
            reason: format!("must be in [0, 1), got {value}"),
        })
    }
}

impl TrainConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), NnError> {
        positive("learning_rate", self.learning_rate)?;
        fraction("momentum", self.momentum)?;
        if !(self.target_error.is_finite() && self.target_error >= 0.0) {
            return Err(NnError::InvalidConfig {
                name: "target_error",
                reason: format!("must be finite and non-negative, got {}", self.target_error),
            });
        }
        if let Some(dbd) = &self.delta_bar_delta {
            if !(dbd.increment.is_finite() && dbd.increment >= 0.0) {
                return Err(NnError::InvalidConfig {
                    name: "delta_bar_delta.increment",
                    reason: format!("must be finite and non-negative, got {}", dbd.increment),
                });
            }
            fraction("delta_bar_delta.decay", dbd.decay)?;
            fraction("delta_bar_delta.smoothing", dbd.smoothing)?;
            positive("delta_bar_delta.max_rate", dbd.max_rate)?;
        }
        Ok(())
    }
}

/// Per-weight optimiser state: last step (momentum), rate and `δ̄`.
struct Optimiser {
    momentum: f64,
    dbd: Option<DeltaBarDelta>,
    steps: Vec<f64>,
    rates: Vec<f64>,
    bars: Vec<f64>,
}

impl Optimiser {
    fn new(n: usize, config: &TrainConfig) -> Self {
        Self {
            momentum: config.momentum,
            dbd: config.delta_bar_delta,
            steps: vec![0.0; n],
            rates: vec![config.learning_rate; n],
            bars: vec![0.0; n],
        }
    }

    /// One update along `grad` (`∂E/∂w`), Eq. 41 with per-weight rates.
    fn update(&mut self, params: &mut [f64], grad: &[f64]) {
        if let Some(dbd) = self.dbd {
            for ((rate, bar), &g) in self.rates.iter_mut().zip(&mut self.bars).zip(grad) {
                let agreement = *bar * g;
                if agreement > 0.0 {
                    *rate = (*rate + dbd.increment).min(dbd.max_rate);
                } else if agreement < 0.0 {
                    *rate *= 1.0 - dbd.decay;
                }
                *bar = (1.0 - dbd.smoothing) * g + dbd.smoothing * *bar;
            }
        }
        for (((w, step), &rate), &g) in params
            .iter_mut()
            .zip(&mut self.steps)
            .zip(&self.rates)
            .zip(grad)
        {
            *step = self.momentum * *step - rate * g;
            *w += *step;
        }
    }
}

impl Mlp {
    /// Trains the network on `data` by backpropagation until the RMS error
    /// (normalised output units) reaches `config.target_error` or
    /// `config.max_epochs` epochs have run.
    ///
    /// On divergence (non-finite error) the weights are restored and
    /// `Diverged` is returned.
    ///
    /// ```
    /// use vgr_nn::{Dataset, Mlp, TrainConfig};
    /// let xs: Vec<[f64; 1]> = (0..21).map(|i| [f64::from(i) / 10.0 - 1.0]).collect();
    /// let ys: Vec<[f64; 1]> = xs.iter().map(|x| [x[0] * x[0]]).collect();
    /// let data = Dataset::from_rows(&xs, &ys)?;
    /// let mut net = Mlp::new(&[1, 8, 1], 3)?;
    /// let report = net.train(&data, &TrainConfig { target_error: 0.02, ..TrainConfig::default() })?;
    /// assert!(report.converged && report.final_error <= 0.02);
    /// # Ok::<(), vgr_nn::NnError>(())
    /// ```
    pub fn train(&mut self, data: &Dataset, config: &TrainConfig) -> Result<TrainReport, NnError> {
        config.validate()?;
        data.validate()?;
        ensure_len("dataset inputs", self.input_width(), data.input_width())?;
        ensure_len("dataset targets", self.output_width(), data.output_width())?;
        let backup = self.clone();
        let result = self.train_inner(data, config);
        if result.is_err() {
            *self = backup;
        }
        result
    }

    fn train_inner(
        &mut self,
        data: &Dataset,
        config: &TrainConfig,
    ) -> Result<TrainReport, NnError> {
        let (n_in, n_out, n) = (self.input_width(), self.output_width(), data.len());
        if config.normalize {
            let input = Normalization::standard(data.inputs(), n_in)?;
            let output = Normalization::standard(data.targets(), n_out)?;
            self.set_normalization_unchecked(input, output);
        }
        let mut inputs = vec![0.0; data.inputs().len()];
        let mut targets = vec![0.0; data.targets().len()];
        for (raw, out) in data
            .inputs()
            .chunks_exact(n_in)
            .zip(inputs.chunks_exact_mut(n_in))
        {
            self.input_normalization().apply(raw, out);
        }
        for (raw, out) in data
            .targets()
            .chunks_exact(n_out)
            .zip(targets.chunks_exact_mut(n_out))
        {
            self.output_normalization().apply(raw, out);
        }
        let samples = Samples {
            inputs: &inputs,
            targets: &targets,
            n_in,
            n_out,
        };

        let n_params = self.parameters().len();
        let mut optimiser = Optimiser::new(n_params, config);
        let mut grad = vec![0.0; n_params];
        let mut ws = self.workspace();
        let mut history = Vec::with_capacity(config.max_epochs.min(100_000) + 1);
        let mut order: Vec<usize> = (0..n).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(config.shuffle_seed);
        let denominator = (n * n_out) as f64;
        let mut epochs = 0;
        let final_error = loop {
            let error = match config.mode {
                // The gradient pass measures the current error for free.
                TrainMode::Batch => {
                    grad.fill(0.0);
                    (self.gradient_sum(&samples, &mut ws, &mut grad) / denominator).sqrt()
                }
                TrainMode::Online => (self.squared_error(&samples, &mut ws) / denominator).sqrt(),
            };
            if !error.is_finite() {
                return Err(NnError::Diverged { epoch: epochs });
            }
            history.push(error);
            if error <= config.target_error || epochs >= config.max_epochs {
                break error;
            }
            match config.mode {
                TrainMode::Batch => {
                    let inv_n = 1.0 / n as f64;
                    grad.iter_mut().for_each(|g| *g *= inv_n);
                    optimiser.update(self.params_mut(), &grad);
                }
                TrainMode::Online => {
                    order.shuffle(&mut rng);
                    for &i in &order {
                        grad.fill(0.0);
                        samples.load(i, &mut ws.activations);
                        self.accumulate_gradient(samples.target(i), &mut ws, &mut grad);
                        optimiser.update(self.params_mut(), &grad);
                    }
                }
            }
            epochs += 1;
        };
        Ok(TrainReport {
            history,
            epochs,
            final_error,
            converged: final_error <= config.target_error,
        })
    }

    /// Adds the summed gradient over all samples to `grad`; returns the
    /// summed squared error.
    fn gradient_sum(
        &self,
        samples: &Samples<'_>,
        ws: &mut crate::Scratch,
        grad: &mut [f64],
    ) -> f64 {
        (0..samples.len())
            .map(|i| {
                samples.load(i, &mut ws.activations);
                self.accumulate_gradient(samples.target(i), ws, grad)
            })
            .sum()
    }

    /// The summed squared error over all samples.
    fn squared_error(&self, samples: &Samples<'_>, ws: &mut crate::Scratch) -> f64 {
        let total = ws.activations.len();
        (0..samples.len())
            .map(|i| {
                samples.load(i, &mut ws.activations);
                self.propagate(&mut ws.activations);
                ws.activations[total - samples.n_out..]
                    .iter()
                    .zip(samples.target(i))
                    .map(|(y, t)| (y - t) * (y - t))
                    .sum::<f64>()
            })
            .sum()
    }
}

/// Normalised training rows.
struct Samples<'a> {
    inputs: &'a [f64],
    targets: &'a [f64],
    n_in: usize,
    n_out: usize,
}

impl Samples<'_> {
    fn len(&self) -> usize {
        self.inputs.len() / self.n_in
    }

    fn load(&self, i: usize, activations: &mut [f64]) {
        activations[..self.n_in].copy_from_slice(&self.inputs[i * self.n_in..(i + 1) * self.n_in]);
    }

    fn target(&self, i: usize) -> &[f64] {
        &self.targets[i * self.n_out..(i + 1) * self.n_out]
    }
}
