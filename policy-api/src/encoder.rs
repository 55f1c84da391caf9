//! The encoder plugin kind: a sentence encoder loaded from a local model directory, turning a
//! batch of UTF-8 strings into `dim`-wide f32 vectors (row-major `[count, dim]`).

use std::ffi::c_void;

use crate::abi::{StrRef, StrSink};
use crate::shim::{drop_handle, extent, guard, guard_quiet, handle_ref, into_handle, slice, slice_mut, text};
use crate::PluginError;

/// What an encoder plugin implements.
pub trait Encoder: Sized + Send + 'static {
    /// Load from a model directory with a TOML config (empty for defaults).
    fn new(model_dir: &str, config: &str) -> Result<Self, PluginError>;
    /// Width of each vector.
    fn dim(&self) -> usize;
    /// A JSON description: at least `model_id` (a content hash of the weights and config,
    /// used as the embedding-cache key), `dim` and `max_seq_length`.
    fn describe(&self) -> String;
    /// Encode `texts` into `out` (`texts.len() * dim` values).
    fn encode(&mut self, texts: &[&str], out: &mut [f32]) -> Result<(), PluginError>;
}

/// The encoder table, contract v1. Entries are only ever appended.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct EncoderVTable {
    /// Load from a model directory and a config string.
    pub create: unsafe extern "C" fn(
        model_dir: StrRef,
        config: StrRef,
        out: *mut *mut c_void,
        err: StrSink,
    ) -> i32,
    /// Destroy an instance.
    pub destroy: unsafe extern "C" fn(handle: *mut c_void),
    /// Embedding width (0 for a null handle).
    pub dim: unsafe extern "C" fn(handle: *mut c_void) -> usize,
    /// JSON description into `out`.
    pub describe: unsafe extern "C" fn(handle: *mut c_void, out: StrSink) -> i32,
    /// Encode `count` strings into `out` (`out_len` = `count * dim`).
    pub encode: unsafe extern "C" fn(
        handle: *mut c_void,
        texts: *const StrRef,
        count: usize,
        out: *mut f32,
        out_len: usize,
        err: StrSink,
    ) -> i32,
}

/// The table for `T`, used by [`export_encoder!`].
pub const fn vtable<T: Encoder>() -> EncoderVTable {
    EncoderVTable {
        create: create::<T>,
        destroy: destroy::<T>,
        dim: dim::<T>,
        describe: describe::<T>,
        encode: encode::<T>,
    }
}

unsafe extern "C" fn create<T: Encoder>(
    model_dir: StrRef,
    config: StrRef,
    out: *mut *mut c_void,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes valid strings, a writable `out` and a live sink.
    unsafe {
        guard(err, || {
            let e = T::new(text(model_dir, "model dir")?, text(config, "encoder config")?)?;
            *slice_mut(out, 1, "encoder handle")?.first_mut().ok_or("no handle slot")? =
                into_handle(e);
            Ok(())
        })
    }
}

unsafe extern "C" fn destroy<T: Encoder>(handle: *mut c_void) {
    // SAFETY: the host passes a handle made by `create::<T>`, once.
    unsafe { drop_handle::<T>(handle) }
}

unsafe extern "C" fn dim<T: Encoder>(handle: *mut c_void) -> usize {
    // SAFETY: the host passes a live handle.
    guard_quiet(0, || unsafe { handle_ref::<T>(handle) }.map_or(0, |e| e.dim()))
}

unsafe extern "C" fn describe<T: Encoder>(handle: *mut c_void, out: StrSink) -> i32 {
    // SAFETY: live handle and sink from the host.
    unsafe {
        guard(out, || {
            let s = handle_ref::<T>(handle)?.describe();
            out.push(&s);
            Ok(())
        })
    }
}

unsafe extern "C" fn encode<T: Encoder>(
    handle: *mut c_void,
    texts: *const StrRef,
    count: usize,
    out: *mut f32,
    out_len: usize,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a live handle, `count` valid strings and `out_len` floats.
    unsafe {
        guard(err, || {
            let e = handle_ref::<T>(handle)?;
            let want = extent(&[count, e.dim()], "encode output")?;
            if out_len != want {
                return Err(PluginError(format!(
                    "encode: output has {out_len} floats, {count} texts x {} need {want}",
                    e.dim()
                )));
            }
            let refs = slice(texts, count, "texts")?;
            let strs = refs
                .iter()
                .enumerate()
                .map(|(i, s)| text(*s, &format!("text {i}")))
                .collect::<Result<Vec<_>, _>>()?;
            e.encode(&strs, slice_mut(out, out_len, "encode output")?)
        })
    }
}

/// Export an [`Encoder`] implementation as this library's plugin.
#[macro_export]
macro_rules! export_encoder {
    ($ty:ty, name = $name:expr, description = $desc:expr $(,)?) => {
        $crate::__export_plugin!(
            $crate::PluginKind::Encoder,
            $crate::encoder::EncoderVTable,
            $crate::encoder::vtable::<$ty>(),
            $name,
            $desc
        );
    };
}
