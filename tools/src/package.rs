//! `cosim package`: build both FMU crates and write `target/fmu/<modelIdentifier>.fmu`.
//!
//! The non-binary files come from each FMU crate's own `*-fmu-files` binary, so the
//! modelDescription.xml is generated from the very variable table compiled into the
//! shared library. Archives are deterministic (sorted entries, fixed timestamps). The SSP
//! of the closed loop is written after the FMUs (`crate::ssp`).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

/// One FMU of this workspace.
#[derive(Clone, Copy, Debug)]
pub struct FmuCrate {
    /// Cargo package name.
    pub package: &'static str,
    /// Rust library name (the cdylib is `lib<lib>.so`).
    pub lib: &'static str,
    /// modelIdentifier: archive and binary name.
    pub model_identifier: &'static str,
    /// Binary that writes the non-binary files.
    pub files_bin: &'static str,
}

/// The FMUs this workspace builds.
pub const FMUS: &[FmuCrate] = &[
    FmuCrate {
        package: "fmu-plant",
        lib: "armplant",
        model_identifier: "ArmPlant",
        files_bin: "armplant-fmu-files",
    },
    FmuCrate {
        package: "fmu-controller",
        lib: "prccontroller",
        model_identifier: "PrcController",
        files_bin: "prccontroller-fmu-files",
    },
];

/// Test-only FMUs (`cosim package --test-fixtures`): `FaultInjector`, which returns
/// fmi2Error at a chosen time, for the master's error-path tests.
pub const FIXTURES: &[FmuCrate] = &[FmuCrate {
    package: "cosim-fault-fmu",
    lib: "faultinjector",
    model_identifier: "FaultInjector",
    files_bin: "faultinjector-fmu-files",
}];

/// The workspace root: `PRC_FMU_WORKSPACE`, else where this binary was built from.
pub fn workspace_root() -> PathBuf {
    let root = std::env::var_os("PRC_FMU_WORKSPACE")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
    std::fs::canonicalize(&root).unwrap_or(root)
}

/// Cargo's target directory for the workspace.
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}

/// Build the FMU crates (release), package every FMU into `out_dir`, then the closed
/// loop as `out_dir/ArmPrc.ssp` ([`crate::ssp`]).
pub fn package_all(root: &Path, out_dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = package(FMUS, root, out_dir)?;
    files.push(crate::ssp::write_ssp(root, out_dir)?);
    fs::remove_dir_all(out_dir.join(".stage")).ok();
    Ok(files)
}

/// Build the given FMU crates (release) and package them into `out_dir`. The same build
/// makes the isolation worker `target/release/fmi2-worker` (see `fmi2_host::isolated`).
pub fn package(list: &[FmuCrate], root: &Path, out_dir: &Path) -> Result<Vec<PathBuf>> {
    let release = build(list, root)?;
    fs::create_dir_all(out_dir).with_context(|| format!("cannot create {}", out_dir.display()))?;
    let fmus = list
        .iter()
        .map(|f| {
            package_as(
                &Packaging {
                    krate: f,
                    model_identifier: f.model_identifier,
                    resources: &[],
                },
                &release,
                out_dir,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    fs::remove_dir_all(out_dir.join(".stage")).ok();
    Ok(fmus)
}

/// `cargo build --release` of the given FMU crates (and the isolation worker); the
/// folder of the built libraries and binaries.
pub fn build(list: &[FmuCrate], root: &Path) -> Result<PathBuf> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(root)
        .args(["build", "--release", "--lib", "--bins", "-p", "fmi2-host"]);
    for f in list {
        cmd.args(["-p", f.package]);
    }
    let status = cmd
        .status()
        .with_context(|| format!("cannot run {}", cargo.to_string_lossy()))?;
    if !status.success() {
        bail!("building the FMU crates failed ({status})");
    }
    Ok(target_dir(root).join("release"))
}

/// One archive to write from an FMU crate's build: under `model_identifier` (the
/// archive's and the binary's name; FMI 2.0 exports carry no prefix, so a renamed copy
/// of the library is that FMU's binary), with `resources` (name, bytes) put into
/// `resources/` before the crate's file writer runs, which then builds the
/// modelDescription from them (a generated FMU's `generated.toml` and model).
#[derive(Clone, Copy, Debug)]
pub struct Packaging<'a> {
    /// The crate.
    pub krate: &'a FmuCrate,
    /// The modelIdentifier.
    pub model_identifier: &'a str,
    /// Files for `resources/`.
    pub resources: &'a [(String, Vec<u8>)],
}

/// Write `out_dir/<modelIdentifier>.fmu` from the build in `release`.
pub fn package_as(job: &Packaging<'_>, release: &Path, out_dir: &Path) -> Result<PathBuf> {
    let f = job.krate;
    let stage = out_dir.join(".stage").join(job.model_identifier);
    if stage.exists() {
        fs::remove_dir_all(&stage).with_context(|| format!("cannot clear {}", stage.display()))?;
    }
    let bin_dir = stage.join("binaries").join("linux64");
    fs::create_dir_all(&bin_dir)?;
    let mut files = Command::new(release.join(f.files_bin));
    files.arg(&stage);
    if !job.resources.is_empty() {
        let res = stage.join("resources");
        fs::create_dir_all(&res)?;
        for (name, bytes) in job.resources {
            fs::write(res.join(name), bytes)?;
        }
        files.arg(&res);
    }
    let status = files
        .status()
        .with_context(|| format!("cannot run {}", f.files_bin))?;
    if !status.success() {
        bail!("{} failed ({status})", f.files_bin);
    }
    let so = release.join(format!("lib{}.so", f.lib));
    fs::copy(&so, bin_dir.join(format!("{}.so", job.model_identifier)))
        .with_context(|| format!("cannot copy {}", so.display()))?;
    let fmu = out_dir.join(format!("{}.fmu", job.model_identifier));
    zip_dir(&stage, &fmu)?;
    fs::remove_dir_all(&stage).ok();
    Ok(fmu)
}

fn collect(dir: &Path, base: &Path, out: &mut Vec<(String, PathBuf)>) -> Result<()> {
    for entry in fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            collect(&path, base, out)?;
        } else {
            let rel = path
                .strip_prefix(base)?
                .to_string_lossy()
                .replace('\\', "/");
            out.push((rel, path));
        }
    }
    Ok(())
}

/// Zip the contents of `dir` into `archive`, entries sorted, timestamps fixed. The
/// shared libraries under `binaries/` are stored, not deflated: a master unpacks them at
/// every load, and inflating the two FMUs' 3 MB of code took about half of `cosim run`'s
/// load phase (archives 1.3 MB → 3.2 MB); everything else is deflated.
pub fn zip_dir(dir: &Path, archive: &Path) -> Result<()> {
    let mut files = Vec::new();
    collect(dir, dir, &mut files)?;
    files.sort();
    let tmp = archive.with_extension("part");
    let file =
        fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let stored = options.compression_method(zip::CompressionMethod::Stored);
    for (name, path) in &files {
        let binary = name.starts_with("binaries/");
        zip.start_file(name.as_str(), if binary { stored } else { options })?;
        zip.write_all(&fs::read(path)?)?;
    }
    zip.finish()?;
    fs::rename(&tmp, archive)?;
    Ok(())
}
