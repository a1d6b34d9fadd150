//! The extension module `utree._utree`: the Rust side of the Python
//! package. The package's Python layer (`python/utree/__init__.py`) turns
//! Gymnasium spaces into an [`EnvSpec`](utree::env::EnvSpec) and wraps
//! these classes in the `UTree`, `Sarsa` and `Policy` users call.
//!
//! | file | what |
//! |---|---|
//! | `convert.rs` | observations in (numpy, ints, lists), actions and values out |
//! | `pyenv.rs` | a Gymnasium env as a utree [`Env`](utree::env::Env) |
//! | `learner.rs` | `Learner`: learning, predicting, the push-style control loop |
//! | `policy.rs` | `FrozenPolicy`: a saved policy, loaded, predicted, saved |
//! | `compare.rs` | `compare`: the benchmark against flat SARSA |
//! | `ports.rs` | `Port`: the Rust ports of the classic tasks, stepped from Python |

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

mod compare;
mod convert;
mod learner;
mod policy;
mod ports;
mod pyenv;

create_exception!(
    _utree,
    SpecMismatchError,
    PyValueError,
    "A policy file does not fit the environment it is loaded for (its features, bounds or actions differ)."
);

/// A library error as the Python exception users expect: a file that does
/// not fit the env is a [`SpecMismatchError`] (a `ValueError`), every other
/// error (a parameter out of range, a bad observation, a file that does
/// not load) a `ValueError` with the library's message.
pub(crate) fn to_py(e: utree::Error) -> PyErr {
    match e {
        utree::Error::SpecMismatch(_) => SpecMismatchError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// The spec a Python caller passes, as JSON (`EnvSpec`'s serde form), checked.
pub(crate) fn spec_from_json(spec: &str) -> PyResult<utree::env::EnvSpec> {
    let spec: utree::env::EnvSpec =
        serde_json::from_str(spec).map_err(|e| PyValueError::new_err(format!("bad environment spec: {e}")))?;
    spec.validate().map_err(to_py)?;
    Ok(spec)
}

#[pymodule]
fn _utree(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<learner::Learner>()?;
    m.add_class::<policy::FrozenPolicy>()?;
    m.add_class::<ports::Port>()?;
    m.add_class::<compare::ComparisonResult>()?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(learner::methods, m)?)?;
    m.add("SpecMismatchError", m.py().get_type::<SpecMismatchError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
