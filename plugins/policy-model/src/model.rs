//! The graph Q model: online ensemble, target ensemble, AdamW, the task-product cache, and the
//! training step, acting and checkpoints that use them.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use murmur_policy_api::{QView, TrainBatchView};

use crate::act::{self, Snapshot};
use crate::adamw::{AdamParams, AdamW};
use crate::checkpoint::{self, CONFIG_FILE, MODEL_FILE, STATE_FILE, TARGET_PREFIX};
use crate::config::ModelConfig;
use crate::error::ModelError;
use crate::init::seeded_varmap;
use crate::loss::{td_loss, td_targets};
use crate::network::{param_specs, GraphQ};
use crate::objective::StepObjective;
use crate::target::Target;
use crate::task_rows::{unique_rows, TaskCache};

/// Tasks whose products are kept for acting (16 KB each at hidden 1024 x 2 members).
const CACHE_TASKS: usize = 1024;

/// The device the model runs on: CPU, or the first GPU with the `cuda` feature.
pub fn default_device() -> Result<Device, ModelError> {
    #[cfg(feature = "cuda")]
    {
        Ok(Device::new_cuda(0)?)
    }
    #[cfg(not(feature = "cuda"))]
    {
        Ok(Device::Cpu)
    }
}

/// Metrics of one update (the JSON `train_step` returns).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepMetrics {
    /// Total loss: TD loss plus regulariser, summed over members.
    pub loss: f32,
    /// TD loss per member (mean over members).
    pub td_loss: f32,
    /// Mean of the ensemble-min Q over rows and actions.
    pub q_mean: f32,
    /// Max of the ensemble-min Q over rows and actions.
    pub q_max: f32,
    /// Mean TD target.
    pub target_mean: f32,
    /// Regulariser value per member, when the objective has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reg: Option<f32>,
    /// Updates taken, including this one.
    pub step: u64,
    /// Learning rate of this update.
    pub lr: f64,
    /// Global gradient L2 norm.
    pub grad_norm: f64,
}

/// The model and everything training it needs.
pub struct GraphQModel {
    cfg: ModelConfig,
    device: Device,
    vars: VarMap,
    online: GraphQ,
    target: Target,
    opt: AdamW,
    cache: TaskCache,
    /// Acting weights, rebuilt lazily after the weights change.
    snapshot: Option<Snapshot>,
}

impl std::fmt::Debug for GraphQModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphQModel")
            .field("cfg", &self.cfg)
            .field("step", &self.step_count())
            .finish_non_exhaustive()
    }
}

fn shape_err(msg: String) -> ModelError {
    ModelError::Shape(msg)
}

impl GraphQModel {
    /// Fresh, seeded weights for `cfg` on the default device.
    pub fn new(cfg: ModelConfig) -> Result<Self, ModelError> {
        Self::on_device(cfg, default_device()?)
    }

    /// Fresh, seeded weights on a given device.
    pub fn on_device(cfg: ModelConfig, device: Device) -> Result<Self, ModelError> {
        cfg.validate()?;
        let vars = seeded_varmap(&param_specs(&cfg), cfg.seed, &device)?;
        let online =
            GraphQ::new(&cfg, VarBuilder::from_varmap(&vars, candle_core::DType::F32, &device))?;
        let target = Target::copy_of(&cfg, &online_tensors(&vars)?, &device)?;
        let opt = AdamW::new(named_vars(&vars)?);
        Ok(Self {
            cfg,
            device,
            vars,
            online,
            target,
            opt,
            cache: TaskCache::new(CACHE_TASKS),
            snapshot: None,
        })
    }

    /// The resolved config.
    pub fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    /// The online network.
    pub fn online(&self) -> &GraphQ {
        &self.online
    }

    /// The target network.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// Updates taken.
    pub fn step_count(&self) -> u64 {
        self.opt.step_count()
    }

    /// Tasks in the acting cache.
    pub fn cached_tasks(&self) -> usize {
        self.cache.len()
    }

    fn online_tensors(&self) -> Result<HashMap<String, Tensor>, ModelError> {
        online_tensors(&self.vars)
    }

    /// The learning rate of update number `step` (1-based).
    pub fn lr_at(&self, step: u64) -> f64 {
        self.cfg.lr_at(step)
    }

