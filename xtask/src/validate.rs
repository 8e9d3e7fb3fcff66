//! `cargo xtask validate`: every physics validation case, each compared with an exact result
//! or the literature (`shared/reference/literature.md`), with its error next to its run time.
//!
//! Tolerances: a case with a statistical error passes if it is within 4 standard errors
//! (block averages) of the reference, plus the reference's own stated accuracy where it is an
//! approximation; exact cases use the rounding bound stated in the row.

mod one_d;
mod two_d;

use crate::plot::Plot;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::io::IsTerminal;
use std::time::Instant;

/// One row of the report.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The case.
    pub case: String,
    /// What is measured.
    pub observable: String,
    /// The reference value.
    pub reference: f64,
    /// Where the reference comes from.
    pub source: String,
    /// The measured value.
    pub measured: f64,
    /// Its standard error (block averaging), 0 for deterministic quantities.
    pub stat_error: f64,
    /// Largest accepted |measured − reference|.
    pub tolerance: f64,
    /// Why the tolerance is what it is.
    pub tolerance_basis: String,
    /// Collisions the case cost.
    pub collisions: u64,
    /// Wall-clock seconds it cost.
    pub seconds: f64,
}

impl Row {
    /// |measured − reference| / |reference| (absolute error if the reference is 0).
    pub fn rel_error(&self) -> f64 {
        let d = (self.measured - self.reference).abs();
        if self.reference != 0.0 {
            d / self.reference.abs()
        } else {
            d
        }
    }

    /// Within tolerance?
    pub fn pass(&self) -> bool {
        (self.measured - self.reference).abs() <= self.tolerance
    }
}

/// Events that differ between two recorded sequences: position by position, plus the
/// difference in length.
pub fn differing<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    a.iter().zip(b).filter(|(x, y)| x != y).count() + a.len().abs_diff(b.len())
}

/// The row of a scheduler-identity case: `mismatches` events of `total` compared differ.
pub fn identity_row(case: &str, mismatches: usize, total: u64, seconds: f64) -> Row {
    Row {
        case: case.into(),
        observable: "differing events (time bits, i, j)".into(),
        reference: 0.0,
        source: "same predictions, same total order".into(),
        measured: mismatches as f64,
        stat_error: 0.0,
        tolerance: 0.0,
        tolerance_basis: "bit-identical".into(),
        collisions: total,
        seconds,
    }
}

/// Rows and figures collected by the cases.
#[derive(Default)]
pub struct Report {
    /// The rows.
    pub rows: Vec<Row>,
    /// Figures: file stem, caption, plot.
    pub figures: Vec<(String, String, Plot)>,
}

/// Runs `f`, returning its value and the wall-clock seconds it took.
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let v = f();
    (v, t.elapsed().as_secs_f64())
}

type Case = (&'static str, fn(bool, &mut Report) -> Result<(), String>);

fn cases() -> Vec<Case> {
    vec![
        ("1D elastic chain invariants", one_d::chain_invariants),
        ("1D Tonks gas pressure", one_d::tonks),
        ("1D schedulers agree", one_d::schedulers),
        (
            "1D effective restitution, exact cases",
            one_d::restitution_exact,
        ),
        (
            "2D equation of state and collision rate",
            two_d::equation_of_state,
        ),
        ("2D speed distribution", two_d::speed_distribution),
        ("2D Haff's law", two_d::haff),
        ("2D virial identity with walls", two_d::virial_identity),
        ("2D schedulers agree", two_d::schedulers),
        ("2D scheduler cost against accuracy", two_d::scheduler_cost),
        ("2D Fig. 1 scene", two_d::fig1),
    ]
}

/// Runs every case; returns whether all passed.
pub fn run(quick: bool, only: Option<&str>) -> Result<bool, String> {
    let cases: Vec<Case> = cases()
        .into_iter()
        .filter(|(name, _)| only.is_none_or(|o| name.contains(o)))
        .collect();
    let bar = ProgressBar::new(cases.len() as u64);
    if std::io::stdout().is_terminal() {
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} [{elapsed}]")
                .map_err(|e| e.to_string())?,
        );
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    let mut report = Report::default();
    let clock = Instant::now();
    for (name, case) in &cases {
        bar.set_message(*name);
        case(quick, &mut report).map_err(|e| format!("{name}: {e}"))?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let total = clock.elapsed().as_secs_f64();
    let table = table(&report.rows);
    println!("{table}");
    let passed = report.rows.iter().filter(|r| r.pass()).count();
    println!(
        "{passed} passed, {} failed ({} mode, {total:.1} s)",
        report.rows.len() - passed,
        if quick { "quick" } else { "full" }
    );
    let root = crate::root();
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "mode": if quick { "quick" } else { "full" },
        "seconds": total,
        "rows": report.rows.iter().map(|r| {
            let mut v = serde_json::to_value(r).unwrap_or_default();
            v["rel_error"] = serde_json::json!(r.rel_error());
            v["pass"] = serde_json::json!(r.pass());
            v
        }).collect::<Vec<_>>(),
    }))
    .map_err(|e| e.to_string())?;
    crate::write(&root.join("target/validate/report.json"), &json)?;
    // A quick or partial run never overwrites the committed report of the full run.
    let (doc_dir, fig_dir, fig_rel) = if quick || only.is_some() {
        (
            root.join("target/validate"),
            root.join("target/validate/figures"),
            "figures",
        )
    } else {
        (root.join("docs"), root.join("docs/figures"), "figures")
    };
    for (stem, _, plot) in &report.figures {
        crate::write(&fig_dir.join(format!("{stem}.svg")), &plot.svg())?;
    }
    let md = markdown(&report, quick, total, fig_rel);
    crate::write(&doc_dir.join("validation.md"), &md)?;
    Ok(passed == report.rows.len())
}

fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        format!("{x:.6}")
    } else {
        format!("{x:.4e}")
    }
}

fn table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<38} {:<34} {:>14} {:>26} {:>10} {:>10} {:>5} {:>11} {:>8} {:>10}\n",
        "case",
        "observable",
        "reference",
        "measured ± error",
        "rel.err",
        "tolerance",
        "ok",
        "collisions",
        "seconds",
        "coll/s"
    );
    for r in rows {
        let m = if r.stat_error > 0.0 {
            format!("{} ± {:.2e}", sci(r.measured), r.stat_error)
        } else {
            sci(r.measured)
        };
        let rate = if r.seconds > 0.0 {
            r.collisions as f64 / r.seconds
        } else {
            0.0
        };
        s += &format!(
            "{:<38} {:<34} {:>14} {:>26} {:>10.2e} {:>10.2e} {:>5} {:>11} {:>8.2} {:>10.2e}\n",
            r.case,
            r.observable,
            sci(r.reference),
            m,
            r.rel_error(),
            r.tolerance,
            if r.pass() { "PASS" } else { "FAIL" },
            r.collisions,
            r.seconds,
            rate
        );
    }
    s
}

fn markdown(report: &Report, quick: bool, total: f64, fig_rel: &str) -> String {
    let passed = report.rows.iter().filter(|r| r.pass()).count();
    let mut s = String::from("# Validation report\n\n");
    s += "Generated by `cargo xtask validate`";
    s += if quick { " --quick" } else { "" };
    s += &format!(
        " in {total:.0} s on this machine (2 cores, single-threaded runs): **{passed} of {} \
         rows pass**. Every row compares a measured value with an exact result or a published \
         reference (sources in `shared/reference/literature.md`); statistical errors are standard \
         errors of block averages, and each tolerance is derived from that error (4 standard errors) \
         plus the stated accuracy of the reference where it is an approximation, never widened to \
         make a case pass.\n\n",
        report.rows.len()
    );
    s += "| case | observable | reference (source) | measured ± error | rel. error | tolerance (basis) | pass | collisions | seconds | collisions/s |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|\n";
    for r in &report.rows {
        let m = if r.stat_error > 0.0 {
            format!("{} ± {:.2e}", sci(r.measured), r.stat_error)
        } else {
            sci(r.measured)
        };
        s += &format!(
            "| {} | {} | {} ({}) | {} | {:.2e} | {:.2e} ({}) | {} | {} | {:.2} | {:.2e} |\n",
            r.case,
            r.observable,
            sci(r.reference),
            r.source,
            m,
            r.rel_error(),
            r.tolerance,
            r.tolerance_basis,
            if r.pass() { "yes" } else { "**no**" },
            r.collisions,
            r.seconds,
            if r.seconds > 0.0 {
                r.collisions as f64 / r.seconds
            } else {
                0.0
            }
        );
    }
    if !report.figures.is_empty() {
        s += "\n## Error against run time\n\n";
        s += "The other knob that trades accuracy for speed, the regularisation of inelastic \
              collapse (t_c of the TC model, v_min of the speed threshold), is measured against \
              run time in [restitution.md](restitution.md#3-error-against-run-time-as-the-parameter-goes-to-zero).\n\n";
        for (stem, caption, _) in &report.figures {
            s += &format!("### {caption}\n\n![{caption}]({fig_rel}/{stem}.svg)\n\n");
        }
    }
    s
}
