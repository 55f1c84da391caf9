//! murmur's console library: the operator console (TUI, sessions, team orders, the live
//! control loop) and the headless commands, shared by the `murmur` binary and the end-to-end
//! tests. What a sentence means comes from `murmur-language`; batches, training, evaluation,
//! the policy step and the safety shield from `murmur-pipeline`.

#![forbid(unsafe_code)]

pub mod collect;
pub mod commands;
pub mod operator;
