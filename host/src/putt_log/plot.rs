//! Figures of a putt log: one top view per hole in the style of the seed's Figures 7–8 (robot,
//! cup, each try's tracked path, the closest-approach cross-hair, the rest point, distances
//! labelled), and a bar chart of the success rate by distance band and try. PNG or SVG, drawn
//! with a font embedded in the binary so no system fonts are needed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use protocol::golf::{CUP_RADIUS_MM, MM_PER_IN};

use super::holes::{Hole, HoleOutcome};
use super::record::{Length, MissSide, PointMm, Putt, Roll};
use super::stats::{StatsTable, TRIES_SHOWN};

/// DejaVu Sans (Bitstream Vera licence, see `assets/fonts/DejaVuSans-LICENSE.txt`).
static FONT_TTF: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FONT: &str = "sans-serif";

/// Radius of the mobile base as drawn, mm (the RWI B12 is about 300 mm across).
const BASE_RADIUS_MM: f64 = 150.0;

/// Colours for tries 1, 2, 3, … (cycled).
const TRY_COLOURS: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(44, 160, 44),
    RGBColor(140, 86, 75),
];
const GREEN_BG: RGBColor = RGBColor(226, 240, 217);

/// Which image format to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Svg,
}

impl ImageFormat {
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Svg => "svg",
        }
    }
}

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("the embedded font could not be loaded")]
    Font,
    #[error("cannot create output directory {path}: {source}")]
    OutDir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot draw {path}: {message}")]
    Draw { path: PathBuf, message: String },
    #[error("hole {hole} of session {session} has no putts to plot")]
    NoPutts { session: String, hole: u32 },
}

/// Register the embedded font with plotters (once per process).
pub fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_TTF).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, FONT_TTF).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// File name for a hole's figure: `<session>-hole<NNN>.<ext>`, with the session id reduced to
/// characters safe in file names.
pub fn hole_file_name(hole: &Hole, format: ImageFormat) -> String {
    let session: String = hole
        .session_id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{session}-hole{:03}.{}", hole.hole, format.extension())
}

