//! The network: dense layers, sigmoid hidden units, linear input and output
//! (thesis Eqs. 38–40), with the input/output normalisation it was trained
//! with.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{NnError, ensure_all_finite, ensure_len};

/// A per-component affine map `normalised = (raw − offset) · scale`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Normalization {
    /// Subtracted from each raw component.
    pub offset: Vec<f64>,
    /// Multiplies each centred component (never zero).
    pub scale: Vec<f64>,
}

impl Normalization {
    /// The identity map on `width` components.
    pub fn identity(width: usize) -> Self {
        Self {
            offset: vec![0.0; width],
            scale: vec![1.0; width],
        }
    }

    /// The map taking each component's `[min, max]` over `rows` (row-major,
    /// `width` wide) onto `[−1, 1]`; a constant component is only centred.
    pub fn min_max(rows: &[f64], width: usize) -> Result<Self, NnError> {
        if width == 0 || rows.is_empty() {
            return Err(NnError::EmptyDataset);
        }
        ensure_len("rows (flat)", rows.len() / width * width, rows.len())?;
        ensure_all_finite("rows", rows)?;
        let mut lo = vec![f64::INFINITY; width];
        let mut hi = vec![f64::NEG_INFINITY; width];
        for row in rows.chunks_exact(width) {
            for ((l, h), &x) in lo.iter_mut().zip(hi.iter_mut()).zip(row) {
                *l = l.min(x);
                *h = h.max(x);
            }
        }
        // Halves first: `h − l` and `l + h` overflow for data near ±f64::MAX.
        let offset = lo.iter().zip(&hi).map(|(l, h)| 0.5 * l + 0.5 * h).collect();
        let scale = lo
            .iter()
            .zip(&hi)
            .map(|(l, h)| {
                let half = 0.5 * h - 0.5 * l;
                if half > f64::EPSILON * (l.abs() + h.abs()).max(1.0) {
                    1.0 / half
                } else {
                    1.0
                }
            })
            .collect();
        Ok(Self { offset, scale })
    }

    /// The map giving each component of `rows` (row-major, `width` wide)
    /// zero mean and unit standard deviation; a constant component is only
    /// centred.
    pub fn standard(rows: &[f64], width: usize) -> Result<Self, NnError> {
        if width == 0 || rows.is_empty() {
            return Err(NnError::EmptyDataset);
        }
        ensure_len("rows (flat)", rows.len() / width * width, rows.len())?;
        ensure_all_finite("rows", rows)?;
        let n = (rows.len() / width) as f64;
        let mut mean = vec![0.0; width];
        for row in rows.chunks_exact(width) {
            mean.iter_mut().zip(row).for_each(|(m, &x)| *m += x / n);
        }
        if mean.iter().any(|m| !m.is_finite()) {
            // Summing x/n overflows to ∞ for a dozen values near f64::MAX;
            // a running mean, m += x/k − m/k, cannot (each term is at most
            // |x|/k). Only then, so ordinary data keep their exact sums.
            mean.fill(0.0);
            for (k, row) in rows.chunks_exact(width).enumerate() {
                let k = (k + 1) as f64;
                mean.iter_mut()
                    .zip(row)
                    .for_each(|(m, &x)| *m += x / k - *m / k);
            }
        }
        let mut var = vec![0.0; width];
        for row in rows.chunks_exact(width) {
            for ((v, &x), &m) in var.iter_mut().zip(row).zip(&mean) {
                *v += (x - m) * (x - m) / n;
            }
        }
        let scale = var
            .iter()
            .zip(&mean)
            .enumerate()
            .map(|(k, (&v, &m))| {
                // Finite data near ±f64::MAX overflow the variance to ∞,
                // whose reciprocal, a zero scale, would make the map
                // singular: then measure the spread in units of the largest
                // magnitude.
                let (sd, unit) = if v.is_finite() {
                    (v.sqrt(), 1.0)
                } else {
                    let column = || rows.iter().skip(k).step_by(width);
                    let unit = column().fold(0f64, |u, x| u.max(x.abs()));
                    let v = column()
                        .map(|&x| (x / unit - m / unit).powi(2) / n)
                        .sum::<f64>();
                    (unit * v.sqrt(), unit)
                };
                // A constant component is only centred.
                if sd.is_nan() || sd <= f64::EPSILON * m.abs().max(1.0) {
                    return 1.0;
                }
                let inv = 1.0 / sd;
                // sd itself can round to ∞ within a factor 2 of f64::MAX.
                if inv > 0.0 && inv.is_finite() {
                    inv
                } else {
                    0.5 / unit
                }
            })
            .collect();
        Ok(Self {
            offset: mean,
            scale,
        })
    }

