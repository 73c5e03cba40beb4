//! ArmPlant: the identified two-joint robot arm of the paper (eq. 23) as an FMI 2.0
//! co-simulation FMU (docs/interface.md §4, §5). The physics is `prc::plant::Plant`; this crate holds
//! only the variable table and the glue between FMI values and the plant.
//!
//! The same binary is the plant FMU `prc-fmu generate` writes for a user's model: with a
//! `generated.toml` in its resources it reads the model named there at instantiation
//! and serves the table of that model's p outputs and m inputs (`table`; for the arm it is
//! the shipped table).

use std::sync::Arc;

use fmi2_slave::{
    Context, DefaultExperiment, InstantiateContext, Model, ModelInfo, Resources, Start, StepError,
    Unit, Values, Variability, Variable,
};
use fmu_gen::manifest::{self, Generated};
use prc::model::TfModel;
use prc::plant::{NO_SATURATION, Plant, PlantParams, PlantState};
use prc::realization::{BlockStateSpace, ccf16};

/// Value references of the shipped 2×2 table (stable; new variables are appended).
pub mod vr {
    /// Input u1.
    pub const U1: u32 = 0;
    /// Input u2.
    pub const U2: u32 = 1;
    /// Input disturbance d1.
    pub const D1: u32 = 2;
    /// Input disturbance d2.
    pub const D2: u32 = 3;
    /// Output y1.
    pub const Y1: u32 = 4;
    /// Output y2.
    pub const Y2: u32 = 5;
    /// Parameter y1_start.
    pub const Y1_START: u32 = 6;
    /// Parameter y2_start.
    pub const Y2_START: u32 = 7;
    /// Parameter gain1.
    pub const GAIN1: u32 = 8;
    /// Parameter gain2.
    pub const GAIN2: u32 = 9;
    /// Parameter dead_time.
    pub const DEAD_TIME: u32 = 10;
    /// Parameter noise_std.
    pub const NOISE_STD: u32 = 11;
    /// Parameter noise_seed.
    pub const NOISE_SEED: u32 = 12;
    /// Parameter freq_scale.
    pub const FREQ_SCALE: u32 = 13;
    /// Parameter u1_sat.
    pub const U1_SAT: u32 = 14;
    /// Parameter u2_sat.
    pub const U2_SAT: u32 = 15;
}

const Y_START: [f64; 2] = [-40.019487185716294, 95.07413519068092];

/// Whose words the table's descriptions use: the shipped arm's, or a generated plant's
/// (its model's own input and output names).
#[derive(Clone, Copy)]
enum Words<'a> {
    /// The shipped arm: its table is checked against the committed
    /// modelDescription/ArmPlant.xml.
    Arm,
    /// The model and the reference at t = 0 (empty without a reference).
    Generated(&'a TfModel, &'a [f64]),
}

impl Words<'_> {
    fn input(&self, j: usize) -> String {
        match self {
            Words::Arm => {
                format!("Drive command of joint {j} (dimensionless), held over each step")
            }
            Words::Generated(m, _) => {
                format!("Input {j} ({}), held over each step", m.inputs[j - 1])
            }
        }
    }

    fn output(&self, i: usize) -> String {
        match self {
            Words::Arm => format!("Measured angle of joint {i} (with noise if noise_std > 0)"),
            Words::Generated(m, _) => format!(
                "Output {i} ({}), with noise if noise_std > 0",
                m.outputs[i - 1]
            ),
        }
    }

    fn y_start(&self, i: usize) -> (String, f64) {
        match self {
            Words::Arm => (
                format!("Joint {i} angle the plant starts at rest at (default: pick posture)"),
                Y_START[i - 1],
            ),
            Words::Generated(m, r0) => (
                format!(
                    "Output {i} ({}) the plant starts at rest at (default: the reference at t = 0, or 0)",
                    m.outputs[i - 1]
                ),
                r0.get(i - 1).copied().unwrap_or(0.0),
            ),
        }
    }

    fn gain(&self, j: usize) -> String {
        let what = match self {
            Words::Arm => format!("joint {j}"),
            Words::Generated(m, _) => format!("input {j} ({})", m.inputs[j - 1]),
        };
        format!("Input gain mismatch of {what}: v{j} = gain{j}*u{j}(t - dead_time) + d{j}")
    }

    fn unit(&self) -> Option<&'static str> {
        match self {
            Words::Arm => Some("deg"),
            Words::Generated(..) => None,
        }
    }
}

