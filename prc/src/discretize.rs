//! Exact zero-order-hold discretization (SPEC §2, steps 6–7).
