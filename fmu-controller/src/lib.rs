//! PrcController: the observer-based predictive repetitive controller of the paper as an
//! FMI 2.0 co-simulation FMU (docs/interface.md §3–§5, §7). The control law is
//! `prc::controller::Controller`; this crate holds the variable table, the reference
//! source, the design-model loading and the sampling semantics of `fmi2DoStep`.

use std::sync::Arc;
use std::time::Instant;

use fmi2_slave::{
    Context, DefaultExperiment, InstantiateContext, Model, ModelInfo, Resources, Start, StepError,
    Unit, Values, Variability, Variable,
};
use prc::constraints::QpStatus;
use prc::controller::{Controller, ControllerConfig, ControllerState, DesignError, Reference};
use prc::model::TfModel;
use prc::params::{PARAMS, ParamSet, Value, id};
use prc::trajectory::pick_and_place;
use serde::{Deserialize, Serialize};

/// Value references (stable; new variables are appended).
pub mod vr {
    /// Input y1.
    pub const Y1: u32 = 0;
    /// Input y2.
    pub const Y2: u32 = 1;
    /// Input r1_ext.
    pub const R1_EXT: u32 = 2;
    /// Input r2_ext.
    pub const R2_EXT: u32 = 3;
    /// Output u1.
    pub const U1: u32 = 4;
    /// Output u2.
    pub const U2: u32 = 5;
    /// Output r1.
    pub const R1: u32 = 6;
    /// Output r2.
    pub const R2: u32 = 7;
    /// Output mu1.
    pub const MU1: u32 = 8;
    /// Output mu2.
    pub const MU2: u32 = 9;
    /// Output qp_status.
    pub const QP_STATUS: u32 = 10;
    /// Parameter Ts.
    pub const TS: u32 = 11;
    /// Parameter Np.
    pub const NP: u32 = 12;
    /// Parameter Nc.
    pub const NC: u32 = 13;
    /// Parameter rc.
    pub const RC: u32 = 14;
    /// Parameter rob.
    pub const ROB: u32 = 15;
    /// Parameter period.
    pub const PERIOD: u32 = 16;
    /// Parameter harmonics.
    pub const HARMONICS: u32 = 17;
    /// Parameter internal_model.
    pub const INTERNAL_MODEL: u32 = 18;
    /// Parameter reference_source.
    pub const REFERENCE_SOURCE: u32 = 19;
    /// Parameter start_at_rest.
    pub const START_AT_REST: u32 = 20;
    /// Parameter u1_min.
    pub const U1_MIN: u32 = 21;
    /// Parameter u1_max.
    pub const U1_MAX: u32 = 22;
    /// Parameter u2_min.
    pub const U2_MIN: u32 = 23;
    /// Parameter u2_max.
    pub const U2_MAX: u32 = 24;
    /// Parameter du1_max.
    pub const DU1_MAX: u32 = 25;
    /// Parameter du2_max.
    pub const DU2_MAX: u32 = 26;
    /// Parameter y1_min.
    pub const Y1_MIN: u32 = 27;
    /// Parameter y1_max.
    pub const Y1_MAX: u32 = 28;
    /// Parameter y2_min.
    pub const Y2_MIN: u32 = 29;
    /// Parameter y2_max.
    pub const Y2_MAX: u32 = 30;
    /// Parameter constrain_all_moves.
    pub const CONSTRAIN_ALL_MOVES: u32 = 31;
    /// Parameter observer_weighting.
    pub const OBSERVER_WEIGHTING: u32 = 32;
    /// Parameter weight_exponent.
    pub const WEIGHT_EXPONENT: u32 = 33;
    /// Parameter model_file.
    pub const MODEL_FILE: u32 = 34;
    /// Calculated parameter n_states.
    pub const N_STATES: u32 = 35;
    /// Calculated parameter dare_iterations.
    pub const DARE_ITERATIONS: u32 = 36;
    /// Calculated parameter dare_residual.
    pub const DARE_RESIDUAL: u32 = 37;
    /// Parameter laguerre_a.
    pub const LAGUERRE_A: u32 = 38;
    /// Parameter laguerre_n.
    pub const LAGUERRE_N: u32 = 39;
    /// Parameter start_periodic.
    pub const START_PERIODIC: u32 = 40;
    /// Parameter design_delay.
    pub const DESIGN_DELAY: u32 = 41;
    /// Parameter observer.
    pub const OBSERVER: u32 = 42;
}

