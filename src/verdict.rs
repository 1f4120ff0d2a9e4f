//! The statistics a claim's verdict rests on, per seed and then over seeds: the area under each
//! seed's success curve, the first step each seed reaches 80 %, and for every method against a
//! reference (DGN, the first method of every figure spec) the difference of mean areas with its
//! Welch 95 % confidence interval. With 3 seeds an interval is wide; the verdict says
//! "not resolved" rather than reading a ranking into overlapping noise.

use std::fmt::Write;

use crate::curves::{aggregate, mean_se, task_order, Run};

/// The success level of the per-seed "first step" column.
pub const THRESHOLD: f64 = 0.8;

/// One seed's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedStats {
    pub seed: Option<u64>,
    /// Trapezoidal area under the success curve over `[first step, last step]`, divided by that
    /// span: the run's average success rate, 0–1.
    pub auc: f64,
    pub last_step: u64,
    pub final_value: f64,
    /// The first evaluation step at or above [`THRESHOLD`]; `None` if it never got there.
    pub first_at_threshold: Option<u64>,
}

impl SeedStats {
    pub fn of(run: &Run) -> Option<SeedStats> {
        let p = &run.points;
        let (&(first, _), &(last, final_value)) = (p.first()?, p.last()?);
        let auc = if last == first {
            final_value
        } else {
            let area: f64 =
                p.windows(2).map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0) as f64).sum();
            area / (last - first) as f64
        };
        let first_at_threshold = p.iter().find(|(_, v)| *v >= THRESHOLD).map(|(s, _)| *s);
        Some(SeedStats { seed: run.seed, auc, last_step: last, final_value, first_at_threshold })
    }
}

/// The difference `reference − other` of two samples' means, with Welch's 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    pub diff: f64,
    pub lo: f64,
    pub hi: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
}

impl Welch {
    /// `None` with fewer than 2 values on either side (no variance to estimate).
    pub fn of(reference: &[f64], other: &[f64]) -> Option<Welch> {
        if reference.len() < 2 || other.len() < 2 {
            return None;
        }
        let (m1, s1) = mean_se(reference);
        let (m2, s2) = mean_se(other);
        let (v1, v2) = (s1 * s1, s2 * s2);
        let (n1, n2) = (reference.len() as f64, other.len() as f64);
        let se = (v1 + v2).sqrt();
        let diff = m1 - m2;
        if se == 0.0 {
            return Some(Welch { diff, lo: diff, hi: diff, df: n1 + n2 - 2.0 });
        }
        let df = (v1 + v2).powi(2) / (v1 * v1 / (n1 - 1.0) + v2 * v2 / (n2 - 1.0));
        let t = student_t_quantile(0.975, df);
        Some(Welch { diff, lo: diff - t * se, hi: diff + t * se, df })
    }

    /// The difference and its interval in percentage points: `+8.5 [-12.7, +29.7]`.
    pub fn in_points(&self) -> String {
        format!("{:+.1} [{:+.1}, {:+.1}]", 100.0 * self.diff, 100.0 * self.lo, 100.0 * self.hi)
    }

    /// What the interval says about `reference` against `other`.
    pub fn reading(&self, reference: &str, other: &str) -> String {
        if self.lo > 0.0 {
            format!("{reference} > {other}")
        } else if self.hi < 0.0 {
            format!("{other} > {reference}")
        } else {
            "not resolved (the interval holds 0)".into()
        }
    }
}

