//! The encoder plugin kind: a sentence encoder loaded from a local model directory, turning a
//! batch of UTF-8 strings into `dim`-wide f32 vectors (row-major `[count, dim]`).
//!
//! An encoder plugin may also carry a [`Probe`]: a small regression network from vectors to
//! low-dimensional targets (the latent-space probe: task vector -> 2-D goal), trained and run
//! inside the plugin so the host never links a tensor library. Plugins without one export
//! [`NoProbe`], whose entries return an error.

use std::ffi::c_void;

use crate::abi::{StrRef, StrSink};
use crate::shim::{
    drop_handle, extent, guard, guard_quiet, handle_ref, into_handle, slice, slice_mut, text,
};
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

    /// Learn a pooling of this encoder's token states (for example an attention pooling,
    /// trained jointly with a decoder to `targets`, `texts.len()` rows of equal width) and
    /// save it into directory `dir`, from which a config naming it loads it. Returns a JSON
    /// training report. Encoders without a learned pooling keep this default.
    fn fit_pool(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &str,
    ) -> Result<String, PluginError> {
        let _ = (config, texts, targets, dir);
        Err(PluginError("this encoder has no learned pooling".into()))
    }

    /// Fine-tune this encoder's own weights on `texts` -> `targets` (for example its top
    /// layers jointly with a goal decoder) and save the result as a model directory `dir`
    /// that [`Encoder::new`] loads like any other. Returns a JSON training report. Encoders
    /// that cannot be fine-tuned keep this default.
    fn fit_model(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &str,
    ) -> Result<String, PluginError> {
        let _ = (config, texts, targets, dir);
        Err(PluginError("this encoder cannot be fine-tuned".into()))
    }

    /// For each of `texts`, into `out` (one value per text): the share of its pooling weight
    /// that falls on tokens outside the sentences its learned pooling was fitted on, each
    /// token weighed as if every token counted fully. 0 = every word was taught; near 1 =
    /// the vector would be made of words the pool never saw. How far a sentence is from the
    /// training support, which an ensemble of decoders cannot see once such words are left
    /// out. Encoders without a pooling that keeps its vocabulary keep this default.
    fn unseen_share(&mut self, texts: &[&str], out: &mut [f32]) -> Result<(), PluginError> {
        let _ = (texts, out);
        Err(PluginError("this encoder reports no unseen share".into()))
    }

    /// For each of `texts`, the words [`Encoder::encode`] leaves out of it before reading it
    /// (for example a word used in a sense its fitted sentences never show), in sentence
    /// order; each word one token of no whitespace. Lets a host say what was not read, and
    /// know which sentences read differently, without comparing vectors. Encoders that read
    /// every word keep this default.
    fn set_aside(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, PluginError> {
        Ok(vec![Vec::new(); texts.len()])
    }

    /// For each of `texts`, the whole words [`Encoder::encode`] reads it as, in sentence
    /// order, after every reading it applies (words left out, slips, abbreviations, stems,
    /// compounds): lowercase letters only, punctuation and continuation pieces ("##x") left out. What the
    /// sentence says to the encoder, so a host can check a decoded goal against the words
    /// that name places. Encoders that cannot say keep this default.
    fn read_words(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, PluginError> {
        let _ = texts;
        Err(PluginError("this encoder reports no words read".into()))
    }
}

/// Training data for [`Probe::fit`]: `rows` inputs of width `in_dim` with targets of width
/// `out_dim`, and optional validation rows (`val_rows` may be 0) scored during training.
#[derive(Debug, Clone, Copy)]
pub struct ProbeDataView<'a> {
    /// Input width.
    pub in_dim: usize,
    /// Target width.
    pub out_dim: usize,
    /// `[rows, in_dim]`.
    pub x: &'a [f32],
    /// `[rows, out_dim]`.
    pub y: &'a [f32],
    /// `[val_rows, in_dim]`.
    pub val_x: &'a [f32],
    /// `[val_rows, out_dim]`.
    pub val_y: &'a [f32],
}

