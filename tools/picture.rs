//! sieveflow-picture: PNG pictures from a sieveflow MCAP recording or summary
//! (docs/foxglove.md).
//!
//! - `snapshot`: the box at given times, styled like the paper's figures: liquid shaded from
//!   the `/fluid/liquid_fraction` grid with its φ = 0.5 contour, the box outlined, and every
//!   particle of `/metrics` (fed ones included) at its recorded diameter: trapping particles
//!   grey with their springs and anchors black, moving particles red, or, when they come in
//!   more than one size, coloured by diameter on a viridis ramp over the recording's range of
//!   moving diameters, with a colour bar in mm.
//! - `filtration`: the filter of a run with feeds, in four panels: (a) the grade efficiency
//!   at the end against the bins' centre diameter, with the particles that reached the
//!   filter per bin as bars and d50 dashed; (b) fed, in the box, captured and passed over
//!   time; (c) the liquid flux through the filter plane; (d) the pressure drop across the
//!   filter. From the summary JSON, or from the recording's `/metrics` (no grade efficiency
//!   there).
//! - `oscillator`: a trapping particle's displacement against the analytical damped free
//!   oscillation, with the parameters taken from the case stored in the recording.
//! - `sweep`: a sweep's results.csv (`sieveflow sweep`): a metric against an axis, one line
//!   per value of another axis.
//!
//! Everything is read back from the files: particle positions and diameters from
//! `/metrics`, anchors and spring constants from the `sieveflow.case` metadata record, the
//! filter from the summary's `filtration` blocks. Where a recording is read, the recordings
//! of a run and of its resumed continuations (`sieveflow --resume`) can be given together:
//! they are read in sequence, each from its first frame on superseding the earlier ones
//! (tools/recording.rs).

#[path = "recording.rs"]
mod recording;

