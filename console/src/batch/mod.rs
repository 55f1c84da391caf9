//! Multi-agent training batches made on the fly from one robot's transitions (never
//! materialised): each row draws n transitions with replacement and n tasks without
//! replacement; agent i gets transition i and task i; reward and termination per agent.

mod reward;
mod sampler;

pub use reward::{colliding_pairs, collisions, reward_row, RewardSettings};
pub use sampler::{Batch, Sampler, OBS_DIM};
