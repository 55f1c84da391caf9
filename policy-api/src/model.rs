//! The policy-model plugin kind: a Q network that trains on batches (with an objective plugin
//! supplying targets), answers Q values for observations and task vectors, and saves/loads
//! its weights (safetensors, with the resolved config beside them).
//!
//! Buffers are row-major. A training batch holds `batch` rows of `agents` agents each:
//! `obs`/`next_obs` `[batch, agents, obs_dim]`, `tasks` `[batch, agents, task_dim]`,
//! `actions`/`rewards`/`dones` `[batch, agents]`. Each agent keeps its task across the step.

use std::ffi::c_void;
use std::marker::PhantomData;

use crate::abi::{StrRef, StrSink};
use crate::objective::{ObjectiveRef, QView};
use crate::shim::{drop_handle, extent, guard, handle_ref, into_handle, slice, slice_mut, text};
use crate::PluginError;

/// A training batch on the wire.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct TrainBatch {
    /// Rows.
    pub batch: usize,
    /// Agents per row.
    pub agents: usize,
    /// Observation width.
    pub obs_dim: usize,
    /// Task vector width.
    pub task_dim: usize,
    /// `[batch, agents, obs_dim]`.
    pub obs: *const f32,
    /// `[batch, agents, obs_dim]`.
    pub next_obs: *const f32,
    /// `[batch, agents, task_dim]`.
    pub tasks: *const f32,
    /// `[batch, agents]`, each `< actions`.
    pub actions: *const u32,
    /// `[batch, agents]`.
    pub rewards: *const f32,
    /// `[batch, agents]`, 0 or 1.
    pub dones: *const f32,
}

/// A training batch as slices (what a model implementation sees).
#[derive(Debug, Clone, Copy)]
pub struct TrainBatchView<'a> {
    /// Rows.
    pub batch: usize,
    /// Agents per row.
    pub agents: usize,
    /// Observation width.
    pub obs_dim: usize,
    /// Task vector width.
    pub task_dim: usize,
    /// `[batch, agents, obs_dim]`.
    pub obs: &'a [f32],
    /// `[batch, agents, obs_dim]`.
    pub next_obs: &'a [f32],
    /// `[batch, agents, task_dim]`.
    pub tasks: &'a [f32],
    /// `[batch, agents]`.
    pub actions: &'a [u32],
    /// `[batch, agents]`.
    pub rewards: &'a [f32],
    /// `[batch, agents]`.
    pub dones: &'a [f32],
}

impl<'a> TrainBatchView<'a> {
    /// The wire form, borrowing these slices (for the host).
    pub fn to_raw(&self) -> TrainBatch {
        TrainBatch {
            batch: self.batch,
            agents: self.agents,
            obs_dim: self.obs_dim,
            task_dim: self.task_dim,
            obs: self.obs.as_ptr(),
            next_obs: self.next_obs.as_ptr(),
            tasks: self.tasks.as_ptr(),
            actions: self.actions.as_ptr(),
            rewards: self.rewards.as_ptr(),
            dones: self.dones.as_ptr(),
        }
    }

    /// Check that every slice has the length its dimensions say.
    pub fn validate(&self) -> Result<(), PluginError> {
        let rows = extent(&[self.batch, self.agents], "batch")?;
        let o = extent(&[rows, self.obs_dim], "obs")?;
        let t = extent(&[rows, self.task_dim], "tasks")?;
        let checks = [
            ("obs", self.obs.len(), o),
            ("next_obs", self.next_obs.len(), o),
            ("tasks", self.tasks.len(), t),
            ("actions", self.actions.len(), rows),
            ("rewards", self.rewards.len(), rows),
            ("dones", self.dones.len(), rows),
        ];
        for (name, got, want) in checks {
            if got != want {
                return Err(PluginError(format!("batch.{name}: {got} values, expected {want}")));
            }
        }
        Ok(())
    }