use clap::{Parser, Subcommand};
use foxglove::messages::Grid;
use plotters::coord::Shift;
use plotters::prelude::*;
use recording::{Recording, Result};
use sieveflow::particles::spring::damped_oscillator_exact;
use sieveflow::record::grid;
use sieveflow::record::metrics::decoded::{self, Metrics};
use sieveflow::scene::{Kind, Particle, Scene, Side, SideCondition};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "sieveflow-picture",
    version,
    about = "PNG pictures from a sieveflow MCAP recording (or a run's recordings in sequence) or summary"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Snapshots of the box at the given times, styled like the paper's figures.
    Snapshot {
        /// The recording (.mcap) written by `sieveflow`, and those of its resumed runs
        /// (`sieveflow --resume`: <stem>.from-<t>s.mcap), in any order: read in sequence,
        /// each from its first frame on superseding the earlier ones.
        #[arg(required = true, value_name = "REC.mcap")]
        mcap: Vec<PathBuf>,
        /// Simulation time [s]; the nearest recorded frame is drawn. Repeat for several.
        #[arg(short, long = "time", required = true, value_name = "SECONDS")]
        times: Vec<f64>,
        /// A .png file (one time only) or a directory [default: beside the earliest
        /// recording, <stem>_t<time>.png].
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Width of the picture [pixels].
        #[arg(long, default_value_t = 800)]
        width: u32,
    },
    /// A trapping particle's displacement against the analytical damped free oscillation.
    Oscillator {
        /// The recording (.mcap) of an oscillator case (no fluid, no gravity), and those of
        /// its resumed runs, in any order (read in sequence, as for `snapshot`).
        #[arg(required = true, value_name = "REC.mcap")]
        mcap: Vec<PathBuf>,
        /// Which particle (index in the case's [[particles]]).
        #[arg(long, default_value_t = 0)]
        particle: usize,
        /// Output .png [default: beside the earliest recording, <stem>_oscillator.png].
        #[arg(short, long)]
        out: Option<PathBuf>,
        #[arg(long, default_value_t = 900)]
        width: u32,
        #[arg(long, default_value_t = 700)]
        height: u32,
    },
    /// The filter: grade efficiency at the end, counts, liquid flux and pressure drop over
    /// time, in four panels.
    Filtration {
        /// The run's summary (.json, `sieveflow --summary`; a resumed run's holds every
        /// frame), or its recording (.mcap: the counts, flux and pressure drop of /metrics;
        /// the grade efficiency is only in the summary) and those of its resumed runs, in
        /// any order (read in sequence, as for `snapshot`).
        #[arg(required = true, value_name = "SUMMARY.json | REC.mcap")]
        input: Vec<PathBuf>,
        /// Output .png [default: beside the input (the earliest recording),
        /// <stem>_filtration.png].
        #[arg(short, long)]
        out: Option<PathBuf>,
        #[arg(long, default_value_t = 1200)]
        width: u32,
        #[arg(long, default_value_t = 900)]
        height: u32,
    },
    /// A sweep's results.csv: a metric (--y) against an axis (--x), one line per value of
    /// --group; rows that did not complete are left out (and counted on stderr).
    Sweep {
        /// The results.csv written by `sieveflow sweep`.
        csv: PathBuf,
        /// The column along x (an axis, e.g. trapping.stiffness): numbers.
        #[arg(long)]
        x: String,
        /// The column along y (a metric, e.g. bottom_max_displacement).
        #[arg(long)]
        y: String,
        /// One line per value of this column (e.g. trapping.damping_ratio).
        #[arg(long)]
        group: Option<String>,
        /// Output .png [default: beside the table, <stem>_<y>.png].
        #[arg(short, long)]
        out: Option<PathBuf>,
        #[arg(long, default_value_t = 900)]
        width: u32,
        #[arg(long, default_value_t = 600)]
        height: u32,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .is_err()
    {
        eprintln!("error: the embedded font did not load");
        return ExitCode::from(1);
    }
    let result = match cli.command {
        Command::Snapshot {
            mcap,
            times,
            out,
            width,
        } => snapshot(&mcap, &times, out.as_deref(), width),
        Command::Oscillator {
            mcap,
            particle,
            out,
            width,
            height,
        } => oscillator(&mcap, particle, out.as_deref(), (width, height)),
        Command::Filtration {
            input,
            out,
            width,
            height,
        } => filtration(&input, out.as_deref(), (width, height)),
        Command::Sweep {
            csv,
            x,
            y,
            group,
            out,
            width,
            height,
        } => sweep(
            &csv,
            &x,
            &y,
            group.as_deref(),
            out.as_deref(),
            (width, height),
        ),
    };
    match result {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// The picture tool reads the liquid fraction with the rest of the recordings.
fn read_recordings(paths: &[PathBuf]) -> Result<Recording> {
    recording::read_recordings(paths, &[grid::LIQUID.topic])
}

fn nearest<T>(items: &[(u64, T)], t_ns: u64) -> Option<&(u64, T)> {
    items.iter().min_by_key(|(t, _)| t.abs_diff(t_ns))
}

fn default_out(mcap: &Path, suffix: &str) -> PathBuf {
    let stem = mcap
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".into());
    mcap.with_file_name(format!("{stem}_{suffix}.png"))
}

fn snapshot(
    mcap: &[PathBuf],
    times: &[f64],
    out: Option<&Path>,
    width: u32,
) -> Result<Vec<PathBuf>> {
    let rec = read_recordings(mcap)?;
    let first = rec.first_path();
    let is_file = out.is_some_and(|o| o.extension().is_some_and(|e| e == "png"));
    if is_file && times.len() > 1 {
        return Err("--out FILE.png takes one --time; give a directory for several".into());
    }
    let scale = DiameterScale::of(&rec.metrics);
    let mut written = Vec::new();
    for &t in times {
        if !t.is_finite() || t < 0.0 {
            return Err(format!("--time {t}: must be a time >= 0 [s]"));
        }
        let (t_ns, m) = nearest(&rec.metrics, sieveflow::record::sim_nanos(t)).unwrap();
        let frame_t = *t_ns as f64 * 1e-9;
        if (frame_t - t).abs() > 0.5 * rec.scene.output_interval + 1e-9 {
            eprintln!(
                "note: no frame at t = {t} s; drawing the nearest one, t = {frame_t:.6} s \
                 (the run ended at {:.6} s?)",
                rec.metrics.last().unwrap().0 as f64 * 1e-9
            );
        }
        let grid = nearest(rec.grids(grid::LIQUID.topic), *t_ns)
            .filter(|(g, _)| g == t_ns)
            .map(|(_, g)| g);
        let path = match out {
            Some(o) if is_file => o.to_path_buf(),
            Some(dir) => {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
                default_out(
                    &dir.join(first.file_name().unwrap_or_default()),
                    &time_tag(t),
                )
            }
            None => default_out(first, &time_tag(t)),
        };
        draw_snapshot(&path, &rec.scene, frame_t, m, grid, width, scale)?;
        if grid.is_none() && rec.scene.fluid.is_some() {
            eprintln!("note: no {} at t = {frame_t:.6} s", grid::LIQUID.topic);
        }
        written.push(path);
    }
    Ok(written)
}

fn time_tag(t: f64) -> String {
    format!("t{t:.3}")
}

const LIQUID_BLUE: RGBColor = RGBColor(120, 170, 225);
const SURFACE_BLUE: RGBColor = RGBColor(20, 70, 160);
const TRAPPING_GREY: RGBColor = RGBColor(150, 150, 150);
const MOVING_RED: RGBColor = RGBColor(215, 35, 35);

fn mix(a: RGBColor, b: RGBColor, s: f64) -> RGBColor {
    let s = s.clamp(0.0, 1.0);
    let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * s).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

fn disk(cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
    let n = 96;
    (0..=n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

/// Segments of the `level` contour of cell-centred values: marching squares on the cell
/// centres, padded with a ring of nodes on the walls that repeat the edge values, so the
/// contour reaches the walls.
fn contour(nx: usize, ny: usize, h: f64, v: &[f64], level: f64) -> Vec<[(f64, f64); 2]> {
    let axis = |n: usize| -> Vec<f64> {
        let mut a = vec![0.0];
        a.extend((0..n).map(|i| (i as f64 + 0.5) * h));
        a.push(n as f64 * h);
        a
    };
    let (xs, ys) = (axis(nx), axis(ny));
    let at = |i: usize, j: usize| v[(j.clamp(1, ny) - 1) * nx + (i.clamp(1, nx) - 1)];
    let mut segs = Vec::new();
    for j in 0..ys.len() - 1 {
        for i in 0..xs.len() - 1 {
            // Corners counter-clockwise: (i,j) (i+1,j) (i+1,j+1) (i,j+1).
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let val = c.map(|(a, b)| at(a, b));
            let mut pts = Vec::with_capacity(4);
            for e in 0..4 {
                let (a, b) = (e, (e + 1) % 4);
                let (va, vb) = (val[a], val[b]);
                if (va >= level) != (vb >= level) {
                    let s = (level - va) / (vb - va);
                    let (pa, pb) = ((xs[c[a].0], ys[c[a].1]), (xs[c[b].0], ys[c[b].1]));
                    pts.push((pa.0 + s * (pb.0 - pa.0), pa.1 + s * (pb.1 - pa.1)));
                }
            }
            match pts.len() {
                2 => segs.push([pts[0], pts[1]]),
                4 => {
                    segs.push([pts[0], pts[1]]);
                    segs.push([pts[2], pts[3]]);
                }
                _ => {}
            }
        }
    }
    segs
}

fn draw_err<E: std::fmt::Debug>(path: &Path) -> impl Fn(E) -> String + '_ {
    move |e| format!("cannot draw {}: {e:?}", path.display())
}

fn draw_snapshot(
    path: &Path,
    scene: &Scene,
    t: f64,
    m: &Metrics,
    liquid: Option<&Grid>,
    width: u32,
    scale: Option<DiameterScale>,
) -> Result<()> {
    let [w, h] = scene.size;
    let margin = 0.03 * w.max(h);
    let (label_x, label_y, caption) = (45u32, 60u32, 40u32);
    // room on the right for the colour bar
    let right = if scale.is_some() { 95 } else { 20 };
    let plot_w = width.saturating_sub(label_y + right).max(100);
    let plot_h = ((plot_w as f64) * (h + 2.0 * margin) / (w + 2.0 * margin)).round() as u32;
    let height = plot_h + label_x + caption + 10;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    let e = draw_err(path);
    root.fill(&WHITE).map_err(&e)?;
    // centred between the margins
    let caption = format!("{}   t = {t:.3} s", scene.title);
    let font = fitted_font(&root, &caption, 17, width.saturating_sub(right + 10));
    let mut chart = ChartBuilder::on(&root)
        .caption(&caption, font)
        .margin_right(right)
        .margin_top(10)
        .x_label_area_size(label_x)
        .y_label_area_size(label_y)
        .build_cartesian_2d(-margin..w + margin, -margin..h + margin)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(&e)?;

    // Liquid: cells shaded by φ, then the free surface φ = 0.5.
    if let Some(g) = liquid {
        let name = grid::LIQUID.fields[0];
        let (nx, ny, phi) =
            grid::read_field(g, name).ok_or_else(|| format!("grid has no FLOAT32 {name}"))?;
        let cs = g.cell_size.as_ref().map_or(w / nx as f64, |c| c.x);
        chart
            .draw_series(
                phi.iter()
                    .enumerate()
                    .filter(|(_, v)| **v > 0.02)
                    .map(|(k, v)| {
                        let (i, j) = (k % nx, k / nx);
                        let (x0, y0) = (i as f64 * cs, j as f64 * cs);
                        Rectangle::new(
                            [(x0, y0), (x0 + cs, y0 + cs)],
                            mix(WHITE, LIQUID_BLUE, *v).filled(),
                        )
                    }),
            )
            .map_err(&e)?;
        chart
            .draw_series(
                contour(nx, ny, cs, &phi, 0.5)
                    .into_iter()
                    .map(|s| PathElement::new(s.to_vec(), SURFACE_BLUE.stroke_width(2))),
            )
            .map_err(&e)?;
    }

    // The box: walls black, open sides light blue, inflow spans green, a reservoir's level
    // a blue tick outside its side (as the recording's /scene).
    let sides = scene
        .fluid
        .as_ref()
        .map_or([SideCondition::Wall; 4], |f| f.boundaries);
    let open_blue = RGBColor(115, 190, 255);
    for side in Side::ALL {
        let at = |s: f64| match side {
            Side::Bottom => (s, 0.0),
            Side::Top => (s, h),
            Side::Left => (0.0, s),
            Side::Right => (w, s),
        };
        let length = if matches!(side, Side::Bottom | Side::Top) {
            w
        } else {
            h
        };
        let mut segments = vec![];
        match sides[side as usize] {
            SideCondition::Wall => segments.push((0.0, length, BLACK)),
            SideCondition::Inflow { span, .. } => {
                segments.push((0.0, span[0], BLACK));
                segments.push((span[0], span[1], RGBColor(25, 180, 50)));
                segments.push((span[1], length, BLACK));
            }
            SideCondition::Open => segments.push((0.0, length, open_blue)),
            SideCondition::Reservoir { level } => {
                segments.push((0.0, length, open_blue));
                let (inside, outside) = if side == Side::Left {
                    (0.0, -0.03 * w)
                } else {
                    (w, 1.03 * w)
                };
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(inside, level), (outside, level)],
                        RGBColor(25, 75, 230).stroke_width(3),
                    )))
                    .map_err(&e)?;
            }
        }
        chart
            .draw_series(
                segments
                    .into_iter()
                    .filter(|(a, b, _)| b > a)
                    .map(|(a, b, c)| PathElement::new(vec![at(a), at(b)], c.stroke_width(3))),
            )
            .map_err(&e)?;
    }

    // Springs under the disks, then the disks, then the anchors on top. Every particle of
    // /metrics is drawn (fed ones are not in the case file); springs and anchors only for the
    // case file's trapping particles.
    let spec_of = |p: &decoded::ParticleMetrics| scene.particles.get(p.id as usize);
    let anchor_of = |p: &decoded::ParticleMetrics| {
        spec_of(p)
            .filter(|s| s.kind == Kind::Trapping && p.kind == "trapping")
            .and_then(|s| s.anchor())
    };
    for p in &m.particles {
        if let Some([ax, ay]) = anchor_of(p) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(ax, ay), (p.x, p.y)],
                    BLACK.stroke_width(2),
                )))
                .map_err(&e)?;
        }
    }
    for p in &m.particles {
        let (fill, r) = particle_look(p, spec_of(p), scale);
        let outline = disk(p.x, p.y, r);
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                fill.filled(),
            )))
            .map_err(&e)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline,
                BLACK.stroke_width(1),
            )))
            .map_err(&e)?;
    }
    for spec in &scene.particles {
        if let Some([ax, ay]) = spec.anchor() {
            let r = (0.08 * spec.diameter).max(0.004 * w.max(h));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    disk(ax, ay, r),
                    BLACK.filled(),
                )))
                .map_err(&e)?;
        }
    }
    if let Some(scale) = scale {
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        draw_colour_bar(&root, scale, (xs.end + 18, ys.start + 10), ys.len() as i32).map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// The moving particles' colours: their diameter on a viridis ramp over the range of moving
/// diameters in the whole recording (so every snapshot of a run uses the same scale).
#[derive(Clone, Copy, Debug)]
struct DiameterScale {
    /// [m]
    min: f64,
    max: f64,
}

impl DiameterScale {
    /// `None` when the moving particles of the recording all have one size (or there are
    /// none): they are drawn red.
    fn of(metrics: &[(u64, Metrics)]) -> Option<Self> {
        let (min, max) = metrics
            .iter()
            .flat_map(|(_, m)| &m.particles)
            .filter(|p| p.kind == "moving" && p.diameter > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.diameter), b.max(p.diameter))
            });
        (max > min * (1.0 + 1e-9)).then_some(Self { min, max })
    }

    fn colour(&self, d: f64) -> RGBColor {
        let s = ((d - self.min) / (self.max - self.min)).clamp(0.0, 1.0);
        ViridisRGB::get_color_normalized(s, 0.0, 1.0)
    }
}

