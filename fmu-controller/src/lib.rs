//! PrcController: the observer-based predictive repetitive controller of the paper as an
//! FMI 2.0 co-simulation FMU (SPEC §3–§5, §7). The control law is
//! `prc::controller::Controller`; this crate holds the variable table, the reference
//! source, the design-model loading and the sampling semantics of `fmi2DoStep`.

use std::sync::Arc;
use std::time::Instant;

use fmi2_slave::{
    Context, DefaultExperiment, InstantiateContext, Model, ModelInfo, Resources, Start, StepError,
    Unit, Values, Variability, Variable,
};
use prc::constraints::{Limits, QpStatus};
use prc::controller::{
    Controller, ControllerConfig, ControllerState, MAX_DESIGN_DELAY, basis_from_code,
    form_from_code, weighting_from_code,
};
use prc::discretize::DiscreteModel;
use prc::model::TfModel;
use prc::realization::ccf16;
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
}

use vr::*;

/// "No limit" (SPEC §5: defaults mean unconstrained; any |value| ≥ 1e300 or ±inf).
pub const NO_LIMIT: f64 = 1e300;
/// Largest Np, Nc and harmonics K: the design's memory and time grow with Np·Nc and with
/// (2K+1)³. At Np = 2000, Nc = 100 it takes 0.8 s and 360 MB, at K = 100 (modal) about
/// 2 s, while Np = Nc = 2000 took 27 s and 6 GB, K = 200 18 s, and the former bounds
/// (10000, 100000) would exhaust the host's memory or never finish. A value beyond is
/// refused by fmi2SetInteger, naming the range.
pub const MAX_NP: f64 = 2000.0;
/// See [`MAX_NP`].
pub const MAX_NC: f64 = 100.0;
/// See [`MAX_NP`].
pub const MAX_HARMONICS: f64 = 100.0;
/// At most this many samples in one `fmi2DoStep` (h ≤ MAX_SAMPLES_PER_STEP·Ts): a step
/// is computed sample by sample, so an absurd h (1e300 s) would otherwise never return.
pub const MAX_SAMPLES_PER_STEP: f64 = 100_000.0;
/// The design model shipped in `resources/` and used by default.
pub const DEFAULT_MODEL_FILE: &str = "arm.toml";
const ARM_TOML: &[u8] = include_bytes!("../../models/arm.toml");

const fn limit(
    name: &'static str,
    vr: u32,
    start: f64,
    unit: Option<&'static str>,
    what: &'static str,
) -> Variable {
    let v = Variable::real(name, vr)
        .parameter(Start::Real(start))
        .describe(what);
    match unit {
        Some(u) => v.unit(u),
        None => v,
    }
}

