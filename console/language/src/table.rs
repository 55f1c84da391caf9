//! Tasks as the sampler needs them: a task vector and a goal per task, in one flat table.

/// `count` tasks: flat `[count, dim]` task vectors and each task's goal `[north, east]`.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskTable {
    /// Task vector width.
    pub dim: usize,
    /// `[count, dim]`, row-major.
    pub vectors: Vec<f32>,
    /// Goal of each task, metres.
    pub goals: Vec<[f64; 2]>,
}

impl TaskTable {
    /// Build from per-task vectors (all of width `dim`) and goals.
    pub fn new(vectors: &[Vec<f32>], goals: Vec<[f64; 2]>) -> anyhow::Result<Self> {
        if vectors.len() != goals.len() {
            anyhow::bail!("{} task vectors for {} goals", vectors.len(), goals.len());
        }
        let dim = vectors.first().map_or(0, Vec::len);
        if let Some(i) = vectors.iter().position(|v| v.len() != dim) {
            anyhow::bail!("task vector {i} has width {}, the first has {dim}", vectors[i].len());
        }
        Ok(Self { dim, vectors: vectors.concat(), goals })
    }

    /// Number of tasks.
    pub fn len(&self) -> usize {
        self.goals.len()
    }

    /// True when there are no tasks.
    pub fn is_empty(&self) -> bool {
        self.goals.is_empty()
    }

    /// Task `i`'s vector.
    pub fn vector(&self, i: usize) -> &[f32] {
        &self.vectors[i * self.dim..(i + 1) * self.dim]
    }
}
