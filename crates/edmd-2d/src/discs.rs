//! The hard-disc model: free flight, pair and wall collisions, periodic wraps and cell
//! crossings, implementing [`edmd_core::Model`] and [`edmd_core::runner::Engine`].
//!
//! ## Events
//! - `Pair` (i < j): discs touch; predicted from the later of the two clocks, always in the
//!   canonical order `i < j`, so the same pair gives the same bits whoever asks.
//! - `Wall` (j = wall number, see [`WALL_NAMES`]): a centre reaches R or L − R.
//! - `Crossing` with j < 4: a cell face (j = 2a for the lower face of axis a, 2a + 1 for the
//!   upper). Only the cell membership changes; the trajectory does not, so the collision counter
//!   stays and the event is validated by the disc's crossing serial, kept in `count_j`.
//! - `Crossing` with j = 4 + face: a periodic wrap. The centre reaches the box edge (0 or L,
//!   exactly, not `ncells · side`) and is moved to the other edge: the stored state changes, so
//!   the counter is incremented and every event of the disc is predicted anew. Wraps keep every
//!   centre in [0, L], which is what lets the all-pairs scan try only the images −L, 0, +L.
//!
//! ## Storage order
//! From [`RENUMBER_FROM`] discs up the model stores its discs cell by cell (row by row of
//! cells, [`Model::renumber`]) when a simulation takes it and again at every move of the time
//! origin, so that a prediction reads a few runs of memory however far the discs have wandered
//! (measured at 10⁶ discs, φ = 0.6: a shuffled store costs ~15–25 % more a collision than the
//! starting lattice's order, which the cell order matches; docs/performance.md). Indices in events and in
//! [`Discs::discs`] are storage indices; observers, outputs and restarts name discs by their
//! id, the index in the [`System`] they came from ([`Discs::ids`]), and sums over all discs
//! (the kinetic energy) run in id order. A renumbered run has the same collisions, to the
//! bit, as one that is not (predictions are pure functions of the discs' states; tested),
//! with one exception: events at exactly the same time are taken in the order of their
//! storage indices, so two such events that share a disc may be resolved in the other order.
//! In an elastic fluid that takes a simultaneous triple contact (measure zero); in an
//! inelastic collapse, where time stands still, it is common — so only elastic models
//! renumber by default, and an inelastic one keeps the input's order unless asked
//! ([`Discs::with_renumbering`]).

use crate::geometry::{Boundary, Domain, Vec2, WALL_NAMES};
use crate::grid::{head_mark, in_record, AxisMode, Grid, Link, Near, NONE, OVERFLOW};
use crate::system::System;
use edmd_core::kinematics::{contact_time, later, normal_kick, Approach};
use edmd_core::model::permute_by_swaps;
use edmd_core::runner::Engine;
use edmd_core::{
    CollisionRule, Event, EventKind, Model, Observer, Outcome, PairCollision, Particle, Result,
    Tally, WallCollision,
};
use serde_json::{json, Map, Value};
use std::cell::{Cell, RefCell};

/// A disc: position at its own clock, velocity, clock and collision counter.
pub type Disc = Particle<Vec2>;

/// First crossing code of a periodic wrap (`WRAP + face`).
const WRAP: u32 = 4;

/// Hard discs of one radius and mass in a box, with collision rule `R` (a type, so an elastic
/// scene pays nothing for inelasticity).
#[derive(Debug, Clone)]
pub struct Discs<R> {
    discs: Vec<Disc>,
    /// Per disc: its cell membership and its kept pair, in one record.
    slots: Vec<Slot>,
    grid: Grid,
    domain: Domain,
    radius: f64,
    sigma: f64,
    mass: f64,
    /// Per axis: lowest and highest centre coordinate between walls (R, L − R).
    range: [(f64, f64); 2],
    rule: R,
    /// The id (input index) of the disc stored at each place.
    ids: Vec<u32>,
    /// Where the disc of each id is stored (the inverse of `ids`): outputs and sums over all
    /// discs go in id order, so that their bits do not depend on the storage order.
    place: Vec<u32>,
    /// Scratch for [`Model::renumber`], kept so that renumbering allocates nothing; empty
    /// when the model does not renumber.
    order: Vec<u32>,
    /// Scratch for the predictions' candidates ([`Batch`]).
    batch: RefCell<Batch>,
}

/// Disc indices must stay below the cell records' overflow mark ([`OVERFLOW`]): 2³¹ − 1
/// discs, ~100 GB of disc states alone.
fn check_count(system: &System) -> Result<()> {
    let n = system.positions.len();
    if n >= (OVERFLOW - 1) as usize {
        return Err(edmd_core::EdmdError::scene(
            "positions",
            format!(
                "has {n} discs; at most {} fit the cell records",
                OVERFLOW - 2
            ),
        ));
    }
    Ok(())
}

/// How many cells the grid may have for `n` discs at area fraction `phi`.
///
/// Cells are as small as allowed (one diameter and a margin) where the discs are dense:
/// measured with callgrind at N = 10⁴, cells 1.5σ wide cost 6 % (φ = 0.3) and 17 % (φ = 0.6)
/// more instructions per collision, 2σ 23 % more at φ = 0.3 — the extra candidates cost more
/// than the crossings they save. In a dilute gas the smallest cells are mostly empty and a disc
/// crosses one every fraction of a free path: there the best cell holds about
/// 0.3 (nσ² g(σ))^(−1/3) discs (crossings, ∝ free path / side, against candidates, ∝ density ×
/// side²; measured at φ = 0.01–0.2, docs/performance.md), with g(σ) Henderson's contact value.
/// That assumes a uniform gas, which only an elastic one stays: a dissipative gas clusters, and
/// cells sized for its mean density would crowd its clusters, so it keeps the smallest cells,
/// capped at 4 a disc (memory stays O(N) in a dilute box).
fn cell_budget(n: usize, phi: f64, elastic: bool) -> usize {
    let cap = 4 * n + 16;
    if !(elastic && phi > 0.0 && phi < 0.9) {
        return cap;
    }
    let contact = (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi));
    let n_sigma2 = 4.0 * phi / std::f64::consts::PI;
    let discs_per_cell = 0.3 / (n_sigma2 * contact).cbrt();
    let cells = (n as f64 / discs_per_cell).ceil();
    if cells < cap as f64 {
        (cells as usize).max(9)
    } else {
        cap
    }
}

/// From this many discs up the model stores its discs in cell order (see the module docs):
/// the size from which the state outgrows a core's cache ([`edmd_core::model::LOOK_AHEAD_FROM`]).
/// [`Discs::with_renumbering`] overrides it.
pub const RENUMBER_FROM: usize = edmd_core::model::LOOK_AHEAD_FROM;

/// What a disc keeps besides its state: its place in the cell list and its kept pair. A
/// prediction reads the one (the disc's cell) and writes the other, so they share a 32-byte
/// record, one cache line instead of one in each of two arrays (N = 10⁶: ~2.5 fewer misses a
/// collision).
#[derive(Debug, Clone)]
struct Slot {
    link: Link,
    /// The earliest pair event among all the disc has predicted since its trajectory last
    /// changed (see [`Reserve`]).
    kept: Cell<Reserve>,
}

impl std::borrow::Borrow<Link> for Slot {
    fn borrow(&self) -> &Link {
        &self.link
    }
}

impl std::borrow::BorrowMut<Link> for Slot {
    fn borrow_mut(&mut self) -> &mut Link {
        &mut self.link
    }
}

/// A disc's earliest pair event among all the pairs it has predicted since its last full
/// prediction, so that after a cell crossing only the line of three cells the crossing makes
/// adjacent needs predicting ([`Model::earliest_regrouped`]): at φ = 0.3 a collision brings 1.3
/// crossings, and a crossing predicted from 3 cells instead of 9 costs about a third.
///
/// Why the events stay the same: every other pair the disc predicted is no earlier than the
/// kept one while the kept one is valid (its partner has not collided: the disc itself has not,
/// or it would have predicted in full); a pair whose partner has changed, or that became
/// adjacent since, was predicted by that partner, which then holds it or an earlier event. If
/// the kept partner has collided, the next crossing predicts in full. `time` NaN: nothing kept
/// yet; `partner` NONE: kept, and there is no pair.
#[derive(Debug, Clone, Copy)]
struct Reserve {
    time: f64,
    partner: u32,
    count: u32,
}

const NO_RESERVE: Reserve = Reserve {
    time: f64::NAN,
    partner: NONE,
    count: 0,
};

