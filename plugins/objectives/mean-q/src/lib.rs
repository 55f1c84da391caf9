//! The `mean-q` objective as a loadable plugin (the math is in `murmur-objectives`).

#![forbid(unsafe_code)]

murmur_policy_api::export_objective!(
    murmur_objectives::MeanQ,
    name = "mean-q",
    description = "Expected SARSA with the uniform data policy: V = mean Q",
);
