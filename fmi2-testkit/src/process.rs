//! Watching processes the tests start or kill (Linux `/proc`).

use std::time::{Duration, Instant};

/// Whether process `pid` is gone (or a zombie, which runs no more code) within
/// `within`, polling `/proc/<pid>/stat` every 10 ms.
pub fn gone(pid: u32, within: Duration) -> bool {
    let until = Instant::now() + within;
    loop {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        if stat.is_empty() || stat.contains(") Z ") {
            return true;
        }
        if Instant::now() > until {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
