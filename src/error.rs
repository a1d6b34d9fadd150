//! Errors: every fallible call in utree returns [`Result`], whose message says
//! what is wrong and how to fix it.

use thiserror::Error;

/// The error type of the whole crate.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A hyper-parameter is out of its range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParam {
        /// Parameter name as it appears in the builder and in serde configs.
        name: &'static str,
        /// The rejected value, printed.
        value: String,
        /// What range is accepted, and why.
        reason: String,
    },
    /// The environment's spec is unusable (no features, no actions, empty ranges...).
    #[error("invalid environment spec: {0}")]
    InvalidSpec(String),
    /// An observation returned by an environment does not match its spec.
    #[error("environment returned a bad observation: {0}")]
    BadObservation(String),
    /// A reward returned by an environment is not finite, or beyond
    /// [`MAX_REWARD`](crate::env::MAX_REWARD) in magnitude.
    #[error("environment returned the reward {reward} at step {step}: rewards must be finite numbers within ±1e12 (larger ones overflow the Q-values: scale them down); check the reward computation of your Env::step")]
    BadReward {
        /// The reward.
        reward: f64,
        /// Step index inside the episode (0-based).
        step: usize,
    },
    /// An action index outside `0..n_actions`.
    #[error("action index {action} is out of range: the environment declares {n_actions} actions (valid indices 0..{n_actions})")]
    BadAction {
        /// The rejected index.
        action: usize,
        /// Number of actions in the spec.
        n_actions: usize,
    },
    /// A saved artifact could not be read.
    #[error("cannot load: {0}")]
    Load(String),
    /// A saved policy or learner was made for other features or actions
    /// than the environment it is loaded against.
    #[error("the file does not fit this environment: {0}")]
    SpecMismatch(String),
}

/// `Result` with the crate's [`enum@Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for [`Error::InvalidParam`].
    pub fn param(name: &'static str, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Error::InvalidParam {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}
