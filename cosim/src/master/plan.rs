//! The exchange and recording plan of a run, prepared once before the loop: per schedule
//! level the batched gets (component, type, value references, first slot), the signal
//! columns and the batched sets; per recorded column where its value comes from (a slot
//! the exchange reads anyway, or a batched read). The loop then only copies between
//! these buffers, never allocates or looks anything up.

use std::collections::HashMap;

use super::{Comp, Machine};
use crate::model::{Causality, VarType};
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
    /// A signal column: (signal, its column, interpolation).
    Signal(usize, usize, signal::Interpolation),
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

/// The plan of a run: what the exchange gets and sets per level, where each recorded
/// column comes from, and the buffers for it all.
pub(super) struct Plan {
    pub(super) levels: Vec<Level>,
    pub(super) slots: Slots,
    pub(super) recs: Vec<Rec>,
    /// Per recorded column, in order: where its value comes from.
    pub(super) rec_sources: Vec<RecSource>,
}

/// The recording of a run of `sys` with room for `rows` rows: a column per recorded
/// variable (the times are given when the run ends, [`Recording::finish_ring`]).
pub(super) fn recording(sys: &System, rows: usize) -> Recording {
    Recording {
        names: sys.record.iter().map(|n| sys.node_name(*n)).collect(),
        time: Vec::new(),
        columns: sys
            .record
            .iter()
            .map(|n| Column::with_rows(sys.node_type(*n), rows))
            .collect(),
        first: 0,
    }
}

/// Whether recorded node `n` can be read with the exchange's get of its component
/// instead of after the sets: an output whose ModelStructure `dependencies` are given and
/// name no input cannot change when inputs are set (FMI 2.0 §2.2.8), provided the
/// exchange sets nothing but inputs into its component (a tunable parameter set from a
/// signal may change any output).
fn readable_before_sets(sys: &System, n: Node) -> bool {
    let Node::Fmu { comp, var } = n else {
        return false;
    };
    let info = &sys.components[comp].info;
    info.variables[var].causality == Causality::Output
        && info.feedthrough.get(&var).is_some_and(Vec::is_empty)
        && sys
            .connections
            .iter()
            .filter(|c| c.to_comp == comp)
            .all(|c| info.variables[c.to_var].causality == Causality::Input)
}

impl<'s> Machine<'s> {
    /// The machine of `sys` with its instances and the CSV stream; the recording gets
    /// its room when the run knows how many rows it keeps ([`Machine::keep_rows`]).
    pub(super) fn new(
        sys: &'s System,
        comps: Vec<Comp>,
        streamer: Option<Streamer>,
    ) -> Machine<'s> {
        let plan = Plan::new(sys);
        Machine {
            sys,
            comps,
            levels: plan.levels,
            slots: plan.slots,
            cursors: vec![signal::Cursor::default(); sys.signals.len()],
            recs: plan.recs,
            rec_sources: plan.rec_sources,
            recording: recording(sys, 0),
            capacity: 0,
            slot: 0,
            streamer,
        }
    }
}

