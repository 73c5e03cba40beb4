//! PrcController: the observer-based predictive repetitive controller of the paper as an
//! FMI 2.0 co-simulation FMU (docs/interface.md §3–§5, §7). The control law is
//! `prc::controller::Controller`; this crate holds the variable table ([`table`]), the
//! reference source, the design-model loading and the sampling semantics of `fmi2DoStep`.
//!
//! The same binary is the controller FMU `prc-fmu generate` writes for a user's plant:
//! with a `generated.toml` in its resources ([`fmu_gen::manifest`]) it serves the table
//! of that model's p outputs and m inputs (for the arm with the pick-and-place period,
//! the shipped table) and takes its own reference from the one-period file there.

mod shipped;
mod table;

use std::sync::Arc;
use std::time::Instant;

use fmi2_slave::{
    Context, DefaultExperiment, InstantiateContext, Model, ModelInfo, Resources, StepError, Unit,
    Values,
};
use fmu_gen::manifest::{self, Generated};
use fmu_gen::reference::PeriodReference;
use nalgebra::DMatrix;
use prc::constraints::QpStatus;
use prc::controller::{Controller, ControllerConfig, ControllerState, DesignError, Reference};
use prc::model::TfModel;
use prc::params::{PARAMS, ParamSet, Value, channel_limits};
use prc::trajectory::pick_and_place;
use serde::{Deserialize, Serialize};

use table::{Words, table};

/// Value references of the shipped 2×2 table (stable; new variables are appended).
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

static GENERATED_UNITS: [Unit; 1] = [Unit::SECOND];

const DESCRIPTION: &str = "Observer-based predictive repetitive controller: a disturbance observer with an internal model of the periodic reference, an MPC on the plant model, u = u~ - mu^, optional input/rate/output constraints solved as a QP";

/// The shipped PrcController description: a static ([`shipped`]).
fn arm_info() -> &'static ModelInfo {
    &shipped::INFO
}

/// The description of a controller generated by `prc-fmu generate`.
fn generated_info(g: &Generated) -> Result<&'static ModelInfo, String> {
    let m = &g.model;
    let (p, n) = (m.n_outputs(), m.n_inputs());
    if p > n {
        return Err(format!(
            "resources/{}: {p} outputs but {n} inputs: a tall plant cannot follow {p} independent references",
            g.manifest.model_file
        ));
    }
    let reference = fmu_gen::reference::of(g)?;
    let words = Words::Generated {
        model: m,
        model_file: &g.manifest.model_file,
        reference: g
            .manifest
            .reference
            .as_deref()
            .zip(reference.as_ref())
            .map(|(f, r)| (f, r.ts, r.period())),
    };
    let (ts, period) = reference
        .as_ref()
        .map_or((0.05, 20.0), |r| (r.ts, r.period()));
    // Built once per library and kept for its life (fmu_gen::Chosen), freed at unload.
    Ok(fmu_gen::keep(ModelInfo {
        model_name: fmu_gen::keep_str(g.manifest.model_name.clone()),
        model_identifier: fmu_gen::keep_str(g.manifest.model_identifier.clone()),
        description: fmu_gen::keep_str(format!(
            "{DESCRIPTION}; generated by prc-fmu for {} ({p} outputs, {n} inputs)",
            g.manifest.model_file
        )),
        version: env!("CARGO_PKG_VERSION"),
        can_handle_variable_step: false,
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 3.0 * period,
            step_size: ts,
        },
        units: &GENERATED_UNITS,
        variables: fmu_gen::keep_vec(table(p, n, words)),
        documentation_html: include_str!("documentation.html"),
        resources: &[],
    }))
}

/// The table this library serves (the shipped one unless its resources say otherwise).
static CHOSEN: fmu_gen::Chosen = fmu_gen::Chosen::new();

/// The value references of the channel variables and the parameters, found by name in
/// the table this library serves.
#[derive(Debug)]
struct Layout {
    p: usize,
    m: usize,
    y: Vec<u32>,
    r_ext: Vec<u32>,
    u: Vec<u32>,
    r: Vec<u32>,
    mu: Vec<u32>,
    /// The value reference of each parameter of [`PARAMS`] (`None`: not in this table,
    /// a limit of a channel the model does not have).
    params: Vec<Option<u32>>,
    qp_status: u32,
    reference_source: u32,
    model_file: u32,
    n_states: u32,
    dare_iterations: u32,
    dare_residual: u32,
    constrain_all_moves: u32,
}

