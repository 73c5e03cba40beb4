//! `prc-fmu sweep`: expansion (grid, Monte Carlo against an independent implementation
//! of the generator and the distribution formulas), validation messages, determinism
//! across job counts, a diverging and a failing run, and the metrics against a
//! recomputation from each run's CSV. Needs the packaged FMUs (`cargo run --release --
//! package`).

use std::path::{Path, PathBuf};
use std::process::Command;

use cosim::system::Value;
use prc_fmu::sweep::{expand, spec};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn base_system() -> String {
    let fmus = root().join("target/fmu");
    assert!(
        fmus.join("ArmPlant.fmu").is_file() && fmus.join("PrcController.fmu").is_file(),
        "{} has no FMUs: run `cargo run --release -- package` first",
        fmus.display()
    );
    root().join("systems/arm_prc.toml").display().to_string()
}

/// A sweep file in a fresh folder: `body` after `system = <the default system>`.
fn sweep_file(body: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, format!("system = {:?}\n{body}", base_system())).unwrap();
    (dir, path)
}

fn prc_fmu(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_prc-fmu"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "prc-fmu {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The table without its timing columns (the only ones that differ between sweeps).
fn without_timings(csv: &str) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let keep: Vec<usize> = (0..head.len())
        .filter(|&i| !prc_fmu::sweep::table::TIMING_COLUMNS.contains(&head[i].as_str()))
        .collect();
    let mut rows = vec![keep.iter().map(|&i| head[i].clone()).collect()];
    for rec in r.records() {
        let rec = rec.unwrap();
        rows.push(keep.iter().map(|&i| rec[i].to_owned()).collect());
    }
    rows
}

fn read_table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (head, rows)
}

#[test]
fn grid_expansion_counts_and_order() {
    let (_d, f) = sweep_file(
        r#"
[axes]
"PrcController.rob" = [1e3, 1e4, 1e5]
"ArmPlant.noise_seed" = { from = 1, to = 10 }
"ArmPlant.gain1" = { from = 0.9, to = 1.1, num = 3 }
"PrcController.rc" = { from = 0.01, to = 1, num = 3, log = true }
"ArmPlant.dead_time" = { from = 0, to = 0.01, step = 0.005 }
"#,
    );
    let s = spec::load(&f).unwrap();
    assert_eq!(s.n_runs(), 3 * 10 * 3 * 3 * 3);
    let names: Vec<&str> = s.params().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "PrcController.rob",
            "ArmPlant.noise_seed",
            "ArmPlant.gain1",
            "PrcController.rc",
            "ArmPlant.dead_time"
        ]
    );
    assert_eq!(
        s.axes[1].values,
        (1..=10).map(Value::Integer).collect::<Vec<_>>()
    );
    assert_eq!(s.axes[2].values, [0.9, 1.0, 1.1].map(Value::Real).to_vec());
    let Value::Real(mid) = s.axes[3].values[1] else {
        panic!()
    };
    assert!((mid - 0.1).abs() < 1e-15);
    assert_eq!(
        s.axes[4].values,
        [0.0, 0.005, 0.01].map(Value::Real).to_vec()
    );
    // Last axis fastest: run = (((i0·10 + i1)·3 + i2)·3 + i3)·3 + i4.
    let (i0, i1, i2, i3, i4) = (2, 7, 1, 0, 2);
    let run = (((i0 * 10 + i1) * 3 + i2) * 3 + i3) * 3 + i4;
    let v = s.run_values(run);
    assert_eq!(v[0], Value::Real(1e5));
    assert_eq!(v[1], Value::Integer(8));
    assert_eq!(v[2], Value::Real(1.0));
    assert_eq!(v[4], Value::Real(0.01));
    // The run's system carries the values.
    let sys = s.system_for(run);
    let plant = sys
        .components
        .iter()
        .find(|c| c.name == "ArmPlant")
        .unwrap();
    let seed = plant.info.position("noise_seed").unwrap();
    assert!(plant.parameters.contains(&(seed, Value::Integer(8))));
}

// An independent implementation of the documented generator (docs/sweeps.md).
fn sm(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

fn u(seed: u64, m: u64, name: &str, j: u64) -> f64 {
    let mut h: u64 = 14695981039346656037;
    for b in name.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(1099511628211);
    }
    let key = sm(sm(sm(seed) ^ h) ^ m);
    ((sm(key ^ j) >> 11) as f64 + 0.5) / 9007199254740992.0
}

