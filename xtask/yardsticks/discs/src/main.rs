//! Lean EDMD yardstick: equal hard discs (radius 1), periodic box, cell list, one event per disc.
use std::time::Instant;

const EMPTY: u32 = u32::MAX;
const INF: f64 = f64::INFINITY;
const SIGMA: f64 = 2.0;
const SIG2: f64 = SIGMA * SIGMA;
const PAIR: u8 = 4; // event kinds 0..3: crossing +x,-x,+y,-y; 4: pair with kept best

#[repr(C, align(64))]
#[derive(Clone, Copy)]
struct Disc {
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    t: f64,
    bt: f64, // kept best pair time (absolute), lower bound for unchanged old neighbours
    cnt: u32,
    bc: u32, // partner's counter at prediction
    bj: u32, // partner
    cx: u16,
    cy: u16,
}
const LANES: usize = 4;
const BRANCHLESS: bool = true;
const PREFETCH: bool = true;
const PF_FAR: u64 = 6;
const PF_MID: u64 = 4;
const PF_NEAR: u64 = 2;
const BATCH: usize = 9 * 4 + 2 * LANES;
/// candidate indices (and image shifts) gathered from the cells, evaluated LANES at a time
struct Batch {
    j: [u32; BATCH],
    sx: [f64; BATCH],
    sy: [f64; BATCH],
}

// ---------------------------------------------------------------- huge-page allocation
extern "C" {
    fn madvise(addr: *mut u8, len: usize, advice: i32) -> i32;
}
fn big_vec<T: Copy>(n: usize, init: T) -> Vec<T> {
    let bytes = n * std::mem::size_of::<T>();
    if bytes < (4 << 20) {
        return vec![init; n];
    }
    unsafe {
        let layout = std::alloc::Layout::from_size_align(bytes, 2 << 20).unwrap();
        let p = std::alloc::alloc(layout);
        assert!(!p.is_null());
        madvise(p, (bytes + (2 << 20) - 1) & !((2 << 20) - 1), 14); // MADV_HUGEPAGE
        let p = p as *mut T;
        for k in 0..n {
            p.add(k).write(init);
        }
        // Vec::from_raw_parts with a different alignment than T's is UB for dealloc; we leak instead.
        let v = Vec::from_raw_parts(p, n, n);
        v
    }
}

// ---------------------------------------------------------------- queues
trait Queue {
    fn build(n: usize, times: &[f64], w: f64, nbf: f64) -> Self;
    fn update(&mut self, i: u32, t: f64);
    fn min(&mut self) -> (u32, f64);
    fn stats(&self) -> String {
        String::new()
    }
    /// first entry of the bucket `ahead` buckets after the current one (for prefetching)
    #[inline(always)]
    fn first_ahead(&self, _ahead: u64) -> u32 {
        EMPTY
    }
}

/// Calendar queue (Brown style): ring of 2^k buckets, each an intrusive circular doubly linked
/// list with a sentinel node N+b; an entry is due in the current bucket if floor(t/w) <= cur.
struct Calendar {
    n: u32,
    nodes: Vec<Node>,
    mask: u64,
    inv_w: f64,
    cur: u64,
    topf: f64,
}
#[derive(Clone, Copy)]
struct Node {
    t: f64,
    next: u32,
    prev: u32,
}
impl Calendar {
    #[inline(always)]
    fn link(&mut self, i: u32, t: f64) {
        let mut s = (t * self.inv_w) as u64;
        if s < self.cur {
            s = self.cur;
        }
        let h = self.n + (s & self.mask) as u32;
        let nx = self.nodes[h as usize].next;
        self.nodes[i as usize] = Node { t, next: nx, prev: h };
        self.nodes[nx as usize].prev = i;
        self.nodes[h as usize].next = i;
    }
    #[inline(always)]
    fn unlink(&mut self, i: u32) {
        let Node { next, prev, .. } = self.nodes[i as usize];
        self.nodes[prev as usize].next = next;
        self.nodes[next as usize].prev = prev;
    }
}
impl Queue for Calendar {
    #[inline(always)]
    fn first_ahead(&self, ahead: u64) -> u32 {
        let h = self.n + ((self.cur + ahead) & self.mask) as u32;
        let j = self.nodes[h as usize].next;
        if j >= self.n { EMPTY } else { j }
    }
    fn build(n: usize, times: &[f64], w: f64, nbf: f64) -> Self {
        let nb = ((nbf * n as f64) as usize).max(16).next_power_of_two();
        let mut nodes = big_vec(n + nb, Node { t: 0.0, next: 0, prev: 0 });
        for b in 0..nb {
            let h = (n + b) as u32;
            nodes[n + b] = Node { t: INF, next: h, prev: h };
        }
        let tmin = times.iter().cloned().fold(INF, f64::min);
        let cur = (tmin / w) as u64;
        let mut q = Calendar { n: n as u32, nodes, mask: nb as u64 - 1, inv_w: 1.0 / w, cur, topf: (cur + 1) as f64 };
        for (i, &t) in times.iter().enumerate() {
            q.link(i as u32, t);
        }
        q
    }
    #[inline(always)]
    fn update(&mut self, i: u32, t: f64) {
        self.unlink(i);
        self.link(i, t);
    }
    #[inline(always)]
    fn min(&mut self) -> (u32, f64) {
        let mut laps = 0u64;
        loop {
            let h = self.n + (self.cur & self.mask) as u32;
            let mut j = self.nodes[h as usize].next;
            let mut best = EMPTY;
            let mut bt = INF;
            while j != h {
                let nd = self.nodes[j as usize];
                if nd.t < bt && nd.t * self.inv_w < self.topf {
                    bt = nd.t;
                    best = j;
                }
                j = nd.next;
            }
            if best != EMPTY {
                return (best, bt);
            }
            self.cur += 1;
            self.topf = (self.cur + 1) as f64;
            laps += 1;
            if laps > self.mask + 1 {
                // a whole empty lap: jump to the global minimum
                let mut m = INF;
                for k in 0..self.n as usize {
                    m = m.min(self.nodes[k].t);
                }
                self.cur = (m * self.inv_w) as u64;
                self.topf = (self.cur + 1) as f64;
                laps = 0;
            }
        }
    }
}

