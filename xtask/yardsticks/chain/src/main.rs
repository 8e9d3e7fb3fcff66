//! A minimal elastic rod chain with a calendar queue: a yardstick for edmd's 1D loop.
use std::time::Instant;

const NONE: u32 = u32::MAX;

#[derive(Clone, Copy)]
struct Bead { x: f64, v: f64, t: f64, count: u32, _pad: u32 }

#[derive(Clone, Copy)]
struct Node { time: f64, partner: u32, cp: u32, cs: u32, next: u32, prev: u32, slot: u32 }

struct Cal {
    nodes: Vec<Node>,
    heads: Vec<u32>,
    mask: u64,
    base: f64,
    inv_w: f64,
    bucket: u64,
    far: Vec<u32>, // unsorted far entries
    far_min: f64,
}

impl Cal {
    #[inline(always)]
    fn idx(&self, t: f64) -> u64 { (((t - self.base) * self.inv_w) as i64).max(0) as u64 }
    #[inline(always)]
    fn unlink(&mut self, p: u32) {
        let n = self.nodes[p as usize];
        if n.slot == NONE { return; }
        if n.slot == NONE - 1 { // far
            return; // lazily dropped: far entries are checked on drain
        }
        if n.prev != NONE { self.nodes[n.prev as usize].next = n.next; } else { self.heads[n.slot as usize] = n.next; }
        if n.next != NONE { self.nodes[n.next as usize].prev = n.prev; }
        self.nodes[p as usize].slot = NONE;
    }
    #[inline(always)]
    fn insert(&mut self, p: u32, time: f64, partner: u32, cp: u32, cs: u32) {
        self.unlink(p);
        let k = self.idx(time).max(self.bucket);
        let nd = &mut self.nodes[p as usize];
        nd.time = time; nd.partner = partner; nd.cp = cp; nd.cs = cs;
        if time == f64::INFINITY { nd.slot = NONE; return; }
        if k - self.bucket > self.mask {
            nd.slot = NONE - 1;
            self.far.push(p);
            if time < self.far_min { self.far_min = time; }
            return;
        }
        let s = (k & self.mask) as u32;
        let h = self.heads[s as usize];
        nd.slot = s; nd.next = h; nd.prev = NONE;
        if h != NONE { self.nodes[h as usize].prev = p; }
        self.heads[s as usize] = p;
    }
    /// The entry with the smallest time (not removed).
    #[inline(always)]
    fn first(&mut self) -> u32 {
        loop {
            let s = (self.bucket & self.mask) as usize;
            let mut p = self.heads[s];
            if p != NONE {
                // min over the bucket list, only entries of this lap
                let lim = self.base + (self.bucket + 1) as f64 / self.inv_w;
                let mut best = NONE; let mut bt = f64::INFINITY;
                while p != NONE {
                    let n = &self.nodes[p as usize];
                    if n.time < bt { bt = n.time; best = p; }
                    p = n.next;
                }
                if bt < lim || self.idx(bt) <= self.bucket { return best; }
            }
            self.bucket += 1;
            if self.idx(self.far_min) <= self.bucket + self.mask / 2 { self.drain(); }
        }
    }
    #[cold]
    fn drain(&mut self) {
        let far = std::mem::take(&mut self.far);
        self.far_min = f64::INFINITY;
        for p in far {
            if self.nodes[p as usize].slot != NONE - 1 { continue; }
            let n = self.nodes[p as usize];
            self.nodes[p as usize].slot = NONE;
            self.insert(p, n.time, n.partner, n.cp, n.cs);
        }
    }
}

struct Rng(u64);
impl Rng { fn next(&mut self) -> f64 { self.0 ^= self.0 << 13; self.0 ^= self.0 >> 7; self.0 ^= self.0 << 17; (self.0 >> 11) as f64 / (1u64 << 53) as f64 } }

