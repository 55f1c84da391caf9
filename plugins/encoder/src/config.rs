//! The encoder plugin's own settings (the TOML string the host passes to `create`): the
//! schema is `murmur-encoder-config`'s, which the host writes with.

pub use murmur_encoder_config::{EncoderConfig, LayerMix};

/// For `skip_serializing_if` on a flag whose default is true (written only when false).
pub(crate) fn is_true(x: &bool) -> bool {
    *x
}

pub(crate) fn yes() -> bool {
    true
}