impl Layout {
    fn of(info: &ModelInfo, p: usize, m: usize) -> Layout {
        use fmu_gen::table::{channel_vrs, vr_of};
        let t = info.variables;
        let one = |name: &str| vr_of(t, name).expect("a controller variable");
        Layout {
            p,
            m,
            y: channel_vrs(t, "y", "", p),
            r_ext: channel_vrs(t, "r", "_ext", p),
            u: channel_vrs(t, "u", "", m),
            r: channel_vrs(t, "r", "", p),
            mu: channel_vrs(t, "mu", "", m),
            params: PARAMS.iter().map(|q| vr_of(t, q.name)).collect(),
            qp_status: one("qp_status"),
            reference_source: one("reference_source"),
            model_file: one("model_file"),
            n_states: one("n_states"),
            dare_iterations: one("dare_iterations"),
            dare_residual: one("dare_residual"),
            constrain_all_moves: one("constrain_all_moves"),
        }
    }

    /// The configuration from the parameter values, through the table of
    /// [`prc::params`]; the limits per channel of this table.
    fn config(&self, v: &Values) -> Result<ControllerConfig, String> {
        let mut set = ParamSet::default();
        for (i, p) in PARAMS.iter().enumerate() {
            let Some(vr) = self.params[i] else { continue };
            let value = match p.default {
                Value::Real(_) => Value::Real(v.r(vr)),
                Value::Integer(_) => Value::Integer(v.i(vr)),
                Value::Boolean(_) => Value::Boolean(v.b(vr)),
            };
            set.set(i, value).map_err(|e| e.to_string())?;
        }
        let mut config = set.to_config().map_err(|e| e.to_string())?;
        let table = CHOSEN.get(arm_info).variables;
        config.limits = channel_limits(self.p, self.m, v.b(self.constrain_all_moves), |name| {
            let vr = fmu_gen::table::vr_of(table, name).expect("a limit of this table");
            v.r(vr)
        });
        Ok(config)
    }
}

/// The controller's own reference (`reference_source = 0`).
#[derive(Clone, Debug)]
enum Own {
    /// The built-in pick-and-place trajectory of docs/interface.md §6 (the shipped FMU).
    PickAndPlace,
    /// One period from the FMU's resources (a generated FMU).
    Period(Arc<PeriodReference>),
    /// None (a generated FMU without `--reference`).
    None,
}

impl Own {
    fn at(&self, k: u64, ts: f64, period: f64, r: &mut [f64]) {
        match self {
            Own::PickAndPlace => r.copy_from_slice(&pick_and_place(k, ts, period)),
            Own::Period(p) => p.at(k, r),
            Own::None => r.fill(0.0),
        }
    }
}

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
    r0: Vec<f64>,
}

/// The designed controller and the sampling state around it.
#[derive(Clone)]
struct Running {
    key: DesignKey,
    ctrl: Controller,
    /// u = E v for a wide plant (m > p): the controller moves v.
    input_map: Option<DMatrix<f64>>,
    source: ReferenceSource,
    own: Own,
    /// The reference used at the current sample (built-in: r(k); external: r_ext held).
    r: Vec<f64>,
    /// Np·p buffer of future references for output limits with the built-in trajectory.
    preview: Vec<f64>,
    output_limits: bool,
    /// The previous move was a fallback (log once per run of fallbacks).
    in_fallback: bool,
    /// Per-step buffers (no allocation in `do_step`).
    y: Vec<f64>,
    r_ext: Vec<f64>,
}

