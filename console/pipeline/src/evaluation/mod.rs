//! Scoring a policy: n agents with their own tasks for fixed-length episodes, in the simulated
//! robot model or in a transition model learned from the dataset (the paper's approach);
//! collisions are detected, not modelled. Plots of curves and trajectories.

mod episode;
mod plots;
mod report;
mod sim;
mod solve;
mod transition;

pub use episode::{evaluate, evaluate_with, run_episode, EpisodeResult, EvalSettings, GoalDraw};
pub use plots::{plot_learning_curves, plot_trajectories};
pub use report::SplitReport;
pub use sim::{LearnedSim, RobotSim, SimKind, Simulator};
pub use transition::LinearDynamics;
