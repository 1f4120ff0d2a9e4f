//! The paper's five claims (§5), each read from its figure's sweep by the decision rules
//! `docs/RESULTS.md` fixed on 2026-12-22, before the runs that decide them had finished. A rule
//! here is its sentence there as data: a list of comparisons of two curves' areas, each with
//! what the claim wants of it. `dgn claims ROOT` prints the claims table from the published
//! sweeps `ROOT/fig{3..7}_cpu`.
//!
//! A claim is *supported* when every comparison gives what it wants, *not supported* when any
//! is resolved the other way, and *inconclusive at 3 seeds* otherwise. No verdict is given while
//! a curve it names has fewer than [`SEEDS`] seeds at the budget.

use std::fmt::Write;
use std::path::Path;

use crate::curves::{load_runs, Run};
use crate::verdict::{first_mean, pct, SeedStats, Welch};

/// Seeds every curve needs at the budget before its claim gets a verdict.
pub const SEEDS: usize = 3;

/// Two curves *match* when the 95 % interval of their difference in area lies inside ±15 pp.
pub const MATCH: f64 = 0.15;

/// What a claim wants of one comparison `a − b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Want {
    /// `a` beats `b`: the interval lies above 0.
    Beats,
    /// `a` beats or matches `b`.
    BeatsOrMatches,
    /// `a` and `b` match.
    Matches,
}

impl Want {
    fn holds(self, w: &Welch) -> bool {
        let matched = w.lo >= -MATCH && w.hi <= MATCH;
        match self {
            Want::Beats => w.lo > 0.0,
            Want::BeatsOrMatches => w.lo > 0.0 || matched,
            Want::Matches => matched,
        }
    }

    /// Resolved the other way: `b` beats `a` (or, for a match, the two are resolved apart).
    fn contradicted(self, w: &Welch) -> bool {
        match self {
            Want::Beats | Want::BeatsOrMatches => w.hi < 0.0,
            Want::Matches => w.lo > 0.0 || w.hi < 0.0,
        }
    }

    fn words(self) -> &'static str {
        match self {
            Want::Beats => "beats",
            Want::BeatsOrMatches => "beats or matches",
            Want::Matches => "matches",
        }
    }
}

/// One comparison: curve `a` against curve `b` in figure panel `panel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Part {
    pub panel: &'static str,
    pub a: &'static str,
    pub b: &'static str,
    pub want: Want,
}

/// A claim, the sweep that decides it and its rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Claim {
    pub id: &'static str,
    pub text: &'static str,
    /// The sweep directory's name without its scale: `fig3` reads `ROOT/fig3_cpu`.
    pub figure: &'static str,
    pub parts: Vec<Part>,
}

const fn part(panel: &'static str, a: &'static str, b: &'static str, want: Want) -> Part {
    Part { panel, a, b, want }
}

/// The rules of `docs/RESULTS.md` ("Decision rules"), in its words' order.
pub fn claims() -> Vec<Claim> {
    use Want::*;
    let c1 = |baselines: [&'static str; 4]| -> Vec<Part> {
        baselines.iter().map(|&b| part("lift", "DGN", b, BeatsOrMatches)).collect()
    };
    let widths = ["DGN (hidden 64)", "DGN (hidden 128)", "DGN (hidden 256)"];
    vec![
        Claim {
            id: "C1",
            text: "DGN matches or beats RLPD, IBRL, RFT and IQL (as the official code runs them)",
            figure: "fig3",
            parts: c1(["RLPD", "IBRL", "RFT", "IQL"]),
        },
        Claim {
            id: "C1, remedied",
            text: "C1 read again with the remedied RFT and IQL in place of the faithful ones",
            figure: "fig3",
            parts: c1([
                "RLPD",
                "IBRL",
                "RFT (remedy: pretrained reference)",
                "IQL (remedy: log σ ≥ −5)",
            ]),
        },
        Claim {
            id: "C2",
            text: "IBRL ≥ DGN with a good BC policy; DGN > IBRL with an underfit BC policy and on \
                   mh-worse data",
            figure: "fig4",
            parts: vec![
                part("lift", "IBRL", "DGN (dropout)", BeatsOrMatches),
                part("lift", "DGN (dropout)", "IBRL (underfit BC)", Beats),
                part("lift, mh worse", "DGN (dropout)", "IBRL", Beats),
            ],
        },
        Claim {
            id: "C3",
            text: "a global Σ explores worse than a state-conditioned one",
            figure: "fig5",
            parts: vec![part("lift", "DGN", "DGN (global Σ)", Beats)],
        },
        Claim {
            id: "C4",
            text: "more demos help both DGN and RLPD, and DGN leads at every size",
            figure: "fig6",
            parts: vec![
                part("lift", "DGN, 100 demos", "DGN, 10 demos", Beats),
                part("lift", "RLPD, 100 demos", "RLPD, 10 demos", Beats),
                part("lift", "DGN, 10 demos", "RLPD, 10 demos", Beats),
                part("lift", "DGN, 50 demos", "RLPD, 50 demos", Beats),
                part("lift", "DGN, 100 demos", "RLPD, 100 demos", Beats),
            ],
        },
        Claim {
            id: "C5",
            text: "DGN is insensitive to its covariance MLP's width and beats RLPD at each width",
            figure: "fig7",
            parts: vec![
                part("lift", widths[0], widths[1], Matches),
                part("lift", widths[0], widths[2], Matches),
                part("lift", widths[1], widths[2], Matches),
                part("lift", widths[0], "RLPD", Beats),
                part("lift", widths[1], "RLPD", Beats),
                part("lift", widths[2], "RLPD", Beats),
            ],
        },
    ]
}

