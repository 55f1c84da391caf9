//! A live encoder instance, called safely from the host.

use std::ffi::c_void;
use std::sync::Arc;

use super::{call, CallError, InstanceError, PluginLibrary};
use crate::abi::{PluginKind, StrRef, StrSink};
use crate::encoder::EncoderVTable;

/// An encoder loaded from a model directory; destroyed (on its side) when dropped.
#[derive(Debug)]
pub struct EncoderInstance {
    lib: Arc<PluginLibrary>,
    vtable: *const EncoderVTable,
    handle: *mut c_void,
    dim: usize,
}

// SAFETY: `Encoder: Send`, and every call takes `&mut self` or `&self` on one thread.
unsafe impl Send for EncoderInstance {}

impl EncoderInstance {
    /// Load the model in `model_dir` with a TOML config (empty for defaults).
    pub fn create(
        lib: &Arc<PluginLibrary>,
        model_dir: &str,
        config: &str,
    ) -> Result<Self, InstanceError> {
        let vtable =
            lib.table(PluginKind::Encoder, std::mem::size_of::<EncoderVTable>())?.cast::<EncoderVTable>();
        let mut handle = std::ptr::null_mut();
        // SAFETY: the table was checked for kind and size.
        call(&lib.info().name, |err| unsafe {
            ((*vtable).create)(StrRef::new(model_dir), StrRef::new(config), &mut handle, err)
        })?;
        // SAFETY: live handle from `create`.
        let dim = unsafe { ((*vtable).dim)(handle) };
        Ok(Self { lib: lib.clone(), vtable, handle, dim })
    }

    /// Embedding width.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The encoder's JSON description (model id, dim, max_seq_length, ...).
    pub fn describe(&self) -> Result<String, CallError> {
        let mut out = String::new();
        let sink = StrSink::collect(&mut out);
        // SAFETY: live handle; the sink outlives the call.
        call(&self.lib.info().name, |_err| unsafe { ((*self.vtable).describe)(self.handle, sink) })?;
        Ok(out)
    }

    /// Encode `texts`; returns `texts.len() * dim` values, row-major.
    pub fn encode(&mut self, texts: &[&str]) -> Result<Vec<f32>, CallError> {
        let refs: Vec<StrRef> = texts.iter().map(|t| StrRef::new(t)).collect();
        let mut out = vec![0.0; texts.len() * self.dim];
        // SAFETY: live handle; `refs` borrow `texts` for the call; `out` has the stated length.
        call(&self.lib.info().name, |err| unsafe {
            ((*self.vtable).encode)(self.handle, refs.as_ptr(), refs.len(), out.as_mut_ptr(), out.len(), err)
        })?;
        Ok(out)
    }
}

impl Drop for EncoderInstance {
    fn drop(&mut self) {
        // SAFETY: the handle was made by this table's `create` and is destroyed once.
        unsafe { ((*self.vtable).destroy)(self.handle) }
    }
}