fn with_unit(v: Variable, unit: Option<&'static str>) -> Variable {
    match unit {
        Some(u) => v.unit(u),
        None => v,
    }
}

/// The variable table of a plant with `p` outputs and `m` inputs: for the 2×2 arm
/// exactly the shipped table, channels ≥ 3 above it ([`fmu_gen::table`]).
fn table(p: usize, m: usize, words: Words<'_>) -> Vec<Variable> {
    use fmu_gen::{keep_str, table::Entry};
    let unit = words.unit();
    let real = |name: String| Variable::real(keep_str(name), 0);
    let u = |j: usize| {
        vec![
            real(format!("u{j}"))
                .input(Start::Real(0.0), Variability::Continuous)
                .describe(keep_str(words.input(j))),
        ]
    };
    let d = |j: usize| {
        vec![
            real(format!("d{j}"))
                .input(Start::Real(0.0), Variability::Continuous)
                .describe(keep_str(format!(
                    "Input disturbance added at plant input {j} (not delayed)"
                ))),
        ]
    };
    let y = |i: usize| {
        vec![
            with_unit(real(format!("y{i}")).output(Variability::Continuous), unit)
                .describe(keep_str(words.output(i))),
        ]
    };
    let y_start = |i: usize| {
        let (text, start) = words.y_start(i);
        vec![
            with_unit(
                real(format!("y{i}_start")).parameter(Start::Real(start)),
                unit,
            )
            .describe(keep_str(text)),
        ]
    };
    let gain = |j: usize| {
        vec![
            real(format!("gain{j}"))
                .parameter(Start::Real(1.0))
                .describe(keep_str(words.gain(j))),
        ]
    };
    let sat = |j: usize| {
        vec![real(format!("u{j}_sat"))
            .parameter(Start::Real(NO_SATURATION))
            .describe(keep_str(format!(
                "Actuator saturation of u{j} (> 0): clipped to +-u{j}_sat before gain and dead time (>= 1e300: none)"
            )))]
    };
    let (noise, freq) = match words {
        Words::Arm => (
            "Standard deviation of the Gaussian measurement noise on y1, y2",
            "Frequency scale alpha > 0 of the model: every G_ij(s) -> G_ij(s/alpha), all poles and zeros times alpha, DC gain kept",
        ),
        Words::Generated(..) => (
            "Standard deviation of the Gaussian measurement noise on every output",
            "Frequency scale alpha > 0 of the model: G(s) -> G(s/alpha), all poles and zeros times alpha, DC gain kept",
        ),
    };
    fmu_gen::table::build(&[
        Entry::PerChannel { count: m, make: &u },
        Entry::PerChannel { count: m, make: &d },
        Entry::PerChannel { count: p, make: &y },
        Entry::PerChannel {
            count: p,
            make: &y_start,
        },
        Entry::PerChannel {
            count: m,
            make: &gain,
        },
        Entry::One(
            Variable::real("dead_time", 0)
                .parameter(Start::Real(0.0))
                .min(0.0)
                .unit("s")
                .describe("Input dead time, exact for any value"),
        ),
        Entry::One(
            with_unit(
                Variable::real("noise_std", 0)
                    .parameter(Start::Real(0.0))
                    .min(0.0),
                unit,
            )
            .describe(noise),
        ),
        Entry::One(
            Variable::integer("noise_seed", 0)
                .parameter(Start::Integer(1))
                .describe("Seed of the noise generator (same seed and steps give the same noise)"),
        ),
        Entry::One(
            Variable::real("freq_scale", 0)
                .parameter(Start::Real(1.0))
                .describe(freq),
        ),
        Entry::PerChannel {
            count: m,
            make: &sat,
        },
    ])
}