impl ProbeDataView<'_> {
    /// Training rows.
    pub fn rows(&self) -> usize {
        self.x.len() / self.in_dim.max(1)
    }

    /// Validation rows.
    pub fn val_rows(&self) -> usize {
        self.val_x.len() / self.in_dim.max(1)
    }

    /// Check that the buffers agree with the widths.
    pub fn validate(&self) -> Result<(), PluginError> {
        if self.in_dim == 0 || self.out_dim == 0 {
            return Err(PluginError(format!(
                "probe data: widths {} -> {} must be positive",
                self.in_dim, self.out_dim
            )));
        }
        let pairs = [("x", self.x, self.y, "y"), ("val_x", self.val_x, self.val_y, "val_y")];
        for (xn, x, y, yn) in pairs {
            if !x.len().is_multiple_of(self.in_dim)
                || y.len() != x.len() / self.in_dim * self.out_dim
            {
                return Err(PluginError(format!(
                    "probe data: {xn} has {} values and {yn} {}; widths are {} -> {}",
                    x.len(),
                    y.len(),
                    self.in_dim,
                    self.out_dim
                )));
            }
        }
        if self.x.is_empty() {
            return Err(PluginError("probe data: no training rows".into()));
        }
        Ok(())
    }
}

/// The wire form of [`ProbeDataView`].
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ProbeData {
    /// Input width.
    pub in_dim: usize,
    /// Target width.
    pub out_dim: usize,
    /// Training inputs and their length.
    pub x: *const f32,
    /// Length of `x`.
    pub x_len: usize,
    /// Training targets.
    pub y: *const f32,
    /// Length of `y`.
    pub y_len: usize,
    /// Validation inputs (may be empty).
    pub val_x: *const f32,
    /// Length of `val_x`.
    pub val_x_len: usize,
    /// Validation targets.
    pub val_y: *const f32,
    /// Length of `val_y`.
    pub val_y_len: usize,
}

impl<'a> ProbeDataView<'a> {
    /// The wire form, borrowing these slices (for the host).
    pub fn to_raw(&self) -> ProbeData {
        ProbeData {
            in_dim: self.in_dim,
            out_dim: self.out_dim,
            x: self.x.as_ptr(),
            x_len: self.x.len(),
            y: self.y.as_ptr(),
            y_len: self.y.len(),
            val_x: self.val_x.as_ptr(),
            val_x_len: self.val_x.len(),
            val_y: self.val_y.as_ptr(),
            val_y_len: self.val_y.len(),
        }
    }

    /// Slices from the wire form, checked.
    ///
    /// # Safety
    /// Every pointer must cover its stated length, alive for `'a`.
    pub unsafe fn from_raw(d: &ProbeData) -> Result<Self, PluginError> {
        // SAFETY: forwarded contract.
        let view = unsafe {
            Self {
                in_dim: d.in_dim,
                out_dim: d.out_dim,
                x: slice(d.x, d.x_len, "probe x")?,
                y: slice(d.y, d.y_len, "probe y")?,
                val_x: slice(d.val_x, d.val_x_len, "probe val_x")?,
                val_y: slice(d.val_y, d.val_y_len, "probe val_y")?,
            }
        };
        view.validate()?;
        Ok(view)
    }
}

/// What a probe (a trained regression network inside an encoder plugin) implements.
pub trait Probe: Sized + Send + 'static {
    /// Train on `data` with a TOML config (empty for defaults). Returns the probe and a JSON
    /// training report (e.g. loss and validation error per evaluation epoch).
    fn fit(config: &str, data: &ProbeDataView<'_>) -> Result<(Self, String), PluginError>;
    /// Input width.
    fn in_dim(&self) -> usize;
    /// Output width.
    fn out_dim(&self) -> usize;
    /// Predict `x.len() / in_dim` rows into `out` (`rows * out_dim` values).
    fn predict(&mut self, x: &[f32], out: &mut [f32]) -> Result<(), PluginError>;
    /// A JSON description (resolved config, widths).
    fn describe(&self) -> String;
    /// Save into directory `dir` (created if needed; written atomically).
    fn save(&self, dir: &str) -> Result<(), PluginError>;
    /// Load what [`Probe::save`] wrote.
    fn load(dir: &str) -> Result<Self, PluginError>;
}

