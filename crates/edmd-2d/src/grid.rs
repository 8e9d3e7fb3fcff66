//! The cell list: the box cut into cells at least one diameter wide, each with a record of its
//! discs, so that a disc's candidate partners are the discs of the 3 × 3 cells around its own
//! and moving a disc between cells is O(1).
//!
//! A cell's record holds up to two discs ([`CellRecord`]); a cell of three or more keeps one of them
//! there and the rest in an intrusive doubly-linked overflow list. A walk copies the record
//! and moves on by the count (two shifts), with no branch on where a list ends — a coin toss
//! per cell in a dense fluid (at φ = 0.6 a cell holds 0, 1 or 2 discs, 0.77 on average):
//! 31.8 → 18.4 simulated mispredictions a collision at 10⁴ discs (docs/performance.md,
//! "Ninth round").
//! Eight bytes a cell keep the memory within the budget at every density (at φ = 0.3 there are
//! 2.6 cells a disc).

use crate::geometry::{Boundary, Domain};
use edmd_core::particle::Particle;
use std::borrow::BorrowMut;

/// "No disc": the end of a list.
pub(crate) const NONE: u32 = u32::MAX;

/// A cell next to a disc's own along one axis and the image shift to add to `x_j − x_i` for
/// a partner `j` in it (0 unless the neighbour lies across a periodic wrap).
pub(crate) type Near = (u32, f64);

/// How an axis of the cell list treats its partners.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AxisMode {
    /// Hard walls: neighbouring cells only, no images.
    Walls,
    /// Periodic with at least 3 cells: the neighbouring cell's wrap fixes the image.
    Cells,
    /// Periodic but too short for 3 cells (2 ≤ L/σ < 3): a single cell, and every pair is
    /// tried with the images −L, 0, +L (like the all-pairs reference).
    Images,
}

/// One axis of the cell list.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axis {
    pub mode: AxisMode,
    /// Number of cells (≥ 1).
    pub n: u32,
    /// Cell side L / n (≥ σ (1 + 10⁻⁹)).
    pub side: f64,
    /// Box side L.
    pub len: f64,
}

/// A safety margin on the cell side: a cell is a little wider than one diameter, so a disc
/// that is a few ulps past a face it has not yet been recorded crossing still finds every
/// partner it can touch.
const SIDE_MARGIN: f64 = 1.0 + 1e-9;

impl Axis {
    fn with_cells(len: f64, boundary: Boundary, n: u32) -> Self {
        let (mode, n) = match boundary {
            Boundary::Walls => (AxisMode::Walls, n.max(1)),
            Boundary::Periodic if n >= 3 => (AxisMode::Cells, n),
            Boundary::Periodic => (AxisMode::Images, 1),
        };
        Self {
            mode,
            n,
            side: len / f64::from(n),
            len,
        }
    }

    /// The cell holding coordinate `x` (clamped into the box).
    #[inline]
    pub fn cell_of(&self, x: f64) -> u32 {
        let c = (x / self.side).floor();
        if c <= 0.0 {
            0
        } else {
            (c as u32).min(self.n - 1)
        }
    }

    /// The cells next to (and including) cell `c` on this axis, each once, each with the image
    /// shift to add to `x_j − x_i` for a disc `j` there and a disc `i` in `c` (`shift(c, c_j)`,
    /// worked out here once per prediction instead of once per cell in the walk).
    #[inline]
    pub fn neighbours(&self, c: u32) -> ([Near; 3], usize) {
        match self.mode {
            AxisMode::Images => ([(0, 0.0); 3], 1),
            AxisMode::Cells => {
                // With n ≥ 3 cells only the two wrapped neighbours are shifted, as `shift` says.
                let below = if c == 0 { -self.len } else { 0.0 };
                let above = if c + 1 == self.n { self.len } else { 0.0 };
                ([(self.down(c), below), (c, 0.0), (self.up(c), above)], 3)
            }
            AxisMode::Walls => {
                let mut out = [(0, 0.0); 3];
                let mut k = 0;
                if c > 0 {
                    out[k].0 = c - 1;
                    k += 1;
                }
                out[k].0 = c;
                k += 1;
                if c + 1 < self.n {
                    out[k].0 = c + 1;
                    k += 1;
                }
                (out, k)
            }
        }
    }