use vr::*;

/// "No limit" (docs/interface.md §5: defaults mean unconstrained; any |value| ≥ 1e300 or ±inf), and
/// the largest Np, Nc and harmonics K (beyond, fmi2SetInteger refuses, naming the range):
/// see [`prc::params`].
pub use prc::params::{MAX_HARMONICS, MAX_NC, MAX_NP, NO_LIMIT};
/// At most this many samples in one `fmi2DoStep` (h ≤ MAX_SAMPLES_PER_STEP·Ts): a step
/// is computed sample by sample, so an absurd h (1e300 s) would otherwise never return.
pub const MAX_SAMPLES_PER_STEP: f64 = 100_000.0;
/// The design model shipped in `resources/` and used by default.
pub const DEFAULT_MODEL_FILE: &str = "arm.toml";
const ARM_TOML: &[u8] = include_bytes!("../../models/arm.toml");

/// The variable of parameter `i` of [`prc::params::PARAMS`] at value reference `vr`.
const fn param(i: usize, vr: u32) -> Variable {
    let p = &PARAMS[i];
    let v = match p.default {
        Value::Real(x) => Variable::real(p.name, vr).parameter(Start::Real(x)),
        Value::Integer(x) => Variable::integer(p.name, vr).parameter(Start::Integer(x)),
        Value::Boolean(x) => Variable::boolean(p.name, vr).parameter(Start::Boolean(x)),
    };
    let v = v.describe(p.description);
    let v = match p.unit {
        Some(u) => v.unit(u),
        None => v,
    };
    match p.range {
        Some((lo, hi)) => v.range(lo, hi),
        None => v,
    }
}

static VARIABLES: [Variable; 43] = [
    Variable::real("y1", Y1)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("Measured joint angle 1, sampled at every controller sample"),
    Variable::real("y2", Y2)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("Measured joint angle 2, sampled at every controller sample"),
    Variable::real("r1_ext", R1_EXT)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("External reference 1 (used when reference_source = 1)"),
    Variable::real("r2_ext", R2_EXT)
        .input(Start::Real(0.0), Variability::Continuous)
        .unit("deg")
        .describe("External reference 2 (used when reference_source = 1)"),
    Variable::real("u1", U1)
        .output(Variability::Discrete)
        .describe("Control input 1, u = u~ - mu^ (held until the next sample)"),
    Variable::real("u2", U2)
        .output(Variability::Discrete)
        .describe("Control input 2, u = u~ - mu^ (held until the next sample)"),
    Variable::real("r1", R1)
        .output(Variability::Discrete)
        .unit("deg")
        .describe("Reference 1 in use at this communication point"),
    Variable::real("r2", R2)
        .output(Variability::Discrete)
        .unit("deg")
        .describe("Reference 2 in use at this communication point"),
    Variable::real("mu1", MU1)
        .output(Variability::Discrete)
        .describe("Estimated periodic input disturbance 1, mu^ = Cd xi^"),
    Variable::real("mu2", MU2)
        .output(Variability::Discrete)
        .describe("Estimated periodic input disturbance 2, mu^ = Cd xi^"),
    Variable::integer("qp_status", QP_STATUS)
        .output(Variability::Discrete)
        .describe(
            "0 unconstrained optimum, 1 QP solved, 2 fallback after QP failure, 3 QP solved with an output limit relaxed",
        ),
    param(id::TS, TS),
    param(id::NP, NP),
    param(id::NC, NC),
    param(id::RC, RC),
    param(id::ROB, ROB),
    param(id::PERIOD, PERIOD),
    param(id::HARMONICS, HARMONICS),
    param(id::INTERNAL_MODEL, INTERNAL_MODEL),
    Variable::integer("reference_source", REFERENCE_SOURCE)
        .parameter(Start::Integer(0))
        .range(0.0, 1.0)
        .describe("0 built-in pick-and-place trajectory, 1 external inputs r1_ext, r2_ext"),
    param(id::START_AT_REST, START_AT_REST),
    param(id::U1_MIN, U1_MIN),
    param(id::U1_MAX, U1_MAX),
    param(id::U2_MIN, U2_MIN),
    param(id::U2_MAX, U2_MAX),
    param(id::DU1_MAX, DU1_MAX),
    param(id::DU2_MAX, DU2_MAX),
    param(id::Y1_MIN, Y1_MIN),
    param(id::Y1_MAX, Y1_MAX),
    param(id::Y2_MIN, Y2_MIN),
    param(id::Y2_MAX, Y2_MAX),
    param(id::CONSTRAIN_ALL_MOVES, CONSTRAIN_ALL_MOVES),
    param(id::OBSERVER_WEIGHTING, OBSERVER_WEIGHTING),
    param(id::WEIGHT_EXPONENT, WEIGHT_EXPONENT),
    Variable::string("model_file", MODEL_FILE)
        .parameter(Start::String(DEFAULT_MODEL_FILE))
        .describe("Design model: a 2x2 transfer-function TOML file in the FMU's resources/"),
    Variable::integer("n_states", N_STATES)
        .calculated_parameter()
        .describe("Dimension of the augmented observer state z = [xm; xi]"),
    Variable::integer("dare_iterations", DARE_ITERATIONS)
        .calculated_parameter()
        .describe("Iterations of the doubling Riccati solver for Kob"),
    Variable::real("dare_residual", DARE_RESIDUAL)
        .calculated_parameter()
        .describe("Relative residual of the observer Riccati solution"),
    param(id::LAGUERRE_A, LAGUERRE_A),
    param(id::LAGUERRE_N, LAGUERRE_N),
    param(id::START_PERIODIC, START_PERIODIC),
    param(id::DESIGN_DELAY, DESIGN_DELAY),
    param(id::OBSERVER, OBSERVER),
];

