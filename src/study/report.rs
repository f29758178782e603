//! The study's outputs: the CSV of every run, the Markdown table, the charts, and which knob
//! buys the most accuracy per second.

use std::fmt::Write as _;

use super::plot::{pareto_front, Chart, Line};
use super::{RunRecord, Study};

/// A study and its runs.
#[derive(Clone, Debug)]
pub struct StudyResult {
    pub study: Study,
    pub records: Vec<RunRecord>,
}

impl StudyResult {
    /// Error measure names, in order of first appearance.
    pub fn measures(&self) -> Vec<&'static str> {
        measures(std::slice::from_ref(self))
    }

    /// The swept knobs, in sweep order.
    pub fn knobs(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in &self.records {
            if r.knob != "reference" && !out.contains(&r.knob) {
                out.push(r.knob.clone());
            }
        }
        out
    }

    /// `(CPU seconds, error)` of the knob's successful runs, in sweep order.
    pub fn points(&self, knob: &str, measure: &str) -> Vec<(f64, f64)> {
        self.records
            .iter()
            .filter(|r| r.knob == knob)
            .filter_map(|r| r.outcome.as_ref().ok())
            .filter_map(|m| m.error(measure).map(|e| (m.cpu_seconds, e)))
            .collect()
    }

    /// The Pareto front of every run of the study in `measure`.
    pub fn front(&self, measure: &str) -> Vec<(f64, f64)> {
        let all: Vec<(f64, f64)> = self
            .knobs()
            .iter()
            .flat_map(|k| self.points(k, measure))
            .collect();
        pareto_front(&all)
    }

    /// One chart per error measure: error against CPU time, a line per knob.
    pub fn charts(&self) -> Vec<(&'static str, Chart)> {
        self.measures()
            .into_iter()
            .map(|m| {
                let lines = self
                    .knobs()
                    .into_iter()
                    .map(|k| Line {
                        points: self.points(&k, m),
                        label: k,
                    })
                    .collect();
                let chart = Chart {
                    title: format!("{}: {m} against cpu time", self.study.name),
                    x_label: "cpu time (s)".into(),
                    y_label: m.into(),
                    lines,
                };
                (m, chart)
            })
            .collect()
    }
}

fn measures(results: &[StudyResult]) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for r in results.iter().flat_map(|s| &s.records) {
        if let Ok(m) = &r.outcome {
            for (name, _) in &m.errors {
                if !out.contains(name) {
                    out.push(name);
                }
            }
        }
    }
    out
}

/// A number to 3 significant digits.
pub fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if !(-3..5).contains(&e) {
        return format!("{v:.2e}");
    }
    format!("{v:.*}", (2 - e).max(0) as usize)
}

/// The CSV of every run of every study: settings, error measures (empty where a study does
/// not measure it), costs and status.
pub fn csv(results: &[StudyResult]) -> String {
    let measures = measures(results);
    let setting_names: Vec<&str> = results
        .iter()
        .flat_map(|s| &s.records)
        .find(|r| !r.settings.is_empty())
        .map(|r| r.settings.iter().map(|s| s.0).collect())
        .unwrap_or_default();
    let mut out = String::from("study,knob,value");
    for n in &setting_names {
        let _ = write!(out, ",{n}");
    }
    for m in &measures {
        let _ = write!(out, ",{m}");
    }
    out.push_str(",wall_s,cpu_s,wall_s_per_sim_s,steps,particles,status\n");
    for r in results.iter().flat_map(|s| &s.records) {
        let _ = write!(out, "{},{},{}", r.study, r.knob, r.value);
        for n in &setting_names {
            let v = r.settings.iter().find(|s| s.0 == *n).map_or("", |s| &s.1);
            let _ = write!(out, ",{v}");
        }
        match &r.outcome {
            Ok(m) => {
                for name in &measures {
                    match m.error(name) {
                        Some(e) => {
                            let _ = write!(out, ",{e:e}");
                        }
                        None => out.push(','),
                    }
                }
                let _ = writeln!(
                    out,
                    ",{:.3},{:.2},{:.3},{},{},ok",
                    m.wall_seconds,
                    m.cpu_seconds,
                    m.wall_per_sim_second(),
                    m.steps,
                    m.particles
                );
            }
            Err(e) => {
                out.push_str(&",".repeat(measures.len() + 5));
                let _ = writeln!(out, ",\"failed: {}\"", e.replace('"', "'"));
            }
        }
    }
    out
}

