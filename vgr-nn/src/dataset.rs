//! Training samples: input and target rows stored flat.

use crate::error::{NnError, ensure_all_finite, ensure_len};

/// A set of `(input, target)` samples of fixed widths, stored row-major.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Dataset {
    inputs_per_sample: usize,
    outputs_per_sample: usize,
    inputs: Vec<f64>,
    targets: Vec<f64>,
}

impl Dataset {
    /// An empty dataset of `inputs`-wide inputs and `outputs`-wide targets.
    pub fn new(inputs: usize, outputs: usize) -> Result<Self, NnError> {
        if inputs == 0 || outputs == 0 {
            return Err(NnError::InvalidLayers {
                sizes: vec![inputs, outputs],
                reason: "a dataset needs at least one input and one output",
            });
        }
        Ok(Self {
            inputs_per_sample: inputs,
            outputs_per_sample: outputs,
            inputs: Vec::new(),
            targets: Vec::new(),
        })
    }

    /// A dataset from matching lists of rows.
    ///
    /// ```
    /// let data = vgr_nn::Dataset::from_rows(&[[0.0, 1.0], [1.0, 0.0]], &[[1.0], [1.0]])?;
    /// assert_eq!(data.len(), 2);
    /// # Ok::<(), vgr_nn::NnError>(())
    /// ```
    pub fn from_rows<I: AsRef<[f64]>, T: AsRef<[f64]>>(
        inputs: &[I],
        targets: &[T],
    ) -> Result<Self, NnError> {
        ensure_len("targets (rows)", inputs.len(), targets.len())?;
        let (first_in, first_out) = match (inputs.first(), targets.first()) {
            (Some(i), Some(t)) => (i.as_ref().len(), t.as_ref().len()),
            _ => return Err(NnError::EmptyDataset),
        };
        let mut data = Self::new(first_in, first_out)?;
        for (input, target) in inputs.iter().zip(targets) {
            data.push(input.as_ref(), target.as_ref())?;
        }
        Ok(data)
    }

    /// Appends one sample; rejects wrong widths and non-finite values.
    pub fn push(&mut self, input: &[f64], target: &[f64]) -> Result<(), NnError> {
        ensure_len("input", self.inputs_per_sample, input.len())?;
        ensure_len("target", self.outputs_per_sample, target.len())?;
        ensure_all_finite("input", input)?;
        ensure_all_finite("target", target)?;
        self.inputs.extend_from_slice(input);
        self.targets.extend_from_slice(target);
        Ok(())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.inputs
            .len()
            .checked_div(self.inputs_per_sample)
            .unwrap_or(0)
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }

    /// Width of an input row.
    pub fn input_width(&self) -> usize {
        self.inputs_per_sample
    }

    /// Width of a target row.
    pub fn output_width(&self) -> usize {
        self.outputs_per_sample
    }

    /// The input of sample `i`, if it exists.
    pub fn input(&self, i: usize) -> Option<&[f64]> {
        row(&self.inputs, self.inputs_per_sample, i)
    }

    /// The target of sample `i`, if it exists.
    pub fn target(&self, i: usize) -> Option<&[f64]> {
        row(&self.targets, self.outputs_per_sample, i)
    }

    /// Every input, row-major.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Every target, row-major.
    pub fn targets(&self) -> &[f64] {
        &self.targets
    }

    /// Checks the invariants a deserialised dataset might break.
    pub(crate) fn validate(&self) -> Result<(), NnError> {
        if self.inputs_per_sample == 0 || self.outputs_per_sample == 0 {
            return Err(NnError::InvalidLayers {
                sizes: vec![self.inputs_per_sample, self.outputs_per_sample],
                reason: "a dataset needs at least one input and one output",
            });
        }
        if self.is_empty() {
            return Err(NnError::EmptyDataset);
        }
        ensure_len(
            "inputs (flat)",
            self.len() * self.inputs_per_sample,
            self.inputs.len(),
        )?;
        ensure_len(
            "targets (flat)",
            self.len() * self.outputs_per_sample,
            self.targets.len(),
        )?;
        ensure_all_finite("inputs", &self.inputs)?;
        ensure_all_finite("targets", &self.targets)
    }
}

/// Row `i` of a flat `width`-wide table; `None` past the end (checked
/// arithmetic: a huge `i` must not overflow into a panic).
fn row(flat: &[f64], width: usize, i: usize) -> Option<&[f64]> {
    let start = i.checked_mul(width)?;
    flat.get(start..start.checked_add(width)?)
}
