//! murmur's console library: data, training, evaluation, the live policy step and the
//! operator UI, shared by the `murmur` binary and the end-to-end tests. What a sentence
//! means comes from `murmur-language`.

#![forbid(unsafe_code)]

pub mod batch;
pub mod collect;
pub mod commands;
pub mod evaluation;
pub mod operator;
pub mod policy;
pub mod progress;
pub mod shield;
pub mod training;