/// Draw every hole with putts and the success chart into `out_dir`; returns the files written.
pub fn plot_all(
    holes: &[Hole],
    table: &StatsTable,
    out_dir: &Path,
    format: ImageFormat,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(out_dir).map_err(|source| PlotError::OutDir {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    for hole in holes.iter().filter(|h| !h.putts.is_empty()) {
        let path = out_dir.join(hole_file_name(hole, format));
        plot_hole(hole, &path, format)?;
        written.push(path);
    }
    let path = out_dir.join(format!("success-by-band.{}", format.extension()));
    plot_success(table, &path, format)?;
    written.push(path);
    Ok(written)
}

fn draw_err(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    }
}

/// Size of a hole figure, pixels.
pub const HOLE_FIGURE_PX: (u32, u32) = (1400, 900);
/// Size of the success chart, pixels.
pub const SUCCESS_FIGURE_PX: (u32, u32) = (1000, 640);

/// Draw one hole's top view to `path`.
pub fn plot_hole(hole: &Hole, path: &Path, format: ImageFormat) -> Result<(), PlotError> {
    ensure_font()?;
    if hole.putts.is_empty() {
        return Err(PlotError::NoPutts {
            session: hole.session_id.clone(),
            hole: hole.hole,
        });
    }
    let result = match format {
        ImageFormat::Png => {
            let root = BitMapBackend::new(path, HOLE_FIGURE_PX).into_drawing_area();
            draw_hole(&root, hole).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
        ImageFormat::Svg => {
            let root = SVGBackend::new(path, HOLE_FIGURE_PX).into_drawing_area();
            draw_hole(&root, hole).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
    };
    result.map_err(draw_err(path))
}

/// Draw the success-rate chart to `path`.
pub fn plot_success(table: &StatsTable, path: &Path, format: ImageFormat) -> Result<(), PlotError> {
    ensure_font()?;
    let result = match format {
        ImageFormat::Png => {
            let root = BitMapBackend::new(path, SUCCESS_FIGURE_PX).into_drawing_area();
            draw_success(&root, table).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
        ImageFormat::Svg => {
            let root = SVGBackend::new(path, SUCCESS_FIGURE_PX).into_drawing_area();
            draw_success(&root, table).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
    };
    result.map_err(draw_err(path))
}

type Area<DB> = DrawingArea<DB, Shift>;

/// A slope field to draw: its panel's title and its gradient (dz/dx, dz/dy) at a point of the
/// green frame, mm.
pub struct SlopeView<'a> {
    pub title: String,
    pub gradient: &'a dyn Fn([f64; 2]) -> [f64; 2],
}

impl std::fmt::Debug for SlopeView<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SlopeView")
            .field("title", &self.title)
            .finish_non_exhaustive()
    }
}

/// The operator's view of a green: one panel per slope field (the learned green, and in
/// simulation the true one beside it), each with arrows downhill over the area putted on and
/// the putts' paths over them, in the green frame.
#[derive(Debug)]
pub struct GreenFigure<'a> {
    pub title: String,
    pub views: Vec<SlopeView<'a>>,
    /// The putts' rolling paths, green frame, mm.
    pub paths: Vec<Vec<[f64; 2]>>,
    /// The cups putted at, green frame, mm.
    pub cups: Vec<[f64; 2]>,
    /// Arrows farther than this from every path point are drawn faint: no putt has rolled
    /// near them, so what a learned field shows there is its prior.
    pub seen_within_mm: f64,
    /// Lines of text under the panels.
    pub notes: Vec<String>,
}

/// Size of the green figure, pixels.
pub const GREEN_FIGURE_PX: (u32, u32) = (1500, 900);
/// Arrows across the longer side of a panel.
const ARROWS_ACROSS: usize = 24;
/// Colour of the arrows (downhill), and of those where nothing has been seen.
const ARROW: RGBColor = RGBColor(20, 70, 150);
const ARROW_FAINT: RGBColor = RGBColor(160, 175, 200);

/// Draw the green figure to `path`.
pub fn plot_green(
    fig: &GreenFigure<'_>,
    path: &Path,
    format: ImageFormat,
) -> Result<(), PlotError> {
    ensure_font()?;
    let result = match format {
        ImageFormat::Png => {
            let root = BitMapBackend::new(path, GREEN_FIGURE_PX).into_drawing_area();
            draw_green(&root, fig).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
        ImageFormat::Svg => {
            let root = SVGBackend::new(path, GREEN_FIGURE_PX).into_drawing_area();
            draw_green(&root, fig).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
    };
    result.map_err(draw_err(path))
}

/// The arrows' grid over `b`: points and the spacing between them, mm.
fn arrow_grid(b: &Bounds) -> (Vec<[f64; 2]>, f64) {
    let (w, h) = (b.x1 - b.x0, b.y1 - b.y0);
    let step = (w.max(h) / ARROWS_ACROSS as f64).max(1.0);
    let (nx, ny) = ((w / step).floor() as usize, (h / step).floor() as usize);
    let (ox, oy) = (
        b.x0 + (w - nx as f64 * step) / 2.0 + step / 2.0,
        b.y0 + (h - ny as f64 * step) / 2.0 + step / 2.0,
    );
    let pts = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| [ox + i as f64 * step, oy + j as f64 * step]))
        .collect();
    (pts, step)
}

/// How many grade units (rise over run) an arrow one grid step long stands for: the largest
/// slope any panel shows, rounded up to a readable step, so every panel is drawn to one scale.
fn arrow_scale(fig: &GreenFigure<'_>, pts: &[[f64; 2]]) -> f64 {
    let top = fig
        .views
        .iter()
        .flat_map(|v| pts.iter().map(move |p| (v.gradient)(*p)))
        .map(|g| g[0].hypot(g[1]))
        .filter(|m| m.is_finite())
        .fold(0.0f64, f64::max);
    [0.002, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.5, 1.0]
        .into_iter()
        .find(|s| *s >= top)
        .unwrap_or(top.max(1e-6))
}

fn draw_green<DB: DrawingBackend>(root: &Area<DB>, fig: &GreenFigure<'_>) -> Result<(), String> {
    root.fill(&WHITE).map_err(s)?;
    let root = root.titled(&fig.title, (FONT, 24).into_font()).map_err(s)?;
    let notes_h = 40 + 24 * fig.notes.len() as u32;
    let (upper, text_area) = root.split_vertically(root.dim_in_pixel().1.saturating_sub(notes_h));
    let panels = upper.split_evenly((1, fig.views.len().max(1)));
    let points = fig
        .paths
        .iter()
        .flatten()
        .chain(fig.cups.iter())
        .map(|p| (p[0], p[1]));
    let area = Bounds::around(points)
        .ok_or("no putts to draw the green around")?
        .pad(500.0);
    let (pw, ph) = panels.first().map(|p| p.dim_in_pixel()).ok_or("no panel")?;
    let b = area.equal_aspect(f64::from(pw) - 90.0, f64::from(ph) - 80.0);
    let (grid, step) = arrow_grid(&b);
    let scale = arrow_scale(fig, &grid);
    let seen: Vec<bool> = grid
        .iter()
        .map(|g| {
            fig.paths
                .iter()
                .flatten()
                .any(|p| (p[0] - g[0]).hypot(p[1] - g[1]) <= fig.seen_within_mm)
        })
        .collect();
    for (panel, view) in panels.iter().zip(&fig.views) {
        let mut chart = green_chart(
            panel,
            b,
            &view.title,
            ("X (mm, green frame)", "Y (mm, green frame)"),
        )?;
        // Downhill arrows: the way the slope pulls a ball, one grid step for `scale`.
        for (g, seen) in grid.iter().zip(&seen) {
            let d = (view.gradient)(*g);
            if !(d[0].is_finite() && d[1].is_finite()) {
                continue;
            }
            let k = step * 0.9 / scale;
            let tip = (g[0] - d[0] * k, g[1] - d[1] * k);
            let tail = (g[0], g[1]);
            let colour = if *seen { ARROW } else { ARROW_FAINT };
            let len = (tip.0 - tail.0).hypot(tip.1 - tail.1);
            let mut lines = vec![vec![tail, tip]];
            if len > step * 0.08 {
                // The head: two strokes back from the tip at ±25°.
                let a = (tail.1 - tip.1).atan2(tail.0 - tip.0);
                let h = (step * 0.22).min(len * 0.5);
                for da in [-0.44f64, 0.44] {
                    lines.push(vec![
                        tip,
                        (tip.0 + h * (a + da).cos(), tip.1 + h * (a + da).sin()),
                    ]);
                }
            }
            for l in lines {
                for run in b.clip_polyline(&l) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            run,
                            colour.stroke_width(2),
                        )))
                        .map_err(s)?;
                }
            }
        }
        for path in &fig.paths {
            let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
            for run in b.clip_polyline(&pts) {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        run,
                        RGBColor(200, 90, 20).mix(0.7).stroke_width(1),
                    )))
                    .map_err(s)?;
            }
        }
        for c in &fig.cups {
            if b.contains((c[0], c[1])) {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        circle_points(c[0], c[1], CUP_RADIUS_MM),
                        BLACK.filled(),
                    )))
                    .map_err(s)?;
            }
        }
    }
    let mut y = 10;
    let legend = format!(
        "arrows: downhill, one grid step ({step:.0} mm) long for a {:.1} % slope; faint where no \
         putt rolled within {:.0} mm    orange: the putts' rolling paths    black: cups",
        scale * 100.0,
        fig.seen_within_mm
    );
    for line in fig.notes.iter().chain(std::iter::once(&legend)) {
        text_area
            .draw(&Text::new(
                line.as_str(),
                (20, y),
                (FONT, 16).into_font().color(&RGBColor(40, 40, 40)),
            ))
            .map_err(s)?;
        y += 24;
    }
    Ok(())
}

