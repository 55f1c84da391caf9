//! Task vectors keyed by their exact bytes: deduplication within a batch (a batch of 256 x 5
//! rows draws from a few hundred tasks, so the task products are computed once per distinct
//! task) and the per-task product cache used when acting.

use std::collections::HashMap;

/// The exact bit pattern of a task vector (so `0.0` and `-0.0` are different keys: a cache
/// miss is always safe).
pub type TaskKey = Vec<u32>;

/// The key of one task vector.
pub fn key(task: &[f32]) -> TaskKey {
    task.iter().map(|x| x.to_bits()).collect()
}

/// Distinct rows of `tasks` (`[rows, dim]`) in first-seen order and, per row, its index
/// among them.
pub fn unique_rows(tasks: &[f32], dim: usize) -> (Vec<f32>, Vec<u32>) {
    let mut seen: HashMap<TaskKey, u32> = HashMap::new();
    let mut unique = Vec::new();
    let mut index = Vec::with_capacity(tasks.len() / dim.max(1));
    for row in tasks.chunks_exact(dim) {
        let next = seen.len() as u32;
        let id = *seen.entry(key(row)).or_insert_with(|| {
            unique.extend_from_slice(row);
            next
        });
        index.push(id);
    }
    (unique, index)
}

/// Task products (`W2 z`, `W4 z` of every member) by task, for acting. Valid for one set of
/// weights: the owner clears it whenever the weights change.
#[derive(Debug, Default)]
pub struct TaskCache {
    rows: HashMap<TaskKey, Vec<f32>>,
    limit: usize,
}

impl TaskCache {
    /// A cache holding at most `limit` tasks (then it starts over).
    pub fn new(limit: usize) -> Self {
        Self { rows: HashMap::new(), limit }
    }

    /// The cached products of a task.
    pub fn get(&self, task: &[f32]) -> Option<&[f32]> {
        self.rows.get(&key(task)).map(Vec::as_slice)
    }

    /// Remember a task's products.
    pub fn insert(&mut self, task: &[f32], products: Vec<f32>) {
        if self.rows.len() >= self.limit {
            self.rows.clear();
        }
        self.rows.insert(key(task), products);
    }

    /// Forget everything (weights changed).
    pub fn clear(&mut self) {
        self.rows.clear();
    }

    /// Tasks cached.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unique_rows_maps_every_row() {
        let t = [1.0, 2.0, 3.0, 4.0, 1.0, 2.0, 5.0, 6.0];
        let (u, idx) = unique_rows(&t, 2);
        assert_eq!(u, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(idx, vec![0, 1, 0, 2]);
    }
}