    /// [`Axis::neighbours`] of a cell with a cell of the box on either side: `c − 1`, `c`,
    /// `c + 1`, none shifted (on a periodic axis only the end cells' neighbours wrap).
    /// `None` for an end cell and on an axis of fewer than three cells. Most predictions are
    /// of such cells, and the walk given these arrays knows their length and that nothing is
    /// shifted, with no branch on the mode or the edges.
    #[inline]
    pub fn inner(&self, c: u32) -> Option<[Near; 3]> {
        // `c − 1 < n − 2`, wrapping at c = 0 and saturating for n < 2.
        (c.wrapping_sub(1) < self.n.saturating_sub(2))
            .then(|| [(c - 1, 0.0), (c, 0.0), (c + 1, 0.0)])
    }

    /// The next cell up a periodic axis (a compare, not a `%`: this runs in every prediction).
    #[inline]
    fn up(&self, c: u32) -> u32 {
        if c + 1 == self.n {
            0
        } else {
            c + 1
        }
    }

    /// The next cell down a periodic axis.
    #[inline]
    fn down(&self, c: u32) -> u32 {
        if c == 0 {
            self.n - 1
        } else {
            c - 1
        }
    }

    /// After a disc moved into cell `c` going up (`+1`) or down: the cell that has just become
    /// adjacent, if any, with its image shift (as in [`Axis::neighbours`]).
    #[inline]
    pub fn beyond(&self, c: u32, up: bool) -> Option<Near> {
        match self.mode {
            AxisMode::Images => None,
            AxisMode::Cells => {
                let b = if up { self.up(c) } else { self.down(c) };
                Some((b, self.shift(c, b)))
            }
            AxisMode::Walls => {
                if up {
                    (c + 1 < self.n).then_some((c + 1, 0.0))
                } else {
                    c.checked_sub(1).map(|b| (b, 0.0))
                }
            }
        }
    }

    /// Image shift to add to `x_hi − x_lo` for discs in adjacent cells `c_lo`, `c_hi`
    /// ([`AxisMode::Cells`] only): `−L` if `hi` is the left neighbour across the wrap.
    #[inline]
    pub fn shift(&self, c_lo: u32, c_hi: u32) -> f64 {
        if c_hi > c_lo + 1 {
            -self.len
        } else if c_lo > c_hi + 1 {
            self.len
        } else {
            0.0
        }
    }
}

/// Per-disc cell membership.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Link {
    /// Cell index `cy · nx + cx`.
    pub cell: u32,
    /// Previous disc in the cell's overflow list (the next is the disc's own
    /// [`Particle::link`]); unused for the discs in the cell's record.
    pub prev: u32,
    /// Number of cell crossings so far: validates crossing events.
    pub serial: u32,
    /// The face crossed last (crossing code, see `discs`): tells which cells became adjacent.
    pub face: u8,
}

/// Marks a cell's second word as the head of its overflow list (disc indices stay below
/// 2³¹ − 1, checked when the model is built).
pub(crate) const OVERFLOW: u32 = 1 << 31;

/// A cell's record: `[NONE, NONE]` empty, `[a, NONE]` one disc, `[a, b]` two, and
/// `[a, h | OVERFLOW]` three or more — `a` and the overflow list that `h` heads.
pub(crate) type CellRecord = [u32; 2];

/// The cell list.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    pub axes: [Axis; 2],
    /// Each cell's record.
    pub cells: Vec<CellRecord>,
}

/// Whether a record's second word heads an overflow list.
#[inline]
pub(crate) fn overflows(second: u32) -> bool {
    second != NONE && second & OVERFLOW != 0
}

/// A record's second word as a mark that can be or-ed over many records without a branch: its
/// [`OVERFLOW`] bit is set exactly when the word heads an overflow list (`second + 1`: disc
/// indices stay below 2³¹ − 1, and `NONE + 1` is 0).
#[inline]
pub(crate) fn head_mark(second: u32) -> u32 {
    second.wrapping_add(1)
}

