//! A disk settling in a liquid-filled channel with no-slip walls, four diameters wide, at
//! 8, 16 and 32 cells per diameter: the terminal velocity and its observed order of
//! convergence, started on the axis and slightly off it (the lateral oscillation of the
//! off-axis start); and two disks settling one behind the other (drafting, kissing and
//! tumbling), drawn with their trajectories.
//!
//!   cargo run --release -p sieveflow-tools --bin settling [-- --out docs/settling.png]
//!
//! The drag coefficient at the terminal velocity U is the buoyant weight over ½ρU²d,
//! C_D = (σ/ρ − 1) g π d / (2 U²) = (u_ref/U)², with u_ref = √(π d (σ/ρ − 1) g / 2) the
//! speed scale of Wachs (2009), whose confined settling cylinder (w = 4 d, σ/ρ = 1.5,
//! u_ref d/ν = 346.8) settles at Re = 259.5, C_D = 1.785: `--density 1500 --viscosity
//! 2.8299e-3` are its parameters in water. Its channel is 128 d tall and its disk starts
//! 1 d off the axis; in 48 d (`--height 48`) the disk leaves the axis and slows all the
//! way down, so no terminal state is reached to compare.
//!
//! The tables it prints are kept in docs/validation.md ("A disk settling in a channel").
//! Everything per unit depth; the liquid's density is 1000 kg/m³.

use clap::Parser;
use plotters::prelude::*;
use sieveflow::case;
use sieveflow::sim::Simulation;
use std::path::PathBuf;
use std::time::Instant;

/// Disk diameter [m], the channel four of them wide.
const D: f64 = 0.005;
const WIDTH: f64 = 4.0 * D;
const G: f64 = 9.81;

#[derive(Parser)]
struct Cli {
    /// Where to draw the trajectories (off-axis start and the two disks).
    #[arg(long, default_value = "docs/settling.png")]
    out: PathBuf,
    /// Cells per diameter of the runs (the finest also draws the two disks).
    #[arg(long, value_delimiter = ',', default_value = "8,16,32")]
    resolutions: Vec<usize>,
    /// Disk density [kg/m³]: 1050 gives a terminal Reynolds number of about 250 in water.
    #[arg(long, default_value_t = 1050.0)]
    density: f64,
    /// The liquid's viscosity [Pa s] (water: 1e-3).
    #[arg(long, default_value_t = 1.0e-3)]
    viscosity: f64,
    /// The channel's height in diameters (the terminal velocity is read in its middle third).
    #[arg(long, default_value_t = 16)]
    height: usize,
    /// Skip the two disks (and the picture).
    #[arg(long)]
    no_pair: bool,
}

impl Cli {
    /// The channel's height [m].
    fn channel_height(&self) -> f64 {
        self.height as f64 * D
    }
}

fn case_text(cli: &Cli, n: usize, disks: &[[f64; 2]], end: f64) -> String {
    let mut s = format!(
        r#"
title = "settling disk, {n} cells per diameter"
[domain]
size = [{WIDTH}, {height}]
gravity = [0.0, -{G}]
[time]
end = {end}
output_interval = 0.1
[fluid]
cells = [{nx}, {ny}]
walls = "no-slip"
liquid = {{ density = 1000.0, viscosity = {mu} }}
gas = {{ density = 1.0 }}
[[fluid.liquid_boxes]]
min = [0.0, 0.0]
max = [{WIDTH}, {height}]
[moving]
diameter = {D}
density = {sigma}
"#,
        nx = 4 * n,
        ny = cli.height * n,
        height = cli.channel_height(),
        mu = cli.viscosity,
        sigma = cli.density,
    );
    for c in disks {
        s += &format!(
            "[[particles]]\nkind = \"moving\"\ncenter = [{}, {}]\n",
            c[0], c[1]
        );
    }
    s
}

/// One disk's (t, x, y, vy) every 0.01 s.
type Path = Vec<(f64, f64, f64, f64)>;