/// The earlier of two pairs `(time, lo, hi)` in the event order (time, then indices), chosen
/// without branches: whether a candidate beats the best so far is a coin toss (4 of 18
/// simulated mispredictions a collision at 10⁴ discs, φ = 0.6, for ~80 more instructions).
/// Times are never NaN (and a float tuple compare goes through `partial_cmp`); the time kept is
/// the smaller of the two, which for equal times is either: a pair time is never −0.0 (`t0 + dt`
/// with `dt ≥ +0.0`), so equal times have equal bits.
#[inline(always)]
fn earlier_pair(best: (f64, u32, u32), (t, lo, hi): (f64, u32, u32)) -> (f64, u32, u32) {
    let lower = (lo < best.1) | ((lo == best.1) & (hi < best.2));
    let better = (t < best.0) | ((t == best.0) & lower);
    (
        if t < best.0 { t } else { best.0 },
        if better { lo } else { best.1 },
        if better { hi } else { best.2 },
    )
}

/// Candidates [`Batch::settle`] takes through the arithmetic together: one group of
/// columns, which the compiler keeps in vector registers (two SSE2 registers, or one AVX2).
const LANES: usize = 4;

/// Groups of [`LANES`] candidates a [`Batch`] holds before it is settled: room for the
/// records of a prediction's nine cells (two discs each), so that it settles once.
const GROUPS: usize = 8;

/// Candidates a [`Batch`] holds before it is settled.
const BATCH: usize = LANES * GROUPS;

/// One quantity of a [`Batch`]'s candidates.
type Column = [f64; BATCH];

/// The candidates of one prediction, one column per quantity (structure of arrays), so that
/// the pair arithmetic runs down the columns in vector registers instead of one candidate at a
/// time as the walk finds them ([`Discs::for_each_contact`]). Measured with callgrind at
/// 10⁴ discs, φ = 0.6: docs/performance.md, "Ninth round".
///
/// Kept in the model (behind a `RefCell`, predictions take `&self`) rather than on the
/// stack: a fresh one would be zeroed at every prediction, ~3 kB of stores for ~7
/// candidates.
#[derive(Clone, Default)]
struct Batch {
    put: Candidates,
    worked: Worked,
}

/// The candidates' states as the walk found them.
#[derive(Clone, Default)]
struct Candidates {
    x: Column,
    y: Column,
    vx: Column,
    vy: Column,
    t: Column,
    /// The image shift of the candidate's cell.
    sx: Column,
    sy: Column,
    j: [u32; BATCH],
}

/// What [`Batch::settle`] works out for each candidate: the pair's common clock and its
/// [`Approach`].
#[derive(Clone, Default)]
struct Worked {
    t0: Column,
    b: Column,
    c: Column,
    disc: Column,
}

impl Candidates {
    /// Row `k` takes disc `d`'s state (`k < BATCH`).
    #[inline]
    fn state(&mut self, k: usize, d: &Disc) {
        self.x[k] = d.r.x;
        self.y[k] = d.r.y;
        self.vx[k] = d.v.x;
        self.vy[k] = d.v.y;
        self.t[k] = d.t;
    }
}

impl std::fmt::Debug for Batch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Batch { .. }")
    }
}

impl Batch {
    /// Writes candidate `j` (disc `d`, seen through the image shift `sx`, `sy`) into row `k`:
    /// the tests' way to fill a batch without a grid.
    #[cfg(test)]
    fn put(&mut self, k: usize, d: &Disc, sx: f64, sy: f64, j: u32) {
        // `k < BATCH` (the tests fill rows 0 .. BATCH); the mask drops the checks.
        let k = k % BATCH;
        let p = &mut self.put;
        p.state(k, d);
        p.sx[k] = sx;
        p.sy[k] = sy;
        p.j[k] = j;
    }

    /// Rows `k` and `k + 1` name the discs of a cell's record (rows past the cell's count are
    /// overwritten by the next cell or dropped by the mask); with `SHIFTED`, they take the
    /// cell's image shift.
    #[inline]
    fn cell<const SHIFTED: bool>(&mut self, k: usize, record: [u32; 2], sx: f64, sy: f64) {
        let p = &mut self.put;
        p.j[k..k + 2].copy_from_slice(&record);
        if SHIFTED {
            p.sx[k..k + 2].fill(sx);
            p.sy[k..k + 2].fill(sy);
        }
    }

    /// Row `k` names disc `j`; with `SHIFTED`, it takes its cell's image shift (the crowded
    /// cells' path: [`Batch::cell`] for one disc).
    #[inline]
    fn row<const SHIFTED: bool>(&mut self, k: usize, j: u32, sx: f64, sy: f64) {
        let p = &mut self.put;
        p.j[k] = j;
        if SHIFTED {
            p.sx[k] = sx;
            p.sy[k] = sy;
        }
    }

    /// Copies the states of the discs the first `n` rows name.
    #[inline]
    fn gather(&mut self, discs: &[Disc], n: usize) {
        let p = &mut self.put;
        for k in 0..n.min(BATCH) {
            let d = &discs[p.j[k] as usize];
            p.state(k, d);
        }
    }

    /// [`Batch::gather`] and [`Batch::settle`] the first `n` rows; with `SHIFTED`, the shift
    /// columns written are set back to 0 (every other prediction finds them so). Out of line,
    /// so that the walk keeps its few values in registers.
    #[inline(never)]
    fn finish<const SHIFTED: bool, F: FnMut(f64, usize, usize)>(
        &mut self,
        discs: &[Disc],
        me: &Disc,
        sigma: f64,
        n: usize,
        i: usize,
        f: &mut F,
    ) {
        self.gather(discs, n);
        self.settle(me, sigma, n, i, f);
        if SHIFTED {
            // Rows up to a record past `n` may have been written.
            let end = (n + 2).min(BATCH);
            self.put.sx[..end].fill(0.0);
            self.put.sy[..end].fill(0.0);
        }
    }

    /// Calls `f(time, lo, hi)` for each of the first `n` candidates that meets disc `i`
    /// (state `me`), with [`contact_time`]'s bits.
    #[inline]
    fn settle<F: FnMut(f64, usize, usize)>(
        &mut self,
        me: &Disc,
        sigma: f64,
        n: usize,
        i: usize,
        f: &mut F,
    ) {
        let groups = n.div_ceil(LANES).min(GROUPS);
        let mut meets = work_out(&self.put, me, sigma, groups, &mut self.worked);
        // Only the first `n` rows are this prediction's (n ≤ BATCH < 64).
        meets &= (1u64 << n) - 1;
        let w = &self.worked;
        while meets != 0 {
            let k = meets.trailing_zeros() as usize % BATCH;
            meets &= meets - 1;
            let a = Approach {
                b: w.b[k],
                c: w.c[k],
                disc: w.disc[k],
            };
            if let Some(dt) = a.time_when_met() {
                let j = self.put.j[k] as usize;
                f(w.t0[k] + dt, i.min(j), i.max(j));
            }
        }
    }
}

/// The common clock and the [`Approach`] of disc `me` with each candidate of the first
/// `groups` groups, into `out`; returns one bit a candidate, set where the pair meets.
///
/// Seen from `me`, whichever index is lower: when `me` is the higher, the separation and
/// relative velocity of [`Discs::cell_pair`] (from lo to hi) are these negated, exactly (IEEE
/// rounding is symmetric), and the quadratic uses them only through products of two of them,
/// so the time has the same bits. The dot products start from their first term where
/// [`edmd_core::Vector::dot`] starts from 0: that changes only the sign of a zero `b` (a square
/// is never −0), and a zero `b`, of either sign, is no approach. Rows past the candidates, up
/// to the end of their group, hold an earlier prediction's (or zeros): they are worked out
/// with the rest and dropped by the caller's mask.
///
/// Not inlined: as a function of its own, the compiler knows that `put` and `out` do not
/// overlap, and keeps each group in vector registers. On x86-64 the arithmetic is compiled
/// twice, for the baseline (SSE2: two candidates a register) and for AVX2 (four), and the
/// processor picks (`is_x86_feature_detected!` reads a cached word). The two give the same
/// bits: the same IEEE operations in the same order, and Rust never fuses a multiply and an
/// add (tested: `both_builds_of_the_pair_arithmetic_give_the_same_bits`).
#[inline(never)]
fn work_out(put: &Candidates, me: &Disc, sigma: f64, groups: usize, out: &mut Worked) -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        if !cfg!(target_feature = "avx2") && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above, which is all that
            // `work_out_avx2` requires.
            #[allow(unsafe_code)]
            return unsafe { work_out_avx2(put, me, sigma, groups, out) };
        }
    }
    work_out_with(put, me, sigma, groups, out)
}

/// [`work_out`] compiled for processors with AVX2.
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
unsafe fn work_out_avx2(
    put: &Candidates,
    me: &Disc,
    sigma: f64,
    groups: usize,
    out: &mut Worked,
) -> u64 {
    work_out_with(put, me, sigma, groups, out)
}

