//! Plugin-side glue used by the export macros: run a closure with panics caught and errors
//! written to the host's sink, and turn raw buffers into slices with their lengths checked.

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

use crate::abi::{StrSink, STATUS_ERROR, STATUS_OK, STATUS_PANIC};
use crate::PluginError;

/// Run `f`, catching a panic, and report the outcome as a status code.
///
/// # Safety
/// `err` must be a live sink from the host.
pub unsafe fn guard(err: StrSink, f: impl FnOnce() -> Result<(), PluginError>) -> i32 {
    install_quiet_hook();
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => STATUS_OK,
        Ok(Err(e)) => {
            // SAFETY: the caller guarantees `err` is live.
            unsafe { err.push(&e.0) };
            STATUS_ERROR
        }
        Err(panic) => {
            let at = LAST_PANIC_AT.with(|l| l.borrow_mut().take()).unwrap_or_default();
            let what = format!("{}{at}", panic_message(&panic));
            // SAFETY: as above.
            unsafe { err.push(&format!("plugin panicked: {what}")) };
            STATUS_PANIC
        }
    }
}

thread_local! {
    static LAST_PANIC_AT: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// A plugin has its own copy of std and so its own panic hook. The default one prints to
/// stderr, which would tear the operator's terminal UI; this one records where the panic
/// happened so the host gets it in the error message. Set `MURMUR_PLUGIN_BACKTRACE=1` to keep
/// the default printing (for plugin authors debugging).
fn install_quiet_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("MURMUR_PLUGIN_BACKTRACE").is_some() {
            return;
        }
        std::panic::set_hook(Box::new(|info| {
            let at = info.location().map(|l| format!(" (at {}:{})", l.file(), l.line()));
            LAST_PANIC_AT.with(|l| *l.borrow_mut() = at);
        }));
    });
}

/// Run an infallible entry (a drop, a getter) with panics swallowed: nothing may unwind
/// into the host.
pub fn guard_quiet<R>(fallback: R, f: impl FnOnce() -> R) -> R {
    install_quiet_hook();
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".into()
    }
}

/// A read-only slice from the host, null-checked.
///
/// # Safety
/// When `len > 0`, `ptr` must point to `len` initialised elements alive for `'a`.
pub unsafe fn slice<'a, T>(ptr: *const T, len: usize, what: &str) -> Result<&'a [T], PluginError> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(PluginError(format!("{what}: null pointer for {len} elements")));
    }
    // SAFETY: non-null and the caller guarantees the extent and lifetime.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// A writable slice from the host, null-checked.
///
/// # Safety
/// When `len > 0`, `ptr` must point to `len` writable elements alive for `'a`, not aliased.
pub unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    len: usize,
    what: &str,
) -> Result<&'a mut [T], PluginError> {
    if len == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(PluginError(format!("{what}: null pointer for {len} elements")));
    }
    // SAFETY: as above, plus exclusivity guaranteed by the caller.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// A UTF-8 string from the host.
///
/// # Safety
/// As for [`slice`].
pub unsafe fn text<'a>(s: crate::StrRef, what: &str) -> Result<&'a str, PluginError> {
    // SAFETY: forwarded contract.
    let bytes = unsafe { slice(s.ptr, s.len, what)? };
    std::str::from_utf8(bytes).map_err(|e| PluginError(format!("{what}: not UTF-8 ({e})")))
}

/// Checked `a * b` for buffer extents coming from the host.
pub fn extent(dims: &[usize], what: &str) -> Result<usize, PluginError> {
    dims.iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| PluginError(format!("{what}: dimensions {dims:?} overflow")))
}

/// Box a value as an opaque handle.
pub fn into_handle<T>(value: T) -> *mut std::ffi::c_void {
    Box::into_raw(Box::new(value)).cast()
}

/// Borrow a handle back.
///
/// # Safety
/// `h` must come from [`into_handle::<T>`] and not have been dropped.
pub unsafe fn handle_ref<'a, T>(h: *mut std::ffi::c_void) -> Result<&'a mut T, PluginError> {
    if h.is_null() {
        return Err(PluginError("null handle".into()));
    }
    // SAFETY: the caller guarantees `h` is a live `Box<T>` made by `into_handle`.
    Ok(unsafe { &mut *h.cast::<T>() })
}

/// Drop a handle.
///
/// # Safety
/// As for [`handle_ref`]; the handle is dead afterwards.
pub unsafe fn drop_handle<T>(h: *mut std::ffi::c_void) {
    if !h.is_null() {
        // SAFETY: the caller guarantees `h` is a live `Box<T>` made by `into_handle`.
        guard_quiet((), || drop(unsafe { Box::from_raw(h.cast::<T>()) }));
    }
}
