//! The transition dataset: one robot's random driving as `<s, a, s'>` rows at a fixed rate.
//!
//! A dataset is a UTF-8 CSV file that describes itself (the full format is in
//! `docs/pipeline.md`):
//!
//! ```text
//! # murmur-dataset 1
//! # meta {"format_version":1,"rate_hz":1.0,"arena_size":3.8,"actions":["stop","N",...],"action_speed":0.3}
//! t,p_north,p_east,v_north,v_east,action,next_p_north,next_p_east,next_v_north,next_v_east
//! # session {"source":"sim","started_unix_s":...,"seed":0,"robot":{...}}
//! 0,0.00312,-0.00105,0.00472,0.01129,3,0.00101,0.26851,-0.00338,0.29017
//! ```
//!
//! Each collection run (the first and every `--append`) starts with a `# session` line. Rows are
//! written one whole line per write, so a killed collection keeps every complete row; a
//! truncated last line is ignored with a warning when loading.

#![forbid(unsafe_code)]

pub mod actions;
mod error;
mod format;
mod read;
mod write;

pub use error::DatasetError;
pub use format::{Meta, Session, Transition, COLUMNS, FORMAT_VERSION, MAGIC};
pub use read::{load, parse_text, Dataset};
pub use write::DatasetWriter;