/// The probe of an encoder plugin that has none: every entry says so.
#[derive(Debug)]
pub enum NoProbe {}

const NO_PROBE: &str = "this encoder plugin has no probe (it exports `NoProbe`)";

impl Probe for NoProbe {
    fn fit(_config: &str, _data: &ProbeDataView<'_>) -> Result<(Self, String), PluginError> {
        Err(NO_PROBE.into())
    }
    fn in_dim(&self) -> usize {
        match *self {}
    }
    fn out_dim(&self) -> usize {
        match *self {}
    }
    fn predict(&mut self, _x: &[f32], _out: &mut [f32]) -> Result<(), PluginError> {
        match *self {}
    }
    fn describe(&self) -> String {
        match *self {}
    }
    fn save(&self, _dir: &str) -> Result<(), PluginError> {
        match *self {}
    }
    fn load(_dir: &str) -> Result<Self, PluginError> {
        Err(NO_PROBE.into())
    }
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
    pub encode: TextsEntry,
    // ---- appended: the probe (hosts that need only encoding check the size up to here) ----
    /// Train a probe; its handle into `out`, the JSON training report into `report`.
    pub probe_fit: unsafe extern "C" fn(
        config: StrRef,
        data: *const ProbeData,
        out: *mut *mut c_void,
        report: StrSink,
        err: StrSink,
    ) -> i32,
    /// Load a saved probe from a directory.
    pub probe_load: unsafe extern "C" fn(dir: StrRef, out: *mut *mut c_void, err: StrSink) -> i32,
    /// Destroy a probe.
    pub probe_destroy: unsafe extern "C" fn(probe: *mut c_void),
    /// `[in_dim, out_dim]` into `dims` (zeros for a null handle).
    pub probe_dims: unsafe extern "C" fn(probe: *mut c_void, dims: *mut usize),
    /// Predict `x_len / in_dim` rows into `out` (`out_len` = rows * out_dim).
    pub probe_predict: unsafe extern "C" fn(
        probe: *mut c_void,
        x: *const f32,
        x_len: usize,
        out: *mut f32,
        out_len: usize,
        err: StrSink,
    ) -> i32,
    /// JSON description into `out`.
    pub probe_describe: unsafe extern "C" fn(probe: *mut c_void, out: StrSink) -> i32,
    /// Save into a directory.
    pub probe_save: unsafe extern "C" fn(probe: *mut c_void, dir: StrRef, err: StrSink) -> i32,
    // ---- appended: learned pooling (hosts check the size before calling it) ----
    /// [`Encoder::fit_pool`]: `count` texts, `targets_len` target values, the report into
    /// `report`.
    pub pool_fit: FitEntry,
    // ---- appended: fine-tuning (hosts check the size before calling it) ----
    /// [`Encoder::fit_model`], with `pool_fit`'s arguments.
    pub model_fit: FitEntry,
    // ---- appended: the unseen share (hosts check the size before calling it) ----
    /// [`Encoder::unseen_share`]: `count` strings, `out_len` = `count` values.
    pub unseen_share: TextsEntry,
    // ---- appended: the words set aside (hosts check the size before calling it) ----
    /// [`Encoder::set_aside`]: `count` strings; into `out`, one line per text (joined by
    /// `\n`), its words separated by single spaces (an empty line: none).
    pub set_aside: WordsEntry,
    // ---- appended: the words read (hosts check the size before calling it) ----
    /// [`Encoder::read_words`]: `count` strings; into `out`, lines as for `set_aside`.
    pub read_words: WordsEntry,
}

/// An entry from `count` strings to lines of words ([`EncoderVTable::set_aside`],
/// [`EncoderVTable::read_words`]).
pub type WordsEntry = unsafe extern "C" fn(
    handle: *mut c_void,
    texts: *const StrRef,
    count: usize,
    out: StrSink,
    err: StrSink,
) -> i32;