/// A particle's fill and radius [m]: the diameter /metrics recorded (the case file's for a
/// recording without one), trapping grey, moving red or coloured by diameter.
fn particle_look(
    p: &decoded::ParticleMetrics,
    spec: Option<&Particle>,
    scale: Option<DiameterScale>,
) -> (RGBColor, f64) {
    let d = if p.diameter > 0.0 {
        p.diameter
    } else {
        spec.map_or(0.0, |s| s.diameter)
    };
    let fill = match (p.kind.as_str(), scale) {
        ("trapping", _) => TRAPPING_GREY,
        (_, Some(scale)) => scale.colour(d),
        _ => MOVING_RED,
    };
    (fill, 0.5 * d)
}

/// A vertical colour bar with its top-left corner at `at` [pixels], at most `room` pixels
/// tall: the diameter scale in mm, labelled at both ends and in the middle.
fn draw_colour_bar(root: &Area, scale: DiameterScale, at: (i32, i32), room: i32) -> DrawResult {
    let (x0, y0) = (at.0, at.1 + 22);
    let (bw, bh) = (14, (room - 40).clamp(40, 180));
    let font = ("sans-serif", 13).into_font();
    root.draw(&Text::new("d [mm]", (x0 - 4, at.1), font.clone()))?;
    for k in 0..bh {
        // top: the largest diameter
        let s = 1.0 - k as f64 / (bh - 1) as f64;
        let c = scale.colour(scale.min + s * (scale.max - scale.min));
        root.draw(&Rectangle::new(
            [(x0, y0 + k), (x0 + bw, y0 + k + 1)],
            c.filled(),
        ))?;
    }
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        BLACK.stroke_width(1),
    ))?;
    for s in [0.0, 0.5, 1.0] {
        let y = y0 + ((1.0 - s) * (bh - 1) as f64).round() as i32;
        let d_mm = 1e3 * (scale.min + s * (scale.max - scale.min));
        root.draw(&PathElement::new(
            vec![(x0 + bw, y), (x0 + bw + 4, y)],
            BLACK,
        ))?;
        root.draw(&Text::new(
            format!("{d_mm:.1}"),
            (x0 + bw + 7, y - 6),
            font.clone(),
        ))?;
    }
    Ok(())
}