impl Plan {
    pub(super) fn new(sys: &System) -> Plan {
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
        // Recorded outputs that the first get of their component and type reads too.
        let sources: Vec<Node> = sys
            .schedule
            .levels
            .iter()
            .flat_map(|l| l.gets.iter().copied())
            .collect();
        let mut extra: Vec<Node> = Vec::new();
        for &n in &sys.record {
            if readable_before_sets(sys, n) && !sources.contains(&n) && !extra.contains(&n) {
                extra.push(n);
            }
        }
        let mut levels = Vec::new();
        for lv in &sys.schedule.levels {
            let mut gets: Vec<Get> = Vec::new();
            let mut sig_gets: Vec<SigGet> = Vec::new();
            for ci in 0..sys.components.len() {
                for ty in TYPES {
                    let of_this = |n: &Node| {
                        matches!(n, Node::Fmu { comp, .. } if *comp == ci) && access(*n) == ty
                    };
                    let mut nodes: Vec<Node> = lv.gets.iter().copied().filter(of_this).collect();
                    if nodes.is_empty() {
                        continue;
                    }
                    // The first get of this component and type also reads its recorded
                    // outputs that do not depend on inputs.
                    nodes.extend(extra.iter().copied().filter(of_this));
                    extra.retain(|n| !of_this(n));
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
        let mut recs: Vec<Rec> = Vec::new();
        let mut rec_sources = Vec::new();
        for n in &sys.record {
            match *n {
                Node::Signal { sig, col } => rec_sources.push(RecSource::Signal(
                    sig,
                    col,
                    sys.signals[sig].interpolation_of(col, sys, sig),
                )),
                Node::Fmu { comp, .. } => {
                    let ty = access(*n);
                    if let Some(&slot) = slot_of.get(n) {
                        rec_sources.push(RecSource::Slot(ty, slot));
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
                    rec_sources.push(RecSource::Read(r, recs[r].vrs.len() - 1));
                }
            }
        }
        for r in &mut recs {
            (r.buf_r, r.buf_i, r.buf_s) = bufs(r.ty, r.vrs.len());
        }
        Plan {
            levels,
            slots: Slots {
                r: vec![0.0; count[0]],
                i: vec![0; count[1]],
                b: vec![0; count[2]],
                s: vec![String::new(); count[3]],
            },
            recs,
            rec_sources,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelInfo;
    use crate::system::{Overrides, Source};

    /// A model with a direct feedthrough: y depends on the input u, w has no
    /// `dependencies` attribute (so it depends on every input), z and the Integer n
    /// declare `dependencies=""`.
    const FEEDTHROUGH: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Ft" guid="{1}">
  <CoSimulation modelIdentifier="Ft"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="10" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="11" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="w" valueReference="12" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="z" valueReference="13" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="14" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1"/><Unknown index="3"/><Unknown index="4" dependencies=""/><Unknown index="5" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>"#;

    /// The plan of the system `toml`, its FMU files (empty files in a temporary folder)
    /// described by the committed descriptions of ArmPlant and PrcController, and by
    /// [`FEEDTHROUGH`] for any other name.
    fn plan(toml: &str) -> (System, Plan) {
        let dir = tempfile::tempdir().unwrap();
        for f in ["ArmPlant.fmu", "PrcController.fmu", "Ft.fmu"] {
            std::fs::write(dir.path().join(f), b"").unwrap();
        }
        let load = |p: &std::path::Path| -> anyhow::Result<ModelInfo> {
            let name = p.file_name().unwrap().to_string_lossy();
            ModelInfo::from_xml(match &*name {
                "ArmPlant.fmu" => include_str!("../../../modelDescription/ArmPlant.xml"),
                "PrcController.fmu" => include_str!("../../../modelDescription/PrcController.xml"),
                _ => FEEDTHROUGH,
            })
        };
        let src = Source {
            name: "test.toml".into(),
            text: toml,
            base_dir: dir.path().to_path_buf(),
        };
        let sys = crate::system::load(&src, &Overrides::default(), &load)
            .unwrap_or_else(|e| panic!("{e}"));
        let plan = Plan::new(&sys);
        (sys, plan)
    }

    /// FMI calls per communication point: the exchange's gets and sets, the reads of
    /// the recording, one fmi2DoStep per component.
    fn calls_per_step(sys: &System, p: &Plan) -> usize {
        let exchange: usize = p.levels.iter().map(|l| l.gets.len() + l.sets.len()).sum();
        exchange + p.recs.len() + sys.components.len()
    }

    fn vr(sys: &System, name: &str) -> u32 {
        let (c, v) = name.split_once('.').unwrap();
        let comp = sys.components.iter().find(|k| k.name == c).unwrap();
        comp.info.variables.iter().find(|x| x.name == v).unwrap().vr
    }

    /// The default system: PrcController's recorded r1, r2, mu1, mu2 (dependencies="")
    /// join the get of u1, u2, and ArmPlant's y1, y2 are read once for both; only
    /// qp_status (Integer, no Integer get in the exchange) is read on its own: 7 calls per
    /// step (2 gets, 2 sets, 1 read, 2 steps) where reading all recorded non-connection
    /// variables after the sets takes 8.
    #[test]
    fn outputs_without_dependencies_join_the_exchange_get() {
        let text = include_str!("../../../systems/arm_prc.toml").replace("../target/fmu/", "");
        let (sys, p) = plan(&text);
        let gets: Vec<&Get> = p.levels.iter().flat_map(|l| &l.gets).collect();
        let ctrl = gets
            .iter()
            .find(|g| sys.components[g.comp].name == "PrcController")
            .unwrap();
        let names = ["u1", "u2", "r1", "r2", "mu1", "mu2"];
        let want: Vec<u32> = names
            .iter()
            .map(|n| vr(&sys, &format!("PrcController.{n}")))
            .collect();
        assert_eq!(ctrl.vrs, want);
        assert_eq!(p.recs.len(), 1);
        assert_eq!(p.recs[0].ty, VarType::Integer);
        assert_eq!(p.recs[0].vrs, [vr(&sys, "PrcController.qp_status")]);
        assert_eq!(calls_per_step(&sys, &p), 7);
    }

    /// Outputs that may depend on an input (w has no `dependencies`) are read after the
    /// sets, so they show the value the new input gives them; y, read for its connection,
    /// takes z (dependencies="") along; n, an Integer without an Integer get in the
    /// exchange, is read on its own after the sets.
    #[test]
    fn outputs_that_may_depend_on_inputs_are_read_after_the_sets() {
        let (sys, p) = plan(
            "stop = 1.0\nstep = 0.1\n\
             connections = [\"ArmPlant.y1 -> Ft.u\", \"Ft.y -> ArmPlant.u1\"]\n\
             record = [\"Ft.y\", \"Ft.w\", \"Ft.z\", \"Ft.n\", \"ArmPlant.y2\"]\n\
             [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\n\
             [[components]]\nname = \"Ft\"\nfmu = \"Ft.fmu\"\n",
        );
        // Level 0: ArmPlant's y1 (and the recorded y2 with it), set Ft.u; level 1: Ft.y
        // (and z with it), set ArmPlant.u1.
        assert_eq!(p.levels.len(), 2);
        let vrs = |l: usize| -> Vec<Vec<u32>> {
            p.levels[l].gets.iter().map(|g| g.vrs.clone()).collect()
        };
        assert_eq!(
            vrs(0),
            [vec![vr(&sys, "ArmPlant.y1"), vr(&sys, "ArmPlant.y2")]]
        );
        assert_eq!(vrs(1), [vec![vr(&sys, "Ft.y"), vr(&sys, "Ft.z")]]);
        // After the sets: w (Real) and n (Integer).
        let after: Vec<(VarType, Vec<u32>)> =
            p.recs.iter().map(|r| (r.ty, r.vrs.clone())).collect();
        assert_eq!(
            after,
            [
                (VarType::Real, vec![vr(&sys, "Ft.w")]),
                (VarType::Integer, vec![vr(&sys, "Ft.n")]),
            ]
        );
        // Every recorded column has one source: y, z, y2 from slots, w and n read.
        let slots = p
            .rec_sources
            .iter()
            .filter(|s| matches!(s, RecSource::Slot(..)))
            .count();
        assert_eq!((slots, p.rec_sources.len()), (3, 5));
        assert_eq!(calls_per_step(&sys, &p), 2 + 2 + 2 + 2);
    }
}
