//! The study's co-simulation runs (through the FMUs with the `cosim` master) and design
//! analyses, each computed once per study and shared by the tables and figures.

use std::fmt::Write as _;
use std::rc::Rc;
use std::time::Duration;

use anyhow::{Result, anyhow};
use cosim::master::{self, RunOptions};
use cosim::model::ModelInfo;
use cosim::recording::Recording;
use cosim::system::{self, Overrides, Source, System};

use super::{P, Study, Sys, analysis_key};
use crate::analyze::{self, Analysis, AnalyzeOptions, Setup};

/// One co-simulation run.
pub(crate) struct Run {
    pub(crate) sys: System,
    pub(crate) rec: Recording,
    pub(crate) failure: Option<String>,
    pub(crate) init_time: Duration,
    /// The command that reproduces it.
    pub(crate) command: String,
}

impl Run {
    pub(crate) fn col(&self, name: &str) -> &[f64] {
        self.rec
            .column(name)
            .and_then(|c| c.as_real())
            .unwrap_or(&[])
    }

    /// e = y − r of joint `j` (0-based) with y = `output` (`ArmPlant.y1`, …).
    pub(crate) fn error_of(&self, output: &str, j: usize) -> Vec<f64> {
        let y = self.col(output);
        let r = self.col(&format!("PrcController.r{}", j + 1));
        y.iter().zip(r).map(|(a, b)| a - b).collect()
    }

    /// The tracking error of the report pair `j`.
    pub(crate) fn error(&self, j: usize) -> Vec<f64> {
        let t = &self
            .sys
            .report
            .as_ref()
            .expect("study systems have a report")
            .tracking[j];
        let y = self.sys.node_name(t.output);
        self.error_of(&y, j)
    }

    /// RMS of `e` over the periods `from..=to` (1-based, period p = rows (p−1)P+1 ..= pP).
    pub(crate) fn rms_of(e: &[f64], from: usize, to: usize) -> f64 {
        let (a, b) = ((from - 1) * P + 1, (to * P + 1).min(e.len()));
        if b <= a {
            return f64::NAN;
        }
        let s: f64 = e[a..b].iter().map(|v| v * v).sum();
        (s / (b - a) as f64).sqrt()
    }

    pub(crate) fn max_of(e: &[f64], p: usize) -> f64 {
        let (a, b) = ((p - 1) * P + 1, (p * P + 1).min(e.len()));
        e[a.min(b)..b].iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    pub(crate) fn rms(&self, j: usize, period: usize) -> f64 {
        Self::rms_of(&self.error(j), period, period)
    }

    pub(crate) fn periods(&self) -> usize {
        (self.rec.time.len().saturating_sub(1)) / P
    }

    pub(crate) fn period_rms(&self, j: usize) -> Vec<f64> {
        let e = self.error(j);
        (1..=self.periods())
            .map(|p| Self::rms_of(&e, p, p))
            .collect()
    }
}

impl Study {
    /// Runs `sys` with the `settings` (`Component.var=value`) and an optional stop time.
    pub(crate) fn run(
        &mut self,
        sys: Sys,
        settings: &[String],
        stop: Option<f64>,
    ) -> Result<Rc<Run>> {
        let key = format!("{sys:?}|{settings:?}|{stop:?}");
        if let Some(r) = self.runs.get(&key) {
            return Ok(r.clone());
        }
        let (file, text) = sys.file();
        let src = Source {
            name: format!("systems/{file}"),
            text,
            base_dir: self.root.join("systems"),
        };
        let ov = Overrides {
            stop,
            step: None,
            set: settings.to_vec(),
        };
        let system = system::load(&src, &ov, &ModelInfo::from_fmu).map_err(|e| anyhow!("{e}"))?;
        let outcome = master::run(
            &system,
            &RunOptions {
                fmu_logging: false,
                progress: false,
                ..RunOptions::default()
            },
        )?;
        let mut command = format!("cosim run systems/{file}");
        for s in settings {
            let _ = write!(command, " --set {s}");
        }
        if let Some(t) = stop {
            let _ = write!(command, " --stop-time {t}");
        }
        if self.opts.csv {
            let name = format!("run-{}", self.runs.len() + 1);
            let path = self.opts.out.join("runs").join(format!("{name}.csv"));
            std::fs::create_dir_all(path.parent().unwrap())?;
            cosim::output::write_csv(&outcome.recording, &path)?;
            eprintln!("  {} ← {command}", path.display());
        }
        let run = Rc::new(Run {
            sys: system,
            rec: outcome.recording,
            failure: outcome.failure.map(|e| format!("{e:#}")),
            init_time: outcome.timings.init,
            command,
        });
        self.runs.insert(key, run.clone());
        Ok(run)
    }

    /// Computes the full analyses (with margins) of `setups` that are not cached yet, in
    /// parallel on the available cores (each is independent and single-threaded).
    pub(crate) fn prefetch(&mut self, setups: &[Setup]) {
        let mut todo: Vec<&Setup> = Vec::new();
        for s in setups {
            let k = format!("{}|true", analysis_key(s));
            if !self.analyses.contains_key(&k)
                && !todo.iter().any(|t| analysis_key(t) == analysis_key(s))
            {
                todo.push(s);
            }
        }
        // Largest first, so that the interleaved split balances.
        todo.sort_by_key(|s| std::cmp::Reverse(s.config.harmonics));
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(todo.len())
            .max(1);
        let results: Vec<(String, Analysis)> = std::thread::scope(|sc| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    let todo = &todo;
                    sc.spawn(move || {
                        todo.iter()
                            .skip(t)
                            .step_by(threads)
                            .filter_map(|s| {
                                analyze::analyze(s, &AnalyzeOptions::default())
                                    .ok()
                                    .map(|a| (analysis_key(s), a))
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_default())
                .collect()
        });
        for (k, mut a) in results {
            // The design time measured while another analysis ran on the other core is
            // inflated: measure it again alone (best of two).
            if let Some(t) = (0..2)
                .filter_map(|_| analyze::design(&a.setup).ok().map(|d| d.2))
                .min()
            {
                a.design_time = t;
            }
            self.analyses.insert(format!("{k}|true"), Rc::new(a));
        }
    }

    pub(crate) fn analysis(&mut self, setup: &Setup, margins: bool) -> Result<Rc<Analysis>> {
        let base = analysis_key(setup);
        if let Some(a) = self.analyses.get(&format!("{base}|true")) {
            return Ok(a.clone());
        }
        if !margins && let Some(a) = self.analyses.get(&format!("{base}|false")) {
            return Ok(a.clone());
        }
        let a = Rc::new(analyze::analyze(
            setup,
            &AnalyzeOptions {
                margins,
                ..AnalyzeOptions::default()
            },
        )?);
        self.analyses.insert(format!("{base}|{margins}"), a.clone());
        Ok(a)
    }
}