/// A top view in millimetres over `b`: the caption, the green background and a light mesh
/// with the axes named `desc` (x, y).
fn green_chart<'a, DB: DrawingBackend>(
    area: &'a Area<DB>,
    b: Bounds,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
) -> Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    String,
> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 18).into_font())
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(b.x0..b.x1, b.y0..b.y1)
        .map_err(s)?;
    chart.plotting_area().fill(&GREEN_BG).map_err(s)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 13).into_font())
        .axis_desc_style((FONT, 14).into_font())
        .light_line_style(RGBColor(210, 225, 200))
        .bold_line_style(RGBColor(190, 210, 180))
        .draw()
        .map_err(s)?;
    Ok(chart)
}

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// An axis-aligned box in the green's plane, mm.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Bounds {
    fn around(points: impl IntoIterator<Item = (f64, f64)>) -> Option<Self> {
        let mut b: Option<Bounds> = None;
        for (x, y) in points
            .into_iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
        {
            b = Some(match b {
                None => Bounds {
                    x0: x,
                    x1: x,
                    y0: y,
                    y1: y,
                },
                Some(b) => Bounds {
                    x0: b.x0.min(x),
                    x1: b.x1.max(x),
                    y0: b.y0.min(y),
                    y1: b.y1.max(y),
                },
            });
        }
        b
    }

    fn pad(self, mm: f64) -> Self {
        Bounds {
            x0: self.x0 - mm,
            x1: self.x1 + mm,
            y0: self.y0 - mm,
            y1: self.y1 + mm,
        }
    }

    /// Grow the narrower dimension so that one millimetre is as many pixels across as up.
    fn equal_aspect(self, px_w: f64, px_h: f64) -> Self {
        let (w, h) = (self.x1 - self.x0, self.y1 - self.y0);
        let (cx, cy) = ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0);
        let scale = (w / px_w).max(h / px_h).max(1e-9);
        let (w, h) = (scale * px_w / 2.0, scale * px_h / 2.0);
        Bounds {
            x0: cx - w,
            x1: cx + w,
            y0: cy - h,
            y1: cy + h,
        }
    }

    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }

    /// Clip the segment a→b to the box (Liang–Barsky); `None` when it lies outside.
    fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 - self.x0),
            (dx, self.x1 - a.0),
            (-dy, a.1 - self.y0),
            (dy, self.y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    return None;
                }
            }
        }
        Some((
            (a.0 + t0 * dx, a.1 + t0 * dy),
            (a.0 + t1 * dx, a.1 + t1 * dy),
        ))
    }

    /// Split a polyline into the runs that lie inside the box.
    fn clip_polyline(&self, pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut cur: Vec<(f64, f64)> = Vec::new();
        for w in pts.windows(2) {
            match self.clip(w[0], w[1]) {
                Some((p, q)) => {
                    if cur.last() != Some(&p) {
                        if cur.len() > 1 {
                            runs.push(std::mem::take(&mut cur));
                        }
                        cur.clear();
                        cur.push(p);
                    }
                    cur.push(q);
                }
                None => {
                    if cur.len() > 1 {
                        runs.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                }
            }
        }
        if cur.len() > 1 {
            runs.push(cur);
        }
        runs
    }
}