/// How much accuracy a knob buys: from its cheapest run to its most accurate one.
#[derive(Clone, Debug)]
pub struct Gain {
    pub knob: String,
    /// `(CPU seconds, error)` of the cheapest and of the most accurate run.
    pub cheapest: (f64, f64),
    pub best: (f64, f64),
}

impl Gain {
    /// Decades of error removed per decade of CPU time spent; infinite when the most accurate
    /// run is also the cheapest.
    pub fn decades_per_decade(&self) -> f64 {
        let de = (self.cheapest.1 / self.best.1).log10();
        let dc = (self.best.0 / self.cheapest.0).log10();
        if dc <= 0.0 {
            f64::INFINITY
        } else {
            de / dc
        }
    }
}

/// Each knob's gain in the study's primary measure, best first.
pub fn gains(result: &StudyResult) -> Vec<Gain> {
    let primary = result.study.primary;
    let mut out: Vec<Gain> = result
        .knobs()
        .into_iter()
        .filter_map(|k| {
            let pts: Vec<(f64, f64)> = result
                .points(&k, primary)
                .into_iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite() && p.1 > 0.0)
                .collect();
            let cheapest = *pts.iter().min_by(|a, b| a.0.total_cmp(&b.0))?;
            let best = *pts.iter().min_by(|a, b| a.1.total_cmp(&b.1))?;
            (pts.len() >= 2).then_some(Gain {
                knob: k,
                cheapest,
                best,
            })
        })
        .collect();
    out.sort_by(|a, b| b.decades_per_decade().total_cmp(&a.decades_per_decade()));
    out
}

/// The observed order of convergence of one measure between two runs of a resolution knob:
/// `p = ln(e_coarse/e_fine) / ln(Δ_coarse/Δ_fine)`, with `Δ` the spacing (or one over the
/// cells per side). `p` near the scheme's order says the error is discretisation and falls as
/// it should; near zero or negative, something that does not shrink with `Δ` dominates it.
#[derive(Clone, Debug)]
pub struct Order {
    pub knob: String,
    pub measure: &'static str,
    /// The coarse and the fine run's knob values.
    pub coarse: String,
    pub fine: String,
    pub order: f64,
}

/// The resolution step a knob's value stands for: the spacing, or one over the cells per side;
/// `None` for a knob that is not a resolution.
fn resolution_step(knob: &str, value: &str) -> Option<f64> {
    let v: f64 = value.parse().ok()?;
    match knob {
        "spacing" => Some(v),
        "cells" => Some(1.0 / v),
        _ => None,
    }
}

/// The observed orders of every measure between successive resolutions of each resolution
/// knob, coarse to fine (magnitudes of the errors; pairs with a zero or failed run left out).
pub fn orders(result: &StudyResult) -> Vec<Order> {
    let mut out = Vec::new();
    for knob in result.knobs() {
        let runs = by_resolution(result, &knob);
        for pair in runs.windows(2) {
            let ((hc, rc), (hf, rf)) = (pair[0], pair[1]);
            let (Ok(mc), Ok(mf)) = (&rc.outcome, &rf.outcome) else {
                continue;
            };
            for measure in result.measures() {
                let (Some(ec), Some(ef)) = (mc.error(measure), mf.error(measure)) else {
                    continue;
                };
                let (ec, ef) = (ec.abs(), ef.abs());
                if ec > 0.0 && ef > 0.0 && ec.is_finite() && ef.is_finite() && hc > hf {
                    out.push(Order {
                        knob: knob.clone(),
                        measure,
                        coarse: rc.value.clone(),
                        fine: rf.value.clone(),
                        order: (ec / ef).ln() / (hc / hf).ln(),
                    });
                }
            }
        }
    }
    out
}