/// An axis label: [`sig4`] without trailing zeros.
fn tick(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let s = sig4(x);
    if s.contains('e') || !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// `x` with four significant digits, without an exponent in the usual range.
fn sig4(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

fn oscillator(
    mcap: &[PathBuf],
    id: usize,
    out: Option<&Path>,
    size: (u32, u32),
) -> Result<Vec<PathBuf>> {
    let rec = read_recordings(mcap)?;
    let spec = rec
        .scene
        .particles
        .get(id)
        .ok_or_else(|| format!("the case has no particle {id}"))?;
    let (Some(spring), Some(_)) = (spec.spring(), spec.anchor()) else {
        return Err(format!("particle {id} is not a trapping particle"));
    };
    if rec.scene.fluid.is_some() || rec.scene.gravity != [0.0, 0.0] {
        eprintln!(
            "note: the analytical solution assumes no fluid and no gravity; this case has {}",
            if rec.scene.fluid.is_some() {
                "a fluid"
            } else {
                "gravity"
            }
        );
    }
    let m = spec.mass();
    let (k, c) = (spring.stiffness, spring.damping);
    let omega = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    // The displacement u: along the initial direction when r0 = 0 (the motion passes through
    // the anchor and changes sign), otherwise the stretch r − r0.
    let series: Vec<(f64, f64, f64)> = rec
        .metrics
        .iter()
        .filter_map(|(t, mm)| {
            let p = mm.particles.iter().find(|p| p.id as usize == id)?;
            Some((*t as f64 * 1e-9, p.dx?, p.dy?))
        })
        .collect();
    let Some(&(_, dx0, dy0)) = series.first() else {
        return Err(format!("no displacement of particle {id} in /metrics"));
    };
    let r_start = dx0.hypot(dy0);
    let r0 = spring.rest_length;
    let u: Vec<(f64, f64)> = if r0 == 0.0 {
        if r_start == 0.0 {
            return Err("the particle starts at its anchor: nothing oscillates".into());
        }
        let (ex, ey) = (dx0 / r_start, dy0 / r_start);
        series
            .iter()
            .map(|&(t, dx, dy)| (t, dx * ex + dy * ey))
            .collect()
    } else {
        series
            .iter()
            .map(|&(t, dx, dy)| (t, dx.hypot(dy) - r0))
            .collect()
    };
    let u0 = u[0].1;
    let t_end = u.last().unwrap().0.max(1e-9);
    let err: Vec<(f64, f64)> = u
        .iter()
        .map(|&(t, v)| (t, v - damped_oscillator_exact(u0, omega, zeta, t)))
        .collect();
    let max_err = err.iter().map(|e| e.1.abs()).fold(0.0, f64::max);

    let path = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_out(rec.first_path(), "oscillator"));
    let root = BitMapBackend::new(&path, size).into_drawing_area();
    let e = draw_err(&path);
    root.fill(&WHITE).map_err(&e)?;
    let title = format!(
        "{}\nk = {} N/m, c = {} N s/m, m = {} kg/m (per unit depth): ω = {} rad/s, ζ = {:.4}",
        rec.scene.title,
        sig4(k),
        sig4(c),
        sig4(m),
        sig4(omega),
        zeta
    );
    let (upper, lower) = root.split_vertically((size.1 as f64 * 0.68) as u32);
    let lines: Vec<&str> = title.lines().collect();
    let upper = upper.titled(lines[0], ("sans-serif", 16)).map_err(&e)?;
    upper
        .draw_text(
            lines.get(1).copied().unwrap_or(""),
            &("sans-serif", 13).into_text_style(&upper),
            (70, 0),
        )
        .map_err(&e)?;
    let upper = upper.margin(18, 0, 0, 0);
    draw_displacement(&upper, &u, u0, omega, zeta, t_end, r0 == 0.0).map_err(&e)?;
    draw_error(&lower, &err, max_err, u0, t_end).map_err(&e)?;
    root.present().map_err(&e)?;

    println!(
        "max |sieveflow - analytical| = {max_err:.3e} m = {:.3e} r(0)",
        max_err / u0.abs()
    );
    Ok(vec![path.clone()])
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type DrawResult = std::result::Result<
    (),
    DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>,
>;

fn draw_displacement(
    area: &Area,
    u: &[(f64, f64)],
    u0: f64,
    omega: f64,
    zeta: f64,
    t_end: f64,
    signed: bool,
) -> DrawResult {
    let a = u0.abs() * 1.1;
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(25)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, -a..a)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc("t [s]")
        .y_desc(if signed {
            "displacement along r(0) [m]"
        } else {
            "r − r0 [m]"
        })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    let n = 2000;
    chart
        .draw_series(LineSeries::new(
            (0..=n).map(|k| {
                let t = t_end * k as f64 / n as f64;
                (t, damped_oscillator_exact(u0, omega, zeta, t))
            }),
            BLACK.stroke_width(2),
        ))?
        .label("analytical: r0 e^(−ζωt) [cos ω_d t + ζ/√(1−ζ²) sin ω_d t]")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    let step = (u.len() / 150).max(1);
    chart
        .draw_series(
            u.iter()
                .step_by(step)
                .map(|&(t, v)| Circle::new((t, v), 3, MOVING_RED.filled())),
        )?
        .label("sieveflow")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, MOVING_RED.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

fn draw_error(area: &Area, err: &[(f64, f64)], max_err: f64, u0: f64, t_end: f64) -> DrawResult {
    let a = (max_err * 1.2).max(1e-12);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(25)
        .caption(
            format!(
                "sieveflow − analytical: max |error| = {max_err:.3e} m = {:.2e} r(0)",
                max_err / u0.abs()
            ),
            ("sans-serif", 13),
        )
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, -a..a)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc("t [s]")
        .y_desc("error [m]")
        .y_label_formatter(&|v| {
            if v.abs() < 1e-6 * a {
                "0".into()
            } else {
                format!("{v:.1e}")
            }
        })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    chart.draw_series(LineSeries::new(
        err.iter().copied(),
        MOVING_RED.stroke_width(2),
    ))?;
    Ok(())
}

/// One CSV line's cells (RFC 4180 quotes, as results.csv writes them).
fn csv_cells(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cell)),
            c => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

