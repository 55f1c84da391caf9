//! Per-row reductions shared by the objectives, in f64 and shifted by the row maximum.

/// The largest value in a row.
pub fn max(q: &[f32]) -> f64 {
    q.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(f64::from(v)))
}

/// The mean of a row.
pub fn mean(q: &[f32]) -> f64 {
    q.iter().map(|&v| f64::from(v)).sum::<f64>() / q.len() as f64
}

/// `softmax(q / tau)` weights, unnormalised but with the largest equal to 1, and their sum.
/// `tau = inf` gives equal weights (the mean); tau near 0 gives the max.
pub fn soft_weights(q: &[f32], tau: f64, out: &mut Vec<f64>) -> f64 {
    let m = max(q);
    out.clear();
    out.extend(q.iter().map(|&v| {
        let z = (f64::from(v) - m) / tau;
        if z.is_nan() {
            1.0
        } else {
            z.exp()
        }
    }));
    out.iter().sum()
}

/// `logsumexp(q)`, stably.
pub fn logsumexp(q: &[f32]) -> f64 {
    let m = max(q);
    m + q.iter().map(|&v| (f64::from(v) - m).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logsumexp_is_stable_for_huge_values() {
        let big = f64::from(1e30f32);
        let v = logsumexp(&[1e30, 1e30]);
        assert!(v.is_finite() && (v - (big + 2f64.ln())).abs() / big < 1e-12, "{v}");
        assert!(logsumexp(&[3e38, 3e38, 3e38]).is_finite());
        assert!((logsumexp(&[0.0, 0.0]) - 2f64.ln()).abs() < 1e-12);
    }
}