static GENERATED_UNITS: [Unit; 1] = [Unit::SECOND];

/// A plant description with the experiment and capabilities every plant shares.
const fn plant_info(
    model_name: &'static str,
    model_identifier: &'static str,
    description: &'static str,
    units: &'static [Unit],
    variables: &'static [Variable],
) -> ModelInfo {
    ModelInfo {
        model_name,
        model_identifier,
        description,
        version: env!("CARGO_PKG_VERSION"),
        can_handle_variable_step: true,
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 60.0,
            step_size: 0.05,
        },
        units,
        variables,
        documentation_html: include_str!("documentation.html"),
        resources: &[],
    }
}

static UNITS: [Unit; 2] = [Unit::DEGREE, Unit::SECOND];

/// The shipped ArmPlant description: the builder's table for the 2×2 arm, built once per
/// library (the first [`Model::info`], cached by [`CHOSEN`]) and kept for its life like a
/// generated one (freed at unload).
fn arm_info() -> &'static ModelInfo {
    fmu_gen::keep(plant_info(
        "ArmPlant",
        "ArmPlant",
        "Identified two-joint robot arm (paper eq. 23): 2x2 transfer-function model in the ccf16 realization, exact zero-order-hold integration for any step, input gains, exact input dead time, actuator saturation, frequency scaling of all poles and zeros, seeded measurement noise",
        &UNITS,
        fmu_gen::keep_vec(table(2, 2, Words::Arm)),
    ))
}

/// The description of a plant generated by `prc-fmu generate`; `r0` the reference at
/// t = 0 (the default y_start, so that plant and controller start at rest together).
fn generated_info(g: &Generated, r0: &[f64]) -> &'static ModelInfo {
    let m = &g.model;
    let (p, n) = (m.n_outputs(), m.n_inputs());
    let name = if m.name.is_empty() {
        "unnamed"
    } else {
        &m.name
    };
    // Built once per library and kept for its life (fmu_gen::Chosen), freed at unload.
    fmu_gen::keep(plant_info(
        fmu_gen::keep_str(g.manifest.model_name.clone()),
        fmu_gen::keep_str(g.manifest.model_identifier.clone()),
        fmu_gen::keep_str(format!(
            "Plant generated by prc-fmu from {} ({name}): {p}x{n} model in the ccf16 realization, exact zero-order-hold integration for any step, input gains, exact input dead time, actuator saturation, frequency scaling, seeded measurement noise",
            g.manifest.model_file
        )),
        &GENERATED_UNITS,
        fmu_gen::keep_vec(table(p, n, Words::Generated(m, r0))),
    ))
}

/// The table this library serves (the shipped one unless its resources say otherwise).
static CHOSEN: fmu_gen::Chosen = fmu_gen::Chosen::new();

/// The value references of the channel variables in the table this library serves.
#[derive(Clone, Debug)]
struct Layout {
    u: Vec<u32>,
    d: Vec<u32>,
    y: Vec<u32>,
    y_start: Vec<u32>,
    gain: Vec<u32>,
    sat: Vec<u32>,
    dead_time: u32,
    noise_std: u32,
    noise_seed: u32,
    freq_scale: u32,
}

impl Layout {
    fn of(info: &ModelInfo, p: usize, m: usize) -> Layout {
        use fmu_gen::table::{channel_vrs, vr_of};
        let t = info.variables;
        let one = |name: &str| vr_of(t, name).expect("a plant parameter");
        Layout {
            u: channel_vrs(t, "u", "", m),
            d: channel_vrs(t, "d", "", m),
            y: channel_vrs(t, "y", "", p),
            y_start: channel_vrs(t, "y", "_start", p),
            gain: channel_vrs(t, "gain", "", m),
            sat: channel_vrs(t, "u", "_sat", m),
            dead_time: one("dead_time"),
            noise_std: one("noise_std"),
            noise_seed: one("noise_seed"),
            freq_scale: one("freq_scale"),
        }
    }
}

