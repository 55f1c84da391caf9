//! The C-ABI types shared by every plugin kind. Their layout is frozen for a contract version.

use std::ffi::c_void;

/// Bumped whenever a table entry is removed or changed (appending entries keeps it).
pub const CONTRACT_VERSION: u32 = 1;

/// The name of the one symbol every plugin exports (NUL-terminated for libloading).
pub const ENTRY_SYMBOL: &[u8] = b"murmur_plugin_entry\0";

/// `b"MURMURPL"` as a little-endian u64: tells a murmur plugin from any other `cdylib` that
/// happens to export a symbol of the same name.
pub const MAGIC: u64 = u64::from_le_bytes(*b"MURMURPL");

/// Status codes returned by fallible entries.
pub const STATUS_OK: i32 = 0;
/// The plugin reported an error (message in the error sink).
pub const STATUS_ERROR: i32 = 1;
/// The plugin panicked; the panic was caught at the boundary (message in the error sink).
pub const STATUS_PANIC: i32 = 2;

/// The signature of [`ENTRY_SYMBOL`].
pub type EntryFn = unsafe extern "C" fn() -> *const PluginHeader;

/// What a plugin provides. A `u32` on the wire (an unknown value must not be UB).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PluginKind {
    /// A training objective: next-state values and an optional regulariser.
    Objective,
    /// A policy model: training, Q values, save and load.
    PolicyModel,
    /// A sentence encoder.
    Encoder,
}

impl PluginKind {
    /// The wire value.
    pub const fn code(self) -> u32 {
        match self {
            PluginKind::Objective => 1,
            PluginKind::PolicyModel => 2,
            PluginKind::Encoder => 3,
        }
    }

    /// Parse a wire value.
    pub fn from_code(code: u32) -> Option<Self> {
        [Self::Objective, Self::PolicyModel, Self::Encoder].into_iter().find(|k| k.code() == code)
    }

    /// Human name, as `murmur plugins` prints it.
    pub fn name(self) -> &'static str {
        match self {
            PluginKind::Objective => "objective",
            PluginKind::PolicyModel => "policy-model",
            PluginKind::Encoder => "encoder",
        }
    }
}

/// A borrowed UTF-8 string: pointer and length, no terminator.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct StrRef {
    /// First byte (may dangle when `len` is 0).
    pub ptr: *const u8,
    /// Length in bytes.
    pub len: usize,
}

impl StrRef {
    /// Borrow a Rust string. `const` so headers can be statics.
    pub const fn new(s: &str) -> Self {
        Self { ptr: s.as_ptr(), len: s.len() }
    }

    /// View the bytes as a string, replacing invalid UTF-8.
    ///
    /// # Safety
    /// `ptr` must point to `len` readable bytes that outlive `'a` (or `len` must be 0).
    pub unsafe fn to_str_lossy<'a>(self) -> std::borrow::Cow<'a, str> {
        // SAFETY: forwarded contract.
        String::from_utf8_lossy(unsafe { self.as_bytes() })
    }

    /// View as bytes.
    ///
    /// # Safety
    /// As for [`StrRef::to_str_lossy`].
    pub unsafe fn as_bytes<'a>(self) -> &'a [u8] {
        if self.len == 0 || self.ptr.is_null() {
            &[]
        } else {
            // SAFETY: the caller guarantees `len` readable bytes at `ptr` for `'a`.
            unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
        }
    }
}

/// A host-owned string receiver. The plugin calls `write` (possibly several times) with
/// borrowed bytes; the host copies them. This is how errors and descriptions come back
/// without memory ever changing sides.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct StrSink {
    /// Host context (for the host's own `write`).
    pub ctx: *mut c_void,
    /// Append `len` bytes at `ptr` to the host's buffer.
    pub write: unsafe extern "C" fn(ctx: *mut c_void, ptr: *const u8, len: usize),
}