static VARIABLES: [Variable; 42] = [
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
        .describe("0 unconstrained optimum, 1 QP solved, 2 fallback after QP failure"),
    Variable::real("Ts", TS)
        .parameter(Start::Real(0.05))
        .unit("s")
        .describe("Sampling interval (> 0)"),
    Variable::integer("Np", NP)
        .parameter(Start::Integer(20))
        .range(1.0, MAX_NP)
        .describe("Prediction horizon (>= Nc)"),
    Variable::integer("Nc", NC)
        .parameter(Start::Integer(6))
        .range(1.0, MAX_NC)
        .describe("Control horizon (number of future moves, 1..Np)"),
    Variable::real("rc", RC)
        .parameter(Start::Real(0.1))
        .describe("MPC input weight, R = rc*I (> 0)"),
    Variable::real("rob", ROB)
        .parameter(Start::Real(10000.0))
        .describe("Observer measurement weight, Rob = rob*I (> 0)"),
    Variable::real("period", PERIOD)
        .parameter(Start::Real(20.0))
        .unit("s")
        .describe("Period of the reference/disturbance; period/Ts must be a whole number"),
    Variable::integer("harmonics", HARMONICS)
        .parameter(Start::Integer(2))
        .range(1.0, MAX_HARMONICS)
        .describe("Number K of harmonics in the internal model D (2*K+1 < period/Ts)"),
    Variable::integer("internal_model", INTERNAL_MODEL)
        .parameter(Start::Integer(0))
        .range(0.0, 1.0)
        .describe("Internal-model realization: 0 companion (paper eq. 5), 1 modal"),
    Variable::integer("reference_source", REFERENCE_SOURCE)
        .parameter(Start::Integer(0))
        .range(0.0, 1.0)
        .describe("0 built-in pick-and-place trajectory, 1 external inputs r1_ext, r2_ext"),
    Variable::boolean("start_at_rest", START_AT_REST)
        .parameter(Start::Boolean(true))
        .describe("Start the observer at rest at the reference (z^(0) = [0; xi*], u(-1) = u*)"),
    limit(
        "u1_min",
        U1_MIN,
        -NO_LIMIT,
        None,
        "Lower limit of u1 (<= -1e300: none)",
    ),
    limit(
        "u1_max",
        U1_MAX,
        NO_LIMIT,
        None,
        "Upper limit of u1 (>= 1e300: none)",
    ),
    limit(
        "u2_min",
        U2_MIN,
        -NO_LIMIT,
        None,
        "Lower limit of u2 (<= -1e300: none)",
    ),
    limit(
        "u2_max",
        U2_MAX,
        NO_LIMIT,
        None,
        "Upper limit of u2 (>= 1e300: none)",
    ),
    limit(
        "du1_max",
        DU1_MAX,
        NO_LIMIT,
        None,
        "Rate limit |u1(k) - u1(k-1)| (>= 1e300: none)",
    ),
    limit(
        "du2_max",
        DU2_MAX,
        NO_LIMIT,
        None,
        "Rate limit |u2(k) - u2(k-1)| (>= 1e300: none)",
    ),
    limit(
        "y1_min",
        Y1_MIN,
        -NO_LIMIT,
        Some("deg"),
        "Lower limit of predicted y1 over Np (<= -1e300: none)",
    ),
    limit(
        "y1_max",
        Y1_MAX,
        NO_LIMIT,
        Some("deg"),
        "Upper limit of predicted y1 over Np (>= 1e300: none)",
    ),
    limit(
        "y2_min",
        Y2_MIN,
        -NO_LIMIT,
        Some("deg"),
        "Lower limit of predicted y2 over Np (<= -1e300: none)",
    ),
    limit(
        "y2_max",
        Y2_MAX,
        NO_LIMIT,
        Some("deg"),
        "Upper limit of predicted y2 over Np (>= 1e300: none)",
    ),
    Variable::boolean("constrain_all_moves", CONSTRAIN_ALL_MOVES)
        .parameter(Start::Boolean(false))
        .describe("Apply the amplitude limits to all Nc moves (with the predicted disturbance)"),
    Variable::integer("observer_weighting", OBSERVER_WEIGHTING)
        .parameter(Start::Integer(0))
        .range(0.0, 1.0)
        .describe(
            "0 Qob = I (paper), 1 harmonic weighting (robust mode, needs internal_model = 1)",
        ),
    Variable::real("weight_exponent", WEIGHT_EXPONENT)
        .parameter(Start::Real(1.0))
        .describe("Exponent p of the harmonic weighting w_k = 1/k^p"),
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
    Variable::real("laguerre_a", LAGUERRE_A)
        .parameter(Start::Real(0.0))
        .describe(
            "Pole a in [0, 1) of the Laguerre functions of the future moves (with laguerre_n > 0)",
        ),
    Variable::integer("laguerre_n", LAGUERRE_N)
        .parameter(Start::Integer(0))
        .range(0.0, 10000.0)
        .describe(
            "Laguerre functions per input (Wang 2009); 0 = the paper's pulse basis with Nc moves",
        ),
    Variable::boolean("start_periodic", START_PERIODIC)
        .parameter(Start::Boolean(false))
        .describe(
            "Start the observer and u(-1) on the periodic steady state of the design model's loop for the built-in reference (needs reference_source = 0, start_at_rest = true)",
        ),
    Variable::integer("design_delay", DESIGN_DELAY)
        .parameter(Start::Integer(0))
        .range(0.0, MAX_DESIGN_DELAY as f64)
        .describe(
            "Samples d of input delay in the design model (0..100): design for a plant dead time of d*Ts",
        ),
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

fn lim(x: f64) -> f64 {
    if x.abs() >= NO_LIMIT {
        x.signum() * f64::INFINITY
    } else {
        x
    }
}

fn config_from(v: &Values) -> Result<ControllerConfig, String> {
    let int = |vr: u32, name: &str| -> Result<usize, String> {
        usize::try_from(v.i(vr)).map_err(|_| format!("{name} = {} must be >= 0", v.i(vr)))
    };
    let form = form_from_code(v.i(INTERNAL_MODEL)).map_err(|e| e.to_string())?;
    let weighting = weighting_from_code(v.i(OBSERVER_WEIGHTING), v.r(WEIGHT_EXPONENT))
        .map_err(|e| e.to_string())?;
    let basis = basis_from_code(v.i(LAGUERRE_N), v.r(LAGUERRE_A)).map_err(|e| e.to_string())?;
    Ok(ControllerConfig {
        ts: v.r(TS),
        np: int(NP, "Np")?,
        nc: int(NC, "Nc")?,
        rc: v.r(RC),
        rob: v.r(ROB),
        period: v.r(PERIOD),
        harmonics: int(HARMONICS, "harmonics")?,
        form,
        weighting,
        limits: Limits {
            u_min: vec![lim(v.r(U1_MIN)), lim(v.r(U2_MIN))],
            u_max: vec![lim(v.r(U1_MAX)), lim(v.r(U2_MAX))],
            du_max: vec![lim(v.r(DU1_MAX)), lim(v.r(DU2_MAX))],
            y_min: vec![lim(v.r(Y1_MIN)), lim(v.r(Y2_MIN))],
            y_max: vec![lim(v.r(Y1_MAX)), lim(v.r(Y2_MAX))],
            all_moves: v.b(CONSTRAIN_ALL_MOVES),
        },
        basis,
        start_at_rest: v.b(START_AT_REST),
        start_periodic: v.b(START_PERIODIC),
        design_delay: int(DESIGN_DELAY, "design_delay")?,
    })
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
        // Parameter errors first, named after the FMU variable, before any model work.
        key.config.validate().map_err(|e| e.to_string())?;
        let ss = ccf16(&tf).map_err(|e| format!("design model '{}': {e}", key.model_file))?;
        let dm = DiscreteModel::new(&ss, key.config.ts).map_err(|e| e.to_string())?;
        let mut blocks = Vec::with_capacity(dm.blocks.len());
        let mut offset = 0;
        for b in &dm.blocks {
            blocks.push((offset, b.ad.nrows()));
            offset += b.ad.nrows();
        }
        let mut ctrl = match source {
            ReferenceSource::Builtin => {
                let (ts, period) = (key.config.ts, key.config.period);
                Controller::design_with_reference(
                    key.config.clone(),
                    &dm.am,
                    &dm.bm,
                    &dm.cm,
                    Some(&blocks),
                    &|k, r| r.copy_from_slice(&pick_and_place(k, ts, period)),
                )
            }
            ReferenceSource::External => Controller::design_with_blocks(
                key.config.clone(),
                &dm.am,
                &dm.bm,
                &dm.cm,
                Some(&blocks),
                &key.r0,
            ),
        }
        .map_err(|e| e.to_string())?;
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
