//! `prc-fmu generate --model PLANT.toml --name NAME [--reference PERIOD.csv] [--out DIR]`:
//! the predictive repetitive controller and the plant for the user's own model, as
//! `DIR/NAMEController.fmu`, `DIR/NAMEPlant.fmu` and the closed loop `DIR/NAME.ssp`.
//!
//! Both FMUs are the shipped binaries under the new modelIdentifier, with the model file
//! (and the reference), and `generated.toml` naming them, in `resources/`; each crate's
//! own file writer builds the modelDescription from those resources with the very table
//! function the binary runs at `fmi2Instantiate` ([`fmu_gen`]). The model is checked
//! here first, so a malformed file is refused before anything is built, with the entry
//! named.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fmu_gen::manifest::{self, Manifest};
use fmu_gen::reference::PeriodReference;
use prc::model::TfModel;

use crate::package::{self, FMUS, Packaging};
use crate::ssp::{self, ClosedLoop};

/// The options of `prc-fmu generate`.
#[derive(clap::Args, Clone, Debug)]
pub struct GenerateArgs {
    /// The plant model: the format of models/arm.toml (p×m transfer functions) or a
    /// state-space block [ss] with a, b, c.
    #[arg(long)]
    pub model: PathBuf,
    /// The name: writes NAMEController.fmu, NAMEPlant.fmu and NAME.ssp (a C identifier).
    #[arg(long)]
    pub name: String,
    /// One period of the reference: CSV `time,<one column per output>`, rows at
    /// t = 0, Ts, 2Ts, … (Ts and the period of the controller follow from it).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "target/fmu")]
    pub out: PathBuf,
}

/// What `generate` checked and is about to write.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The model, read and checked.
    pub model: TfModel,
    /// The model file's name in the FMUs' resources.
    pub model_file: String,
    /// Its text, copied verbatim.
    pub model_text: String,
    /// The reference (file name in resources, text, parsed), if given.
    pub reference: Option<(String, String, PeriodReference)>,
    /// The loop (names, dimensions, stop time).
    pub closed_loop: ClosedLoop,
    /// Why the controller cannot be designed with its default parameters, if so (the
    /// FMUs are still written: other parameters may work; `generate` warns).
    pub design_warning: Option<String>,
}

/// The design the generated controller makes at initialization with its defaults (Ts and
/// period from the reference), tried here so that a model it cannot control is reported
/// at generation, not first at a user's fmi2ExitInitializationMode.
fn try_design(model: &TfModel, reference: Option<&PeriodReference>) -> Option<String> {
    use prc::controller::{Controller, ControllerConfig, Reference};
    let mut config = ControllerConfig::default();
    let p = model.n_outputs();
    let result = match reference {
        Some(r) => {
            config.ts = r.ts;
            config.period = r.period();
            let known = |k: u64, out: &mut [f64]| r.at(k, out);
            Controller::design_for_plant(model, &config, Reference::Known(&known))
        }
        None => Controller::design_for_plant(model, &config, Reference::Initial(&vec![0.0; p])),
    };
    result.err().map(|e| e.to_string())
}

/// A name FMI accepts as a modelIdentifier prefix: a C identifier.
fn check_name(name: &str) -> Result<()> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        bail!(
            "--name '{name}': must be a C identifier (letters, digits and _, not starting with a digit): it becomes the modelIdentifier prefix and the binary's name"
        );
    }
    Ok(())
}

fn file_name(path: &Path, what: &str) -> Result<String> {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty() && n != manifest::FILE)
        .with_context(|| format!("{what} {}: not a file name", path.display()))
}

