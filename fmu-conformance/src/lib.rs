//! Drive the packaged FMU binaries exactly as a host does.
//!
//! The suites of this crate (`tests/`) take the FMU under test as an [`Fmu`]: the shipped
//! `target/release/libarmplant.so` and `target/release/libprccontroller.so` with the
//! committed `modelDescription/<id>.xml` (identical to the packaged one, checked by the
//! FMU crates' tests), or an FMU archive unpacked into a folder ([`Fmu::from_archive`]:
//! its own modelDescription.xml and binary, its `resources/` URI passed at every
//! instantiation), such as a pair `prc-fmu generate` writes ([`Pair`]). The GUID and the
//! variable table come from the modelDescription through fmi2-host's one reader, never
//! from Rust constants: what is tested is the binary as a host sees it.
//!
//! [`Instance`] wraps one `fmi2Component` with its own [`Recorder`] (a real variadic C
//! logger) and thin, status-returning wrappers of every call; [`closed_loop`] runs the
//! plant and the controller together.

use std::ffi::{CStr, CString, c_char};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::ptr;

pub use fmi2_testkit::*;

pub mod fsm;
mod instance;
pub mod pair;
pub use fsm::{F, St};
pub use instance::{Instance, Value};
pub use pair::Pair;

/// `fmi2OK`.
pub const OK: fmi2Status = fmi2Status::fmi2OK;
/// `fmi2Error`.
pub const ERR: fmi2Status = fmi2Status::fmi2Error;

/// One of the two FMUs of the workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Which {
    /// `ArmPlant` (`libarmplant.so`).
    Plant,
    /// `PrcController` (`libprccontroller.so`).
    Controller,
}

impl Which {
    /// Both FMUs.
    pub const ALL: [Which; 2] = [Which::Plant, Which::Controller];

    /// The modelIdentifier.
    pub const fn id(self) -> &'static str {
        match self {
            Which::Plant => "ArmPlant",
            Which::Controller => "PrcController",
        }
    }

    /// The Rust library name (`lib<name>.so`).
    pub const fn lib_name(self) -> &'static str {
        match self {
            Which::Plant => "armplant",
            Which::Controller => "prccontroller",
        }
    }
}

/// The workspace root (this crate's parent directory).
pub fn workspace_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::canonicalize(&root).unwrap_or(root)
}

/// Cargo's target directory (`CARGO_TARGET_DIR` or `<workspace>/target`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// `target/release/lib<name>.so`.
pub fn so_path(w: Which) -> PathBuf {
    target_dir()
        .join("release")
        .join(format!("lib{}.so", w.lib_name()))
}

/// `target/fmu/<id>.fmu`.
pub fn fmu_path(w: Which) -> PathBuf {
    target_dir().join("fmu").join(format!("{}.fmu", w.id()))
}

const HINT: &str = "build and package the FMUs first: `cargo run --release -- package` (tests/run.sh does this before `cargo test`)";

/// Base type of a variable (the shared FMI enum).
pub use fmi2_host::VarType as Ty;

/// One `<ScalarVariable>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub vr: u32,
    /// The type element.
    pub ty: Ty,
    /// `causality` (`local` when absent).
    pub causality: String,
    /// `variability` (`continuous` when absent).
    pub variability: String,
    /// `start` of the type element.
    pub start: Option<String>,
    /// `min` of the type element.
    pub min: Option<f64>,
    /// `max` of the type element.
    pub max: Option<f64>,
}

impl Var {
    /// The start value as a number (Real, Integer; Boolean as 0/1).
    pub fn start_f64(&self) -> Option<f64> {
        let s = self.start.as_deref()?;
        match s {
            "true" => Some(1.0),
            "false" => Some(0.0),
            _ => s.parse().ok(),
        }
    }
}

/// What the suites need from modelDescription.xml.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    /// `modelIdentifier` of `<CoSimulation>`.
    pub model_identifier: String,
    /// `guid`.
    pub guid: String,
    /// `<ModelVariables>` in order.
    pub variables: Vec<Var>,
}