fn circle_points(cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|i| {
            let a = f64::from(i) / 72.0 * std::f64::consts::TAU;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

/// The base turns in place between tries, so each putt's positions are in its own base frame.
/// Turn every try about the base centre into the first try's frame, by the angle between the
/// cup as measured for that try and as measured for the first: then one cup serves them all.
pub fn in_first_frame(hole: &Hole) -> Hole {
    let mut out = hole.clone();
    let Some(first) = hole.putts.first() else {
        return out;
    };
    let bearing = |c: &PointMm| c.y_mm.atan2(c.x_mm);
    let reference = bearing(&first.cup_mm);
    for p in &mut out.putts {
        let turn = reference - bearing(&p.cup_mm);
        if !turn.is_finite() || turn == 0.0 {
            continue;
        }
        let (sin, cos) = turn.sin_cos();
        let rot = |x: f64, y: f64| (x * cos - y * sin, x * sin + y * cos);
        for q in [&mut p.cup_mm, &mut p.closest_mm, &mut p.rest_mm] {
            (q.x_mm, q.y_mm) = rot(q.x_mm, q.y_mm);
        }
        for s in &mut p.path {
            (s.x_mm, s.y_mm) = rot(s.x_mm, s.y_mm);
        }
        if let Some(r) = &mut p.roll {
            for s in &mut r.path {
                (s.x_mm, s.y_mm) = rot(s.x_mm, s.y_mm);
            }
            for q in &mut r.predictions {
                (q.rest_x_mm, q.rest_y_mm) = rot(q.rest_x_mm, q.rest_y_mm);
            }
        }
    }
    out
}

/// The band two standard deviations either side of a filtered path: out along its left edge,
/// back along its right, as one polygon.
fn uncertainty_band(r: &Roll) -> Vec<(f64, f64)> {
    let n = r.path.len();
    if n < 2 {
        return Vec::new();
    }
    let mut left = Vec::with_capacity(n);
    let mut right = Vec::with_capacity(n);
    for k in 0..n {
        let a = &r.path[k.saturating_sub(1)];
        let b = &r.path[(k + 1).min(n - 1)];
        let (dx, dy) = (b.x_mm - a.x_mm, b.y_mm - a.y_mm);
        let l = dx.hypot(dy);
        let (nx, ny) = if l > 1e-9 {
            (-dy / l, dx / l)
        } else {
            (1.0, 0.0)
        };
        let p = &r.path[k];
        let w = 2.0 * p.sigma_mm;
        left.push((p.x_mm + nx * w, p.y_mm + ny * w));
        right.push((p.x_mm - nx * w, p.y_mm - ny * w));
    }
    left.extend(right.into_iter().rev());
    left
}

fn path_xy(p: &Putt) -> Vec<(f64, f64)> {
    p.path.iter().map(|s| (s.x_mm, s.y_mm)).collect()
}

fn try_colour(try_number: u32) -> RGBColor {
    TRY_COLOURS[(try_number.saturating_sub(1) as usize) % TRY_COLOURS.len()]
}

fn outcome_text(hole: &Hole) -> String {
    match hole.outcome {
        HoleOutcome::Made(t) => format!("holed on try {t}"),
        HoleOutcome::Missed => format!("missed all {} tries", hole.putts.len()),
        HoleOutcome::Aborted => match &hole.aborted {
            Some(a) => format!("ended: {} ({})", a.reason, a.message),
            None => "ended abnormally".into(),
        },
        HoleOutcome::Unfinished => "unfinished (log ends mid-hole)".into(),
    }
}

/// One line per try for the figure's text block.
pub fn try_caption(p: &Putt) -> String {
    let result = if p.holed {
        "HOLED".to_owned()
    } else {
        match &p.miss {
            Some(m) => {
                let side = match m.side {
                    MissSide::Left => "left",
                    MissSide::Right => "right",
                    MissSide::Centre => "on line",
                };
                let length = match m.length {
                    Length::Long => "long",
                    Length::Short => "short",
                };
                format!(
                    "missed {:.0} mm {side}, {:.0} mm {length}",
                    m.lateral_mm, m.along_mm
                )
            }
            None => "missed".to_owned(),
        }
    };
    let planned = p.planned.map_or(String::new(), |b| {
        format!(
            " | planned: {}, P(holed) {:.0} %",
            b.words(),
            b.p_holed * 100.0
        )
    });
    format!(
        "try {}: {} speed {} pitch {} θ3 {:.2}° (adj {:+.2}°) | closest {:.0} mm ({:.1} in), \
         rest {:.0} mm ({:.1} in) from cup | {result}{planned}",
        p.try_number,
        p.strategy,
        p.speed_code,
        p.pitch_steps,
        p.theta3_deg(),
        p.adjustment_deg(),
        p.closest_distance_mm,
        p.closest_distance_mm / MM_PER_IN,
        p.rest_distance_mm(),
        p.rest_distance_mm() / MM_PER_IN,
    )
}

fn draw_hole<DB: DrawingBackend>(root: &Area<DB>, hole: &Hole) -> Result<(), String> {
    root.fill(&WHITE).map_err(s)?;
    let hole = &in_first_frame(hole);
    let first = &hole.putts[0];
    let cup = (first.cup_mm.x_mm, first.cup_mm.y_mm);
    let title = format!(
        "Session {}, hole {}: cup at D = {:.1} in ({:.0} mm), {}  [frame of try 1]",
        hole.session_id,
        hole.hole,
        first.distance_in,
        first.distance_mm,
        outcome_text(hole)
    );
    let root = root.titled(&title, (FONT, 24).into_font()).map_err(s)?;
    let (upper, text_area) = root.split_vertically(root.dim_in_pixel().1 - 150);
    let (left, right) = upper.split_horizontally(520);

    // Whole scene, to scale: robot at the origin, the cup, every path and rest point.
    let scene_pts = hole
        .putts
        .iter()
        .flat_map(|p| {
            path_xy(p)
                .into_iter()
                .chain([(p.rest_mm.x_mm, p.rest_mm.y_mm)])
        })
        .chain([
            (0.0, 0.0),
            (-BASE_RADIUS_MM, -BASE_RADIUS_MM),
            (BASE_RADIUS_MM, BASE_RADIUS_MM),
            cup,
        ]);
    let scene = Bounds::around(scene_pts)
        .unwrap_or(Bounds {
            x0: -1.0,
            x1: 1.0,
            y0: -1.0,
            y1: 1.0,
        })
        .pad(250.0);
    let (lw, lh) = left.dim_in_pixel();
    let scene = scene.equal_aspect(f64::from(lw) - 90.0, f64::from(lh) - 80.0);
    draw_view(&left, hole, cup, scene, "Top view (robot frame, mm)", false)?;

    // Near the cup, where the misses are: closest approaches and rest points.
    let reach = hole
        .putts
        .iter()
        .flat_map(|p| {
            [
                p.closest_mm.horizontal_distance_mm(&p.cup_mm),
                p.rest_distance_mm(),
            ]
        })
        .filter(|d| d.is_finite())
        .fold(0.0f64, f64::max);
    let half = (reach * 1.25 + 80.0).clamp(300.0, 2500.0);
    let (rw, rh) = right.dim_in_pixel();
    let near = Bounds {
        x0: cup.0 - half,
        x1: cup.0 + half,
        y0: cup.1 - half,
        y1: cup.1 + half,
    }
    .equal_aspect(f64::from(rw) - 90.0, f64::from(rh) - 80.0);
    draw_view(&right, hole, cup, near, "Near the cup (mm)", true)?;

    // Text block: one line per try, in the try's colour.
    let mut y = 10;
    for p in &hole.putts {
        text_area
            .draw(&Text::new(
                try_caption(p),
                (20, y),
                (FONT, 17).into_font().color(&try_colour(p.try_number)),
            ))
            .map_err(s)?;
        y += 26;
    }
    let legend = if hole.putts.iter().any(|p| p.roll.is_some()) {
        "+ cross-hair: closest approach    ● rest point    shaded: filtered path ±2σ    \
         × and ring: rest point predicted at 0.25/0.5/1/2 s (95 %)    black disc: cup"
    } else {
        "+ cross-hair: closest approach to the cup    ● filled dot: rest point    \
         black disc: cup (108 mm)    grey disc: robot base"
    };
    text_area
        .draw(&Text::new(
            legend,
            (20, y + 6),
            (FONT, 15).into_font().color(&RGBColor(90, 90, 90)),
        ))
        .map_err(s)?;
    Ok(())
}

fn draw_view<DB: DrawingBackend>(
    area: &Area<DB>,
    hole: &Hole,
    cup: (f64, f64),
    b: Bounds,
    caption: &str,
    labels: bool,
) -> Result<(), String> {
    let mut chart = green_chart(area, b, caption, ("X (mm, right)", "Y (mm, forward)"))?;

    // Robot base, and its forward (+Y) direction.
    let base: Vec<(f64, f64)> = circle_points(0.0, 0.0, BASE_RADIUS_MM)
        .into_iter()
        .filter(|p| b.contains(*p))
        .collect();
    if base.len() > 2 {
        chart
            .draw_series(std::iter::once(Polygon::new(
                base,
                RGBColor(150, 150, 150).filled(),
            )))
            .map_err(s)?;
        chart
            .draw_series(
                b.clip_polyline(&[(0.0, 0.0), (0.0, BASE_RADIUS_MM * 1.6)])
                    .into_iter()
                    .map(|run| PathElement::new(run, BLACK.stroke_width(2))),
            )
            .map_err(s)?;
        chart
            .draw_series(std::iter::once(Text::new(
                "robot",
                (BASE_RADIUS_MM * 1.1, -BASE_RADIUS_MM * 0.3),
                (FONT, 14).into_font(),
            )))
            .map_err(s)?;
    }

    // The cup: 108 mm black disc, at least a few pixels across.
    chart
        .draw_series(std::iter::once(Polygon::new(
            circle_points(cup.0, cup.1, CUP_RADIUS_MM),
            BLACK.filled(),
        )))
        .map_err(s)?;
    chart
        .draw_series(std::iter::once(Circle::new(cup, 4, BLACK.filled())))
        .map_err(s)?;

    for p in &hole.putts {
        let colour = try_colour(p.try_number);
        if let Some(r) = &p.roll {
            // The filtered path's ±2σ band, under the path.
            let band: Vec<(f64, f64)> = uncertainty_band(r)
                .into_iter()
                .map(|(x, y)| (x.clamp(b.x0, b.x1), y.clamp(b.y0, b.y1)))
                .collect();
            if band.len() > 2 {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        band,
                        colour.mix(0.3).filled(),
                    )))
                    .map_err(s)?;
            }
            // The rest point as predicted 0.25 / 0.5 / 1 / 2 s after launch: its 95 % circle.
            for q in &r.predictions {
                let ring: Vec<(f64, f64)> =
                    circle_points(q.rest_x_mm, q.rest_y_mm, q.radius95_mm.max(5.0));
                for run in b.clip_polyline(&ring) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            run,
                            colour.mix(0.9).stroke_width(1),
                        )))
                        .map_err(s)?;
                }
                let at = (q.rest_x_mm, q.rest_y_mm);
                if b.contains(at) {
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at(at)
                                + Cross::new((0, 0), 4, colour.stroke_width(2))
                                + Text::new(
                                    format!("{} s", q.after_s),
                                    (6, -14),
                                    (FONT, 12).into_font().color(&colour),
                                ),
                        ))
                        .map_err(s)?;
                }
            }
        }
        let runs = b.clip_polyline(&path_xy(p));
        chart
            .draw_series(
                runs.into_iter()
                    .map(|run| PathElement::new(run, colour.stroke_width(3))),
            )
            .map_err(s)?
            .label(format!("try {}", p.try_number))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
        let closest = (p.closest_mm.x_mm, p.closest_mm.y_mm);
        if b.contains(closest) {
            let hair = EmptyElement::at(closest)
                + PathElement::new(vec![(-12, 0), (12, 0)], BLACK.stroke_width(2))
                + PathElement::new(vec![(0, -12), (0, 12)], BLACK.stroke_width(2))
                + Circle::new((0, 0), 6, colour.stroke_width(2));
            chart.draw_series(std::iter::once(hair)).map_err(s)?;
            if labels {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(closest)
                            + Text::new(
                                if p.holed {
                                    format!("{}: holed", p.try_number)
                                } else {
                                    format!(
                                        "{}: closest {:.0} mm",
                                        p.try_number, p.closest_distance_mm
                                    )
                                },
                                (14, -20 - 17 * (p.try_number.saturating_sub(1) as i32 % 4)),
                                (FONT, 14).into_font().color(&colour),
                            ),
                    ))
                    .map_err(s)?;
            }
        }
        let rest = (p.rest_mm.x_mm, p.rest_mm.y_mm);
        if b.contains(rest) && !p.holed {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(rest)
                        + Circle::new((0, 0), 7, colour.filled())
                        + Circle::new((0, 0), 7, BLACK.stroke_width(1)),
                ))
                .map_err(s)?;
            if labels {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(rest)
                            + Text::new(
                                format!("{}: rest {:.0} mm", p.try_number, p.rest_distance_mm()),
                                (10, 6),
                                (FONT, 14).into_font().color(&colour),
                            ),
                    ))
                    .map_err(s)?;
            }
        }
    }
    if labels {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 15).into_font())
            .draw()
            .map_err(s)?;
    }
    Ok(())
}

