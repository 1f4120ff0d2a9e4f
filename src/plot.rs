//! `dgn plot`: an `eval.csv` column (success rate by default) against env steps, mean ± standard
//! error over seeds, one curve per label and one panel per task, from `dgn sweep` directories or
//! plain run directories. The numbers behind the figure go to `FIG.csv` (and, with `--table`, a
//! markdown table to `FIG.md`) so the paper's tables and figures come from one aggregation.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

pub use crate::curves::{
    aggregate, discover, label_order, load_runs, mean_se, parse_series, read_series, task_order,
    Curve, Run, RunRef, Stat,
};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// DejaVu Sans (`assets/fonts/LICENSE-DejaVu.txt`): plotters' `ab_glyph` text needs a font
/// registered in-process, and headless machines have no system font libraries to find one.
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The fixed palette (matplotlib's tab10), indexed by a label's first appearance, so a label has
/// the same colour in every panel and in every figure of the same sweep.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The metric that is shown in percent and gets the "first step ≥ 80 %" column.
pub const SUCCESS: &str = "success_rate";

/// Default pixels per panel.
const PANEL: (u32, u32) = (480, 360);

/// What `dgn plot` was asked for.
#[derive(Debug, Clone)]
pub struct PlotOptions {
    pub dirs: Vec<PathBuf>,
    /// The figure (`.png` or `.svg`); `FIG.csv` and `FIG.md` go beside it.
    pub out: PathBuf,
    /// The CSV column to plot.
    pub metric: String,
    /// The CSV file of each run (`eval.csv`, `eval_greedy.csv`, `pretrain.csv`).
    pub file: String,
    pub table: bool,
    /// The table's step columns (default: every evaluation step).
    pub table_steps: Option<Vec<u64>>,
    /// The method the success-rate table's verdict compares every other one with (default:
    /// each task's first, DGN in every figure spec).
    pub reference: Option<String>,
    /// Figure size in pixels (default: 480 × 360 per panel).
    pub width: Option<u32>,
    pub height: Option<u32>,
}

/// Loads, aggregates, draws and writes `FIG.csv` (and `FIG.md` with `--table`). Returns the
/// markdown table when one was asked for, for the caller to print.
pub fn run(opts: &PlotOptions) -> Result<Option<String>, String> {
    let format = Format::of(&opts.out)?;
    let runs = load_runs(&opts.dirs, &opts.file, &opts.metric)?;
    let curves = aggregate(&runs);
    // The table can fail on --table-steps: before any file is written.
    let table = match opts.table {
        true => {
            let mut md = markdown_table(&curves, &opts.metric, opts.table_steps.as_deref())?;
            if opts.metric == SUCCESS {
                md += &crate::verdict::verdict_table(&runs, opts.reference.as_deref())?;
            }
            Some(md)
        }
        false => None,
    };
    if let Some(parent) = opts.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    let (w, h) = figure_size(task_order(&curves).len());
    let size = (opts.width.unwrap_or(w), opts.height.unwrap_or(h));
    draw_figure(&curves, &opts.metric, &opts.out, format, size)?;
    let csv = opts.out.with_extension("csv");
    write(&csv, &curves_csv(&curves))?;
    let mut wrote = format!("{}, {}", opts.out.display(), csv.display());
    if let Some(t) = &table {
        let md = opts.out.with_extension("md");
        write(&md, t)?;
        write!(wrote, ", {}", md.display()).unwrap();
    }
    eprintln!("{} curves from {} runs -> {wrote}", curves.len(), runs.len());
    Ok(table)
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

// ---- numbers out --------------------------------------------------------------------------------

/// `task,label,step,n,mean,se`, one row per curve point; `se` is empty for a single seed.
pub fn curves_csv(curves: &[Curve]) -> String {
    let mut s = String::from("task,label,step,n,mean,se\n");
    for c in curves {
        for p in &c.points {
            let se = if p.se.is_finite() { format!("{:.6}", p.se) } else { String::new() };
            let (task, label) = (csv_field(&c.task), csv_field(&c.label));
            writeln!(s, "{task},{label},{},{},{:.6},{se}", p.step, p.n, p.mean).unwrap();
        }
    }
    s
}

/// Quotes a CSV field that needs it (a label with a comma).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The success-rate level of the "first step" column.
const THRESHOLD: f64 = 0.8;

/// Per task, a markdown table: a row per label, a column per evaluation step (`steps`, or all
/// of the task's), `mean ± se` (percent for success rate), the seed count, and for success rate
/// the first step whose mean reaches 80 %. A step no curve has is an error: likely a typo.
pub fn markdown_table(
    curves: &[Curve],
    metric: &str,
    steps: Option<&[u64]>,
) -> Result<String, String> {
    if let Some(steps) = steps {
        let all: Vec<u64> = all_steps(curves.iter());
        if let Some(s) = steps.iter().find(|s| !all.contains(s)) {
            let have: Vec<String> = all.iter().map(u64::to_string).collect();
            return Err(format!(
                "--table-steps: no evaluation at step {s}; the steps are {}",
                have.join(",")
            ));
        }
    }
    let pct = metric == SUCCESS;
    let unit = if pct { " (%)" } else { "" };
    let mut md =
        format!("{metric}{unit}: mean ± s.e. over seeds (n = seeds at that step when fewer)\n");
    for task in task_order(curves) {
        let panel: Vec<&Curve> = curves.iter().filter(|c| c.task == task).collect();
        let cols = steps.map_or_else(|| all_steps(panel.iter().copied()), <[u64]>::to_vec);
        md += &task_table(task, &panel, &cols, pct);
    }
    Ok(md)
}

fn all_steps<'a>(curves: impl Iterator<Item = &'a Curve>) -> Vec<u64> {
    let mut steps: Vec<u64> = curves.flat_map(|c| c.points.iter().map(|p| p.step)).collect();
    steps.sort_unstable();
    steps.dedup();
    steps
}

fn task_table(task: &str, panel: &[&Curve], steps: &[u64], pct: bool) -> String {
    let mut head: Vec<String> = vec!["label".into(), "n".into()];
    head.extend(steps.iter().map(u64::to_string));
    if pct {
        head.push("first step mean ≥ 80 %".into());
    }
    let mut md = format!("\n### {task}\n\n| {} |\n", head.join(" | "));
    let align: Vec<&str> =
        head.iter().enumerate().map(|(i, _)| if i == 0 { ":--" } else { "--:" }).collect();
    writeln!(md, "| {} |", align.join(" | ")).unwrap();
    for c in panel {
        let mut row = vec![c.label.replace('|', "\\|"), c.seeds.to_string()];
        for s in steps {
            row.push(
                c.points
                    .iter()
                    .find(|p| p.step == *s)
                    .map_or("–".into(), |p| cell(p, c.seeds, pct)),
            );
        }
        if pct {
            let first = c.points.iter().find(|p| p.mean >= THRESHOLD);
            row.push(first.map_or("–".into(), |p| p.step.to_string()));
        }
        writeln!(md, "| {} |", row.join(" | ")).unwrap();
    }
    md
}

/// `62.0 ± 4.1` (percent) or `0.412 ± 0.030`; no s.e. for one seed; `(n=2)` when some seeds lack
/// the step, since that mean is over fewer seeds than the row's.
fn cell(p: &Stat, seeds: usize, pct: bool) -> String {
    let (scale, digits) = match (pct, p.mean.abs() >= 10.0) {
        (true, _) => (100.0, 1),
        (false, true) => (1.0, 1),
        (false, false) => (1.0, 3),
    };
    let mut s = format!("{:.*}", digits, scale * p.mean);
    if p.se.is_finite() {
        write!(s, " ± {:.*}", digits, scale * p.se).unwrap();
    }
    if p.n < seeds {
        write!(s, " (n={})", p.n).unwrap();
    }
    s
}

// ---- figure -------------------------------------------------------------------------------------

/// The figure's file type, from the `-o` extension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    pub fn of(out: &Path) -> Result<Format, String> {
        let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(format!("-o {}: expected a .png or .svg file", out.display())),
        }
    }
}