/// The arithmetic of [`work_out`], inlined into each of its builds.
#[inline(always)]
fn work_out_with(put: &Candidates, me: &Disc, sigma: f64, groups: usize, out: &mut Worked) -> u64 {
    let s2 = sigma * sigma;
    let (mx, my, mvx, mvy, mt) = (me.r.x, me.r.y, me.v.x, me.v.y, me.t);
    let mut meets = 0u64;
    for g in 0..groups.min(GROUPS) {
        let mut hit = [false; LANES];
        for (l, hit) in hit.iter_mut().enumerate() {
            let k = g * LANES + l;
            let tk = put.t[k];
            let t0 = later(mt, tk);
            let (dk, dm) = (t0 - tk, t0 - mt);
            let dx = ((put.x[k] + put.vx[k] * dk) - (mx + mvx * dm)) + put.sx[k];
            let dy = ((put.y[k] + put.vy[k] * dk) - (my + mvy * dm)) + put.sy[k];
            let ux = put.vx[k] - mvx;
            let uy = put.vy[k] - mvy;
            let b = dx * ux + dy * uy;
            let c = (dx * dx + dy * dy) - s2;
            let disc = b * b - (ux * ux + uy * uy) * c;
            out.t0[k] = t0;
            out.b[k] = b;
            out.c[k] = c;
            out.disc[k] = disc;
            *hit = Approach { b, c, disc }.meets();
        }
        let bits = hit
            .iter()
            .enumerate()
            .fold(0u64, |m, (l, &h)| m | (u64::from(h) << l));
        meets |= bits << (LANES * g);
    }
    meets
}

impl<R: CollisionRule> Discs<R> {
    /// Builds the model from a checked system ([`System::check`] is called here), with every
    /// clock at 0. Periodic coordinates are wrapped into [0, L).
    pub fn new(system: &System, rule: R) -> Result<Self> {
        system.check()?;
        check_count(system)?;
        let domain = system.domain;
        Ok(Self::assemble(
            system,
            |k| domain.wrap(system.positions[k]),
            |_| 0.0,
            0.0,
            rule,
        ))
    }

    /// Rebuilds the model of a restart: `system.positions[k]` is disc k's position at its own
    /// clock `clocks[k]` (current origin) and `now` the time the run stopped. Positions are
    /// taken as they are (no wrapping: they are the engine's own state, and a wrap would change
    /// their last bits), and each disc joins the cell it occupies at `now`, so the continuation
    /// predicts exactly the events an uninterrupted run would.
    pub fn restored(system: &System, rule: R, clocks: &[f64], now: f64) -> Result<Self> {
        system.check_lengths()?;
        if clocks.len() != system.positions.len() {
            return Err(edmd_core::EdmdError::scene(
                "restart.clocks",
                format!(
                    "has {} entries but there are {} discs",
                    clocks.len(),
                    system.positions.len()
                ),
            ));
        }
        if let Some((k, &t)) = clocks
            .iter()
            .enumerate()
            .find(|(_, &t)| t.is_nan() || t > now)
        {
            return Err(edmd_core::EdmdError::scene(
                format!("restart.clocks[{k}]"),
                format!("clock {t} lies after the restart time {now}"),
            ));
        }
        // Overlaps and walls are judged where the discs are at `now`, not at their clocks.
        let at_now = System {
            positions: system
                .positions
                .iter()
                .zip(&system.velocities)
                .zip(clocks)
                .map(|((r, v), &t)| *r + *v * (now - t))
                .collect(),
            ..system.clone()
        };
        at_now.check()?;
        check_count(system)?;
        Ok(Self::assemble(
            system,
            |k| system.positions[k],
            |k| clocks[k],
            now,
            rule,
        ))
    }

    /// Disc `k` at `position(k)` with the clock `clock(k)` and the system's velocity, each in
    /// the cell of its position at `now`. Positions and clocks are read as the discs are built,
    /// not gathered first: copies of them made the set-up's peak 24 MB larger at 10⁶ discs,
    /// and that peak is a run's peak RSS under the calendar.
    fn assemble(
        system: &System,
        position: impl Fn(usize) -> Vec2,
        clock: impl Fn(usize) -> f64,
        now: f64,
        rule: R,
    ) -> Self {
        let domain = system.domain;
        let radius = system.radius;
        let sigma = 2.0 * radius;
        let n = system.positions.len();
        let phi = n as f64 * std::f64::consts::PI * radius * radius / domain.area();
        let mut grid = Grid::new(&domain, sigma, cell_budget(n, phi, rule.is_elastic()));
        let mut discs: Vec<Disc> = (0..n)
            .map(|k| {
                let mut d = Particle::new(position(k), system.velocities[k]);
                d.t = clock(k);
                d
            })
            .collect();
        let mut slots = vec![
            Slot {
                link: Link {
                    cell: 0,
                    prev: NONE,
                    serial: 0,
                    face: 0,
                },
                kept: Cell::new(NO_RESERVE),
            };
            n
        ];
        // Inserted in reverse, as the cell lists were (which discs of a crowded cell sit in
        // its record does not change any event).
        for i in (0..n).rev() {
            let r = discs[i].position_at(now);
            let c = grid.join([grid.axes[0].cell_of(r.x), grid.axes[1].cell_of(r.y)]);
            grid.insert(&mut slots, &mut discs, i as u32, c);
        }
        let range = [0, 1].map(|a| domain.centre_range(a, radius));
        let model = Self {
            discs,
            slots,
            grid,
            domain,
            radius,
            sigma,
            mass: system.mass,
            range,
            rule,
            ids: (0..n as u32).collect(),
            place: (0..n as u32).collect(),
            order: Vec::new(),
            batch: RefCell::new(Batch::default()),
        };
        let elastic = model.rule.is_elastic();
        model.with_renumbering(n >= RENUMBER_FROM && elastic)
    }

    /// Whether [`Model::renumber`] stores the discs in cell order (the simulation asks when
    /// it builds its queue and at every move of the time origin; default: from
    /// [`RENUMBER_FROM`] discs up with an elastic rule, see the module docs). Off, storage
    /// indices stay what they are (the ids, unless the model was renumbered before). Beyond
    /// 2³¹ discs it stays off.
    pub fn with_renumbering(mut self, on: bool) -> Self {
        if on && self.discs.len() < 1 << 31 {
            self.order.resize(self.discs.len(), 0);
        } else {
            self.order = Vec::new();
        }
        self
    }

    /// Stores the discs cell by cell, row by row of cells, each cell's discs in the order
    /// [`Grid::for_each_in`] gives: every per-disc array (and the rule's history, and through
    /// `swap` the caller's per-particle records) follows by swaps, in place; the cells are
    /// rebuilt (each disc
    /// keeps its recorded cell and crossing serial, so the events stay the same) and the kept
    /// pairs, which name old indices, are dropped.
    fn store_by_cell<F: FnMut(usize, usize)>(&mut self, mut swap: F) {
        let mut k = 0;
        for cell in 0..self.grid.cells.len() {
            let order = &mut self.order;
            self.grid.for_each_in(&self.discs, cell, |j| {
                order[k] = j;
                k += 1;
            });
        }
        debug_assert_eq!(k, self.discs.len(), "every disc is in one cell list");
        let (discs, slots, ids, rule) = (
            &mut self.discs,
            &mut self.slots,
            &mut self.ids,
            &mut self.rule,
        );
        permute_by_swaps(&mut self.order, |a, b| {
            discs.swap(a, b);
            slots.swap(a, b);
            ids.swap(a, b);
            rule.swap_particles(a, b);
            swap(a, b);
        });
        for (k, &id) in self.ids.iter().enumerate() {
            self.place[id as usize] = k as u32;
        }
        self.grid.clear();
        for i in (0..self.discs.len()).rev() {
            let cell = self.slots[i].link.cell;
            self.grid
                .insert(&mut self.slots, &mut self.discs, i as u32, cell);
            self.slots[i].kept.set(NO_RESERVE);
        }
    }

    /// The id (index in the input [`System`]) of the disc stored at each place of
    /// [`Discs::discs`].
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// `f` of every disc, in id order (the input's order), whatever the storage order.
    pub fn in_id_order<T>(&self, mut f: impl FnMut(&Disc) -> T) -> Vec<T> {
        self.place
            .iter()
            .map(|&k| f(&self.discs[k as usize]))
            .collect()
    }

    /// Restores the collision rule's history (a restart), given in id order.
    pub fn with_history(mut self, history: &[f64]) -> Self {
        if history.len() == self.ids.len() {
            let stored: Vec<f64> = self.ids.iter().map(|&id| history[id as usize]).collect();
            self.rule.set_history(&stored);
        } else {
            self.rule.set_history(history);
        }
        self
    }

