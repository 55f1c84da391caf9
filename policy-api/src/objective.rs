//! The objective plugin kind: how next-state values (and an optional regulariser) are
//! computed from Q values. The model plugin owns autograd; an objective sees only numbers.
//!
//! `target = r + (1 - done) * gamma * V(s')` where the objective supplies `V(s')` per row from
//! the target network's next-state Q values `[rows, actions]`. A regulariser (CQL) returns a
//! scalar on the current Q values and its gradient with respect to them.

use std::ffi::c_void;

use crate::abi::{StrRef, StrSink};
use crate::PluginError;

/// A row-major `[rows, actions]` matrix of Q values.
#[derive(Debug, Clone, Copy)]
pub struct QView<'a> {
    /// `rows * actions` values.
    pub data: &'a [f32],
    /// Number of rows (batch x agents).
    pub rows: usize,
    /// Number of actions per row.
    pub actions: usize,
}

impl<'a> QView<'a> {
    /// Wrap a buffer, checking its length.
    pub fn new(data: &'a [f32], rows: usize, actions: usize) -> Result<Self, PluginError> {
        if rows.checked_mul(actions) != Some(data.len()) || actions == 0 {
            return Err(PluginError(format!(
                "Q buffer of {} values does not match {rows} rows x {actions} actions",
                data.len()
            )));
        }
        Ok(Self { data, rows, actions })
    }

    /// One row.
    pub fn row(&self, i: usize) -> &'a [f32] {
        &self.data[i * self.actions..(i + 1) * self.actions]
    }

    /// Iterate over rows.
    pub fn iter_rows(&self) -> impl Iterator<Item = &'a [f32]> + 'a {
        self.data.chunks_exact(self.actions)
    }
}

/// What an objective plugin implements.
pub trait Objective: Sized + Send + 'static {
    /// Build from the plugin's config (a TOML table as text; empty for defaults). Unknown keys
    /// must be refused.
    fn new(config: &str) -> Result<Self, PluginError>;

    /// Write `V(s')` for each row of the next-state Q values into `out` (`rows` values).
    fn next_value(&self, q_next: QView<'_>, out: &mut [f32]) -> Result<(), PluginError>;

    /// Whether [`Objective::regularizer`] contributes anything.
    fn has_regularizer(&self) -> bool {
        false
    }

    /// A regulariser on the current Q values given the data actions: returns its value
    /// (averaged over rows) and writes its gradient with respect to each Q value into `grad`.
    fn regularizer(
        &self,
        q: QView<'_>,
        data_actions: &[u32],
        grad: &mut [f32],
    ) -> Result<f32, PluginError> {
        let _ = (q, data_actions);
        grad.fill(0.0);
        Ok(0.0)
    }
}

/// The objective table, contract v1. Entries are only ever appended.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveVTable {
    /// Create an instance from a config string; writes the handle to `out`.
    pub create: unsafe extern "C" fn(config: StrRef, out: *mut *mut c_void, err: StrSink) -> i32,
    /// Destroy an instance.
    pub destroy: unsafe extern "C" fn(handle: *mut c_void),
    /// `V(s')` per row: reads `rows * actions` Q values, writes `rows` values.
    pub next_value: unsafe extern "C" fn(
        handle: *mut c_void,
        q_next: *const f32,
        rows: usize,
        actions: usize,
        out: *mut f32,
        err: StrSink,
    ) -> i32,
    /// 1 when the regulariser contributes, else 0.
    pub has_regularizer: unsafe extern "C" fn(handle: *mut c_void) -> u8,
    /// Regulariser value (to `out_value`) and gradient (`rows * actions`, to `grad`).
    pub regularizer: unsafe extern "C" fn(
        handle: *mut c_void,
        q: *const f32,
        rows: usize,
        actions: usize,
        data_actions: *const u32,
        out_value: *mut f32,
        grad: *mut f32,
        err: StrSink,
    ) -> i32,
}

/// A borrowed objective instance as passed to a model plugin's training step.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveRef {
    /// The objective plugin's table.
    pub vtable: *const ObjectiveVTable,
    /// The instance.
    pub handle: *mut c_void,
}

impl ObjectiveRef {
    /// Call `next_value` through the table (used by model plugins).
    ///
    /// # Safety
    /// `self` must come from a live host objective for the duration of the call.
    pub unsafe fn next_value(&self, q: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        if out.len() != q.rows {
            return Err(PluginError(format!(
                "next_value: {} outputs for {} rows",
                out.len(),
                q.rows
            )));
        }
        let mut msg = String::new();
        // SAFETY: the caller guarantees the table and handle are live; buffers are checked.
        let status = unsafe {
            ((*self.vtable).next_value)(
                self.handle,
                q.data.as_ptr(),
                q.rows,
                q.actions,
                out.as_mut_ptr(),
                StrSink::collect(&mut msg),
            )
        };
        crate::abi::status_result(status, msg)
    }