impl StrSink {
    /// Append a string to the sink.
    ///
    /// # Safety
    /// `self` must come from a live host (valid `ctx` for its `write`).
    pub unsafe fn push(&self, s: &str) {
        // SAFETY: the host guarantees ctx/write are a matching live pair.
        unsafe { (self.write)(self.ctx, s.as_ptr(), s.len()) }
    }
}

/// The first thing the host reads. Its layout never changes within a contract version.
#[repr(C)]
#[derive(Debug)]
pub struct PluginHeader {
    /// Always [`MAGIC`].
    pub magic: u64,
    /// The contract version the plugin was built for.
    pub contract_version: u32,
    /// [`PluginKind::code`].
    pub kind: u32,
    /// rustc that built the plugin.
    pub rustc_version: StrRef,
    /// murmur-policy-api version the plugin was built against.
    pub api_version: StrRef,
    /// Plugin name, unique per kind (e.g. `soft-q`).
    pub name: StrRef,
    /// The plugin crate's own version.
    pub version: StrRef,
    /// One line for `murmur plugins`.
    pub description: StrRef,
    /// The kind-specific table (an `ObjectiveVTable`, `ModelVTable` or `EncoderVTable`).
    pub vtable: *const c_void,
    /// `size_of` that table as the plugin knows it: entries past it are absent.
    pub vtable_size: usize,
}

// SAFETY: a header is immutable static data (pointers to 'static strings and tables), so
// sharing it between threads is sound.
unsafe impl Sync for PluginHeader {}

impl PluginHeader {
    /// A header for this crate's contract, with the versions of the build that calls it.
    #[doc(hidden)]
    pub const fn current(
        kind: PluginKind,
        name: &'static str,
        version: &'static str,
        description: &'static str,
        vtable: *const c_void,
        vtable_size: usize,
    ) -> Self {
        Self {
            magic: MAGIC,
            contract_version: CONTRACT_VERSION,
            kind: kind.code(),
            rustc_version: StrRef::new(crate::RUSTC_VERSION),
            api_version: StrRef::new(crate::API_VERSION),
            name: StrRef::new(name),
            version: StrRef::new(version),
            description: StrRef::new(description),
            vtable,
            vtable_size,
        }
    }
}

impl StrSink {
    /// A sink appending to `buf`. The sink must not outlive `buf`.
    pub fn collect(buf: &mut String) -> Self {
        Self { ctx: (buf as *mut String).cast(), write: write_to_string }
    }
}

unsafe extern "C" fn write_to_string(ctx: *mut c_void, ptr: *const u8, len: usize) {
    // SAFETY: `ctx` was made from a live `&mut String` by `StrSink::collect`, and the plugin
    // passes `len` readable bytes at `ptr`.
    let (buf, bytes) = unsafe { (&mut *ctx.cast::<String>(), StrRef { ptr, len }.as_bytes()) };
    buf.push_str(&String::from_utf8_lossy(bytes));
}

/// Turn a status code and the collected message into a result.
pub fn status_result(status: i32, msg: String) -> Result<(), crate::PluginError> {
    match status {
        STATUS_OK => Ok(()),
        STATUS_PANIC => {
            Err(crate::PluginError(if msg.is_empty() { "plugin panicked".into() } else { msg }))
        }
        _ => Err(crate::PluginError(if msg.is_empty() {
            format!("plugin failed with status {status} and no message")
        } else {
            msg
        })),
    }
}

/// The shared body of the export macros: the entry symbol, the static table and the header.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_plugin {
    ($kind:expr, $vt:ty, $table:expr, $name:expr, $desc:expr) => {
        #[no_mangle]
        pub extern "C" fn murmur_plugin_entry() -> *const $crate::PluginHeader {
            static VTABLE: $vt = $table;
            static HEADER: $crate::PluginHeader = $crate::PluginHeader::current(
                $kind,
                $name,
                env!("CARGO_PKG_VERSION"),
                $desc,
                &VTABLE as *const $vt as *const ::std::ffi::c_void,
                ::std::mem::size_of::<$vt>(),
            );
            &HEADER
        }
    };
}
