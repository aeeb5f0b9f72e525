//! No allocation inside the time step after the first: a counting global
//! allocator, the scenes run a few steps to warm up, then the allocations of N further
//! `Simulation::step` calls are counted. Allocations are counted per thread, on the test's
//! own thread only (the harness and the other tests running beside it are left out), and
//! on several threads on the workers of the run's thread pool too (src/par.rs: rayon's own
//! bookkeeping included).
//!
//! `SIEVEFLOW_ALLOC_TRACE=1 cargo test --release --test alloc -- --nocapture --ignored`
//! prints a backtrace (sieveflow and rapier frames) of the first allocations of each scene.

mod common;

use sieveflow::sim::Simulation;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

struct Counting;

static TRACE: AtomicBool = AtomicBool::new(false);
static TRACES: Mutex<Vec<(usize, String)>> = Mutex::new(Vec::new());
const MAX_TRACES: usize = 6;

thread_local! {
    /// Counting on this thread.
    static ON: Cell<bool> = const { Cell::new(false) };
    /// Inside the allocator's own bookkeeping (a backtrace allocates): not counted.
    static INSIDE: Cell<bool> = const { Cell::new(false) };
    /// Allocations and bytes counted on this thread.
    static COUNT: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
    /// A worker of a pool built by [`count_on`]: counted while `WORKERS_ON`.
    static WORKER: Cell<bool> = const { Cell::new(false) };
}

/// Counting on the pool workers of [`count_on`], into the two totals below.
static WORKERS_ON: AtomicBool = AtomicBool::new(false);
static WORKER_COUNT: AtomicU64 = AtomicU64::new(0);
static WORKER_BYTES: AtomicU64 = AtomicU64::new(0);
/// One counting at a time (the worker totals are shared).
static COUNTING: Mutex<()> = Mutex::new(());

fn note(size: usize) {
    if WORKERS_ON.load(Ordering::Relaxed) && WORKER.try_with(Cell::get).unwrap_or(false) {
        WORKER_COUNT.fetch_add(1, Ordering::Relaxed);
        WORKER_BYTES.fetch_add(size as u64, Ordering::Relaxed);
        return;
    }
    let on = ON.try_with(Cell::get).unwrap_or(false);
    let inside = INSIDE.try_with(Cell::get).unwrap_or(true);
    if !on || inside {
        return;
    }
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    let _ = BYTES.try_with(|c| c.set(c.get() + size as u64));
    if TRACE.load(Ordering::Relaxed) {
        INSIDE.with(|c| c.set(true));
        if let Ok(mut t) = TRACES.lock() {
            if t.len() < MAX_TRACES {
                let bt = std::backtrace::Backtrace::force_capture().to_string();
                t.push((size, ours(&bt)));
            }
        }
        INSIDE.with(|c| c.set(false));
    }
}

/// The frames of a backtrace that are sieveflow's or rapier's (with their source lines).
fn ours(bt: &str) -> String {
    let lines: Vec<&str> = bt.lines().collect();
    let mut out = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let is_frame = t
            .split(':')
            .next()
            .is_some_and(|n| n.parse::<usize>().is_ok());
        if is_frame
            && (t.contains("sieveflow::") || t.contains("rapier") || t.contains("parry"))
            && !t.contains("alloc::note")
        {
            out.push(t.to_string());
            if let Some(at) = lines
                .get(k + 1)
                .filter(|n| n.trim_start().starts_with("at "))
            {
                out.push(format!("    {}", at.trim_start()));
            }
        }
    }
    out.truncate(12);
    out.join("\n")
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// (allocations, bytes) during `n` steps after `warm` steps of warm-up.
fn count(name: &str, sets: &[&str], warm: usize, n: usize) -> (u64, u64) {
    let _one = COUNTING.lock().unwrap_or_else(|e| e.into_inner());
    let loaded = common::load(name, sets);
    let mut sim = Simulation::new(loaded.scene.clone());
    for _ in 0..warm {
        sim.step().expect("warm-up step");
    }
    TRACES.lock().unwrap().clear();
    TRACE.store(
        std::env::var("SIEVEFLOW_ALLOC_TRACE").is_ok(),
        Ordering::Relaxed,
    );
    COUNT.with(|c| c.set(0));
    BYTES.with(|c| c.set(0));
    ON.with(|c| c.set(true));
    for _ in 0..n {
        sim.step().expect("step");
    }
    ON.with(|c| c.set(false));
    let (c, b) = (COUNT.with(Cell::get), BYTES.with(Cell::get));
    eprintln!(
        "{name} {sets:?}: {c} allocations ({b} bytes) in {n} steps after {warm}: {:.1} per step",
        c as f64 / n as f64
    );
    for (size, t) in TRACES.lock().unwrap().iter() {
        eprintln!("  {size} bytes at\n{t}\n");
    }
    (c, b)
}

