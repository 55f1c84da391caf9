//! AdamW over the network's variables, with its moments and step count exposed so a
//! checkpoint can resume training exactly (candle-nn's AdamW keeps them private).
//! The update is PyTorch's: decoupled decay, bias-corrected moments.

use std::collections::HashMap;

use candle_core::backprop::GradStore;
use candle_core::{Device, Tensor, Var};
use rayon::prelude::*;

/// Elements per parallel work item of the update.
const CHUNK: usize = 1 << 14;

/// Hyperparameters of one update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdamParams {
    /// Learning rate of this update (after warm-up).
    pub lr: f64,
    /// Decoupled weight decay.
    pub weight_decay: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Denominator epsilon.
    pub eps: f64,
}

#[derive(Debug)]
struct Slot {
    name: String,
    var: Var,
    m: Vec<f32>,
    v: Vec<f32>,
}

/// The optimiser and its state.
#[derive(Debug)]
pub struct AdamW {
    slots: Vec<Slot>,
    step: u64,
}

impl AdamW {
    /// Zero moments for `vars` (name, variable); updated in name order.
    pub fn new(mut vars: Vec<(String, Var)>) -> Self {
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        let slots = vars
            .into_iter()
            .map(|(name, var)| {
                let n = var.elem_count();
                Slot { name, var, m: vec![0.0; n], v: vec![0.0; n] }
            })
            .collect();
        Self { slots, step: 0 }
    }

    /// Updates taken so far.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// One update from `grads`; returns the global gradient L2 norm (before the update).
    /// A variable without a gradient is treated as having a zero gradient (decay still applies).
    pub fn step(&mut self, grads: &GradStore, p: AdamParams) -> candle_core::Result<f64> {
        self.step += 1;
        let t = self.step as i32;
        let bc1 = 1.0 - p.beta1.powi(t);
        let bc2 = 1.0 - p.beta2.powi(t);
        let decay = (1.0 - p.lr * p.weight_decay) as f32;
        let step_size = (p.lr / bc1) as f32;
        let (b1, b2, eps, inv_bc2) =
            (p.beta1 as f32, p.beta2 as f32, p.eps as f32, (1.0 / bc2) as f32);
        let mut sq_norm = 0f64;
        for slot in &mut self.slots {
            let n = slot.m.len();
            let g = match grads.get(slot.var.as_tensor()) {
                Some(g) => g.flatten_all()?.to_vec1::<f32>()?,
                None => vec![0.0; n],
            };
            sq_norm += g.iter().map(|&x| f64::from(x) * f64::from(x)).sum::<f64>();
            let mut theta = slot.var.as_tensor().flatten_all()?.to_vec1::<f32>()?;
            theta
                .par_chunks_mut(CHUNK)
                .zip(slot.m.par_chunks_mut(CHUNK))
                .zip(slot.v.par_chunks_mut(CHUNK))
                .zip(g.par_chunks(CHUNK))
                .for_each(|(((th, m), v), g)| {
                    for (((th, m), v), &g) in th.iter_mut().zip(m).zip(v).zip(g) {
                        *m = b1 * *m + (1.0 - b1) * g;
                        *v = b2 * *v + (1.0 - b2) * g * g;
                        *th = *th * decay - step_size * *m / ((*v * inv_bc2).sqrt() + eps);
                    }
                });
            let shape = slot.var.shape().clone();
            slot.var.set(&Tensor::from_vec(theta, shape, slot.var.device())?)?;
        }
        Ok(sq_norm.sqrt())
    }

    /// The state as named tensors: `adam.m.<var>`, `adam.v.<var>`, `adam.step`.
    pub fn state(&self, device: &Device) -> candle_core::Result<HashMap<String, Tensor>> {
        let mut out = HashMap::new();
        for s in &self.slots {
            let shape = s.var.shape().clone();
            out.insert(
                format!("adam.m.{}", s.name),
                Tensor::from_slice(&s.m, shape.clone(), device)?,
            );
            out.insert(format!("adam.v.{}", s.name), Tensor::from_slice(&s.v, shape, device)?);
        }
        let step = i64::try_from(self.step).unwrap_or(i64::MAX);
        out.insert("adam.step".into(), Tensor::new(&[step], device)?);
        Ok(out)
    }

    /// Restore the state written by [`AdamW::state`]; every entry must be present with the
    /// variable's shape. Returns a description of the first problem.
    pub fn restore(&mut self, state: &HashMap<String, Tensor>) -> Result<(), String> {
        let step = state.get("adam.step").ok_or("missing `adam.step`")?;
        let step = step
            .flatten_all()
            .and_then(|t| t.to_vec1::<i64>())
            .map_err(|e| format!("`adam.step`: {e}"))?;
        let step =
            step.first().copied().filter(|s| *s >= 0).ok_or("`adam.step` is empty or negative")?;
        let mut restored = Vec::with_capacity(self.slots.len());
        for s in &self.slots {
            let get = |kind: &str| -> Result<Vec<f32>, String> {
                let key = format!("adam.{kind}.{}", s.name);
                let t = state.get(&key).ok_or_else(|| format!("missing `{key}`"))?;
                if t.shape() != s.var.shape() {
                    return Err(format!(
                        "`{key}` has shape {:?}, expected {:?}",
                        t.dims(),
                        s.var.dims()
                    ));
                }
                t.flatten_all()
                    .and_then(|t| t.to_vec1::<f32>())
                    .map_err(|e| format!("`{key}`: {e}"))
            };
            restored.push((get("m")?, get("v")?));
        }
        for (s, (m, v)) in self.slots.iter_mut().zip(restored) {
            s.m = m;
            s.v = v;
        }
        self.step = step as u64;
        Ok(())
    }
}
