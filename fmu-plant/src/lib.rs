//! ArmPlant: the identified two-joint robot arm of the paper (eq. 23) as an FMI 2.0
//! co-simulation FMU (docs/interface.md §4, §5). The physics is `prc::plant::Plant`; this crate holds
//! only the variable table and the glue between FMI values and the plant.

use std::sync::Arc;

use fmi2_slave::{
    Context, DefaultExperiment, InstantiateContext, Model, ModelInfo, Start, StepError, Unit,
    Values, Variability, Variable,
};
use prc::model::TfModel;
use prc::plant::{NO_SATURATION, Plant, PlantParams, PlantState};
use prc::realization::{BlockStateSpace, ccf16};

/// Value references (stable; new variables are appended).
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

use vr::*;

const Y_START: [f64; 2] = [-40.019487185716294, 95.07413519068092];

static VARIABLES: [Variable; 16] = [
    Variable::real("u1", U1)
        .input(Start::Real(0.0), Variability::Continuous)
        .describe("Drive command of joint 1 (dimensionless), held over each step"),
    Variable::real("u2", U2)
        .input(Start::Real(0.0), Variability::Continuous)
        .describe("Drive command of joint 2 (dimensionless), held over each step"),
    Variable::real("d1", D1)
        .input(Start::Real(0.0), Variability::Continuous)
        .describe("Input disturbance added at plant input 1 (not delayed)"),
    Variable::real("d2", D2)
        .input(Start::Real(0.0), Variability::Continuous)
        .describe("Input disturbance added at plant input 2 (not delayed)"),
    Variable::real("y1", Y1)
        .output(Variability::Continuous)
        .unit("deg")
        .describe("Measured angle of joint 1 (with noise if noise_std > 0)"),
    Variable::real("y2", Y2)
        .output(Variability::Continuous)
        .unit("deg")
        .describe("Measured angle of joint 2 (with noise if noise_std > 0)"),
    Variable::real("y1_start", Y1_START)
        .parameter(Start::Real(Y_START[0]))
        .unit("deg")
        .describe("Joint 1 angle the plant starts at rest at (default: pick posture)"),
    Variable::real("y2_start", Y2_START)
        .parameter(Start::Real(Y_START[1]))
        .unit("deg")
        .describe("Joint 2 angle the plant starts at rest at (default: pick posture)"),
    Variable::real("gain1", GAIN1)
        .parameter(Start::Real(1.0))
        .describe("Input gain mismatch of joint 1: v1 = gain1*u1(t - dead_time) + d1"),
    Variable::real("gain2", GAIN2)
        .parameter(Start::Real(1.0))
        .describe("Input gain mismatch of joint 2: v2 = gain2*u2(t - dead_time) + d2"),
    Variable::real("dead_time", DEAD_TIME)
        .parameter(Start::Real(0.0))
        .min(0.0)
        .unit("s")
        .describe("Input dead time, exact for any value"),
    Variable::real("noise_std", NOISE_STD)
        .parameter(Start::Real(0.0))
        .min(0.0)
        .unit("deg")
        .describe("Standard deviation of the Gaussian measurement noise on y1, y2"),
    Variable::integer("noise_seed", NOISE_SEED)
        .parameter(Start::Integer(1))
        .describe("Seed of the noise generator (same seed and steps give the same noise)"),
    Variable::real("freq_scale", FREQ_SCALE)
        .parameter(Start::Real(1.0))
        .describe(
            "Frequency scale alpha > 0 of the model: every G_ij(s) -> G_ij(s/alpha), all poles and zeros times alpha, DC gain kept",
        ),
    Variable::real("u1_sat", U1_SAT)
        .parameter(Start::Real(NO_SATURATION))
        .describe("Actuator saturation of u1 (> 0): clipped to +-u1_sat before gain and dead time (>= 1e300: none)"),
    Variable::real("u2_sat", U2_SAT)
        .parameter(Start::Real(NO_SATURATION))
        .describe("Actuator saturation of u2 (> 0): clipped to +-u2_sat before gain and dead time (>= 1e300: none)"),
];

static UNITS: [Unit; 2] = [Unit::DEGREE, Unit::SECOND];

