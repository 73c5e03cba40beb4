//! Messages to the environment's logger callback, with the categories declared in
//! `<LogCategories>`.
//!
//! Messages that accompany a non-OK return status (categories `logStatus*`) are always
//! delivered: FMI 2.0 says the logger was called whenever a function returns
//! `fmi2Warning` or worse. `logEvents` and `logAll` are debug categories, delivered only
//! while debug logging is on for them (`loggingOn` of `fmi2Instantiate`,
//! `fmi2SetDebugLogging`).

use std::ffi::{CString, c_char};

use crate::ffi::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

/// A log category.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// Warnings that accompany `fmi2Warning`.
    StatusWarning,
    /// Messages that accompany `fmi2Discard`.
    StatusDiscard,
    /// Errors that accompany `fmi2Error`.
    StatusError,
    /// Errors that accompany `fmi2Fatal`.
    StatusFatal,
    /// Mode changes, design summaries, constraint activity: a few lines per run.
    Events,
    /// Every FMI call with its arguments: verbose.
    All,
}

impl Category {
    /// Every category, in `<LogCategories>` order.
    pub const ALL: [Category; 6] = [
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::StatusError,
        Category::StatusFatal,
        Category::Events,
        Category::All,
    ];

    /// Name as declared in modelDescription.xml.
    pub const fn name(self) -> &'static str {
        match self {
            Category::StatusWarning => "logStatusWarning",
            Category::StatusDiscard => "logStatusDiscard",
            Category::StatusError => "logStatusError",
            Category::StatusFatal => "logStatusFatal",
            Category::Events => "logEvents",
            Category::All => "logAll",
        }
    }

    /// Description in modelDescription.xml.
    pub const fn description(self) -> &'static str {
        match self {
            Category::StatusWarning => "Warnings (always reported with fmi2Warning)",
            Category::StatusDiscard => "Discarded steps (always reported with fmi2Discard)",
            Category::StatusError => "Errors (always reported with fmi2Error)",
            Category::StatusFatal => "Fatal errors (always reported with fmi2Fatal)",
            Category::Events => {
                "Mode changes, design summary at initialization, constraint activity"
            }
            Category::All => "Every FMI call with its arguments (verbose)",
        }
    }

    /// The category called `name`.
    pub fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }

    const fn bit(self) -> u8 {
        1 << (self as u8)
    }

    /// Whether this category is always delivered.
    pub const fn is_status(self) -> bool {
        !matches!(self, Category::Events | Category::All)
    }

    /// The status a message of this category goes out with.
    pub const fn status(self) -> fmi2Status {
        match self {
            Category::StatusWarning => fmi2Status::fmi2Warning,
            Category::StatusDiscard => fmi2Status::fmi2Discard,
            Category::StatusError => fmi2Status::fmi2Error,
            Category::StatusFatal => fmi2Status::fmi2Fatal,
            Category::Events | Category::All => fmi2Status::fmi2OK,
        }
    }
}

/// The environment's logger for one instance.
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    debug_mask: u8,
}

// SAFETY: the environment pointer is opaque to us and only handed back to the
// environment's own callback; FMI lets an instance be used from any one thread at a time.
unsafe impl Send for Logger {}

impl Logger {
    /// A logger calling `callback` with `environment` for instance `instance_name`.
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Logger {
        let mut logger = Logger {
            callback,
            environment,
            instance_name: to_cstring(instance_name),
            debug_mask: 0,
        };
        logger.set_debug_logging(logging_on, &[]);
        logger
    }

    /// A logger that drops every message (tests of the pure Rust API).
    pub fn silent() -> Logger {
        Logger::new(None, std::ptr::null_mut(), "", false)
    }

    /// The instance name as given to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// `fmi2SetDebugLogging`: with `on` and no categories every debug category is on;
    /// with `on` and a list, exactly those; `logAll` switches on all of them.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[Category]) {
        self.debug_mask = if !on {
            0
        } else if categories.is_empty() || categories.contains(&Category::All) {
            Category::Events.bit() | Category::All.bit()
        } else {
            categories.iter().fold(0, |m, c| m | c.bit())
        };
    }

    /// Whether a message of `category` would be delivered (check before formatting
    /// expensive debug messages).
    #[inline]
    pub fn enabled(&self, category: Category) -> bool {
        self.callback.is_some() && (category.is_status() || self.debug_mask & category.bit() != 0)
    }

    /// Deliver `message` in `category`.
    pub fn log(&self, category: Category, message: &str) {
        if !self.enabled(category) {
            return;
        }
        let Some(callback) = self.callback else {
            return;
        };
        let msg = to_cstring(message);
        let cat = to_cstring(category.name());
        const FORMAT: &[u8] = b"%s\0";
        // SAFETY: `callback` is the environment's logger (non-null, checked by the Option);
        // all string arguments are valid zero-terminated strings that outlive the call, and
        // the message goes through "%s" so a '%' in it is never interpreted.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                category.status(),
                cat.as_ptr(),
                FORMAT.as_ptr().cast::<c_char>(),
                msg.as_ptr(),
            );
        }
    }

    /// Log an error (always delivered).
    pub fn error(&self, message: &str) {
        self.log(Category::StatusError, message);
    }

    /// Log a warning (always delivered).
    pub fn warning(&self, message: &str) {
        self.log(Category::StatusWarning, message);
    }

    /// Log an event, formatting the message only when `logEvents` is on.
    #[inline]
    pub fn event(&self, message: impl FnOnce() -> String) {
        if self.enabled(Category::Events) {
            self.log(Category::Events, &message());
        }
    }

    /// Log a verbose call trace, formatting only when `logAll` is on.
    #[inline]
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.enabled(Category::All) {
            self.log(Category::All, &message());
        }
    }
}

/// A C string of `s`, with interior NULs replaced so nothing is silently truncated.
pub(crate) fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).expect("NULs replaced")
}