    /// Rebuild slices from the wire form.
    ///
    /// # Safety
    /// Every pointer must cover the extent its dimensions imply, alive for `'a`.
    pub unsafe fn from_raw(b: &TrainBatch) -> Result<Self, PluginError> {
        let rows = extent(&[b.batch, b.agents], "batch")?;
        let o = extent(&[rows, b.obs_dim], "obs")?;
        let t = extent(&[rows, b.task_dim], "tasks")?;
        // SAFETY: forwarded contract.
        unsafe {
            Ok(Self {
                batch: b.batch,
                agents: b.agents,
                obs_dim: b.obs_dim,
                task_dim: b.task_dim,
                obs: slice(b.obs, o, "batch.obs")?,
                next_obs: slice(b.next_obs, o, "batch.next_obs")?,
                tasks: slice(b.tasks, t, "batch.tasks")?,
                actions: slice(b.actions, rows, "batch.actions")?,
                rewards: slice(b.rewards, rows, "batch.rewards")?,
                dones: slice(b.dones, rows, "batch.dones")?,
            })
        }
    }
}

/// The objective a training step must use, callable safely for the duration of the step.
#[derive(Debug, Clone, Copy)]
pub struct BoundObjective<'a> {
    inner: ObjectiveRef,
    _call: PhantomData<&'a ()>,
}

impl BoundObjective<'_> {
    /// `V(s')` per row of next-state Q values.
    pub fn next_value(&self, q_next: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        // SAFETY: a BoundObjective is only made by the training shim from the host's live
        // objective, and cannot outlive that call ('a).
        unsafe { self.inner.next_value(q_next, out) }
    }

    /// Whether the objective adds a regulariser.
    pub fn has_regularizer(&self) -> bool {
        // SAFETY: as in `next_value`.
        unsafe { self.inner.has_regularizer() }
    }

    /// The regulariser's value and gradient with respect to `q`.
    pub fn regularizer(
        &self,
        q: QView<'_>,
        data_actions: &[u32],
        grad: &mut [f32],
    ) -> Result<f32, PluginError> {
        // SAFETY: as in `next_value`.
        unsafe { self.inner.regularizer(q, data_actions, grad) }
    }
}

/// What a policy-model plugin implements.
pub trait PolicyModel: Sized + Send + 'static {
    /// Build from a TOML config (fresh weights, seeded). Unknown keys must be refused.
    fn new(config: &str) -> Result<Self, PluginError>;
    /// The resolved config as JSON, including at least `obs_dim`, `task_dim`, `actions`.
    fn describe(&self) -> String;
    /// One gradient update; returns metrics as a JSON object (e.g. loss, q_mean).
    fn train_step(
        &mut self,
        batch: TrainBatchView<'_>,
        objective: BoundObjective<'_>,
    ) -> Result<String, PluginError>;
    /// Q values (ensemble-reduced) for `[batch, agents]` observations with their task
    /// vectors; writes `[batch, agents, actions]`.
    fn q_values(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        batch: usize,
        agents: usize,
        out: &mut [f32],
    ) -> Result<(), PluginError>;
    /// Save weights and resolved config into `dir` (atomically).
    fn save(&self, dir: &str) -> Result<(), PluginError>;
    /// Load weights from `dir`; refuse a checkpoint of another config.
    fn load(&mut self, dir: &str) -> Result<(), PluginError>;
}

/// The model table, contract v1. Entries are only ever appended.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ModelVTable {
    /// Create from a TOML config.
    pub create: unsafe extern "C" fn(config: StrRef, out: *mut *mut c_void, err: StrSink) -> i32,
    /// Destroy an instance.
    pub destroy: unsafe extern "C" fn(handle: *mut c_void),
    /// Resolved config JSON into `out`.
    pub describe: unsafe extern "C" fn(handle: *mut c_void, out: StrSink) -> i32,
    /// One update; metrics JSON into `metrics`.
    pub train_step: unsafe extern "C" fn(
        handle: *mut c_void,
        batch: *const TrainBatch,
        objective: ObjectiveRef,
        metrics: StrSink,
        err: StrSink,
    ) -> i32,
    /// Q values; `obs` `[batch, agents, obs_dim]`, `tasks` `[batch, agents, task_dim]`,
    /// `out` `[batch, agents, actions]` (lengths given so the plugin can check them).
    #[allow(clippy::type_complexity)]
    pub q_values: unsafe extern "C" fn(
        handle: *mut c_void,
        obs: *const f32,
        obs_len: usize,
        tasks: *const f32,
        tasks_len: usize,
        batch: usize,
        agents: usize,
        out: *mut f32,
        out_len: usize,
        err: StrSink,
    ) -> i32,
    /// Save into a directory.
    pub save: unsafe extern "C" fn(handle: *mut c_void, dir: StrRef, err: StrSink) -> i32,
    /// Load from a directory.
    pub load: unsafe extern "C" fn(handle: *mut c_void, dir: StrRef, err: StrSink) -> i32,
}