/// Every disk's path.
#[derive(Default)]
struct Track(Vec<Path>);

/// Runs until every disk is within 1.5 d of the floor (or `cap` seconds).
fn run(cli: &Cli, n: usize, disks: &[[f64; 2]], cap: f64) -> (Track, f64, u64) {
    let loaded = case::load_str("settling.toml", &case_text(cli, n, disks, cap), &[])
        .unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Simulation::new(loaded.scene);
    let mut track = Track(vec![Vec::new(); disks.len()]);
    let started = Instant::now();
    let mut next = 0.0;
    while sim.t < cap {
        if let Err(e) = sim.step() {
            panic!("{n} cells per diameter: {e:?}");
        }
        let bodies = sim.bodies.as_ref().unwrap();
        if sim.t >= next {
            for (k, t) in track.0.iter_mut().enumerate() {
                let s = bodies.state(k);
                t.push((sim.t, s.x, s.y, s.vy));
            }
            next += 0.01;
        }
        if (0..disks.len()).all(|k| bodies.state(k).y < 1.5 * D) {
            break;
        }
    }
    (track, started.elapsed().as_secs_f64(), sim.steps)
}

/// The samples of `track` while the disk crosses the middle third of a channel `height` tall.
fn middle_third(track: &Path, height: f64) -> impl Iterator<Item = &(f64, f64, f64, f64)> {
    track
        .iter()
        .filter(move |p| p.2 < height * 2.0 / 3.0 && p.2 > height / 3.0)
}

/// The terminal velocity: the mean settling speed while the disk crosses the middle
/// third of the channel (released 2 D below the top, it is at its plateau there).
fn terminal_velocity(track: &Path, height: f64) -> f64 {
    let window: Vec<f64> = middle_third(track, height).map(|p| -p.3).collect();
    window.iter().sum::<f64>() / window.len().max(1) as f64
}

/// Largest lateral excursion from the axis, and the period of the lateral oscillation
/// (twice the mean time between crossings of its own mean), in the middle third.
fn lateral(track: &Path, height: f64) -> (f64, Option<f64>) {
    let mid: Vec<_> = middle_third(track, height).collect();
    let amplitude = mid
        .iter()
        .map(|p| (p.1 - WIDTH / 2.0).abs())
        .fold(0.0, f64::max);
    let mean = mid.iter().map(|p| p.1).sum::<f64>() / mid.len().max(1) as f64;
    let crossings: Vec<f64> = mid
        .windows(2)
        .filter(|w| (w[0].1 - mean) * (w[1].1 - mean) < 0.0)
        .map(|w| w[1].0)
        .collect();
    let period = (crossings.len() >= 2).then(|| {
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
    });
    (amplitude, period)
}

