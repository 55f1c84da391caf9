//! A live policy-model instance, called safely from the host.

use std::ffi::c_void;
use std::sync::Arc;

use super::{call, CallError, InstanceError, ObjectiveInstance, PluginLibrary};
use crate::abi::{PluginKind, StrRef, StrSink};
use crate::model::{ModelVTable, TrainBatchView};

/// A model created from a plugin library; destroyed (on its side) when dropped.
#[derive(Debug)]
pub struct ModelInstance {
    lib: Arc<PluginLibrary>,
    vtable: *const ModelVTable,
    handle: *mut c_void,
}

// SAFETY: `PolicyModel: Send`, and every call takes `&mut self` or `&self` on one thread.
unsafe impl Send for ModelInstance {}

impl ModelInstance {
    /// Create a fresh model from a TOML config.
    pub fn create(lib: &Arc<PluginLibrary>, config: &str) -> Result<Self, InstanceError> {
        let vtable = lib
            .table(PluginKind::PolicyModel, std::mem::size_of::<ModelVTable>())?
            .cast::<ModelVTable>();
        let mut handle = std::ptr::null_mut();
        // SAFETY: the table was checked for kind and size.
        call(&lib.info().name, |err| unsafe {
            ((*vtable).create)(StrRef::new(config), &mut handle, err)
        })?;
        Ok(Self { lib: lib.clone(), vtable, handle })
    }

    fn name(&self) -> &str {
        &self.lib.info().name
    }

    /// The resolved config as JSON.
    pub fn describe(&self) -> Result<String, CallError> {
        let mut out = String::new();
        let sink = StrSink::collect(&mut out);
        // SAFETY: live handle; the sink outlives the call.
        call(self.name(), |_err| unsafe { ((*self.vtable).describe)(self.handle, sink) })?;
        Ok(out)
    }

    /// One training update with `objective`; returns the metrics JSON.
    pub fn train_step(
        &mut self,
        batch: &TrainBatchView<'_>,
        objective: &ObjectiveInstance,
    ) -> Result<String, CallError> {
        batch
            .validate()
            .map_err(|e| CallError { plugin: self.name().to_string(), message: e.0 })?;
        let raw = batch.to_raw();
        let mut metrics = String::new();
        let msink = StrSink::collect(&mut metrics);
        // SAFETY: live handle; the batch buffers were validated against their dimensions and
        // outlive the call; the objective is live for the call.
        call(self.name(), |err| unsafe {
            ((*self.vtable).train_step)(self.handle, &raw, objective.as_ref(), msink, err)
        })?;
        Ok(metrics)
    }

    /// Q values for `[batch, agents]` observations and task vectors, written to `out`
    /// (`[batch, agents, actions]`).
    pub fn q_values(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        batch: usize,
        agents: usize,
        out: &mut [f32],
    ) -> Result<(), CallError> {
        // SAFETY: live handle; every buffer's length is passed so the plugin checks extents.
        call(self.name(), |err| unsafe {
            ((*self.vtable).q_values)(
                self.handle,
                obs.as_ptr(),
                obs.len(),
                tasks.as_ptr(),
                tasks.len(),
                batch,
                agents,
                out.as_mut_ptr(),
                out.len(),
                err,
            )
        })
    }

    /// Save weights and resolved config into `dir`.
    pub fn save(&self, dir: &str) -> Result<(), CallError> {
        // SAFETY: live handle and string.
        call(self.name(), |err| unsafe {
            ((*self.vtable).save)(self.handle, StrRef::new(dir), err)
        })
    }

    /// Load weights from `dir`.
    pub fn load(&mut self, dir: &str) -> Result<(), CallError> {
        // SAFETY: live handle and string.
        call(self.name(), |err| unsafe {
            ((*self.vtable).load)(self.handle, StrRef::new(dir), err)
        })
    }
}

impl Drop for ModelInstance {
    fn drop(&mut self) {
        // SAFETY: the handle was made by this table's `create` and is destroyed once.
        unsafe { ((*self.vtable).destroy)(self.handle) }
    }
}
