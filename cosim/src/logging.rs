//! The process logger: prints through `env_logger` and remembers what each FMU instance
//! said last, so an FMU failure can be reported with the FMU's own message.
//!
//! The `fmi` crate's FMI 2.0 logger callback forwards every FMU message to the `log`
//! crate with the instance name as target and module path `logger`; the status maps to
//! the level (fmi2OK → info, fmi2Warning → warn, fmi2Discard → trace, fmi2Error and
//! fmi2Fatal → error). FMU messages are remembered whatever the print filter.

use std::collections::{HashMap, VecDeque};
use std::sync::{Mutex, OnceLock};

use log::{Level, LevelFilter, Log, Metadata, Record};

/// How many messages are kept per instance.
const KEEP: usize = 16;

/// One FMU message.
#[derive(Clone, Debug)]
pub struct FmuMessage {
    /// Level (from the FMI status).
    pub level: Level,
    /// The text.
    pub text: String,
}

fn store() -> &'static Mutex<HashMap<String, VecDeque<FmuMessage>>> {
    static STORE: OnceLock<Mutex<HashMap<String, VecDeque<FmuMessage>>>> = OnceLock::new();
    STORE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// Remember an FMU message (also used by tests).
pub fn remember(instance: &str, level: Level, text: String) {
    let mut s = store().lock().unwrap_or_else(|e| e.into_inner());
    let q = s.entry(instance.to_owned()).or_default();
    if q.len() == KEEP {
        q.pop_front();
    }
    q.push_back(FmuMessage { level, text });
}

/// The newest messages of `instance`, oldest first.
pub fn recent(instance: &str) -> Vec<FmuMessage> {
    let s = store().lock().unwrap_or_else(|e| e.into_inner());
    s.get(instance)
        .map(|q| q.iter().cloned().collect())
        .unwrap_or_default()
}

/// Forget what `instance` said (before a new run of an instance of that name).
pub fn forget(instance: &str) {
    let mut s = store().lock().unwrap_or_else(|e| e.into_inner());
    s.remove(instance);
}

/// The message that explains a failure of `instance`: its newest error-level message,
/// else (for fmi2Discard, logged at trace) its newest message of any level.
pub fn explain(instance: &str) -> Option<String> {
    let msgs = recent(instance);
    msgs.iter()
        .rev()
        .find(|m| m.level == Level::Error)
        .or_else(|| msgs.last())
        .map(|m| m.text.clone())
}

struct Capture {
    inner: env_logger::Logger,
}

impl Log for Capture {
    fn enabled(&self, _: &Metadata<'_>) -> bool {
        true
    }

    fn log(&self, record: &Record<'_>) {
        if record.module_path() == Some("logger") {
            remember(record.target(), record.level(), record.args().to_string());
        }
        if self.inner.matches(record) {
            self.inner.log(record);
        }
    }

    fn flush(&self) {
        self.inner.flush();
    }
}

/// Install the logger. `verbosity` 0 prints warnings and errors, 1 info (FMU event
/// messages), 2 debug, 3+ trace; `RUST_LOG` overrides. Safe to call more than once
/// (later calls do nothing).
pub fn init(verbosity: u8) {
    let default = match verbosity {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let mut b = env_logger::Builder::new();
    b.parse_filters(default);
    if let Ok(spec) = std::env::var("RUST_LOG") {
        b.parse_filters(&spec);
    }
    b.format(|buf, r| {
        use std::io::Write;
        let who = if r.module_path() == Some("logger") {
            r.target().to_owned()
        } else {
            "cosim".to_owned()
        };
        let level = match r.level() {
            Level::Error => "error",
            Level::Warn => "warning",
            Level::Info => "info",
            Level::Debug => "debug",
            Level::Trace => "trace",
        };
        writeln!(buf, "[{who}] {level}: {}", r.args())
    });
    let inner = b.build();
    let max = inner.filter();
    if log::set_boxed_logger(Box::new(Capture { inner })).is_ok() {
        log::set_max_level(max.max(LevelFilter::Warn));
    }
}