/// The table for `T`, used by [`export_model!`].
pub const fn vtable<T: PolicyModel>() -> ModelVTable {
    ModelVTable {
        create: create::<T>,
        destroy: destroy::<T>,
        describe: describe::<T>,
        train_step: train_step::<T>,
        q_values: q_values::<T>,
        save: save::<T>,
        load: load::<T>,
    }
}

unsafe extern "C" fn create<T: PolicyModel>(
    config: StrRef,
    out: *mut *mut c_void,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a live sink, a valid string and a writable `out`.
    unsafe {
        guard(err, || {
            let m = T::new(text(config, "model config")?)?;
            *slice_mut(out, 1, "model handle")?.first_mut().ok_or("no handle slot")? =
                into_handle(m);
            Ok(())
        })
    }
}

unsafe extern "C" fn destroy<T: PolicyModel>(handle: *mut c_void) {
    // SAFETY: the host passes a handle made by `create::<T>`, once.
    unsafe { drop_handle::<T>(handle) }
}

unsafe extern "C" fn describe<T: PolicyModel>(handle: *mut c_void, out: StrSink) -> i32 {
    // SAFETY: live handle and sink from the host.
    unsafe {
        guard(out, || {
            let s = handle_ref::<T>(handle)?.describe();
            out.push(&s);
            Ok(())
        })
    }
}

unsafe extern "C" fn train_step<T: PolicyModel>(
    handle: *mut c_void,
    batch: *const TrainBatch,
    objective: ObjectiveRef,
    metrics: StrSink,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a live handle, a batch whose buffers match its dimensions, a
    // live objective for the duration of the call, and live sinks.
    unsafe {
        guard(err, || {
            let m = handle_ref::<T>(handle)?;
            let raw = slice(batch, 1, "batch")?.first().ok_or("no batch")?;
            let view = TrainBatchView::from_raw(raw)?;
            if objective.vtable.is_null() || objective.handle.is_null() {
                return Err(PluginError("train_step: no objective given".into()));
            }
            let bound = BoundObjective { inner: objective, _call: PhantomData };
            let json = m.train_step(view, bound)?;
            metrics.push(&json);
            Ok(())
        })
    }
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn q_values<T: PolicyModel>(
    handle: *mut c_void,
    obs: *const f32,
    obs_len: usize,
    tasks: *const f32,
    tasks_len: usize,
    batch: usize,
    agents: usize,
    out: *mut f32,
    out_len: usize,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a live handle and buffers of the stated lengths.
    unsafe {
        guard(err, || {
            let m = handle_ref::<T>(handle)?;
            let obs = slice(obs, obs_len, "obs")?;
            let tasks = slice(tasks, tasks_len, "tasks")?;
            let out = slice_mut(out, out_len, "q output")?;
            m.q_values(obs, tasks, batch, agents, out)
        })
    }
}

unsafe extern "C" fn save<T: PolicyModel>(handle: *mut c_void, dir: StrRef, err: StrSink) -> i32 {
    // SAFETY: live handle, string and sink from the host.
    unsafe { guard(err, || handle_ref::<T>(handle)?.save(text(dir, "checkpoint dir")?)) }
}

unsafe extern "C" fn load<T: PolicyModel>(handle: *mut c_void, dir: StrRef, err: StrSink) -> i32 {
    // SAFETY: live handle, string and sink from the host.
    unsafe { guard(err, || handle_ref::<T>(handle)?.load(text(dir, "checkpoint dir")?)) }
}

/// Export a [`PolicyModel`] implementation as this library's plugin.
#[macro_export]
macro_rules! export_model {
    ($ty:ty, name = $name:expr, description = $desc:expr $(,)?) => {
        $crate::__export_plugin!(
            $crate::PluginKind::PolicyModel,
            $crate::model::ModelVTable,
            $crate::model::vtable::<$ty>(),
            $name,
            $desc
        );
    };
}
