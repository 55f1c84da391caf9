//! A small dense linear solver (normal equations of the transition model).

/// Solve `a x = b` for square `a` (`n x n`, row-major) and `m` right-hand sides `b`
/// (`n x m`), by Gaussian elimination with partial pivoting. `None` when `a` is singular.
pub fn solve(mut a: Vec<f64>, mut b: Vec<f64>, n: usize, m: usize) -> Option<Vec<f64>> {
    for col in 0..n {
        let pivot =
            (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))?;
        if a[pivot * n + col].abs() < 1e-12 {
            return None;
        }
        for k in 0..n {
            a.swap(col * n + k, pivot * n + k);
        }
        for k in 0..m {
            b.swap(col * m + k, pivot * m + k);
        }
        for row in 0..n {
            if row == col {
                continue;
            }
            let f = a[row * n + col] / a[col * n + col];
            if f == 0.0 {
                continue;
            }
            for k in col..n {
                a[row * n + k] -= f * a[col * n + k];
            }
            for k in 0..m {
                b[row * m + k] -= f * b[col * m + k];
            }
        }
    }
    for row in 0..n {
        let d = a[row * n + row];
        for k in 0..m {
            b[row * m + k] /= d;
        }
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    #[test]
    fn solves_a_small_system() {
        // 2x + y = 5, x + 3y = 10 -> x = 1, y = 3
        let x = super::solve(vec![2.0, 1.0, 1.0, 3.0], vec![5.0, 10.0], 2, 1).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 3.0).abs() < 1e-12);
        assert!(super::solve(vec![1.0, 2.0, 2.0, 4.0], vec![1.0, 2.0], 2, 1).is_none());
    }
}