/// The PrcController FMU model.
#[derive(Clone)]
pub struct PrcController {
    resources: Arc<Resources>,
    layout: Arc<Layout>,
    own: Own,
    /// The model file this FMU was generated for (`None`: the shipped FMU).
    generated_for: Option<String>,
    running: Option<Running>,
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
        let (p, m) = (self.layout.p, self.layout.m);
        if tf.n_inputs() != m || tf.n_outputs() != p {
            let what = match &self.generated_for {
                None => "PrcController needs a 2x2 model".to_string(),
                Some(f) => format!("this FMU was generated for the {p}x{m} model {f}"),
            };
            return Err(format!(
                "model_file = '{}' has {} inputs and {} outputs; {what}",
                key.model_file,
                tf.n_inputs(),
                tf.n_outputs()
            ));
        }
        // Parameter errors first (named after the FMU variable), then the model work.
        let (ts, period) = (key.config.ts, key.config.period);
        let own = self.own.clone();
        let (ctrl, input_map) = match source {
            ReferenceSource::Builtin => {
                let reference = |k, r: &mut [f64]| own.at(k, ts, period, r);
                Controller::design_for_plant(&tf, &key.config, Reference::Known(&reference))
            }
            ReferenceSource::External => {
                Controller::design_for_plant(&tf, &key.config, Reference::Initial(&key.r0))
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
            input_map,
            source,
            own: self.own.clone(),
            r: key.r0.clone(),
            preview: vec![0.0; key.config.np * p],
            output_limits,
            in_fallback: false,
            y: vec![0.0; p],
            r_ext: vec![0.0; p],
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

    fn source(&self, v: &Values) -> Result<ReferenceSource, String> {
        match v.i(self.layout.reference_source) {
            0 if matches!(self.own, Own::None) => Err(
                "invalid parameter `reference_source` = 0: this FMU was generated without --reference, so it has no reference of its own; use 1 (the inputs r<i>_ext)".into(),
            ),
            0 => Ok(ReferenceSource::Builtin),
            _ => Ok(ReferenceSource::External),
        }
    }

    /// The sampling of an own reference file fixes Ts and the period.
    fn check_reference_timing(&self, config: &ControllerConfig) -> Result<(), String> {
        if let Own::Period(r) = &self.own {
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
            if !close(config.ts, r.ts) || !close(config.period, r.period()) {
                return Err(format!(
                    "invalid parameters Ts = {} and period = {}: the reference in resources/ is sampled at Ts = {} with a period of {} s ({} samples); with reference_source = 0 they must be these",
                    config.ts,
                    config.period,
                    r.ts,
                    r.period(),
                    r.samples()
                ));
            }
        }
        Ok(())
    }
}

impl Running {
    fn reference(&self, k: u64, r: &mut [f64]) {
        let c = &self.key.config;
        self.own.at(k, c.ts, c.period, r);
    }

    /// r(k+1), …, r(k+Np) into the preview buffer.
    fn fill_preview(&mut self, k: u64) {
        let c = &self.key.config;
        let p = self.r.len();
        for (i, chunk) in self.preview.chunks_exact_mut(p).enumerate() {
            self.own.at(k + 1 + i as u64, c.ts, c.period, chunk);
        }
    }

    /// Writes `x` (v-sized: p for a wide plant, else m) mapped to the inputs, u = E x.
    fn write_inputs(&self, v: &mut Values, vrs: &[u32], x: &[f64]) {
        match &self.input_map {
            None => {
                for (&r, &xi) in vrs.iter().zip(x) {
                    v.set_r(r, xi);
                }
            }
            Some(e) => {
                for (j, &r) in vrs.iter().enumerate() {
                    let uj: f64 = x.iter().enumerate().map(|(i, &xi)| e[(j, i)] * xi).sum();
                    v.set_r(r, uj);
                }
            }
        }
    }

    fn write_outputs(&self, l: &Layout, v: &mut Values) {
        self.write_inputs(v, &l.u, self.ctrl.u());
        self.write_inputs(v, &l.mu, self.ctrl.mu());
        for (&vr, &r) in l.r.iter().zip(&self.r) {
            v.set_r(vr, r);
        }
        v.set_i(l.qp_status, self.ctrl.qp_status().code());
    }
}

fn join(x: &[f64]) -> String {
    x.iter()
        .map(|v| format!("{v:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The controller's part of a serialized FMU state: the run-time state only; the design
/// is re-derived from the restored parameters (or reused when they are unchanged).
#[derive(Serialize, Deserialize)]
pub struct SavedRun {
    ctrl: ControllerState,
    /// The reference used at the current sample.
    r: Vec<f64>,
    in_fallback: bool,
    /// The design's r(0) (the external reference at initialization).
    r0: Vec<f64>,
}

impl Model for PrcController {
    /// 2: the payload is the postcard encoding of `Option<SavedRun>`; 3: r and r0 of any
    /// length (p outputs).
    const STATE_VERSION: u32 = 3;
    /// `None` before the first initialization.
    type State = Option<SavedRun>;

    fn info() -> &'static ModelInfo {
        CHOSEN.get(arm_info)
    }

    fn prepare(resources: &Resources) -> Result<(), String> {
        match manifest::read(resources)? {
            None => CHOSEN.choose("", || Ok(arm_info())),
            Some(g) => CHOSEN.choose(&g.key, || generated_info(&g)),
        }
    }

    fn new(ctx: &InstantiateContext<'_>) -> Result<Self, String> {
        let (p, m, own, generated_for) = match manifest::read(ctx.resources)? {
            None => (2, 2, Own::PickAndPlace, None),
            Some(g) => {
                let own = match fmu_gen::reference::of(&g)? {
                    Some(r) => Own::Period(Arc::new(r)),
                    None => Own::None,
                };
                let (p, m) = (g.model.n_outputs(), g.model.n_inputs());
                (p, m, own, Some(g.manifest.model_file))
            }
        };
        Ok(PrcController {
            resources: Arc::new(ctx.resources.clone()),
            layout: Arc::new(Layout::of(Self::info(), p, m)),
            own,
            generated_for,
            running: None,
        })
    }

    fn initialize(&mut self, v: &mut Values, ctx: &Context<'_>) -> Result<(), String> {
        let source = self.source(v)?;
        let l = Arc::clone(&self.layout);
        let config = l.config(v)?;
        if config.start_periodic && source == ReferenceSource::External {
            return Err(
                "invalid parameter `start_periodic` = true: must be false with reference_source = 1 (external reference): the periodic start is computed for the built-in reference over one period".into(),
            );
        }
        let r0 = match source {
            ReferenceSource::Builtin => {
                config.validate().map_err(|e| e.to_string())?;
                self.check_reference_timing(&config)?;
                let mut r0 = vec![0.0; l.p];
                self.own.at(0, config.ts, config.period, &mut r0);
                r0
            }
            ReferenceSource::External => l.r_ext.iter().map(|&r| v.r(r)).collect(),
        };
        let key = DesignKey {
            config,
            model_file: v.s(l.model_file).to_string(),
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
            let name = Self::info().model_identifier;
            ctx.logger.event(|| {
                format!(
                    "{name} designed in {:.1} ms: {} augmented states ({} plant + {} internal model), DARE {} iterations, residual {:.1e}, u(0) = ({})",
                    started.elapsed().as_secs_f64() * 1e3,
                    c.ao().nrows(),
                    c.dims().0,
                    c.ao().nrows() - c.dims().0,
                    c.dare_iterations(),
                    c.dare_residual(),
                    c.u().iter().map(f64::to_string).collect::<Vec<_>>().join(", ")
                )
            });
            if let Some(p) = running.ctrl.periodic_start() {
                ctx.logger.event(|| {
                    format!(
                        "{name} periodic start: spectral radius of Am - Bm*K {:.4}, reciprocal condition of I - Phi_N {:.1e} (observer error) / {:.1e} (plant), one-period residual {:.1e}, nominal periodic error RMS ({}), max ({})",
                        p.spectral_radius,
                        p.rcond_observer,
                        p.rcond_plant,
                        p.residual,
                        join(&p.rms_error),
                        join(&p.max_error)
                    )
                });
            }
            self.running = Some(running);
        }
        let running = self.running.as_ref().expect("designed above");
        running.write_outputs(&l, v);
        v.set_i(l.n_states, running.ctrl.ao().nrows() as i32);
        v.set_i(l.dare_iterations, running.ctrl.dare_iterations() as i32);
        v.set_r(l.dare_residual, running.ctrl.dare_residual());
        Ok(())
    }

    fn do_step(
        &mut self,
        v: &mut Values,
        ctx: &Context<'_>,
        t: f64,
        h: f64,
    ) -> Result<(), StepError> {
        let l = &*self.layout;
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
        for (x, &r) in run.y.iter_mut().zip(&l.y) {
            *x = v.r(r);
        }
        for (x, &r) in run.r_ext.iter_mut().zip(&l.r_ext) {
            *x = v.r(r);
        }
        let k0 = run.ctrl.sample();
        for _ in 0..n as u64 {
            let k = run.ctrl.sample();
            if run.source == ReferenceSource::External {
                run.r.copy_from_slice(&run.r_ext);
            }
            let result = if run.output_limits && run.source == ReferenceSource::Builtin {
                // The new move u(k+1) looks at r(k+2), …, r(k+1+Np).
                run.fill_preview(k + 1);
                run.ctrl.step_with_preview(&run.y, &run.r, &run.preview)
            } else {
                run.ctrl.step(&run.y, &run.r)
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
            match run.source {
                ReferenceSource::Builtin => {
                    let mut r = std::mem::take(&mut run.r);
                    run.reference(k + 1, &mut r);
                    run.r = r;
                }
                ReferenceSource::External => run.r.copy_from_slice(&run.r_ext),
            }
        }
        run.write_outputs(l, v);
        Ok(())
    }

    fn save_state(&self) -> Option<SavedRun> {
        self.running.as_ref().map(|run| SavedRun {
            ctrl: run.ctrl.state(),
            r: run.r.clone(),
            in_fallback: run.in_fallback,
            r0: run.key.r0.clone(),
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
        let source = self.source(v)?;
        let p = self.layout.p;
        if saved.r.len() != p || saved.r0.len() != p {
            return Err(format!(
                "the saved reference has {} entries, this controller has {p} outputs",
                saved.r.len()
            ));
        }
        let key = DesignKey {
            config: self.layout.config(v)?,
            model_file: v.s(self.layout.model_file).to_string(),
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
    use super::vr::*;
    use super::*;

    #[test]
    fn variable_table_is_valid() {
        PrcController::info().validate().unwrap();
    }

    #[test]
    fn the_table_builder_gives_the_shipped_table_for_the_arm() {
        assert_eq!(table(2, 2, Words::Arm), shipped::VARIABLES);
    }

    #[test]
    fn shipped_value_references_are_the_table_positions() {
        let t = PrcController::info().variables;
        fmu_gen::table::assert_positions(
            t,
            &[
                ("y2", Y2),
                ("r2_ext", R2_EXT),
                ("mu2", MU2),
                ("qp_status", QP_STATUS),
                ("reference_source", REFERENCE_SOURCE),
                ("u2_max", U2_MAX),
                ("du2_max", DU2_MAX),
                ("y2_max", Y2_MAX),
                ("model_file", MODEL_FILE),
                ("observer", OBSERVER),
            ],
        );
        assert_eq!(t.len(), 43);
    }

    #[test]
    fn generated_tables_follow_the_model_dimensions() {
        let model = fmu_gen::table::example_model;
        let words = |m: &'static TfModel| Words::Generated {
            model: m,
            model_file: "plant.toml",
            reference: Some(("reference.csv", 0.01, 2.0)),
        };
        let siso: &'static TfModel = Box::leak(Box::new(model(1, 1)));
        let t = table(1, 1, words(siso));
        // 43 - (y2, r2_ext, u2, r2, mu2, u2_min, u2_max, du2_max, y2_min, y2_max).
        assert_eq!(t.len(), 33);
        let by = |t: &[fmi2_slave::Variable], n: &str| {
            *t.iter()
                .find(|v| v.name == n)
                .unwrap_or_else(|| panic!("{n}"))
        };
        assert_eq!(by(&t, "Ts").start, fmi2_slave::Start::Real(0.01));
        assert_eq!(by(&t, "period").start, fmi2_slave::Start::Real(2.0));
        assert!(by(&t, "y1").description.contains("(out1)"));
        let wide: &'static TfModel = Box::leak(Box::new(model(2, 3)));
        let t = table(2, 3, words(wide));
        let tail: Vec<&str> = t[43..].iter().map(|v| v.name).collect();
        assert_eq!(tail, ["u3", "mu3", "u3_min", "u3_max", "du3_max"]);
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