/// Calendar queue with fixed-capacity buckets: each bucket holds CAP (time, disc) slots in
/// one block; a full bucket spills into a small overflow list. Pop: branchless minimum over the
/// current bucket's slots that are due this lap (floor(t/w) <= cur).
#[derive(Clone, Copy)]
#[repr(C, align(16))]
struct Bucket<const CAP: usize> {
    t: [f64; CAP],
    id: [u32; CAP],
}
struct SlotCal<const CAP: usize> {
    b: Vec<Bucket<CAP>>,
    pos: Vec<u32>, // bucket*CAP+slot, or OVF
    ovf: Vec<u32>,
    ovt: Vec<f64>, // times of overflow entries, by disc
    mask: u64,
    inv_w: f64,
    cur: u64,
    topf: f64,
    nb: usize,
}
const OVF: u32 = u32::MAX;
const NOID: u32 = u32::MAX;
impl<const CAP: usize> SlotCal<CAP> {
    #[inline(always)]
    fn link(&mut self, i: u32, t: f64) {
        let mut s = (t * self.inv_w) as u64;
        if s < self.cur {
            s = self.cur;
        }
        let bi = (s & self.mask) as usize;
        let bk = unsafe { self.b.get_unchecked_mut(bi) };
        let mut free = 0u32;
        for k in 0..CAP {
            free |= ((bk.id[k] == NOID) as u32) << k;
        }
        if free != 0 {
            let k = free.trailing_zeros() as usize;
            bk.t[k] = t;
            bk.id[k] = i;
            self.pos[i as usize] = (bi * CAP + k) as u32;
        } else {
            self.pos[i as usize] = OVF;
            self.ovt[i as usize] = t;
            self.ovf.push(i);
        }
    }
    #[inline(always)]
    fn unlink(&mut self, i: u32) {
        let p = self.pos[i as usize];
        if p != OVF {
            let bk = unsafe { self.b.get_unchecked_mut(p as usize / CAP) };
            bk.t[p as usize % CAP] = INF;
            bk.id[p as usize % CAP] = NOID;
        } else {
            let k = self.ovf.iter().position(|&x| x == i).unwrap();
            self.ovf.swap_remove(k);
        }
    }
}
impl<const CAP: usize> Queue for SlotCal<CAP> {
    fn stats(&self) -> String {
        let mut occ = 0;
        for bk in &self.b { for k in 0..CAP { if bk.id[k] != NOID { occ += 1; } } }
        let front: usize = (0..64).map(|d| { let bk = &self.b[((self.cur + d) & self.mask) as usize]; (0..CAP).filter(|&k| bk.id[k] != NOID).count() }).sum();
        format!("ovf {} inbuckets {} front64 {} cur {}", self.ovf.len(), occ, front, self.cur)
    }
    fn build(n: usize, times: &[f64], w: f64, nbf: f64) -> Self {
        let nb = ((nbf * n as f64) as usize).max(16).next_power_of_two();
        let b = big_vec(nb, Bucket { t: [INF; CAP], id: [NOID; CAP] });
        let tmin = times.iter().cloned().fold(INF, f64::min);
        let cur = (tmin / w) as u64;
        let mut q = SlotCal { b, pos: vec![0; n], ovf: Vec::with_capacity(1024), ovt: vec![INF; n], mask: nb as u64 - 1, inv_w: 1.0 / w, cur, topf: (cur + 1) as f64, nb };
        for (i, &t) in times.iter().enumerate() {
            q.link(i as u32, t);
        }
        q
    }
    #[inline(always)]
    fn update(&mut self, i: u32, t: f64) {
        self.unlink(i);
        self.link(i, t);
    }
    #[inline(always)]
    fn min(&mut self) -> (u32, f64) {
        let mut laps = 0usize;
        loop {
            let bk = unsafe { self.b.get_unchecked((self.cur & self.mask) as usize) };
            let mut bt = INF;
            let mut bi = NOID;
            for k in 0..CAP {
                let t = bk.t[k];
                let ok = t < bt && t * self.inv_w < self.topf;
                bt = if ok { t } else { bt };
                bi = if ok { bk.id[k] } else { bi };
            }
            if !self.ovf.is_empty() {
                for &j in &self.ovf {
                    let t = self.ovt[j as usize];
                    if t < bt && t * self.inv_w < self.topf {
                        bt = t;
                        bi = j;
                    }
                }
            }
            if bi != NOID {
                return (bi, bt);
            }
            self.cur += 1;
            self.topf = (self.cur + 1) as f64;
            laps += 1;
            if laps > self.nb {
                let mut m = INF;
                for bk in &self.b {
                    for k in 0..CAP {
                        m = m.min(bk.t[k]);
                    }
                }
                for &j in &self.ovf {
                    m = m.min(self.ovt[j as usize]);
                }
                self.cur = (m * self.inv_w) as u64;
                self.topf = (self.cur + 1) as f64;
                laps = 0;
            }
        }
    }
}