/// Richardson's extrapolation from three successive refinements by the same ratio `r` of a
/// resolution knob: with `e(Δ) = e∞ + C·Δ^p`, the signed values give
/// `p = ln((e₁ − e₂)/(e₂ − e₃)) / ln r` and `e∞ = e₃ − (e₂ − e₃)/(r^p − 1)`. Where the error
/// changes sign between refinements (a standing wave's period that overshoots), the ratio of
/// magnitudes in [`Order`] says little and this still reads the order and the limit the
/// refinements approach: the model's error, which no refinement removes.
#[derive(Clone, Debug)]
pub struct Extrapolation {
    pub knob: String,
    pub measure: &'static str,
    /// The three runs' knob values, coarse to fine.
    pub values: [String; 3],
    pub order: f64,
    /// The limit the measure approaches as the step goes to zero.
    pub limit: f64,
}

/// The knob's successful runs of a resolution knob, coarse to fine, with their steps.
fn by_resolution<'a>(result: &'a StudyResult, knob: &str) -> Vec<(f64, &'a RunRecord)> {
    let mut runs: Vec<(f64, &RunRecord)> = result
        .records
        .iter()
        .filter(|r| r.knob == knob && r.outcome.is_ok())
        .filter_map(|r| Some((resolution_step(knob, &r.value)?, r)))
        .collect();
    runs.sort_by(|a, b| b.0.total_cmp(&a.0));
    runs
}

/// Richardson's extrapolation of every measure from each three successive runs of a resolution
/// knob refined by the same ratio (within 1 %); none where the differences do not shrink
/// monotonically.
pub fn extrapolations(result: &StudyResult) -> Vec<Extrapolation> {
    let mut out = Vec::new();
    for knob in result.knobs() {
        let runs = by_resolution(result, &knob);
        for w in runs.windows(3) {
            let (r1, r2) = (w[0].0 / w[1].0, w[1].0 / w[2].0);
            if r1 <= 1.0 || (r1 / r2 - 1.0).abs() > 0.01 {
                continue;
            }
            let m: Vec<&macsph_solver::validation::measure::Measured> = w
                .iter()
                .filter_map(|(_, r)| r.outcome.as_ref().ok())
                .collect();
            for measure in result.measures() {
                let e: Vec<f64> = m.iter().filter_map(|m| m.error(measure)).collect();
                if e.len() != 3 || e.iter().any(|v| !v.is_finite()) {
                    continue;
                }
                let (d1, d2) = (e[0] - e[1], e[1] - e[2]);
                if d2 == 0.0 || d1 / d2 <= 1.0 {
                    continue;
                }
                let order = (d1 / d2).ln() / r1.ln();
                out.push(Extrapolation {
                    knob: knob.clone(),
                    measure,
                    values: [0, 1, 2].map(|k| w[k].1.value.clone()),
                    order,
                    limit: e[2] - d2 / (r1.powf(order) - 1.0),
                });
            }
        }
    }
    out
}