/// A claim's reading.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    Supported,
    NotSupported,
    Inconclusive,
    /// Curves short of [`SEEDS`] seeds at the budget, each with the count it has.
    NotYetMeasured(Vec<(String, usize)>),
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Verdict::Supported => write!(f, "supported"),
            Verdict::NotSupported => write!(f, "not supported"),
            Verdict::Inconclusive => write!(f, "inconclusive at {SEEDS} seeds"),
            Verdict::NotYetMeasured(short) => {
                let list: Vec<String> =
                    short.iter().map(|(c, n)| format!("{c}: {n} of {SEEDS}")).collect();
                write!(f, "not yet measured (seeds at budget: {})", list.join("; "))
            }
        }
    }
}

/// A claim read from its figure's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    pub verdict: Verdict,
    /// Per part, with both curves complete: its interval (`a − b`, fractions), and whether it
    /// holds or is contradicted.
    pub parts: Vec<(Part, Option<Welch>)>,
    /// Per curve the claim names, in first-mention order: (panel, label, its seeds at budget).
    pub curves: Vec<(String, String, Vec<SeedStats>)>,
    /// The curves short of [`SEEDS`] seeds at the budget, with the count each has. A claim can
    /// be *not supported* with some still short, when complete curves already decide it.
    pub short: Vec<(String, usize)>,
}

/// Reads `claim` from `runs` (one figure's), counting only seeds that reach `budget`.
pub fn read(claim: &Claim, runs: &[Run], budget: u64) -> Reading {
    let mut curves: Vec<(String, String, Vec<SeedStats>)> = Vec::new();
    for p in &claim.parts {
        for label in [p.a, p.b] {
            if !curves.iter().any(|(panel, l, _)| panel == p.panel && l == label) {
                let seeds: Vec<SeedStats> = runs
                    .iter()
                    .filter(|r| r.task == p.panel && r.label == label)
                    .filter_map(SeedStats::of)
                    .filter(|s| s.last_step == budget)
                    .collect();
                curves.push((p.panel.to_string(), label.to_string(), seeds));
            }
        }
    }
    let areas = |panel: &str, label: &str| -> Vec<f64> {
        let c = curves.iter().find(|(p, l, _)| p == panel && l == label);
        c.map(|(_, _, s)| s.iter().map(|s| s.auc).collect()).unwrap_or_default()
    };
    let parts: Vec<(Part, Option<Welch>)> = claim
        .parts
        .iter()
        .map(|p| (*p, Welch::of(&areas(p.panel, p.a), &areas(p.panel, p.b))))
        .collect();
    let short: Vec<(String, usize)> = curves
        .iter()
        .filter(|(_, _, s)| s.len() < SEEDS)
        .map(|(panel, l, s)| (curve_name(panel, l), s.len()))
        .collect();
    let complete = |panel: &str, label: &str| {
        curves.iter().any(|(p, l, s)| p == panel && l == label && s.len() >= SEEDS)
    };
    // A part resolved against the claim between two complete curves decides it: no run still
    // to come can change "any part contradicted".
    let decided = parts.iter().any(|(p, w)| {
        complete(p.panel, p.a)
            && complete(p.panel, p.b)
            && w.is_some_and(|w| p.want.contradicted(&w))
    });
    // With every curve complete, every part has its interval.
    let intervals: Option<Vec<(Want, Welch)>> =
        parts.iter().map(|(p, w)| w.map(|w| (p.want, w))).collect();
    let verdict = match intervals {
        _ if decided => Verdict::NotSupported,
        Some(ws) if short.is_empty() => {
            if ws.iter().any(|(want, w)| want.contradicted(w)) {
                Verdict::NotSupported
            } else if ws.iter().all(|(want, w)| want.holds(w)) {
                Verdict::Supported
            } else {
                Verdict::Inconclusive
            }
        }
        _ => Verdict::NotYetMeasured(short.clone()),
    };
    Reading { verdict, parts, curves, short }
}