#[test]
fn monte_carlo_draws_follow_the_documented_formulas() {
    let (_d, f) = sweep_file(
        r#"
[axes]
"PrcController.rob" = [1e3, 1e4]
[monte_carlo]
runs = 500
seed = 7
"ArmPlant.gain1" = { uniform = [0.9, 1.1] }
"ArmPlant.dead_time" = { log_uniform = [1e-4, 1e-2] }
"ArmPlant.noise_std" = { normal = [0.1, 0.02] }
"ArmPlant.noise_seed" = { uniform = [1, 6] }
"#,
    );
    let s = spec::load(&f).unwrap();
    assert_eq!(s.n_runs(), 1000);
    let mut counts = [0usize; 6];
    let mut mean_n = 0.0;
    for run in 0..s.n_runs() {
        let m = (run % 500) as u64;
        let v = s.run_values(run);
        assert_eq!(v[0], Value::Real(if run < 500 { 1e3 } else { 1e4 }));
        let g = 0.9 + (1.1 - 0.9) * u(7, m, "ArmPlant.gain1", 0);
        let d =
            (1e-4f64.ln() + (1e-2f64.ln() - 1e-4f64.ln()) * u(7, m, "ArmPlant.dead_time", 0)).exp();
        let n = 0.1
            + 0.02
                * (-2.0 * u(7, m, "ArmPlant.noise_std", 0).ln()).sqrt()
                * (2.0 * std::f64::consts::PI * u(7, m, "ArmPlant.noise_std", 1)).cos();
        let k = 1 + (6.0 * u(7, m, "ArmPlant.noise_seed", 0)).floor() as i32;
        assert_eq!(v[1], Value::Real(g), "run {run}");
        assert_eq!(v[2], Value::Real(d), "run {run}");
        assert_eq!(v[3], Value::Real(n), "run {run}");
        assert_eq!(v[4], Value::Integer(k), "run {run}");
        assert!((0.9..=1.1).contains(&g) && (1e-4..=1e-2).contains(&d));
        counts[(k - 1) as usize] += 1;
        mean_n += n / 1000.0;
    }
    // Every integer of 1..=6 drawn, roughly evenly; the normal's mean near 0.1.
    assert!(counts.iter().all(|&c| c > 100), "{counts:?}");
    assert!((mean_n - 0.1).abs() < 0.004, "{mean_n}");
    // A draw depends on (seed, m, name) only: the same in a sweep with other parameters.
    let (_d2, f2) = sweep_file(
        "[monte_carlo]\nruns = 500\nseed = 7\n\"ArmPlant.gain1\" = { uniform = [0.9, 1.1] }\n",
    );
    let s2 = spec::load(&f2).unwrap();
    assert_eq!(s2.run_values(123)[0], s.run_values(123)[1]);
    assert_eq!(
        expand::draw(
            7,
            123,
            &s.monte_carlo.as_ref().unwrap().params[0].param,
            spec::Distribution::Uniform(0.9, 1.1)
        ),
        s.run_values(623)[1]
    );
}

#[test]
fn invalid_sweep_files_are_refused_with_located_messages() {
    let (_d, f) = sweep_file(
        r#"
[axes]
"Arm.gain1" = [1.0]
"ArmPlant.gain9" = [1.0]
"ArmPlant.y1" = [1.0]
"ArmPlant.noise_seed" = [1.5]
[monte_carlo]
runs = 3
"ArmPlant.gain1" = { triangular = [0, 1] }
"#,
    );
    let e = spec::load(&f).unwrap_err().to_string();
    assert!(e.contains("has 5 problems"), "{e}");
    for (line, text) in [
        (
            4,
            "no component named \"Arm\" (components: ArmPlant, PrcController)",
        ),
        (5, "ArmPlant has no variable \"gain9\""),
        (
            6,
            "ArmPlant.y1 is a output variable that cannot be given a value",
        ),
        (7, "ArmPlant.noise_seed is Integer: 1.5 is not such a value"),
        (10, "unknown distribution `triangular`"),
    ] {
        assert!(e.contains(&format!("s.toml:{line}:")), "line {line}: {e}");
        assert!(e.contains(text), "{text}: {e}");
    }
    let (_d, f) = sweep_file("[axes]\n\"PrcController.rob\" = [1e3]\nbogus = 1\n");
    let e = spec::load(&f).unwrap_err().to_string();
    assert!(e.contains("bogus"), "{e}");
    let (_d, f) = sweep_file("stopp = 3\n");
    let e = spec::load(&f).unwrap_err().to_string();
    assert!(
        e.contains("s.toml:2:1") && e.contains("unknown field `stopp`"),
        "{e}"
    );
}

