//! The logger an FMU instance calls: `fmi2CallbackLogger` written in C (`logger.c`,
//! variadic, formatted with `vsnprintf`) forwarding to a Rust sink that keeps the
//! messages of one instance.
//!
//! Everything an FMU passes is distrusted: NULL instance names, categories and formats
//! are shown as `<NULL>`, an undefined status is kept as the integer it was, invalid
//! UTF-8 is replaced, messages are bounded (1 MiB in C, `capacity` records here), and
//! nothing unwinds back into the FMU.

use std::collections::VecDeque;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::AssertUnwindSafe;
use std::sync::{Arc, Mutex, MutexGuard};

use fmi2_types::ffi::*;

/// One message an FMU logged.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRecord {
    /// Instance name as the FMU passed it.
    pub instance: String,
    /// Status as the FMU passed it (possibly outside the defined 0..=5).
    pub status: fmi2Status,
    /// Log category.
    pub category: String,
    /// The formatted message.
    pub message: String,
}

impl std::fmt::Display for LogRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "[{}|{}|{}] {}",
            self.instance, self.status, self.category, self.message
        )
    }
}

type Sink =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, usize);

#[repr(C)]
struct Env {
    sink: Sink,
    user: *const Inner,
}

/// Called with every message as it arrives (e.g. to print it live).
pub type Forward = Box<dyn Fn(&LogRecord) + Send + Sync>;

struct Inner {
    records: Mutex<VecDeque<LogRecord>>,
    capacity: usize,
    forward: Option<Forward>,
}

unsafe extern "C" {
    fn fmi2_host_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        format: fmi2String,
        ...
    );
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".to_string()
    } else {
        // SAFETY: non-NULL strings from logger.c are the FMU's zero-terminated arguments,
        // valid during the callback.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// # Safety
/// Called only by `logger.c`, with the `user` pointer of a live [`Logger`] and a message
/// of `len` bytes.
unsafe extern "C" fn sink(
    user: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    len: usize,
) {
    // Nothing may unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(AssertUnwindSafe(|| {
        if user.is_null() {
            return;
        }
        // SAFETY: `user` is the `Inner` of a live Logger (the Logger outlives every
        // instance it is given to).
        let inner = unsafe { &*user.cast::<Inner>() };
        let message = if message.is_null() {
            "<NULL>".to_string()
        } else {
            // SAFETY: logger.c passes `len` formatted bytes.
            let bytes = unsafe { std::slice::from_raw_parts(message.cast::<u8>(), len) };
            String::from_utf8_lossy(bytes).into_owned()
        };
        let rec = LogRecord {
            instance: text(instance),
            status: fmi2Status(status),
            category: text(category),
            message,
        };
        inner.keep(rec);
    }));
}

impl Inner {
    /// Forward `rec` and keep it (dropping the oldest beyond the capacity).
    fn keep(&self, rec: LogRecord) {
        if let Some(f) = &self.forward {
            f(&rec);
        }
        let mut q = lock(&self.records);
        if q.len() >= self.capacity {
            q.pop_front();
        }
        q.push_back(rec);
    }
}

fn lock(m: &Mutex<VecDeque<LogRecord>>) -> MutexGuard<'_, VecDeque<LogRecord>> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Keeps what the FMU instances given its [`Logger::callbacks`] log. Must outlive them.
pub struct Logger {
    env: Box<Env>,
    inner: Arc<Inner>,
}

// SAFETY: `env` only points into the Arc'd `Inner`, whose state is behind a Mutex and
// whose `forward` is Send + Sync.
unsafe impl Send for Logger {}
// SAFETY: as above.
unsafe impl Sync for Logger {}

impl Default for Logger {
    fn default() -> Self {
        Self::new()
    }
}

impl Logger {
    /// A logger keeping the last 100 000 messages.
    pub fn new() -> Self {
        Self::build(100_000, None)
    }

    /// A logger keeping the last `capacity` messages (at least one) and calling
    /// `forward` with each as it arrives.
    pub fn with_forward(capacity: usize, forward: Option<Forward>) -> Self {
        Self::build(capacity.max(1), forward)
    }

    fn build(capacity: usize, forward: Option<Forward>) -> Self {
        let inner = Arc::new(Inner {
            records: Mutex::new(VecDeque::new()),
            capacity,
            forward,
        });
        let env = Box::new(Env {
            sink,
            user: Arc::as_ptr(&inner),
        });
        Logger { env, inner }
    }

    /// The callbacks to pass to `fmi2Instantiate`: this logger, no memory functions
    /// (FMI 2.0 allows NULL only for `stepFinished`; the memory functions are C's
    /// `calloc`/`free`), no step-finished callback.
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: Some(fmi2_host_logger),
            allocateMemory: Some(calloc_cb),
            freeMemory: Some(free_cb),
            stepFinished: None,
            componentEnvironment: (&*self.env as *const Env).cast_mut().cast(),
        }
    }

    /// Forward and keep a message that did not come through the C callback (e.g. one
    /// an isolated instance's worker process relayed).
    pub fn push(&self, rec: LogRecord) {
        self.inner.keep(rec);
    }

    /// Remove and return the kept messages.
    pub fn take(&self) -> Vec<LogRecord> {
        lock(&self.inner.records).drain(..).collect()
    }

    /// A copy of the kept messages.
    pub fn records(&self) -> Vec<LogRecord> {
        lock(&self.inner.records).iter().cloned().collect()
    }

    /// The newest message logged with a status of fmi2Warning or worse (or any
    /// undefined status), else the newest message.
    pub fn last_problem(&self) -> Option<LogRecord> {
        let q = lock(&self.inner.records);
        q.iter()
            .rev()
            .find(|r| r.status != fmi2Status::fmi2OK)
            .or_else(|| q.back())
            .cloned()
    }

    /// Whether some message contains `needle`.
    pub fn contains(&self, needle: &str) -> bool {
        lock(&self.inner.records)
            .iter()
            .any(|r| r.message.contains(needle))
    }

    /// All messages, one per line (for assertion messages).
    pub fn dump(&self) -> String {
        lock(&self.inner.records)
            .iter()
            .map(|r| r.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// `fmi2CallbackAllocateMemory`: C's calloc (FMI 2.0: zero-initialized memory).
unsafe extern "C" fn calloc_cb(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc accepts any arguments and returns NULL on failure or overflow.
    unsafe { calloc(n, size) }
}

/// `fmi2CallbackFreeMemory`: C's free (NULL is allowed).
unsafe extern "C" fn free_cb(p: *mut c_void) {
    // SAFETY: the FMU frees only what `calloc_cb` gave it, or NULL.
    unsafe { free(p) }
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}
