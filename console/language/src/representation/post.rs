//! Post-processing fitted on training vectors: an affine map `y = A (x - mean)` that can
//! center, whiten (covariance with shrinkage towards a scaled identity, Cholesky factor) and
//! remove the top-k directions of within-goal scatter (directions along which tasks with the
//! same goal vary: template wording, which a decoder should ignore). Pure Rust: the
//! matrices are small (the encoder's width).

use serde::{Deserialize, Serialize};

use super::RepresentationError;

/// What to fit.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostConfig {
    /// Subtract the training vectors' mean.
    #[serde(default)]
    pub center: bool,
    /// Whiten with the training covariance (implies centering).
    #[serde(default)]
    pub whiten: bool,
    /// Shrinkage of the covariance towards `trace/d * I` before whitening, 0..=1 (default
    /// 0.1): keeps directions the few training vectors do not span from being blown up.
    #[serde(default = "default_shrinkage")]
    pub shrinkage: f64,
    /// Project out this many top directions of within-goal scatter (after whitening, if on;
    /// implies centering). 0 = none.
    #[serde(default)]
    pub remove_within_goal: usize,
}

fn default_shrinkage() -> f64 {
    0.1
}

impl PostConfig {
    /// Whether it does anything.
    pub fn is_identity(&self) -> bool {
        !self.center && !self.whiten && self.remove_within_goal == 0
    }

    /// Check the ranges.
    pub fn check(&self) -> Result<(), RepresentationError> {
        if !(0.0..=1.0).contains(&self.shrinkage) {
            return Err(RepresentationError::Config(format!(
                "post.shrinkage = {} must be within 0..=1",
                self.shrinkage
            )));
        }
        Ok(())
    }
}

/// A fitted affine map, `y = matrix * (x - mean)` (`matrix` row-major `[dim, dim]`; empty =
/// identity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Affine {
    /// Width in and out.
    pub dim: usize,
    /// Subtracted first (`dim` values, or empty for none).
    pub mean: Vec<f64>,
    /// `[dim, dim]` row-major, or empty for the identity.
    pub matrix: Vec<f64>,
}

impl Affine {
    /// Fit on `x` (`[n, dim]`) with each row's goal.
    pub fn fit(
        cfg: &PostConfig,
        x: &[f32],
        dim: usize,
        goals: &[[f64; 2]],
    ) -> Result<Self, RepresentationError> {
        cfg.check()?;
        let n = goals.len();
        if dim == 0 || x.len() != n * dim || n < 2 {
            return Err(RepresentationError::Config(format!(
                "post-processing needs at least 2 vectors of width {dim} (got {} floats for {n} goals)",
                x.len()
            )));
        }
        let rows: Vec<Vec<f64>> =
            x.chunks_exact(dim).map(|r| r.iter().map(|&v| f64::from(v)).collect()).collect();
        if cfg.is_identity() {
            return Ok(Self { dim, mean: Vec::new(), matrix: Vec::new() });
        }
        let mean = column_mean(&rows, dim);
        let centred: Vec<Vec<f64>> = rows.iter().map(|r| sub(r, &mean)).collect();
        let mut m = identity(dim);
        if cfg.whiten {
            let mut c = covariance(&centred, dim);
            let avg = (0..dim).map(|i| c[i * dim + i]).sum::<f64>() / dim as f64;
            for i in 0..dim {
                for j in 0..dim {
                    c[i * dim + j] *= 1.0 - cfg.shrinkage;
                }
                c[i * dim + i] += cfg.shrinkage * avg + 1e-12;
            }
            m = lower_inverse(&cholesky(&c, dim)?, dim);
        }
        if cfg.remove_within_goal > 0 {
            let mapped: Vec<Vec<f64>> = centred.iter().map(|r| mat_vec(&m, r, dim)).collect();
            let scatter = within_goal_scatter(&mapped, goals, dim);
            let dirs = top_eigenvectors(&scatter, dim, cfg.remove_within_goal.min(dim));
            // P = I - U U^T, applied after m.
            let mut p = identity(dim);
            for u in &dirs {
                for i in 0..dim {
                    for j in 0..dim {
                        p[i * dim + j] -= u[i] * u[j];
                    }
                }
            }
            m = mat_mul(&p, &m, dim);
        }
        Ok(Self { dim, mean, matrix: m })
    }

