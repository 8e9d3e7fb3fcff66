//! `cargo xtask study restitution [--quick]`: the effective restitution of a column of N beads
//! hitting a wall, the N at which it collapses, and what the TC model and the speed threshold
//! make of it.
//!
//! The full run writes `docs/restitution.md`, `docs/figures/restitution*.csv` and
//! `docs/figures/restitution*.svg`; `--quick` (for CI) writes the same files under
//! `target/study/` so the committed documents always show the full run.

use super::column::{run, Reg, Run};
use crate::plot::{Plot, Series, Style};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Safety cap on collisions for an unregularised run.
const CAP_NONE: u64 = 5_000_000;
/// Safety cap on collisions for a regularised run.
const CAP_REG: u64 = 20_000_000;
/// "Practically vanishes": e_eff below this (or a collapse).
const VANISH: f64 = 1e-3;
/// Largest N scanned when looking for the collapse threshold.
const N_SCAN_MAX: usize = 1500;
/// Largest N in the e_eff(N) table.
const N_TABLE: usize = 200;

/// One (e, e_w) scan over N without regularisation.
struct Scan {
    e: f64,
    ew: f64,
    /// Runs for N = 1, 2, … up to the first N whose collapse leaves the last bead untouched
    /// (or `N_SCAN_MAX`).
    runs: Vec<Run>,
    /// The N from which every longer column is known to collapse (last bead untouched at
    /// detection), if found.
    sticks: Option<usize>,
    seconds: f64,
}

impl Scan {
    /// Smallest N with status collapse.
    fn first_collapse(&self) -> Option<usize> {
        self.runs
            .iter()
            .find(|r| r.status == "collapse")
            .map(|r| r.n)
    }
    /// Smallest N with e_eff < VANISH or a collapse.
    fn first_vanish(&self) -> Option<usize> {
        self.runs
            .iter()
            .find(|r| r.status == "collapse" || (r.status == "completed" && r.e_eff < VANISH))
            .map(|r| r.n)
    }
    /// Smallest N that did not reach quiescence (collapse or collision cap).
    fn first_unfinished(&self) -> Option<usize> {
        self.runs
            .iter()
            .find(|r| r.status != "completed")
            .map(|r| r.n)
    }
    /// Largest N that completed (reached quiescence) below the sticking N.
    fn last_completed(&self) -> Option<usize> {
        self.runs
            .iter()
            .filter(|r| r.status == "completed")
            .map(|r| r.n)
            .max()
    }
    fn capped(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.status == "collision_cap")
            .count()
    }
}

fn scan(e: f64, ew: f64, n_max: usize) -> Scan {
    let clock = Instant::now();
    let mut runs = Vec::new();
    let mut sticks = None;
    let mut n = 0;
    while n < n_max {
        // Every N up to 100, then steps of 2 % (the threshold is then known to 2 %).
        n += if n < 100 { 1 } else { n.div_ceil(50) };
        let r = run(n, e, ew, Reg::None, CAP_NONE);
        let stop = r.status == "collapse" && !r.last_touched;
        runs.push(r);
        if stop {
            sticks = Some(n);
            break;
        }
        // Three runs in a row that did not reach quiescence (collapse or cap): beyond the
        // threshold, and each further run costs the whole cap. Stop scanning.
        if runs.len() >= 3
            && runs[runs.len() - 3..]
                .iter()
                .all(|r| r.status != "completed")
        {
            break;
        }
    }
    Scan {
        e,
        ew,
        runs,
        sticks,
        seconds: clock.elapsed().as_secs_f64(),
    }
}

/// Where the outputs go.
struct Out {
    docs: PathBuf,
    figures: PathBuf,
}

impl Out {
    fn new(quick: bool) -> Self {
        let root = crate::root();
        if quick {
            let base = root.join("target").join("study");
            Self {
                docs: base.clone(),
                figures: base,
            }
        } else {
            Self {
                docs: root.join("docs"),
                figures: root.join("docs").join("figures"),
            }
        }
    }
    fn figure(&self, name: &str, text: &str) -> Result<(), String> {
        let p = self.figures.join(name);
        crate::write(&p, text)?;
        println!("wrote {}", p.display());
        Ok(())
    }
}