/// The ArmPlant FMU model (or a generated plant: the model of its resources).
#[derive(Clone)]
pub struct ArmPlant {
    model: Arc<BlockStateSpace>,
    layout: Arc<Layout>,
    plant: Option<Plant>,
    /// Per-step input buffers (no allocation in `do_step`).
    u: Vec<f64>,
    d: Vec<f64>,
}

impl ArmPlant {
    fn params(&self, v: &Values) -> PlantParams {
        let l = &self.layout;
        let read = |vrs: &[u32]| vrs.iter().map(|&r| v.r(r)).collect::<Vec<f64>>();
        PlantParams {
            y_start: read(&l.y_start),
            gain: read(&l.gain),
            dead_time: v.r(l.dead_time),
            noise_std: v.r(l.noise_std),
            // Any i32 is a valid seed; the sign bits keep negative seeds distinct.
            noise_seed: i64::from(v.i(l.noise_seed)) as u64,
            freq_scale: v.r(l.freq_scale),
            u_sat: read(&l.sat),
        }
    }

    fn write_outputs(&self, plant: &Plant, v: &mut Values) {
        for (&r, &y) in self.layout.y.iter().zip(plant.outputs()) {
            v.set_r(r, y);
        }
    }
}

fn join(x: &[f64]) -> String {
    x.iter().map(f64::to_string).collect::<Vec<_>>().join(", ")
}

impl Model for ArmPlant {
    /// 2: freq_scale and the saturation levels in the payload; 3: the payload is the
    /// postcard encoding of `Option<PlantState>`.
    const STATE_VERSION: u32 = 3;
    /// `None` before the first initialization.
    type State = Option<PlantState>;

    fn info() -> &'static ModelInfo {
        CHOSEN.get(arm_info)
    }

    fn prepare(resources: &Resources) -> Result<(), String> {
        match manifest::read(resources)? {
            None => CHOSEN.choose("", || Ok(arm_info())),
            Some(g) => CHOSEN.choose(&g.key, || {
                ccf16(&g.model).map_err(|e| format!("resources/{}: {e}", g.manifest.model_file))?;
                let mut r0 = vec![0.0; g.model.n_outputs()];
                match fmu_gen::reference::of(&g)? {
                    Some(r) => r.at(0, &mut r0),
                    None => r0.clear(),
                }
                Ok(generated_info(&g, &r0))
            }),
        }
    }

    fn new(ctx: &InstantiateContext<'_>) -> Result<Self, String> {
        let model = match manifest::read(ctx.resources)? {
            None => TfModel::arm(),
            Some(g) => g.model,
        };
        let (p, m) = (model.n_outputs(), model.n_inputs());
        let ss = ccf16(&model).map_err(|e| format!("plant model: {e}"))?;
        Ok(ArmPlant {
            model: Arc::new(ss),
            layout: Arc::new(Layout::of(Self::info(), p, m)),
            plant: None,
            u: vec![0.0; m],
            d: vec![0.0; m],
        })
    }

    fn initialize(&mut self, v: &mut Values, ctx: &Context<'_>) -> Result<(), String> {
        let d: Vec<f64> = self.layout.d.iter().map(|&r| v.r(r)).collect();
        let params = self.params(v);
        let plant = Plant::new(&self.model, &params, &d).map_err(|e| e.to_string())?;
        self.write_outputs(&plant, v);
        ctx.logger.event(|| {
            format!(
                "{} at rest at y = ({}), {} states, gain = ({}), dead_time = {} s, noise_std = {}, freq_scale = {}, u_sat = ({})",
                Self::info().model_identifier,
                join(plant.outputs()),
                plant.n_states(),
                join(&params.gain),
                params.dead_time,
                params.noise_std,
                plant.freq_scale(),
                join(plant.u_sat())
            )
        });
        self.plant = Some(plant);
        Ok(())
    }

    fn do_step(
        &mut self,
        v: &mut Values,
        _ctx: &Context<'_>,
        _t: f64,
        h: f64,
    ) -> Result<(), StepError> {
        let Some(plant) = self.plant.as_mut() else {
            return Err(StepError::Failed("the plant was not initialized".into()));
        };
        for (x, &r) in self.u.iter_mut().zip(&self.layout.u) {
            *x = v.r(r);
        }
        for (x, &r) in self.d.iter_mut().zip(&self.layout.d) {
            *x = v.r(r);
        }
        // On error the plant is unchanged, so the step is merely refused.
        plant
            .step(h, &self.u, &self.d)
            .map_err(|e| StepError::Rejected(e.to_string()))?;
        for (&r, &y) in self.layout.y.iter().zip(plant.outputs()) {
            v.set_r(r, y);
        }
        Ok(())
    }

    fn save_state(&self) -> Option<PlantState> {
        self.plant.as_ref().map(Plant::state)
    }

    fn restore_state(
        &mut self,
        state: Option<PlantState>,
        v: &Values,
        _ctx: &Context<'_>,
    ) -> Result<(), String> {
        let Some(state) = state else {
            self.plant = None;
            return Ok(());
        };
        // A plant of this model from the restored parameters, then the saved state on top
        // (restore validates it).
        let zero = vec![0.0; self.layout.d.len()];
        let mut plant =
            Plant::new(&self.model, &self.params(v), &zero).map_err(|e| e.to_string())?;
        plant.restore(&state).map_err(|e| e.to_string())?;
        self.plant = Some(plant);
        Ok(())
    }
}