    /// Number of components.
    pub fn width(&self) -> usize {
        self.offset.len()
    }

    fn validate(&self, width: usize, what: &'static str) -> Result<(), NnError> {
        ensure_len(what, width, self.offset.len())?;
        ensure_len(what, width, self.scale.len())?;
        ensure_all_finite(what, &self.offset)?;
        ensure_all_finite(what, &self.scale)?;
        // `invert` divides by the scale: a zero or subnormal one would turn
        // every output infinite.
        if let Some(index) = self.scale.iter().position(|&s| !(1.0 / s).is_finite()) {
            return Err(NnError::DegenerateScale {
                what,
                index,
                value: self.scale[index],
            });
        }
        Ok(())
    }

    /// `out = (raw − offset) · scale`.
    pub(crate) fn apply(&self, raw: &[f64], out: &mut [f64]) {
        for (((o, &r), &m), &s) in out.iter_mut().zip(raw).zip(&self.offset).zip(&self.scale) {
            *o = (r - m) * s;
        }
    }

    /// `out = normalised / scale + offset`.
    pub(crate) fn invert(&self, normalised: &[f64], out: &mut [f64]) {
        for (((o, &n), &m), &s) in out
            .iter_mut()
            .zip(normalised)
            .zip(&self.offset)
            .zip(&self.scale)
        {
            *o = n / s + m;
        }
    }
}

/// A fully connected feed-forward network: linear input layer, sigmoid
/// hidden layers (Eq. 40), linear output layer, a bias on every non-input
/// node.
///
/// ```
/// let net = vgr_nn::Mlp::new(&[3, 25, 3], 7)?;
/// let y = net.forward(&[0.1, -0.2, 0.3])?;
/// assert_eq!(y.len(), 3);
/// # Ok::<(), vgr_nn::NnError>(())
/// ```
///
/// A deserialised model is checked with [`Mlp::validate`] while it loads: a
/// saved file with inconsistent sizes, parameters or normalisation fails to
/// load instead of panicking later in [`Mlp::forward`] or [`Mlp::train`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "Unchecked")
)]
pub struct Mlp {
    sizes: Vec<usize>,
    /// Per layer: weights `[output][input]` row-major, then the biases.
    params: Vec<f64>,
    input_norm: Normalization,
    output_norm: Normalization,
}

/// An [`Mlp`] as read from a file, before [`Mlp::validate`].
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct Unchecked {
    sizes: Vec<usize>,
    params: Vec<f64>,
    input_norm: Normalization,
    output_norm: Normalization,
}

#[cfg(feature = "serde")]
impl TryFrom<Unchecked> for Mlp {
    type Error = NnError;

    fn try_from(raw: Unchecked) -> Result<Self, NnError> {
        let net = Mlp {
            sizes: raw.sizes,
            params: raw.params,
            input_norm: raw.input_norm,
            output_norm: raw.output_norm,
        };
        net.validate()?;
        Ok(net)
    }
}

/// Reusable buffers for [`Mlp::forward_into`] (and training): one per
/// thread of use, made with [`Mlp::workspace`].
#[derive(Debug, Clone, PartialEq)]
pub struct Scratch {
    /// Every layer's outputs, concatenated (normalised units).
    pub(crate) activations: Vec<f64>,
    /// Every layer's `∂E/∂net`, concatenated like `activations`.
    pub(crate) deltas: Vec<f64>,
}

/// Most parameters a network may have (2²⁸, 2 GiB of weights).
pub const MAX_PARAMETERS: usize = 1 << 28;

/// The number of weights and biases of a network with layer sizes `sizes`,
/// checked: at least two layers, none empty, at most [`MAX_PARAMETERS`].
fn parameter_count(sizes: &[usize]) -> Result<usize, NnError> {
    let invalid = |reason| NnError::InvalidLayers {
        sizes: sizes.to_vec(),
        reason,
    };
    if sizes.len() < 2 {
        return Err(invalid("need at least an input and an output layer"));
    }
    if sizes.contains(&0) {
        return Err(invalid("every layer needs at least one node"));
    }
    sizes
        .windows(2)
        .try_fold(0usize, |acc, w| {
            w[0].checked_add(1)
                .and_then(|fan_in| fan_in.checked_mul(w[1]))
                .and_then(|n| acc.checked_add(n))
        })
        .filter(|&n| n <= MAX_PARAMETERS)
        .ok_or_else(|| invalid("too many parameters"))
}