/// The seed paper's shares (first / within two / within three), by band label (§9).
fn paper_shares(label: &str) -> Option<[f64; 3]> {
    match label {
        "120-150" => Some([0.59, 0.77, 0.95]),
        "151-170" => Some([0.56, 0.80, 0.92]),
        "171-220" => Some([0.45, 0.70, 0.87]),
        _ => None,
    }
}

fn draw_success<DB: DrawingBackend>(root: &Area<DB>, table: &StatsTable) -> Result<(), String> {
    root.fill(&WHITE).map_err(s)?;
    let mut rows: Vec<_> = table.bands.iter().collect();
    if table.outside.holes > 0 {
        rows.push(&table.outside);
    }
    rows.push(&table.all);
    // Each group takes TRIES_SHOWN bar slots and one empty slot as a gap.
    let slots = (TRIES_SHOWN + 1) as u32;
    let n = rows.len() as u32 * slots - 1;
    let labels: Vec<String> = rows
        .iter()
        .map(|r| {
            if r.band.is_some() {
                format!("{} in ({} holes)", r.label, r.holes)
            } else {
                format!("{} ({} holes)", r.label, r.holes)
            }
        })
        .collect();
    let mut chart = ChartBuilder::on(root)
        .caption(
            "Holes made by distance band and try (black ticks: seed paper, §9)",
            (FONT, 22).into_font(),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d((0u32..n).into_segmented(), 0f64..122f64)
        .map_err(s)?;
    let label_of = |v: &SegmentValue<u32>| match v {
        SegmentValue::CenterOf(i) | SegmentValue::Exact(i) if i % slots == 1 => labels
            .get((i / slots) as usize)
            .cloned()
            .unwrap_or_default(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n as usize)
        .x_label_formatter(&label_of)
        .y_desc("holes made (%)")
        .y_label_formatter(&|v| {
            if *v <= 100.0 {
                format!("{v:.0}")
            } else {
                String::new()
            }
        })
        .label_style((FONT, 14).into_font())
        .axis_desc_style((FONT, 15).into_font())
        .draw()
        .map_err(s)?;
    let names = ["first try", "within 2", "within 3"];
    // The paper's ticks only mean something over the paper's bands.
    let paper_bands =
        table.bands.len() == 3 && table.bands.iter().all(|b| paper_shares(&b.label).is_some());
    for k in 0..TRIES_SHOWN {
        let colour = TRY_COLOURS[k];
        let bars: Vec<_> = rows
            .iter()
            .enumerate()
            .filter_map(|(g, r)| {
                let v = r.share_within[k]? * 100.0;
                let x = g as u32 * slots + k as u32;
                let mut bar = Rectangle::new(
                    [
                        (SegmentValue::Exact(x), 0.0),
                        (SegmentValue::Exact(x + 1), v),
                    ],
                    colour.filled(),
                );
                bar.set_margin(0, 0, 3, 3);
                Some(bar)
            })
            .collect();
        chart
            .draw_series(bars)
            .map_err(s)?
            .label(names[k])
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
        chart
            .draw_series(rows.iter().enumerate().filter_map(|(g, r)| {
                let v = r.share_within[k]? * 100.0;
                let x = g as u32 * slots + k as u32;
                Some(
                    EmptyElement::at((SegmentValue::CenterOf(x), v))
                        + Text::new(format!("{v:.0}"), (-10, -18), (FONT, 13).into_font()),
                )
            }))
            .map_err(s)?;
        chart
            .draw_series(rows.iter().enumerate().filter_map(|(g, r)| {
                if !paper_bands {
                    return None;
                }
                let paper = if r.label == "all" {
                    // The paper's all-distance figure (120–220 in).
                    [0.54, 0.76, 0.92]
                } else {
                    paper_shares(&r.label)?
                };
                let x = g as u32 * slots + k as u32;
                Some(PathElement::new(
                    vec![
                        (SegmentValue::Exact(x), paper[k] * 100.0),
                        (SegmentValue::Exact(x + 1), paper[k] * 100.0),
                    ],
                    BLACK.stroke_width(3),
                ))
            }))
            .map_err(s)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 15).into_font())
        .draw()
        .map_err(s)?;
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::putt_log::record::PathSample;

    #[test]
    fn later_tries_are_turned_into_the_first_tries_frame() {
        let putt = |cup: PointMm, rest: PointMm| Putt {
            try_number: 1,
            max_tries: 3,
            cup_mm: cup,
            distance_in: 150.0,
            distance_mm: 3810.0,
            policy: "arnie".into(),
            strategy: "approach".into(),
            speed_code: 252,
            pitch_steps: 70,
            theta3_rad: 0.0,
            adjustment_rad: 0.0,
            path: vec![PathSample {
                t_s: 0.0,
                x_mm: rest.x_mm,
                y_mm: rest.y_mm,
                z_mm: 0.0,
            }],
            closest_mm: rest,
            closest_distance_mm: 0.0,
            rest_mm: rest,
            miss: None,
            holed: true,
            thresholds: crate::putt_log::Thresholds {
                cup_left: 60,
                cup_right: 60,
                ball: 250,
            },
            capture: None,
            roll: None,
            played_from: None,
            ball_lost: false,
            planned: None,
        };
        // The base turned 0.1 rad left between tries: the cup, straight ahead in try 1,
        // appears 0.1 rad to the right in try 2, and so does the ball that went in.
        let d = 3810.0;
        let a = std::f64::consts::FRAC_PI_2 - 0.1;
        let seen = PointMm::new(d * a.cos(), d * a.sin(), 0.0);
        let hole = Hole {
            session_id: "s".into(),
            hole: 1,
            distance_in: Some(150.0),
            putts: vec![
                putt(PointMm::new(0.0, d, 0.0), PointMm::new(100.0, d, 0.0)),
                putt(seen, seen),
            ],
            aborted: None,
            outcome: HoleOutcome::Made(2),
        };
        let turned = in_first_frame(&hole);
        assert_eq!(turned.putts[0], hole.putts[0]);
        let p = &turned.putts[1];
        assert!(p.cup_mm.x_mm.abs() < 1e-9 && (p.cup_mm.y_mm - d).abs() < 1e-9);
        assert!(p.rest_mm.horizontal_distance_mm(&p.cup_mm) < 1e-9);
        assert!((p.path[0].x_mm - p.cup_mm.x_mm).abs() < 1e-9);
    }
}