fmi2_slave::export_fmi2_cs!(ArmPlant);

#[cfg(test)]
mod tests {
    use super::vr::*;
    use super::*;

    #[test]
    fn variable_table_is_valid() {
        ArmPlant::info().validate().unwrap();
    }

    #[test]
    fn shipped_value_references_are_the_table_positions() {
        let t = ArmPlant::info().variables;
        fmu_gen::table::assert_positions(
            t,
            &[
                ("u1", U1),
                ("d2", D2),
                ("y2", Y2),
                ("y2_start", Y2_START),
                ("gain2", GAIN2),
                ("dead_time", DEAD_TIME),
                ("freq_scale", FREQ_SCALE),
                ("u2_sat", U2_SAT),
            ],
        );
        assert_eq!(t.len(), 16);
    }

    #[test]
    fn generated_tables_follow_the_model_dimensions() {
        // A SISO plant drops channel 2; a 3-input plant puts channel 3 above the rest.
        let model = fmu_gen::table::example_model;
        let siso = model(1, 1);
        let names: Vec<&str> = table(1, 1, Words::Generated(&siso, &[]))
            .iter()
            .map(|v| v.name)
            .collect();
        assert_eq!(
            names,
            [
                "u1",
                "d1",
                "y1",
                "y1_start",
                "gain1",
                "dead_time",
                "noise_std",
                "noise_seed",
                "freq_scale",
                "u1_sat"
            ]
        );
        let wide = model(2, 3);
        let t = table(2, 3, Words::Generated(&wide, &[]));
        assert_eq!(t.len(), 16 + 4);
        let tail: Vec<&str> = t[16..].iter().map(|v| v.name).collect();
        assert_eq!(tail, ["u3", "d3", "gain3", "u3_sat"]);
        assert!(t[0].description.contains("(in1)"));
    }

    #[test]
    fn committed_model_description_and_readme_table_match_this_table() {
        let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        fmi2_slave::files::check_committed_files::<ArmPlant>(&fmi2_slave::files::CommittedFiles {
            model_description: &root.join("modelDescription/ArmPlant.xml"),
            markdown: Some(&root.join("docs").join("fmus.md")),
            bless: std::env::var_os("PRC_FMU_BLESS").is_some(),
            regenerate: "PRC_FMU_BLESS=1 cargo test --release",
        })
        .unwrap();
    }
}