fn curve_name(panel: &str, label: &str) -> String {
    if panel == "lift" {
        label.to_string()
    } else {
        format!("{label} [{panel}]")
    }
}

/// The claims table: one row per claim, from the sweeps `ROOT/<figure>_<scale>` (published with
/// `scripts/sweep-publish`). A figure whose sweep is not there yet is "not yet measured".
pub fn table(root: &Path, scale: &str, budget: u64) -> Result<String, String> {
    let mut md = String::from(
        "| claim | figure | verdict | comparisons: Δ area (pp) [Welch 95 %] | curves: area (%); \
         first ≥ 80 % (steps) |\n|---|---|---|---|---|\n",
    );
    let mut loaded: std::collections::BTreeMap<&str, Vec<Run>> = Default::default();
    for claim in claims() {
        let dir = root.join(format!("{}_{scale}", claim.figure));
        if !loaded.contains_key(claim.figure) {
            let runs = match dir.join("manifest.json").is_file() {
                true => load_runs(std::slice::from_ref(&dir), "eval.csv", "success_rate")?,
                false => Vec::new(),
            };
            loaded.insert(claim.figure, runs);
        }
        let r = read(&claim, &loaded[claim.figure], budget);
        let comparisons: Vec<String> = r
            .parts
            .iter()
            .map(|(p, w)| {
                let (a, b) = (curve_name(p.panel, p.a), curve_name(p.panel, p.b));
                let interval = match w {
                    Some(w) => format!(
                        "{}: {}",
                        w.in_points(),
                        if p.want.holds(w) {
                            "holds"
                        } else if p.want.contradicted(w) {
                            "contradicted"
                        } else {
                            "not resolved"
                        }
                    ),
                    None => "–".into(),
                };
                format!("{a} {} {b}? {interval}", p.want.words())
            })
            .collect();
        let curves: Vec<String> = r
            .curves
            .iter()
            .map(|(panel, label, seeds)| {
                let aucs: Vec<f64> = seeds.iter().map(|s| s.auc).collect();
                format!(
                    "{} (n={}): {}; {}",
                    curve_name(panel, label),
                    seeds.len(),
                    pct(&aucs),
                    first_mean(seeds, budget)
                )
            })
            .collect();
        writeln!(
            md,
            "| {}: {} | {} (`{}`) | **{}** | {} | {} |",
            claim.id,
            claim.text,
            claim.figure.replace("fig", "Fig. "),
            dir.display(),
            match (&r.verdict, r.short.is_empty()) {
                (Verdict::NotSupported, false) => format!(
                    "{} (decided by complete curves; still short, which cannot change it: {})",
                    r.verdict,
                    r.short
                        .iter()
                        .map(|(c, n)| format!("{c} {n} of {SEEDS}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                _ => r.verdict.to_string(),
            },
            comparisons.join("<br>"),
            curves.join("<br>"),
        )
        .unwrap();
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seed whose curve is flat at `area` over [0, 200], so its area is exactly `area`.
    fn flat(panel: &str, label: &str, seed: u64, area: f64) -> Run {
        Run {
            task: panel.into(),
            label: label.into(),
            seed: Some(seed),
            points: vec![(0, area), (100, area), (200, area)],
        }
    }

    fn curve(panel: &str, label: &str, areas: [f64; 3]) -> Vec<Run> {
        (0..3).map(|i| flat(panel, label, i as u64 + 1, areas[i])).collect()
    }

    fn c3() -> Claim {
        claims().into_iter().find(|c| c.id == "C3").unwrap()
    }

    #[test]
    fn each_rule_reads_supported_not_supported_or_inconclusive() {
        let runs = |dgn: [f64; 3], global: [f64; 3]| {
            [curve("lift", "DGN", dgn), curve("lift", "DGN (global Σ)", global)].concat()
        };
        let read3 = |dgn, global| read(&c3(), &runs(dgn, global), 200).verdict;
        assert_eq!(read3([0.6, 0.62, 0.64], [0.2, 0.22, 0.24]), Verdict::Supported);
        assert_eq!(read3([0.2, 0.22, 0.24], [0.6, 0.62, 0.64]), Verdict::NotSupported);
        assert_eq!(read3([0.1, 0.5, 0.9], [0.2, 0.4, 0.6]), Verdict::Inconclusive);
    }

    #[test]
    fn a_match_needs_the_whole_interval_inside_15_points() {
        let w = |lo: f64, hi: f64| Welch { diff: 0.5 * (lo + hi), lo, hi, df: 4.0 };
        assert!(Want::Matches.holds(&w(-0.14, 0.149)));
        assert!(
            !Want::Matches.holds(&w(-0.16, 0.1)) && !Want::Matches.contradicted(&w(-0.16, 0.1))
        );
        assert!(
            Want::Matches.contradicted(&w(0.01, 0.1)) && Want::Matches.contradicted(&w(-0.3, -0.2))
        );
        assert!(
            Want::BeatsOrMatches.holds(&w(-0.1, 0.1)) && Want::BeatsOrMatches.holds(&w(0.2, 0.9))
        );
        assert!(!Want::BeatsOrMatches.holds(&w(-0.2, 0.1)));
        assert!(Want::BeatsOrMatches.contradicted(&w(-0.2, -0.01)));
        assert!(!Want::Beats.holds(&w(-0.1, 0.1)) && Want::Beats.holds(&w(0.001, 0.1)));
    }

    #[test]
    fn a_curve_short_of_three_seeds_at_the_budget_blocks_the_verdict() {
        let mut runs = [
            curve("lift", "DGN", [0.6, 0.62, 0.64]),
            curve("lift", "DGN (global Σ)", [0.2, 0.22, 0.24]),
        ]
        .concat();
        // The third global seed stopped at step 100: it is not at the budget.
        runs[5].points.pop();
        let r = read(&c3(), &runs, 200);
        assert_eq!(r.verdict, Verdict::NotYetMeasured(vec![("DGN (global Σ)".into(), 2)]));
        // Its interval is still shown, from the 2 seeds it has.
        assert!(r.parts[0].1.is_some());
        assert_eq!(
            r.verdict.to_string(),
            "not yet measured (seeds at budget: DGN (global Σ): 2 of 3)"
        );
        let none = read(&c3(), &[], 200);
        assert_eq!(
            none.verdict,
            Verdict::NotYetMeasured(vec![("DGN".into(), 0), ("DGN (global Σ)".into(), 0)])
        );
    }

    /// C1 is supported only if DGN beats or matches every baseline; one baseline ahead of DGN
    /// (resolved) makes it not supported whatever the others show.
    #[test]
    fn c1_needs_every_baseline_and_one_beating_dgn_decides_it() {
        let c1 = claims().into_iter().find(|c| c.id == "C1").unwrap();
        let good = [0.6, 0.62, 0.64];
        let low = [0.1, 0.12, 0.14];
        let base = |rft: [f64; 3], iql: [f64; 3]| {
            [
                curve("lift", "DGN", good),
                curve("lift", "RLPD", low),
                curve("lift", "IBRL", [0.59, 0.62, 0.65]),
                curve("lift", "RFT", rft),
                curve("lift", "IQL", iql),
            ]
            .concat()
        };
        assert_eq!(read(&c1, &base(low, low), 200).verdict, Verdict::Supported);
        assert_eq!(read(&c1, &base([0.9, 0.92, 0.94], low), 200).verdict, Verdict::NotSupported);
        assert_eq!(read(&c1, &base([0.1, 0.6, 0.9], low), 200).verdict, Verdict::Inconclusive);
        // The remedied reading names other curves, absent here.
        let c1r = claims().into_iter().find(|c| c.id == "C1, remedied").unwrap();
        match read(&c1r, &base(low, low), 200).verdict {
            Verdict::NotYetMeasured(short) => assert_eq!(short.len(), 2, "{short:?}"),
            v => panic!("{v:?}"),
        }
    }

    /// A part contradicted between two complete curves decides the claim while other curves are
    /// still short: the runs to come cannot undo "any part contradicted". A part that would only
    /// hold does not decide it.
    #[test]
    fn complete_curves_that_contradict_a_claim_decide_it_early() {
        let c1 = claims().into_iter().find(|c| c.id == "C1").unwrap();
        let mut runs = [
            curve("lift", "DGN", [0.1, 0.12, 0.14]),
            curve("lift", "RLPD", [0.0, 0.01, 0.02]),
            curve("lift", "IBRL", [0.6, 0.62, 0.64]),
            curve("lift", "RFT", [0.0, 0.01, 0.02]),
        ]
        .concat();
        runs.push(flat("lift", "IQL", 1, 0.0));
        let r = read(&c1, &runs, 200);
        assert_eq!(r.verdict, Verdict::NotSupported);
        assert_eq!(r.short, [("IQL".to_string(), 1)]);
        // IBRL two seeds short: it no longer decides anything.
        runs.retain(|r| !(r.label == "IBRL" && r.seed == Some(3)));
        let r = read(&c1, &runs, 200);
        assert_eq!(r.verdict, Verdict::NotYetMeasured(vec![("IBRL".into(), 2), ("IQL".into(), 1)]));
        // Every part that can be read holds, but IQL is short: no early verdict.
        let good = [
            curve("lift", "DGN", [0.6, 0.62, 0.64]),
            curve("lift", "RLPD", [0.0, 0.01, 0.02]),
            curve("lift", "IBRL", [0.0, 0.01, 0.02]),
            curve("lift", "RFT", [0.0, 0.01, 0.02]),
        ]
        .concat();
        assert_eq!(read(&c1, &good, 200).verdict, Verdict::NotYetMeasured(vec![("IQL".into(), 0)]));
    }

    /// C2's first part points the other way: IBRL is the one that must beat or match DGN.
    #[test]
    fn c2_reads_each_part_in_its_own_direction() {
        let c2 = claims().into_iter().find(|c| c.id == "C2").unwrap();
        let (hi, lo) = ([0.8, 0.82, 0.84], [0.1, 0.12, 0.14]);
        let runs = |ibrl: [f64; 3]| {
            [
                curve("lift", "DGN (dropout)", [0.5, 0.52, 0.54]),
                curve("lift", "IBRL", ibrl),
                curve("lift", "IBRL (underfit BC)", lo),
                curve("lift, mh worse", "DGN (dropout)", hi),
                curve("lift, mh worse", "IBRL", lo),
            ]
            .concat()
        };
        assert_eq!(read(&c2, &runs(hi), 200).verdict, Verdict::Supported);
        assert_eq!(read(&c2, &runs(lo), 200).verdict, Verdict::NotSupported);
    }

    /// Every curve a rule names is a label its figure spec gives, in the panel it names: a
    /// renamed label in a spec would otherwise leave its claim "not yet measured" for ever.
    #[test]
    fn every_curve_a_rule_names_is_in_its_figure_spec() {
        for claim in claims() {
            let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join(format!("experiments/{}_cpu.toml", claim.figure));
            let spec = crate::sweep::spec::Spec::load(&path).unwrap();
            let planned = spec.expand(&crate::sweep::spec::spec_dir(&path), &[]).unwrap();
            for p in &claim.parts {
                for label in [p.a, p.b] {
                    let seeds: Vec<u64> = planned
                        .iter()
                        .filter(|r| r.panel == p.panel && r.label == label)
                        .map(|r| r.seed)
                        .collect();
                    assert_eq!(seeds, [1, 2, 3], "{} names {label:?} in {:?}", claim.id, p.panel);
                }
            }
        }
    }

    #[test]
    fn the_table_has_a_row_per_claim_and_reads_missing_sweeps_as_not_measured() {
        let dir = std::env::temp_dir().join(format!("dgn-claims-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let md = table(&dir, "cpu", 30000).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(md.lines().count(), 2 + claims().len(), "{md}");
        assert_eq!(md.matches("**not yet measured (seeds at budget: ").count(), claims().len());
        assert!(md.contains("| C5: DGN is insensitive"), "{md}");
    }
}