/// The line colours of the sweep plot, one per group.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn sweep(
    csv: &Path,
    x_key: &str,
    y_key: &str,
    group: Option<&str>,
    out: Option<&Path>,
    size: (u32, u32),
) -> Result<Vec<PathBuf>> {
    let text = std::fs::read_to_string(csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let mut lines = text.lines();
    let header = csv_cells(
        lines
            .next()
            .ok_or_else(|| format!("{}: empty", csv.display()))?,
    );
    let column = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            format!(
                "{}: no column `{name}`; the columns: {}",
                csv.display(),
                header.join(", ")
            )
        })
    };
    let (xi, yi) = (column(x_key)?, column(y_key)?);
    let gi = group.map(column).transpose()?;
    let si = column("status").ok();
    // group value → (x, y), in the table's order
    let mut groups: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let mut skipped = 0;
    for line in lines {
        let cells = csv_cells(line);
        let completed = si.is_none_or(|i| cells.get(i).is_some_and(|s| s == "completed"));
        let x = cells.get(xi).and_then(|c| c.parse::<f64>().ok());
        let y = cells.get(yi).and_then(|c| c.parse::<f64>().ok());
        match (completed, x, y) {
            (true, Some(x), Some(y)) if x.is_finite() && y.is_finite() => {
                let g = gi.and_then(|i| cells.get(i).cloned()).unwrap_or_default();
                groups.entry(g).or_default().push((x, y));
            }
            _ => skipped += 1,
        }
    }
    if skipped > 0 {
        eprintln!(
            "note: {skipped} rows left out (not completed, or {x_key} / {y_key} not a number)"
        );
    }
    if groups.is_empty() {
        return Err(format!(
            "{}: no completed row with numbers in {x_key} and {y_key}",
            csv.display()
        ));
    }
    for points in groups.values_mut() {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let all = || groups.values().flatten();
    let (x0, x1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let (y0, y1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.1), b.max(p.1))
    });
    let pad = |a: f64, b: f64| {
        let d = if b > a {
            0.08 * (b - a)
        } else {
            0.1 * a.abs().max(1e-12)
        };
        (a - d, b + d)
    };
    let (x0, x1) = pad(x0, x1);
    // from 0 when every value is positive (displacements, energies, speeds)
    let (y0, y1) = match pad(y0.min(0.0), y1) {
        (_, y1) if y0 >= 0.0 => (0.0, y1),
        r => r,
    };
    let stem = csv
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "results".into());
    let path = out.map(Path::to_path_buf).unwrap_or_else(|| {
        csv.with_file_name(format!("{stem}_{}.png", y_key.replace(['/', '.'], "_")))
    });
    let root = BitMapBackend::new(&path, size).into_drawing_area();
    let e = draw_err(&path);
    root.fill(&WHITE).map_err(&e)?;
    let mut chart = ChartBuilder::on(&root)
        .margin(15)
        .margin_right(30)
        .caption(format!("{y_key} against {x_key}"), ("sans-serif", 16))
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc(x_key)
        .y_desc(y_key)
        .x_label_formatter(&|v| if *v == 0.0 { "0".into() } else { sig4(*v) })
        .y_label_formatter(&|v| if *v == 0.0 { "0".into() } else { sig4(*v) })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(&e)?;
    for (n, (g, points)) in groups.iter().enumerate() {
        let colour = PALETTE[n % PALETTE.len()];
        let label = match group {
            Some(k) => format!("{k} = {g}"),
            None => y_key.to_string(),
        };
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(&e)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(&e)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(vec![path.clone()])
}