/// Per task, a markdown table of each method's per-seed statistics and its difference from
/// `reference` (default: each task's first method). Seeds that stop short of the panel's last
/// evaluation step are left out of the areas, and counted.
pub fn verdict_table(runs: &[Run], reference: Option<&str>) -> Result<String, String> {
    let curves = aggregate(runs);
    let mut md = format!(
        "\nPer seed: area = the run's average success rate (trapezoidal area under its curve over \
         the budget); first ≥ {:.0} % = each seed's first evaluation there (> budget: never). \
         Δ area = reference − method, Welch 95 % interval.\n",
        100.0 * THRESHOLD
    );
    for task in task_order(&curves) {
        let labels: Vec<&str> =
            curves.iter().filter(|c| c.task == task).map(|c| c.label.as_str()).collect();
        let reference = match reference {
            Some(r) if labels.contains(&r) => r,
            Some(r) => {
                return Err(format!(
                    "--reference {r:?}: no such method in task {task}; the methods are {}",
                    labels.join(", ")
                ))
            }
            None => labels[0],
        };
        let budget = runs
            .iter()
            .filter(|r| r.task == task)
            .filter_map(|r| r.points.last().map(|p| p.0))
            .max()
            .unwrap_or(0);
        let seeds_of = |label: &str| -> (Vec<SeedStats>, usize) {
            let all: Vec<SeedStats> = runs
                .iter()
                .filter(|r| r.task == task && r.label == label)
                .filter_map(SeedStats::of)
                .collect();
            let n = all.len();
            let done: Vec<SeedStats> = all.into_iter().filter(|s| s.last_step == budget).collect();
            let short = n - done.len();
            (done, short)
        };
        let (ref_seeds, _) = seeds_of(reference);
        let ref_auc: Vec<f64> = ref_seeds.iter().map(|s| s.auc).collect();
        writeln!(md, "\n### {task}: against {reference}, budget {budget} steps\n").unwrap();
        md += "| method | seeds at budget | area (%) | final (%) | first ≥ 80 % per seed | \
               first ≥ 80 % mean ± s.e. | Δ area vs reference (pp) [95 % CI] | reading |\n";
        md += "|:--|--:|--:|--:|:--|--:|:--|:--|\n";
        for label in &labels {
            let (seeds, short) = seeds_of(label);
            let aucs: Vec<f64> = seeds.iter().map(|s| s.auc).collect();
            let finals: Vec<f64> = seeds.iter().map(|s| s.final_value).collect();
            let n = match short {
                0 => seeds.len().to_string(),
                k => format!("{} (+{k} unfinished, left out)", seeds.len()),
            };
            let firsts: Vec<String> = seeds
                .iter()
                .map(|s| s.first_at_threshold.map_or(format!("> {budget}"), |k| k.to_string()))
                .collect();
            let (delta, reading) = if *label == reference {
                ("reference".to_string(), String::new())
            } else {
                match Welch::of(&ref_auc, &aucs) {
                    Some(w) => {
                        (format!("{} (df {:.1})", w.in_points(), w.df), w.reading(reference, label))
                    }
                    None => ("–".into(), "needs ≥ 2 finished seeds each".into()),
                }
            };
            writeln!(
                md,
                "| {} | {n} | {} | {} | {} | {} | {delta} | {reading} |",
                label.replace('|', "\\|"),
                pct(&aucs),
                pct(&finals),
                if firsts.is_empty() { "–".into() } else { firsts.join(", ") },
                first_mean(&seeds, budget),
            )
            .unwrap();
        }
    }
    Ok(md)
}

/// The seeds' first steps at the threshold, mean ± s.e., a seed that never got there counted at
/// the budget: then the mean is a lower bound, marked `≥`, with the censored count.
pub(crate) fn first_mean(seeds: &[SeedStats], budget: u64) -> String {
    if seeds.is_empty() {
        return "–".into();
    }
    let steps: Vec<f64> =
        seeds.iter().map(|s| s.first_at_threshold.unwrap_or(budget) as f64).collect();
    let censored = seeds.iter().filter(|s| s.first_at_threshold.is_none()).count();
    let (m, se) = mean_se(&steps);
    let mut out = if censored > 0 { format!("≥ {m:.0}") } else { format!("{m:.0}") };
    if se.is_finite() {
        write!(out, " ± {se:.0}").unwrap();
    }
    if censored > 0 {
        write!(out, " ({censored} censored at {budget})").unwrap();
    }
    out
}

/// Mean ± s.e. of fractions, in percent (the mean alone for one value, `–` for none).
pub(crate) fn pct(values: &[f64]) -> String {
    if values.is_empty() {
        return "–".into();
    }
    let (m, se) = mean_se(values);
    match se.is_finite() {
        true => format!("{:.1} ± {:.1}", 100.0 * m, 100.0 * se),
        false => format!("{:.1}", 100.0 * m),
    }
}

// ---- Student's t ------------------------------------------------------------------------------

/// The `p` quantile of Student's t with `df` (real, > 0) degrees of freedom, by bisection on
/// its CDF; accurate to ~1e-10, which is all a confidence interval needs.
pub fn student_t_quantile(p: f64, df: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0 && df > 0.0, "quantile({p}, {df})");
    if p < 0.5 {
        return -student_t_quantile(1.0 - p, df);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while student_t_cdf(hi, df) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// P(T ≤ t) = 1 − ½ I_{df/(df+t²)}(df/2, ½) for t ≥ 0.
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    let tail = 0.5 * incomplete_beta(0.5 * df, 0.5, df / (df + t * t));
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The regularised incomplete beta I_x(a, b), by its continued fraction (modified Lentz),
/// on the side of x where it converges fast.
fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(b, a, 1.0 - x) / b
    }
}

