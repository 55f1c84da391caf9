//! A live encoder instance and its probes, called safely from the host.

use std::ffi::c_void;
use std::sync::Arc;

use super::{call, CallError, InstanceError, PluginLibrary};
use crate::abi::{PluginKind, StrRef, StrSink};
use crate::encoder::{lines_words, EncoderVTable, FitEntry, ProbeDataView, TextsEntry, WordsEntry};

/// The size of the encoder table before the probe entries were appended: an encoder-only
/// host accepts plugins built before them.
const ENCODE_TABLE_SIZE: usize = std::mem::offset_of!(EncoderVTable, probe_fit);
/// The size with the probe entries, before learned pooling was appended.
const PROBE_TABLE_SIZE: usize = std::mem::offset_of!(EncoderVTable, pool_fit);
/// The size with learned pooling, before fine-tuning was appended.
const POOL_TABLE_SIZE: usize = std::mem::offset_of!(EncoderVTable, model_fit);
/// The size with fine-tuning, before the unseen share was appended.
const MODEL_TABLE_SIZE: usize = std::mem::offset_of!(EncoderVTable, unseen_share);
/// The size with the unseen share, before the words set aside were appended.
const SHARE_TABLE_SIZE: usize = std::mem::offset_of!(EncoderVTable, set_aside);
/// The size with the words set aside, before the words read were appended.
const ASIDE_TABLE_SIZE: usize = std::mem::offset_of!(EncoderVTable, read_words);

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
        let vtable = lib.table(PluginKind::Encoder, ENCODE_TABLE_SIZE)?.cast::<EncoderVTable>();
        let mut handle = std::ptr::null_mut();
        // SAFETY: the table was checked for kind and for the size of the entries used here.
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
        call(&self.lib.info().name, |_err| unsafe {
            ((*self.vtable).describe)(self.handle, sink)
        })?;
        Ok(out)
    }

    /// Encode `texts`; returns `texts.len() * dim` values, row-major.
    pub fn encode(&mut self, texts: &[&str]) -> Result<Vec<f32>, CallError> {
        // SAFETY: `encode` is in every encoder table (checked at `create`).
        let entry = unsafe { (*self.vtable).encode };
        self.texts_call(entry, texts, self.dim)
    }

    /// Call a text entry the table was checked to hold, with `per_text` values per text.
    fn texts_call(
        &mut self,
        entry: TextsEntry,
        texts: &[&str],
        per_text: usize,
    ) -> Result<Vec<f32>, CallError> {
        let refs: Vec<StrRef> = texts.iter().map(|t| StrRef::new(t)).collect();
        let mut out = vec![0.0; texts.len() * per_text];
        // SAFETY: `entry` is from this table and the caller checked the table holds it; live
        // handle; `refs` borrow `texts` for the call; `out` has the stated length.
        call(&self.lib.info().name, |err| unsafe {
            entry(self.handle, refs.as_ptr(), refs.len(), out.as_mut_ptr(), out.len(), err)
        })?;
        Ok(out)
    }

    /// Learn a pooling of the token states on `texts` -> `targets` (one row of equal width
    /// per text) and save it into directory `dir` ([`crate::Encoder::fit_pool`]); returns
    /// the plugin's JSON report. A plugin built before this entry existed is refused by
    /// name, without calling it.
    pub fn fit_pool(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &str,
    ) -> Result<String, InstanceError> {
        self.lib.table(PluginKind::Encoder, POOL_TABLE_SIZE)?;
        // SAFETY: the table was checked to hold `pool_fit` just now.
        let entry = unsafe { (*self.vtable).pool_fit };
        self.fit_call(entry, config, texts, targets, dir)
    }

    /// Fine-tune the encoder's weights on `texts` -> `targets` (one row of equal width per
    /// text) and save them as a model directory `dir` ([`crate::Encoder::fit_model`]), which
    /// [`EncoderInstance::create`] opens; returns the plugin's JSON report. A plugin built
    /// before this entry existed is refused by name, without calling it.
    pub fn fit_model(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &str,
    ) -> Result<String, InstanceError> {
        self.lib.table(PluginKind::Encoder, MODEL_TABLE_SIZE)?;
        // SAFETY: the table was checked to hold `model_fit` just now.
        let entry = unsafe { (*self.vtable).model_fit };
        self.fit_call(entry, config, texts, targets, dir)
    }

    /// For each of `texts`, the share of its pooling weight on tokens the encoder's learned
    /// pooling never saw ([`crate::Encoder::unseen_share`]). A plugin built before this entry
    /// existed is refused by name, without calling it.
    pub fn unseen_share(&mut self, texts: &[&str]) -> Result<Vec<f32>, InstanceError> {
        self.lib.table(PluginKind::Encoder, SHARE_TABLE_SIZE)?;
        // SAFETY: the table was checked to hold `unseen_share` just now.
        let entry = unsafe { (*self.vtable).unseen_share };
        Ok(self.texts_call(entry, texts, 1)?)
    }

    /// For each of `texts`, the words the encoder leaves out of it before reading it
    /// ([`crate::Encoder::set_aside`]). A plugin built before this entry existed is refused
    /// by name, without calling it.
    pub fn set_aside(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, InstanceError> {
        self.lib.table(PluginKind::Encoder, ASIDE_TABLE_SIZE)?;
        // SAFETY: the table was checked to hold `set_aside` just now.
        let entry = unsafe { (*self.vtable).set_aside };
        self.words_call(entry, texts)
    }

    /// For each of `texts`, the whole words the encoder reads it as
    /// ([`crate::Encoder::read_words`]). A plugin built before this entry existed is refused
    /// by name, without calling it.
    pub fn read_words(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, InstanceError> {
        self.lib.table(PluginKind::Encoder, std::mem::size_of::<EncoderVTable>())?;
        // SAFETY: the table was checked for its full size just now.
        let entry = unsafe { (*self.vtable).read_words };
        self.words_call(entry, texts)
    }

    /// Call a word entry the table was checked to hold.
    fn words_call(
        &mut self,
        entry: WordsEntry,
        texts: &[&str],
    ) -> Result<Vec<Vec<String>>, InstanceError> {
        let refs: Vec<StrRef> = texts.iter().map(|t| StrRef::new(t)).collect();
        let mut lines = String::new();
        let sink = StrSink::collect(&mut lines);
        // SAFETY: live handle; `refs` borrow `texts` for the call; the sinks outlive it.
        call(&self.lib.info().name, |err| unsafe {
            entry(self.handle, refs.as_ptr(), refs.len(), sink, err)
        })?;
        let plugin = &self.lib.info().name;
        let words = lines_words(&lines, texts.len())
            .map_err(|e| CallError { plugin: plugin.clone(), message: e.0 })?;
        Ok(words)
    }

    /// Call a fitting entry the table was checked to hold.
    fn fit_call(
        &mut self,
        entry: FitEntry,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &str,
    ) -> Result<String, InstanceError> {
        let refs: Vec<StrRef> = texts.iter().map(|t| StrRef::new(t)).collect();
        let mut report = String::new();
        let rsink = StrSink::collect(&mut report);
        // SAFETY: `entry` is from this table and the caller checked the table holds it; live
        // handle; `refs`, `targets` and the strings borrow for the call; both sinks outlive it.
        call(&self.lib.info().name, |err| unsafe {
            entry(
                self.handle,
                StrRef::new(config),
                refs.as_ptr(),
                refs.len(),
                targets.as_ptr(),
                targets.len(),
                StrRef::new(dir),
                rsink,
                err,
            )
        })?;
        Ok(report)
    }
}

impl Drop for EncoderInstance {
    fn drop(&mut self) {
        // SAFETY: the handle was made by this table's `create` and is destroyed once.
        unsafe { ((*self.vtable).destroy)(self.handle) }
    }
}

/// A trained probe (vectors -> targets, e.g. task vector -> goal) living in an encoder plugin;
/// destroyed (on its side) when dropped.
#[derive(Debug)]
pub struct ProbeInstance {
    lib: Arc<PluginLibrary>,
    vtable: *const EncoderVTable,
    handle: *mut c_void,
    dims: [usize; 2],
}

// SAFETY: `Probe: Send`, and every call takes `&mut self` or `&self` on one thread.
unsafe impl Send for ProbeInstance {}

impl ProbeInstance {
    fn table(lib: &Arc<PluginLibrary>) -> Result<*const EncoderVTable, InstanceError> {
        Ok(lib.table(PluginKind::Encoder, PROBE_TABLE_SIZE)?.cast::<EncoderVTable>())
    }

    fn wrap(lib: &Arc<PluginLibrary>, vtable: *const EncoderVTable, handle: *mut c_void) -> Self {
        let mut dims = [0usize; 2];
        // SAFETY: live handle from the same table; `dims` has room for two values.
        unsafe { ((*vtable).probe_dims)(handle, dims.as_mut_ptr()) };
        Self { lib: lib.clone(), vtable, handle, dims }
    }

    /// Train a probe with a TOML config; returns it and the plugin's JSON training report.
    pub fn fit(
        lib: &Arc<PluginLibrary>,
        config: &str,
        data: &ProbeDataView<'_>,
    ) -> Result<(Self, String), InstanceError> {
        let name = &lib.info().name;
        data.validate().map_err(|e| CallError { plugin: name.clone(), message: e.0 })?;
        let vtable = Self::table(lib)?;
        let raw = data.to_raw();
        let mut handle = std::ptr::null_mut();
        let mut report = String::new();
        let rsink = StrSink::collect(&mut report);
        // SAFETY: the table was checked for kind and the probe entries; the data buffers were
        // validated against their widths and outlive the call.
        call(name, |err| unsafe {
            ((*vtable).probe_fit)(StrRef::new(config), &raw, &mut handle, rsink, err)
        })?;
        Ok((Self::wrap(lib, vtable, handle), report))
    }

    /// Load a probe saved with [`ProbeInstance::save`].
    pub fn load(lib: &Arc<PluginLibrary>, dir: &str) -> Result<Self, InstanceError> {
        let vtable = Self::table(lib)?;
        let mut handle = std::ptr::null_mut();
        // SAFETY: checked table; valid string and handle slot.
        call(&lib.info().name, |err| unsafe {
            ((*vtable).probe_load)(StrRef::new(dir), &mut handle, err)
        })?;
        Ok(Self::wrap(lib, vtable, handle))
    }

    /// Input width.
    pub fn in_dim(&self) -> usize {
        self.dims[0]
    }

    /// Output width.
    pub fn out_dim(&self) -> usize {
        self.dims[1]
    }

    /// Predict for `x` (`rows * in_dim` values); returns `rows * out_dim` values.
    pub fn predict(&mut self, x: &[f32]) -> Result<Vec<f32>, CallError> {
        let rows = x.len() / self.in_dim().max(1);
        let mut out = vec![0.0; rows * self.out_dim()];
        // SAFETY: live handle; both buffers' lengths are passed and checked by the plugin.
        call(&self.lib.info().name, |err| unsafe {
            ((*self.vtable).probe_predict)(
                self.handle,
                x.as_ptr(),
                x.len(),
                out.as_mut_ptr(),
                out.len(),
                err,
            )
        })?;
        Ok(out)
    }

    /// The probe's JSON description.
    pub fn describe(&self) -> Result<String, CallError> {
        let mut out = String::new();
        let sink = StrSink::collect(&mut out);
        // SAFETY: live handle; the sink outlives the call.
        call(&self.lib.info().name, |_err| unsafe {
            ((*self.vtable).probe_describe)(self.handle, sink)
        })?;
        Ok(out)
    }

    /// Save into directory `dir`.
    pub fn save(&self, dir: &str) -> Result<(), CallError> {
        // SAFETY: live handle and string.
        call(&self.lib.info().name, |err| unsafe {
            ((*self.vtable).probe_save)(self.handle, StrRef::new(dir), err)
        })
    }
}

impl Drop for ProbeInstance {
    fn drop(&mut self) {
        // SAFETY: the handle was made by this table's `probe_fit`/`probe_load`, destroyed once.
        unsafe { ((*self.vtable).probe_destroy)(self.handle) }
    }
}
