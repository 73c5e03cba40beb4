//! A set of parameter values and its maps to and from a [`ControllerConfig`].

use super::*;

/// One value for every parameter of [`PARAMS`] (by index), defaults first.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSet {
    values: [Value; N_PARAMS],
}

impl Default for ParamSet {
    fn default() -> Self {
        Self {
            values: PARAMS.map(|p| p.default),
        }
    }
}

fn type_name(v: Value) -> &'static str {
    match v {
        Value::Real(_) => "a Real",
        Value::Integer(_) => "an Integer",
        Value::Boolean(_) => "a Boolean",
    }
}

impl ParamSet {
    /// The value of parameter `i` (an [`id`]).
    pub fn get(&self, i: usize) -> Value {
        self.values[i]
    }

    /// All values, in the order of [`PARAMS`].
    pub fn values(&self) -> &[Value; N_PARAMS] {
        &self.values
    }

    /// Sets parameter `i` (an [`id`]), checking its type and range.
    pub fn set(&mut self, i: usize, v: Value) -> Result<(), ConfigError> {
        let p = &PARAMS[i];
        if std::mem::discriminant(&v) != std::mem::discriminant(&p.default) {
            return Err(ConfigError::invalid(p.name, v, type_name(p.default)));
        }
        let x = match v {
            Value::Real(x) => x,
            Value::Integer(i) => f64::from(i),
            Value::Boolean(_) => 0.0,
        };
        if let Some((lo, hi)) = p.range
            && !(lo..=hi).contains(&x)
        {
            return Err(ConfigError::invalid(p.name, v, format!("in {lo}..={hi}")));
        }
        self.values[i] = v;
        Ok(())
    }

