//! A variable table as a function of the channel counts.
//!
//! A table is a list of [`Entry`]s: a single variable, or a group of variables per
//! channel of some dimension (inputs, outputs). [`build`] lays them out so that the
//! shipped two-channel tables are the special case: first every entry in order with the
//! channels 1 and 2 of each group (those that exist), then, above all of them, channels
//! 3, 4, … of each group in the order of the entries. Value references are positions, as
//! `fmi2_slave` wants; for two channels the layout is exactly the list as written.

use fmi2_slave::Variable;

/// One entry of a table.
pub enum Entry<'a> {
    /// One variable.
    One(Variable),
    /// The variables of channel `ch` (1-based) for `ch` in 1..=count.
    PerChannel {
        /// How many channels.
        count: usize,
        /// The group of channel `ch` (the value references are assigned by [`build`]).
        make: &'a dyn Fn(usize) -> Vec<Variable>,
    },
}

/// The channels a group keeps at the shipped value references.
const SHIPPED_CHANNELS: usize = 2;

/// The table: entries in order with channels 1–2, then channels ≥ 3 of every group;
/// `vr` = position.
pub fn build(entries: &[Entry<'_>]) -> Vec<Variable> {
    let mut out = Vec::new();
    for e in entries {
        match e {
            Entry::One(v) => out.push(*v),
            Entry::PerChannel { count, make } => {
                for ch in 1..=(*count).min(SHIPPED_CHANNELS) {
                    out.extend(make(ch));
                }
            }
        }
    }
    for e in entries {
        if let Entry::PerChannel { count, make } = e {
            for ch in SHIPPED_CHANNELS + 1..=*count {
                out.extend(make(ch));
            }
        }
    }
    for (i, v) in out.iter_mut().enumerate() {
        v.vr = u32::try_from(i).expect("fewer than 2^32 variables");
    }
    out
}

/// The value reference of the variable `name` in `table`.
pub fn vr_of(table: &[Variable], name: &str) -> Option<u32> {
    table.iter().find(|v| v.name == name).map(|v| v.vr)
}

/// The value references of `prefix<ch><suffix>` for ch = 1..=n (`y1`, `y2`, … or
/// `r1_ext`, …), in channel order.
pub fn channel_vrs(table: &[Variable], prefix: &str, suffix: &str, n: usize) -> Vec<u32> {
    (1..=n)
        .map(|ch| {
            let name = format!("{prefix}{ch}{suffix}");
            vr_of(table, &name).unwrap_or_else(|| panic!("the table has no {name}"))
        })
        .collect()
}

/// Asserts that each (name, value reference) pair is in `table` (for the FMU crates'
/// tests of their shipped value references).
pub fn assert_positions(table: &[Variable], expected: &[(&str, u32)]) {
    for &(name, vr) in expected {
        assert_eq!(vr_of(table, name), Some(vr), "{name}");
    }
}

/// A p×m model of elements 1/(s + 1) with inputs `in1…` and outputs `out1…` (for the
/// FMU crates' tests of tables of other sizes).
pub fn example_model(p: usize, m: usize) -> prc::model::TfModel {
    let el = prc::model::TransferFunction::new(vec![1.0], vec![1.0, 1.0]).expect("1/(s+1)");
    prc::model::TfModel {
        name: format!("{p}x{m} example"),
        inputs: (1..=m).map(|j| format!("in{j}")).collect(),
        outputs: (1..=p).map(|i| format!("out{i}")).collect(),
        elements: vec![vec![el; m]; p],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_slave::{Start, Variability};

    fn table(p: usize, m: usize) -> Vec<String> {
        let y = |ch: usize| {
            vec![
                Variable::real(crate::keep_str(format!("y{ch}")), 0)
                    .input(Start::Real(0.0), Variability::Continuous),
            ]
        };
        let u = |ch: usize| {
            vec![
                Variable::real(crate::keep_str(format!("u{ch}")), 0).output(Variability::Discrete),
                Variable::real(crate::keep_str(format!("mu{ch}")), 0).output(Variability::Discrete),
            ]
        };
        let t = build(&[
            Entry::PerChannel { count: p, make: &y },
            Entry::One(Variable::integer("qp_status", 0).output(Variability::Discrete)),
            Entry::PerChannel { count: m, make: &u },
        ]);
        for (i, v) in t.iter().enumerate() {
            assert_eq!(v.vr as usize, i);
        }
        t.iter().map(|v| v.name.to_string()).collect()
    }

    #[test]
    fn two_channels_are_the_list_as_written_and_more_go_above() {
        assert_eq!(
            table(2, 2),
            ["y1", "y2", "qp_status", "u1", "mu1", "u2", "mu2"]
        );
        assert_eq!(table(1, 1), ["y1", "qp_status", "u1", "mu1"]);
        assert_eq!(
            table(3, 4),
            [
                "y1",
                "y2",
                "qp_status",
                "u1",
                "mu1",
                "u2",
                "mu2",
                "y3",
                "u3",
                "mu3",
                "u4",
                "mu4"
            ]
        );
    }
}