static UNITS: [Unit; 2] = [Unit::DEGREE, Unit::SECOND];

static INFO: ModelInfo = ModelInfo {
    model_name: "PredictiveRepetitiveController",
    model_identifier: "PrcController",
    description: "Observer-based predictive repetitive controller: a disturbance observer with an internal model of the periodic reference, an MPC on the plant model, u = u~ - mu^, optional input/rate/output constraints solved as a QP",
    version: env!("CARGO_PKG_VERSION"),
    can_handle_variable_step: false,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 60.0,
        step_size: 0.05,
    },
    units: &UNITS,
    variables: &VARIABLES,
    documentation_html: include_str!("documentation.html"),
    resources: &[(DEFAULT_MODEL_FILE, ARM_TOML)],
};

/// Where the reference comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ReferenceSource {
    Builtin,
    External,
}

/// Everything the design depends on; an unchanged key skips a re-design.
#[derive(Clone, Debug, PartialEq)]
struct DesignKey {
    config: ControllerConfig,
    model_file: String,
    r0: [f64; 2],
}

/// The designed controller and the sampling state around it.
#[derive(Clone)]
struct Running {
    key: DesignKey,
    ctrl: Controller,
    source: ReferenceSource,
    /// The reference used at the current sample (built-in: r(k); external: r_ext held).
    r: [f64; 2],
    /// Np·2 buffer of future references for output limits with the built-in trajectory.
    preview: Vec<f64>,
    output_limits: bool,
    /// The previous move was a fallback (log once per run of fallbacks).
    in_fallback: bool,
}

/// The PrcController FMU model.
#[derive(Clone)]
pub struct PrcController {
    resources: Arc<Resources>,
    running: Option<Running>,
}