/// (rows, columns) of panels: one row up to three tasks, else two rows (2 × 2 for four).
pub fn grid(panels: usize) -> (usize, usize) {
    let rows = if panels > 3 { 2 } else { 1 };
    (rows, panels.max(1).div_ceil(rows))
}

/// The default figure size: 480 × 360 pixels per panel.
pub fn figure_size(panels: usize) -> (u32, u32) {
    let (rows, cols) = grid(panels);
    (PANEL.0 * cols as u32, PANEL.1 * rows as u32)
}

/// Draws the figure into `out`.
pub fn draw_figure(
    curves: &[Curve],
    metric: &str,
    out: &Path,
    format: Format,
    size: (u32, u32),
) -> Result<(), String> {
    let err = |e: String| format!("cannot draw {}: {e}", out.display());
    match format {
        Format::Png => {
            let root = BitMapBackend::new(out, size).into_drawing_area();
            render(&root, curves, metric).and_then(|_| root.present().map_err(text)).map_err(err)
        }
        Format::Svg => {
            let root = SVGBackend::new(out, size).into_drawing_area();
            render(&root, curves, metric).and_then(|_| root.present().map_err(text)).map_err(err)
        }
    }
}

/// The figure as RGB bytes (row-major, 3 per pixel): what the PNG holds, for checks without an
/// image decoder.
pub fn render_rgb(curves: &[Curve], metric: &str, size: (u32, u32)) -> Result<Vec<u8>, String> {
    let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        render(&root, curves, metric)?;
        root.present().map_err(text)?;
    }
    Ok(buf)
}