    fn check_batch(&self, b: &TrainBatchView<'_>) -> Result<(), ModelError> {
        b.validate().map_err(|e| shape_err(e.0))?;
        if b.batch == 0 || b.agents == 0 {
            return Err(shape_err(format!("empty batch ({} rows x {} agents)", b.batch, b.agents)));
        }
        if b.obs_dim != self.cfg.obs_dim || b.task_dim != self.cfg.task_dim {
            return Err(shape_err(format!(
                "batch has obs_dim {} and task_dim {}, the model was configured for {} and {}",
                b.obs_dim, b.task_dim, self.cfg.obs_dim, self.cfg.task_dim
            )));
        }
        if let Some(a) = b.actions.iter().find(|&&a| a as usize >= self.cfg.actions) {
            return Err(shape_err(format!(
                "batch action {a} out of range 0..{}",
                self.cfg.actions
            )));
        }
        Ok(())
    }

    /// Both networks' inputs for a batch: observations as tensors and, per row, the
    /// distinct-task index.
    fn task_inputs(&self, tasks: &[f32]) -> Result<(Tensor, Tensor), ModelError> {
        let (unique, index) = unique_rows(tasks, self.cfg.task_dim);
        let n = unique.len() / self.cfg.task_dim;
        let rows = index.len();
        Ok((
            Tensor::from_vec(unique, (n, self.cfg.task_dim), &self.device)?,
            Tensor::from_vec(index, rows, &self.device)?,
        ))
    }

    /// One gradient update. See `docs/model.md` for the loss.
    pub fn train_step(
        &mut self,
        b: &TrainBatchView<'_>,
        objective: &dyn StepObjective,
    ) -> Result<StepMetrics, ModelError> {
        self.check_batch(b)?;
        let (rows, a, e) = (b.batch * b.agents, self.cfg.actions, self.cfg.ensemble);
        let (tasks, index) = self.task_inputs(b.tasks)?;
        let obs = Tensor::from_slice(b.obs, (rows, self.cfg.obs_dim), &self.device)?;
        let next_obs = Tensor::from_slice(b.next_obs, (rows, self.cfg.obs_dim), &self.device)?;

        // Target: r + (1 - done) gamma V(s'), V from the objective on the min over target members.
        let tnet = self.target.net();
        let q_next = tnet.forward(
            &next_obs,
            &tnet.task_products(&tasks)?.index_select(&index, 0)?,
            b.batch,
            b.agents,
        )?;
        let q_next = q_next.min(0)?.flatten_all()?.to_vec1::<f32>()?;
        let mut v = vec![0f32; rows];
        objective
            .next_value(
                QView::new(&q_next, rows, a).map_err(|e| ModelError::Objective(e.0))?,
                &mut v,
            )
            .map_err(|e| ModelError::Objective(e.0))?;
        let y = td_targets(b.rewards, b.dones, &v, self.cfg.gamma);
        let y_t = Tensor::from_slice(&y, rows, &self.device)?;

        // Online Q of the data actions, every member.
        let q = self.online.forward(
            &obs,
            &self.online.task_products(&tasks)?.index_select(&index, 0)?,
            b.batch,
            b.agents,
        )?;
        let act = Tensor::from_slice(b.actions, (1, rows, 1), &self.device)?
            .broadcast_as((e, rows, 1))?
            .contiguous()?;
        let q_data = q.gather(&act, 2)?.squeeze(2)?;
        let td = td_loss(&q_data, &y_t, &self.cfg)?;
        let (loss, reg) = self.add_regularizer(td.clone(), &q, b.actions, objective)?;

        let grads = loss.backward()?;
        let step = self.opt.step_count() + 1;
        let lr = self.lr_at(step);
        let grad_norm = self.opt.step(
            &grads,
            AdamParams {
                lr,
                weight_decay: self.cfg.weight_decay,
                beta1: self.cfg.adam_beta1,
                beta2: self.cfg.adam_beta2,
                eps: self.cfg.adam_eps,
            },
        )?;
        self.target.update(&self.cfg, &self.online_tensors()?, &self.device)?;
        self.weights_changed();

        let q_min = q.detach().min(0)?.flatten_all()?.to_vec1::<f32>()?;
        let td_value = td.to_scalar::<f32>()?;
        Ok(StepMetrics {
            loss: td_value + reg.map_or(0.0, |r| r * e as f32),
            td_loss: td_value / e as f32,
            q_mean: q_min.iter().sum::<f32>() / q_min.len() as f32,
            q_max: q_min.iter().copied().fold(f32::NEG_INFINITY, f32::max),
            target_mean: y.iter().sum::<f32>() / rows as f32,
            reg,
            step,
            lr,
            grad_norm,
        })
    }