const MIXED: &str = r#"
stop = 60.0
[axes]
"PrcController.rob" = [1e3, 1e4]
"ArmPlant.dead_time" = [0.0, 0.02]      # 0.02 s diverges within three periods
"PrcController.Np" = [20, 0]            # Np = 0 is refused by the FMU at initialization
[monte_carlo]
runs = 2
seed = 3
"ArmPlant.gain1" = { uniform = [0.95, 1.05] }
"#;

#[test]
fn results_are_identical_for_one_and_two_jobs_and_failures_are_results() {
    let (dir, f) = sweep_file(MIXED);
    let f = f.to_str().unwrap();
    let (o1, o2) = (dir.path().join("j1"), dir.path().join("j2"));
    prc_fmu(&[
        "sweep",
        f,
        "--jobs",
        "1",
        "-q",
        "--out",
        o1.to_str().unwrap(),
    ]);
    prc_fmu(&["sweep", f, "--jobs", "2", "--out", o2.to_str().unwrap()]);
    let read = |d: &Path, n: &str| std::fs::read_to_string(d.join(n)).unwrap();
    let (t1, t2) = (read(&o1, "sweep.csv"), read(&o2, "sweep.csv"));
    assert_eq!(without_timings(&t1), without_timings(&t2));
    assert_eq!(
        read(&o1, "sweep_periods.csv"),
        read(&o2, "sweep_periods.csv")
    );
    assert!(o2.join("sweep.png").is_file());

    let (head, rows) = read_table(&o1.join("sweep.csv"));
    assert_eq!(rows.len(), 16);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (np, dt, div, err) = (
        col("PrcController.Np"),
        col("ArmPlant.dead_time"),
        col("diverged"),
        col("error"),
    );
    let rms = col("rms_last:ArmPlant.y1");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i.to_string());
        if r[np] == "0" {
            assert!(
                r[err].contains("Np = 0 is out of its allowed range"),
                "{r:?}"
            );
            assert!(r[rms].is_empty());
        } else {
            assert!(r[err].is_empty(), "{r:?}");
            let diverged = r[dt] == "0.02";
            assert_eq!(r[div], if diverged { "1" } else { "0" }, "{r:?}");
            let e: f64 = r[rms].parse().unwrap();
            assert!(if diverged { e > 1e3 } else { e < 1.0 }, "{r:?}");
        }
    }
}

