//! The process logger: `env_logger` with the master's format. FMU messages arrive through
//! each instance's logger (`fmi2_host::Logger`), which keeps the instance's last messages
//! for failure reports and forwards each to the `log` crate with target `fmu` (status
//! fmi2OK → info, fmi2Warning and fmi2Discard → warn, fmi2Pending → debug, fmi2Error,
//! fmi2Fatal and undefined statuses → error).

use log::{Level, LevelFilter};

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
        let level = match r.level() {
            Level::Error => "error",
            Level::Warn => "warning",
            Level::Info => "info",
            Level::Debug => "debug",
            Level::Trace => "trace",
        };
        if r.target() == "fmu" {
            // Already "[<instance>] <level>: <message>" (see `forward`).
            writeln!(buf, "{}", r.args())
        } else {
            writeln!(buf, "[cosim] {level}: {}", r.args())
        }
    });
    let logger = b.build();
    let max = logger.filter();
    if log::set_boxed_logger(Box::new(logger)).is_ok() {
        log::set_max_level(max.max(LevelFilter::Warn));
    }
}

/// The level of an FMU message of status `status`.
pub fn level_of(status: i32) -> Level {
    match status {
        0 => Level::Info,
        1 | 2 => Level::Warn,
        5 => Level::Debug,
        _ => Level::Error,
    }
}

/// Forward one FMU message to the process logger.
pub fn forward(r: &fmi2_host::LogRecord) {
    let level = level_of(r.status.0);
    let name = match level {
        Level::Error => "error",
        Level::Warn => "warning",
        Level::Info => "info",
        Level::Debug => "debug",
        Level::Trace => "trace",
    };
    log::log!(target: "fmu", level, "[{}] {name}: {}", r.instance, r.message);
}
