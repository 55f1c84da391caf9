//! Multi-agent training batches made on the fly from one robot's transitions (never
//! materialised): each row draws n transitions with replacement and n tasks without
//! replacement; agent i gets transition i and task i; reward and termination per agent.

mod reward;
mod sampler;
mod tasks;

pub use reward::{collisions, reward_row, RewardSettings};
pub use sampler::{Batch, Sampler, OBS_DIM};
pub use tasks::TaskTable;
