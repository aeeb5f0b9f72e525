//! Data parallelism over grid rows on the run's thread pool (rayon), with the same result
//! bit for bit for any number of threads (docs/performance.md, "Threads"):
//!
//! * a loop is split into bands of rows whose outputs are disjoint ([`for_rows`]); each
//!   element is computed by the same arithmetic whichever band it falls in;
//! * a sum is formed per fixed chunk ([`CHUNK`] elements or a fixed number of rows, never
//!   depending on the thread count) and the chunks' partial sums are added in order, in the
//!   serial path too; a maximum needs no such care (it is exact in any order).
//!
//! With one thread (or a loop too small to pay for a fork-join) everything runs inline on
//! the caller's thread: the serial path.

use std::ops::{Index, IndexMut, Range};

/// Elements per chunk of a sum over a vector: the partial sums, and so the result, depend
/// on it, never on the number of threads.
pub const CHUNK: usize = 4096;

/// Work (cell updates) below which a loop stays serial: a fork-join costs a few µs,
/// about as much as 10⁴ cell updates of the cheapest kernels.
pub const MIN_WORK: usize = 12_000;

/// Bands per thread: a little slack against a thread that is descheduled.
const BANDS_PER_THREAD: usize = 1;

/// Threads of the pool this runs in.
pub fn threads() -> usize {
    rayon::current_num_threads()
}

/// Whether `work` cell updates are worth splitting over the pool's threads.
#[inline(always)]
pub fn worth_it(work: usize) -> bool {
    work >= MIN_WORK && threads() > 1
}

/// A band of an array's rows, indexed by the array's own indices: row `j` starts at
/// `base + j · stride`. Bands of one array made by [`Rows::split_at_row`] never overlap.
pub struct Band<'a, T> {
    data: &'a mut [T],
    /// The array index of `data[0]`.
    offset: usize,
    base: usize,
    stride: usize,
}

impl<'a, T> Band<'a, T> {
    /// The whole array, row `j` starting at `base + j · stride`.
    pub fn new(data: &'a mut [T], base: usize, stride: usize) -> Self {
        Band {
            data,
            offset: 0,
            base,
            stride,
        }
    }

    /// The elements `range` (array indices) of this band.
    #[inline]
    pub fn slice(&self, range: Range<usize>) -> &[T] {
        &self.data[range.start - self.offset..range.end - self.offset]
    }

    #[inline]
    pub fn slice_mut(&mut self, range: Range<usize>) -> &mut [T] {
        &mut self.data[range.start - self.offset..range.end - self.offset]
    }
}

impl<T> Index<usize> for Band<'_, T> {
    type Output = T;
    #[inline(always)]
    fn index(&self, i: usize) -> &T {
        &self.data[i - self.offset]
    }
}

impl<T> IndexMut<usize> for Band<'_, T> {
    #[inline(always)]
    fn index_mut(&mut self, i: usize) -> &mut T {
        &mut self.data[i - self.offset]
    }
}

/// Outputs that can be cut between two rows: a [`Band`], or a tuple of them.
pub trait Rows: Send + Sized {
    /// (rows before `row`, rows from `row` on).
    fn split_at_row(self, row: usize) -> (Self, Self);
}

impl<T: Send> Rows for Band<'_, T> {
    fn split_at_row(self, row: usize) -> (Self, Self) {
        let at = (self.base + row * self.stride).clamp(self.offset, self.offset + self.data.len());
        let (a, b) = self.data.split_at_mut(at - self.offset);
        let (base, stride) = (self.base, self.stride);
        (
            Band {
                data: a,
                offset: self.offset,
                base,
                stride,
            },
            Band {
                data: b,
                offset: at,
                base,
                stride,
            },
        )
    }
}

impl Rows for () {
    fn split_at_row(self, _: usize) -> (Self, Self) {
        ((), ())
    }
}

macro_rules! rows_tuple {
    ($($name:ident),+) => {
        impl<$($name: Rows),+> Rows for ($($name,)+) {
            #[allow(non_snake_case)]
            fn split_at_row(self, row: usize) -> (Self, Self) {
                let ($($name,)+) = self;
                $(let $name = $name.split_at_row(row);)+
                (($($name.0,)+), ($($name.1,)+))
            }
        }
    };
}
rows_tuple!(A);
rows_tuple!(A, B);
rows_tuple!(A, B, C);
rows_tuple!(A, B, C, D);
rows_tuple!(A, B, C, D, E);
rows_tuple!(A, B, C, D, E, F);

/// `f(rows, out)` over `rows`, split into one band per thread when the loop is worth it
/// (`work_per_row` × rows cell updates, [`worth_it`]); inline on this thread otherwise.
/// `out`'s bands hold the rows they are given (and the first and last band whatever lies
/// before and after).
// inline(always): the serial path's call of `f` then sits in the caller, where the loop
// keeps the caller's aliasing facts (measured: the VOF 30 % slower at 128² without it). The
// closures are `move`: what they capture by value is then known not to change under the
// loop's writes (the momentum sweeps: 20 % at 128² with captures by reference).
#[inline(always)]
pub fn for_rows<R: Rows, F>(rows: Range<usize>, work_per_row: usize, out: R, f: F)
where
    F: Fn(Range<usize>, R) + Sync,
{
    let n = rows.len();
    if n < 2 || !worth_it(n * work_per_row) {
        return f(rows, out);
    }
    let bands = (threads() * BANDS_PER_THREAD).min(n);
    split(rows, bands, out, &f);
}

