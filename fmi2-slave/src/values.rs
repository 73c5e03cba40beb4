//! Typed storage of all variable values, indexed by value reference, allocated once per
//! instance from the variable table.

use crate::state_io::{StateError, StateReader, StateWriter};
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

    /// Write the values of the table's variables (only each variable's own type slot).
    pub fn serialize(&self, info: &ModelInfo, w: &mut StateWriter) {
        w.u32(info.variables.len() as u32);
        for (i, var) in info.variables.iter().enumerate() {
            match var.ty {
                VarType::Real => w.f64(self.real[i]),
                VarType::Integer | VarType::Enumeration => w.i32(self.integer[i]),
                VarType::Boolean => w.bool(self.boolean[i]),
                VarType::String => w.str(&self.string[i]),
            }
        }
    }

    /// Read back what [`Values::serialize`] wrote into `self`.
    pub fn deserialize(
        &mut self,
        info: &ModelInfo,
        r: &mut StateReader<'_>,
    ) -> Result<(), StateError> {
        let n = r.u32("variable count")?;
        if n as usize != info.variables.len() {
            return Err(StateError(format!(
                "FMU state holds {n} variables, this FMU has {}",
                info.variables.len()
            )));
        }
        for (i, var) in info.variables.iter().enumerate() {
            match var.ty {
                VarType::Real => self.real[i] = r.f64(var.name)?,
                VarType::Integer | VarType::Enumeration => self.integer[i] = r.i32(var.name)?,
                VarType::Boolean => self.boolean[i] = r.bool(var.name)?,
                VarType::String => self.string[i] = r.str(var.name)?.to_string(),
            }
        }
        Ok(())
    }
}