/// One size bin of the grade efficiency at the end of the run.
#[derive(Clone, Copy, Debug)]
struct SizeBin {
    /// [m]
    d_min: f64,
    d_max: f64,
    reached: u64,
    efficiency: Option<f64>,
}

/// The filter at one frame.
#[derive(Clone, Copy, Debug)]
struct FilterPoint {
    t: f64,
    fed: f64,
    in_box: f64,
    captured: f64,
    passed: f64,
    liquid_flux: Option<f64>,
    pressure_drop: Option<f64>,
}

/// What the filtration panels draw, from a summary or a recording.
struct FilterRun {
    /// The summary, or the earliest recording: the output's name is derived from it.
    source: PathBuf,
    title: String,
    /// At the end of the run; the summary only.
    grade: Option<Vec<SizeBin>>,
    /// At the end of the run [m].
    d50: Option<f64>,
    /// When d50 lies beyond the sizes that reached the filter: "below" or "above", and the
    /// size [m] (the summary's `d50_bound`).
    d50_bound: Option<(String, f64)>,
    capture_efficiency: Option<f64>,
    frames: Vec<FilterPoint>,
}

fn filter_from_summary(path: &Path) -> Result<FilterRun> {
    use serde_json::Value;
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a summary (JSON): {e}", path.display()))?;
    let f = v
        .get("filtration")
        .filter(|f| f.is_object())
        .ok_or_else(|| {
            format!(
                "{}: no `filtration` block in the summary (the run had no [[feeds]] and no \
             [filter]), so there is no filter to draw",
                path.display()
            )
        })?;
    let num = |o: &Value, k: &str| o.get(k).and_then(Value::as_f64);
    let mut grade = Vec::new();
    for (k, b) in f
        .get("grade_efficiency")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .enumerate()
    {
        let (Some(d_min), Some(d_max)) = (num(b, "d_min"), num(b, "d_max")) else {
            return Err(format!(
                "{}: filtration.grade_efficiency[{k}] has no d_min / d_max",
                path.display()
            ));
        };
        grade.push(SizeBin {
            d_min,
            d_max,
            reached: b.get("reached").and_then(Value::as_u64).unwrap_or(0),
            efficiency: num(b, "efficiency"),
        });
    }
    let frames = v
        .get("frames")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(|fr| {
            let g = fr.get("filtration")?;
            let count = |k: &str| num(g, k).unwrap_or(0.0);
            Some(FilterPoint {
                t: num(fr, "t")?,
                fed: count("fed"),
                in_box: count("in_box"),
                captured: count("captured"),
                passed: count("passed"),
                liquid_flux: num(g, "liquid_flux"),
                pressure_drop: num(g, "pressure_drop"),
            })
        })
        .collect();
    Ok(FilterRun {
        source: path.to_path_buf(),
        title: v
            .get("title")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string(),
        grade: Some(grade),
        d50: num(f, "d50"),
        d50_bound: f.get("d50_bound").and_then(|b| {
            Some((
                b.get("relation")?.as_str()?.to_string(),
                b.get("diameter")?.as_f64()?,
            ))
        }),
        capture_efficiency: num(f, "capture_efficiency"),
        frames,
    })
}

