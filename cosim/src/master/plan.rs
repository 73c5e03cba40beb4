//! The exchange and recording plan of a run, prepared once before the loop: per schedule
//! level the batched gets (component, type, value references, first slot), the signal
//! columns and the batched sets; per recorded column where its value comes from (a slot
//! the exchange reads anyway, or a batched read). The loop then only copies between
//! these buffers, never allocates or looks anything up.

use std::collections::HashMap;

use super::{Comp, Machine};
use crate::model::VarType;
use crate::recording::{Column, Recording};
use crate::signal;
use crate::stream::Streamer;
use crate::system::{Node, System};

/// Slot storage, one vector per access type.
#[derive(Default)]
pub(super) struct Slots {
    pub(super) r: Vec<f64>,
    pub(super) i: Vec<i32>,
    pub(super) b: Vec<i32>,
    pub(super) s: Vec<String>,
}

/// A batched get from one component into contiguous slots of one type.
pub(super) struct Get {
    pub(super) comp: usize,
    pub(super) ty: VarType,
    pub(super) vrs: Vec<u32>,
    pub(super) first: usize,
}

/// One signal column copied into a slot.
pub(super) struct SigGet {
    pub(super) sig: usize,
    pub(super) col: usize,
    pub(super) slot: usize,
    pub(super) interp: signal::Interpolation,
}

/// A batched set of one component's inputs of one type from slots.
pub(super) struct Set {
    pub(super) comp: usize,
    pub(super) ty: VarType,
    pub(super) vrs: Vec<u32>,
    pub(super) slots: Vec<usize>,
    pub(super) buf_r: Vec<f64>,
    pub(super) buf_i: Vec<i32>,
    pub(super) buf_s: Vec<String>,
}

pub(super) struct Level {
    pub(super) gets: Vec<Get>,
    pub(super) sig_gets: Vec<SigGet>,
    pub(super) sets: Vec<Set>,
}

/// Where a recorded column comes from.
pub(super) enum RecSource {
    /// A slot of the exchange (the value was just read for a connection).
    Slot(VarType, usize),
    /// A batched read (`Rec`), position `i` of its buffer.
    Read(usize, usize),
}

/// A batched read of recorded variables of one component that are no connection source.
pub(super) struct Rec {
    pub(super) comp: usize,
    pub(super) ty: VarType,
    pub(super) vrs: Vec<u32>,
    pub(super) buf_r: Vec<f64>,
    pub(super) buf_i: Vec<i32>,
    pub(super) buf_s: Vec<String>,
}

pub(super) const TYPES: [VarType; 4] = [
    VarType::Real,
    VarType::Integer,
    VarType::Boolean,
    VarType::String,
];

pub(super) fn bufs(ty: VarType, n: usize) -> (Vec<f64>, Vec<i32>, Vec<String>) {
    match ty {
        VarType::Real => (vec![0.0; n], Vec::new(), Vec::new()),
        VarType::String => (Vec::new(), Vec::new(), vec![String::new(); n]),
        _ => (Vec::new(), vec![0; n], Vec::new()),
    }
}

