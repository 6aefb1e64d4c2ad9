//! The renderer's errors.

use crate::vk;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Vk(#[from] vk::Error),
    #[error("{0}")]
    Unsupported(String),
    #[error("shader '{0}' is not embedded in this build")]
    MissingShader(String),
    /// Bad input data (an environment file, say): the message names the file.
    #[error("{0}")]
    Input(String),
}

pub type Result<V, E = Error> = std::result::Result<V, E>;