fn g(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

fn opt(n: Option<usize>) -> String {
    n.map_or_else(|| "—".into(), |n| n.to_string())
}

/// Timing of a short run: repeat it until 50 ms have passed and take the mean.
fn timed(n: usize, e: f64, ew: f64, reg: Reg, cap: u64) -> Run {
    let mut r = run(n, e, ew, reg, cap);
    if r.seconds < 0.05 {
        let clock = Instant::now();
        let mut k = 0u32;
        while clock.elapsed().as_secs_f64() < 0.05 {
            r = run(n, e, ew, reg, cap);
            k += 1;
        }
        r.seconds = clock.elapsed().as_secs_f64() / f64::from(k);
    }
    r
}

/// `cargo xtask study restitution`.
pub fn restitution(quick: bool) -> Result<bool, String> {
    let clock = Instant::now();
    let out = Out::new(quick);
    let table_es: &[f64] = if quick {
        &[0.5, 0.9]
    } else {
        &[0.5, 0.7, 0.8, 0.9, 0.95, 0.99]
    };
    let extra_es: &[f64] = if quick { &[] } else { &[0.6, 0.85, 0.93, 0.97] };

    // 1. Unregularised scans: e_eff(N) and the collapse threshold.
    let mut scans = Vec::new();
    for &e in table_es.iter().chain(extra_es) {
        let ews: &[f64] = if table_es.contains(&e) {
            &[1.0, e]
        } else {
            &[1.0]
        };
        for &ew in ews {
            let s = scan(e, ew, N_SCAN_MAX);
            println!(
                "scan e = {e}, e_w = {ew}: {} runs, first collapse N = {}, e_eff < {VANISH:e} from N = {}, sticks from N = {} ({:.1} s)",
                s.runs.len(),
                opt(s.first_collapse()),
                opt(s.first_vanish()),
                opt(s.sticks),
                s.seconds
            );
            scans.push(s);
        }
    }
    let mut csv = String::from(
        "e,e_w,N,status,e_eff,energy_ratio,pair_collisions,wall_collisions,end_time,seconds,source,collapse_particles\n",
    );
    for s in scans.iter().filter(|s| table_es.contains(&s.e)) {
        for n in 1..=N_TABLE {
            match s.runs.iter().find(|r| r.n == n) {
                Some(r) => {
                    let _ = writeln!(
                        csv,
                        "{},{},{},{},{:e},{:e},{},{},{:e},{:.4e},run,{}",
                        s.e,
                        s.ew,
                        n,
                        r.status,
                        r.e_eff,
                        r.energy_ratio,
                        r.pair,
                        r.wall,
                        r.time,
                        r.seconds,
                        r.culprits
                            .iter()
                            .map(ToString::to_string)
                            .collect::<Vec<_>>()
                            .join(";")
                    );
                }
                None => {
                    if let Some(n0) = s.sticks.filter(|&n0| n > n0) {
                        let _ = writeln!(
                            csv,
                            "{},{},{},collapse,,,,,,,inferred from N={n0},",
                            s.e, s.ew, n
                        );
                    }
                }
            }
        }
    }
    out.figure("restitution.csv", &csv)?;
    for (ew_is_e, name) in [(false, "restitution.svg"), (true, "restitution-ew-e.svg")] {
        let series = scans
            .iter()
            .filter(|s| table_es.contains(&s.e) && ((s.ew == s.e) == ew_is_e || s.e == 1.0))
            .map(|s| {
                let pts = s
                    .runs
                    .iter()
                    .filter(|r| r.status == "completed" && r.n <= N_TABLE.max(600))
                    .map(|r| (r.n as f64, r.e_eff))
                    .collect();
                Series::new(format!("e = {}", s.e), pts, Style::LinePoints)
            })
            .collect();
        let plot = Plot {
            title: format!(
                "Column of N beads hitting a wall, e_w = {}: completed runs",
                if ew_is_e { "e" } else { "1" }
            ),
            xlabel: "N (beads)".into(),
            ylabel: "e_eff = sqrt(E_f / E_i)".into(),
            logx: true,
            logy: true,
            series,
        };
        out.figure(name, &plot.svg())?;
    }

    // 2. Threshold scaling.
    let mut scaling = String::from("e,e_w,first_collapse_N,first_unfinished_N,first_vanish_N,last_completed_N,sticks_from_N,runs,capped_runs,seconds\n");
    for s in &scans {
        let _ = writeln!(
            scaling,
            "{},{},{},{},{},{},{},{},{},{:.2}",
            s.e,
            s.ew,
            opt(s.first_collapse()),
            opt(s.first_unfinished()),
            opt(s.first_vanish()),
            opt(s.last_completed()),
            opt(s.sticks),
            s.runs.len(),
            s.capped(),
            s.seconds
        );
    }
    out.figure("restitution-threshold.csv", &scaling)?;
    let fits = Fits::new(&scans);
    let mut thr_series = Vec::new();
    for ew_is_e in [false, true] {
        let pts: Vec<(f64, f64)> = scans
            .iter()
            .filter(|s| (s.ew == s.e) == ew_is_e && s.e < 1.0)
            .filter_map(|s| s.first_unfinished().map(|n| (1.0 / (1.0 - s.e), n as f64)))
            .collect();
        let mut pts = pts;
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        thr_series.push(Series::new(
            format!("N_c, e_w = {}", if ew_is_e { "e" } else { "1" }),
            pts,
            Style::Points,
        ));
    }
    let xs: Vec<f64> = (0..=40)
        .map(|k| 10f64.powf(0.3 + 0.05 * f64::from(k)))
        .collect();
    thr_series.push(Series::new(
        format!("{:.2}/(1-e)", fits.a),
        xs.iter().map(|&x| (x, fits.a * x)).collect(),
        Style::Dashed,
    ));
    thr_series.push(Series::new(
        format!("{:.2} ln(1/(1-e))/(1-e)", fits.b),
        xs.iter().map(|&x| (x, fits.b * x * x.ln())).collect(),
        Style::Line,
    ));
    let plot = Plot {
        title: "Smallest collapsing column against 1/(1 - e)".into(),
        xlabel: "1/(1 - e)".into(),
        ylabel: "N_c".into(),
        logx: true,
        logy: true,
        series: thr_series,
    };
    out.figure("restitution-threshold.svg", &plot.svg())?;

    // 3. The TC model and the speed threshold above and below the threshold.
    let tc_es: &[f64] = if quick {
        &[0.9]
    } else {
        &[0.5, 0.7, 0.9, 0.95, 0.99]
    };
    let tc_ns: &[usize] = if quick {
        &[20, 50]
    } else {
        &[10, 50, 100, 200]
    };
    let tcs: Vec<f64> = (1..=if quick { 4 } else { 6 })
        .map(|k| 10f64.powi(-k))
        .collect();
    let mut reg_csv = String::from(
        "e,e_w,N,regularisation,parameter,status,e_eff,pair_collisions,wall_collisions,seconds\n",
    );
    let mut reg_rows: Vec<(f64, usize, Reg, Option<Run>)> = Vec::new();
    for &e in tc_es {
        for &n in tc_ns {
            for (kind, make) in [
                ("tc", Reg::Tc as fn(f64) -> Reg),
                ("speed", Reg::Speed as fn(f64) -> Reg),
            ] {
                let mut capped = false;
                for &p in &tcs {
                    let reg = make(p);
                    if capped {
                        reg_rows.push((e, n, reg, None));
                        continue;
                    }
                    let r = run(n, e, 1.0, reg, CAP_REG);
                    capped = r.status == "collision_cap";
                    let _ = writeln!(
                        reg_csv,
                        "{e},1,{n},{kind},{p:e},{},{:e},{},{},{:.4e}",
                        r.status, r.e_eff, r.pair, r.wall, r.seconds
                    );
                    reg_rows.push((e, n, reg, Some(r)));
                }
            }
        }
        println!(
            "regularised runs for e = {e} done ({:.0} s so far)",
            clock.elapsed().as_secs_f64()
        );
    }
    out.figure("restitution-regularised.csv", &reg_csv)?;

    // 3b. How e_eff is spread over t_c for a collapsing column.
    let (spread_e, spread_n) = (0.9, 50);
    let decades: Vec<i32> = if quick {
        vec![2, 3]
    } else {
        vec![2, 3, 4, 5, 6, 7]
    };
    let per_decade = if quick { 5 } else { 12 };
    let mut spread = Vec::new();
    let mut spread_pts = Vec::new();
    let mut spread_csv = String::from("t_c,status,e_eff,collisions,seconds\n");
    for &d in &decades {
        let mut vals = Vec::new();
        for k in 0..per_decade {
            let tc = 10f64.powf(-f64::from(d) - f64::from(k) / f64::from(per_decade));
            let r = run(spread_n, spread_e, 1.0, Reg::Tc(tc), CAP_REG);
            let _ = writeln!(
                spread_csv,
                "{tc:e},{},{:e},{},{:.4e}",
                r.status,
                r.e_eff,
                r.collisions(),
                r.seconds
            );
            if r.status == "completed" {
                vals.push(r.e_eff);
                spread_pts.push((tc, r.e_eff));
            }
        }
        vals.sort_by(f64::total_cmp);
        spread.push((d, vals));
    }
    out.figure("restitution-tc-spread.csv", &spread_csv)?;
    let plot = Plot {
        title: format!("TC model: e_eff against t_c (e = {spread_e}, N = {spread_n}, e_w = 1)"),
        xlabel: "t_c".into(),
        ylabel: "e_eff".into(),
        logx: true,
        logy: true,
        series: vec![Series::new("completed runs", spread_pts, Style::Points)],
    };
    out.figure("restitution-tc-spread.svg", &plot.svg())?;

    // 4. Convergence against run time as the regularisation parameter goes to zero.
    let conv_cases: [(f64, usize); 2] = [(0.9, 30), (0.9, 50)];
    let params: Vec<f64> = (1..=if quick { 6 } else { 12 })
        .map(|k| 10f64.powi(-k))
        .collect();
    let mut conv_csv = String::from(
        "e,N,regularisation,parameter,status,e_eff,reference,abs_error_e_eff,rel_error_energy,collisions,seconds\n",
    );
    let mut conv_series = Vec::new();
    let mut conv_rows = Vec::new();
    for &(e, n) in &conv_cases {
        let exact = run(n, e, 1.0, Reg::None, CAP_NONE);
        for (kind, make) in [
            ("TC", Reg::Tc as fn(f64) -> Reg),
            ("speed threshold", Reg::Speed as fn(f64) -> Reg),
        ] {
            let runs: Vec<(f64, Run)> = params
                .iter()
                .map(|&p| (p, timed(n, e, 1.0, make(p), CAP_REG)))
                .collect();
            // Reference: the unregularised run if it completed, else the smallest parameter.
            let (reference, ref_name) = if exact.status == "completed" {
                (exact.e_eff, "unregularised")
            } else {
                (
                    runs.iter()
                        .rev()
                        .find(|(_, r)| r.status == "completed")
                        .map_or(f64::NAN, |(_, r)| r.e_eff),
                    "smallest parameter that completed",
                )
            };
            let mut pts = Vec::new();
            for (p, r) in &runs {
                let err = (r.e_eff - reference).abs();
                let rel_energy = (r.energy_ratio - reference * reference).abs()
                    / (reference * reference).max(f64::MIN_POSITIVE);
                let _ = writeln!(
                    conv_csv,
                    "{e},{n},{kind},{p:e},{},{:e},{:e},{:e},{:e},{},{:.4e}",
                    r.status,
                    r.e_eff,
                    reference,
                    err,
                    rel_energy,
                    r.collisions(),
                    r.seconds
                );
                if err > 0.0 && r.status == "completed" {
                    pts.push((r.seconds, err));
                }
            }
            conv_series.push(Series::new(
                format!("{kind}, N = {n}"),
                pts,
                Style::LinePoints,
            ));
            conv_rows.push((e, n, kind, exact.status, ref_name, reference, runs));
        }
    }
    out.figure("restitution-convergence.csv", &conv_csv)?;
    let plot = Plot {
        title: "Error of e_eff against run time as t_c, v_min -> 0 (e = 0.9, e_w = 1)".into(),
        xlabel: "wall-clock seconds per run".into(),
        ylabel: "|e_eff - reference|".into(),
        logx: true,
        logy: true,
        series: conv_series,
    };
    out.figure("restitution-convergence.svg", &plot.svg())?;

    let total = clock.elapsed().as_secs_f64();
    let doc = document(&Doc {
        quick,
        scans: &scans,
        table_es,
        fits: &fits,
        reg_rows: &reg_rows,
        tcs: &tcs,
        spread: &spread,
        spread_case: (spread_e, spread_n),
        conv_rows: &conv_rows,
        total,
    });
    let path = out.docs.join("restitution.md");
    crate::write(&path, &doc)?;
    println!("wrote {} ({total:.0} s in all)", path.display());
    let capped: usize = scans.iter().map(Scan::capped).sum();
    if capped > 0 {
        println!("warning: {capped} unregularised runs hit the collision cap of {CAP_NONE}");
    }
    Ok(true)
}

/// Fits of the collapse threshold N_c (e_w = 1, e ≥ 0.8).
struct Fits {
    /// N_c ≈ a/(1 − e).
    a: f64,
    /// Relative spread of N_c (1 − e) over the fitted points.
    a_spread: f64,
    /// N_c ≈ b ln(1/(1 − e))/(1 − e).
    b: f64,
    /// Relative spread of N_c (1 − e)/ln(1/(1 − e)).
    b_spread: f64,
    /// N_c (1 − e) ≈ c0 + c1 ln(1/(1 − e)) (least squares).
    c: (f64, f64),
    points: usize,
}

impl Fits {
    fn new(scans: &[Scan]) -> Self {
        let pts: Vec<(f64, f64)> = scans
            .iter()
            .filter(|s| s.ew == 1.0 && s.e >= 0.8)
            .filter_map(|s| s.first_unfinished().map(|n| (s.e, n as f64)))
            .collect();
        let stats = |v: Vec<f64>| {
            let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
            let sd =
                (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(1) as f64).sqrt();
            (m, sd / m)
        };
        let (a, a_spread) = stats(pts.iter().map(|(e, n)| n * (1.0 - e)).collect());
        let (b, b_spread) = stats(
            pts.iter()
                .map(|(e, n)| n * (1.0 - e) / (1.0 / (1.0 - e)).ln())
                .collect(),
        );
        let xy: Vec<(f64, f64)> = pts
            .iter()
            .map(|(e, n)| ((1.0 / (1.0 - e)).ln(), n * (1.0 - e)))
            .collect();
        let k = xy.len() as f64;
        let (sx, sy) = xy.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
        let (mx, my) = (sx / k, sy / k);
        let sxx: f64 = xy.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
        let sxy: f64 = xy.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
        let c1 = if sxx > 0.0 { sxy / sxx } else { f64::NAN };
        Self {
            a,
            a_spread,
            b,
            b_spread,
            c: (my - c1 * mx, c1),
            points: pts.len(),
        }
    }
}

type ConvRow = (
    f64,
    usize,
    &'static str,
    &'static str,
    &'static str,
    f64,
    Vec<(f64, Run)>,
);

struct Doc<'a> {
    quick: bool,
    scans: &'a [Scan],
    table_es: &'a [f64],
    fits: &'a Fits,
    reg_rows: &'a [(f64, usize, Reg, Option<Run>)],
    tcs: &'a [f64],
    spread: &'a [(i32, Vec<f64>)],
    spread_case: (f64, usize),
    conv_rows: &'a [ConvRow],
    total: f64,
}