/// Reads and checks everything `generate` needs, without building or writing.
pub fn plan(args: &GenerateArgs) -> Result<Plan> {
    check_name(&args.name)?;
    let model_text = fs::read_to_string(&args.model)
        .with_context(|| format!("cannot read the model {}", args.model.display()))?;
    let model = TfModel::from_toml_str(&model_text)
        .with_context(|| format!("model {}", args.model.display()))?;
    let (p, m) = (model.n_outputs(), model.n_inputs());
    if p > m {
        bail!(
            "model {}: {p} outputs but only {m} inputs: a tall plant is refused, since {m} inputs cannot make {p} outputs follow independent references",
            args.model.display()
        );
    }
    prc::realization::ccf16(&model).with_context(|| format!("model {}", args.model.display()))?;
    let model_file = file_name(&args.model, "--model")?;
    let reference = match &args.reference {
        None => None,
        Some(path) => {
            let text = fs::read_to_string(path)
                .with_context(|| format!("cannot read the reference {}", path.display()))?;
            let r = PeriodReference::parse(&text, &model.outputs)
                .map_err(|e| anyhow::anyhow!("reference {}: {e}", path.display()))?;
            let name = file_name(path, "--reference")?;
            if name == model_file {
                bail!("--reference and --model have the same file name {name}");
            }
            Some((name, text, r))
        }
    };
    let stop_time = reference
        .as_ref()
        .map_or(60.0, |(_, _, r)| 3.0 * r.period());
    let closed_loop = ClosedLoop {
        name: args.name.clone(),
        description: format!(
            "{} in closed loop with the predictive repetitive controller (generated by prc-fmu from {model_file})",
            if model.name.is_empty() {
                "The plant"
            } else {
                &model.name
            }
        ),
        plant: format!("{}Plant", args.name),
        controller: format!("{}Controller", args.name),
        p,
        m,
        stop_time,
    };
    let design_warning = try_design(&model, reference.as_ref().map(|(_, _, r)| r));
    Ok(Plan {
        model,
        model_file,
        model_text,
        reference,
        closed_loop,
        design_warning,
    })
}

/// The resources of one of the two FMUs: the model, the reference (the controller's own
/// reference; the plant's default start) and the manifest naming them.
fn resources(plan: &Plan, identifier: &str) -> Vec<(String, Vec<u8>)> {
    let reference = plan.reference.as_ref();
    let manifest = Manifest {
        model_identifier: identifier.to_string(),
        model_name: identifier.to_string(),
        model_file: plan.model_file.clone(),
        reference: reference.map(|(name, ..)| name.clone()),
    };
    let mut files = vec![
        (manifest::FILE.to_string(), manifest.to_toml().into_bytes()),
        (
            plan.model_file.clone(),
            plan.model_text.clone().into_bytes(),
        ),
    ];
    if let Some((name, text, _)) = reference {
        files.push((name.clone(), text.clone().into_bytes()));
    }
    files
}

