//! The non-binary files of an FMU archive, written from the model's [`ModelInfo`], and
//! the check that committed copies of them are up to date. Nothing here knows a
//! repository: every path, and whether to rewrite, is the caller's.

use std::fs;
use std::path::Path;

use crate::Model;

/// Write `modelDescription.xml`, `documentation/index.html` and `resources/*` of model
/// `M` into `dir` (created if needed).
pub fn write_fmu_files<M: Model>(dir: &Path) -> std::io::Result<()> {
    let info = M::info();
    info.validate()
        .map_err(|e| std::io::Error::other(format!("invalid variable table: {e}")))?;
    fs::create_dir_all(dir.join("documentation"))?;
    fs::write(
        dir.join("modelDescription.xml"),
        crate::xml::model_description(info),
    )?;
    fs::write(
        dir.join("documentation").join("index.html"),
        crate::html::documentation(info),
    )?;
    if !info.resources.is_empty() {
        fs::create_dir_all(dir.join("resources"))?;
        for (name, bytes) in info.resources {
            fs::write(dir.join("resources").join(name), bytes)?;
        }
    }
    Ok(())
}

/// The whole `main` of an FMU crate's file-writer binary: writes the files of `M` (see
/// [`write_fmu_files`]) into the directory given as the first argument, exits 1 with a
/// message on failure. A binary of the FMU crate itself, so the files come from the very
/// table compiled into the FMU. A second argument names a resources folder: the table is
/// then the one [`Model::prepare`] chooses from it, as `fmi2Instantiate` will.
pub fn main<M: Model>() {
    let mut args = std::env::args_os();
    let program = args
        .next()
        .and_then(|p| {
            Path::new(&p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| format!("{}-fmu-files", M::info().model_identifier));
    let (Some(dir), resources, None) = (args.next(), args.next(), args.next()) else {
        eprintln!(
            "usage: {program} DIR [RESOURCES]\nwrites the non-binary files of the FMU (the table chosen from RESOURCES, if given) into DIR"
        );
        std::process::exit(2);
    };
    if let Some(res) = resources
        && let Err(e) = M::prepare(&crate::Resources::Dir(res.into()))
    {
        eprintln!("{program}: {e}");
        std::process::exit(1);
    }
    if let Err(e) = write_fmu_files::<M>(Path::new(&dir)) {
        eprintln!("{program}: {e}");
        std::process::exit(1);
    }
}

/// Where the committed copies of generated files are, for [`check_committed_files`].
#[derive(Clone, Copy, Debug)]
pub struct CommittedFiles<'a> {
    /// The committed copy of the model's `modelDescription.xml`.
    pub model_description: &'a Path,
    /// A Markdown file holding the variable table between the markers of
    /// [`crate::markdown::check_table`], if any.
    pub markdown: Option<&'a Path>,
    /// Rewrite the files from the table instead of checking them.
    pub bless: bool,
    /// How to regenerate them, quoted in the error when a file differs.
    pub regenerate: &'a str,
}

/// Check the committed copies of the generated files against the variable table of `M`
/// (or, with `bless`, rewrite them). Each FMU crate runs this in a unit test.
pub fn check_committed_files<M: Model>(files: &CommittedFiles<'_>) -> Result<(), String> {
    let info = M::info();
    let path = files.model_description;
    let generated = crate::xml::model_description(info);
    if files.bless {
        fs::write(path, &generated).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let committed = fs::read_to_string(path).unwrap_or_default();
    if committed != generated {
        return Err(format!(
            "{} differs from the variable table; regenerate with {}",
            path.display(),
            files.regenerate
        ));
    }
    match files.markdown {
        Some(md) => crate::markdown::check_table(info, md, files.bless, files.regenerate),
        None => Ok(()),
    }
}
