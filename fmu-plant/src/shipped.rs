//! The shipped ArmPlant table as a static: what the shipped FMU serves, with no heap
//! behind it, so loading and unloading the library leaves nothing behind. `table(2, 2,
//! Words::Arm)` builds exactly this table (a unit test checks it); generated plants use
//! the builder.

use fmi2_slave::{ModelInfo, Start, Unit, Variability, Variable};
use prc::plant::NO_SATURATION;

use crate::Y_START;
use crate::vr::*;

pub(crate) static VARIABLES: [Variable; 16] = [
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

pub(crate) static INFO: ModelInfo = crate::plant_info(
    "ArmPlant",
    "ArmPlant",
    "Identified two-joint robot arm (paper eq. 23): 2x2 transfer-function model in the ccf16 realization, exact zero-order-hold integration for any step, input gains, exact input dead time, actuator saturation, frequency scaling of all poles and zeros, seeded measurement noise",
    &UNITS,
    &VARIABLES,
);