/// (allocations, bytes) on every thread of a pool of `threads` during `n` steps after `warm`
/// steps of warm-up, stepping inside the pool as a run does (src/run.rs).
fn count_on(threads: usize, name: &str, sets: &[&str], warm: usize, n: usize) -> (u64, u64) {
    let _one = COUNTING.lock().unwrap_or_else(|e| e.into_inner());
    let loaded = common::load(name, sets);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| WORKER.with(|w| w.set(true)))
        .build()
        .unwrap();
    let (c, b) = pool.install(|| {
        let mut sim = Simulation::new(loaded.scene.clone());
        for _ in 0..warm {
            sim.step().expect("warm-up step");
        }
        WORKER_COUNT.store(0, Ordering::Relaxed);
        WORKER_BYTES.store(0, Ordering::Relaxed);
        WORKERS_ON.store(true, Ordering::Relaxed);
        for _ in 0..n {
            sim.step().expect("step");
        }
        WORKERS_ON.store(false, Ordering::Relaxed);
        (
            WORKER_COUNT.load(Ordering::Relaxed),
            WORKER_BYTES.load(Ordering::Relaxed),
        )
    });
    eprintln!(
        "{name} {sets:?} on {threads} threads: {c} allocations ({b} bytes) in {n} steps after {warm}"
    );
    (c, b)
}

/// Scenes whose steps allocate nothing after the first: the fluid (inviscid and viscous),
/// the coupling, the DEM, the Eq. 7 spring.
const NONE: &[(&str, &[&str])] = &[
    ("oscillator_c1", &["contact.model=\"dem\""]),
    ("dambreak", &["fluid.cells=[32,32]"]),
    (
        "dambreak",
        &["fluid.cells=[32,32]", "fluid.liquid.viscosity=1e-3"],
    ),
    ("fig2", &["fluid.cells=[32,32]", "contact.model=\"dem\""]),
    ("fig3", &["fluid.cells=[32,32]", "contact.model=\"dem\""]),
];

/// The same with rapier's contacts (measured: 2 allocations per step with 1 body, 3 with 8).
const RAPIER: &[(&str, &[&str])] = &[("oscillator_c1", &[]), ("fig3", &["fluid.cells=[32,32]"])];