/// The configuration from the parameter values, through the table of [`prc::params`]
/// (each parameter's value reference found by its name in the variable table).
fn config_from(v: &Values) -> Result<ControllerConfig, String> {
    let mut set = ParamSet::default();
    for (i, p) in PARAMS.iter().enumerate() {
        let vr = VARIABLES
            .iter()
            .find(|var| var.name == p.name)
            .expect("every parameter of prc::params is a variable")
            .vr;
        let value = match p.default {
            Value::Real(_) => Value::Real(v.r(vr)),
            Value::Integer(_) => Value::Integer(v.i(vr)),
            Value::Boolean(_) => Value::Boolean(v.b(vr)),
        };
        set.set(i, value).map_err(|e| e.to_string())?;
    }
    set.to_config().map_err(|e| e.to_string())
}

impl PrcController {
    fn load_model(&self, file: &str) -> Result<TfModel, String> {
        match &*self.resources {
            Resources::Dir(dir) => {
                // A plain name inside resources/: the user's string never reaches the
                // file system as a path of its own (no '..', no absolute path, no link
                // leading out).
                let path = fmi2_slave::resource::resource_file(dir, file)
                    .map_err(|e| format!("model_file: {e}"))?;
                TfModel::from_file(&path).map_err(|e| format!("model_file = '{file}': {e}"))
            }
            Resources::None if file == DEFAULT_MODEL_FILE => Ok(TfModel::arm()),
            Resources::None => Err(format!(
                "model_file = '{file}' needs the FMU's resources, but fmuResourceLocation was NULL"
            )),
            Resources::Invalid(e) => Err(format!("cannot read model_file = '{file}': {e}")),
        }
    }

    fn design(&self, key: &DesignKey, source: ReferenceSource) -> Result<Running, String> {
        let tf = self.load_model(&key.model_file)?;
        if tf.n_inputs() != 2 || tf.n_outputs() != 2 {
            return Err(format!(
                "model_file = '{}' has {} inputs and {} outputs; PrcController needs a 2x2 model",
                key.model_file,
                tf.n_inputs(),
                tf.n_outputs()
            ));
        }
        // Parameter errors first (named after the FMU variable), then the model work.
        let ctrl = match source {
            ReferenceSource::Builtin => {
                let (ts, period) = (key.config.ts, key.config.period);
                let reference =
                    |k, r: &mut [f64]| r.copy_from_slice(&pick_and_place(k, ts, period));
                Controller::design_for(&tf, &key.config, Reference::Known(&reference))
            }
            ReferenceSource::External => {
                Controller::design_for(&tf, &key.config, Reference::Initial(&key.r0))
            }
        }
        .map_err(|e| match e {
            DesignError::Model(e) => format!("design model '{}': {e}", key.model_file),
            e => e.to_string(),
        })?;
        let mut ctrl = ctrl;
        let output_limits = ctrl.constraints().is_some_and(|c| c.has_output_limits());
        let mut running = Running {
            key: key.clone(),
            ctrl: ctrl.clone(),
            source,
            r: key.r0,
            preview: vec![0.0; key.config.np * 2],
            output_limits,
            in_fallback: false,
        };
        if output_limits && source == ReferenceSource::Builtin {
            // u(0) with the true future reference r(1..Np) rather than r(0) held.
            running.fill_preview(0);
            ctrl.recompute_move_with_preview(&running.preview)
                .map_err(|e| e.to_string())?;
            running.ctrl = ctrl;
        }
        Ok(running)
    }
}

impl Running {
    fn reference(&self, k: u64) -> [f64; 2] {
        let c = &self.key.config;
        pick_and_place(k, c.ts, c.period)
    }

    /// r(k+1), …, r(k+Np) into the preview buffer.
    fn fill_preview(&mut self, k: u64) {
        let (ts, period, np) = (
            self.key.config.ts,
            self.key.config.period,
            self.key.config.np,
        );
        for i in 0..np {
            let r = pick_and_place(k + 1 + i as u64, ts, period);
            self.preview[2 * i] = r[0];
            self.preview[2 * i + 1] = r[1];
        }
    }

    fn write_outputs(&self, v: &mut Values) {
        let u = self.ctrl.u();
        let mu = self.ctrl.mu();
        v.set_r(U1, u[0]);
        v.set_r(U2, u[1]);
        v.set_r(MU1, mu[0]);
        v.set_r(MU2, mu[1]);
        v.set_r(R1, self.r[0]);
        v.set_r(R2, self.r[1]);
        v.set_i(QP_STATUS, self.ctrl.qp_status().code());
    }
}