/// 4-ary min-heap, one entry per disc, position index.
struct Heap4 {
    h: Vec<(f64, u32)>,
    pos: Vec<u32>,
}
impl Heap4 {
    #[inline(always)]
    fn up(&mut self, mut k: usize) {
        let e = self.h[k];
        while k > 0 {
            let p = (k - 1) >> 2;
            if self.h[p].0 <= e.0 {
                break;
            }
            self.h[k] = self.h[p];
            self.pos[self.h[k].1 as usize] = k as u32;
            k = p;
        }
        self.h[k] = e;
        self.pos[e.1 as usize] = k as u32;
    }
    #[inline(always)]
    fn down(&mut self, mut k: usize) {
        let n = self.h.len();
        let e = self.h[k];
        loop {
            let c = 4 * k + 1;
            if c >= n {
                break;
            }
            let mut m = c;
            let mut mt = self.h[c].0;
            let end = (c + 4).min(n);
            for q in c + 1..end {
                let t = self.h[q].0;
                if t < mt {
                    mt = t;
                    m = q;
                }
            }
            if mt >= e.0 {
                break;
            }
            self.h[k] = self.h[m];
            self.pos[self.h[k].1 as usize] = k as u32;
            k = m;
        }
        self.h[k] = e;
        self.pos[e.1 as usize] = k as u32;
    }
}
impl Queue for Heap4 {
    fn build(n: usize, times: &[f64], _w: f64, _nbf: f64) -> Self {
        let mut q = Heap4 { h: Vec::with_capacity(n), pos: vec![0; n] };
        for i in 0..n {
            q.h.push((times[i], i as u32));
            let k = q.h.len() - 1;
            q.up(k);
        }
        q
    }
    #[inline(always)]
    fn update(&mut self, i: u32, t: f64) {
        let k = self.pos[i as usize] as usize;
        let old = self.h[k].0;
        self.h[k].0 = t;
        if t < old {
            self.up(k)
        } else {
            self.down(k)
        }
    }
    #[inline(always)]
    fn min(&mut self) -> (u32, f64) {
        (self.h[0].1, self.h[0].0)
    }
}

// ---------------------------------------------------------------- simulation
struct Sim<Q: Queue> {
    d: Vec<Disc>,
    cells: Vec<[u32; 4]>,
    kind: Vec<u8>,
    q: Q,
    ncx: i32,
    ncy: i32,
    wx: f64,
    wy: f64,
    lx: f64,
    ly: f64,
    none: u32,
    now: f64,
    ncoll: u64,
    ncross: u64,
    nstale: u64,
}

#[inline(always)]
fn pair_time(dj: &Disc, now: f64, xi: f64, yi: f64, vxi: f64, vyi: f64, sx: f64, sy: f64, best: f64) -> f64 {
    let dt = now - dj.t;
    let rx = dj.x + dj.vx * dt - xi + sx;
    let ry = dj.y + dj.vy * dt - yi + sy;
    let vx = dj.vx - vxi;
    let vy = dj.vy - vyi;
    let b = rx * vx + ry * vy;
    if b >= 0.0 {
        return INF;
    }
    let c = rx * rx + ry * ry - SIG2;
    // t >= c / (-2b): skip without sqrt when that bound is already no better
    if c >= -2.0 * b * best {
        return INF;
    }
    let v2 = vx * vx + vy * vy;
    let disc = b * b - v2 * c;
    if disc <= 0.0 {
        return INF;
    }
    (c / (disc.sqrt() - b)).max(0.0)
}

impl<Q: Queue> Sim<Q> {
    #[inline(always)]
    fn advance(&mut self, i: usize) {
        let now = self.now;
        let d = &mut self.d[i];
        let dt = now - d.t;
        d.x += d.vx * dt;
        d.y += d.vy * dt;
        d.t = now;
    }