    /// Add the objective's regulariser (if any) for every member: its gradient with respect
    /// to the member's Q values enters as `sum(grad * q)` with `grad` constant, so autograd
    /// sees exactly that gradient. Returns the loss and the mean regulariser value.
    fn add_regularizer(
        &self,
        mut loss: Tensor,
        q: &Tensor,
        actions: &[u32],
        objective: &dyn StepObjective,
    ) -> Result<(Tensor, Option<f32>), ModelError> {
        if !objective.has_regularizer() {
            return Ok((loss, None));
        }
        let (e, rows, a) = q.dims3()?;
        let mut total = 0f32;
        for m in 0..e {
            let qm = q.get(m)?;
            let values = qm.flatten_all()?.to_vec1::<f32>()?;
            let mut grad = vec![0f32; values.len()];
            let view = QView::new(&values, rows, a).map_err(|e| ModelError::Objective(e.0))?;
            total += objective
                .regularizer(view, actions, &mut grad)
                .map_err(|e| ModelError::Objective(e.0))?;
            let g = Tensor::from_vec(grad, (rows, a), &self.device)?;
            loss = (loss + (qm * g)?.sum_all()?)?;
        }
        Ok((loss, Some(total / e as f32)))
    }

    /// Forget everything derived from the old weights.
    fn weights_changed(&mut self) {
        self.cache.clear();
        self.snapshot = None;
    }

    /// Ensemble-min Q values `[batch, agents, actions]` into `out`. Task products come from
    /// the cache (computed once per task vector until the weights change); a few agents go
    /// through the acting path, larger batches through candle.
    pub fn q_values(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        batch: usize,
        agents: usize,
        out: &mut [f32],
    ) -> Result<(), ModelError> {
        let rows = self.check_act_input(obs, tasks, batch, agents)?;
        let q = if rows <= act::MAX_ROWS && self.device.is_cpu() {
            let products = self.cached_products(tasks)?;
            if self.snapshot.is_none() {
                self.snapshot = Some(Snapshot::of(&self.online, self.cfg.act_precision)?);
            }
            match &self.snapshot {
                Some(s) => s.q_min(obs, &products, batch, agents),
                None => return Err(ModelError::Shape("acting weights unavailable".into())),
            }
        } else {
            self.q_all(obs, tasks, batch, agents)?.min(0)?.flatten_all()?.to_vec1::<f32>()?
        };
        if out.len() != q.len() {
            return Err(shape_err(format!(
                "q output holds {} values, expected {} ({batch} x {agents} x {})",
                out.len(),
                q.len(),
                self.cfg.actions
            )));
        }
        out.copy_from_slice(&q);
        Ok(())
    }

    /// Every member's Q values `[E, batch * agents, actions]` (cached task products).
    pub fn q_all(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        batch: usize,
        agents: usize,
    ) -> Result<Tensor, ModelError> {
        let rows = self.check_act_input(obs, tasks, batch, agents)?;
        let od = self.cfg.obs_dim;
        let products = self.cached_products(tasks)?;
        let products =
            Tensor::from_vec(products, (rows, self.online.product_width()), &self.device)?;
        let obs = Tensor::from_slice(obs, (rows, od), &self.device)?;
        Ok(self.online.forward(&obs, &products, batch, agents)?)
    }

    fn check_act_input(
        &self,
        obs: &[f32],
        tasks: &[f32],
        batch: usize,
        agents: usize,
    ) -> Result<usize, ModelError> {
        let rows = batch
            .checked_mul(agents)
            .ok_or_else(|| shape_err("batch x agents overflows".into()))?;
        let (od, td) = (self.cfg.obs_dim, self.cfg.task_dim);
        if rows == 0 || obs.len() != rows * od || tasks.len() != rows * td {
            return Err(shape_err(format!(
                "q_values: {} observation and {} task values for {batch} x {agents} agents (need {} and {}, obs_dim {od}, task_dim {td})",
                obs.len(),
                tasks.len(),
                rows * od,
                rows * td
            )));
        }
        Ok(rows)
    }

