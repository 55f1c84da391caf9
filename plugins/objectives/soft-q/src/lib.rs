//! The `soft-q` objective as a loadable plugin (the math is in `murmur-objectives`).

#![forbid(unsafe_code)]

murmur_policy_api::export_objective!(
    murmur_objectives::SoftQ,
    name = "soft-q",
    description = "Expected SARSA with a Boltzmann policy: V = sum softmax(Q/tau) Q (config: tau, default 1.0)",
);