/// The Markdown report: per study, a table of every run (Pareto-front runs in the primary
/// measure marked), then each knob's gain.
pub fn markdown(results: &[StudyResult], heading: &str) -> String {
    let mut out = format!("{heading}\n");
    for r in results {
        let measures = r.measures();
        let front = r.front(r.study.primary);
        let _ = writeln!(
            out,
            "\n### {} — {}\n\nRanked by `{}`; ★ marks the Pareto front (no run both cheaper and \
             more accurate).\n",
            r.study.name, r.study.about, r.study.primary
        );
        out.push_str("| knob | value |");
        for m in &measures {
            let _ = write!(out, " {m} |");
        }
        out.push_str(" wall s | cpu s | wall s / sim s | steps | particles | front |\n|---|---|");
        out.push_str(&"---|".repeat(measures.len() + 6));
        out.push('\n');
        for rec in &r.records {
            let _ = write!(out, "| {} | {} |", rec.knob, rec.value);
            match &rec.outcome {
                Ok(m) => {
                    for name in &measures {
                        let _ = write!(out, " {} |", m.error(name).map_or(String::new(), sig3));
                    }
                    let on_front = m
                        .error(r.study.primary)
                        .is_some_and(|e| front.contains(&(m.cpu_seconds, e)));
                    let _ = writeln!(
                        out,
                        " {} | {} | {} | {} | {} | {} |",
                        sig3(m.wall_seconds),
                        sig3(m.cpu_seconds),
                        sig3(m.wall_per_sim_second()),
                        m.steps,
                        m.particles,
                        if on_front { "★" } else { "" }
                    );
                }
                Err(e) => {
                    let _ = writeln!(
                        out,
                        " failed: {} |{}",
                        e.replace('|', "/").replace('\n', " "),
                        " |".repeat(measures.len() + 5)
                    );
                }
            }
        }
        let gains = gains(r);
        if !gains.is_empty() {
            let _ = writeln!(
                out,
                "\n| knob | cheapest run: cpu s, {p} | most accurate: cpu s, {p} | error decades per decade of cpu time |\n|---|---|---|---|",
                p = r.study.primary
            );
            for g in &gains {
                let d = g.decades_per_decade();
                let _ = writeln!(
                    out,
                    "| {} | {}, {} | {}, {} | {} |",
                    g.knob,
                    sig3(g.cheapest.0),
                    sig3(g.cheapest.1),
                    sig3(g.best.0),
                    sig3(g.best.1),
                    if d.is_infinite() {
                        "free (the cheapest run is the most accurate)".to_string()
                    } else {
                        sig3(d)
                    }
                );
            }
        }
        let orders = orders(r);
        if !orders.is_empty() {
            let cols: Vec<&str> = measures
                .iter()
                .copied()
                .filter(|m| orders.iter().any(|o| o.measure == *m))
                .collect();
            out.push_str("\nObserved order of convergence, `ln(e_coarse/e_fine) / ln(Δ_coarse/Δ_fine)`:\n\n| knob | from | to |");
            for m in &cols {
                let _ = write!(out, " {m} |");
            }
            out.push_str("\n|---|---|---|");
            out.push_str(&"---|".repeat(cols.len()));
            out.push('\n');
            let mut pairs: Vec<(&str, &str, &str)> = Vec::new();
            for o in &orders {
                let key = (o.knob.as_str(), o.coarse.as_str(), o.fine.as_str());
                if !pairs.contains(&key) {
                    pairs.push(key);
                }
            }
            for (knob, coarse, fine) in pairs {
                let _ = write!(out, "| {knob} | {coarse} | {fine} |");
                for m in &cols {
                    let p = orders.iter().find(|o| {
                        o.knob == knob && o.coarse == coarse && o.fine == fine && o.measure == *m
                    });
                    let _ = write!(
                        out,
                        " {} |",
                        p.map_or(String::new(), |o| format!("{:.2}", o.order))
                    );
                }
                out.push('\n');
            }
        }
        let limits = extrapolations(r);
        if !limits.is_empty() {
            out.push_str(
                "\nRichardson's extrapolation from three successive refinements (signed values: \
                 the order, and the limit the measure approaches as the step goes to zero):\n\n\
                 | knob | runs | measure | order | limit |\n|---|---|---|---|---|\n",
            );
            for x in &limits {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {:.2} | {} |",
                    x.knob,
                    x.values.join(", "),
                    x.measure,
                    x.order,
                    sig3(x.limit)
                );
            }
        }
    }
    out
}
