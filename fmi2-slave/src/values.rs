//! Typed storage of all variable values, indexed by value reference, allocated once per
//! instance from the variable table.

use serde::{Deserialize, Serialize};

use crate::state_io::StateError;
use crate::variables::{ModelInfo, Start, VarType};

/// The current value of every variable. Slots of other types at a value reference are
/// unused (tables are small, direct indexing keeps every access one bounds check).
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    /// Real values.
    pub real: Box<[f64]>,
    /// Integer values.
    pub integer: Box<[i32]>,
    /// Boolean values.
    pub boolean: Box<[bool]>,
    /// String values.
    pub string: Box<[String]>,
}

impl Values {
    /// Every variable at its start value (calculated ones at 0 / false / "").
    pub fn from_start(info: &ModelInfo) -> Values {
        let n = info.variables.len();
        let mut v = Values {
            real: vec![0.0; n].into_boxed_slice(),
            integer: vec![0; n].into_boxed_slice(),
            boolean: vec![false; n].into_boxed_slice(),
            string: vec![String::new(); n].into_boxed_slice(),
        };
        for (i, var) in info.variables.iter().enumerate() {
            match var.start {
                Start::Real(x) => v.real[i] = x,
                Start::Integer(x) => v.integer[i] = x,
                Start::Boolean(x) => v.boolean[i] = x,
                Start::String(x) => v.string[i] = x.to_string(),
                Start::None => {}
            }
        }
        v
    }

    /// Real value at `vr`.
    #[inline]
    pub fn r(&self, vr: u32) -> f64 {
        self.real[vr as usize]
    }
    /// Integer value at `vr`.
    #[inline]
    pub fn i(&self, vr: u32) -> i32 {
        self.integer[vr as usize]
    }
    /// Boolean value at `vr`.
    #[inline]
    pub fn b(&self, vr: u32) -> bool {
        self.boolean[vr as usize]
    }
    /// String value at `vr`.
    #[inline]
    pub fn s(&self, vr: u32) -> &str {
        &self.string[vr as usize]
    }
    /// Set the Real value at `vr`.
    #[inline]
    pub fn set_r(&mut self, vr: u32, x: f64) {
        self.real[vr as usize] = x;
    }
    /// Set the Integer value at `vr`.
    #[inline]
    pub fn set_i(&mut self, vr: u32, x: i32) {
        self.integer[vr as usize] = x;
    }

    /// The values of the table's variables (each variable's own type slot), for a
    /// serialized FMU state.
    pub fn saved(&self, info: &ModelInfo) -> Vec<SavedValue> {
        info.variables
            .iter()
            .enumerate()
            .map(|(i, var)| match var.ty {
                VarType::Real => SavedValue::Real(self.real[i]),
                VarType::Integer | VarType::Enumeration => SavedValue::Integer(self.integer[i]),
                VarType::Boolean => SavedValue::Boolean(self.boolean[i]),
                VarType::String => SavedValue::String(self.string[i].clone()),
            })
            .collect()
    }

    /// Put back what [`Values::saved`] returned; the count and every type must match the
    /// table.
    pub fn restore_saved(
        &mut self,
        info: &ModelInfo,
        saved: Vec<SavedValue>,
    ) -> Result<(), StateError> {
        if saved.len() != info.variables.len() {
            return Err(StateError(format!(
                "FMU state holds {} variables, this FMU has {}",
                saved.len(),
                info.variables.len()
            )));
        }
        for (i, (var, x)) in info.variables.iter().zip(saved).enumerate() {
            match (var.ty, x) {
                (VarType::Real, SavedValue::Real(x)) => self.real[i] = x,
                (VarType::Integer | VarType::Enumeration, SavedValue::Integer(x)) => {
                    self.integer[i] = x
                }
                (VarType::Boolean, SavedValue::Boolean(x)) => self.boolean[i] = x,
                (VarType::String, SavedValue::String(x)) => self.string[i] = x,
                _ => {
                    return Err(StateError(format!(
                        "FMU state is corrupted: the value of '{}' is not of type {}",
                        var.name,
                        var.ty.xml_name()
                    )));
                }
            }
        }
        Ok(())
    }
}

/// One variable's value in a serialized FMU state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SavedValue {
    /// A Real.
    Real(f64),
    /// An Integer or Enumeration.
    Integer(i32),
    /// A Boolean.
    Boolean(bool),
    /// A String.
    String(String),
}
