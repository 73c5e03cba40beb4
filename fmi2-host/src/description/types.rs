//! `<UnitDefinitions>` and `<TypeDefinitions>` (fmi2Unit.xsd, fmi2Type.xsd).

use std::collections::HashSet;

use fmi2_types::VarType;

use super::error::DescriptionError;
use super::xml::El;

/// `<Unit>`: a unit and how it converts to SI base units and to display units.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// Unit name as used by `unit` attributes (`"m/s"`).
    pub name: String,
    /// Its expression in SI base units, if given.
    pub base_unit: Option<BaseUnit>,
    /// Units it may be displayed in.
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: `value_SI = factor * value + offset` in `kg^kg * m^m * ...`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kilogram (default 0).
    pub kg: i32,
    /// Exponent of metre.
    pub m: i32,
    /// Exponent of second.
    pub s: i32,
    /// Exponent of ampere.
    pub a: i32,
    /// Exponent of kelvin.
    pub k: i32,
    /// Exponent of mole.
    pub mol: i32,
    /// Exponent of candela.
    pub cd: i32,
    /// Exponent of radian.
    pub rad: i32,
    /// Scale to SI (default 1).
    pub factor: f64,
    /// Offset to SI (default 0).
    pub offset: f64,
}

/// `<DisplayUnit>`: `value_display = factor * value + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    /// Display unit name.
    pub name: String,
    /// Scale (default 1).
    pub factor: f64,
    /// Offset (default 0).
    pub offset: f64,
}

/// `<SimpleType>`: a named type variables refer to with `declaredType`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimpleType {
    /// Type name, unique among the type definitions.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The base type and its attributes.
    pub kind: TypeKind,
}

impl SimpleType {
    /// The base type.
    pub fn ty(&self) -> VarType {
        match self.kind {
            TypeKind::Real { .. } => VarType::Real,
            TypeKind::Integer { .. } => VarType::Integer,
            TypeKind::Boolean => VarType::Boolean,
            TypeKind::String => VarType::String,
            TypeKind::Enumeration { .. } => VarType::Enumeration,
        }
    }
}

/// The element inside `<SimpleType>`.
#[derive(Clone, Debug, PartialEq)]
pub enum TypeKind {
    /// `<Real>`.
    Real {
        /// Physical quantity (`"Angle"`).
        quantity: Option<String>,
        /// Unit, naming a `<Unit>` when unit definitions are given.
        unit: Option<String>,
        /// Default display unit.
        display_unit: Option<String>,
        /// Whether only differences are meaningful (no offset in conversions).
        relative_quantity: bool,
        /// Lower bound.
        min: Option<f64>,
        /// Upper bound.
        max: Option<f64>,
        /// Typical magnitude (for scaling).
        nominal: Option<f64>,
        /// Whether the value may grow without bound (no relative tolerance).
        unbounded: bool,
    },
    /// `<Integer>`.
    Integer {
        /// Physical quantity.
        quantity: Option<String>,
        /// Lower bound.
        min: Option<i32>,
        /// Upper bound.
        max: Option<i32>,
    },
    /// `<Boolean>`.
    Boolean,
    /// `<String>`.
    String,
    /// `<Enumeration>`.
    Enumeration {
        /// Physical quantity.
        quantity: Option<String>,
        /// The items, at least one, names and values unique.
        items: Vec<Item>,
    },
}

/// `<Item>` of an enumeration type.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// Item name.
    pub name: String,
    /// Its integer value.
    pub value: i32,
    /// Free text.
    pub description: Option<String>,
}

pub(crate) fn read_units(
    defs: El<'_, '_>,
    warnings: &mut Vec<String>,
) -> Result<Vec<Unit>, DescriptionError> {
    let mut units = Vec::new();
    let mut names = HashSet::new();
    for u in defs.children().filter(|c| c.name() == "Unit") {
        let name = u.req_name("name")?;
        if !names.insert(name.clone()) {
            return Err(u.attr_err("name", format!("duplicate unit {name:?}")));
        }
        let base_unit = match u.child("BaseUnit")? {
            Some(b) => Some(BaseUnit {
                kg: b.opt_i32("kg")?.unwrap_or(0),
                m: b.opt_i32("m")?.unwrap_or(0),
                s: b.opt_i32("s")?.unwrap_or(0),
                a: b.opt_i32("A")?.unwrap_or(0),
                k: b.opt_i32("K")?.unwrap_or(0),
                mol: b.opt_i32("mol")?.unwrap_or(0),
                cd: b.opt_i32("cd")?.unwrap_or(0),
                rad: b.opt_i32("rad")?.unwrap_or(0),
                factor: b.opt_f64("factor")?.unwrap_or(1.0),
                offset: b.opt_f64("offset")?.unwrap_or(0.0),
            }),
            None => None,
        };
        let mut display_units = Vec::new();
        for d in u.children().filter(|c| c.name() == "DisplayUnit") {
            let du = DisplayUnit {
                name: d.req_name("name")?,
                factor: d.opt_f64("factor")?.unwrap_or(1.0),
                offset: d.opt_f64("offset")?.unwrap_or(0.0),
            };
            if display_units
                .iter()
                .any(|x: &DisplayUnit| x.name == du.name)
            {
                warnings.push(format!(
                    "line {}: unit {name:?} has display unit {:?} twice",
                    d.line(),
                    du.name
                ));
            }
            display_units.push(du);
        }
        units.push(Unit {
            name,
            base_unit,
            display_units,
        });
    }
    Ok(units)
}