/// The controller's part of a serialized FMU state: the run-time state only; the design
/// is re-derived from the restored parameters (or reused when they are unchanged).
#[derive(Serialize, Deserialize)]
pub struct SavedRun {
    ctrl: ControllerState,
    /// The reference used at the current sample.
    r: [f64; 2],
    in_fallback: bool,
    /// The design's r(0) (the external reference at initialization).
    r0: [f64; 2],
}

impl Model for PrcController {
    /// 2: the payload is the postcard encoding of `Option<SavedRun>`.
    const STATE_VERSION: u32 = 2;
    /// `None` before the first initialization.
    type State = Option<SavedRun>;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn new(ctx: &InstantiateContext<'_>) -> Result<Self, String> {
        Ok(PrcController {
            resources: Arc::new(ctx.resources.clone()),
            running: None,
        })
    }

    fn initialize(&mut self, v: &mut Values, ctx: &Context<'_>) -> Result<(), String> {
        let source = match v.i(REFERENCE_SOURCE) {
            0 => ReferenceSource::Builtin,
            _ => ReferenceSource::External,
        };
        let config = config_from(v)?;
        if config.start_periodic && source == ReferenceSource::External {
            return Err(
                "invalid parameter `start_periodic` = true: must be false with reference_source = 1 (external reference): the periodic start is computed for the built-in reference over one period".into(),
            );
        }
        let r0 = match source {
            ReferenceSource::Builtin => {
                config.validate().map_err(|e| e.to_string())?;
                pick_and_place(0, config.ts, config.period)
            }
            ReferenceSource::External => [v.r(R1_EXT), v.r(R2_EXT)],
        };
        let key = DesignKey {
            config,
            model_file: v.s(MODEL_FILE).to_string(),
            r0,
        };
        let reuse = self
            .running
            .as_ref()
            .is_some_and(|r| r.key == key && r.source == source && r.ctrl.sample() == 0);
        if !reuse {
            let started = Instant::now();
            let running = self.design(&key, source)?;
            let c = &running.ctrl;
            ctx.logger.event(|| {
                format!(
                    "PrcController designed in {:.1} ms: {} augmented states ({} plant + {} internal model), DARE {} iterations, residual {:.1e}, u(0) = ({}, {})",
                    started.elapsed().as_secs_f64() * 1e3,
                    c.ao().nrows(),
                    c.dims().0,
                    c.ao().nrows() - c.dims().0,
                    c.dare_iterations(),
                    c.dare_residual(),
                    c.u()[0],
                    c.u()[1]
                )
            });
            if let Some(p) = running.ctrl.periodic_start() {
                ctx.logger.event(|| {
                    format!(
                        "PrcController periodic start: spectral radius of Am - Bm*K {:.4}, reciprocal condition of I - Phi_N {:.1e} (observer error) / {:.1e} (plant), one-period residual {:.1e}, nominal periodic error RMS ({:.4}, {:.4}) deg, max ({:.4}, {:.4}) deg",
                        p.spectral_radius,
                        p.rcond_observer,
                        p.rcond_plant,
                        p.residual,
                        p.rms_error[0],
                        p.rms_error[1],
                        p.max_error[0],
                        p.max_error[1]
                    )
                });
            }
            self.running = Some(running);
        }
        let running = self.running.as_ref().expect("designed above");
        running.write_outputs(v);
        v.set_i(N_STATES, running.ctrl.ao().nrows() as i32);
        v.set_i(DARE_ITERATIONS, running.ctrl.dare_iterations() as i32);
        v.set_r(DARE_RESIDUAL, running.ctrl.dare_residual());
        Ok(())
    }