    /// Whether the objective has a regulariser.
    ///
    /// # Safety
    /// As for [`ObjectiveRef::next_value`].
    pub unsafe fn has_regularizer(&self) -> bool {
        // SAFETY: forwarded contract.
        unsafe { ((*self.vtable).has_regularizer)(self.handle) != 0 }
    }

    /// Call `regularizer` through the table.
    ///
    /// # Safety
    /// As for [`ObjectiveRef::next_value`].
    pub unsafe fn regularizer(
        &self,
        q: QView<'_>,
        data_actions: &[u32],
        grad: &mut [f32],
    ) -> Result<f32, PluginError> {
        if data_actions.len() != q.rows || grad.len() != q.data.len() {
            return Err(PluginError("regularizer: buffer sizes do not match Q".into()));
        }
        let mut msg = String::new();
        let mut value = 0.0f32;
        // SAFETY: the caller guarantees the table and handle are live; buffers are checked.
        let status = unsafe {
            ((*self.vtable).regularizer)(
                self.handle,
                q.data.as_ptr(),
                q.rows,
                q.actions,
                data_actions.as_ptr(),
                &mut value,
                grad.as_mut_ptr(),
                StrSink::collect(&mut msg),
            )
        };
        crate::abi::status_result(status, msg).map(|()| value)
    }
}

/// The table for `T`, used by [`export_objective!`].
pub const fn vtable<T: Objective>() -> ObjectiveVTable {
    ObjectiveVTable {
        create: create::<T>,
        destroy: destroy::<T>,
        next_value: next_value::<T>,
        has_regularizer: has_regularizer::<T>,
        regularizer: regularizer::<T>,
    }
}

use crate::shim::{
    drop_handle, guard, guard_quiet, handle_ref, into_handle, slice, slice_mut, text,
};

unsafe extern "C" fn create<T: Objective>(
    config: StrRef,
    out: *mut *mut c_void,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a live sink, a valid string and a writable `out`.
    unsafe {
        guard(err, || {
            let cfg = text(config, "objective config")?;
            let obj = T::new(cfg)?;
            *slice_mut(out, 1, "objective handle")?.first_mut().ok_or("no handle slot")? =
                into_handle(obj);
            Ok(())
        })
    }
}

unsafe extern "C" fn destroy<T: Objective>(handle: *mut c_void) {
    // SAFETY: the host passes a handle made by `create::<T>`, once.
    unsafe { drop_handle::<T>(handle) }
}

unsafe extern "C" fn next_value<T: Objective>(
    handle: *mut c_void,
    q_next: *const f32,
    rows: usize,
    actions: usize,
    out: *mut f32,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a live handle and buffers of the stated sizes.
    unsafe {
        guard(err, || {
            let obj = handle_ref::<T>(handle)?;
            let n = crate::shim::extent(&[rows, actions], "next_value")?;
            let q = QView::new(slice(q_next, n, "q_next")?, rows, actions)?;
            obj.next_value(q, slice_mut(out, rows, "next_value output")?)
        })
    }
}

unsafe extern "C" fn has_regularizer<T: Objective>(handle: *mut c_void) -> u8 {
    guard_quiet(0, || {
        // SAFETY: the host passes a live handle.
        unsafe { handle_ref::<T>(handle) }.map_or(0, |o| u8::from(o.has_regularizer()))
    })
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn regularizer<T: Objective>(
    handle: *mut c_void,
    q: *const f32,
    rows: usize,
    actions: usize,
    data_actions: *const u32,
    out_value: *mut f32,
    grad: *mut f32,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a live handle and buffers of the stated sizes.
    unsafe {
        guard(err, || {
            let obj = handle_ref::<T>(handle)?;
            let n = crate::shim::extent(&[rows, actions], "regularizer")?;
            let q = QView::new(slice(q, n, "q")?, rows, actions)?;
            let acts = slice(data_actions, rows, "data_actions")?;
            if let Some(bad) = acts.iter().find(|&&a| a as usize >= actions) {
                return Err(PluginError(format!("data action {bad} out of range 0..{actions}")));
            }
            let value = obj.regularizer(q, acts, slice_mut(grad, n, "gradient")?)?;
            *slice_mut(out_value, 1, "regularizer value")?.first_mut().ok_or("no value slot")? =
                value;
            Ok(())
        })
    }
}

/// Export an [`Objective`] implementation as this library's plugin.
///
/// ```ignore
/// murmur_policy_api::export_objective!(MedianQ, name = "median-q", description = "...");
/// ```
#[macro_export]
macro_rules! export_objective {
    ($ty:ty, name = $name:expr, description = $desc:expr $(,)?) => {
        $crate::__export_plugin!(
            $crate::PluginKind::Objective,
            $crate::objective::ObjectiveVTable,
            $crate::objective::vtable::<$ty>(),
            $name,
            $desc
        );
    };
}