fn filter_from_recordings(paths: &[PathBuf]) -> Result<FilterRun> {
    let rec = read_recordings(paths)?;
    let frames: Vec<FilterPoint> = rec
        .metrics
        .iter()
        .filter_map(|(_, m)| {
            Some(FilterPoint {
                t: m.t,
                fed: m.fed? as f64,
                in_box: m.in_box.unwrap_or(0) as f64,
                captured: m.captured.unwrap_or(0) as f64,
                passed: m.passed.unwrap_or(0) as f64,
                liquid_flux: m.liquid_flux,
                pressure_drop: m.pressure_drop,
            })
        })
        .collect();
    if frames.is_empty() {
        return Err(format!(
            "{}: /metrics has no filter fields (fed, captured, passed, …): the run had no \
             [[feeds]] and no [filter]",
            rec.names()
        ));
    }
    let last = rec.metrics.iter().rev().find(|(_, m)| m.fed.is_some());
    Ok(FilterRun {
        source: rec.first_path().to_path_buf(),
        title: rec.scene.title.clone(),
        grade: None,
        d50: last.and_then(|(_, m)| m.d50),
        d50_bound: None,
        capture_efficiency: last.and_then(|(_, m)| m.capture_efficiency),
        frames,
    })
}

fn filtration(inputs: &[PathBuf], out: Option<&Path>, size: (u32, u32)) -> Result<Vec<PathBuf>> {
    let is_mcap = |p: &PathBuf| {
        p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    };
    let run = match inputs {
        [summary] if !is_mcap(summary) => filter_from_summary(summary)?,
        _ => {
            // a resumed run's summary already holds every frame: one summary is the whole run
            if let Some(other) = inputs.iter().find(|p| !is_mcap(p)) {
                return Err(format!(
                    "{}: give either one summary (.json) or recordings (.mcap), not several \
                     files with a summary among them",
                    other.display()
                ));
            }
            filter_from_recordings(inputs)?
        }
    };
    if run.frames.is_empty() {
        eprintln!(
            "note: {}: no frame has a filtration block; only the end is drawn",
            run.source.display()
        );
    }
    let path = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_out(&run.source, "filtration"));
    let root = BitMapBackend::new(&path, size).into_drawing_area();
    let e = draw_err(&path);
    root.fill(&WHITE).map_err(&e)?;
    let title = if run.title.is_empty() {
        "the filter".to_string()
    } else {
        run.title.clone()
    };
    let font = fitted_font(&root, &title, 17, size.0.saturating_sub(20));
    let root = root.titled(&title, font).map_err(&e)?;
    let panels = root.split_evenly((2, 2));
    let t_end = run.frames.last().map_or(0.0, |f| f.t);
    draw_grade(&panels[0], &run, t_end).map_err(&e)?;
    draw_counts(&panels[1], &run.frames, t_end).map_err(&e)?;
    let series = |get: fn(&FilterPoint) -> Option<f64>| -> Vec<(f64, f64)> {
        run.frames
            .iter()
            .filter_map(|f| Some((f.t, get(f)?)))
            .filter(|p| p.1.is_finite())
            .collect()
    };
    draw_over_time(
        &panels[2],
        "(c) liquid flux through the filter plane",
        "q [m² s⁻¹ per unit depth]",
        &series(|f| f.liquid_flux),
        t_end,
        PALETTE[0],
    )
    .map_err(&e)?;
    draw_over_time(
        &panels[3],
        "(d) pressure drop across the filter",
        "Δp [Pa]",
        &series(|f| f.pressure_drop),
        t_end,
        PALETTE[1],
    )
    .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(vec![path.clone()])
}

/// The font of `text` at `size` points, smaller when it would be wider than `width` pixels.
fn fitted_font(area: &Area, text: &str, size: u32, width: u32) -> FontDesc<'static> {
    let mut pt = size;
    while pt > 9 {
        let style = ("sans-serif", pt).into_text_style(area);
        match area.estimate_text_size(text, &style) {
            Ok((w, _)) if w > width => pt -= 1,
            _ => break,
        }
    }
    ("sans-serif", pt).into_font()
}

/// Lines of text in the middle of a panel, under its caption.
fn draw_note(area: &Area, caption: &str, lines: &[String]) -> DrawResult {
    let area = area.titled(caption, ("sans-serif", 15))?;
    let (w, h) = area.dim_in_pixel();
    let style = ("sans-serif", 14)
        .into_font()
        .color(&RGBColor(90, 90, 90))
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ));
    for (k, line) in lines.iter().enumerate() {
        let y = h as i32 / 2 + 20 * k as i32 - 10 * lines.len() as i32;
        area.draw(&Text::new(line.as_str(), (w as i32 / 2, y), style.clone()))?;
    }
    Ok(())
}

const BAR_GREY: RGBColor = RGBColor(200, 200, 200);
/// The efficiency axis reaches above 1 to leave the legend a band clear of the curve; the
/// bars (secondary axis) stay in the lower half.
const EFFICIENCY_TOP: f64 = 1.45;