fn document(d: &Doc) -> String {
    let mut s = String::new();
    let fig = |name: &str| -> String {
        if d.quick {
            name.to_string()
        } else {
            format!("figures/{name}")
        }
    };
    let _ = writeln!(
        s,
        "# Effective restitution of a column hitting a wall\n\n\
         *Generated by `cargo xtask study restitution`{} in {:.0} s on one core; edit the\n\
         generator (`xtask/src/study/restitution.rs`), not this file.*\n",
        if d.quick { " --quick" } else { "" },
        d.total
    );
    s.push_str(INTRO);
    let _ = writeln!(s, "\n## 1. Where the column collapses\n");
    let _ = writeln!(
        s,
        "Criteria. **Collapse**: the run stops with `Status::Collapse` (the detector saw a window of\n\
         max(8N, 1024) events span ≤ 64 ulp of the clock, or 10¹² times less time than the window\n\
         before). **Practically vanishes**: e_eff < {VANISH:e} or a collapse. A collapse that leaves\n\
         the last bead (the one farthest from the wall) untouched is reached identically by every\n\
         longer column — beads further out still move rigidly at −1 when it is detected — so the scan\n\
         stops there (\"sticks from\") and the table marks all larger N as collapse, inferred.\n\
         N is scanned in steps of 1 up to 100 and in steps of 2 % beyond, so thresholds above 100\n\
         are known to 2 %. The scan also stops after three runs in a row that do not reach\n\
         quiescence; larger N are then `not run`. Every run is capped at {CAP_NONE} collisions; a capped run (`cap`) is a\n\
         near-collapse that had not become quiescent by then, and counts as neither.\n"
    );
    s.push_str("| e | e_w | e_eff < 10⁻³ from N | first N not quiescent within the cap | first collapse detected N_c | last N that completes | sticks from N | runs | capped | seconds |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for sc in d.scans {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
            sc.e,
            if sc.ew == sc.e && sc.e != 1.0 {
                "e".to_string()
            } else {
                sc.ew.to_string()
            },
            opt(sc.first_vanish()),
            opt(sc.first_unfinished()),
            opt(sc.first_collapse()),
            opt(sc.last_completed()),
            opt(sc.sticks),
            sc.runs.len(),
            sc.capped(),
            sc.seconds
        );
    }
    let _ = writeln!(
        s,
        "\n![e_eff against N, e_w = 1]({})\n\n![e_eff against N, e_w = e]({})\n\n\
         The full table (every N from 1 to {N_TABLE}, with status, collisions and run time) is\n\
         [`{}`]({}); rows marked `inferred` were not run, for the reason above.\n",
        fig("restitution.svg"),
        fig("restitution-ew-e.svg"),
        fig("restitution.csv"),
        fig("restitution.csv"),
    );
    s.push_str("Selected values of e_eff (completed runs; `C` = collapse):\n\n| N |");
    let sel = [1usize, 2, 3, 5, 10, 20, 30, 50, 100, 150, 200];
    let cols: Vec<&Scan> = d
        .scans
        .iter()
        .filter(|sc| d.table_es.contains(&sc.e))
        .collect();
    for sc in &cols {
        let _ = write!(
            s,
            " e={} e_w={} |",
            sc.e,
            if sc.ew == 1.0 { "1" } else { "e" }
        );
    }
    s.push_str("\n|---|");
    for _ in &cols {
        s.push_str("---|");
    }
    s.push('\n');
    for n in sel {
        let _ = write!(s, "| {n} |");
        for sc in &cols {
            let cell = match sc.runs.iter().find(|r| r.n == n) {
                Some(r) if r.status == "completed" => g(r.e_eff),
                Some(r) if r.status == "collapse" => "C".into(),
                Some(_) => "cap".into(),
                None if sc.sticks.is_some_and(|n0| n > n0) => "C".into(),
                None => "not run".into(),
            };
            let _ = write!(s, " {cell} |");
        }
        s.push('\n');
    }
    let f = d.fits;
    let _ = writeln!(
        s,
        "\n### Scaling with 1 − e\n\n\
         N_c here is the first N that does not reach quiescence within the cap (collapse\n\
         detected or cap hit), at e_w = 1 and e ≥ 0.8 ({} values of e):\n\n\
         - N_c (1 − e) = {:.2} on average, relative spread {:.0} %;\n\
         - N_c (1 − e) / ln(1/(1 − e)) = {:.2} on average, relative spread {:.0} %;\n\
         - least squares N_c (1 − e) = {:.2} + {:.2} ln(1/(1 − e)).\n\n\
         ![N_c against 1/(1-e)]({})\n\n\
         The data and the e_w = e scans are in [`restitution-threshold.csv`]({}).\n",
        f.points,
        f.a,
        100.0 * f.a_spread,
        f.b,
        100.0 * f.b_spread,
        f.c.0,
        f.c.1,
        fig("restitution-threshold.svg"),
        fig("restitution-threshold.csv"),
    );
    s.push_str(SCALING);

    // Regularised.
    let _ = writeln!(
        s,
        "\n## 2. With a regularisation: e_eff against t_c and v_min\n\n\
         e_w = 1, run to quiescence, cap {CAP_REG} collisions (a capped run is marked `cap` and the\n\
         smaller parameters of that row are not run: `—`). The time unit is gap/speed = 1, so t_c is\n\
         measured in units of the initial free-flight time between beads.\n"
    );
    for (kind, is) in [
        (
            "TC model, t_c",
            (|r: &Reg| matches!(r, Reg::Tc(_))) as fn(&Reg) -> bool,
        ),
        ("speed threshold, v_min", |r: &Reg| {
            matches!(r, Reg::Speed(_))
        }),
    ] {
        let _ = write!(s, "\n**{kind}** =\n\n| e | N |");
        for p in d.tcs {
            let _ = write!(s, " {p:e} |");
        }
        s.push_str(" unregularised |\n|---|---|");
        for _ in d.tcs {
            s.push_str("---|");
        }
        s.push_str("---|\n");
        let mut keys: Vec<(f64, usize)> = Vec::new();
        for (e, n, _, _) in d.reg_rows {
            if !keys.contains(&(*e, *n)) {
                keys.push((*e, *n));
            }
        }
        for (e, n) in keys {
            let _ = write!(s, "| {e} | {n} |");
            for (_, _, _, r) in d
                .reg_rows
                .iter()
                .filter(|(e2, n2, reg, _)| *e2 == e && *n2 == n && is(reg))
            {
                let cell = match r {
                    Some(r) if r.status == "completed" => g(r.e_eff),
                    Some(r) => r.status.to_string(),
                    None => "—".into(),
                };
                let _ = write!(s, " {cell} |");
            }
            let base = d.scans.iter().find(|sc| sc.e == e && sc.ew == 1.0).map_or(
                "—".to_string(),
                |sc| match sc.runs.get(n - 1) {
                    Some(r) if r.status == "completed" => g(r.e_eff),
                    Some(r) => r.status.to_string(),
                    None if sc.sticks.is_some_and(|n0| n > n0) => "collapse".into(),
                    None => "—".into(),
                },
            );
            let _ = writeln!(s, " {base} |");
        }
    }
    let _ = writeln!(
        s,
        "\nCollision counts and run times: [`restitution-regularised.csv`]({}).\n",
        fig("restitution-regularised.csv")
    );
    let _ = writeln!(
        s,
        "### How e_eff is spread over t_c (e = {}, N = {}, e_w = 1)\n\n\
         {} values of t_c per decade, log-spaced; completed runs only.\n\n\
         | decade of t_c | runs completed | min | lower quartile | median | upper quartile | max |\n|---|---|---|---|---|---|---|",
        d.spread_case.0,
        d.spread_case.1,
        d.spread.first().map_or(0, |_| d.spread_per_decade())
    );
    for (dec, v) in d.spread {
        if v.is_empty() {
            let _ = writeln!(s, "| 10^-{} … 10^-{} | 0 | | | | | |", dec + 1, dec);
            continue;
        }
        let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
        let _ = writeln!(
            s,
            "| 10^-{} … 10^-{} | {} | {} | {} | {} | {} | {} |",
            dec + 1,
            dec,
            v.len(),
            g(q(0.0)),
            g(q(0.25)),
            g(q(0.5)),
            g(q(0.75)),
            g(q(1.0))
        );
    }
    let _ = writeln!(
        s,
        "\nEvery run: [`restitution-tc-spread.csv`]({}).\n",
        fig("restitution-tc-spread.csv")
    );
    s.push_str(TC_TEXT);

    // Convergence.
    let _ = writeln!(
        s,
        "\n## 3. Error against run time as the parameter goes to zero\n\n\
         e = 0.9, e_w = 1. Run times are wall-clock seconds of one run on one core (short runs\n\
         repeated for 50 ms and averaged). The reference is the unregularised run where it\n\
         completes, else the run with the smallest parameter. The relative energy error equals\n\
         the error of e_eff² = E_f/E_i.\n"
    );
    for (e, n, kind, status, ref_name, reference, runs) in d.conv_rows {
        let _ = writeln!(
            s,
            "\n**{kind}, N = {n}, e = {e}** — unregularised run: {status}; reference ({ref_name}) e_eff = {}\n\n\
             | parameter | status | e_eff | error of e_eff | rel. error of E_f | collisions | seconds |\n|---|---|---|---|---|---|---|",
            g(*reference)
        );
        for (p, r) in runs {
            let (ee, err, rel) = if r.status == "completed" {
                let err = (r.e_eff - reference).abs();
                let rel = (r.energy_ratio - reference * reference).abs() / (reference * reference);
                (g(r.e_eff), g(err), g(rel))
            } else {
                ("—".into(), "—".into(), "—".into())
            };
            let _ = writeln!(
                s,
                "| {p:e} | {} | {ee} | {err} | {rel} | {} | {:.2e} |",
                r.status,
                r.collisions(),
                r.seconds
            );
        }
    }
    let _ = writeln!(
        s,
        "\n![error against run time]({})\n\nPoints with error exactly 0 cannot be drawn on a log axis and are left out. Data:\n[`restitution-convergence.csv`]({}).\n",
        fig("restitution-convergence.svg"),
        fig("restitution-convergence.csv")
    );
    s.push_str(CONV_TEXT);
    s.push_str(LIT_TEXT);
    s
}

