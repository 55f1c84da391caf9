//! The operator's terminal UI (ratatui): view state and key map ([`app`], [`keys`]), drawing
//! ([`view`]), completion, and the terminal loop ([`terminal`]).

pub mod app;
pub mod completion;
pub mod keys;
pub mod terminal;
pub mod view;

#[cfg(test)]
mod tests;

pub use app::{Action, App, Mode, Request};
pub use terminal::{run, LoopSettings};