fn draw_grade(area: &Area, run: &FilterRun, t_end: f64) -> DrawResult {
    let caption = format!("(a) grade efficiency at the end (t = {} s)", tick(t_end));
    let ends = |label: &str| {
        let mut lines = vec![label.to_string()];
        if let Some(c) = run.capture_efficiency {
            lines.push(format!("capture efficiency at the end: {c:.3}"));
        }
        if let Some(d) = run.d50 {
            lines.push(format!("d50 at the end: {:.2} mm", 1e3 * d));
        } else if let Some((relation, d)) = &run.d50_bound {
            let held = if relation == "below" { "more" } else { "less" };
            lines.push(format!(
                "d50 at the end: {relation} {:.2} mm (every size that reached the filter held {held} than half the time)",
                1e3 * d
            ));
        }
        lines
    };
    let bins = match &run.grade {
        None => {
            return draw_note(
                area,
                &caption,
                &ends("the grade efficiency is in the run's summary (--summary FILE) only"),
            )
        }
        Some(b) if b.is_empty() => return draw_note(area, &caption, &ends("no size bins")),
        Some(b) => b,
    };
    let mm = |d: f64| 1e3 * d;
    let (x0, x1) = (mm(bins[0].d_min), mm(bins[bins.len() - 1].d_max));
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 0.5, x0 + 0.5)
    };
    let most = bins.iter().map(|b| b.reached).max().unwrap_or(0).max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(15)
        .caption(caption, ("sans-serif", 15))
        .x_label_area_size(38)
        .y_label_area_size(55)
        .right_y_label_area_size(50)
        .build_cartesian_2d(x0..x1, 0.0..EFFICIENCY_TOP)?
        .set_secondary_coord(x0..x1, 0.0..most * 2.1);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc("particle diameter, bin centre [mm]")
        .y_desc("captured / reached")
        .y_label_formatter(&|v| {
            if *v <= 1.0 + 1e-9 {
                tick(*v)
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("reached the filter [particles]")
        .y_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 && *v <= most {
                format!("{v:.0}")
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    let reached: Vec<&SizeBin> = bins.iter().filter(|b| b.reached > 0).collect();
    chart
        .draw_secondary_series(reached.iter().map(|b| {
            let gap = 0.06 * (b.d_max - b.d_min);
            Rectangle::new(
                [
                    (mm(b.d_min + gap), 0.0),
                    (mm(b.d_max - gap), b.reached as f64),
                ],
                BAR_GREY.filled(),
            )
        }))?
        .label("reached (right axis)")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BAR_GREY.filled()));
    chart.draw_secondary_series(reached.iter().map(|b| {
        EmptyElement::at((mm(0.5 * (b.d_min + b.d_max)), b.reached as f64))
            + Text::new(
                b.reached.to_string(),
                (-4, -16),
                ("sans-serif", 12).into_font(),
            )
    }))?;
    let points: Vec<(f64, f64)> = reached
        .iter()
        .filter_map(|b| Some((mm(0.5 * (b.d_min + b.d_max)), b.efficiency?)))
        .collect();
    let colour = PALETTE[0];
    chart
        .draw_series(LineSeries::new(
            points.iter().copied(),
            colour.stroke_width(2),
        ))?
        .label("grade efficiency")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    if let Some(d50) = run.d50.map(mm).filter(|d| (x0..=x1).contains(d)) {
        let red = PALETTE[1];
        chart
            .draw_series(DashedLineSeries::new(
                [(d50, 0.0), (d50, 1.0)],
                8,
                5,
                red.stroke_width(2),
            ))?
            .label(format!("d50 = {d50:.2} mm"))
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (8, 0)], red.stroke_width(2))
                    + PathElement::new(vec![(12, 0), (20, 0)], red.stroke_width(2))
            });
    }
    if points.is_empty() {
        let style = ("sans-serif", 14)
            .into_font()
            .color(&RGBColor(90, 90, 90))
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ));
        chart.plotting_area().draw(&Text::new(
            "no particle reached the filter",
            (0.5 * (x0 + x1), 0.5),
            style,
        ))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

fn draw_counts(area: &Area, frames: &[FilterPoint], t_end: f64) -> DrawResult {
    let top = frames
        .iter()
        .map(|f| f.fed.max(f.in_box).max(f.captured).max(f.passed))
        .fold(1.0, f64::max);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(25)
        .caption("(b) moving particles", ("sans-serif", 15))
        .x_label_area_size(38)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t_end.max(1e-9), 0.0..top * 1.08)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc("t [s]")
        .y_desc("particles")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    // in the box dashed: it lies on fed until particles leave through an open side
    type Curve = (&'static str, fn(&FilterPoint) -> f64, RGBColor, bool);
    let curves: [Curve; 4] = [
        ("fed", |f| f.fed, PALETTE[0], false),
        ("in the box", |f| f.in_box, PALETTE[4], true),
        ("captured", |f| f.captured, PALETTE[2], false),
        ("passed", |f| f.passed, PALETTE[1], false),
    ];
    for (label, get, colour, dashed) in curves {
        let points = frames.iter().map(move |f| (f.t, get(f)));
        let anno = if dashed {
            chart.draw_series(DashedLineSeries::new(points, 9, 6, colour.stroke_width(2)))?
        } else {
            chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?
        };
        anno.label(label).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
        });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

fn draw_over_time(
    area: &Area,
    caption: &str,
    y_desc: &str,
    points: &[(f64, f64)],
    t_end: f64,
    colour: RGBColor,
) -> DrawResult {
    if points.is_empty() {
        return draw_note(area, caption, &["not recorded".to_string()]);
    }
    let (lo, hi) = points
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let pad = if hi > lo { 0.08 * (hi - lo) } else { 1.0 };
    let lo = if lo < 0.0 { lo - pad } else { 0.0 };
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(25)
        .caption(caption, ("sans-serif", 15))
        .x_label_area_size(38)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end.max(1e-9), lo..hi + pad)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc("t [s]")
        .y_desc(y_desc)
        .y_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    chart.draw_series(LineSeries::new(
        points.iter().copied(),
        colour.stroke_width(2),
    ))?;
    Ok(())
}