fn beta_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    d = 1.0 / if d.abs() < TINY { TINY } else { d };
    let mut h = d;
    for m in 1..500 {
        let m = m as f64;
        for num in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + num * d;
            d = 1.0 / if d.abs() < TINY { TINY } else { d };
            c = 1.0 + num / c;
            if c.abs() < TINY {
                c = TINY;
            }
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; relative error ~1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let sum: f64 = G[0] + (1..9).map(|i| G[i] / (x + i as f64)).sum::<f64>();
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table values of t₀.₉₇₅ (any statistics text; scipy.stats.t.ppf gives the same digits).
    #[test]
    fn t_quantiles_match_the_tables() {
        for (df, t) in [
            (1.0, 12.706_204_736),
            (2.0, 4.302_652_730),
            (3.0, 3.182_446_305),
            (4.0, 2.776_445_105),
            (10.0, 2.228_138_852),
            (30.0, 2.042_272_456),
            (1e7, 1.959_964_085),
        ] {
            let got = student_t_quantile(0.975, df);
            assert!((got - t).abs() < 1e-6, "df {df}: {got} vs {t}");
        }
        assert!((student_t_quantile(0.025, 4.0) + 2.776_445_105).abs() < 1e-6);
        // Γ(5) = 24, Γ(½) = √π.
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn welch_reduces_to_the_pooled_test_for_equal_spreads_and_sizes() {
        // Same spread and size: df = n1 + n2 − 2 = 4, half-width t₄ · √(2 s²/3).
        let a = [0.7, 0.5, 0.6];
        let b = [0.2, 0.0, 0.1];
        let w = Welch::of(&a, &b).unwrap();
        assert!((w.df - 4.0).abs() < 1e-9, "{w:?}");
        assert!((w.diff - 0.5).abs() < 1e-12);
        let half = 2.776_445_105 * (2.0 * 0.01 / 3.0f64).sqrt();
        assert!((w.hi - w.diff - half).abs() < 1e-6 && (w.diff - w.lo - half).abs() < 1e-6);
        assert_eq!(w.reading("DGN", "RLPD"), "DGN > RLPD");
        let w = Welch::of(&[0.7, 0.1, 0.4], &[0.5, 0.3, 0.2]).unwrap();
        assert_eq!(w.reading("DGN", "RLPD"), "not resolved (the interval holds 0)");
        let w = Welch::of(&b, &a).unwrap();
        assert_eq!(w.reading("DGN", "RLPD"), "RLPD > DGN");
        assert!(Welch::of(&[0.5], &a).is_none());
    }

    fn run(label: &str, seed: u64, points: &[(u64, f64)]) -> Run {
        Run { task: "lift".into(), label: label.into(), seed: Some(seed), points: points.to_vec() }
    }

    #[test]
    fn areas_first_steps_and_unfinished_seeds() {
        let s = SeedStats::of(&run("A", 1, &[(0, 0.0), (100, 0.5), (200, 1.0)])).unwrap();
        assert!((s.auc - 0.5).abs() < 1e-12, "{s:?}");
        assert_eq!((s.first_at_threshold, s.last_step, s.final_value), (Some(200), 200, 1.0));
        let runs = vec![
            run("DGN", 1, &[(0, 0.0), (100, 0.9), (200, 1.0)]),
            run("DGN", 2, &[(0, 0.0), (100, 0.8), (200, 0.9)]),
            run("RLPD", 1, &[(0, 0.0), (100, 0.1), (200, 0.2)]),
            run("RLPD", 2, &[(0, 0.0), (100, 0.2), (200, 0.3)]),
            run("RLPD", 3, &[(0, 0.0), (100, 0.9)]),
        ];
        let md = verdict_table(&runs, None).unwrap();
        assert!(md.contains("### lift: against DGN, budget 200 steps"), "{md}");
        assert!(md.contains("| RLPD | 2 (+1 unfinished, left out) |"), "{md}");
        assert!(md.contains("| 100, 100 | 100 ± 0 |"), "{md}");
        assert!(md.contains("| > 200, > 200 | ≥ 200 ± 0 (2 censored at 200) |"), "{md}");
        let mixed = [
            SeedStats { first_at_threshold: Some(100), ..s.clone() },
            SeedStats { first_at_threshold: None, ..s.clone() },
        ];
        assert_eq!(first_mean(&mixed, 300), "≥ 200 ± 100 (1 censored at 300)");
        assert!(md.contains("DGN > RLPD"), "{md}");
        let e = verdict_table(&runs, Some("IQL")).unwrap_err();
        assert!(e.contains("--reference \"IQL\"") && e.contains("DGN, RLPD"), "{e}");
    }
}