#[test]
fn metrics_equal_a_recomputation_from_each_runs_csv() {
    let (dir, f) = sweep_file(
        r#"
[set]
"ArmPlant.noise_std" = 0.1
[axes]
"PrcController.rob" = [1e3, 1e5]
"ArmPlant.noise_seed" = [1, 2]
"#,
    );
    let out = dir.path().join("o");
    prc_fmu(&[
        "sweep",
        f.to_str().unwrap(),
        "--save-runs",
        "--no-plot",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (head, rows) = read_table(&out.join("sweep.csv"));
    let (_, periods) = read_table(&out.join("sweep_periods.csv"));
    assert_eq!(rows.len(), 4);
    assert_eq!(periods.len(), 4 * 2 * 3);
    for r in &rows {
        let run = &r[0];
        let (h, data) = read_table(&out.join(format!("runs/run-{run}.csv")));
        assert_eq!(data.len(), 1201);
        for j in 1..=2 {
            let y = h
                .iter()
                .position(|c| *c == format!("ArmPlant.y{j}"))
                .unwrap();
            let rf = h
                .iter()
                .position(|c| *c == format!("PrcController.r{j}"))
                .unwrap();
            let e: Vec<f64> = data
                .iter()
                .map(|d| d[y].parse::<f64>().unwrap() - d[rf].parse::<f64>().unwrap())
                .collect();
            // The last period: t in (40, 60], i.e. the last 400 rows.
            let last = &e[801..];
            let rms = (last.iter().map(|x| x * x).sum::<f64>() / 400.0).sqrt();
            let max = last.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let got = |n: &str| -> f64 {
                r[head.iter().position(|c| c == n).unwrap()]
                    .parse()
                    .unwrap()
            };
            let rel = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
            assert!(rel(got(&format!("rms_last:ArmPlant.y{j}")), rms));
            assert_eq!(got(&format!("max_last:ArmPlant.y{j}")), max);
            for p in 1..=3 {
                let w = &e[(p - 1) * 400 + 1..=p * 400];
                let want = (w.iter().map(|x| x * x).sum::<f64>() / 400.0).sqrt();
                let row = periods
                    .iter()
                    .find(|q| {
                        q[0] == *run && q[1] == format!("ArmPlant.y{j}") && q[2] == p.to_string()
                    })
                    .unwrap();
                assert!(rel(row[3].parse().unwrap(), want), "{row:?} {want}");
            }
        }
    }
    // rob and the noise realization matter (the noise is on).
    let c = head
        .iter()
        .position(|c| c == "rms_last:ArmPlant.y1")
        .unwrap();
    assert_ne!(rows[0][c], rows[1][c]);
    assert_ne!(rows[0][c], rows[2][c]);
}

#[test]
fn only_runs_and_list_runs_agree_with_the_full_sweep() {
    let (dir, f) = sweep_file(
        "[axes]\n\"PrcController.rob\" = [1e3, 1e4, 1e5]\n[monte_carlo]\nruns = 2\nseed = 1\n\"ArmPlant.gain1\" = { normal = [1.0, 0.02] }\n",
    );
    let f = f.to_str().unwrap();
    let list = prc_fmu(&["sweep", f, "--list-runs"]);
    let v: serde_json::Value = serde_json::from_slice(&list.stdout).unwrap();
    assert_eq!(v["n_runs"], 6);
    assert_eq!(v["parameters"][1], "ArmPlant.gain1");
    assert_eq!(v["runs"][5]["values"][0], 1e5);
    let files = v["files"].as_array().unwrap();
    assert!(
        files
            .iter()
            .any(|p| p.as_str().unwrap().ends_with("PrcController.fmu"))
    );
    let (all, part) = (dir.path().join("all"), dir.path().join("part"));
    prc_fmu(&[
        "sweep",
        f,
        "-q",
        "--no-plot",
        "--out",
        all.to_str().unwrap(),
    ]);
    prc_fmu(&[
        "sweep",
        f,
        "-q",
        "--no-plot",
        "--only-runs",
        "4,1-2",
        "--out",
        part.to_str().unwrap(),
    ]);
    let a = without_timings(&std::fs::read_to_string(all.join("sweep.csv")).unwrap());
    let p = without_timings(&std::fs::read_to_string(part.join("sweep.csv")).unwrap());
    assert_eq!(
        p,
        vec![a[0].clone(), a[2].clone(), a[3].clone(), a[5].clone()]
    );
    let gain: f64 = a[6][2].parse().unwrap();
    assert_eq!(gain, v["runs"][5]["values"][1].as_f64().unwrap());
}

#[test]
fn a_run_past_its_timeout_is_stopped_and_recorded_and_an_ssp_base_works() {
    // 10 000 simulated seconds take far longer than 50 ms: the watchdog stops each run at a
    // step boundary; the sweep records the timeout and goes on.
    let (dir, f) = sweep_file(
        "stop = 10000.0\ntimeout_s = 0.05\n[axes]\n\"PrcController.rob\" = [1e3, 1e4]\n",
    );
    let out = dir.path().join("t");
    let t0 = std::time::Instant::now();
    prc_fmu(&[
        "sweep",
        f.to_str().unwrap(),
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(t0.elapsed().as_secs_f64() < 30.0);
    let (head, rows) = read_table(&out.join("sweep.csv"));
    let err = head.iter().position(|h| h == "error").unwrap();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert!(r[err].contains("timed out: stopped at t = "), "{r:?}");
    }
    // The base system may be the SSP package: its runs complete like the TOML system
    // file's (an SSP carries no [report], so it has no tracking metrics).
    let ssp = root().join("target/fmu/ArmPrc.ssp");
    let body = "stop = 20.0\n[axes]\n\"PrcController.rob\" = [1e3, 1e5]\n";
    let d2 = tempfile::tempdir().unwrap();
    let s_ssp = d2.path().join("ssp.toml");
    std::fs::write(
        &s_ssp,
        format!("system = {:?}\n{body}", ssp.display().to_string()),
    )
    .unwrap();
    let (_d3, s_toml) = sweep_file(body);
    let (a, b) = (d2.path().join("a"), d2.path().join("b"));
    prc_fmu(&[
        "sweep",
        s_ssp.to_str().unwrap(),
        "-q",
        "--out",
        a.to_str().unwrap(),
    ]);
    prc_fmu(&[
        "sweep",
        s_toml.to_str().unwrap(),
        "-q",
        "--out",
        b.to_str().unwrap(),
    ]);
    let (ha, ra) = read_table(&a.join("sweep.csv"));
    let (hb, rb) = read_table(&b.join("sweep.csv"));
    assert_eq!(ra.len(), 2);
    let e = ha.iter().position(|h| h == "error").unwrap();
    assert!(ra.iter().all(|r| r[e].is_empty()), "{ra:?}");
    assert!(!ha.iter().any(|h| h.starts_with("rms_last:")));
    assert!(hb.iter().any(|h| h.starts_with("rms_last:")));
    assert_eq!(rb.len(), 2);
}