fn main() {
    let cli = Cli::parse();
    let nu = cli.viscosity / 1000.0;
    let end = 20.0; // a cap: the runs stop when the disks reach the floor
    let height = cli.channel_height();
    let top = height - 2.0 * D;
    let off = WIDTH / 2.0 + 0.1 * D;
    let buoyant = cli.density / 1000.0 - 1.0;
    let u_ref = (std::f64::consts::PI * D * buoyant * G / 2.0).sqrt();
    println!("A disk (d = {D} m, σ = {} kg/m³) settling in liquid (ρ = 1000 kg/m³, μ = {} Pa s) between no-slip walls {WIDTH} m apart, {} d tall; u_ref = {u_ref:.5} m/s, u_ref d/ν = {:.1}", cli.density, cli.viscosity, cli.height, u_ref * D / nu);
    println!();
    println!("| cells per diameter | grid | steps | wall [s] | terminal velocity, on the axis [m/s] | Re = U d/ν | C_D = (u_ref/U)² | off the axis (x₀ = axis + 0.1 d): terminal velocity [m/s] | largest lateral excursion [d] | period [s] |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut terminal = Vec::new();
    let mut finest_off = None;
    for &n in &cli.resolutions {
        let (on, wall_on, steps) = run(&cli, n, &[[WIDTH / 2.0, top]], end);
        let (offt, wall_off, _) = run(&cli, n, &[[off, top]], end);
        let u = terminal_velocity(&on.0[0], height);
        let u_off = terminal_velocity(&offt.0[0], height);
        let (amp, period) = lateral(&offt.0[0], height);
        println!(
            "| {n} | {}×{} | {steps} | {:.1} | {u:.5} | {:.1} | {:.3} | {u_off:.5} | {:.3} | {} |",
            4 * n,
            cli.height * n,
            wall_on + wall_off,
            u * D / nu,
            (u_ref / u).powi(2),
            amp / D,
            period.map_or("–".into(), |p| format!("{p:.3}"))
        );
        terminal.push((n, u));
        finest_off = Some(offt);
    }
    if terminal.len() == 3 {
        let (a, b, c) = (terminal[0].1, terminal[1].1, terminal[2].1);
        let order = ((a - b) / (b - c)).abs().log2();
        let extrapolated = c + (c - b) / (2f64.powf(order) - 1.0);
        println!();
        println!(
            "observed order of the terminal velocity: {order:.2}; Richardson extrapolation {extrapolated:.5} m/s; finest grid off it by {:.2} %",
            100.0 * (c - extrapolated).abs() / extrapolated
        );
    }
    if cli.no_pair {
        return;
    }
    // Two disks one behind the other at the finest grid: drafting, kissing, tumbling.
    let n = *cli.resolutions.last().unwrap();
    let pair = [[WIDTH / 2.0 - 0.01 * D, top], [WIDTH / 2.0, top - 2.0 * D]];
    let (two, wall, _) = run(&cli, n, &pair, end);
    let closest = two.0[0]
        .iter()
        .zip(&two.0[1])
        .map(|(a, b)| (((a.1 - b.1).powi(2) + (a.2 - b.2).powi(2)).sqrt() - D, a.0))
        .fold((f64::INFINITY, 0.0), |m, x| if x.0 < m.0 { x } else { m });
    println!();
    println!(
        "two disks at {n} cells per diameter ({wall:.1} s): closest gap {:.3} d at t = {:.2} s",
        closest.0 / D,
        closest.1
    );
    let off = finest_off.map(|t| t.0).unwrap_or_default();
    draw(&cli.out, &off, n, &two.0, height).expect("drawing");
    println!("drew {}", cli.out.display());
}

fn draw(
    path: &std::path::Path,
    off: &[Path],
    n: usize,
    two: &[Path],
    height: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "the embedded font did not load")?;
    let root = BitMapBackend::new(path, (700, 1200)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(350);
    let panels: [(&str, &[Path]); 2] = [
        ("one disk, 0.1 d off the axis", off),
        ("two disks (kissing, tumbling)", two),
    ];
    for (area, (title, tracks)) in [left, right].iter().zip(panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{title}, {n} cells/d"), ("sans-serif", 14))
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..WIDTH / D, 0.0..height / D)?;
        chart
            .configure_mesh()
            .x_desc("x / d")
            .y_desc("y / d")
            .draw()?;
        for (k, track) in tracks.iter().enumerate() {
            let colour = if k == 0 { RED } else { BLUE };
            chart.draw_series(LineSeries::new(
                track.iter().map(|p| (p.1 / D, p.2 / D)),
                colour.stroke_width(2),
            ))?;
            // the disk every 0.25 s, to scale
            let every = track.iter().step_by(25).map(|p| (p.1 / D, p.2 / D));
            for c in every {
                let outline: Vec<(f64, f64)> = (0..=32)
                    .map(|a| {
                        let t = a as f64 / 32.0 * std::f64::consts::TAU;
                        (c.0 + 0.5 * t.cos(), c.1 + 0.5 * t.sin())
                    })
                    .collect();
                chart.draw_series(std::iter::once(PathElement::new(outline, colour.mix(0.5))))?;
            }
        }
    }
    root.present()?;
    Ok(())
}