fn text(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// One panel per task; a legend on the first panel, and on any panel whose labels differ.
fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    curves: &[Curve],
    metric: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded DejaVu Sans font does not load".to_string())?;
    root.fill(&WHITE).map_err(text)?;
    let tasks = task_order(curves);
    let labels = label_order(curves);
    let panel_labels = |task: &str| -> Vec<&str> {
        curves.iter().filter(|c| c.task == task).map(|c| c.label.as_str()).collect()
    };
    let first = tasks.first().map(|t| panel_labels(t)).unwrap_or_default();
    for (i, (task, area)) in tasks.iter().zip(root.split_evenly(grid(tasks.len()))).enumerate() {
        let panel: Vec<&Curve> = curves.iter().filter(|c| c.task == *task).collect();
        let legend = i == 0 || panel_labels(task) != first;
        draw_panel(&area, task, &panel, &labels, metric, legend)?;
    }
    Ok(())
}

/// The colour of `label`: its index among all labels, so it is the same in every panel.
pub fn colour_of(labels: &[&str], label: &str) -> RGBColor {
    let i = labels.iter().position(|l| *l == label).unwrap_or(0);
    PALETTE[i % PALETTE.len()]
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    task: &str,
    panel: &[&Curve],
    labels: &[&str],
    metric: &str,
    legend: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let pct = metric == SUCCESS;
    let scale = if pct { 100.0 } else { 1.0 };
    let x_max = all_steps(panel.iter().copied()).last().copied().unwrap_or(0).max(1) as f64;
    let y = if pct { (0.0, 100.0) } else { value_range(panel) };
    let mut chart = ChartBuilder::on(area)
        .caption(task, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..x_max, y.0..y.1)
        .map_err(text)?;
    let y_desc = if pct { "success rate (%)".to_string() } else { metric.to_string() };
    chart
        .configure_mesh()
        .x_desc("env steps")
        .y_desc(y_desc)
        .x_labels(6)
        .x_label_formatter(&|x| fmt_steps(*x))
        .y_label_formatter(&|v| if pct { format!("{v:.0}") } else { format!("{v}") })
        .max_light_lines(1)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(text)?;
    let clamp = |v: f64| v.clamp(y.0, y.1);
    // Bands first, so that no band covers another curve's line.
    for c in panel {
        let colour = colour_of(labels, &c.label);
        for seg in band_segments(&c.points) {
            let upper = seg.iter().map(|p| (p.step as f64, clamp(scale * (p.mean + p.se))));
            let lower = seg.iter().rev().map(|p| (p.step as f64, clamp(scale * (p.mean - p.se))));
            let outline: Vec<(f64, f64)> = upper.chain(lower).collect();
            // A lone point's band is an error bar: a polygon of zero width would not show.
            let band = if seg.len() == 1 {
                chart.draw_series([PathElement::new(outline, colour.mix(0.5).stroke_width(2))])
            } else {
                chart.draw_series([Polygon::new(outline, colour.mix(0.2).filled())])
            };
            band.map_err(text)?;
        }
    }
    for c in panel {
        let colour = colour_of(labels, &c.label);
        let pts: Vec<(f64, f64)> =
            c.points.iter().map(|p| (p.step as f64, scale * p.mean)).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(text)?
            .label(c.label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 2, colour.filled())))
            .map_err(text)?;
    }
    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(text)?;
    }
    Ok(())
}