    /// The discs (positions at their own clocks), in storage order: disc `k` here is the
    /// input's disc [`Discs::ids`]`[k]` (the same unless the model renumbers, see the module
    /// docs; [`Discs::in_id_order`] gives the input's order).
    pub fn discs(&self) -> &[Disc] {
        &self.discs
    }

    /// The box.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// Disc radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Disc mass.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The collision rule.
    pub fn rule(&self) -> &R {
        &self.rule
    }

    /// Position of the disc stored at `i` (see [`Discs::discs`]) at time `t` (current origin).
    #[inline]
    pub fn position(&self, i: usize, t: f64) -> Vec2 {
        self.discs[i].position_at(t)
    }

    /// Area fraction φ = N π R² / (Lx Ly).
    pub fn area_fraction(&self) -> f64 {
        self.discs.len() as f64 * std::f64::consts::PI * self.radius * self.radius
            / self.domain.area()
    }

    /// Number of cells along x and y.
    pub fn cells(&self) -> [u32; 2] {
        [self.grid.axes[0].n, self.grid.axes[1].n]
    }

    /// Bytes the model holds on the heap (discs, cell links, kept pairs, ids and places, the
    /// renumbering's scratch, cell heads), for memory accounting.
    pub fn memory_bytes(&self) -> usize {
        self.discs.capacity() * std::mem::size_of::<Disc>()
            + self.slots.capacity() * std::mem::size_of::<Slot>()
            + self.grid.cells.capacity() * std::mem::size_of::<crate::grid::CellRecord>()
            + (self.ids.capacity() + self.place.capacity() + self.order.capacity())
                * std::mem::size_of::<u32>()
    }

    /// Bytes per disc of the per-disc data (disc state, cell link, kept pair, id and place,
    /// and the renumbering's scratch).
    pub const BYTES_PER_DISC: usize =
        std::mem::size_of::<Disc>() + std::mem::size_of::<Slot>() + 3 * std::mem::size_of::<u32>();

    /// The displacement from disc `i` to disc `j` at time `t`, nearest image.
    pub fn separation(&self, i: usize, j: usize, t: f64) -> Vec2 {
        self.domain
            .minimum_image(self.position(j, t) - self.position(i, t))
    }

    /// The earliest contact time of `lo < hi` over the image shifts `xs` × `ys` (each tried in
    /// the order given; ties keep the first).
    #[inline]
    fn pair_time(&self, lo: usize, hi: usize, xs: &[f64], ys: &[f64]) -> Option<f64> {
        let (a, b) = (&self.discs[lo], &self.discs[hi]);
        let t0 = later(a.t, b.t);
        let d0 = b.position_at(t0) - a.position_at(t0);
        let u = b.v - a.v;
        let mut best: Option<f64> = None;
        for &sy in ys {
            for &sx in xs {
                let d = d0 + Vec2::new(sx, sy);
                if let Some(dt) = contact_time(d, u, self.sigma) {
                    let t = t0 + dt;
                    if best.is_none_or(|b| t < b) {
                        best = Some(t);
                    }
                }
            }
        }
        best
    }

    /// The pair event of `i` and `j` in the cell list: the images come from the cells (axes in
    /// [`AxisMode::Images`] try all three).
    #[inline]
    fn cell_pair(&self, i: usize, j: usize) -> Option<Event> {
        let (lo, hi) = if i < j { (i, j) } else { (j, i) };
        let clo = self.grid.split(self.slots[lo].link.cell);
        let chi = self.grid.split(self.slots[hi].link.cell);
        let mut shifts = [[0.0; 3]; 2];
        let mut lens = [1usize; 2];
        for a in 0..2 {
            let ax = &self.grid.axes[a];
            match ax.mode {
                AxisMode::Walls => {}
                AxisMode::Cells => shifts[a][0] = ax.shift(clo[a], chi[a]),
                AxisMode::Images => {
                    shifts[a] = [-ax.len, 0.0, ax.len];
                    lens[a] = 3;
                }
            }
        }
        let t = self.pair_time(lo, hi, &shifts[0][..lens[0]], &shifts[1][..lens[1]])?;
        let (a, b) = (&self.discs[lo], &self.discs[hi]);
        Some(Event::pair(t, lo, a.count, hi, b.count))
    }

    /// The pair event of `lo < hi` without cells: every image −L, 0, +L on periodic axes.
    fn scan_pair(&self, lo: usize, hi: usize) -> Option<Event> {
        let images = |a: usize| -> ([f64; 3], usize) {
            if self.domain.is_periodic(a) {
                let l = self.domain.size[a];
                ([-l, 0.0, l], 3)
            } else {
                ([0.0; 3], 1)
            }
        };
        let (xs, nx) = images(0);
        let (ys, ny) = images(1);
        let t = self.pair_time(lo, hi, &xs[..nx], &ys[..ny])?;
        let (a, b) = (&self.discs[lo], &self.discs[hi]);
        Some(Event::pair(t, lo, a.count, hi, b.count))
    }

    /// The earliest wall contact of disc `i` (ties: the lower wall number), for the all-pairs
    /// scan: written on its own, as the reference that [`Discs::boundary_minimum`] matches.
    fn wall_event(&self, i: usize) -> Option<Event> {
        let d = &self.discs[i];
        let mut best: Option<(f64, u32)> = None;
        for a in 0..2 {
            if self.domain.boundary[a] != Boundary::Walls {
                continue;
            }
            let (v, x) = (d.v[a], d.r[a]);
            let (lo, hi) = self.range[a];
            let (dt, wall) = if v > 0.0 {
                ((hi - x) / v, 2 * a as u32 + 1)
            } else if v < 0.0 {
                ((lo - x) / v, 2 * a as u32)
            } else {
                continue;
            };
            let t = d.t + later(dt, 0.0);
            if best.is_none_or(|(b, _)| t < b) {
                best = Some((t, wall));
            }
        }
        best.map(|(t, w)| Event::wall(t, i, d.count, w))
    }

    /// The earliest periodic wrap of disc `i`, its centre reaching 0 or L exactly, for the
    /// all-pairs scan (the reference, as [`Discs::wall_event`]).
    fn wrap_event(&self, i: usize) -> Option<Event> {
        let d = &self.discs[i];
        let mut best: Option<(f64, u32)> = None;
        for a in 0..2 {
            if self.domain.boundary[a] != Boundary::Periodic {
                continue;
            }
            let (v, x) = (d.v[a], d.r[a]);
            let (dt, face) = if v > 0.0 {
                ((self.domain.size[a] - x) / v, 2 * a as u32 + 1)
            } else if v < 0.0 {
                (-x / v, 2 * a as u32)
            } else {
                continue;
            };
            let t = d.t + later(dt, 0.0);
            if best.is_none_or(|(b, _)| t < b) {
                best = Some((t, WRAP + face));
            }
        }
        best.map(|(t, code)| self.crossing(t, i, code))
    }

    /// A crossing event stamped with the disc's counter and crossing serial.
    #[inline]
    fn crossing(&self, t: f64, i: usize, code: u32) -> Event {
        let mut e = Event::crossing(t, i, self.discs[i].count, code);
        e.count_j = self.slots[i].link.serial;
        e
    }

    /// Reports the pairs of disc `i` with every disc in the cells `xs` × `ys`, each with its
    /// image shift ([`Discs::for_each_contact`]; boxes in [`AxisMode::Images`] try every image).
    #[inline]
    fn pairs_in<F: FnMut(Event)>(&self, i: usize, xs: &[Near], ys: &[Near], sink: &mut F) {
        let axes = &self.grid.axes;
        if axes[0].mode == AxisMode::Images || axes[1].mode == AxisMode::Images {
            // A box under three diameters wide: every image is tried, the slow general path.
            for &(cy, _) in ys {
                for &(cx, _) in xs {
                    let cell = self.grid.join([cx, cy]) as usize;
                    self.grid.for_each_in(&self.discs, cell, |j| {
                        let ju = j as usize;
                        if ju != i {
                            if let Some(e) = self.cell_pair(i, ju) {
                                sink(e);
                            }
                        }
                    });
                }
            }
            return;
        }
        let discs = &self.discs;
        self.for_each_contact(i, xs, ys, &mut |t, lo, hi| {
            sink(Event::pair(t, lo, discs[lo].count, hi, discs[hi].count));
        });
    }

    /// The cells below, at and above disc `i`'s cell, as cell numbers (the middle of each of
    /// the three rows of its neighbourhood; wrapped numbers off the grid are never read, only
    /// prefetched or bounds-checked).
    #[inline]
    fn rows_around(&self, i: usize) -> [usize; 3] {
        let nx = self.grid.nx() as usize;
        let c = self.slots[i].link.cell as usize;
        [c.wrapping_sub(nx), c, c.wrapping_add(nx)]
    }