fn split<R: Rows, F>(rows: Range<usize>, bands: usize, out: R, f: &F)
where
    F: Fn(Range<usize>, R) + Sync,
{
    if bands <= 1 {
        return f(rows, out);
    }
    let left = bands / 2;
    let mid = rows.start + rows.len() * left / bands;
    let (a, b) = out.split_at_row(mid);
    rayon::join(
        || split(rows.start..mid, left, a, f),
        || split(mid..rows.end, bands - left, b, f),
    );
}

/// The bands [`for_rows`] would cut `rows` into, as `(first row, end)` pairs in order, into
/// `bounds` (at least [`threads`] long); returns how many. For two-phase loops (red-black
/// Gauss–Seidel) that finish each band's edge rows after all bands are done.
pub fn bands(rows: Range<usize>, work_per_row: usize, bounds: &mut [Range<usize>]) -> usize {
    let n = rows.len();
    if n < 2 || !worth_it(n * work_per_row) {
        bounds[0] = rows;
        return 1;
    }
    let k = (threads() * BANDS_PER_THREAD).min(n).min(bounds.len());
    for (b, out) in bounds.iter_mut().enumerate().take(k) {
        *out = rows.start + n * b / k..rows.start + n * (b + 1) / k;
    }
    k
}

/// Σ_k `partial(k)` over the chunks k of `chunks`, added in order: `partials` (one entry per
/// chunk, kept by the caller) takes the chunks' sums, computed in parallel when worth it
/// (`work_per_chunk` cell updates each).
pub fn sum_chunks<F>(chunks: usize, work_per_chunk: usize, partials: &mut [f64], partial: F) -> f64
where
    F: Fn(usize) -> f64 + Sync,
{
    let partials = &mut partials[..chunks];
    for_rows(
        0..chunks,
        work_per_chunk,
        Band::new(partials, 0, 1),
        move |ks, mut out| {
            for k in ks {
                out[k] = partial(k);
            }
        },
    );
    partials.iter().sum()
}

/// max_k `part(k)` over the chunks of `chunks` (exact in any order), in parallel when worth
/// it; 0 when every part is below 0.
pub fn max_chunks<F>(chunks: usize, work_per_chunk: usize, part: F) -> f64
where
    F: Fn(usize) -> f64 + Sync,
{
    if chunks < 2 || !worth_it(chunks * work_per_chunk) {
        return (0..chunks).fold(0.0f64, |m, k| m.max(part(k)));
    }
    use rayon::prelude::*;
    (0..chunks)
        .into_par_iter()
        .with_min_len(chunks.div_ceil(threads()))
        .map(&part)
        .reduce(|| 0.0f64, f64::max)
}

/// The number of [`CHUNK`]s of a vector of `n` elements, and chunk `k`'s range.
#[inline]
pub fn chunks(n: usize) -> usize {
    n.div_ceil(CHUNK)
}

#[inline]
pub fn chunk(n: usize, k: usize) -> Range<usize> {
    k * CHUNK..((k + 1) * CHUNK).min(n)
}

/// A mutable slice shared between the threads of a red-black sweep, where each thread
/// writes only cells of one colour in its own rows and reads only cells of the other
/// colour (or its own): no element is written by one thread while another accesses it.
#[derive(Clone, Copy)]
pub struct Shared<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: `Shared` is only a pointer; the callers' colouring guarantees that no element is
// written while another thread reads or writes it (see the type's comment).
unsafe impl<T: Send> Send for Shared<T> {}
unsafe impl<T: Send> Sync for Shared<T> {}

impl<T> Shared<T> {
    pub fn new(data: &mut [T]) -> Self {
        Shared {
            ptr: data.as_mut_ptr(),
            len: data.len(),
        }
    }

    /// The first element; `len` elements from it are valid.
    #[inline(always)]
    pub fn ptr(&self) -> *mut T {
        self.ptr
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// The run's thread pool: `threads` workers (0: one per core).
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|k| format!("sieveflow-{k}"))
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

/// For the measuring tools and benches that step a `Simulation` or `Fluid` directly
/// (outside a run's pool): rayon's global pool with `SIEVEFLOW_THREADS` threads, default 1,
/// so their tables stay one-core numbers unless asked. Returns the number of threads.
pub fn global_from_env() -> usize {
    let n = std::env::var("SIEVEFLOW_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    // Already built (a second call): keep the pool there is.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global();
    rayon::current_num_threads()
}

/// `f(a, b)` with `a` and `b` as function arguments: the compiler then knows that writes
/// through them change nothing else `f` reads (it cannot know that of a [`Band`]'s rows).
#[inline(always)]
pub fn restrict2<A: ?Sized, B: ?Sized, R>(
    a: &mut A,
    b: &mut B,
    f: impl FnOnce(&mut A, &mut B) -> R,
) -> R {
    f(a, b)
}

/// [`restrict2`] for one slice.
#[inline(always)]
pub fn restrict<A: ?Sized, R>(a: &mut A, f: impl FnOnce(&mut A) -> R) -> R {
    f(a)
}
