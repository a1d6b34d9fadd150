//! Observations in, actions and values out. An observation arrives as
//! Gymnasium gives it (an int for a `Discrete` space, an array for a `Box`
//! or `MultiDiscrete` one, or anything numpy's `asarray` takes) and leaves
//! as one `f64` per feature; a batch is one more leading axis.

use numpy::{AllowTypeChange, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// The shape of one observation: a scalar (`Discrete`) or a vector (`Box`
/// and `MultiDiscrete`, one value per feature).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObsShape {
    /// One number.
    Scalar,
    /// A 1-D array of the features.
    Vector,
}

impl ObsShape {
    /// `"scalar"` or `"vector"`, as the Python layer names them.
    pub fn parse(s: &str) -> PyResult<Self> {
        match s {
            "scalar" => Ok(ObsShape::Scalar),
            "vector" => Ok(ObsShape::Vector),
            _ => Err(PyValueError::new_err(format!(
                "observation shape `{s}`: use \"scalar\" or \"vector\""
            ))),
        }
    }

    fn ndim(self) -> usize {
        match self {
            ObsShape::Scalar => 0,
            ObsShape::Vector => 1,
        }
    }

    fn describe(self, n: usize) -> String {
        match self {
            ObsShape::Scalar => "a number (shape ()), or a batch of shape (k,)".to_string(),
            ObsShape::Vector => format!("an array of shape ({n},), or a batch of shape (k, {n})"),
        }
    }
}

/// Observations as rows of `n` values: one (`batch` is `None`) or a batch
/// of `batch` rows, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Rows {
    /// The values, row after row.
    pub data: Vec<f64>,
    /// The batch's length, `None` for a single observation.
    pub batch: Option<usize>,
}

impl Rows {
    /// The rows, each `n` values.
    pub fn iter(&self, n: usize) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(n.max(1))
    }
}

/// Read `obj` as one observation of `n` features shaped `shape`, or a batch
/// of them. Errors say the shape that was expected and the one given.
pub fn observations(obj: &Bound<'_, PyAny>, n: usize, shape: ObsShape) -> PyResult<Rows> {
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        let ty = obj
            .get_type()
            .name()
            .map(|s| s.to_string())
            .unwrap_or_else(|_| "?".into());
        PyTypeError::new_err(format!(
            "an observation must be numbers: {}; got a `{ty}`",
            shape.describe(n)
        ))
    })?;
    let dims = arr.shape().to_vec();
    let count: usize = dims.iter().product();
    let single = shape.ndim();
    // A vector space of one feature also takes a bare number.
    let batch = if dims.len() == single || (dims.is_empty() && n == 1) {
        if count != n {
            return Err(bad_shape(&dims, n, shape));
        }
        None
    } else if dims.len() == single + 1 && dims[1..].iter().product::<usize>() == n {
        Some(dims[0])
    } else {
        return Err(bad_shape(&dims, n, shape));
    };
    Ok(Rows {
        data: arr.as_array().iter().copied().collect(),
        batch,
    })
}

fn bad_shape(dims: &[usize], n: usize, shape: ObsShape) -> PyErr {
    PyValueError::new_err(format!(
        "the observation has shape {}; expected {} ({n} feature{})",
        fmt_shape(dims),
        shape.describe(n),
        if n == 1 { "" } else { "s" }
    ))
}

/// `(3,)`, `(2, 4)`, `()`: a shape as numpy prints it.
pub fn fmt_shape(dims: &[usize]) -> String {
    match dims {
        [d] => format!("({d},)"),
        _ => format!(
            "({})",
            dims.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// Actions out: an int for one observation, an `int64` array for a batch.
pub fn actions(py: Python<'_>, actions: Vec<i64>, batch: bool) -> PyResult<Py<PyAny>> {
    if batch {
        Ok(numpy::PyArray1::from_vec(py, actions).into_any().unbind())
    } else {
        Ok(actions[0].into_pyobject(py)?.into_any().unbind())
    }
}