    /// The discs an event moves: `i`, and `j` for a pair.
    #[inline]
    fn participants(&self, e: &Event) -> impl Iterator<Item = usize> {
        let j = (e.kind == EventKind::Pair).then_some(e.j as usize);
        std::iter::once(e.i as usize).chain(j)
    }

    /// Calls `f(time, lo, hi)` for every pair of disc `i` with the discs of the cells `xs` × `ys`
    /// that will touch (boxes in [`AxisMode::Images`] never come here).
    ///
    /// This is the hot loop of every prediction (about 7 candidates at φ = 0.6). The walk
    /// only copies each cell's record ([`crate::grid`]: up to two discs, moved on by their
    /// count, no branch on how many) into a [`Batch`], with the image shift of the cell
    /// (worked out once per cell by [`Axis::neighbours`](crate::grid::Axis::neighbours), not
    /// per candidate as [`Discs::cell_pair`] does); the candidates' states are then gathered
    /// into columns, the arithmetic runs down them, [`LANES`] candidates at a time in vector
    /// registers, and only the pairs that meet take the root.
    /// Each pair's arithmetic is `cell_pair`'s or its exact negation (see [`work_out`]), so
    /// the times are the same bits and the schedulers still agree with the all-pairs scan.
    #[inline]
    fn for_each_contact<F: FnMut(f64, usize, usize)>(
        &self,
        i: usize,
        xs: &[Near],
        ys: &[Near],
        f: &mut F,
    ) {
        // Shifts other than 0 only at the edges of a periodic box: the batch's shift columns
        // stay 0 otherwise, and the walk writes none. (The bits of every shift but their
        // signs, or-ed: no float compares, no branches.)
        let bits = xs.iter().chain(ys).fold(0, |b, &(_, s)| b | s.to_bits());
        let shifted = bits << 1 != 0;
        // The usual shapes with their lengths known, so that each walk unrolls into straight
        // code (3 × 3 cells for a full prediction away from walls, a line of 3 after a
        // crossing): ~100 instructions fewer a collision, and no branch on the loop counts.
        // Only a full prediction walks 3 × 3 cells, and always around the disc's own (the
        // middle one), which the walk then leaves the disc out of (`OWN`).
        match (xs.len(), ys.len()) {
            (3, 3) => self.walk_shifted::<true, F>(shifted, i, &xs[..3], &ys[..3], f),
            (1, 3) => self.walk_shifted::<false, F>(shifted, i, &xs[..1], &ys[..3], f),
            (3, 1) => self.walk_shifted::<false, F>(shifted, i, &xs[..3], &ys[..1], f),
            _ => self.walk_shifted::<false, F>(shifted, i, xs, ys, f),
        }
    }

    /// [`Discs::walk`] with `SHIFTED` from `shifted` (and `OWN` as given); always inlined, so
    /// that the walk sees the lengths of `xs` and `ys` that [`Discs::for_each_contact`] knows.
    #[inline(always)]
    fn walk_shifted<const OWN: bool, F: FnMut(f64, usize, usize)>(
        &self,
        shifted: bool,
        i: usize,
        xs: &[Near],
        ys: &[Near],
        f: &mut F,
    ) {
        if shifted {
            self.walk::<true, OWN, false, F>(i, xs, ys, f);
        } else {
            self.walk::<false, OWN, false, F>(i, xs, ys, f);
        }
    }

    /// [`Discs::for_each_contact`] for cells all without (`SHIFTED = false`) or some with
    /// image shifts. With `OWN`, the cells are the 3 × 3 around disc `i`'s own (a full
    /// prediction), and the middle one's record is copied without `i`. With `RUN`, the cells
    /// of `xs` are consecutive (no wrap between them), so each row's records are read as one
    /// slice: one bounds check a row instead of one a cell (2 702 → 2 654 instructions a
    /// collision at 10⁴ discs, φ = 0.6).
    #[inline(always)]
    fn walk<const SHIFTED: bool, const OWN: bool, const RUN: bool, F: FnMut(f64, usize, usize)>(
        &self,
        i: usize,
        xs: &[Near],
        ys: &[Near],
        f: &mut F,
    ) {
        let me = &self.discs[i];
        let mut guard = self.batch.borrow_mut();
        let batch = &mut *guard;
        // Locals, not fields: the batch's stores could alias `self` as far as the compiler
        // knows, and it would reload every field after each of them.
        let (discs, cells, nx) = (&self.discs[..], &self.grid.cells[..], self.grid.nx());
        // Each row's records lie together; asking for all rows first lets their misses overlap
        // in a large box (the walk would wait for one row's records before reading the next).
        for &(cy, _) in ys {
            edmd_core::hint::prefetch(cells, (cy * nx + xs[0].0) as usize);
        }
        // At most nine cells of at most two rows each: the batch has room for all, so this
        // loop neither settles nor calls anything, nor branches. A record whose second word
        // heads an overflow list (rare where cells are smallest) is copied like the others;
        // `heads` notes it ([`head_mark`]), and such a walk starts again on the crowded path.
        debug_assert!(!OWN || self.grid.join([xs[1].0, ys[1].0]) == self.slots[i].link.cell);
        debug_assert!(!RUN || xs.windows(2).all(|w| w[1].0 == w[0].0 + 1));
        let mut n = 0;
        let mut heads = 0u32;
        for (y, &(cy, sy)) in ys.iter().enumerate() {
            let row = cy * nx;
            // With `RUN`, the cells of `xs` follow each other: the row's records are one
            // slice, bounds-checked once.
            let run = if RUN {
                let start = (row + xs[0].0) as usize;
                &cells[start..start + xs.len()]
            } else {
                &[]
            };
            for (x, &(cx, sx)) in xs.iter().enumerate() {
                let mut rec = if RUN {
                    run[x]
                } else {
                    cells[(row + cx) as usize]
                };
                heads |= head_mark(rec[1]);
                if OWN && (x, y) == (1, 1) {
                    // Disc `i`'s own cell: unless it is crowded (then `heads` says so and the
                    // rows are dropped), `i` is one of its two words, and the other (a disc
                    // or NONE) is `first ^ second ^ i`. One row fewer a full prediction; a
                    // disc would not meet itself anyway (separation and relative velocity
                    // exactly 0, no approach), so the events are the same.
                    rec = [rec[0] ^ rec[1] ^ i as u32, NONE];
                }
                batch.cell::<SHIFTED>(n, rec, sx, sy);
                n += in_record(rec);
            }
        }
        if heads & OVERFLOW != 0 {
            self.walk_crowded::<SHIFTED, F>(batch, me, i, xs, ys, f);
        } else {
            batch.finish::<SHIFTED, F>(discs, me, self.sigma, n, i, f);
        }
    }

    /// [`Discs::walk`] again, for cells some of which have overflow lists: every disc of every
    /// cell, settling whenever the batch fills.
    #[inline(never)]
    fn walk_crowded<const SHIFTED: bool, F: FnMut(f64, usize, usize)>(
        &self,
        batch: &mut Batch,
        me: &Disc,
        i: usize,
        xs: &[Near],
        ys: &[Near],
        f: &mut F,
    ) {
        let discs = &self.discs[..];
        let mut n = 0;
        for &(cy, sy) in ys {
            for &(cx, sx) in xs {
                let cell = self.grid.join([cx, cy]) as usize;
                self.grid.for_each_in(discs, cell, |j| {
                    if n == BATCH {
                        batch.finish::<SHIFTED, F>(discs, me, self.sigma, n, i, f);
                        n = 0;
                    }
                    batch.row::<SHIFTED>(n, j, sx, sy);
                    n += 1;
                });
            }
        }
        batch.finish::<SHIFTED, F>(discs, me, self.sigma, n, i, f);
    }

    /// The earliest pair of disc `i` with the discs of the cells `xs` × `ys`, as
    /// `(time, lo, hi)` or `(∞, NONE, NONE)` ([`Discs::for_each_contact`], keeping only the
    /// minimum).
    ///
    /// With `INNER`, `xs` × `ys` are the 3 × 3 cells around `i`'s own from [`Axis::inner`]
    /// (none shifted), walked directly: no dispatch on the shape or on shifts, and no call
    /// (2 945 → 2 764 instructions a collision at 10⁴ discs, φ = 0.6; 3 628 → 3 447 at 0.3).
    /// The lines of cells after a crossing gain only ~0.4 % so (measured): they keep the
    /// dispatch.
    ///
    /// [`Axis::inner`]: crate::grid::Axis::inner
    #[inline]
    fn pair_minimum<const INNER: bool>(
        &self,
        i: usize,
        xs: &[Near],
        ys: &[Near],
    ) -> (f64, u32, u32) {
        let mut best = (f64::INFINITY, NONE, NONE);
        let mut f = |t: f64, lo: usize, hi: usize| {
            best = earlier_pair(best, (t, lo as u32, hi as u32));
        };
        if INNER {
            self.walk::<false, true, true, _>(i, &xs[..3], &ys[..3], &mut f);
        } else {
            self.for_each_contact(i, xs, ys, &mut f);
        }
        best
    }