impl ModelDescription {
    /// Parse the subset of modelDescription.xml the suites use.
    pub fn parse(xml: &str) -> Result<ModelDescription, String> {
        let md = fmi2_host::description::ModelDescription::parse(xml).map_err(|e| e.to_string())?;
        let model_identifier = md
            .co_simulation
            .as_ref()
            .ok_or("no <CoSimulation>")?
            .model_identifier
            .clone();
        let variables = md
            .model_variables
            .iter()
            .map(|v| Var {
                name: v.name.clone(),
                vr: v.value_reference,
                ty: v.ty(),
                causality: v.causality.xml_name().to_string(),
                variability: v.variability.xml_name().to_string(),
                start: v.start_text(),
                min: v.min(),
                max: v.max(),
            })
            .collect();
        Ok(ModelDescription {
            model_identifier,
            guid: md.guid.clone(),
            variables,
        })
    }

    /// `modelDescription/<id>.xml` of the workspace.
    pub fn load(w: Which) -> ModelDescription {
        let path = workspace_root()
            .join("modelDescription")
            .join(format!("{}.xml", w.id()));
        let md = ModelDescription::read(&path);
        assert_eq!(md.model_identifier, w.id());
        md
    }

    /// Read and parse the modelDescription.xml at `path`, panicking with the path.
    pub fn read(path: &Path) -> ModelDescription {
        let xml = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        ModelDescription::parse(&xml)
            .unwrap_or_else(|e| panic!("cannot parse {}: {e}", path.display()))
    }

    /// The variable called `name`.
    pub fn var(&self, name: &str) -> &Var {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable '{name}'", self.model_identifier))
    }

    /// The value reference of `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// Variables of a causality.
    pub fn with_causality<'a>(&'a self, causality: &'a str) -> impl Iterator<Item = &'a Var> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }

    /// One past the largest value reference.
    pub fn vr_end(&self) -> u32 {
        self.variables.iter().map(|v| v.vr + 1).max().unwrap_or(0)
    }
}

/// A loaded FMU binary with its model description.
pub struct Fmu {
    /// Which of the two kinds (plant or controller) it is.
    pub which: Which,
    /// Every export.
    pub lib: Fmi2Library,
    /// Its modelDescription.xml.
    pub md: ModelDescription,
    guid: CString,
    /// The `file://` URI of its `resources/` (an unpacked archive), passed at every
    /// instantiation that does not name other resources.
    resources: Option<String>,
    /// The folder the archive was unpacked into; declared after `lib` so that the
    /// library is unloaded before the folder is removed.
    _unpacked: Option<Unpacked>,
}

impl Fmu {
    /// Load the packaged binary; panics with a hint when it is missing.
    pub fn load(w: Which) -> Fmu {
        let path = so_path(w);
        if !path.exists() {
            panic!("{} is missing: {HINT}", path.display());
        }
        let lib = Fmi2Library::load(&path).unwrap_or_else(|e| panic!("{e} ({HINT})"));
        Fmu::new(w, lib, ModelDescription::load(w), None)
    }

    /// Unpack the FMU archive `fmu` (of kind `w`) into a folder of its own and load it:
    /// its modelDescription.xml, `binaries/linux64/<modelIdentifier>.so` and the URI of
    /// its `resources/`, passed at instantiation.
    pub fn from_archive(w: Which, fmu: &Path) -> Fmu {
        let unpacked = Unpacked::of(fmu);
        let md = ModelDescription::read(&unpacked.dir.join("modelDescription.xml"));
        let so = unpacked
            .dir
            .join("binaries/linux64")
            .join(format!("{}.so", md.model_identifier));
        let lib = Fmi2Library::load(&so).unwrap_or_else(|e| panic!("{}: {e}", so.display()));
        Fmu::new(w, lib, md, Some(unpacked))
    }