fn assert_none(scenes: &[(&str, &[&str])]) {
    let mut failed = Vec::new();
    for (name, sets) in scenes {
        let (c, _) = count(name, sets, 5, 50);
        if c > 0 {
            failed.push(format!("{name} {sets:?}: {c} allocations in 50 steps"));
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

/// Scenes large enough that the step's loops are split over the threads (src/par.rs).
const SPLIT: &[(&str, &[&str])] = &[
    ("dambreak", &["fluid.cells=[128,128]"]),
    (
        "dambreak",
        &["fluid.cells=[128,128]", "fluid.liquid.viscosity=1e-3"],
    ),
    ("fig3", &["contact.model=\"dem\""]),
    ("flume", &["fluid.cells=[256,128]"]),
];

#[test]
fn no_allocation_inside_the_time_step_on_one_two_and_three_threads() {
    let mut failed = Vec::new();
    for threads in 1..=3 {
        for (name, sets) in SPLIT {
            let (c, b) = count_on(threads, name, sets, 5, 20);
            if c > 0 {
                failed.push(format!(
                    "{name} {sets:?} on {threads} threads: {c} allocations ({b} bytes) in 20 steps"
                ));
            }
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

/// A fed run (cases/filter_channel.toml with the DEM, 20 particles a second): every step
/// that adds or removes no particle allocates nothing; the steps that do allocate only to
/// hold the new disk (the store, the contact model and the coupling grow by one).
#[test]
fn a_fed_run_allocates_only_when_a_particle_comes_or_goes() {
    let _one = COUNTING.lock().unwrap_or_else(|e| e.into_inner());
    let loaded = common::load(
        "filter_channel",
        &["contact.model=\"dem\"", "fluid.cells=[80,30]"],
    );
    // Stepped inside a one-thread pool, as a run is (src/run.rs): a step called from
    // outside any pool pays rayon's cold-injection allocations.
    let pool = sieveflow::par::pool(1).unwrap();
    let (quiet, changing, quiet_allocs) = pool.install(|| {
        let mut sim = Simulation::new(loaded.scene.clone());
        let in_box = |sim: &Simulation| sim.bodies.as_ref().map_or(0, |b| b.len());
        while sim.t < 0.5 {
            sim.step().expect("warm-up step");
        }
        TRACE.store(
            std::env::var("SIEVEFLOW_ALLOC_TRACE").is_ok(),
            Ordering::Relaxed,
        );
        let (mut quiet, mut changing, mut quiet_allocs, mut changing_bytes) = (0, 0, 0u64, 0u64);
        let mut worst = 0u64;
        let mut first_quiet_trace = Vec::new();
        for _ in 0..600 {
            let before = in_box(&sim);
            TRACES.lock().unwrap().clear();
            COUNT.with(|c| c.set(0));
            BYTES.with(|c| c.set(0));
            ON.with(|c| c.set(true));
            sim.step().expect("step");
            ON.with(|c| c.set(false));
            let (c, b) = (COUNT.with(Cell::get), BYTES.with(Cell::get));
            if in_box(&sim) == before {
                quiet += 1;
                quiet_allocs += c;
                if c > 0 && first_quiet_trace.is_empty() {
                    first_quiet_trace = TRACES.lock().unwrap().clone();
                }
            } else {
                changing += 1;
                changing_bytes += b;
                worst = worst.max(b);
            }
        }
        eprintln!(
            "filter_channel (DEM, 80x30): {quiet} steps without a new or removed particle, \
             {quiet_allocs} allocations; {changing} steps with one, {changing_bytes} bytes \
             (at most {worst} in one)"
        );
        for (size, t) in &first_quiet_trace {
            eprintln!("  {size} bytes at\n{t}\n");
        }
        (quiet, changing, quiet_allocs)
    });
    assert!(changing > 0 && quiet > 100, "the window saw no feeding");
    assert_eq!(quiet_allocs, 0, "steps without a new particle allocated");
}

#[test]
fn the_counter_counts() {
    let _one = COUNTING.lock().unwrap_or_else(|e| e.into_inner());
    COUNT.with(|c| c.set(0));
    ON.with(|c| c.set(true));
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    ON.with(|c| c.set(false));
    assert_eq!(v.len(), 3);
    assert!(COUNT.with(Cell::get) >= 1);
    // and on a pool's workers, as count_on counts them
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .start_handler(|_| WORKER.with(|w| w.set(true)))
        .build()
        .unwrap();
    WORKER_COUNT.store(0, Ordering::Relaxed);
    WORKERS_ON.store(true, Ordering::Relaxed);
    pool.broadcast(|_| std::hint::black_box(vec![1u8; 8]).len());
    WORKERS_ON.store(false, Ordering::Relaxed);
    assert!(WORKER_COUNT.load(Ordering::Relaxed) >= 2);
}

#[test]
fn no_allocation_inside_the_time_step_with_the_fluid_and_the_dem() {
    assert_none(NONE);
}

#[test]
#[ignore = "fails: rapier2d allocates in every step, 2 per step with 1 body (oscillator_c1), 3 with 8 \
            (fig3 32²): PhysicsPipeline::step takes its modified-bodies list with mem::take, and our \
            per-step set_position (src/contact/rapier.rs, hand_free_motion_to_rapier) refills it; and the \
            staged island solver builds a Vec<PaddedCursor> each step"]
fn no_allocation_inside_the_time_step_with_rapier() {
    assert_none(RAPIER);
}