/// Builds the FMU crates and writes the two FMUs and the SSP into `root/args.out`.
pub fn generate(root: &Path, args: &GenerateArgs) -> Result<Vec<PathBuf>> {
    let plan = plan(args)?;
    if let Some(why) = &plan.design_warning {
        eprintln!(
            "warning: with its default parameters the controller cannot be designed for {}: {why}; the FMUs are written, set other parameters before initialization",
            args.model.display()
        );
    }
    let out = root.join(&args.out);
    let lp = &plan.closed_loop;
    let shipped_dir = package::target_dir(root).join("fmu");
    let same = |a: &Path, b: &Path| match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    };
    if same(&out, &shipped_dir)
        && let Some(f) = FMUS
            .iter()
            .find(|f| f.model_identifier == lp.plant || f.model_identifier == lp.controller)
    {
        bail!(
            "--name {}: {}.fmu would replace the shipped FMU in {}; choose another --name or an --out folder",
            args.name,
            f.model_identifier,
            out.display()
        );
    }
    let release = package::build(FMUS, root)?;
    fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    for (krate, identifier) in [(&FMUS[0], &lp.plant), (&FMUS[1], &lp.controller)] {
        let files = resources(&plan, identifier);
        written.push(package::package_as(
            &Packaging {
                krate,
                model_identifier: identifier,
                resources: &files,
            },
            &release,
            &out,
        )?);
    }
    written.push(ssp::write_loop(lp, &out, None)?);
    fs::remove_dir_all(out.join(".stage")).ok();
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(model: &Path, name: &str) -> GenerateArgs {
        GenerateArgs {
            model: model.to_path_buf(),
            name: name.into(),
            reference: None,
            out: "unused".into(),
        }
    }

    fn root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    #[test]
    fn arm_period_file_is_the_builtin_trajectory_to_the_bit() {
        // models/arm_period.csv is the reference for `generate --model models/arm.toml`;
        // PRC_FMU_BLESS=1 rewrites it from prc::trajectory.
        let path = root().join("models/arm_period.csv");
        let (ts, period) = (0.05, 20.0);
        if std::env::var_os("PRC_FMU_BLESS").is_some() {
            let mut text = String::from("time,y1,y2\n");
            for k in 0..400u64 {
                let r = prc::trajectory::pick_and_place(k, ts, period);
                text.push_str(&format!("{:?},{:?},{:?}\n", k as f64 * ts, r[0], r[1]));
            }
            fs::write(&path, text).unwrap();
        }
        let names = ["y1".to_string(), "y2".to_string()];
        let r = PeriodReference::from_file(&path, &names).unwrap();
        assert_eq!((r.ts, r.samples()), (ts, 400));
        let mut x = [0.0; 2];
        for k in 0..800u64 {
            r.at(k, &mut x);
            assert_eq!(x, prc::trajectory::pick_and_place(k, ts, period), "k = {k}");
        }
    }

    #[test]
    fn a_model_the_controller_cannot_design_for_is_reported() {
        // A pure integrator has no DC gain: the at-rest start u* = G(1)^-1 r(0) fails.
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("integrator.toml");
        fs::write(
            &model,
            "inputs = [\"u\"]\noutputs = [\"y\"]\n[G11]\nnum = [1]\nden = [1, 0]\n",
        )
        .unwrap();
        let why = plan(&args(&model, "Int")).unwrap().design_warning.unwrap();
        assert!(why.contains("DC gain"), "{why}");
    }

    #[test]
    fn tall_plants_names_and_malformed_models_are_refused_before_building() {
        let dir = tempfile::tempdir().unwrap();
        let tall = dir.path().join("tall.toml");
        fs::write(
            &tall,
            "inputs = [\"u\"]\noutputs = [\"y1\", \"y2\"]\n[G11]\nnum = [1]\nden = [1, 1]\n[G21]\nnum = [1]\nden = [1, 2]\n",
        )
        .unwrap();
        let e = plan(&args(&tall, "Tall")).unwrap_err().to_string();
        assert!(
            e.contains("2 outputs but only 1 inputs") && e.contains("tall"),
            "{e}"
        );
        let arm = root().join("models/arm.toml");
        let e = plan(&args(&arm, "9lives")).unwrap_err().to_string();
        assert!(e.contains("C identifier"), "{e}");
        let bad = dir.path().join("bad.toml");
        fs::write(
            &bad,
            "inputs = [\"u\"]\noutputs = [\"y\"]\n[G11]\nnum = [1, \"x\"]\nden = [1, 1]\n",
        )
        .unwrap();
        let e = format!("{:#}", plan(&args(&bad, "Bad")).unwrap_err());
        assert!(e.contains("G11.num[1]: not a number"), "{e}");
        // Into the packaging folder, a name that makes a shipped identifier is refused
        // (before anything is built).
        let mut a = args(&arm, "Prc");
        a.out = package::target_dir(&root()).join("fmu");
        let e = generate(&root(), &a).unwrap_err().to_string();
        assert!(
            e.contains("PrcController.fmu would replace the shipped FMU"),
            "{e}"
        );
        let mut a = args(&arm, "Arm");
        a.reference = Some(root().join("models/arm_period.csv"));
        let p = plan(&a).unwrap();
        assert_eq!(p.design_warning, None);
        assert_eq!((p.closed_loop.p, p.closed_loop.m), (2, 2));
        assert_eq!(p.closed_loop.stop_time, 60.0);
        assert_eq!(p.closed_loop.controller, "ArmController");
    }
}