    /// best pair (relative time, partner) of disc i (at now) among the cells (cx+ox, cy+oy) listed
    #[inline(always)]
    fn scan(&self, i: usize, offs: &[(i32, i32)], best: &mut (f64, u32)) {
        if BRANCHLESS {
            let (cx, cy) = (self.d[i].cx as i32, self.d[i].cy as i32);
            if cx >= 1 && cy >= 1 && cx < self.ncx - 1 && cy < self.ncy - 1 {
                self.scan_batch::<false>(i, offs, best)
            } else {
                self.scan_batch::<true>(i, offs, best)
            }
        } else {
            self.scan_scalar(i, offs, best)
        }
    }

    #[inline(always)]
    fn scan_batch<const SHIFTED: bool>(&self, i: usize, offs: &[(i32, i32)], best: &mut (f64, u32)) {
        let di = &self.d[i];
        let (xi, yi, vxi, vyi) = (di.x, di.y, di.vx, di.vy);
        let (cx, cy) = (di.cx as i32, di.cy as i32);
        let now = self.now;
        let none = self.none;
        #[allow(invalid_value)]
        let mut b: Batch = unsafe { std::mem::MaybeUninit::uninit().assume_init() };
        let mut n = 0usize;
        let cells = &self.cells[..];
        for &(ox, oy) in offs {
            let mut col = cx + ox;
            let mut row = cy + oy;
            let (mut sx, mut sy) = (0.0, 0.0);
            if SHIFTED {
                if col < 0 {
                    col += self.ncx;
                    sx = -self.lx;
                } else if col >= self.ncx {
                    col -= self.ncx;
                    sx = self.lx;
                }
                if row < 0 {
                    row += self.ncy;
                    sy = -self.ly;
                } else if row >= self.ncy {
                    row -= self.ncy;
                    sy = self.ly;
                }
            }
            let rec = unsafe { *cells.get_unchecked((row * self.ncx + col) as usize) };
            let cnt = (rec[0] != none) as usize + (rec[1] != none) as usize + (rec[2] != none) as usize + (rec[3] != none) as usize;
            unsafe {
                let dst = b.j.as_mut_ptr().add(n) as *mut [u32; 4];
                dst.write_unaligned(rec);
                if SHIFTED {
                    (b.sx.as_mut_ptr().add(n) as *mut [f64; 4]).write_unaligned([sx; 4]);
                    (b.sy.as_mut_ptr().add(n) as *mut [f64; 4]).write_unaligned([sy; 4]);
                }
            }
            n += cnt;
        }
        // pad to a multiple of LANES with the dummy disc (NaN position: never meets)
        unsafe {
            (b.j.as_mut_ptr().add(n) as *mut [u32; 4]).write_unaligned([none; 4]);
        }
        let d = &self.d[..];
        let mut bt = [INF; LANES];
        let mut bk = [0u32; LANES];
        let mut k = 0;
        while k < n {
            let mut tt = [0.0f64; LANES];
            for l in 0..LANES {
                let dj = unsafe { d.get_unchecked(*b.j.get_unchecked(k + l) as usize) };
                let dt = now - dj.t;
                let (sx, sy) = if SHIFTED { (b.sx[k + l], b.sy[k + l]) } else { (0.0, 0.0) };
                let rx = dj.x + dj.vx * dt - xi + sx;
                let ry = dj.y + dj.vy * dt - yi + sy;
                let vx = dj.vx - vxi;
                let vy = dj.vy - vyi;
                let bb = rx * vx + ry * vy;
                let c = rx * rx + ry * ry - SIG2;
                let v2 = vx * vx + vy * vy;
                let disc = bb * bb - v2 * c;
                let t = (c / (disc.sqrt() - bb)).max(0.0);
                tt[l] = if bb < 0.0 && disc > 0.0 { t } else { INF };
            }
            for l in 0..LANES {
                let better = tt[l] < bt[l];
                bt[l] = if better { tt[l] } else { bt[l] };
                bk[l] = if better { (k + l) as u32 } else { bk[l] };
            }
            k += LANES;
        }
        // branchless horizontal minimum
        let (mut t0, mut k0) = (bt[0], bk[0]);
        for l in 1..LANES {
            let better = bt[l] < t0;
            t0 = if better { bt[l] } else { t0 };
            k0 = if better { bk[l] } else { k0 };
        }
        let j0 = b.j[k0 as usize];
        let better = t0 < best.0;
        best.0 = if better { t0 } else { best.0 };
        best.1 = if better { j0 } else { best.1 };
    }