    fn do_step(
        &mut self,
        v: &mut Values,
        ctx: &Context<'_>,
        t: f64,
        h: f64,
    ) -> Result<(), StepError> {
        let Some(run) = self.running.as_mut() else {
            return Err(StepError::Failed(
                "the controller was not initialized".into(),
            ));
        };
        let ts = run.key.config.ts;
        let ratio = h / ts;
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
            return Err(StepError::Rejected(format!(
                "communicationStepSize = {h} is not a whole multiple of Ts = {ts}: the controller samples every Ts, so steps must be n*Ts (n >= 1)"
            )));
        }
        if n > MAX_SAMPLES_PER_STEP {
            return Err(StepError::Rejected(format!(
                "communicationStepSize = {h} is {n:e} samples of Ts = {ts}; one fmi2DoStep computes at most {MAX_SAMPLES_PER_STEP:e} samples, split the step"
            )));
        }
        let y = [v.r(Y1), v.r(Y2)];
        let r_ext = [v.r(R1_EXT), v.r(R2_EXT)];
        let k0 = run.ctrl.sample();
        for _ in 0..n as u64 {
            let k = run.ctrl.sample();
            let r = match run.source {
                ReferenceSource::Builtin => run.r,
                ReferenceSource::External => r_ext,
            };
            let result = if run.output_limits && run.source == ReferenceSource::Builtin {
                // The new move u(k+1) looks at r(k+2), …, r(k+1+Np).
                run.fill_preview(k + 1);
                run.ctrl.step_with_preview(&y, &r, &run.preview)
            } else {
                run.ctrl.step(&y, &r)
            }
            .map_err(|e| StepError::Rejected(e.to_string()))?;
            let fallback = result.qp_status == QpStatus::Fallback;
            if fallback && !run.in_fallback {
                ctx.logger.warning(&format!(
                    "QP failed or infeasible at sample {} (t = {}): applying the saturated unconstrained move (qp_status = 2); further consecutive fallbacks are not logged",
                    k + 1,
                    t + (k + 1 - k0) as f64 * ts
                ));
            }
            run.in_fallback = fallback;
            run.r = match run.source {
                ReferenceSource::Builtin => run.reference(k + 1),
                ReferenceSource::External => r_ext,
            };
        }
        run.write_outputs(v);
        Ok(())
    }

    fn save_state(&self) -> Option<SavedRun> {
        self.running.as_ref().map(|run| SavedRun {
            ctrl: run.ctrl.state(),
            r: run.r,
            in_fallback: run.in_fallback,
            r0: run.key.r0,
        })
    }

    fn restore_state(
        &mut self,
        saved: Option<SavedRun>,
        v: &Values,
        _ctx: &Context<'_>,
    ) -> Result<(), String> {
        let Some(saved) = saved else {
            self.running = None;
            return Ok(());
        };
        let source = if v.i(REFERENCE_SOURCE) == 0 {
            ReferenceSource::Builtin
        } else {
            ReferenceSource::External
        };
        let key = DesignKey {
            config: config_from(v)?,
            model_file: v.s(MODEL_FILE).to_string(),
            r0: saved.r0,
        };
        // Reuse the design when the saved parameters are the current ones, else redo it.
        let mut running = match &self.running {
            Some(run) if run.key == key && run.source == source => run.clone(),
            _ => self.design(&key, source)?,
        };
        running
            .ctrl
            .restore(&saved.ctrl)
            .map_err(|e| e.to_string())?;
        running.r = saved.r;
        running.in_fallback = saved.in_fallback;
        self.running = Some(running);
        Ok(())
    }
}

fmi2_slave::export_fmi2_cs!(PrcController);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variable_table_is_valid() {
        INFO.validate().unwrap();
    }

    #[test]
    fn committed_model_description_and_readme_table_match_this_table() {
        let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        fmi2_slave::files::check_committed_files::<PrcController>(
            &fmi2_slave::files::CommittedFiles {
                model_description: &root.join("modelDescription/PrcController.xml"),
                markdown: Some(&root.join("docs").join("fmus.md")),
                bless: std::env::var_os("PRC_FMU_BLESS").is_some(),
                regenerate: "PRC_FMU_BLESS=1 cargo test --release",
            },
        )
        .unwrap();
    }

    #[test]
    fn shipped_model_is_the_arm() {
        assert_eq!(
            TfModel::from_toml_str(std::str::from_utf8(ARM_TOML).unwrap()).unwrap(),
            TfModel::arm()
        );
    }
}