    /// Remembers `pair` (from [`Discs::pair_minimum`]) as disc `i`'s [`Reserve`], and returns
    /// it as an event ([`Event::NEVER`] if there is none). One function, so that the partner
    /// and the two counters are looked up once, and the event is built in the order the pair
    /// already has (`lo < hi`).
    #[inline]
    fn keep(&self, i: usize, (t, lo, hi): (f64, u32, u32)) -> Event {
        if lo == NONE {
            self.slots[i].kept.set(Reserve {
                time: f64::INFINITY,
                partner: NONE,
                count: 0,
            });
            return Event::NEVER;
        }
        debug_assert!(lo < hi && (lo as usize == i || hi as usize == i));
        let low = lo as usize == i;
        let p = if low { hi } else { lo };
        let (mine, theirs) = (self.discs[i].count, self.discs[p as usize].count);
        self.slots[i].kept.set(Reserve {
            time: t,
            partner: p,
            count: theirs,
        });
        let (count_lo, count_hi) = if low { (mine, theirs) } else { (theirs, mine) };
        Event::ordered_pair(t, lo, count_lo, hi, count_hi)
    }

    /// Disc `i`'s next boundary event (a wall or wrap ahead, or its next cell crossing) folded
    /// into `best`.
    ///
    /// Along each axis the disc moves on there is exactly one candidate: the next inner face of
    /// its cell, or — in the outermost cell it is moving towards, or when the axis has one cell
    /// — the wall or the periodic edge. Only from the outermost cell can a disc reach a wall or
    /// the edge before its next crossing (a cell is wider than a diameter, so the last inner
    /// face lies before L − R), and every crossing predicts this again, so a disc has one
    /// boundary event pending at a time. Each axis costs one division; the candidates are
    /// compared as `(time, rank)` with the rank ordered as the event order orders one disc's
    /// events (kind, then code), and one [`Event`] is built at the end, only if it can win.
    /// The times are the bits of the all-pairs scan's [`Discs::wall_event`] and
    /// [`Discs::wrap_event`]. (Three `Option<Event>`s and their comparisons were 7 % of the
    /// instructions at φ = 0.3, where every collision brings 1.3 crossings; the tuple
    /// comparisons of the version after that another 4 %.)
    #[inline]
    fn boundary_minimum(&self, i: usize, c: [u32; 2], best: &mut Event) {
        const KIND: u32 = 16;
        const WALL: u32 = EventKind::Wall as u32 * KIND;
        const CROSSING: u32 = EventKind::Crossing as u32 * KIND;
        let d = &self.discs[i];
        let (mut bt, mut brank) = (f64::INFINITY, u32::MAX);
        for a in [0, 1] {
            let ca = c[a];
            let v = d.v[a];
            let up = v > 0.0;
            // Neither up nor down (0, or NaN, which the input checks keep out): nothing ahead.
            if !(up || v < 0.0) {
                continue;
            }
            let x = d.r[a];
            let up = u32::from(up);
            let side = 2 * a as u32 + up;
            let ax = &self.grid.axes[a];
            // The last cell the disc moves towards: 0 going down, n − 1 going up, worked out
            // without a branch on the direction (a coin toss: 2.7 mispredictions a collision
            // at φ = 0.6 as `if up { c + 1 < n } else { c > 0 }`).
            let edge = (ax.n - 1) * up;
            let (gap, rank) = if ca != edge {
                let face_at = f64::from(ca + up) * ax.side;
                (face_at - x, CROSSING + side)
            } else {
                match self.domain.boundary[a] {
                    Boundary::Walls => {
                        let (lo, hi) = self.range[a];
                        ((if up == 1 { hi } else { lo }) - x, WALL + side)
                    }
                    Boundary::Periodic => {
                        let gap = if up == 1 { self.domain.size[a] - x } else { -x };
                        (gap, CROSSING + WRAP + side)
                    }
                }
            };
            let t = d.t + later(gap / v, 0.0);
            // `|` and `&`, not `||` and `&&`: which axis comes first is a coin toss too, and
            // two selects cost less than its misprediction. The time is taken as the smaller
            // of the two (neither is NaN; equal times have equal bits, as the clocks the
            // engine sets are never −0.0): as a select of `t` by `better` the compiler made
            // it a branch, 2 simulated mispredictions a collision at φ = 0.6.
            let better = (t < bt) | ((t == bt) & (rank < brank));
            bt = if t < bt { t } else { bt };
            brank = if better { rank } else { brank };
        }
        if brank == u32::MAX || bt > best.time {
            return;
        }
        let code = brank % KIND;
        let e = if brank / KIND == EventKind::Wall as u32 {
            Event::wall(bt, i, d.count, code)
        } else {
            self.crossing(bt, i, code)
        };
        if e < *best {
            *best = e;
        }
    }

    /// Reports disc `i`'s next boundary event ([`Discs::boundary_minimum`]), if it has one in
    /// finite time.
    #[inline]
    fn boundary<F: FnMut(Event)>(&self, i: usize, c: [u32; 2], sink: &mut F) {
        let mut e = Event::NEVER;
        self.boundary_minimum(i, c, &mut e);
        if e.time < f64::INFINITY {
            sink(e);
        }
    }

    /// Moves disc `i` into cell `c`.
    #[inline]
    fn relink(&mut self, i: usize, c: [u32; 2]) {
        let cell = self.grid.join(c);
        if cell != self.slots[i].link.cell {
            self.grid.remove(&mut self.slots, &mut self.discs, i as u32);
            self.grid
                .insert(&mut self.slots, &mut self.discs, i as u32, cell);
        }
    }

    fn execute_pair<O: Observer>(&mut self, t: f64, i: usize, j: usize, obs: &mut O) {
        self.discs[i].advance(t);
        self.discs[j].advance(t);
        let d = self.domain.minimum_image(self.discs[j].r - self.discs[i].r);
        let u = self.discs[j].v - self.discs[i].v;
        let b = d.dot(&u);
        let (mut virial, mut impulse, mut energy_change) = (0.0, 0.0, 0.0);
        // b ≥ 0 only for a grazing contact that round-off left receding: nothing to resolve
        // (a kick would pull the discs together).
        if b < 0.0 {
            let d2 = d.norm_squared();
            let approach = -b / d2.sqrt();
            let e = self.rule.pair(t, i, j, approach);
            let kick = normal_kick(d, u, e);
            self.discs[i].v += kick;
            self.discs[j].v -= kick;
            // r_ij = −d, Δp_i = m kick.
            virial = -self.mass * d.dot(&kick);
            impulse = self.mass * kick.norm_squared().sqrt();
            energy_change = -0.25 * self.mass * (1.0 - e * e) * approach * approach;
        }
        self.discs[i].count = self.discs[i].count.wrapping_add(1);
        self.discs[j].count = self.discs[j].count.wrapping_add(1);
        // Observers name discs by id, lower first (the virial is symmetric).
        let (a, b) = (self.ids[i] as usize, self.ids[j] as usize);
        obs.pair(&PairCollision {
            time: t,
            i: a.min(b),
            j: a.max(b),
            virial,
            impulse,
            energy_change,
        });
    }

    #[inline(never)]
    fn execute_wall<O: Observer>(&mut self, t: f64, i: usize, wall: u32, obs: &mut O) {
        let a = (wall / 2) as usize;
        let upper = wall % 2 == 1;
        let d = &mut self.discs[i];
        d.advance(t);
        let v = d.v[a];
        let (mut virial, mut impulse, mut energy_change) = (0.0, 0.0, 0.0);
        if (upper && v > 0.0) || (!upper && v < 0.0) {
            let e = self.rule.wall(t, i, v.abs());
            let new = -e * v;
            let dp = self.mass * (new - v);
            d.v[a] = new;
            virial = d.r[a] * dp;
            impulse = dp.abs();
            energy_change = 0.5 * self.mass * v * v * (e * e - 1.0);
        }
        d.count = d.count.wrapping_add(1);
        obs.wall(&WallCollision {
            time: t,
            i: self.ids[i] as usize,
            wall,
            virial,
            impulse,
            energy_change,
        });
    }

    #[inline(never)]
    fn execute_wrap(&mut self, t: f64, i: usize, face: u32) {
        let a = (face / 2) as usize;
        let upper = face % 2 == 1;
        let d = &mut self.discs[i];
        d.advance(t);
        d.r[a] = if upper { 0.0 } else { self.domain.size[a] };
        d.count = d.count.wrapping_add(1);
        let ax = self.grid.axes[a];
        if ax.mode == AxisMode::Cells {
            let mut c = self.grid.split(self.slots[i].link.cell);
            c[a] = if upper { 0 } else { ax.n - 1 };
            self.relink(i, c);
        }
    }

