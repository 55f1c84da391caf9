//! A live objective instance, called safely from the host.

use std::ffi::c_void;
use std::sync::Arc;

use super::{call, CallError, LoadError, PluginLibrary};
use crate::abi::{PluginKind, StrRef};
use crate::objective::{ObjectiveRef, ObjectiveVTable};

/// An objective created from a plugin library; destroyed (on its side) when dropped.
#[derive(Debug)]
pub struct ObjectiveInstance {
    lib: Arc<PluginLibrary>,
    vtable: *const ObjectiveVTable,
    handle: *mut c_void,
}

// SAFETY: objective instances hold only their config (the `Objective` trait requires Send),
// and the host uses each instance from one thread at a time (`&mut self` is not needed for
// reads, but calls are never made concurrently on one instance by murmur).
unsafe impl Send for ObjectiveInstance {}

impl ObjectiveInstance {
    /// Create an instance from `lib` with a TOML config (empty for defaults).
    pub fn create(lib: &Arc<PluginLibrary>, config: &str) -> Result<Self, InstanceError> {
        let vtable = lib
            .table(PluginKind::Objective, std::mem::size_of::<ObjectiveVTable>())?
            .cast::<ObjectiveVTable>();
        let mut handle = std::ptr::null_mut();
        // SAFETY: the table was checked for kind and size; `create` takes a valid string, a
        // writable handle slot and a live sink.
        call(&lib.info().name, |err| unsafe {
            ((*vtable).create)(StrRef::new(config), &mut handle, err)
        })?;
        Ok(Self { lib: lib.clone(), vtable, handle })
    }

    /// The library it came from.
    pub fn library(&self) -> &PluginLibrary {
        &self.lib
    }

    /// The raw reference a model plugin's training step takes. Valid while `self` lives.
    pub fn as_ref(&self) -> ObjectiveRef {
        ObjectiveRef { vtable: self.vtable, handle: self.handle }
    }

    /// `V(s')` per row of `[rows, actions]` next-state Q values.
    pub fn next_value(
        &self,
        q: &[f32],
        rows: usize,
        actions: usize,
    ) -> Result<Vec<f32>, CallError> {
        let mut out = vec![0.0; rows];
        let view = crate::QView::new(q, rows, actions).map_err(|e| self.err(e))?;
        // SAFETY: `self` is live and owns the handle.
        unsafe { self.as_ref().next_value(view, &mut out) }.map_err(|e| self.err(e))?;
        Ok(out)
    }

    /// Whether the objective adds a regulariser.
    pub fn has_regularizer(&self) -> bool {
        // SAFETY: `self` is live and owns the handle.
        unsafe { self.as_ref().has_regularizer() }
    }

    /// Regulariser value and gradient with respect to `q`.
    pub fn regularizer(
        &self,
        q: &[f32],
        rows: usize,
        actions: usize,
        data_actions: &[u32],
    ) -> Result<(f32, Vec<f32>), CallError> {
        let mut grad = vec![0.0; q.len()];
        let view = crate::QView::new(q, rows, actions).map_err(|e| self.err(e))?;
        // SAFETY: `self` is live and owns the handle.
        let v = unsafe { self.as_ref().regularizer(view, data_actions, &mut grad) }
            .map_err(|e| self.err(e))?;
        Ok((v, grad))
    }

    fn err(&self, e: crate::PluginError) -> CallError {
        CallError { plugin: self.lib.info().name.clone(), message: e.0 }
    }
}

impl Drop for ObjectiveInstance {
    fn drop(&mut self) {
        // SAFETY: the handle was made by this table's `create` and is destroyed once.
        unsafe { ((*self.vtable).destroy)(self.handle) }
    }
}

/// Creating an instance failed: the library is unusable or the plugin refused the config.
#[derive(Debug, thiserror::Error)]
pub enum InstanceError {
    /// The library is not of the right kind or its table is too small.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The plugin's `create` failed.
    #[error(transparent)]
    Call(#[from] CallError),
}