/// The discs a record names in its two words, counted without a branch: a word counts unless
/// it is NONE (bit 31 set). An overflow head has bit 31 set too, so a crowded record counts as
/// its first disc alone (a walk that finds one drops its rows, see [`head_mark`]).
#[inline]
pub(crate) fn in_record(rec: CellRecord) -> usize {
    2 - (rec[0] >> 31) as usize - (rec[1] >> 31) as usize
}

impl Grid {
    /// A grid of cells at least a diameter `sigma` wide (with a tiny margin), at most
    /// `max_cells` in all (so memory stays O(N) in a dilute box).
    pub fn new(domain: &Domain, sigma: f64, max_cells: usize) -> Self {
        let mut n = [0u64; 2];
        for (a, na) in n.iter_mut().enumerate() {
            let k = (domain.size[a] / (sigma * SIDE_MARGIN)).floor();
            *na = if k >= 1.0 { (k as u64).min(1 << 30) } else { 1 };
        }
        let cap = max_cells.max(9) as u64;
        if n[0] * n[1] > cap {
            let f = ((n[0] * n[1]) as f64 / cap as f64).sqrt();
            // (1 + 10⁻¹²): 20 / (20 / 3) is 2.999…, not 3, in floating point; the loop below
            // takes back any cell too many.
            for na in &mut n {
                *na = ((*na as f64 / f * (1.0 + 1e-12)).floor() as u64).max(1);
            }
            while n[0] * n[1] > cap {
                let a = usize::from(n[1] > n[0]);
                n[a] = (n[a] - 1).max(1);
            }
        }
        let axes =
            [0, 1].map(|a| Axis::with_cells(domain.size[a], domain.boundary[a], n[a] as u32));
        let cells = axes[0].n as usize * axes[1].n as usize;
        Self {
            axes,
            cells: vec![[NONE; 2]; cells],
        }
    }

    /// Number of cells along x.
    #[inline]
    pub fn nx(&self) -> u32 {
        self.axes[0].n
    }

    /// The (cx, cy) of a cell index.
    #[inline]
    pub fn split(&self, cell: u32) -> [u32; 2] {
        let nx = self.nx();
        [cell % nx, cell / nx]
    }

    /// The cell index of (cx, cy).
    #[inline]
    pub fn join(&self, c: [u32; 2]) -> u32 {
        c[1] * self.nx() + c[0]
    }

    /// Empties every cell.
    pub fn clear(&mut self) {
        self.cells.fill([NONE; 2]);
    }

    /// Calls `f` with each disc of `cell` (the record's, then the overflow list's).
    #[inline]
    pub fn for_each_in<V, F: FnMut(u32)>(&self, discs: &[Particle<V>], cell: usize, mut f: F) {
        let [a, b] = self.cells[cell];
        if a != NONE {
            f(a);
        }
        if overflows(b) {
            let mut j = b & !OVERFLOW;
            while j != NONE {
                f(j);
                j = discs[j as usize].link;
            }
        } else if b != NONE {
            f(b);
        }
    }

    /// Puts disc `i` into `cell`. `links` holds each disc's [`Link`], alone or inside a
    /// larger per-disc record.
    #[inline]
    pub fn insert<L: BorrowMut<Link>, V>(
        &mut self,
        links: &mut [L],
        discs: &mut [Particle<V>],
        i: u32,
        cell: u32,
    ) {
        links[i as usize].borrow_mut().cell = cell;
        let rec = &mut self.cells[cell as usize];
        let [a, b] = *rec;
        if a == NONE {
            *rec = [i, NONE];
        } else if b == NONE {
            rec[1] = i;
        } else if !overflows(b) {
            // A third disc: `b` and `i` start the overflow list.
            discs[b as usize].link = i;
            links[b as usize].borrow_mut().prev = NONE;
            discs[i as usize].link = NONE;
            links[i as usize].borrow_mut().prev = b;
            rec[1] = b | OVERFLOW;
        } else {
            let h = b & !OVERFLOW;
            discs[i as usize].link = h;
            links[i as usize].borrow_mut().prev = NONE;
            links[h as usize].borrow_mut().prev = i;
            rec[1] = i | OVERFLOW;
        }
    }

