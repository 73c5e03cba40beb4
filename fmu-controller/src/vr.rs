//! Value references of the shipped 2×2 table (stable; new variables are appended).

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
