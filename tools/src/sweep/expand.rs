//! Expansion of a sweep into runs: the full grid of the axes (first axis outermost, last
//! fastest) crossed with the Monte-Carlo draws (innermost). Run `r` is computed from its
//! index alone, so any subset of runs can be expanded anywhere (other jobs, other hosts).
//!
//! With G grid points and M Monte-Carlo runs, run r is grid point g = r / M and draw
//! m = r mod M (M = 1 without Monte Carlo). Draw m of the parameter named `C.p` is a
//! function of (seed, m, `C.p`) only — a counter-based generator, no state carried from
//! run to run — so it does not depend on the job count, the order of completion, the
//! other parameters or the grid point: every grid point sees the same M draws (common
//! random numbers, so grid points are compared on the same perturbations).
//!
//! The generator (also in docs/sweeps.md, reproducible in a few lines of any language):
//!
//! ```text
//! splitmix64(x) = z ← x + 0x9E3779B97F4A7C15; z ← (z ^ z>>30)·0xBF58476D1CE4E5B9;
//!                 z ← (z ^ z>>27)·0x94D049BB133111EB; z ^ z>>31        (wrapping u64)
//! key(seed, m, name) = splitmix64(splitmix64(splitmix64(seed) ^ fnv1a64(name)) ^ m)
//! u_j = ((splitmix64(key ^ j) >> 11) + 0.5) · 2⁻⁵³        j = 0, 1   (u_j ∈ (0, 1))
//! uniform [a, b]:     a + (b − a)·u_0
//! log_uniform [a, b]: exp(ln a + (ln b − ln a)·u_0)
//! normal [µ, σ]:      µ + σ·√(−2 ln u_0)·cos(2π u_1)
//! ```
//!
//! An Integer parameter takes round(x) of the draw, except `uniform` which draws an
//! integer uniformly in a..=b: a + floor((b − a + 1)·u_0) (a, b rounded first).

use cosim::model::VarType;
use cosim::system::{System, Value};

use super::spec::{Distribution, Param, Sweep};

/// SplitMix64's output function of `x` (Steele, Lea, Flood 2014).
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a (64 bit) of `s`: the parameter's part of the key.
pub fn fnv1a64(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The j-th uniform number in (0, 1) of draw `m` of the parameter `name`.
pub fn uniform01(seed: u64, m: u64, name: &str, j: u64) -> f64 {
    let key = splitmix64(splitmix64(splitmix64(seed) ^ fnv1a64(name)) ^ m);
    ((splitmix64(key ^ j) >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// Draw `m` of parameter `p` from `dist`.
pub fn draw(seed: u64, m: u64, p: &Param, dist: Distribution) -> Value {
    let u0 = uniform01(seed, m, &p.name, 0);
    let x = match dist {
        Distribution::Uniform(a, b) => {
            if matches!(p.ty, VarType::Integer | VarType::Enumeration) {
                let (a, b) = (a.round(), b.round());
                let k = (a + ((b - a + 1.0) * u0).floor()).min(b);
                return Value::Integer(clamp_i32(k));
            }
            a + (b - a) * u0
        }
        Distribution::LogUniform(a, b) => (a.ln() + (b.ln() - a.ln()) * u0).exp(),
        Distribution::Normal(mu, sigma) => {
            let u1 = uniform01(seed, m, &p.name, 1);
            mu + sigma * (-2.0 * u0.ln()).sqrt() * (2.0 * std::f64::consts::PI * u1).cos()
        }
    };
    match p.ty {
        VarType::Integer | VarType::Enumeration => Value::Integer(clamp_i32(x.round())),
        _ => Value::Real(x),
    }
}

fn clamp_i32(x: f64) -> i32 {
    x.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}

impl Sweep {
    /// Number of grid points (1 without axes).
    pub fn grid_points(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Monte-Carlo draws per grid point (1 without Monte Carlo).
    pub fn draws(&self) -> usize {
        self.monte_carlo.as_ref().map_or(1, |m| m.runs)
    }

    /// Number of runs: grid points × draws.
    pub fn n_runs(&self) -> usize {
        self.grid_points() * self.draws()
    }

    /// The swept parameters, in column order: the axes, then the drawn parameters.
    pub fn params(&self) -> Vec<&Param> {
        self.axes
            .iter()
            .map(|a| &a.param)
            .chain(
                self.monte_carlo
                    .iter()
                    .flat_map(|m| m.params.iter().map(|r| &r.param)),
            )
            .collect()
    }

    /// The parameter values of run `run` (< n_runs), in [`Sweep::params`] order.
    pub fn run_values(&self, run: usize) -> Vec<Value> {
        let m = run % self.draws();
        let mut g = run / self.draws();
        let mut grid = vec![Value::Real(0.0); self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            let n = a.values.len();
            grid[i] = a.values[g % n].clone();
            g /= n;
        }
        if let Some(mc) = &self.monte_carlo {
            grid.extend(
                mc.params
                    .iter()
                    .map(|r| draw(mc.seed, m as u64, &r.param, r.dist)),
            );
        }
        grid
    }

    /// The base system with the parameter values of run `run` applied.
    pub fn system_for(&self, run: usize) -> System {
        let mut sys = self.base.clone();
        for (p, v) in self.params().into_iter().zip(self.run_values(run)) {
            let params = &mut sys.components[p.comp].parameters;
            match params.iter_mut().find(|(pos, _)| *pos == p.var) {
                Some(slot) => slot.1 = v,
                None => params.push((p.var, v)),
            }
        }
        sys
    }
}

/// A value as a table cell: Reals in the shortest text that reads back to the same f64
/// (as cosim's CSV), Integers as integers, Booleans 0/1, Strings as text.
pub fn cell(v: &Value) -> String {
    match v {
        Value::Real(x) => ryu::Buffer::new().format(*x).to_owned(),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => u8::from(*b).to_string(),
        Value::String(s) => s.clone(),
    }
}

/// A value as JSON (for `--list-runs`).
pub fn json(v: &Value) -> serde_json::Value {
    match v {
        Value::Real(x) => serde_json::Value::from(*x),
        Value::Integer(i) => serde_json::Value::from(*i),
        Value::Boolean(b) => serde_json::Value::from(*b),
        Value::String(s) => serde_json::Value::from(s.as_str()),
    }
}

/// Parses a run selection `3,4,10-20` (inclusive ranges) against `n` runs, sorted and
/// without duplicates.
pub fn parse_runs(text: &str, n: usize) -> Result<Vec<usize>, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let (Ok(a), Ok(b)) = (a.parse::<usize>(), b.parse::<usize>()) else {
            return Err(format!("\"{part}\" is not a run number or a range a-b"));
        };
        if a > b || b >= n {
            return Err(format!(
                "\"{part}\": runs are 0..{} (the sweep has {n} runs)",
                n.saturating_sub(1)
            ));
        }
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}