    /// Apply to `x` (`[n, dim]`).
    pub fn apply(&self, x: &[f32]) -> Result<Vec<f32>, RepresentationError> {
        if !x.len().is_multiple_of(self.dim.max(1)) {
            return Err(RepresentationError::Dim { expected: self.dim, got: x.len() });
        }
        Ok(x.chunks_exact(self.dim)
            .flat_map(|r| {
                let v: Vec<f64> = r.iter().map(|&a| f64::from(a)).collect();
                let v = if self.mean.is_empty() { v } else { sub(&v, &self.mean) };
                let v =
                    if self.matrix.is_empty() { v } else { mat_vec(&self.matrix, &v, self.dim) };
                v.into_iter().map(|a| a as f32)
            })
            .collect())
    }

    /// Check sizes after loading.
    pub fn check(&self) -> Result<(), String> {
        let ok_mean = self.mean.is_empty() || self.mean.len() == self.dim;
        let ok_m = self.matrix.is_empty() || self.matrix.len() == self.dim * self.dim;
        let finite = self.mean.iter().chain(&self.matrix).all(|v| v.is_finite());
        if ok_mean && ok_m && finite && self.dim > 0 {
            Ok(())
        } else {
            Err(format!(
                "post-processing of width {} has {} mean and {} matrix values (or non-finite ones)",
                self.dim,
                self.mean.len(),
                self.matrix.len()
            ))
        }
    }
}

fn column_mean(rows: &[Vec<f64>], dim: usize) -> Vec<f64> {
    let mut m = vec![0.0; dim];
    for r in rows {
        m.iter_mut().zip(r).for_each(|(a, b)| *a += b);
    }
    m.iter_mut().for_each(|a| *a /= rows.len() as f64);
    m
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

fn identity(dim: usize) -> Vec<f64> {
    let mut m = vec![0.0; dim * dim];
    (0..dim).for_each(|i| m[i * dim + i] = 1.0);
    m
}

fn outer_add(acc: &mut [f64], v: &[f64], dim: usize) {
    for i in 0..dim {
        let vi = v[i];
        acc[i * dim..(i + 1) * dim].iter_mut().zip(v).for_each(|(a, vj)| *a += vi * vj);
    }
}

fn covariance(centred: &[Vec<f64>], dim: usize) -> Vec<f64> {
    let mut c = vec![0.0; dim * dim];
    centred.iter().for_each(|r| outer_add(&mut c, r, dim));
    let n = (centred.len().max(2) - 1) as f64;
    c.iter_mut().for_each(|a| *a /= n);
    c
}

/// Sum over goals of the scatter of that goal's rows about their own mean.
fn within_goal_scatter(rows: &[Vec<f64>], goals: &[[f64; 2]], dim: usize) -> Vec<f64> {
    let mut s = vec![0.0; dim * dim];
    let mut keys: Vec<[u64; 2]> = goals.iter().map(|g| g.map(f64::to_bits)).collect();
    keys.sort_unstable();
    keys.dedup();
    for k in keys {
        let members: Vec<Vec<f64>> = rows
            .iter()
            .zip(goals)
            .filter(|(_, g)| g.map(f64::to_bits) == k)
            .map(|(r, _)| r.clone())
            .collect();
        let m = column_mean(&members, dim);
        members.iter().for_each(|r| outer_add(&mut s, &sub(r, &m), dim));
    }
    s
}

fn mat_vec(m: &[f64], v: &[f64], dim: usize) -> Vec<f64> {
    m.chunks_exact(dim).map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum()).collect()
}

fn mat_mul(a: &[f64], b: &[f64], dim: usize) -> Vec<f64> {
    let mut c = vec![0.0; dim * dim];
    for i in 0..dim {
        for k in 0..dim {
            let aik = a[i * dim + k];
            if aik != 0.0 {
                let (row, brow) = (&mut c[i * dim..(i + 1) * dim], &b[k * dim..(k + 1) * dim]);
                row.iter_mut().zip(brow).for_each(|(x, y)| *x += aik * y);
            }
        }
    }
    c
}

/// Lower-triangular L with `c = L L^T`.
fn cholesky(c: &[f64], dim: usize) -> Result<Vec<f64>, RepresentationError> {
    let mut l = vec![0.0; dim * dim];
    for i in 0..dim {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i * dim + k] * l[j * dim + k]).sum();
            if i == j {
                let d = c[i * dim + i] - s;
                if d <= 0.0 || !d.is_finite() {
                    return Err(RepresentationError::Config(
                        "the training covariance is not positive definite: raise post.shrinkage"
                            .into(),
                    ));
                }
                l[i * dim + i] = d.sqrt();
            } else {
                l[i * dim + j] = (c[i * dim + j] - s) / l[j * dim + j];
            }
        }
    }
    Ok(l)
}