/// Maximal runs of consecutive points that have an s.e. (two or more seeds): the band breaks
/// where only one seed reached a step.
fn band_segments(points: &[Stat]) -> Vec<&[Stat]> {
    points.split(|p| !p.se.is_finite()).filter(|s| !s.is_empty()).collect()
}

/// The y range of a metric without a natural one: mean ± se of every point, padded by 5 %.
fn value_range(panel: &[&Curve]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in panel.iter().flat_map(|c| &c.points) {
        let se = if p.se.is_finite() { p.se } else { 0.0 };
        if p.mean.is_finite() {
            lo = lo.min(p.mean - se);
            hi = hi.max(p.mean + se);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    (lo - pad, hi + pad)
}

/// Step ticks: `2.5k`, `15k`, `1.2M`.
pub fn fmt_steps(v: f64) -> String {
    let (div, suffix) = match v.abs() {
        a if a >= 1e6 => (1e6, "M"),
        a if a >= 1e3 => (1e3, "k"),
        _ => (1.0, ""),
    };
    let s = format!("{:.1}", v / div);
    format!("{}{suffix}", s.strip_suffix(".0").unwrap_or(&s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(task: &str, label: &str, seed: u64, points: &[(u64, f64)]) -> Run {
        Run { task: task.into(), label: label.into(), seed: Some(seed), points: points.to_vec() }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn mean_and_standard_error_of_three_seeds() {
        // mean 0.5; deviations -0.3, -0.1, 0.4 → Σd² = 0.26, var = 0.13, se = √(0.13 / 3).
        let (m, se) = mean_se(&[0.2, 0.4, 0.9]);
        assert!(close(m, 0.5), "{m}");
        assert!(close(se, (0.13f64 / 3.0).sqrt()), "{se}");
        assert!(close(se, 0.208_166_599_946_613_27), "{se}");
    }

    #[test]
    fn one_seed_has_no_standard_error() {
        let (m, se) = mean_se(&[0.7]);
        assert_eq!(m, 0.7);
        assert!(se.is_nan());
    }

    #[test]
    fn aggregation_groups_by_task_and_label_in_first_appearance_order() {
        let runs = vec![
            run("lift", "DGN", 1, &[(0, 0.2), (5000, 0.5)]),
            run("can", "DGN", 1, &[(0, 0.0)]),
            run("lift", "RLPD", 1, &[(0, 0.1)]),
            run("lift", "DGN", 2, &[(0, 0.4), (5000, 0.7)]),
            run("lift", "DGN", 3, &[(0, 0.9)]),
        ];
        let curves = aggregate(&runs);
        let keys: Vec<(&str, &str, usize)> =
            curves.iter().map(|c| (c.task.as_str(), c.label.as_str(), c.seeds)).collect();
        assert_eq!(keys, [("lift", "DGN", 3), ("can", "DGN", 1), ("lift", "RLPD", 1)]);
        assert_eq!(task_order(&curves), ["lift", "can"]);
        assert_eq!(label_order(&curves), ["DGN", "RLPD"]);
        let dgn = &curves[0].points;
        assert_eq!((dgn[0].step, dgn[0].n), (0, 3));
        assert!(close(dgn[0].mean, 0.5) && close(dgn[0].se, (0.13f64 / 3.0).sqrt()));
        // Step 5000 only in seeds 1 and 2: mean 0.6, sd √0.02, se √0.02 / √2 = 0.1.
        assert_eq!((dgn[1].step, dgn[1].n), (5000, 2));
        assert!(close(dgn[1].mean, 0.6) && close(dgn[1].se, 0.1), "{:?}", dgn[1]);
        assert!(curves[1].points[0].se.is_nan());
    }

    #[test]
    fn csv_has_one_row_per_point_and_no_se_for_one_seed() {
        let runs = vec![
            run("lift", "DGN", 1, &[(0, 0.2), (5000, 0.5)]),
            run("lift", "DGN", 2, &[(0, 0.4)]),
        ];
        let csv = curves_csv(&aggregate(&runs));
        assert_eq!(
            csv,
            "task,label,step,n,mean,se\n\
             lift,DGN,0,2,0.300000,0.100000\n\
             lift,DGN,5000,1,0.500000,\n"
        );
    }

    #[test]
    fn csv_quotes_labels_with_commas() {
        let csv = curves_csv(&aggregate(&[run("lift", "DGN, global", 1, &[(0, 1.0)])]));
        assert!(csv.contains("\nlift,\"DGN, global\",0,1,"), "{csv}");
    }

    fn table_runs() -> Vec<Run> {
        vec![
            run("lift", "DGN", 1, &[(0, 0.2), (5000, 0.8), (10000, 0.9)]),
            run("lift", "DGN", 2, &[(0, 0.4), (5000, 0.9), (10000, 1.0)]),
            run("lift", "RLPD", 1, &[(0, 0.1), (5000, 0.2)]),
            run("lift", "RLPD", 2, &[(0, 0.3)]),
        ]
    }

    #[test]
    fn markdown_table_in_percent_with_first_step_at_80() {
        let md = markdown_table(&aggregate(&table_runs()), SUCCESS, None).unwrap();
        let want = "\n### lift\n\n\
            | label | n | 0 | 5000 | 10000 | first step mean ≥ 80 % |\n\
            | :-- | --: | --: | --: | --: | --: |\n\
            | DGN | 2 | 30.0 ± 10.0 | 85.0 ± 5.0 | 95.0 ± 5.0 | 5000 |\n\
            | RLPD | 2 | 20.0 ± 10.0 | 20.0 (n=1) | – | – |\n";
        assert!(md.ends_with(want), "{md}");
        assert!(md.starts_with("success_rate (%): mean ± s.e."), "{md}");
    }

    #[test]
    fn markdown_table_picks_steps_and_plain_values_for_other_metrics() {
        let curves = aggregate(&table_runs());
        let md = markdown_table(&curves, "mean_return", Some(&[5000])).unwrap();
        assert!(md.contains("| label | n | 5000 |\n"), "{md}");
        assert!(md.contains("| DGN | 2 | 0.850 ± 0.050 |\n"), "{md}");
        assert!(!md.contains("80 %"), "{md}");
        let err = markdown_table(&curves, SUCCESS, Some(&[5000, 7500])).unwrap_err();
        assert!(
            err.contains("no evaluation at step 7500") && err.contains("0,5000,10000"),
            "{err}"
        );
    }

    const CSV: &str = "step,success_rate,mean_return,episodes,mean_length\n\
                       0,0.4400,0.5,50,136.1\n\
                       2500,0.0000,0.0,50,200.0\n";

    #[test]
    fn series_picks_the_metric_column() {
        assert_eq!(parse_series(CSV, SUCCESS, "e.csv").unwrap(), [(0, 0.44), (2500, 0.0)]);
        assert_eq!(parse_series(CSV, "mean_length", "e.csv").unwrap(), [(0, 136.1), (2500, 200.0)]);
    }

    #[test]
    fn unknown_metric_lists_the_columns() {
        let err = parse_series(CSV, "succes", "run/eval.csv").unwrap_err();
        assert_eq!(
            err,
            "run/eval.csv: no column \"succes\"; columns: step, success_rate, mean_return, \
             episodes, mean_length"
        );
    }

    #[test]
    fn bad_rows_name_the_file_and_line() {
        let bad = format!("{CSV}5000,0.5,0.5,50\n");
        let err = parse_series(&bad, SUCCESS, "run/eval.csv").unwrap_err();
        assert!(
            err.starts_with("run/eval.csv:4: expected 5 comma-separated fields, found 4"),
            "{err}"
        );
        let bad = format!("{CSV}5000,high,0.5,50,1.0\n");
        let err = parse_series(&bad, SUCCESS, "run/eval.csv").unwrap_err();
        assert!(err.starts_with("run/eval.csv:4: expected a number, found \"high\""), "{err}");
        let err = parse_series("", SUCCESS, "run/eval.csv").unwrap_err();
        assert!(err.starts_with("run/eval.csv: empty"), "{err}");
    }

    #[test]
    fn an_unfinished_last_line_is_skipped_and_repeated_steps_keep_the_last_row() {
        let live = format!("{CSV}2500,0.3000,0.3,50,150.0\n5000,0.5");
        assert_eq!(parse_series(&live, SUCCESS, "e.csv").unwrap(), [(0, 0.44), (2500, 0.3)]);
    }

    #[test]
    fn output_format_comes_from_the_extension() {
        assert_eq!(Format::of(Path::new("f/fig.PNG")), Ok(Format::Png));
        assert_eq!(Format::of(Path::new("fig.svg")), Ok(Format::Svg));
        assert!(Format::of(Path::new("fig.pdf")).unwrap_err().contains("expected a .png or .svg"));
        assert!(Format::of(Path::new("fig")).is_err());
    }

    #[test]
    fn panel_grid_and_step_ticks() {
        assert_eq!(grid(1), (1, 1));
        assert_eq!(grid(3), (1, 3));
        assert_eq!(grid(4), (2, 2));
        assert_eq!(grid(5), (2, 3));
        assert_eq!(figure_size(2), (960, 360));
        assert_eq!(fmt_steps(0.0), "0");
        assert_eq!(fmt_steps(2500.0), "2.5k");
        assert_eq!(fmt_steps(15000.0), "15k");
        assert_eq!(fmt_steps(1_200_000.0), "1.2M");
    }

    #[test]
    fn bands_break_where_one_seed_remains() {
        let s = |n: usize| Stat {
            step: n as u64,
            n,
            mean: 0.5,
            se: if n > 1 { 0.1 } else { f64::NAN },
        };
        let pts = [s(2), s(3), s(1), s(2), s(1)];
        let segs: Vec<usize> = band_segments(&pts).iter().map(|s| s.len()).collect();
        assert_eq!(segs, [2, 1]);
    }

    #[test]
    fn rendering_draws_each_label_in_its_palette_colour() {
        let curves = aggregate(&table_runs());
        let (w, h) = (480, 360);
        let rgb = render_rgb(&curves, SUCCESS, (w, h)).unwrap();
        let count = |c: RGBColor| rgb.chunks(3).filter(|p| p == &[c.0, c.1, c.2]).count();
        assert!(count(PALETTE[0]) > 50, "DGN's colour: {} pixels", count(PALETTE[0]));
        assert!(count(PALETTE[1]) > 50, "RLPD's colour: {} pixels", count(PALETTE[1]));
        assert_eq!(count(PALETTE[2]), 0);
        // Text was drawn: dark pixels that no curve has.
        assert!(rgb.chunks(3).filter(|p| p.iter().all(|&v| v < 60)).count() > 200);
    }
}
