//! The target network: a slowly moving copy of the online network, updated by Polyak
//! averaging `target <- (1 - polyak) * target + polyak * online` after every update.

use std::collections::HashMap;

use candle_core::{Device, Tensor};
use rayon::prelude::*;

use crate::config::ModelConfig;
use crate::network::GraphQ;

/// Elements per parallel work item of the average.
const CHUNK: usize = 1 << 14;

/// Target parameters (detached plain tensors) and the network reading them.
#[derive(Debug)]
pub struct Target {
    tensors: HashMap<String, Tensor>,
    net: GraphQ,
}

/// `t <- (1 - w) * t + w * o`, element by element.
pub fn polyak_average(target: &mut [f32], online: &[f32], w: f32) {
    target.par_chunks_mut(CHUNK).zip(online.par_chunks(CHUNK)).for_each(|(t, o)| {
        for (t, &o) in t.iter_mut().zip(o) {
            *t += w * (o - *t);
        }
    });
}

impl Target {
    /// A target equal to `online` (detached copies).
    pub fn copy_of(
        cfg: &ModelConfig,
        online: &HashMap<String, Tensor>,
        device: &Device,
    ) -> candle_core::Result<Self> {
        let tensors = online
            .iter()
            .map(|(k, t)| Ok((k.clone(), t.detach().copy()?)))
            .collect::<candle_core::Result<HashMap<_, _>>>()?;
        Self::from_tensors(cfg, tensors, device)
    }

    /// A target from given tensors (a checkpoint).
    pub fn from_tensors(
        cfg: &ModelConfig,
        tensors: HashMap<String, Tensor>,
        device: &Device,
    ) -> candle_core::Result<Self> {
        let net = GraphQ::from_tensors(cfg, tensors.clone(), device)?;
        Ok(Self { tensors, net })
    }

    /// The network to evaluate next-state values with.
    pub fn net(&self) -> &GraphQ {
        &self.net
    }

    /// Named tensors (for checkpoints).
    pub fn tensors(&self) -> &HashMap<String, Tensor> {
        &self.tensors
    }

    /// One Polyak step towards `online`.
    pub fn update(
        &mut self,
        cfg: &ModelConfig,
        online: &HashMap<String, Tensor>,
        device: &Device,
    ) -> candle_core::Result<()> {
        for (name, t) in self.tensors.iter_mut() {
            let Some(o) = online.get(name) else {
                candle_core::bail!("target parameter {name} has no online counterpart")
            };
            let mut tv = t.flatten_all()?.to_vec1::<f32>()?;
            polyak_average(&mut tv, &o.flatten_all()?.to_vec1::<f32>()?, cfg.polyak);
            *t = Tensor::from_vec(tv, t.shape().clone(), device)?;
        }
        self.net = GraphQ::from_tensors(cfg, self.tensors.clone(), device)?;
        Ok(())
    }
}
