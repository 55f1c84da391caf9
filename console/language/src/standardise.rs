//! Task-vector standardisation. Sentence embeddings of the task catalogue are nearly parallel
//! (MiniLM: cosine 0.88 between "north edge" and "south edge" in the same template), so the
//! goal lives in a small spread around a large common mean. Subtracting the training tasks'
//! mean and dividing by their RMS spread gives the network inputs of unit scale where the
//! tasks differ. The transform is fitted on training tasks only, saved with every checkpoint
//! (`tasks.json`), and must be applied to every vector given to that checkpoint's model.

use serde::{Deserialize, Serialize};

use crate::TaskTable;

/// `z -> (z - mean) / scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskTransform {
    /// Mean training-task vector.
    pub mean: Vec<f32>,
    /// RMS of the centred components.
    pub scale: f32,
}

impl TaskTransform {
    /// Fit on `table` (the training tasks).
    pub fn fit(table: &TaskTable) -> Self {
        let (n, d) = (table.len().max(1), table.dim);
        let mut mean = vec![0.0f64; d];
        for i in 0..table.len() {
            for (m, x) in mean.iter_mut().zip(table.vector(i)) {
                *m += f64::from(*x) / n as f64;
            }
        }
        let mut sq = 0.0f64;
        for i in 0..table.len() {
            sq += table
                .vector(i)
                .iter()
                .zip(&mean)
                .map(|(x, m)| (f64::from(*x) - m).powi(2))
                .sum::<f64>();
        }
        let rms = (sq / (n * d.max(1)) as f64).sqrt();
        let scale = if rms > 1e-12 { rms as f32 } else { 1.0 };
        Self { mean: mean.into_iter().map(|m| m as f32).collect(), scale }
    }

    /// The identity (for a model trained on raw vectors).
    pub fn identity(dim: usize) -> Self {
        Self { mean: vec![0.0; dim], scale: 1.0 }
    }

    /// Transform one vector in place.
    pub fn apply(&self, v: &mut [f32]) {
        for (x, m) in v.iter_mut().zip(&self.mean) {
            *x = (*x - m) / self.scale;
        }
    }

    /// Transform every vector of `table`.
    pub fn apply_table(&self, table: &mut TaskTable) {
        let d = table.dim;
        if d == 0 {
            return;
        }
        for row in table.vectors.chunks_mut(d) {
            self.apply(row);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centres_and_scales_the_training_tasks() {
        let vectors = vec![vec![1.0, 0.9], vec![1.0, 1.1], vec![1.2, 1.0], vec![0.8, 1.0]];
        let mut t = TaskTable::new(&vectors, vec![[0.0, 0.0]; 4]).unwrap();
        let tr = TaskTransform::fit(&t);
        tr.apply_table(&mut t);
        let mean: f32 = t.vectors.iter().sum::<f32>() / 8.0;
        let rms = (t.vectors.iter().map(|x| x * x).sum::<f32>() / 8.0).sqrt();
        assert!(mean.abs() < 1e-6 && (rms - 1.0).abs() < 1e-5, "{mean} {rms}");
        let mut v = vec![1.0, 1.0];
        TaskTransform::identity(2).apply(&mut v);
        assert_eq!(v, vec![1.0, 1.0]);
    }
}