    /// Parses `text` as the type of parameter `name` and sets it; `Ok(false)` if there is
    /// no such parameter. Integers accept a whole real (`40`, `4e1`), Booleans
    /// `true`/`false`/`1`/`0`.
    pub fn set_str(&mut self, name: &str, text: &str) -> Result<bool, ConfigError> {
        let Some(i) = index(name) else {
            return Ok(false);
        };
        let t = text.trim();
        let bad = |what: &str| ConfigError::invalid(name, format!("{t:?}"), what);
        let v = match PARAMS[i].default {
            Value::Real(_) => Value::Real(t.parse().map_err(|_| bad("a number"))?),
            Value::Integer(_) => {
                let x: f64 = t.parse().map_err(|_| bad("an integer"))?;
                if x.fract() != 0.0 || x.abs() > 1e9 {
                    return Err(bad("an integer"));
                }
                Value::Integer(x as i32)
            }
            Value::Boolean(_) => Value::Boolean(match t {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("true or false")),
            }),
        };
        self.set(i, v)?;
        Ok(true)
    }

    fn r(&self, i: usize) -> f64 {
        match self.values[i] {
            Value::Real(x) => x,
            _ => unreachable!("typed by set"),
        }
    }

    fn i(&self, i: usize) -> i32 {
        match self.values[i] {
            Value::Integer(x) => x,
            _ => unreachable!("typed by set"),
        }
    }

    fn b(&self, i: usize) -> bool {
        match self.values[i] {
            Value::Boolean(x) => x,
            _ => unreachable!("typed by set"),
        }
    }

    fn count(&self, i: usize) -> Result<usize, ConfigError> {
        let v = self.i(i);
        usize::try_from(v).map_err(|_| ConfigError::invalid(PARAMS[i].name, v, ">= 0"))
    }

    /// The configuration (not yet validated: [`ControllerConfig::validate`]); the codes
    /// are decoded with [`form_from_code`], [`weighting_from_code`], [`basis_from_code`]
    /// and [`observer_from_code`], the limits with [`limit_from_param`].
    pub fn to_config(&self) -> Result<ControllerConfig, ConfigError> {
        use super::id::*;
        let lim = |i| limit_from_param(self.r(i));
        Ok(ControllerConfig {
            ts: self.r(TS),
            np: self.count(NP)?,
            nc: self.count(NC)?,
            rc: self.r(RC),
            rob: self.r(ROB),
            period: self.r(PERIOD),
            harmonics: self.count(HARMONICS)?,
            form: form_from_code(self.i(INTERNAL_MODEL))?,
            weighting: weighting_from_code(self.i(OBSERVER_WEIGHTING), self.r(WEIGHT_EXPONENT))?,
            limits: Limits {
                u_min: vec![lim(U1_MIN), lim(U2_MIN)],
                u_max: vec![lim(U1_MAX), lim(U2_MAX)],
                du_max: vec![lim(DU1_MAX), lim(DU2_MAX)],
                y_min: vec![lim(Y1_MIN), lim(Y2_MIN)],
                y_max: vec![lim(Y1_MAX), lim(Y2_MAX)],
                all_moves: self.b(CONSTRAIN_ALL_MOVES),
            },
            basis: basis_from_code(self.i(LAGUERRE_N), self.r(LAGUERRE_A))?,
            start_at_rest: self.b(START_AT_REST),
            start_periodic: self.b(START_PERIODIC),
            design_delay: self.count(DESIGN_DELAY)?,
            observer: observer_from_code(self.i(OBSERVER))?,
        })
    }

    /// The values that give `c` (the inverse of [`ParamSet::to_config`] for a
    /// two-channel configuration; unset limit entries are none, the weight exponent of the
    /// identity weighting and the Laguerre pole of the pulse basis are their defaults).
    pub fn from_config(c: &ControllerConfig) -> Self {
        use super::id::*;
        let mut s = Self::default();
        let v = &mut s.values;
        v[TS] = Value::Real(c.ts);
        let count = |n: usize| Value::Integer(i32::try_from(n).unwrap_or(i32::MAX));
        v[NP] = count(c.np);
        v[NC] = count(c.nc);
        v[RC] = Value::Real(c.rc);
        v[ROB] = Value::Real(c.rob);
        v[PERIOD] = Value::Real(c.period);
        v[HARMONICS] = count(c.harmonics);
        v[INTERNAL_MODEL] = Value::Integer(match c.form {
            InternalModelForm::Companion => 0,
            InternalModelForm::Modal => 1,
        });
        v[START_AT_REST] = Value::Boolean(c.start_at_rest);
        let l = &c.limits;
        let entry = |x: &[f64], j: usize, none: f64| {
            Value::Real(limit_to_param(x.get(j).copied().unwrap_or(none)))
        };
        let inf = f64::INFINITY;
        for j in 0..2 {
            v[U1_MIN + 2 * j] = entry(&l.u_min, j, -inf);
            v[U1_MAX + 2 * j] = entry(&l.u_max, j, inf);
            v[DU1_MAX + j] = entry(&l.du_max, j, inf);
            v[Y1_MIN + 2 * j] = entry(&l.y_min, j, -inf);
            v[Y1_MAX + 2 * j] = entry(&l.y_max, j, inf);
        }
        v[CONSTRAIN_ALL_MOVES] = Value::Boolean(l.all_moves);
        if let ObserverWeighting::Harmonic { exponent } = c.weighting {
            v[OBSERVER_WEIGHTING] = Value::Integer(1);
            v[WEIGHT_EXPONENT] = Value::Real(exponent);
        }
        if let InputBasis::Laguerre { a, terms } = c.basis {
            v[LAGUERRE_N] = count(terms);
            v[LAGUERRE_A] = Value::Real(a);
        }
        v[START_PERIODIC] = Value::Boolean(c.start_periodic);
        v[DESIGN_DELAY] = count(c.design_delay);
        v[OBSERVER] = Value::Integer(match c.observer {
            ObserverForm::Full => 0,
            ObserverForm::Reduced => 1,
        });
        s
    }

    /// `name=value` for every parameter that differs from its default, in table order.
    pub fn changed(&self) -> Vec<(&'static str, Value)> {
        PARAMS
            .iter()
            .zip(&self.values)
            .filter(|(p, v)| p.default != **v)
            .map(|(p, v)| (p.name, *v))
            .collect()
    }
}
