//! The shared library of an FMU and its FMI 2.0 functions.
//!
//! [`Library`] is what a master needs: the functions every co-simulation master calls
//! are required (a missing one is an error naming it), the others are `Option`s (many
//! exporters omit the FMU-state, derivative or status functions although the standard
//! asks for them). [`crate::raw::Fmi2Library`] resolves all 34 strictly, for conformance
//! suites that check an FMU exports everything. One macro lists the symbols for both.

#![allow(non_snake_case)] // the FMI C names of the functions

use std::ffi::{CStr, c_char};
use std::path::{Path, PathBuf};

use fmi2_types::ffi::*;

/// Why a library could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The dynamic loader refused it (a missing dependency is named in its message).
    #[error("cannot load {path}: {message}")]
    Load {
        /// The library.
        path: PathBuf,
        /// The loader's message (`dlerror`), e.g. "libfoo.so: cannot open shared object file".
        message: String,
    },
    /// A required function is not exported.
    #[error("{path} does not export {function}, which every FMI 2.0 co-simulation FMU must")]
    Missing {
        /// The library.
        path: PathBuf,
        /// The function's name.
        function: &'static str,
    },
    /// `fmi2GetTypesPlatform` or `fmi2GetVersion` returned something else than FMI 2.0's.
    #[error("{path}: {what}")]
    Incompatible {
        /// The library.
        path: PathBuf,
        /// What differs.
        what: String,
    },
}

/// Define the function tables: `required` symbols are plain function pointers in both
/// tables; `optional` ones are `Option`s in [`Library`] and required in the raw table.
macro_rules! tables {
    (
        required { $($rf:ident : $rty:ty,)* }
        optional { $($of:ident : $oty:ty,)* }
    ) => {
        /// The FMI 2.0 functions of a loaded FMU as a master uses them.
        #[allow(non_snake_case)]
        #[derive(Clone, Copy)]
        pub struct Functions {
            $(
                #[doc = concat!("`", stringify!($rf), "` (required)")]
                pub $rf: $rty,
            )*
            $(
                #[doc = concat!("`", stringify!($of), "`, if exported")]
                pub $of: Option<$oty>,
            )*
        }

        impl Functions {
            fn resolve(lib: &libloading::Library, path: &Path) -> Result<Functions, LoadError> {
                Ok(Functions {
                    $(
                        $rf: get::<$rty>(lib, stringify!($rf)).ok_or_else(|| LoadError::Missing {
                            path: path.to_path_buf(),
                            function: stringify!($rf),
                        })?,
                    )*
                    $(
                        $of: get::<$oty>(lib, stringify!($of)),
                    )*
                })
            }
        }

        pub(crate) mod strict {
            use super::*;

            /// Every one of the 34 FMI 2.0 common and co-simulation functions, resolved
            /// strictly (a missing one is an error), as plain function pointers for
            /// conformance suites that call them with arbitrary arguments.
            #[allow(non_snake_case)]
            pub struct Fmi2Library {
                _lib: libloading::Library,
                $(
                    #[doc = concat!("`", stringify!($rf), "`")]
                    pub $rf: $rty,
                )*
                $(
                    #[doc = concat!("`", stringify!($of), "`")]
                    pub $of: $oty,
                )*
            }

            impl Fmi2Library {
                /// Load `path` and resolve every function; a missing one is an error
                /// naming it.
                pub fn load(path: &Path) -> Result<Fmi2Library, LoadError> {
                    let lib = open(path)?;
                    let missing = |function| LoadError::Missing {
                        path: path.to_path_buf(),
                        function,
                    };
                    $(
                        let $rf = get::<$rty>(&lib, stringify!($rf))
                            .ok_or_else(|| missing(stringify!($rf)))?;
                    )*
                    $(
                        let $of = get::<$oty>(&lib, stringify!($of))
                            .ok_or_else(|| missing(stringify!($of)))?;
                    )*
                    Ok(Fmi2Library { _lib: lib, $($rf,)* $($of,)* })
                }
            }
        }
    };
}

tables! {
    required {
        fmi2Instantiate: fmi2InstantiateTYPE,
        fmi2FreeInstance: fmi2FreeInstanceTYPE,
        fmi2SetupExperiment: fmi2SetupExperimentTYPE,
        fmi2EnterInitializationMode: fmi2ComponentOnlyTYPE,
        fmi2ExitInitializationMode: fmi2ComponentOnlyTYPE,
        fmi2Terminate: fmi2ComponentOnlyTYPE,
        fmi2GetReal: fmi2GetRealTYPE,
        fmi2GetInteger: fmi2GetIntegerTYPE,
        fmi2GetBoolean: fmi2GetBooleanTYPE,
        fmi2GetString: fmi2GetStringTYPE,
        fmi2SetReal: fmi2SetRealTYPE,
        fmi2SetInteger: fmi2SetIntegerTYPE,
        fmi2SetBoolean: fmi2SetBooleanTYPE,
        fmi2SetString: fmi2SetStringTYPE,
        fmi2DoStep: fmi2DoStepTYPE,
    }
    optional {
        fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
        fmi2GetVersion: fmi2GetVersionTYPE,
        fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
        fmi2Reset: fmi2ComponentOnlyTYPE,
        fmi2GetFMUstate: fmi2GetFMUstateTYPE,
        fmi2SetFMUstate: fmi2SetFMUstateTYPE,
        fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
        fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
        fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
        fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
        fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
        fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
        fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
        fmi2CancelStep: fmi2ComponentOnlyTYPE,
        fmi2GetStatus: fmi2GetStatusTYPE,
        fmi2GetRealStatus: fmi2GetRealStatusTYPE,
        fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
        fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
        fmi2GetStringStatus: fmi2GetStringStatusTYPE,
    }
}

