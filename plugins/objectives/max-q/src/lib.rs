//! The `max-q` objective as a loadable plugin (the math is in `murmur-objectives`).

#![forbid(unsafe_code)]

murmur_policy_api::export_objective!(
    murmur_objectives::MaxQ,
    name = "max-q",
    description = "Expected SARSA with a greedy policy: V = max Q (overextrapolates offline)",
);
