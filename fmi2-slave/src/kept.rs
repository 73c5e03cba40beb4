//! Values a library builds at run time and keeps for its whole life (a generated FMU's
//! variable table, built once at the first `fmi2Instantiate`), freed when the library is
//! unloaded.
//!
//! A host that `dlclose`s an FMU would otherwise lose them: the statics pointing at them
//! go away with the library, the heap blocks stay (valgrind: "definitely lost" per load).
//! [`keep`] hands out a `&'static` and records the allocation; [`export_fmi2_cs`]
//! registers [`free_at_unload`] in the library's `.fini_array`, which the dynamic loader
//! runs at `dlclose` and at process exit, after which no FMI function can be called.
//!
//! [`export_fmi2_cs`]: crate::export_fmi2_cs

use std::sync::{Mutex, PoisonError};

/// One kept allocation: the `Box::into_raw` pointer and the function that frees it.
struct Kept {
    ptr: *mut (),
    free: unsafe fn(*mut ()),
}

// SAFETY: the pointers are only dereferenced through the `&'static T` handed out (T:
// Sync, so shared use from any thread is fine) and freed once in `free_at_unload`; the
// values are `Send`, so dropping them on the unloading thread is fine.
unsafe impl Send for Kept {}

/// Every allocation [`keep`] made, in order. A const-initialized `Mutex<Vec>` owns no
/// heap until the first push.
static KEPT: Mutex<Vec<Kept>> = Mutex::new(Vec::new());

/// Frees a `Box<T>` made by [`keep`].
///
/// # Safety
/// `ptr` comes from `Box::<T>::into_raw` and no reference to it is used afterwards.
unsafe fn free_box<T>(ptr: *mut ()) {
    // SAFETY: the caller's contract: a pointer of `Box::<T>::into_raw`, freed once.
    drop(unsafe { Box::from_raw(ptr.cast::<T>()) });
}

/// Moves `value` to the heap for the rest of the library's life and returns a reference
/// to it; [`free_at_unload`] frees it. For values built once per library (not per call:
/// the memory is held until unload).
pub fn keep<T: Send + Sync + 'static>(value: T) -> &'static T {
    let ptr = Box::into_raw(Box::new(value));
    KEPT.lock()
        .unwrap_or_else(PoisonError::into_inner)
        .push(Kept {
            ptr: ptr.cast(),
            free: free_box::<T>,
        });
    // SAFETY: `ptr` is a live, aligned allocation that only `free_at_unload` frees, and
    // that runs when the library is unloaded, after the last use of any reference.
    unsafe { &*ptr }
}

/// `keep(s).as_str()`: a string of a table built at run time.
pub fn keep_str(s: String) -> &'static str {
    keep(s).as_str()
}

/// `keep(v).as_slice()`: a list of a table built at run time.
pub fn keep_vec<T: Send + Sync + 'static>(v: Vec<T>) -> &'static [T] {
    keep(v).as_slice()
}

/// How many allocations are kept now (for tests).
pub fn count() -> usize {
    KEPT.lock().unwrap_or_else(PoisonError::into_inner).len()
}

/// Frees everything [`keep`] kept, newest first (a value kept later may point into an
/// earlier one, never the other way).
///
/// # Safety
/// No reference returned by [`keep`] may be used afterwards: call it only when the
/// library is being unloaded (its `.fini_array`, see [`export_fmi2_cs`]).
///
/// [`export_fmi2_cs`]: crate::export_fmi2_cs
pub unsafe extern "C" fn free_at_unload() {
    let kept = std::mem::take(&mut *KEPT.lock().unwrap_or_else(PoisonError::into_inner));
    for k in kept.into_iter().rev() {
        // SAFETY: each pointer was recorded once by `keep` with its own free function;
        // the caller guarantees that no reference to it is used any more.
        unsafe { (k.free)(k.ptr) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn kept_values_live_until_freed_and_are_dropped_once() {
        // An Arc's strong count is an independent witness of the drop.
        let witness = Arc::new(7);
        let before = count();
        let kept = keep(Arc::clone(&witness));
        let s = keep_str(format!("y{}", 3));
        assert_eq!((**kept, s), (7, "y3"));
        assert_eq!(Arc::strong_count(&witness), 2);
        assert_eq!(count(), before + 2);
        // SAFETY: `kept` and `s` are not used after this (the test's only kept values).
        unsafe { free_at_unload() };
        assert_eq!(Arc::strong_count(&witness), 1);
        assert_eq!(count(), 0);
    }
}