fn open(path: &Path) -> Result<libloading::Library, LoadError> {
    // SAFETY: loading a library runs its initializers. That is the point of loading an
    // FMU; the host cannot check foreign code beforehand (isolate untrusted FMUs in a
    // child process instead).
    unsafe { libloading::Library::new(path) }.map_err(|e| LoadError::Load {
        path: path.to_path_buf(),
        message: loader_message(&e),
    })
}

/// The loader's own text: libloading's summary and `dlerror()`'s message (its source),
/// which names a missing dependency or symbol.
fn loader_message(e: &libloading::Error) -> String {
    use std::error::Error as _;
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}

fn get<T: Copy>(lib: &libloading::Library, name: &str) -> Option<T> {
    let mut sym = Vec::with_capacity(name.len() + 1);
    sym.extend_from_slice(name.as_bytes());
    sym.push(0);
    // SAFETY: every caller names `T` as the FMI 2.0 function type of `name`
    // (fmi2FunctionTypes.h); a library exporting the symbol with another signature is
    // outside what any host can detect.
    unsafe { lib.get::<T>(sym.as_slice()) }.ok().map(|s| *s)
}

/// A loaded FMU binary with its functions. The functions stay valid while it lives.
pub struct Library {
    // Declared first so it is dropped after nothing else can use `fns`.
    fns: Functions,
    path: PathBuf,
    _lib: libloading::Library,
}

impl Library {
    /// Load `path` and resolve the functions; checks `fmi2GetTypesPlatform` and
    /// `fmi2GetVersion` where exported.
    pub fn load(path: &Path) -> Result<Library, LoadError> {
        let lib = open(path)?;
        let fns = Functions::resolve(&lib, path)?;
        let library = Library {
            fns,
            path: path.to_path_buf(),
            _lib: lib,
        };
        if let Some(p) = library.types_platform()
            && p != "default"
        {
            return Err(LoadError::Incompatible {
                path: path.to_path_buf(),
                what: format!("fmi2GetTypesPlatform is \"{p}\", not \"default\""),
            });
        }
        if let Some(v) = library.version()
            && !v.starts_with("2.")
        {
            return Err(LoadError::Incompatible {
                path: path.to_path_buf(),
                what: format!("fmi2GetVersion is \"{v}\": this host runs FMI 2.0"),
            });
        }
        Ok(library)
    }

    /// The functions.
    pub fn functions(&self) -> &Functions {
        &self.fns
    }

    /// The file it was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `fmi2GetTypesPlatform()`, if exported and not NULL.
    pub fn types_platform(&self) -> Option<String> {
        let f = self.fns.fmi2GetTypesPlatform?;
        // SAFETY: takes no arguments; the result is checked for NULL in `owned`.
        owned(unsafe { f() })
    }

    /// `fmi2GetVersion()`, if exported and not NULL.
    pub fn version(&self) -> Option<String> {
        let f = self.fns.fmi2GetVersion?;
        // SAFETY: as above.
        owned(unsafe { f() })
    }
}

/// Copy a string an FMU returned (NULL is `None`; invalid UTF-8 is replaced). The
/// pointer must be NULL or point to a zero-terminated string that stays valid for the
/// duration of this call, as FMI 2.0 guarantees until the next call into the FMU.
pub(crate) fn owned(p: *const c_char) -> Option<String> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL, zero-terminated per FMI 2.0 (see above).
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// A library loaded with `RTLD_GLOBAL` before an FMU, so that the FMU finds symbols it
/// expects in the host process (e.g. a Python-based FMU expecting libpython's). Kept
/// loaded while this value lives.
pub struct Preloaded {
    _lib: libloading::os::unix::Library,
    path: PathBuf,
}

impl Preloaded {
    /// Load `path` with `RTLD_NOW | RTLD_GLOBAL`.
    pub fn load(path: &Path) -> Result<Preloaded, LoadError> {
        use libloading::os::unix::{Library as UnixLibrary, RTLD_GLOBAL, RTLD_NOW};
        // SAFETY: as for `open`: loading runs the library's initializers.
        let lib =
            unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }.map_err(|e| {
                LoadError::Load {
                    path: path.to_path_buf(),
                    message: loader_message(&e),
                }
            })?;
        Ok(Preloaded {
            _lib: lib,
            path: path.to_path_buf(),
        })
    }

    /// The preloaded file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