    fn execute_crossing(&mut self, i: usize, face: u32) {
        let a = (face / 2) as usize;
        let mut c = self.grid.split(self.slots[i].link.cell);
        c[a] = if face % 2 == 1 { c[a] + 1 } else { c[a] - 1 };
        self.relink(i, c);
        let l = &mut self.slots[i].link;
        l.serial = l.serial.wrapping_add(1);
        l.face = face as u8;
    }
}

impl<R: CollisionRule> Model for Discs<R> {
    #[inline]
    fn len(&self) -> usize {
        self.discs.len()
    }

    #[inline]
    fn counter(&self, i: usize) -> u32 {
        self.discs[i].count
    }

    /// Three events ahead once the state outgrows the cache
    /// ([`edmd_core::model::LOOK_AHEAD_FROM`] discs); none below.
    fn look_ahead(&self) -> usize {
        edmd_core::model::look_ahead_depth(self.discs.len(), 3)
    }

    /// Three steps, one per event of look-ahead, each reading only what the step before
    /// brought in: the event's discs and slots; the three rows of cell records around each of
    /// its discs; the first disc of each of those nine cells (the walks then wait for at most
    /// the second of each record, and a crowded cell's overflow list). Always inlined into the
    /// calendar's look-ahead: with the chain's one-deep path beside the general walk the
    /// compiler made it a call, +70 instructions a collision at 10⁵ discs (3 347 against
    /// 3 290 inlined, 3 277 without that path; the chain gains 15).
    #[inline(always)]
    fn prefetch(&self, e: &Event, ahead: usize) {
        use edmd_core::hint::prefetch;
        let i = e.i as usize;
        match ahead {
            3 => {
                prefetch(&self.discs, i);
                prefetch(&self.slots, i);
                if e.kind == EventKind::Pair {
                    prefetch(&self.discs, e.j as usize);
                    prefetch(&self.slots, e.j as usize);
                }
            }
            2 => {
                for p in self.participants(e) {
                    for row in self.rows_around(p) {
                        prefetch(&self.grid.cells, row.wrapping_sub(1));
                    }
                }
            }
            _ => {
                for p in self.participants(e) {
                    for row in self.rows_around(p) {
                        for k in row.wrapping_sub(1)..=row.wrapping_add(1) {
                            if let Some(&[h, _]) = self.grid.cells.get(k) {
                                prefetch(&self.discs, h as usize);
                            }
                        }
                    }
                }
            }
        }
    }

    #[inline]
    fn is_current(&self, e: &Event) -> bool {
        let i = e.i as usize;
        match e.kind {
            EventKind::Pair => {
                self.discs[i].count == e.count_i && self.discs[e.j as usize].count == e.count_j
            }
            EventKind::Wall => self.discs[i].count == e.count_i,
            EventKind::Crossing => {
                self.discs[i].count == e.count_i
                    && (e.j >= WRAP || self.slots[i].link.serial == e.count_j)
            }
        }
    }

    fn predict<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
        let c = self.grid.split(self.slots[i].link.cell);
        let (xs, nx) = self.grid.axes[0].neighbours(c[0]);
        let (ys, ny) = self.grid.axes[1].neighbours(c[1]);
        self.pairs_in(i, &xs[..nx], &ys[..ny], sink);
        self.boundary(i, c, sink);
    }

    /// The minimum of [`Model::predict`]'s events, remembering the best pair (the disc's kept
    /// pair, for the crossings that follow).
    fn earliest(&self, i: usize) -> Event {
        let axes = &self.grid.axes;
        if axes[0].mode == AxisMode::Images || axes[1].mode == AxisMode::Images {
            let mut best = Event::NEVER;
            self.predict(i, &mut |e: Event| {
                if e < best {
                    best = e;
                }
            });
            return best;
        }
        let c = self.grid.split(self.slots[i].link.cell);
        let pair = match (axes[0].inner(c[0]), axes[1].inner(c[1])) {
            (Some(xs), Some(ys)) => self.pair_minimum::<true>(i, &xs, &ys),
            _ => {
                let (xs, nx) = axes[0].neighbours(c[0]);
                let (ys, ny) = axes[1].neighbours(c[1]);
                self.pair_minimum::<false>(i, &xs[..nx], &ys[..ny])
            }
        };
        let mut best = self.keep(i, pair);
        self.boundary_minimum(i, c, &mut best);
        best
    }

    /// After a cell crossing: the kept pair (see `Reserve`, if its partner has not collided
    /// since) against the pairs with the line of cells the crossing made adjacent, then the
    /// boundary events. Falls back to [`Model::earliest`] when nothing valid was kept.
    fn earliest_regrouped(&self, i: usize) -> Event {
        let r = self.slots[i].kept.get();
        if r.time.is_nan() {
            return self.earliest(i);
        }
        let mut pair = (f64::INFINITY, NONE, NONE);
        if r.partner != NONE {
            let p = r.partner;
            if self.discs[p as usize].count != r.count {
                return self.earliest(i);
            }
            let iu = i as u32;
            pair = if iu < p {
                (r.time, iu, p)
            } else {
                (r.time, p, iu)
            };
        }
        let l = &self.slots[i].link;
        let a = usize::from(l.face / 2);
        let c = self.grid.split(l.cell);
        if let Some(b) = self.grid.axes[a].beyond(c[a], l.face % 2 == 1) {
            let o = 1 - a;
            let (others, no) = self.grid.axes[o].neighbours(c[o]);
            let line = [b];
            let new = if a == 0 {
                self.pair_minimum::<false>(i, &line, &others[..no])
            } else {
                self.pair_minimum::<false>(i, &others[..no], &line)
            };
            pair = earlier_pair(pair, new);
        }
        // The minimum over everything `i` has seen stays a valid reserve for the next crossing.
        let mut best = self.keep(i, pair);
        self.boundary_minimum(i, c, &mut best);
        best
    }

    fn predict_regrouped<F: FnMut(Event)>(&self, i: usize, sink: &mut F) {
        let l = &self.slots[i].link;
        let a = usize::from(l.face / 2);
        let up = l.face % 2 == 1;
        let c = self.grid.split(l.cell);
        if let Some(b) = self.grid.axes[a].beyond(c[a], up) {
            let o = 1 - a;
            let (others, no) = self.grid.axes[o].neighbours(c[o]);
            let line = [b];
            if a == 0 {
                self.pairs_in(i, &line, &others[..no], sink);
            } else {
                self.pairs_in(i, &others[..no], &line, sink);
            }
        }
        self.boundary(i, c, sink);
    }

    fn predict_all<F: FnMut(Event)>(&self, sink: &mut F) {
        let n = self.discs.len();
        for i in 0..n {
            if let Some(e) = self.wall_event(i) {
                sink(e);
            }
            if let Some(e) = self.wrap_event(i) {
                sink(e);
            }
            for j in i + 1..n {
                if let Some(e) = self.scan_pair(i, j) {
                    sink(e);
                }
            }
        }
    }

    /// Always inlined into the event loop (asked only to, the compiler called it), with the
    /// wall collision and the wrap out of line: a pair collision and a cell crossing are
    /// nearly every event. −27 instructions a collision at φ = 0.6, −53 at φ = 0.3.
    #[inline(always)]
    fn execute<O: Observer>(&mut self, e: &Event, obs: &mut O) -> Outcome {
        let (i, j) = (e.i as usize, e.j as usize);
        match e.kind {
            EventKind::Pair => {
                self.execute_pair(e.time, i, j, obs);
                Outcome::Two(i, j)
            }
            EventKind::Wall => {
                self.execute_wall(e.time, i, e.j, obs);
                Outcome::One(i)
            }
            EventKind::Crossing if e.j >= WRAP => {
                self.execute_wrap(e.time, i, e.j - WRAP);
                Outcome::One(i)
            }
            EventKind::Crossing => {
                self.execute_crossing(i, e.j);
                Outcome::Regrouped(i)
            }
        }
    }

    fn synchronise(&mut self, t: f64) {
        for d in &mut self.discs {
            d.advance(t);
        }
    }

    fn rebase(&mut self, shift: f64) {
        for d in &mut self.discs {
            d.t -= shift;
        }
        self.rule.rebase(shift);
    }

    /// Summed in id order: the same bits however the discs are stored.
    fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass
            * self
                .place
                .iter()
                .map(|&k| self.discs[k as usize].v.norm_squared())
                .sum::<f64>()
    }

    fn renumber<F: FnMut(usize, usize)>(&mut self, swap: F) -> bool {
        if self.order.is_empty() {
            return false;
        }
        self.store_by_cell(swap);
        true
    }

    #[inline]
    fn id(&self, i: usize) -> usize {
        self.ids[i] as usize
    }

    fn dissipative(&self) -> bool {
        !self.rule.is_elastic()
    }
}