pub(crate) fn read_types(
    defs: El<'_, '_>,
    warnings: &mut Vec<String>,
) -> Result<Vec<SimpleType>, DescriptionError> {
    let mut types = Vec::new();
    let mut names = HashSet::new();
    for t in defs.children().filter(|c| c.name() == "SimpleType") {
        let name = t.req_name("name")?;
        if !names.insert(name.clone()) {
            return Err(t.attr_err("name", format!("duplicate type {name:?}")));
        }
        let kind_el = one_type_element(t, &format!("type {name:?}"))?;
        let kind = read_type_kind(kind_el, warnings)?;
        types.push(SimpleType {
            name,
            description: t.opt_string("description"),
            kind,
        });
    }
    Ok(types)
}

/// The single base-type element of a `<SimpleType>` or `<ScalarVariable>`; other
/// elements (`<Annotations>`, vendor extensions) are skipped.
pub(crate) fn one_type_element<'a, 'i>(
    parent: El<'a, 'i>,
    what: &str,
) -> Result<El<'a, 'i>, DescriptionError> {
    let mut found: Option<El<'a, 'i>> = None;
    for c in parent.children() {
        if VarType::from_xml_name(c.name()).is_none() {
            continue;
        }
        if let Some(first) = found {
            return Err(c.err(format!(
                "{what} has two type elements (<{}> and <{}>); exactly one is allowed",
                first.name(),
                c.name()
            )));
        }
        found = Some(c);
    }
    found.ok_or_else(|| {
        parent.err(format!(
            "{what} has no type element (one of <Real>, <Integer>, <Boolean>, <String>, <Enumeration>)"
        ))
    })
}

fn read_type_kind(e: El<'_, '_>, warnings: &mut Vec<String>) -> Result<TypeKind, DescriptionError> {
    Ok(match e.name() {
        "Real" => {
            let (min, max) = (e.opt_f64("min")?, e.opt_f64("max")?);
            check_order(e, min, max, warnings);
            TypeKind::Real {
                quantity: e.opt_string("quantity"),
                unit: e.opt_string("unit"),
                display_unit: e.opt_string("displayUnit"),
                relative_quantity: e.bool_or("relativeQuantity", false)?,
                min,
                max,
                nominal: e.opt_f64("nominal")?,
                unbounded: e.bool_or("unbounded", false)?,
            }
        }
        "Integer" => {
            let (min, max) = (e.opt_i32("min")?, e.opt_i32("max")?);
            check_order(e, min, max, warnings);
            TypeKind::Integer {
                quantity: e.opt_string("quantity"),
                min,
                max,
            }
        }
        "Boolean" => TypeKind::Boolean,
        "String" => TypeKind::String,
        _ => {
            let mut items: Vec<Item> = Vec::new();
            for i in e.children().filter(|c| c.name() == "Item") {
                let name = i.req_name("name")?;
                let value = i
                    .opt_i32("value")?
                    .ok_or_else(|| i.attr_err("value", "required attribute missing"))?;
                if items.iter().any(|x| x.name == name) {
                    return Err(i.attr_err("name", format!("duplicate item {name:?}")));
                }
                if let Some(x) = items.iter().find(|x| x.value == value) {
                    return Err(i.attr_err(
                        "value",
                        format!("item {name:?} has the value {value} of item {:?}", x.name),
                    ));
                }
                items.push(Item {
                    name,
                    value,
                    description: i.opt_string("description"),
                });
            }
            if items.is_empty() {
                return Err(e.err("an enumeration type needs at least one <Item>"));
            }
            TypeKind::Enumeration {
                quantity: e.opt_string("quantity"),
                items,
            }
        }
    })
}

/// `min > max` is a soft issue (the standard states it, but refusing an FMU for it helps
/// nobody): a warning.
pub(crate) fn check_order<T: PartialOrd + std::fmt::Display>(
    e: El<'_, '_>,
    min: Option<T>,
    max: Option<T>,
    warnings: &mut Vec<String>,
) {
    if let (Some(min), Some(max)) = (min, max)
        && min > max
    {
        warnings.push(format!(
            "line {}: <{}> has min {min} > max {max}",
            e.line(),
            e.name()
        ));
    }
}