/// The logistic sigmoid Θ(ψ) = 1 / (1 + e^−ψ) (Eq. 40).
#[inline]
pub fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

impl Mlp {
    /// A network with the given layer sizes (input first, at least two
    /// layers, none empty), weights and biases drawn uniformly from
    /// `[−1, 1]` by a ChaCha8 generator seeded with `seed`, and identity
    /// normalisation (training sets it from the data).
    pub fn new(sizes: &[usize], seed: u64) -> Result<Self, NnError> {
        let count = parameter_count(sizes)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let params = (0..count).map(|_| rng.random_range(-1.0..=1.0)).collect();
        Ok(Self {
            sizes: sizes.to_vec(),
            params,
            input_norm: Normalization::identity(sizes[0]),
            output_norm: Normalization::identity(sizes[sizes.len() - 1]),
        })
    }

    /// Layer sizes, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Number of inputs.
    pub fn input_width(&self) -> usize {
        self.sizes[0]
    }

    /// Number of outputs.
    pub fn output_width(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// Every weight and bias, layer by layer (weights `[output][input]`
    /// row-major, then biases).
    pub fn parameters(&self) -> &[f64] {
        &self.params
    }

    /// The input normalisation applied before the first layer.
    pub fn input_normalization(&self) -> &Normalization {
        &self.input_norm
    }

    /// The output normalisation undone after the last layer.
    pub fn output_normalization(&self) -> &Normalization {
        &self.output_norm
    }

    /// Replaces both normalisations (e.g. to keep a scaling fixed across
    /// training runs).
    pub fn set_normalization(
        &mut self,
        input: Normalization,
        output: Normalization,
    ) -> Result<(), NnError> {
        input.validate(self.input_width(), "input normalization")?;
        output.validate(self.output_width(), "output normalization")?;
        self.input_norm = input;
        self.output_norm = output;
        Ok(())
    }

    /// Checks the invariants a deserialised model might break.
    pub fn validate(&self) -> Result<(), NnError> {
        // Counted, not built: building a network to count its parameters
        // cost a 112-byte file claiming [16383, 16384] 2 GiB and seconds.
        ensure_len(
            "parameters",
            parameter_count(&self.sizes)?,
            self.params.len(),
        )?;
        ensure_all_finite("parameters", &self.params)?;
        self.input_norm
            .validate(self.input_width(), "input normalization")?;
        self.output_norm
            .validate(self.output_width(), "output normalization")
    }

    /// Fresh buffers sized for this network.
    pub fn workspace(&self) -> Scratch {
        let total = self.sizes.iter().sum();
        Scratch {
            activations: vec![0.0; total],
            deltas: vec![0.0; total],
        }
    }

    /// The network's output for `input` (raw units), allocating the result.
    pub fn forward(&self, input: &[f64]) -> Result<Vec<f64>, NnError> {
        let mut ws = self.workspace();
        let mut out = vec![0.0; self.output_width()];
        self.forward_into(input, &mut ws, &mut out)?;
        Ok(out)
    }

    /// The network's output for `input` written to `output`, using `ws`
    /// for intermediate values: no allocation. `ws` must come from
    /// [`Mlp::workspace`] of a network with the same sizes.
    pub fn forward_into(
        &self,
        input: &[f64],
        ws: &mut Scratch,
        output: &mut [f64],
    ) -> Result<(), NnError> {
        ensure_len("input", self.input_width(), input.len())?;
        ensure_len("output", self.output_width(), output.len())?;
        let total: usize = self.sizes.iter().sum();
        ensure_len("workspace", total, ws.activations.len())?;
        ensure_len("workspace", total, ws.deltas.len())?;
        ensure_all_finite("input", input)?;
        let n_in = self.input_width();
        self.input_norm.apply(input, &mut ws.activations[..n_in]);
        self.propagate(&mut ws.activations);
        let last = total - self.output_width();
        self.output_norm.invert(&ws.activations[last..], output);
        // Finite inputs can still overflow in the layers (inputs near
        // f64::MAX): an error, not an infinite output.
        ensure_all_finite("output", output)
    }

    /// Runs the layers on `activations` whose first `sizes[0]` entries hold
    /// the normalised input; fills the rest.
    pub(crate) fn propagate(&self, activations: &mut [f64]) {
        let layers = self.sizes.len() - 1;
        let mut p = 0;
        let mut a = 0;
        for l in 0..layers {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (prev, next) = activations[a..].split_at_mut(n_in);
            let weights = &self.params[p..p + n_in * n_out];
            let biases = &self.params[p + n_in * n_out..p + (n_in + 1) * n_out];
            let hidden = l + 1 < layers;
            for ((out, row), &b) in next[..n_out]
                .iter_mut()
                .zip(weights.chunks_exact(n_in))
                .zip(biases)
            {
                let net = row.iter().zip(prev.iter()).fold(b, |s, (w, x)| s + w * x);
                *out = if hidden { sigmoid(net) } else { net };
            }
            p += (n_in + 1) * n_out;
            a += n_in;
        }
    }

    /// Adds `∂E/∂params` for one normalised sample (`E = ½‖y − t‖²`) to
    /// `grad`, returning the sample's squared error `‖y − t‖²`.
    /// `ws.activations[..sizes[0]]` must hold the normalised input.
    pub(crate) fn accumulate_gradient(
        &self,
        target: &[f64],
        ws: &mut Scratch,
        grad: &mut [f64],
    ) -> f64 {
        self.propagate(&mut ws.activations);
        let layers = self.sizes.len() - 1;
        let total = ws.activations.len();
        let n_out = self.output_width();
        let mut sse = 0.0;
        for ((d, &y), &t) in ws.deltas[total - n_out..]
            .iter_mut()
            .zip(&ws.activations[total - n_out..])
            .zip(target)
        {
            *d = y - t;
            sse += (y - t) * (y - t);
        }
        // Walk back: layer l maps activations block l to block l + 1.
        let mut p_end = self.params.len();
        let mut a_end = total;
        for l in (0..layers).rev() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let p = p_end - (n_in + 1) * n_out;
            let a_out = a_end - n_out;
            let a_in = a_out - n_in;
            let (deltas_in, deltas_out) = ws.deltas[a_in..a_end].split_at_mut(n_in);
            let inputs = &ws.activations[a_in..a_out];
            let (gw, gb) = grad[p..p_end].split_at_mut(n_in * n_out);
            for ((g_row, g_b), &d) in gw
                .chunks_exact_mut(n_in)
                .zip(gb.iter_mut())
                .zip(&*deltas_out)
            {
                *g_b += d;
                for (g, &x) in g_row.iter_mut().zip(inputs) {
                    *g += d * x;
                }
            }
            if l > 0 {
                // Hidden layer l's outputs are sigmoids: Θ' = a(1 − a).
                let weights = &self.params[p..p + n_in * n_out];
                for (i, (d_in, &a)) in deltas_in.iter_mut().zip(inputs).enumerate() {
                    let back: f64 = weights[i..]
                        .iter()
                        .step_by(n_in)
                        .zip(&*deltas_out)
                        .map(|(w, d)| w * d)
                        .sum();
                    *d_in = back * a * (1.0 - a);
                }
            }
            p_end = p;
            a_end = a_out;
        }
        sse
    }