static INFO: ModelInfo = ModelInfo {
    model_name: "ArmPlant",
    model_identifier: "ArmPlant",
    description: "Identified two-joint robot arm (paper eq. 23): 2x2 transfer-function model in the ccf16 realization, exact zero-order-hold integration for any step, input gains, exact input dead time, actuator saturation, frequency scaling of all poles and zeros, seeded measurement noise",
    version: env!("CARGO_PKG_VERSION"),
    can_handle_variable_step: true,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 60.0,
        step_size: 0.05,
    },
    units: &UNITS,
    variables: &VARIABLES,
    documentation_html: include_str!("documentation.html"),
    resources: &[],
};

/// The arm model of docs/interface.md §2 in the ccf16 realization, built once per instance.
fn arm_model() -> Result<BlockStateSpace, String> {
    ccf16(&TfModel::arm()).map_err(|e| format!("built-in arm model: {e}"))
}

/// The ArmPlant FMU model.
#[derive(Clone)]
pub struct ArmPlant {
    model: Arc<BlockStateSpace>,
    plant: Option<Plant>,
}

impl ArmPlant {
    fn params(v: &Values) -> PlantParams {
        PlantParams {
            y_start: vec![v.r(Y1_START), v.r(Y2_START)],
            gain: vec![v.r(GAIN1), v.r(GAIN2)],
            dead_time: v.r(DEAD_TIME),
            noise_std: v.r(NOISE_STD),
            // Any i32 is a valid seed; the sign bits keep negative seeds distinct.
            noise_seed: i64::from(v.i(NOISE_SEED)) as u64,
            freq_scale: v.r(FREQ_SCALE),
            u_sat: vec![v.r(U1_SAT), v.r(U2_SAT)],
        }
    }

    fn write_outputs(plant: &Plant, v: &mut Values) {
        let y = plant.outputs();
        v.set_r(Y1, y[0]);
        v.set_r(Y2, y[1]);
    }
}

impl Model for ArmPlant {
    /// 2: freq_scale and the saturation levels in the payload; 3: the payload is the
    /// postcard encoding of `Option<PlantState>`.
    const STATE_VERSION: u32 = 3;
    /// `None` before the first initialization.
    type State = Option<PlantState>;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn new(_ctx: &InstantiateContext<'_>) -> Result<Self, String> {
        Ok(ArmPlant {
            model: Arc::new(arm_model()?),
            plant: None,
        })
    }

    fn initialize(&mut self, v: &mut Values, ctx: &Context<'_>) -> Result<(), String> {
        let plant = Plant::new(&self.model, &Self::params(v), &[v.r(D1), v.r(D2)])
            .map_err(|e| e.to_string())?;
        Self::write_outputs(&plant, v);
        ctx.logger.event(|| {
            format!(
                "ArmPlant at rest at y = ({}, {}) deg, {} states, gain = ({}, {}), dead_time = {} s, noise_std = {}, freq_scale = {}, u_sat = ({}, {})",
                plant.outputs()[0],
                plant.outputs()[1],
                plant.n_states(),
                v.r(GAIN1),
                v.r(GAIN2),
                v.r(DEAD_TIME),
                v.r(NOISE_STD),
                plant.freq_scale(),
                plant.u_sat()[0],
                plant.u_sat()[1]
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
        let u = [v.r(U1), v.r(U2)];
        let d = [v.r(D1), v.r(D2)];
        // On error the plant is unchanged, so the step is merely refused.
        plant
            .step(h, &u, &d)
            .map_err(|e| StepError::Rejected(e.to_string()))?;
        Self::write_outputs(plant, v);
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
        let mut plant =
            Plant::new(&self.model, &Self::params(v), &[0.0; 2]).map_err(|e| e.to_string())?;
        plant.restore(&state).map_err(|e| e.to_string())?;
        self.plant = Some(plant);
        Ok(())
    }
}

fmi2_slave::export_fmi2_cs!(ArmPlant);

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
        fmi2_slave::files::check_committed_files::<ArmPlant>(&fmi2_slave::files::CommittedFiles {
            model_description: &root.join("modelDescription/ArmPlant.xml"),
            markdown: Some(&root.join("docs").join("fmus.md")),
            bless: std::env::var_os("PRC_FMU_BLESS").is_some(),
            regenerate: "PRC_FMU_BLESS=1 cargo test --release",
        })
        .unwrap();
    }
}