    /// The loaded FMU; with `unpacked`, its resources are passed at instantiation.
    fn new(
        which: Which,
        lib: Fmi2Library,
        md: ModelDescription,
        unpacked: Option<Unpacked>,
    ) -> Fmu {
        let guid = CString::new(md.guid.clone()).expect("GUID without NUL");
        Fmu {
            which,
            lib,
            md,
            guid,
            resources: unpacked.as_ref().map(Unpacked::resources_uri),
            _unpacked: unpacked,
        }
    }

    /// The modelIdentifier.
    pub fn id(&self) -> &str {
        &self.md.model_identifier
    }

    /// Whether it is a shipped binary (loaded without resources).
    pub fn is_shipped(&self) -> bool {
        self.resources.is_none()
    }

    /// The URI of its own resources (`None` for a shipped binary).
    pub fn resources(&self) -> Option<&str> {
        self.resources.as_deref()
    }

    /// The folder of its own resources (`None` for a shipped binary).
    pub fn resources_dir(&self) -> Option<PathBuf> {
        self._unpacked.as_ref().map(|u| u.dir.join("resources"))
    }

    /// `fmi2Instantiate` with NULL resources even for an FMU that has its own.
    pub fn instantiate_without_resources(&self, name: &str) -> Option<Instance<'_>> {
        self.instantiate_raw(name, None, false)
    }

    /// The number of channels `prefix1`, `prefix2`, … in its table (`y`: the outputs of
    /// a plant, the measurement inputs of a controller; `u`: the plant's inputs).
    pub fn channels(&self, prefix: &str) -> usize {
        (1..)
            .take_while(|k| {
                self.md
                    .variables
                    .iter()
                    .any(|v| v.name == format!("{prefix}{k}"))
            })
            .count()
    }

    /// The GUID as a C string.
    pub fn guid(&self) -> &CStr {
        &self.guid
    }

    /// `fmi2Instantiate` (co-simulation, logging off) with a fresh recorder; `None` if it
    /// returned NULL. `resources` `None`: the FMU's own ([`Fmu::resources`]).
    pub fn instantiate(&self, name: &str, resources: Option<&str>) -> Option<Instance<'_>> {
        self.instantiate_with(name, resources, false)
    }

    /// As [`Fmu::instantiate`] with `loggingOn`.
    pub fn instantiate_with(
        &self,
        name: &str,
        resources: Option<&str>,
        logging_on: bool,
    ) -> Option<Instance<'_>> {
        self.instantiate_raw(name, resources.or(self.resources()), logging_on)
    }

    /// `fmi2Instantiate` with exactly these resources (`None`: NULL).
    fn instantiate_raw(
        &self,
        name: &str,
        resources: Option<&str>,
        logging_on: bool,
    ) -> Option<Instance<'_>> {
        let rec = Recorder::new();
        let cb = rec.callbacks();
        let name_c = CString::new(name).expect("name without NUL");
        let res_c = resources.map(|r| CString::new(r).expect("URI without NUL"));
        // SAFETY: valid strings and callbacks for the duration of the call; the recorder
        // outlives the instance (both live in the returned `Instance`, freed in Drop
        // before the recorder).
        let c = unsafe {
            (self.lib.fmi2Instantiate)(
                name_c.as_ptr(),
                FMI2_CO_SIMULATION,
                self.guid.as_ptr(),
                res_c.as_ref().map_or(ptr::null(), |r| r.as_ptr()),
                &cb,
                FMI2_FALSE,
                i32::from(logging_on),
            )
        };
        (!c.is_null()).then_some(Instance {
            fmu: self,
            c,
            rec,
            freed: false,
        })
    }

    /// Instantiate or panic with the log.
    pub fn new_instance(&self, name: &str) -> Instance<'_> {
        self.instantiate(name, None)
            .unwrap_or_else(|| panic!("fmi2Instantiate of {} returned NULL", self.id()))
    }
}

/// Bits of a float sequence, for bit-for-bit comparisons (NaN-safe).
pub fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

/// Signals of one closed-loop sample of the arm: plant y1, y2 and controller u1, u2,
/// mu1, mu2 ([`loop_signals`] of a 2×2 pair).
pub const LOOP_SIGNALS: usize = 6;