const LEFT: u32 = NONE - 1; const RIGHT: u32 = NONE - 2;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(100_000, |s| s.parse().unwrap());
    let k: u64 = args.get(2).map_or(20_000_000, |s| s.parse().unwrap());
    let r = 0.25; let sigma = 0.5; let l = 2.0 * n as f64;
    let mut rng = Rng(88172645463325252);
    let free = l - n as f64 * sigma;
    let mut u: Vec<f64> = (0..n).map(|_| rng.next() * free).collect();
    u.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut beads: Vec<Bead> = u.iter().enumerate().map(|(i, &ui)| {
        let g = (-2.0 * (rng.next().max(1e-300)).ln()).sqrt() * (6.283185307179586 * rng.next()).cos();
        Bead { x: ui + r + i as f64 * sigma, v: g, t: 0.0, count: 0, _pad: 0 }
    }).collect();
    // predictions
    let contact = |a: &Bead, b: &Bead| -> f64 {
        let t0 = a.t.max(b.t);
        let gap = (b.x + b.v * (t0 - b.t)) - (a.x + a.v * (t0 - a.t)) - sigma;
        let dv = a.v - b.v;
        if dv > 0.0 { t0 + gap.max(0.0) / dv } else { f64::INFINITY }
    };
    let earliest = |beads: &[Bead], i: usize| -> (f64, u32, u32) {
        // (time, partner, partner count)
        let b = &beads[i];
        let mut best = (f64::INFINITY, NONE, 0);
        if i > 0 { let t = contact(&beads[i - 1], b); if t < best.0 { best = (t, (i - 1) as u32, beads[i - 1].count); } }
        else if b.v < 0.0 { best = (b.t + (b.x - r) / -b.v, LEFT, 0); }
        if i + 1 < beads.len() { let t = contact(b, &beads[i + 1]); if t < best.0 { best = (t, (i + 1) as u32, beads[i + 1].count); } }
        else if b.v > 0.0 { let t = b.t + (l - r - b.x) / b.v; if t < best.0 { best = (t, RIGHT, 0); } }
        best
    };
    let build = |beads: &[Bead], now: f64| -> Cal {
        let mut times = Vec::with_capacity(n);
        for i in 0..n { times.push(earliest(beads, i).0); }
        let fin: Vec<f64> = times.iter().copied().filter(|t| t.is_finite()).collect();
        let mean = fin.iter().map(|t| t - now).sum::<f64>() / fin.len() as f64;
        let span = 0.25 * mean;
        let near = fin.iter().filter(|&&t| t - now < span).count().max(1);
        let w = span / near as f64;
        let buckets = (2 * n).next_power_of_two();
        let mut c = Cal { nodes: vec![Node { time: f64::INFINITY, partner: NONE, cp: 0, cs: 0, next: NONE, prev: NONE, slot: NONE }; n],
            heads: vec![NONE; buckets], mask: buckets as u64 - 1, base: now, inv_w: 1.0 / w, bucket: 0, far: Vec::new(), far_min: f64::INFINITY };
        for i in 0..n { let (t, p, cp) = earliest(beads, i); c.insert(i as u32, t, p, cp, beads[i].count); }
        c
    };
    let run = |beads: &mut Vec<Bead>, cal: &mut Cal, k: u64| -> (u64, f64) {
        let mut done = 0u64; let mut events = 0u64; let mut now = 0.0;
        while done < k {
            let p = cal.first();
            let nd = cal.nodes[p as usize];
            let i = p as usize;
            events += 1;
            // stale?
            let stale = beads[i].count != nd.cs || (nd.partner < RIGHT && beads[nd.partner as usize].count != nd.cp);
            if stale {
                let (t, q, cq) = earliest(beads, i);
                cal.insert(p, t, q, cq, beads[i].count);
                continue;
            }
            now = nd.time;
            if nd.partner >= RIGHT {
                let b = &mut beads[i];
                b.x += b.v * (now - b.t); b.t = now; b.v = -b.v; b.count += 1;
                let (t, q, cq) = earliest(beads, i);
                cal.insert(p, t, q, cq, beads[i].count);
            } else {
                let j = nd.partner as usize;
                for &m in &[i, j] { let b = &mut beads[m]; b.x += b.v * (now - b.t); b.t = now; b.count += 1; }
                let (vi, vj) = (beads[i].v, beads[j].v);
                beads[i].v = vj; beads[j].v = vi;
                let (lo, hi) = if i < j { (i, j) } else { (j, i) };
                // lo now meets only lo-1 (or the left wall), hi only hi+1
                let (t, q, cq) = earliest(beads, lo);
                let (t2, q2, cq2) = earliest(beads, hi);
                cal.insert(lo as u32, t, q, cq, beads[lo].count);
                cal.insert(hi as u32, t2, q2, cq2, beads[hi].count);
            }
            done += 1;
        }
        (events, now)
    };
    let mut cal = build(&beads, 0.0);
    let (_, now) = run(&mut beads, &mut cal, 10 * n as u64);
    // rebase
    for b in beads.iter_mut() { b.x += b.v * (now - b.t); b.t = 0.0; }
    let mut cal = build(&beads, 0.0);
    let t0 = Instant::now();
    let (ev, _) = run(&mut beads, &mut cal, k);
    let s = t0.elapsed().as_secs_f64();
    let ke: f64 = beads.iter().map(|b| 0.5 * b.v * b.v).sum();
    println!("n {n} collisions {k} events {ev} {:.1} ns/collision {:.3e}/s ke/n {:.4}", s * 1e9 / k as f64, k as f64 / s, ke / n as f64);
}
