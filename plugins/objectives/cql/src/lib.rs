//! The `cql` objective as a loadable plugin (the math is in `murmur-objectives`).

#![forbid(unsafe_code)]

murmur_policy_api::export_objective!(
    murmur_objectives::Cql,
    name = "cql",
    description = "Conservative Q-learning: Max Q target plus alpha (logsumexp Q - Q(a_data)) (config: alpha, default 1.0)",
);