    pub(crate) fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    pub(crate) fn set_normalization_unchecked(
        &mut self,
        input: Normalization,
        output: Normalization,
    ) {
        self.input_norm = input;
        self.output_norm = output;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `E = ½‖y − t‖²` for normalised input `x`.
    fn loss(net: &Mlp, x: &[f64], t: &[f64]) -> f64 {
        let mut ws = net.workspace();
        ws.activations[..x.len()].copy_from_slice(x);
        net.propagate(&mut ws.activations);
        let total = ws.activations.len();
        let y = &ws.activations[total - t.len()..];
        0.5 * y.iter().zip(t).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// Backpropagated gradients equal central finite differences of the
        /// loss, for networks with one and two hidden layers.
        #[test]
        fn gradient_matches_finite_differences(
            seed in 0u64..1000,
            two_hidden in any::<bool>(),
            x in proptest::collection::vec(-1.5..1.5f64, 3),
            t in proptest::collection::vec(-1.0..1.0f64, 2),
        ) {
            let sizes: &[usize] = if two_hidden { &[3, 5, 4, 2] } else { &[3, 6, 2] };
            let net = Mlp::new(sizes, seed).expect("valid sizes");
            let mut ws = net.workspace();
            ws.activations[..3].copy_from_slice(&x);
            let mut grad = vec![0.0; net.params.len()];
            let sse = net.accumulate_gradient(&t, &mut ws, &mut grad);
            prop_assert!((0.5 * sse - loss(&net, &x, &t)).abs() < 1e-12);
            for (i, &g) in grad.iter().enumerate() {
                let h = 1e-6;
                let mut plus = net.clone();
                plus.params[i] += h;
                let mut minus = net.clone();
                minus.params[i] -= h;
                let numeric = (loss(&plus, &x, &t) - loss(&minus, &x, &t)) / (2.0 * h);
                prop_assert!((g - numeric).abs() < 1e-7 * (1.0 + numeric.abs()),
                    "parameter {}: backprop {} vs numeric {}", i, g, numeric);
            }
        }

        /// Any finite input gives finite outputs; the allocation-free path
        /// agrees with `forward`.
        #[test]
        fn forward_into_matches_forward(
            seed in any::<u64>(),
            x in proptest::collection::vec(-1e6..1e6f64, 3),
        ) {
            let net = Mlp::new(&[3, 25, 3], seed).expect("valid sizes");
            let y = net.forward(&x).expect("valid input");
            let mut ws = net.workspace();
            let mut out = [0.0; 3];
            net.forward_into(&x, &mut ws, &mut out).expect("valid input");
            prop_assert_eq!(&y[..], &out[..]);
            prop_assert!(y.iter().all(|v| v.is_finite()));
        }

        /// Arbitrary (possibly non-finite, wrongly sized) inputs are typed
        /// errors, never panics.
        #[test]
        fn bad_inputs_are_errors(x in proptest::collection::vec(proptest::num::f64::ANY, 0..6)) {
            let net = Mlp::new(&[3, 4, 2], 1).expect("valid sizes");
            match net.forward(&x) {
                Ok(y) => prop_assert!(x.len() == 3 && x.iter().all(|v| v.is_finite()) && y.len() == 2),
                Err(NnError::DimensionMismatch { .. }) => prop_assert!(x.len() != 3),
                Err(NnError::NotFinite { .. }) => prop_assert!(x.iter().any(|v| !v.is_finite())),
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
        }

        /// Arbitrary layer lists either build a network or are refused.
        #[test]
        fn layer_sizes_are_validated(sizes in proptest::collection::vec(0usize..40, 0..5)) {
            let ok = sizes.len() >= 2 && !sizes.contains(&0);
            prop_assert_eq!(Mlp::new(&sizes, 0).is_ok(), ok);
        }
    }

    #[test]
    fn weights_start_in_unit_range_and_depend_on_the_seed() {
        let a = Mlp::new(&[3, 25, 3], 1).expect("valid sizes");
        let b = Mlp::new(&[3, 25, 3], 1).expect("valid sizes");
        let c = Mlp::new(&[3, 25, 3], 2).expect("valid sizes");
        assert_eq!(a.parameters().len(), 4 * 25 + 26 * 3);
        assert!(a.parameters().iter().all(|w| (-1.0..=1.0).contains(w)));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn a_foreign_workspace_is_refused() {
        let net = Mlp::new(&[3, 25, 3], 1).expect("valid sizes");
        let other = Mlp::new(&[3, 5, 3], 1).expect("valid sizes");
        let mut ws = other.workspace();
        let mut out = [0.0; 3];
        assert!(matches!(
            net.forward_into(&[0.0; 3], &mut ws, &mut out),
            Err(NnError::DimensionMismatch {
                what: "workspace",
                ..
            })
        ));
    }

    #[test]
    fn standard_gives_zero_mean_unit_variance() {
        let rows = [1.0, 7.0, 3.0, 7.0, 5.0, 7.0];
        let n = Normalization::standard(&rows, 2).expect("data");
        let mut out = [0.0; 2];
        let mut sum = [0.0; 2];
        let mut sq = [0.0; 2];
        for row in rows.chunks_exact(2) {
            n.apply(row, &mut out);
            for k in 0..2 {
                sum[k] += out[k];
                sq[k] += out[k] * out[k];
            }
        }
        assert!(sum[0].abs() < 1e-12 && (sq[0] / 3.0 - 1.0).abs() < 1e-12);
        assert_eq!(sum[1], 0.0);
        assert_eq!(n.scale[1], 1.0);
    }

    #[test]
    fn min_max_maps_the_range_onto_minus_one_one() {
        let n = Normalization::min_max(&[1.0, 5.0, 3.0, 5.0, 5.0, 5.0], 2).expect("data");
        let mut out = [0.0; 2];
        n.apply(&[1.0, 5.0], &mut out);
        assert_eq!(out, [-1.0, 0.0]);
        n.apply(&[5.0, 5.0], &mut out);
        assert_eq!(out, [1.0, 0.0]);
        let mut back = [0.0; 2];
        n.invert(&[0.5, 0.0], &mut back);
        assert_eq!(back, [4.0, 5.0]);
    }
}