impl<R: CollisionRule> Engine for Discs<R> {
    const DIM: usize = 2;

    /// Each disc's position at its own clock, the clocks and the rule's history: everything a
    /// bit-identical continuation needs.
    fn state(&self, _now: f64) -> edmd_core::runner::EngineState {
        edmd_core::runner::EngineState {
            positions: Value::Array(self.in_id_order(|d| json!([d.r.x, d.r.y]))),
            velocities: self.velocities_json(),
            clocks: self.in_id_order(|d| d.t),
            history: self.rule.history().map(|h| {
                if h.len() == self.place.len() {
                    self.place.iter().map(|&k| h[k as usize]).collect()
                } else {
                    h.to_vec()
                }
            }),
        }
    }

    fn wall_names(&self) -> &'static [&'static str] {
        &WALL_NAMES
    }

    fn positions_json(&self, t: f64) -> Value {
        Value::Array(self.in_id_order(|d| {
            let r = d.position_at(t);
            json!([r.x, r.y])
        }))
    }

    fn velocities_json(&self) -> Value {
        Value::Array(self.in_id_order(|d| json!([d.v.x, d.v.y])))
    }

    fn frame(&self, t: f64, f: &mut edmd_core::output::Frame) {
        let n = self.discs.len();
        f.dimension = 2;
        f.positions.clear();
        f.velocities.clear();
        for &k in &self.place {
            let d = &self.discs[k as usize];
            let r = self.domain.wrap(d.position_at(t));
            f.positions.push([r.x, r.y, 0.0]);
            f.velocities.push([d.v.x, d.v.y, 0.0]);
        }
        f.radii.clear();
        f.radii.resize(n, self.radius);
        f.box_lengths = [self.domain.size[0], self.domain.size[1], 1.0];
        let walls = |a: usize| self.domain.boundary[a] == Boundary::Walls;
        f.periodic = [!walls(0), !walls(1), false];
        f.walls = [[walls(0); 2], [walls(1); 2], [false; 2]];
    }

    /// `area_fraction`; `pressure` from the collisional virial over the accessible area,
    /// P A = ⟨K⟩ + Σ r_ij·Δp_i / (2t) (exact on average in a periodic box, and between walls with
    /// A = Π (L − 2R)); `pressure_walls` from the mean normal force on the walls over the length
    /// the centres can reach along them; `compressibility` Z = P A / (N T) with T = ⟨K⟩ / N.
    fn observables(&self, tally: &Tally, out: &mut Map<String, Value>) {
        out.insert("area_fraction".into(), json!(self.area_fraction()));
        let t = tally.elapsed.value();
        let n = self.discs.len() as f64;
        if t <= 0.0 || n == 0.0 {
            return;
        }
        let k = tally.mean_kinetic();
        let area = self.domain.accessible_area(self.radius);
        let pa = k + tally.pair_virial.value() / (2.0 * t);
        out.insert("pressure".into(), json!(pa / area));
        if k > 0.0 {
            out.insert("compressibility".into(), json!(pa / k));
        }
        let mut sum = 0.0;
        let mut walls = 0;
        for a in 0..2 {
            if self.domain.boundary[a] == Boundary::Walls {
                let along = self.domain.accessible_length(1 - a, self.radius);
                let f = (tally.wall_impulse[2 * a].value() + tally.wall_impulse[2 * a + 1].value())
                    / (2.0 * t);
                sum += f / along;
                walls += 1;
            }
        }
        if walls > 0 {
            out.insert("pressure_walls".into(), json!(sum / f64::from(walls)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;

    /// A batch of random candidates around a disc at the origin: most near contact, some
    /// overlapping, some with the disc's own velocity (no relative motion), some exactly on
    /// top of it (the disc meeting itself), on clocks before and after the disc's.
    fn random_batch(rng: &mut edmd_core::init::Rng) -> (Disc, Batch) {
        let mut me = Particle::new(
            Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5),
            Vec2::new(
                rng.random::<f64>() * 4.0 - 2.0,
                rng.random::<f64>() * 4.0 - 2.0,
            ),
        );
        me.t = rng.random::<f64>();
        let mut batch = Batch::default();
        for k in 0..BATCH {
            let mut d = Particle::new(
                Vec2::new(
                    rng.random::<f64>() * 6.0 - 3.0,
                    rng.random::<f64>() * 6.0 - 3.0,
                ),
                Vec2::new(
                    rng.random::<f64>() * 4.0 - 2.0,
                    rng.random::<f64>() * 4.0 - 2.0,
                ),
            );
            d.t = rng.random::<f64>();
            let mut shift = [0.0, 0.0];
            match k % 5 {
                0 => d.v = me.v,
                1 => d = me,
                // Seen through a periodic image: stored a box length away.
                2 => {
                    shift = [[-30.0, 30.0][rng.random_range(0..2)], 0.0];
                    d.r.x -= shift[0];
                }
                3 => {
                    shift = [[-30.0, 30.0][rng.random_range(0..2)], 30.0];
                    d.r -= Vec2::new(shift[0], shift[1]);
                }
                _ => {}
            }
            let [sx, sy] = shift;
            batch.put(k, &d, sx, sy, k as u32);
        }
        (me, batch)
    }

    /// A restart whose velocities are fewer than its positions is an error naming them, not
    /// a panic when the discs are built.
    #[test]
    fn a_restart_with_too_few_velocities_is_an_error_naming_them() {
        let system = System {
            domain: crate::Domain::walls(20.0, 10.0),
            radius: 1.0,
            mass: 1.0,
            positions: vec![Vec2::new(5.0, 5.0), Vec2::new(9.0, 5.0)],
            velocities: vec![Vec2::new(1.0, 0.0)],
        };
        let err = Discs::restored(&system, edmd_core::Elastic, &[0.0, 0.0], 0.0)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("velocities"), "{err}");
    }

    /// On a processor without AVX2 both calls run the baseline build, and this holds
    /// trivially; CI's machine has AVX2.
    #[test]
    fn both_builds_of_the_pair_arithmetic_give_the_same_bits() {
        let mut rng = edmd_core::init::rng(11);
        let mut met = 0;
        for _ in 0..2000 {
            let (me, batch) = random_batch(&mut rng);
            let (mut a, mut b) = (Worked::default(), Worked::default());
            // The build the processor picks, and the baseline one.
            let picked = work_out(&batch.put, &me, 2.0, GROUPS, &mut a);
            let baseline = work_out_with(&batch.put, &me, 2.0, GROUPS, &mut b);
            assert_eq!(picked, baseline);
            met += picked.count_ones();
            for (x, y) in [
                (&a.t0, &b.t0),
                (&a.b, &b.b),
                (&a.c, &b.c),
                (&a.disc, &b.disc),
            ] {
                assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits));
            }
        }
        assert!(met > 1000, "too few pairs meet to test anything: {met}");
    }

    #[test]
    fn the_batched_pair_times_are_the_reference_times_to_the_bit() {
        // The reference: `contact_time` of the separation and relative velocity from the
        // lower index to the higher, as the all-pairs scan computes them.
        let mut rng = edmd_core::init::rng(12);
        let mut found = 0;
        for _ in 0..2000 {
            let (me, mut batch) = random_batch(&mut rng);
            let put = batch.put.clone();
            for i in [0, BATCH] {
                let mut got = Vec::new();
                batch.settle(&me, 2.0, BATCH, i, &mut |t, lo, hi| got.push((t, lo, hi)));
                let mut want = Vec::new();
                for k in 0..BATCH {
                    let mut d = Particle::new(
                        Vec2::new(put.x[k], put.y[k]),
                        Vec2::new(put.vx[k], put.vy[k]),
                    );
                    d.t = put.t[k];
                    let shift = Vec2::new(put.sx[k], put.sy[k]);
                    // `i` is the index of `me`: below every candidate, or above.
                    let (lo, hi, s) = if i < k {
                        (&me, &d, shift)
                    } else {
                        (&d, &me, -shift)
                    };
                    let t0 = later(lo.t, hi.t);
                    let sep = (hi.position_at(t0) - lo.position_at(t0)) + s;
                    if let Some(dt) = contact_time(sep, hi.v - lo.v, 2.0) {
                        want.push((t0 + dt, i.min(k), i.max(k)));
                    }
                }
                let bits = |v: &[(f64, usize, usize)]| -> Vec<(u64, usize, usize)> {
                    v.iter().map(|&(t, a, b)| (t.to_bits(), a, b)).collect()
                };
                assert_eq!(bits(&got), bits(&want));
                found += got.len();
            }
        }
        assert!(found > 2000, "too few pairs meet to test anything: {found}");
    }
}
