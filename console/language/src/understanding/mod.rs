//! What a sentence was understood as: one typed sentence, for the console to show (and ask
//! about) before anything moves ([`sentence`]), and a whole split of sentences, for `murmur
//! eval` to report beside its success ([`split`]).

pub mod sentence;
pub mod split;

pub use sentence::{Basis, FlagThreshold, Interpreter, InterpreterParts, Understood};
pub use split::{SentenceRead, SplitUnderstanding};
