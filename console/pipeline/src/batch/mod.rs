//! Multi-agent training batches made on the fly from one robot's transitions (never
//! materialised): each row draws n transitions with replacement and n tasks without
//! replacement; agent i gets transition i and task i (or, for a share of agents, a goal drawn
//! anywhere in the arena); reward and termination per agent.

mod reward;
mod sampler;

pub use reward::{colliding_pairs, collisions, reward_row, RewardSettings};
pub use sampler::{Batch, GoalDraws, Sampler, OBS_DIM, RANDOM_GOAL};
