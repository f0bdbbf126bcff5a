//! Batched evaluation: checking input arrays of one state (1-D) or of k states (k rows), and
//! filling per-state outputs in parallel over states, without the GIL.

use crate::value_error;
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

/// The states of a batch: how many, and whether the inputs were 1-D (one state, outputs
/// without the leading dimension).
#[derive(Clone, Copy, Debug)]
pub struct States {
    /// Number of states k.
    pub k: usize,
    /// Inputs were 1-D.
    pub single: bool,
}

/// One checked input: `k` rows of `width` values, row-major.
pub struct Rows<'a> {
    /// The values.
    pub data: &'a [f64],
    /// Entries per state.
    pub width: usize,
}

impl Rows<'_> {
    /// State `i`'s row.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.width..(i + 1) * self.width]
    }
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Checks an input array's shape: `(width,)` (one state) or `(k, width)`, and contiguity.
/// A wrong length is `mm eval`'s message for the state (`state 0: 'q' has 7 entries, the model
/// needs 8`); the values are checked by [`check_finite`].
pub fn rows<'a>(
    name: &str,
    a: &'a PyReadonlyArrayDyn<'_, f64>,
    width: usize,
) -> PyResult<(Rows<'a>, States)> {
    let shape = a.shape();
    let states = match *shape {
        [w] if w == width => States { k: 1, single: true },
        [k, w] if w == width => States { k, single: false },
        [w] => {
            return Err(value_error(format!(
                "state 0: '{name}' has {w} entries, the model needs {width}"
            )))
        }
        [_, w] => {
            return Err(value_error(format!(
                "'{name}' has {w} entries per state, the model needs {width} (shape {})",
                shape_text(shape)
            )))
        }
        _ => {
            return Err(value_error(format!(
                "'{name}': shape {}, give one state ({width},) or k states (k, {width})",
                shape_text(shape)
            )))
        }
    };
    let data = a
        .as_slice()
        .map_err(|_| value_error(format!("'{name}': the array is not contiguous")))?;
    Ok((Rows { data, width }, states))
}

/// Checks that every entry is finite, state by state and in the inputs' order, as `mm eval`
/// does (`state 1: 'q'[4] = NaN: must be finite`).
pub fn check_finite(states: States, inputs: &[(&str, &Rows<'_>)]) -> PyResult<()> {
    for i in 0..states.k {
        let parts: Vec<(&str, &[f64], usize)> = inputs
            .iter()
            .map(|&(name, r)| (name, r.row(i), r.width))
            .collect();
        mm_codegen::report::check_state(i, &parts).map_err(value_error)?;
    }
    Ok(())
}

/// The common batch of several checked inputs: the same number of states and the same form
/// (all 1-D or all 2-D).
pub fn common(inputs: &[(&str, States)]) -> PyResult<States> {
    let (first, s) = inputs[0];
    let describe = |t: States| {
        if t.single {
            "one state (1-D)".to_string()
        } else {
            format!("{} states (2-D)", t.k)
        }
    };
    for &(name, t) in &inputs[1..] {
        if t.single != s.single || t.k != s.k {
            return Err(value_error(format!(
                "'{name}' has {}, '{first}' has {}: give every input the same states",
                describe(t),
                describe(s)
            )));
        }
    }
    Ok(s)
}

/// Evaluates `fill(i, out)` for every state `i` in parallel (the GIL released) and returns a
/// dictionary of arrays: `outputs` lists each quantity's name and per-state shape, in the order
/// `fill` writes them into `out` (their sizes added up).
pub fn evaluate<'py, F>(
    py: Python<'py>,
    states: States,
    outputs: &[(&str, Vec<usize>)],
    fill: F,
) -> PyResult<Bound<'py, PyDict>>
where
    F: Fn(usize, &mut [f64]) + Sync + Send,
{
    let sizes: Vec<usize> = outputs
        .iter()
        .map(|(_, d)| d.iter().product::<usize>())
        .collect();
    let total: usize = sizes.iter().sum();
    let mut flat = vec![0.0; states.k * total];
    if total > 0 {
        py.detach(|| {
            flat.par_chunks_mut(total)
                .with_min_len(8)
                .enumerate()
                .for_each(|(i, out)| fill(i, out));
        });
    }
    let dict = PyDict::new(py);
    let mut offset = 0;
    for ((name, dims), &size) in outputs.iter().zip(&sizes) {
        let mut v = Vec::with_capacity(states.k * size);
        for i in 0..states.k {
            let start = i * total + offset;
            v.extend_from_slice(&flat[start..start + size]);
        }
        let mut shape = Vec::with_capacity(dims.len() + 1);
        if !states.single {
            shape.push(states.k);
        }
        shape.extend_from_slice(dims);
        let array = ArrayD::from_shape_vec(IxDyn(&shape), v)
            .map_err(|e| value_error(format!("{name}: {e}")))?;
        dict.set_item(*name, array.into_pyarray(py))?;
        offset += size;
    }
    Ok(dict)
}