    /// Task products for every row, filling the cache for tasks not seen since the weights
    /// last changed.
    fn cached_products(&mut self, tasks: &[f32]) -> Result<Vec<f32>, ModelError> {
        let td = self.cfg.task_dim;
        let misses: Vec<&[f32]> =
            tasks.chunks_exact(td).filter(|t| self.cache.get(t).is_none()).collect();
        if !misses.is_empty() {
            let (unique, _) = unique_rows(&misses.concat(), td);
            let n = unique.len() / td;
            let prod =
                self.online.task_products(&Tensor::from_slice(&unique, (n, td), &self.device)?)?;
            let prod = prod.flatten_all()?.to_vec1::<f32>()?;
            let w = self.online.product_width();
            for (task, p) in unique.chunks_exact(td).zip(prod.chunks_exact(w)) {
                self.cache.insert(task, p.to_vec());
            }
        }
        let mut out = Vec::with_capacity(tasks.len() / td * self.online.product_width());
        for t in tasks.chunks_exact(td) {
            // A miss here means the cache started over mid-call (more distinct tasks than it holds).
            match self.cache.get(t) {
                Some(p) => out.extend_from_slice(p),
                None => {
                    let p = self.online.task_products(&Tensor::from_slice(
                        t,
                        (1, td),
                        &self.device,
                    )?)?;
                    out.extend(p.flatten_all()?.to_vec1::<f32>()?);
                }
            }
        }
        Ok(out)
    }

    /// Write the checkpoint files into `dir` (each atomically; the config last).
    pub fn save(&self, dir: &Path) -> Result<(), ModelError> {
        std::fs::create_dir_all(dir).map_err(|e| {
            ModelError::Checkpoint(format!("cannot create checkpoint dir {}: {e}", dir.display()))
        })?;
        let mut state = self.opt.state(&self.device)?;
        for (k, t) in self.target.tensors() {
            state.insert(format!("{TARGET_PREFIX}{k}"), t.clone());
        }
        checkpoint::save_tensors(&dir.join(STATE_FILE), &state)?;
        checkpoint::save_tensors(&dir.join(MODEL_FILE), &self.online_tensors()?)?;
        checkpoint::save_config(&dir.join(CONFIG_FILE), &self.cfg)
    }

    /// Load a checkpoint written for the same config. Everything is checked before anything
    /// changes. Without `train-state.safetensors` (weights only) the target restarts as a copy
    /// of the weights and the optimiser from step 0.
    pub fn load(&mut self, dir: &Path) -> Result<(), ModelError> {
        checkpoint::check_config(&dir.join(CONFIG_FILE), &self.cfg)?;
        let specs = param_specs(&self.cfg);
        let model_path = dir.join(MODEL_FILE);
        let mut file = checkpoint::read_tensors(&model_path, &self.device)?;
        let online = checkpoint::take_params(&model_path, &mut file, &specs, "")?;
        let state_path = dir.join(STATE_FILE);
        let (target, opt) = if state_path.exists() {
            let mut state = checkpoint::read_tensors(&state_path, &self.device)?;
            let target = checkpoint::take_params(&state_path, &mut state, &specs, TARGET_PREFIX)?;
            let mut opt = AdamW::new(named_vars(&self.vars)?);
            opt.restore(&state)
                .map_err(|e| ModelError::Checkpoint(format!("{}: {e}", state_path.display())))?;
            (Target::from_tensors(&self.cfg, target, &self.device)?, opt)
        } else {
            (
                Target::copy_of(&self.cfg, &online, &self.device)?,
                AdamW::new(named_vars(&self.vars)?),
            )
        };
        for (name, var) in named_vars(&self.vars)? {
            if let Some(t) = online.get(&name) {
                var.set(t)?;
            }
        }
        self.target = target;
        self.opt = opt;
        self.weights_changed();
        Ok(())
    }
}

fn named_vars(vars: &VarMap) -> Result<Vec<(String, candle_core::Var)>, ModelError> {
    let data =
        vars.data().lock().map_err(|_| ModelError::Config("variable map lock poisoned".into()))?;
    let mut out: Vec<_> = data.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

fn online_tensors(vars: &VarMap) -> Result<HashMap<String, Tensor>, ModelError> {
    Ok(named_vars(vars)?.into_iter().map(|(k, v)| (k, v.as_tensor().detach())).collect())
}