/// Signals of one closed-loop sample of a plant with p outputs and m inputs: plant
/// y1…yp, controller u1…um, mu1…mum.
pub fn loop_signals(plant: &Fmu) -> usize {
    plant.channels("y") + 2 * plant.channels("u")
}

/// The value references of `prefix1…prefixN`.
fn vrs(md: &ModelDescription, prefix: &str, n: usize) -> Vec<u32> {
    (1..=n).map(|k| md.vr(&format!("{prefix}{k}"))).collect()
}

/// Run the plant and the controller in a Jacobi loop for `n` steps of `h` from `t0`
/// (both already initialized and at `t0`); returns [`loop_signals`] values per step.
pub fn closed_loop(
    plant: &Instance<'_>,
    ctrl: &Instance<'_>,
    t0: f64,
    n: usize,
    h: f64,
) -> Result<Vec<f64>, String> {
    let (p, m) = (plant.fmu.channels("y"), plant.fmu.channels("u"));
    let pm = &plant.fmu.md;
    let cm = &ctrl.fmu.md;
    let py = vrs(pm, "y", p);
    let pu = vrs(pm, "u", m);
    let cy = vrs(cm, "y", p);
    let mut cout = vrs(cm, "u", m);
    cout.extend(vrs(cm, "mu", m));
    let mut out = Vec::with_capacity(n * (p + 2 * m));
    for k in 0..n {
        let t = t0 + k as f64 * h;
        let (s1, y) = plant.get_real(&py);
        let (s2, u) = ctrl.get_real(&cout);
        if s1 != OK || s2 != OK {
            return Err(format!(
                "get at step {k}: {s1:?} {s2:?}\n{}\n{}",
                plant.dump(),
                ctrl.dump()
            ));
        }
        out.extend_from_slice(&y);
        out.extend_from_slice(&u);
        let s1 = ctrl.set_real(&cy, &y);
        let s2 = plant.set_real(&pu, &u[..m]);
        if s1 != OK || s2 != OK {
            return Err(format!("set at step {k}: {s1:?} {s2:?}"));
        }
        let s1 = plant.step(t, h);
        let s2 = ctrl.step(t, h);
        if s1 != OK || s2 != OK {
            return Err(format!(
                "step {k} at t = {t}: plant {s1:?}, controller {s2:?}\n{}\n{}",
                plant.dump(),
                ctrl.dump()
            ));
        }
    }
    Ok(out)
}

/// `file://` URI of a local directory (percent-encoded).
pub fn file_uri(dir: &Path) -> String {
    let mut s = String::from("file://");
    for b in dir.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            let _ = write!(s, "%{b:02X}");
        }
    }
    s
}

/// An FMU archive unpacked into a temporary directory (removed on drop).
pub struct Unpacked {
    /// The directory holding `modelDescription.xml`, `binaries/`, `resources/`.
    pub dir: PathBuf,
}

impl Unpacked {
    /// Unpack `target/fmu/<id>.fmu`.
    pub fn new(w: Which) -> Unpacked {
        Unpacked::of(&fmu_path(w))
    }

    /// Unpack the archive `path` into a fresh temporary folder.
    pub fn of(path: &Path) -> Unpacked {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let file = std::fs::File::open(path)
            .unwrap_or_else(|e| panic!("cannot open {}: {e} ({HINT})", path.display()));
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        let dir = std::env::temp_dir().join(format!(
            "prc-fmu-conformance {stem}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let mut zip = zip::ZipArchive::new(file)
            .unwrap_or_else(|e| panic!("{} is not a zip archive: {e}", path.display()));
        zip.extract(&dir)
            .unwrap_or_else(|e| panic!("cannot unpack {}: {e}", path.display()));
        Unpacked { dir }
    }

    /// The `file://` URI of its `resources/` directory.
    pub fn resources_uri(&self) -> String {
        file_uri(&self.dir.join("resources"))
    }
}

impl Drop for Unpacked {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A small deterministic generator (SplitMix64) for test data.
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