    #[inline(always)]
    fn scan_scalar(&self, i: usize, offs: &[(i32, i32)], best: &mut (f64, u32)) {
        let di = &self.d[i];
        let (xi, yi, vxi, vyi) = (di.x, di.y, di.vx, di.vy);
        let (cx, cy) = (di.cx as i32, di.cy as i32);
        let now = self.now;
        for &(ox, oy) in offs {
            let mut col = cx + ox;
            let mut sx = 0.0;
            if col < 0 {
                col += self.ncx;
                sx = -self.lx;
            } else if col >= self.ncx {
                col -= self.ncx;
                sx = self.lx;
            }
            let mut row = cy + oy;
            let mut sy = 0.0;
            if row < 0 {
                row += self.ncy;
                sy = -self.ly;
            } else if row >= self.ncy {
                row -= self.ncy;
                sy = self.ly;
            }
            let cell = unsafe { self.cells.get_unchecked((row * self.ncx + col) as usize) };
            for &j in cell {
                if j == self.none {
                    break;
                }
                if j as usize == i {
                    continue;
                }
                let dj = unsafe { self.d.get_unchecked(j as usize) };
                let t = pair_time(dj, now, xi, yi, vxi, vyi, sx, sy, best.0);
                if t < best.0 {
                    *best = (t, j);
                }
            }
        }
    }

    /// relative time and direction of disc i's next cell crossing
    #[inline(always)]
    fn crossing(&self, i: usize) -> (f64, u8) {
        let d = &self.d[i];
        // branchless: the face ahead on each axis (a velocity of exactly 0 gives +-inf)
        let px = d.vx > 0.0;
        let py = d.vy > 0.0;
        let fx = (d.cx as f64 + if px { 1.0 } else { 0.0 }) * self.wx;
        let fy = (d.cy as f64 + if py { 1.0 } else { 0.0 }) * self.wy;
        let tx = ((fx - d.x) / d.vx).max(0.0);
        let ty = ((fy - d.y) / d.vy).max(0.0);
        let kx = (!px) as u8;
        let ky = 2 + (!py) as u8;
        let xfirst = tx < ty;
        (if xfirst { tx } else { ty }, if xfirst { kx } else { ky })
    }

    #[inline(always)]
    fn schedule(&mut self, i: usize) {
        let (tc, k) = self.crossing(i);
        let tc = self.now + tc;
        let bt = self.d[i].bt;
        if bt <= tc {
            self.kind[i] = PAIR;
            self.q.update(i as u32, bt);
        } else {
            self.kind[i] = k;
            self.q.update(i as u32, tc);
        }
    }

    fn set_best(&mut self, i: usize, best: (f64, u32)) {
        if best.1 == EMPTY {
            self.d[i].bt = INF;
            self.d[i].bj = EMPTY;
        } else {
            let c = self.d[best.1 as usize].cnt;
            let d = &mut self.d[i];
            d.bt = self.now + best.0;
            d.bj = best.1;
            d.bc = c;
        }
    }