/// Inverse of a lower-triangular matrix (forward substitution per column): the whitening
/// map `L^-1`, since `L^-1 C L^-T = I`.
fn lower_inverse(l: &[f64], dim: usize) -> Vec<f64> {
    let mut inv = vec![0.0; dim * dim];
    for col in 0..dim {
        for i in col..dim {
            let rhs = if i == col { 1.0 } else { 0.0 };
            let s: f64 = (col..i).map(|k| l[i * dim + k] * inv[k * dim + col]).sum();
            inv[i * dim + col] = (rhs - s) / l[i * dim + i];
        }
    }
    inv
}

/// The `k` leading eigenvectors of a symmetric PSD matrix, by orthogonal (subspace)
/// iteration from a fixed start, so the result is deterministic.
fn top_eigenvectors(s: &[f64], dim: usize, k: usize) -> Vec<Vec<f64>> {
    let mut q: Vec<Vec<f64>> = (0..k)
        .map(|j| {
            (0..dim)
                .map(|i| ((i * 7 + j * 13) % 17) as f64 - 8.0 + if i == j { 10.0 } else { 0.0 })
                .collect()
        })
        .collect();
    for _ in 0..200 {
        q = q.iter().map(|v| mat_vec(s, v, dim)).collect();
        orthonormalise(&mut q);
    }
    q
}

fn orthonormalise(q: &mut [Vec<f64>]) {
    for j in 0..q.len() {
        for p in 0..j {
            let d: f64 = q[j].iter().zip(&q[p]).map(|(a, b)| a * b).sum();
            let prev = q[p].clone();
            q[j].iter_mut().zip(&prev).for_each(|(a, b)| *a -= d * b);
        }
        let n = q[j].iter().map(|a| a * a).sum::<f64>().sqrt().max(1e-300);
        q[j].iter_mut().for_each(|a| *a /= n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data() -> (Vec<f32>, Vec<[f64; 2]>) {
        // 3-D: axis 0 carries the goal, axis 1 varies within a goal (nuisance), axis 2 small noise.
        let mut x = Vec::new();
        let mut goals = Vec::new();
        for g in 0..4 {
            for t in 0..5 {
                x.extend([g as f32, (t as f32 - 2.0) * 3.0, ((g * 5 + t) % 3) as f32 * 0.1]);
                goals.push([g as f64, 0.0]);
            }
        }
        (x, goals)
    }

    #[test]
    fn whitening_gives_unit_covariance_without_shrinkage() {
        let (x, goals) = data();
        let cfg = PostConfig { whiten: true, shrinkage: 0.0, ..Default::default() };
        let a = Affine::fit(&cfg, &x, 3, &goals).unwrap();
        let y = a.apply(&x).unwrap();
        let rows: Vec<Vec<f64>> =
            y.chunks(3).map(|r| r.iter().map(|&v| f64::from(v)).collect()).collect();
        let c = covariance(&rows, 3);
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((c[i * 3 + j] - want).abs() < 1e-4, "cov[{i}][{j}] = {}", c[i * 3 + j]);
            }
        }
    }

    #[test]
    fn removing_within_goal_scatter_drops_the_nuisance_axis() {
        let (x, goals) = data();
        let cfg = PostConfig { remove_within_goal: 1, ..Default::default() };
        let y = Affine::fit(&cfg, &x, 3, &goals).unwrap().apply(&x).unwrap();
        // Axis 1 (the within-goal one) is gone; axis 0 (the goal) survives.
        assert!(y.chunks(3).all(|r| r[1].abs() < 1e-3), "{y:?}");
        assert!((y[45] - y[0] - 3.0).abs() < 1e-3, "goal axis kept: {} {}", y[45], y[0]);
        // Centering alone subtracts the mean.
        let c =
            Affine::fit(&PostConfig { center: true, ..Default::default() }, &x, 3, &goals).unwrap();
        assert!((c.apply(&x).unwrap()[0] + 1.5).abs() < 1e-6);
    }

    #[test]
    fn bad_input_is_refused() {
        let (x, goals) = data();
        assert!(Affine::fit(&PostConfig::default(), &x[..5], 3, &goals).is_err());
        let bad = PostConfig { whiten: true, shrinkage: 2.0, ..Default::default() };
        assert!(Affine::fit(&bad, &x, 3, &goals).unwrap_err().to_string().contains("shrinkage"));
        let a =
            Affine::fit(&PostConfig { center: true, ..Default::default() }, &x, 3, &goals).unwrap();
        assert!(a.apply(&x[..4]).is_err());
    }
}