impl Doc<'_> {
    fn spread_per_decade(&self) -> usize {
        if self.quick {
            5
        } else {
            12
        }
    }
}

const INTRO: &str = "\
## Set-up

N point beads (radius 0, mass 1) at x = 1, 2, …, N, all with velocity −1, move toward a resting
hard wall at x = 0; the far end is open. Pair restitution e, wall restitution e_w (both e_w = 1
and e_w = e are studied). The run ends when no further collision can happen (every pair
separating, the first bead leaving the wall): `Stop::Quiescent`. The effective restitution of
the column is e_eff = sqrt(E_f/E_i) with E_i = N/2. For e = 1 every velocity passes through the
chain unchanged and e_eff = 1 exactly.

Every run uses the library directly (`edmd_1d::Chain` with `edmd_core::Simulation` and the
`EventHeap` scheduler), one run per (e, e_w, N, regularisation), single-threaded.

**How a collapse enters the table.** Without regularisation a collapse is an infinite number of
collisions in finite time; the run stops with status `collapse` at the moment of detection, in
the middle of the process, and the state then is not a final state. Such a run has **no e_eff**:
the table says `collapse` and the CSV keeps the energy at detection only as a diagnostic
(`e_eff` column of a `collapse` row = sqrt(E/E_i) at detection; the particles further out may
not yet have collided at all). A value for e_eff beyond the threshold exists only under a
regularisation and then depends on its parameter (section 2).
";