/// An entry from `count` strings to `out_len` floats (`encode`'s signature).
pub type TextsEntry = unsafe extern "C" fn(
    handle: *mut c_void,
    texts: *const StrRef,
    count: usize,
    out: *mut f32,
    out_len: usize,
    err: StrSink,
) -> i32;

/// A fitting entry: `count` texts, `targets_len` target values, an output directory, the
/// JSON report into `report`.
pub type FitEntry = unsafe extern "C" fn(
    handle: *mut c_void,
    config: StrRef,
    texts: *const StrRef,
    count: usize,
    targets: *const f32,
    targets_len: usize,
    dir: StrRef,
    report: StrSink,
    err: StrSink,
) -> i32;

/// The table for encoder `T` with probe `P` ([`NoProbe`] for none), used by
/// [`export_encoder!`].
pub const fn vtable<T: Encoder, P: Probe>() -> EncoderVTable {
    EncoderVTable {
        create: create::<T>,
        destroy: destroy::<T>,
        dim: dim::<T>,
        describe: describe::<T>,
        encode: encode::<T>,
        probe_fit: probe_fit::<P>,
        probe_load: probe_load::<P>,
        probe_destroy: probe_destroy::<P>,
        probe_dims: probe_dims::<P>,
        probe_predict: probe_predict::<P>,
        probe_describe: probe_describe::<P>,
        probe_save: probe_save::<P>,
        pool_fit: pool_fit::<T>,
        model_fit: model_fit::<T>,
        unseen_share: unseen_share::<T>,
        set_aside: set_aside::<T>,
        read_words: read_words::<T>,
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
            store_handle(out, e)?;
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
    // SAFETY: the host's guarantees for a TextsEntry hold for this call.
    unsafe { texts_entry("encode", T::dim, T::encode, (handle, texts, count), (out, out_len), err) }
}

unsafe extern "C" fn unseen_share<T: Encoder>(
    handle: *mut c_void,
    texts: *const StrRef,
    count: usize,
    out: *mut f32,
    out_len: usize,
    err: StrSink,
) -> i32 {
    let one = |_: &T| 1;
    let args = (handle, texts, count);
    // SAFETY: the host's guarantees for a TextsEntry hold for this call.
    unsafe { texts_entry("unseen_share", one, T::unseen_share, args, (out, out_len), err) }
}

unsafe extern "C" fn set_aside<T: Encoder>(
    handle: *mut c_void,
    texts: *const StrRef,
    count: usize,
    out: StrSink,
    err: StrSink,
) -> i32 {
    // SAFETY: the host's guarantees for a WordsEntry hold for this call.
    unsafe { words_entry(T::set_aside, (handle, texts, count), out, err) }
}

unsafe extern "C" fn read_words<T: Encoder>(
    handle: *mut c_void,
    texts: *const StrRef,
    count: usize,
    out: StrSink,
    err: StrSink,
) -> i32 {
    // SAFETY: the host's guarantees for a WordsEntry hold for this call.
    unsafe { words_entry(T::read_words, (handle, texts, count), out, err) }
}

/// What a [`WordsEntry`] calls on the encoder.
type WordsMethod<T> = fn(&mut T, &[&str]) -> Result<Vec<Vec<String>>, PluginError>;

/// The body both word entries share: borrow the host's strings, call `method`, write its
/// lists as lines.
///
/// # Safety
/// As for a [`WordsEntry`] (as for a [`TextsEntry`], with a live `out` sink).
unsafe fn words_entry<T: Encoder>(
    method: WordsMethod<T>,
    (handle, texts, count): (*mut c_void, *const StrRef, usize),
    out: StrSink,
    err: StrSink,
) -> i32 {
    // SAFETY: the caller's guarantees, passed on.
    unsafe {
        guard(err, || {
            let e = handle_ref::<T>(handle)?;
            let words = method(e, &texts_of(texts, count)?)?;
            let lines = words_lines(&words, count)?;
            out.push(&lines);
            Ok(())
        })
    }
}

/// `words` (one list per text, `count` of them) as [`EncoderVTable::set_aside`]'s lines.
pub fn words_lines(words: &[Vec<String>], count: usize) -> Result<String, PluginError> {
    if words.len() != count {
        return Err(PluginError(format!(
            "words: {} word lists for {count} texts; give one per text",
            words.len()
        )));
    }
    if let Some(w) =
        words.iter().flatten().find(|w| w.is_empty() || w.contains(char::is_whitespace))
    {
        return Err(PluginError(format!(
            "words: word {w:?} is empty or holds whitespace; give single tokens"
        )));
    }
    Ok(words.iter().map(|w| w.join(" ")).collect::<Vec<_>>().join("\n"))
}

/// [`words_lines`]'s text read back: `count` lists of words.
pub fn lines_words(lines: &str, count: usize) -> Result<Vec<Vec<String>>, PluginError> {
    if count == 0 {
        return if lines.is_empty() {
            Ok(Vec::new())
        } else {
            Err(PluginError("words: words for no texts".into()))
        };
    }
    let words: Vec<Vec<String>> = lines
        .split('\n')
        .map(|l| l.split(' ').filter(|w| !w.is_empty()).map(str::to_string).collect())
        .collect();
    if words.len() != count {
        return Err(PluginError(format!("words: {} lines for {count} texts", words.len())));
    }
    Ok(words)
}

/// What a [`TextsEntry`] calls on the encoder.
type TextsMethod<T> = fn(&mut T, &[&str], &mut [f32]) -> Result<(), PluginError>;

/// The body both text entries share: check that `out_len` is `count` rows of
/// `per_text(encoder)` values, borrow the host's buffers, call `method`.
///
/// # Safety
/// As for a [`TextsEntry`]: a live handle, `count` valid strings and `out_len` writable
/// floats, all outliving the call, and a live sink.
unsafe fn texts_entry<T: Encoder>(
    name: &str,
    per_text: impl Fn(&T) -> usize,
    method: TextsMethod<T>,
    (handle, texts, count): (*mut c_void, *const StrRef, usize),
    (out, out_len): (*mut f32, usize),
    err: StrSink,
) -> i32 {
    // SAFETY: the caller's guarantees, passed on.
    unsafe {
        guard(err, || {
            let e = handle_ref::<T>(handle)?;
            let width = per_text(e);
            let want = extent(&[count, width], name)?;
            if out_len != want {
                return Err(PluginError(format!(
                    "{name}: output has {out_len} floats, {count} texts x {width} need {want}"
                )));
            }
            let strs = texts_of(texts, count)?;
            method(e, &strs, slice_mut(out, out_len, name)?)
        })
    }
}

/// The host's `count` strings.
///
/// # Safety
/// `texts` must be null (with `count` 0) or point to `count` valid [`StrRef`]s that outlive
/// the call.
unsafe fn texts_of<'a>(texts: *const StrRef, count: usize) -> Result<Vec<&'a str>, PluginError> {
    // SAFETY: forwarded contract.
    let refs = unsafe { slice(texts, count, "texts")? };
    refs.iter()
        .enumerate()
        // SAFETY: each `StrRef` is valid for the call (forwarded contract).
        .map(|(i, s)| unsafe { text(*s, &format!("text {i}")) })
        .collect()
}

/// What a fitting entry calls on the encoder.
type FitMethod<T> = fn(&mut T, &str, &[&str], &[f32], &str) -> Result<String, PluginError>;

/// The body both fitting entries share: check and borrow the host's buffers, call `method`.
///
/// # Safety
/// As for a [`FitEntry`]: a live handle, `count` valid strings, `targets_len` floats, valid
/// strings and live sinks, all outliving the call.
#[allow(clippy::too_many_arguments)] // the C signature: one pointer and length per buffer
unsafe fn fit_entry<T: Encoder>(
    name: &str,
    method: FitMethod<T>,
    (handle, config, texts, count): (*mut c_void, StrRef, *const StrRef, usize),
    (targets, targets_len, dir): (*const f32, usize, StrRef),
    report: StrSink,
    err: StrSink,
) -> i32 {
    // SAFETY: the caller's guarantees, passed on.
    unsafe {
        guard(err, || {
            let e = handle_ref::<T>(handle)?;
            let strs = texts_of(texts, count)?;
            if count == 0 || targets_len == 0 || !targets_len.is_multiple_of(count) {
                return Err(PluginError(format!(
                    "{name}: {targets_len} target values for {count} texts; give one row of \
                     equal width per text"
                )));
            }
            let y = slice(targets, targets_len, "targets")?;
            let json = method(e, text(config, "config")?, &strs, y, text(dir, "output dir")?)?;
            report.push(&json);
            Ok(())
        })
    }
}

#[allow(clippy::too_many_arguments)] // the C signature: one pointer and length per buffer
unsafe extern "C" fn pool_fit<T: Encoder>(
    handle: *mut c_void,
    config: StrRef,
    texts: *const StrRef,
    count: usize,
    targets: *const f32,
    targets_len: usize,
    dir: StrRef,
    report: StrSink,
    err: StrSink,
) -> i32 {
    let args = (handle, config, texts, count);
    // SAFETY: the host's guarantees for a FitEntry hold for this call.
    unsafe { fit_entry("pool_fit", T::fit_pool, args, (targets, targets_len, dir), report, err) }
}

#[allow(clippy::too_many_arguments)] // the C signature: one pointer and length per buffer
unsafe extern "C" fn model_fit<T: Encoder>(
    handle: *mut c_void,
    config: StrRef,
    texts: *const StrRef,
    count: usize,
    targets: *const f32,
    targets_len: usize,
    dir: StrRef,
    report: StrSink,
    err: StrSink,
) -> i32 {
    let args = (handle, config, texts, count);
    // SAFETY: the host's guarantees for a FitEntry hold for this call.
    unsafe { fit_entry("model_fit", T::fit_model, args, (targets, targets_len, dir), report, err) }
}

/// Write a new handle for `value` into the host's slot.
///
/// # Safety
/// `out` must be null or point to one writable handle slot.
unsafe fn store_handle<T>(out: *mut *mut c_void, value: T) -> Result<(), PluginError> {
    // SAFETY: forwarded contract.
    let slot = unsafe { slice_mut(out, 1, "handle slot")? };
    *slot.first_mut().ok_or("no handle slot")? = into_handle(value);
    Ok(())
}

unsafe extern "C" fn probe_fit<P: Probe>(
    config: StrRef,
    data: *const ProbeData,
    out: *mut *mut c_void,
    report: StrSink,
    err: StrSink,
) -> i32 {
    // SAFETY: the host passes a valid config, data whose buffers cover their lengths, a
    // writable handle slot and live sinks.
    unsafe {
        guard(err, || {
            let raw = slice(data, 1, "probe data")?.first().ok_or("no probe data")?;
            let view = ProbeDataView::from_raw(raw)?;
            let (probe, rep) = P::fit(text(config, "probe config")?, &view)?;
            store_handle(out, probe)?;
            report.push(&rep);
            Ok(())
        })
    }
}

unsafe extern "C" fn probe_load<P: Probe>(dir: StrRef, out: *mut *mut c_void, err: StrSink) -> i32 {
    // SAFETY: valid string, writable slot and live sink from the host.
    unsafe {
        guard(err, || {
            let probe = P::load(text(dir, "probe dir")?)?;
            store_handle(out, probe)?;
            Ok(())
        })
    }
}

unsafe extern "C" fn probe_destroy<P: Probe>(probe: *mut c_void) {
    // SAFETY: the host passes a handle made by `probe_fit::<P>` or `probe_load::<P>`, once.
    unsafe { drop_handle::<P>(probe) }
}

unsafe extern "C" fn probe_dims<P: Probe>(probe: *mut c_void, dims: *mut usize) {
    // SAFETY: live handle (or null) and two writable values from the host.
    guard_quiet((), || unsafe {
        let d = handle_ref::<P>(probe).map_or([0, 0], |p| [p.in_dim(), p.out_dim()]);
        if let Ok(out) = slice_mut(dims, 2, "probe dims") {
            out.copy_from_slice(&d);
        }
    })
}

unsafe extern "C" fn probe_predict<P: Probe>(
    probe: *mut c_void,
    x: *const f32,
    x_len: usize,
    out: *mut f32,
    out_len: usize,
    err: StrSink,
) -> i32 {
    // SAFETY: live handle, `x_len` readable and `out_len` writable floats from the host.
    unsafe {
        guard(err, || {
            let p = handle_ref::<P>(probe)?;
            let (i, o) = (p.in_dim(), p.out_dim());
            if i == 0
                || !x_len.is_multiple_of(i)
                || extent(&[x_len / i, o], "probe output")? != out_len
            {
                return Err(PluginError(format!(
                    "probe predict: {x_len} inputs and {out_len} outputs do not fit widths {i} -> {o}"
                )));
            }
            p.predict(slice(x, x_len, "probe x")?, slice_mut(out, out_len, "probe output")?)
        })
    }
}

unsafe extern "C" fn probe_describe<P: Probe>(probe: *mut c_void, out: StrSink) -> i32 {
    // SAFETY: live handle and sink from the host.
    unsafe {
        guard(out, || {
            let s = handle_ref::<P>(probe)?.describe();
            out.push(&s);
            Ok(())
        })
    }
}

unsafe extern "C" fn probe_save<P: Probe>(probe: *mut c_void, dir: StrRef, err: StrSink) -> i32 {
    // SAFETY: live handle, valid string and sink from the host.
    unsafe { guard(err, || handle_ref::<P>(probe)?.save(text(dir, "probe dir")?)) }
}

/// Export an [`Encoder`] implementation (and optionally its [`Probe`]) as this library's
/// plugin: `export_encoder!(MyEncoder, name = "x", description = "...")` or
/// `export_encoder!(MyEncoder, probe = MyProbe, name = "x", description = "...")`.
#[macro_export]
macro_rules! export_encoder {
    ($ty:ty, name = $name:expr, description = $desc:expr $(,)?) => {
        $crate::export_encoder!(
            $ty,
            probe = $crate::encoder::NoProbe,
            name = $name,
            description = $desc
        );
    };
    ($ty:ty, probe = $probe:ty, name = $name:expr, description = $desc:expr $(,)?) => {
        $crate::__export_plugin!(
            $crate::PluginKind::Encoder,
            $crate::encoder::EncoderVTable,
            $crate::encoder::vtable::<$ty, $probe>(),
            $name,
            $desc
        );
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(lists: &[&[&str]]) -> Vec<Vec<String>> {
        lists.iter().map(|l| l.iter().map(|w| (*w).to_string()).collect()).collect()
    }

    #[test]
    fn set_aside_lines_round_trip_with_empty_lists_anywhere() {
        for lists in [
            words(&[&["right"], &[], &["right", "left"]]),
            words(&[&[], &[]]),
            words(&[&[]]),
            words(&[]),
        ] {
            let text = words_lines(&lists, lists.len()).unwrap();
            assert_eq!(lines_words(&text, lists.len()).unwrap(), lists, "{text:?}");
        }
    }

    #[test]
    fn set_aside_lines_refuse_a_wrong_count_and_words_with_whitespace() {
        let e = words_lines(&words(&[&["a"]]), 2).unwrap_err().0;
        assert!(e.contains("1 word lists for 2 texts"), "{e}");
        let e = words_lines(&words(&[&["a b"]]), 1).unwrap_err().0;
        assert!(e.contains("\"a b\" is empty or holds whitespace"), "{e}");
        assert!(words_lines(&words(&[&[""]]), 1).is_err());
        let e = lines_words("a\nb", 3).unwrap_err().0;
        assert!(e.contains("2 lines for 3 texts"), "{e}");
        assert!(lines_words("a", 0).is_err());
    }
}