impl<'s> Machine<'s> {
    pub(super) fn new(
        sys: &'s System,
        comps: Vec<Comp>,
        streamer: Option<Streamer>,
    ) -> Machine<'s> {
        let vr_of = |n: Node| match n {
            Node::Fmu { comp, var } => sys.components[comp].info.variables[var].vr,
            Node::Signal { .. } => unreachable!("signals have no value reference"),
        };
        let access = |n: Node| sys.node_type(n).access();
        // Slots: one per connection source, contiguous per (level, component, type).
        let mut slot_of: HashMap<Node, usize> = HashMap::new();
        let mut count = [0usize; 4];
        let counter = |ty: VarType| match ty {
            VarType::Real => 0,
            VarType::Integer | VarType::Enumeration => 1,
            VarType::Boolean => 2,
            VarType::String => 3,
        };
        let mut levels = Vec::new();
        for lv in &sys.schedule.levels {
            let mut gets: Vec<Get> = Vec::new();
            let mut sig_gets: Vec<SigGet> = Vec::new();
            for ci in 0..sys.components.len() {
                for ty in TYPES {
                    let nodes: Vec<Node> = lv
                        .gets
                        .iter()
                        .copied()
                        .filter(|n| {
                            matches!(n, Node::Fmu { comp, .. } if *comp == ci) && access(*n) == ty
                        })
                        .collect();
                    if nodes.is_empty() {
                        continue;
                    }
                    let k = counter(ty);
                    let first = count[k];
                    let mut vrs = Vec::new();
                    for n in nodes {
                        slot_of.insert(n, count[k]);
                        count[k] += 1;
                        vrs.push(vr_of(n));
                    }
                    gets.push(Get {
                        comp: ci,
                        ty,
                        vrs,
                        first,
                    });
                }
            }
            for n in &lv.gets {
                if let Node::Signal { sig, col } = *n {
                    let k = counter(access(*n));
                    slot_of.insert(*n, count[k]);
                    sig_gets.push(SigGet {
                        sig,
                        col,
                        slot: count[k],
                        interp: sys.signals[sig].interpolation_of(col, sys, sig),
                    });
                    count[k] += 1;
                }
            }
            let mut sets: Vec<Set> = Vec::new();
            for ci in 0..sys.components.len() {
                for ty in TYPES {
                    let conns: Vec<_> = lv
                        .sets
                        .iter()
                        .map(|&i| &sys.connections[i])
                        .filter(|c| {
                            c.to_comp == ci
                                && sys.components[ci].info.variables[c.to_var].ty.access() == ty
                        })
                        .collect();
                    if conns.is_empty() {
                        continue;
                    }
                    let vrs: Vec<u32> = conns
                        .iter()
                        .map(|c| sys.components[ci].info.variables[c.to_var].vr)
                        .collect();
                    let slots: Vec<usize> = conns.iter().map(|c| slot_of[&c.from]).collect();
                    let (buf_r, buf_i, buf_s) = bufs(ty, vrs.len());
                    sets.push(Set {
                        comp: ci,
                        ty,
                        vrs,
                        slots,
                        buf_r,
                        buf_i,
                        buf_s,
                    });
                }
            }
            levels.push(Level {
                gets,
                sig_gets,
                sets,
            });
        }

        // Recording: from the exchange's slots where the value was read anyway, else
        // batched per component and type.
        let rows = sys.n_steps + 1;
        let mut recs: Vec<Rec> = Vec::new();
        let mut rec_sources = Vec::new();
        let mut rec_sigs = Vec::new();
        for (k, n) in sys.record.iter().enumerate() {
            match *n {
                Node::Signal { sig, col } => rec_sigs.push((
                    k,
                    sig,
                    col,
                    sys.signals[sig].interpolation_of(col, sys, sig),
                )),
                Node::Fmu { comp, .. } => {
                    let ty = access(*n);
                    if let Some(&slot) = slot_of.get(n) {
                        rec_sources.push((k, RecSource::Slot(ty, slot)));
                        continue;
                    }
                    let r = match recs.iter().position(|r| r.comp == comp && r.ty == ty) {
                        Some(r) => r,
                        None => {
                            recs.push(Rec {
                                comp,
                                ty,
                                vrs: Vec::new(),
                                buf_r: Vec::new(),
                                buf_i: Vec::new(),
                                buf_s: Vec::new(),
                            });
                            recs.len() - 1
                        }
                    };
                    recs[r].vrs.push(vr_of(*n));
                    rec_sources.push((k, RecSource::Read(r, recs[r].vrs.len() - 1)));
                }
            }
        }
        for r in &mut recs {
            (r.buf_r, r.buf_i, r.buf_s) = bufs(r.ty, r.vrs.len());
        }
        let columns = sys
            .record
            .iter()
            .map(|n| Column::with_rows(sys.node_type(*n), rows))
            .collect();
        let recording = Recording {
            names: sys.record.iter().map(|n| sys.node_name(*n)).collect(),
            time: (0..rows).map(|k| sys.time(k)).collect(),
            columns,
        };
        Machine {
            sys,
            comps,
            levels,
            slots: Slots {
                r: vec![0.0; count[0]],
                i: vec![0; count[1]],
                b: vec![0; count[2]],
                s: vec![String::new(); count[3]],
            },
            cursors: vec![signal::Cursor::default(); sys.signals.len()],
            recs,
            rec_sources,
            rec_sigs,
            recording,
            streamer,
        }
    }
}
