//! The built-in objectives. Each computes the next-state value
//! `V(s') = sum_a' pi(a'|s') Q_target(s', a')` for its policy `pi`:
//!
//! | objective | pi | V(s') |
//! |---|---|---|
//! | `max-q` | greedy | `max_a' Q` |
//! | `mean-q` | uniform (the data policy) | `mean_a' Q` |
//! | `soft-q` | `softmax(Q / tau)` | `sum softmax(Q/tau) Q` |
//! | `cql` | greedy, plus `alpha (logsumexp Q - Q(s, a_data))` on the current Q | `max_a' Q` |
//!
//! All arithmetic is done in f64 and shifted by the row maximum, so huge Q values, tau near 0
//! (-> max) and tau = inf (-> mean) give finite results. Each lives in its own cdylib under
//! `plugins/objectives/<name>/`.

#![forbid(unsafe_code)]

mod config;
mod cql;
mod max_q;
mod mean_q;
mod rows;
mod soft_q;

pub use cql::Cql;
pub use max_q::MaxQ;
pub use mean_q::MeanQ;
pub use soft_q::SoftQ;