    #[inline(always)]
    fn predict_full(&mut self, i: usize) {
        const ALL: [(i32, i32); 9] = [(-1, -1), (0, -1), (1, -1), (-1, 0), (0, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];
        let mut best = (INF, EMPTY);
        self.scan(i, &ALL, &mut best);
        self.set_best(i, best);
        self.schedule(i);
    }

    fn cell_remove(&mut self, c: usize, i: u32) {
        let none = self.none;
        let cell = &mut self.cells[c];
        let mut last = 3;
        while cell[last] == none {
            last -= 1;
        }
        let mut k = 0;
        while cell[k] != i {
            k += 1;
        }
        cell[k] = cell[last];
        cell[last] = none;
    }
    fn cell_insert(&mut self, c: usize, i: u32) {
        let none = self.none;
        let cell = &mut self.cells[c];
        let mut k = 0;
        while cell[k] != none {
            k += 1; // panics (abort) if a cell ever held 5 discs
        }
        cell[k] = i;
    }

    fn cross(&mut self, i: usize, k: u8) {
        self.ncross += 1;
        self.advance(i);
        let (ncx, ncy) = (self.ncx, self.ncy);
        let d = &mut self.d[i];
        let old = d.cy as usize * ncx as usize + d.cx as usize;
        let offs: [(i32, i32); 3];
        match k {
            0 => {
                if d.cx as i32 == ncx - 1 {
                    d.cx = 0;
                    d.x -= self.lx;
                } else {
                    d.cx += 1;
                }
                offs = [(1, -1), (1, 0), (1, 1)];
            }
            1 => {
                if d.cx == 0 {
                    d.cx = (ncx - 1) as u16;
                    d.x += self.lx;
                } else {
                    d.cx -= 1;
                }
                offs = [(-1, -1), (-1, 0), (-1, 1)];
            }
            2 => {
                if d.cy as i32 == ncy - 1 {
                    d.cy = 0;
                    d.y -= self.ly;
                } else {
                    d.cy += 1;
                }
                offs = [(-1, 1), (0, 1), (1, 1)];
            }
            _ => {
                if d.cy == 0 {
                    d.cy = (ncy - 1) as u16;
                    d.y += self.ly;
                } else {
                    d.cy -= 1;
                }
                offs = [(-1, -1), (0, -1), (1, -1)];
            }
        }
        let new = d.cy as usize * ncx as usize + d.cx as usize;
        self.cell_remove(old, i as u32);
        self.cell_insert(new, i as u32);
        let mut best = (INF, EMPTY);
        self.scan(i, &offs, &mut best);
        if best.1 != EMPTY && self.now + best.0 < self.d[i].bt {
            self.set_best(i, best);
        }
        self.schedule(i);
    }

    fn collide(&mut self, i: usize, j: usize) {
        self.ncoll += 1;
        self.advance(i);
        self.advance(j);
        let (a, b) = (self.d[i], self.d[j]);
        let mut rx = b.x - a.x;
        let mut ry = b.y - a.y;
        if rx > 0.5 * self.lx {
            rx -= self.lx
        } else if rx < -0.5 * self.lx {
            rx += self.lx
        }
        if ry > 0.5 * self.ly {
            ry -= self.ly
        } else if ry < -0.5 * self.ly {
            ry += self.ly
        }
        let bb = rx * (b.vx - a.vx) + ry * (b.vy - a.vy);
        let f = bb / (rx * rx + ry * ry);
        let (px, py) = (f * rx, f * ry);
        let di = &mut self.d[i];
        di.vx += px;
        di.vy += py;
        di.cnt += 1;
        let dj = &mut self.d[j];
        dj.vx -= px;
        dj.vy -= py;
        dj.cnt += 1;
        self.predict_full(i);
        self.predict_full(j);
    }

    #[inline(always)]
    fn prefetch(&self) {
        #[inline(always)]
        fn pf<T>(p: &T) {
            unsafe { std::arch::x86_64::_mm_prefetch(p as *const T as *const i8, std::arch::x86_64::_MM_HINT_T0) }
        }
        let far = self.q.first_ahead(PF_FAR);
        if far != EMPTY {
            pf(&self.d[far as usize]);
        }
        let mid = self.q.first_ahead(PF_MID);
        if mid != EMPTY {
            let dm = &self.d[mid as usize];
            pf(&self.d[dm.bj.min(self.none) as usize]);
            let (cx, cy) = (dm.cx as i32, dm.cy as i32);
            if cx >= 1 && cy >= 1 && cx < self.ncx - 1 && cy < self.ncy - 1 {
                for oy in -1..=1 {
                    let c = ((cy + oy) * self.ncx + cx) as usize;
                    pf(&self.cells[c - 1]);
                    pf(&self.cells[c + 1]);
                }
            }
        }
        let near = self.q.first_ahead(PF_NEAR);
        if near != EMPTY {
            let dn = &self.d[near as usize];
            let (cx, cy) = (dn.cx as i32, dn.cy as i32);
            if cx >= 1 && cy >= 1 && cx < self.ncx - 1 && cy < self.ncy - 1 {
                for oy in -1..=1 {
                    let c = ((cy + oy) * self.ncx + cx) as usize;
                    for cc in c - 1..=c + 1 {
                        for &j in &self.cells[cc] {
                            pf(&self.d[j as usize]);
                        }
                    }
                }
            }
        }
    }

    #[inline(always)]
    fn step(&mut self) {
        if PREFETCH && self.none >= 100_000 {
            self.prefetch();
        }
        let (i, t) = self.q.min();
        let i = i as usize;
        self.now = t;
        let k = self.kind[i];
        if k == PAIR {
            let j = self.d[i].bj as usize;
            if self.d[j].cnt == self.d[i].bc {
                self.collide(i, j);
            } else {
                self.nstale += 1;
                self.advance(i);
                self.predict_full(i);
            }
        } else {
            self.cross(i, k);
        }
    }

    fn run_collisions(&mut self, k: u64) {
        let target = self.ncoll + k;
        while self.ncoll < target {
            self.step();
        }
    }

    fn rebuild_queue(&mut self, w: f64, nbf: f64) {
        let n = self.none as usize;
        let mut times = vec![0.0; n];
        for i in 0..n {
            times[i] = if self.kind[i] == PAIR { self.d[i].bt } else { self.now + self.crossing_abs(i) };
        }
        self.q = Q::build(n, &times, w, nbf);
    }
    fn crossing_abs(&self, i: usize) -> f64 {
        let dt = self.now - self.d[i].t;
        // crossing computed from the stored position at d.t, expressed from now
        self.crossing(i).0 - dt
    }

    fn kinetic(&self) -> f64 {
        self.d[..self.none as usize].iter().map(|d| 0.5 * (d.vx * d.vx + d.vy * d.vy)).sum()
    }
    fn momentum(&self) -> (f64, f64) {
        self.d[..self.none as usize].iter().fold((0.0, 0.0), |a, d| (a.0 + d.vx, a.1 + d.vy))
    }
    /// all discs to now; min pair distance over neighbouring cells; discs outside their cells
    fn check(&mut self) -> (f64, usize) {
        for i in 0..self.none as usize {
            self.advance(i);
        }
        let mut misplaced = 0;
        for d in &self.d[..self.none as usize] {
            let tol = 1e-9;
            if d.x < d.cx as f64 * self.wx - tol
                || d.x > (d.cx as f64 + 1.0) * self.wx + tol
                || d.y < d.cy as f64 * self.wy - tol
                || d.y > (d.cy as f64 + 1.0) * self.wy + tol
            {
                misplaced += 1;
            }
        }
        let mut dmin2 = INF;
        for i in 0..self.none as usize {
            let di = self.d[i];
            for oy in -1..=1 {
                for ox in -1..=1 {
                    let mut col = di.cx as i32 + ox;
                    let mut row = di.cy as i32 + oy;
                    let mut sx = 0.0;
                    let mut sy = 0.0;
                    if col < 0 { col += self.ncx; sx = -self.lx; } else if col >= self.ncx { col -= self.ncx; sx = self.lx; }
                    if row < 0 { row += self.ncy; sy = -self.ly; } else if row >= self.ncy { row -= self.ncy; sy = self.ly; }
                    for &j in &self.cells[(row * self.ncx + col) as usize] {
                        if j == self.none { break; }
                        if j as usize == i { continue; }
                        let dj = self.d[j as usize];
                        let rx = dj.x - di.x + sx;
                        let ry = dj.y - di.y + sy;
                        dmin2 = dmin2.min(rx * rx + ry * ry);
                    }
                }
            }
        }
        (dmin2.sqrt(), misplaced)
    }
}

// ---------------------------------------------------------------- initial state (as edmd's hexagonal_fluid, periodic)
fn hex_box(n: usize, phi: f64) -> (f64, f64, usize, usize) {
    let area = n as f64 * std::f64::consts::PI / phi;
    let s32 = 0.866_025_403_784_438_6;
    let mut best: Option<(bool, usize, f64, f64, f64)> = None;
    for ny in (2..=n).step_by(2) {
        let nx = n.div_ceil(ny);
        let (alpha, beta) = (nx as f64, ny as f64 * s32);
        let a = (area / (alpha * beta)).sqrt();
        let (lx, ly) = (alpha * a, beta * a);
        let aspect = (ly / lx).ln().abs();
        if aspect > std::f64::consts::LN_2 {
            continue;
        }
        let key = (a >= 2.0, nx * ny - n, aspect, lx, ly);
        let better = match &best {
            None => true,
            Some(b) => (key.0 && !b.0) || (key.0 == b.0 && (key.1 < b.1 || (key.1 == b.1 && key.2 < b.2))),
        };
        if better {
            best = Some(key);
        }
    }
    let b = best.unwrap();
    // lattice rows: of all row counts the one whose closest sites are farthest apart
    let (lx, ly) = (b.3, b.4);
    let mut bestl = (0, 0, f64::NEG_INFINITY);
    for ny in 1..=n {
        let nx = n.div_ceil(ny);
        let h = lx / (2 * nx) as f64;
        let gy = ly / ny as f64;
        let mut d = (2.0 * h).min((h * h + gy * gy).sqrt()).min(2.0 * gy);
        if ny % 2 == 1 {
            d = d.min(gy);
        }
        if d > bestl.2 {
            bestl = (nx, ny, d);
        }
    }
    assert!(bestl.2 >= 2.0 * (1.0 - 1e-12));
    (lx, ly, bestl.0, bestl.1)
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    fn unif(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }
    fn gauss2(&mut self) -> (f64, f64) {
        let r = (-2.0 * self.unif().ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * self.unif();
        (r * a.cos(), r * a.sin())
    }
}

fn setup<Q: Queue>(n: usize, phi: f64, seed: u64, w: f64, nbf: f64) -> Sim<Q> {
    let (lx, ly, nx, ny) = hex_box(n, phi);
    let ncx = (lx / (SIGMA * (1.0 + 1e-9))).floor() as i32;
    let ncy = (ly / (SIGMA * (1.0 + 1e-9))).floor() as i32;
    let (wx, wy) = (lx / ncx as f64, ly / ncy as f64);
    assert!(ncx >= 3 && ncy >= 3 && wx < 1.41 * SIGMA && wy < 1.41 * SIGMA && ncx < 65536 && ncy < 65536);
    let mut rng = Rng(seed);
    let mut vel: Vec<(f64, f64)> = (0..n).map(|_| rng.gauss2()).collect();
    let (mx, my) = vel.iter().fold((0.0, 0.0), |a, v| (a.0 + v.0, a.1 + v.1));
    let (mx, my) = (mx / n as f64, my / n as f64);
    for v in &mut vel {
        v.0 -= mx;
        v.1 -= my;
    }
    let ke: f64 = vel.iter().map(|v| 0.5 * (v.0 * v.0 + v.1 * v.1)).sum();
    let s = (n as f64 / ke).sqrt(); // T = 1: KE = N
    let blank = Disc { x: 0.0, y: 0.0, vx: 0.0, vy: 0.0, t: 0.0, bt: INF, cnt: 0, bc: 0, bj: EMPTY, cx: 0, cy: 0 };
    let mut d = big_vec(n + 1, blank);
    d[n] = Disc { x: f64::NAN, y: f64::NAN, vx: f64::NAN, vy: f64::NAN, t: 0.0, ..blank };
    let none = n as u32;
    let mut cells = big_vec((ncx * ncy) as usize, [none; 4]);
    let (hx, gy) = (lx / (2 * nx) as f64, ly / ny as f64);
    let mut k = 0;
    'rows: for row in 0..ny {
        for col in 0..nx {
            if k == n {
                break 'rows;
            }
            let x = (0.5 + (2 * col + row % 2) as f64) * hx;
            let y = (0.5 + row as f64) * gy;
            let cx = ((x / wx) as i32).min(ncx - 1);
            let cy = ((y / wy) as i32).min(ncy - 1);
            d[k] = Disc { x, y, vx: vel[k].0 * s, vy: vel[k].1 * s, cx: cx as u16, cy: cy as u16, ..blank };
            let cell = &mut cells[(cy * ncx + cx) as usize];
            let mut m = 0;
            while cell[m] != none {
                m += 1;
            }
            cell[m] = k as u32;
            k += 1;
        }
    }
    let q = Q::build(n, &vec![0.0; n], w, nbf);
    let mut sim = Sim { d, cells, kind: vec![PAIR; n], q, ncx, ncy, wx, wy, lx, ly, none, now: 0.0, ncoll: 0, ncross: 0, nstale: 0 };
    for i in 0..n {
        sim.predict_full(i);
    }
    sim
}

fn run<Q: Queue>(name: &str, n: usize, phi: f64, eq: f64, k: u64, wf: f64, nbf: f64, reps: usize) {
    // initial bucket width from the Enskog rate (Henderson g): ~2.5 pops per collision
    let g = (1.0 - 7.0 * phi / 16.0) / (1.0 - phi).powi(2);
    let omega = 2.0 * SIGMA * g * (phi / std::f64::consts::PI) * std::f64::consts::PI.sqrt();
    let w0 = wf / (n as f64 * omega * 0.5 * 2.5);
    let t0 = Instant::now();
    let mut sim: Sim<Q> = setup(n, phi, 1, w0, nbf);
    let ke0 = sim.kinetic();
    let eqc = (eq * n as f64) as u64;
    let (pops0, tm0) = (sim.ncoll + sim.ncross + sim.nstale, sim.now);
    sim.run_collisions(eqc);
    let pops = (sim.ncoll + sim.ncross + sim.nstale - pops0) as f64;
    let rate = pops / (sim.now - tm0);
    sim.rebuild_queue(wf / rate, nbf);
    let tset = t0.elapsed().as_secs_f64();
    for _ in 0..reps {
        let (c0, x0, s0, tm0) = (sim.ncoll, sim.ncross, sim.nstale, sim.now);
        let t1 = Instant::now();
        sim.run_collisions(k);
        let sec = t1.elapsed().as_secs_f64();
        let (dc, dx, ds) = ((sim.ncoll - c0) as f64, (sim.ncross - x0) as f64, (sim.nstale - s0) as f64);
        let rate_per_disc = 2.0 * dc / (n as f64 * (sim.now - tm0));
        println!(
            "{name} N={n} phi={phi} K={k}: {:.1} ns/coll  {:.3e} coll/s  | per coll: {:.3} crossings {:.3} stale | coll rate/disc/time {:.4} (Enskog-Henderson {:.4}) setup+eq {:.2}s",
            1e9 * sec / dc,
            dc / sec,
            dx / dc,
            ds / dc,
            rate_per_disc,
            omega,
            tset
        );
    }
    println!("  queue: {}", sim.q.stats());
    let ke1 = sim.kinetic();
    let (px, py) = sim.momentum();
    let (dmin, mis) = sim.check();
    println!(
        "  check: KE rel drift {:.3e}  momentum ({:.2e}, {:.2e})  min pair distance / sigma - 1 = {:.3e}  misplaced {}  t = {:.3}",
        (ke1 - ke0) / ke0,
        px,
        py,
        dmin / SIGMA - 1.0,
        mis,
        sim.now
    );
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let q = a.get(1).map(|s| s.as_str()).unwrap_or("cal");
    let n: usize = a.get(2).map_or(10000, |s| s.parse().unwrap());
    let phi: f64 = a.get(3).map_or(0.6, |s| s.parse().unwrap());
    let eq: f64 = a.get(4).map_or(20.0, |s| s.parse().unwrap());
    let k: u64 = a.get(5).map_or(3_000_000, |s| s.parse::<f64>().unwrap() as u64);
    let wf: f64 = a.get(6).map_or(2.0, |s| s.parse().unwrap());
    let nbf: f64 = a.get(7).map_or(2.0, |s| s.parse().unwrap());
    let reps: usize = a.get(8).map_or(1, |s| s.parse().unwrap());
    match q {
        "heap" => run::<Heap4>("heap4", n, phi, eq, k, wf, nbf, reps),
        "slot4" => run::<SlotCal<4>>("slotcal4", n, phi, eq, k, wf, nbf, reps),
        "slot8" => run::<SlotCal<8>>("slotcal8", n, phi, eq, k, wf, nbf, reps),
        _ => run::<Calendar>("calendar", n, phi, eq, k, wf, nbf, reps),
    }
}