    /// Takes disc `i` out of its cell.
    #[inline]
    pub fn remove<L: BorrowMut<Link>, V>(
        &mut self,
        links: &mut [L],
        discs: &mut [Particle<V>],
        i: u32,
    ) {
        let cell = links[i as usize].borrow().cell as usize;
        let [a, b] = self.cells[cell];
        if !overflows(b) {
            // One or two in the record: the other (or nothing) stays.
            self.cells[cell] = if a == i { [b, NONE] } else { [a, NONE] };
            return;
        }
        let mut head = b & !OVERFLOW;
        let mut first = a;
        if a == i {
            // The list's head takes `i`'s place in the record.
            first = head;
            head = discs[head as usize].link;
        } else {
            let (prev, next) = (links[i as usize].borrow().prev, discs[i as usize].link);
            if prev == NONE {
                head = next;
            } else {
                discs[prev as usize].link = next;
            }
            if next != NONE {
                links[next as usize].borrow_mut().prev = prev;
            }
        }
        // The list had at least two discs, so `head` is one.
        self.cells[cell] = if discs[head as usize].link == NONE {
            [first, head]
        } else {
            links[head as usize].borrow_mut().prev = NONE;
            [first, head | OVERFLOW]
        };
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand::Rng as _;

    /// Discs put in and taken out of a few cells at random, crowding some past two: after
    /// every step each cell lists exactly its discs, once each, and its record is in the form
    /// its count calls for (a list only from three discs up).
    #[test]
    fn cell_records_and_overflow_lists_follow_every_insert_and_remove() {
        let mut rng = edmd_core::init::rng(3);
        let mut g = Grid::new(&Domain::periodic(30.0, 30.0), 2.0, 9);
        let cells = g.cells.len();
        let n = 40;
        let mut discs: Vec<Particle<f64>> = (0..n).map(|_| Particle::new(0.0, 0.0)).collect();
        let link = Link {
            cell: 0,
            prev: NONE,
            serial: 0,
            face: 0,
        };
        let mut links = vec![link; n];
        let mut home: Vec<Option<u32>> = vec![None; n];
        let (mut crowded, mut emptied) = (0, 0);
        for _ in 0..20_000 {
            let i = rng.random_range(0..n);
            match home[i] {
                Some(_) if rng.random::<f64>() < 0.5 => {
                    g.remove(&mut links, &mut discs, i as u32);
                    home[i] = None;
                }
                Some(_) => {
                    // A move, as a crossing makes it.
                    g.remove(&mut links, &mut discs, i as u32);
                    let c = rng.random_range(0..cells) as u32;
                    g.insert(&mut links, &mut discs, i as u32, c);
                    home[i] = Some(c);
                }
                None => {
                    let c = rng.random_range(0..cells) as u32;
                    g.insert(&mut links, &mut discs, i as u32, c);
                    home[i] = Some(c);
                }
            }
            for c in 0..cells {
                let mut listed = Vec::new();
                g.for_each_in(&discs, c, |j| listed.push(j));
                listed.sort_unstable();
                let want: Vec<u32> = (0..n as u32)
                    .filter(|&j| home[j as usize] == Some(c as u32))
                    .collect();
                assert_eq!(listed, want, "cell {c}");
                let [a, b] = g.cells[c];
                match want.len() {
                    0 => assert_eq!([a, b], [NONE; 2]),
                    1 => assert_eq!(b, NONE),
                    2 => assert!(a != NONE && b != NONE && !overflows(b)),
                    _ => {
                        assert!(overflows(b));
                        crowded += 1;
                    }
                }
                emptied += usize::from(want.is_empty());
            }
        }
        assert!(crowded > 10_000 && emptied > 2_000, "{crowded} {emptied}");
    }

    #[test]
    fn short_periodic_axes_fall_back_to_one_cell_with_images() {
        let g = Grid::new(&Domain::periodic(5.0, 30.0), 2.0, 1000);
        assert_eq!(g.axes[0].mode, AxisMode::Images);
        assert_eq!(g.axes[0].n, 1);
        assert_eq!(g.axes[1].mode, AxisMode::Cells);
        assert_eq!(
            g.axes[1].n, 14,
            "30 / 2 = 15 would make the side exactly one diameter"
        );
        assert!(g.axes[1].side > 2.0);
    }

    #[test]
    fn the_cell_count_is_capped_in_a_dilute_box() {
        let g = Grid::new(&Domain::walls(1e4, 1e4), 2.0, 100);
        assert!(g.cells.len() <= 100);
        assert!(g.axes[0].side >= 2.0);
    }

    #[test]
    fn adjacent_cells_across_the_wrap_get_the_image_shift() {
        let g = Grid::new(&Domain::periodic(10.0, 10.0), 2.0, 1000);
        let ax = g.axes[0];
        assert_eq!(ax.shift(0, ax.n - 1), -10.0);
        assert_eq!(ax.shift(ax.n - 1, 0), 10.0);
        assert_eq!(ax.shift(1, 2), 0.0);
    }

    #[test]
    fn neighbours_and_the_cell_beyond_carry_the_shift_of_their_pair() {
        // The walk adds these shifts instead of calling `shift`: they must be its bits, for
        // every cell of short and long periodic axes and of a walled one.
        for (len, boundary) in [
            (6.1, Boundary::Periodic),
            (8.1, Boundary::Periodic),
            (21.0, Boundary::Periodic),
            (21.0, Boundary::Walls),
        ] {
            let ax = Axis::with_cells(len, boundary, (len / 2.0) as u32);
            for c in 0..ax.n {
                let (near, k) = ax.neighbours(c);
                let wanted = |cj: u32| {
                    if ax.mode == AxisMode::Cells {
                        ax.shift(c, cj)
                    } else {
                        0.0
                    }
                };
                for &(cj, s) in &near[..k] {
                    assert_eq!(
                        s.to_bits(),
                        wanted(cj).to_bits(),
                        "L = {len}, cell {c} → {cj}"
                    );
                }
                for up in [false, true] {
                    if let Some((cj, s)) = ax.beyond(c, up) {
                        assert_eq!(s.to_bits(), wanted(cj).to_bits(), "L = {len}, beyond {c}");
                        assert!(near[..k].iter().any(|&(n, _)| n == cj));
                    }
                }
            }
        }
    }

    #[test]
    fn the_inner_cells_are_the_neighbours_of_every_cell_away_from_the_ends() {
        // A prediction walks `inner`'s cells instead of `neighbours`' where there are any:
        // they must be the same cells with the same shift bits, and there must be none at an
        // end cell, on an axis of one or two cells, or with images.
        for (len, boundary, cells) in [
            (2.5, Boundary::Periodic, 1),
            (4.5, Boundary::Walls, 1),
            (4.5, Boundary::Walls, 2),
            (6.1, Boundary::Periodic, 3),
            (21.0, Boundary::Periodic, 10),
            (21.0, Boundary::Walls, 10),
        ] {
            let ax = Axis::with_cells(len, boundary, cells);
            let mut inner = 0;
            for c in 0..ax.n {
                let (near, k) = ax.neighbours(c);
                match ax.inner(c) {
                    Some(got) => {
                        inner += 1;
                        assert_eq!(k, 3, "L = {len}, cell {c}");
                        let bits = |v: &[Near]| {
                            v.iter().map(|&(n, s)| (n, s.to_bits())).collect::<Vec<_>>()
                        };
                        assert_eq!(bits(&got), bits(&near[..3]), "L = {len}, cell {c}");
                    }
                    None => assert!(
                        c == 0 || c + 1 == ax.n || ax.n < 3,
                        "L = {len}: cell {c} of {} is inner",
                        ax.n
                    ),
                }
            }
            assert_eq!(inner, ax.n.saturating_sub(2), "L = {len}");
        }
    }
}
