//! The exchange order at a communication point.
//!
//! Without direct feedthrough (every output declares `dependencies=""`, as both FMUs of
//! this project do) the exchange is one level: get every connected output, set every
//! connected input. Where an output depends directly on an input (ModelStructure lists
//! the input, or the `dependencies` attribute is absent), that output may only be read
//! after the input is set. Each connection source gets a level:
//!
//! - a signal column, or an output that depends on no connected input: level 0;
//! - an output that depends on connected inputs: 1 + the highest level of their sources.
//!
//! At each communication point the master goes through the levels in order: get the
//! outputs of level L, then set the inputs they drive. A cycle (an output that depends,
//! through connections and feedthrough, on itself) is an algebraic loop, which a
//! non-iterating master cannot solve: it is reported as an error naming the loop.

use crate::model::Causality;
use crate::system::{Node, System};

/// One level of the exchange.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Level {
    /// Connection sources to read at this level (FMU outputs and signal columns).
    pub gets: Vec<Node>,
    /// Connections (indices into `System::connections`) to set at this level.
    pub sets: Vec<usize>,
}

/// The exchange plan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Schedule {
    /// Levels, in order.
    pub levels: Vec<Level>,
}

/// An algebraic loop.
#[derive(Clone, Debug)]
pub struct LoopError {
    /// The connection that closes the loop.
    pub connection: usize,
    /// What the loop is.
    pub message: String,
}

#[derive(Clone, Copy, PartialEq)]
enum Mark {
    New,
    Active,
    Done(usize),
}

/// Order the exchange of `sys`; fails on an algebraic loop.
pub fn build(sys: &System) -> Result<Schedule, LoopError> {
    // Distinct sources.
    let mut sources: Vec<Node> = Vec::new();
    for c in &sys.connections {
        if !sources.contains(&c.from) {
            sources.push(c.from);
        }
    }
    let mut marks = vec![Mark::New; sources.len()];
    // The current path: (source being evaluated, connection into one of its inputs).
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for s in 0..sources.len() {
        level(sys, &sources, s, &mut marks, &mut stack)?;
    }
    let mut levels: Vec<Level> = Vec::new();
    for (s, node) in sources.iter().enumerate() {
        let Mark::Done(l) = marks[s] else {
            unreachable!()
        };
        if levels.len() <= l {
            levels.resize(l + 1, Level::default());
        }
        levels[l].gets.push(*node);
    }
    for (i, c) in sys.connections.iter().enumerate() {
        let s = sources.iter().position(|n| *n == c.from).unwrap();
        let Mark::Done(l) = marks[s] else {
            unreachable!()
        };
        levels[l].sets.push(i);
    }
    Ok(Schedule { levels })
}

fn level(
    sys: &System,
    sources: &[Node],
    s: usize,
    marks: &mut [Mark],
    stack: &mut Vec<(usize, usize)>,
) -> Result<usize, LoopError> {
    match marks[s] {
        Mark::Done(l) => return Ok(l),
        Mark::Active => {
            // The path from this source's first appearance to here is the loop.
            let first = stack.iter().position(|&(src, _)| src == s).unwrap_or(0);
            let cycle: Vec<usize> = stack[first..].iter().rev().map(|&(_, ci)| ci).collect();
            let mut parts = Vec::new();
            for &ci in &cycle {
                let c = &sys.connections[ci];
                parts.push(format!(
                    "{} -> {}",
                    sys.node_name(c.from),
                    sys.node_name(Node::Fmu {
                        comp: c.to_comp,
                        var: c.to_var
                    })
                ));
            }
            return Err(LoopError {
                connection: cycle.first().copied().unwrap_or(0),
                message: format!(
                    "algebraic loop: {} — each of these inputs reaches the next output directly (direct feedthrough in ModelStructure), so no order of the components can compute them; break the loop (e.g. with an FMU that has no direct feedthrough)",
                    parts.join(", then ")
                ),
            });
        }
        Mark::New => {}
    }
    marks[s] = Mark::Active;
    let mut l = 0;
    if let Node::Fmu { comp, var } = sources[s] {
        let info = &sys.components[comp].info;
        debug_assert_eq!(info.variables[var].causality, Causality::Output);
        let deps = info.feedthrough.get(&var).map(Vec::as_slice).unwrap_or(&[]);
        for (ci, c) in sys.connections.iter().enumerate() {
            if c.to_comp == comp && deps.contains(&c.to_var) {
                let src = sources.iter().position(|n| *n == c.from).unwrap();
                stack.push((s, ci));
                let ls = level(sys, sources, src, marks, stack)?;
                stack.pop();
                l = l.max(ls + 1);
            }
        }
    }
    marks[s] = Mark::Done(l);
    Ok(l)
}