const SCALING: &str = "
**Reading.** Below the threshold the column loses energy smoothly with N (for e near 1 roughly
like e^(N−1): every bead's velocity has to pass through the others). Near the threshold the
runs become long — clusters that almost collapse, up to millions of collisions — and e_eff falls
by orders of magnitude within a few beads, so the e_eff < 10⁻³ criterion is met some beads before
the first collapse (compare the two columns). At and beyond N_c the beads next to the wall
collapse; with e_w = 1 the wall acts as a particle of infinite mass, the collapsing cluster comes
to rest against it, and when every bead belongs to the cluster the energy at detection is
~10⁻²⁸ of E_i. e_w = e moves every threshold down by one to a few beads.
";

const TC_TEXT: &str = "
**Reading.** Below the collapse threshold a regularisation changes nothing once its parameter is
below the smallest collision interval (TC) or the smallest approach speed (speed threshold) of the
unregularised run: e_eff is then the unregularised value to the last bit (same event sequence).
Above the threshold the two differ in kind:

- **TC model.** The collapsing cluster survives as a rattling cluster whose collisions are elastic
  while they come faster than t_c and dissipate when they slow down. The resulting e_eff does
  **not** converge as t_c → 0: it is an erratic function of t_c, changing by factors of several
  between neighbouring t_c (scatter plot and spread table). Smaller t_c only costs more
  collisions. A TC result is a statement about the TC model with that t_c, not about hard beads.
- **Speed threshold.** Collisions slower than v_min are elastic, so a cluster at rest against the
  wall keeps internal speeds of order v_min: where the runs complete above N_c, e_eff falls
  roughly in proportion to v_min (the cluster sticks in the limit, e_eff → 0).
- **Status collapse under a regularisation.** Some regularised runs above N_c stop with status
  `collapse` (see the tables: mostly the speed threshold at small v_min, and the TC model for the
  longest columns). Neither model collapses in exact arithmetic. In these runs the cluster
  against the wall reaches gaps at the round-off level, time stops advancing and the detector
  fires (frozen windows or a shrinking streak). Whether that is a genuine floating-point pile-up
  or an over-eager detector is not settled here; such runs have no e_eff and are listed as
  `collapse`. This limits how small t_c and v_min can usefully be made.
";

const CONV_TEXT: &str = "
**Reading.** For the column that does not collapse (N = 30 at e = 0.9, just below the threshold,
with collision intervals and approach speeds down to very small values) the error falls to
exactly zero once the parameter is below the smallest collision interval (TC) or approach speed
(speed threshold) of the unregularised run: from then on the regularised run carries out the same
events. Before that, the error does not fall smoothly — it jumps as near-collapses are resolved one
by one — so there is no convergence order to quote, only the parameter below which the answer is
exact. For the collapsing column (N = 50) the reference is the smallest parameter whose run
completed; runs that stopped with status collapse have no e_eff (`—`). The TC error stays of the
order of e_eff itself: no convergence. The speed-threshold runs complete only down to some v_min
and then stop with status collapse (section 2), so there is no limit to converge to either. Cost grows only slowly (roughly logarithmically) as the parameter falls.
";

const LIT_TEXT: &str = "
## 4. Comparison with the literature

- **Three free particles** (McNamara & Young, Phys. Fluids A 4, 496 (1992); Zhou & Kadanoff
  1996): collapse for e < 7 − 4√3 ≈ 0.0718. The engine reproduces this: the test
  `three_free_particles_collapse_only_below_7_minus_4_sqrt3` in `crates/edmd-1d/tests/extremes.rs`
  finds status `collapse` for e = 0.05 and 0.07 and a completed run for e = 0.075 and 0.1
  (see `docs/numerics.md`).
- **N_c for e near 1.** McNamara & Young show that the minimum number of particles needed for
  collapse grows like −ln(1 − e)/(1 − e) as e → 1 (a scaling, without a prefactor), and quote
  from simulations of a *cooling gas between inelastic walls* that roughly 88 particles are
  needed at e = 0.95. Note that −ln(0.05)/0.05 ≈ 60, so the 88 is not the formula with prefactor 1
  (it would need ≈ 1.5). Our geometry is different — an ordered column hitting a wall, the case
  of Bernu & Mazighi (J. Phys. A 23, 5745 (1990)) — so agreement can only be in the scaling, not
  in the number. Section 1 compares the two forms over e = 0.8 … 0.99, where ln(1/(1 − e))
  grows from 1.6 to 4.6 (a factor 2.9, enough to tell them apart): the relative spread of
  N_c(1 − e) against that of N_c(1 − e)/ln(1/(1 − e)) says which one the data favour, and the
  least-squares slope c1 measures the logarithmic part directly (c1 = 0 means a pure 1/(1 − e)
  law). For this geometry the data favour the pure 1/(1 − e) law with N_c ≈ 3.3/(1 − e)
  (e_w = 1): no logarithm is visible, so we **do not** reproduce the McNamara–Young
  −ln(1 − e)/(1 − e) growth here. This need not be a contradiction: their scaling is for the
  minimum number of particles that can collapse, ours is the threshold of one particular,
  ordered initial condition; and our N_c means \"does not become quiescent within the cap\"
  (for e ≥ 0.95 the cap is hit before the detector fires, see the capped column). At e = 0.95
  our column first fails to finish at N = 64 (e_eff < 10⁻³ from N = 57), between the formula's
  60 and the 88 quoted from their cooling simulations.
- **TC model** (Luding & McNamara, Granular Matter 1, 113 (1998)): it removes the collapse, and
  results depend on t_c relative to the collision times — confirmed above, to the extent that
  e_eff has no t_c → 0 limit beyond the threshold in this geometry.
";
