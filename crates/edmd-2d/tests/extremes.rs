//! Extreme inputs for hard discs: packing near close packing, grazing and exact-contact
//! collisions, a strongly inelastic gas that clusters, long elastic runs and the exponential
//! amplification of round-off (chaos). Each test is documented in `docs/numerics.md`, section
//! "Two dimensions": what happens and why.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod common;

use edmd_2d::{Boundary, Discs, Domain, System, Vec2};
use edmd_core::{
    CollisionRule, Constant, Elastic, EventHeap, EventKind, Limits, Model, Restitution, Scheduler,
    Simulation, SpeedThreshold, Status, Stop, TcModel,
};

fn momentum<R: CollisionRule>(m: &Discs<R>) -> Vec2 {
    m.discs()
        .iter()
        .fold(Vec2::zeros(), |p, d| p + d.v * m.mass())
}

/// Steps `sim` through `pairs` pair collisions, checking that the two participants of every one
/// are at least σ (1 − 1e-9) apart; returns the smallest and largest contact distance.
fn step_checking_contacts<R: CollisionRule, S: Scheduler<Discs<R>>>(
    sim: &mut Simulation<Discs<R>, S, ()>,
    pairs: u64,
) -> (f64, f64) {
    let sigma = 2.0 * sim.model.radius();
    let limit = sigma * (1.0 - 1e-9);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    let mut done = 0;
    while done < pairs {
        let e = sim
            .step(f64::INFINITY)
            .expect("a periodic box always has events");
        if e.kind != EventKind::Pair {
            continue;
        }
        done += 1;
        let d = sim
            .model
            .separation(e.i as usize, e.j as usize, e.time)
            .norm();
        assert!(
            d >= limit,
            "pair ({}, {}) at t = {} overlaps: distance {d} (σ = {sigma})",
            e.i,
            e.j,
            e.time
        );
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (lo, hi)
}

fn all_pairs_apart<R: CollisionRule>(m: &Discs<R>, t: f64, limit: f64) {
    let n = m.len();
    for i in 0..n {
        for j in i + 1..n {
            let d = m.separation(i, j, t).norm();
            assert!(d >= limit, "at t = {t} discs {i}, {j} overlap: {d}");
        }
    }
}

// --- Dense packing -------------------------------------------------------------------------

#[test]
fn hexagonal_start_at_area_fraction_0_89_runs_1e5_collisions_without_overlap_or_stalling() {
    let (n, phi) = (400, 0.89);
    let s = edmd_2d::generate::hexagonal_fluid(n, phi, 1.0, 1.0, 89).unwrap();
    let model = Discs::new(&s, Elastic).unwrap();
    assert!((model.area_fraction() - phi).abs() < 1e-12);
    let e0 = model.kinetic_energy();
    let mut sim = Simulation::new(model, EventHeap::new(), (), 0.0);
    let (lo, hi) = step_checking_contacts(&mut sim, 100_000);
    assert!(hi < 2.0 * (1.0 + 1e-9), "contacts are at σ: widest {hi}");
    assert!(lo > 2.0 * (1.0 - 1e-12), "closest contact {lo}");
    all_pairs_apart(&sim.model, sim.now(), 2.0 * (1.0 - 1e-9));
    // A further 2·10⁴ collisions through `run`: the dense fluid is not mistaken for a collapse.
    let t1 = sim.now();
    assert_eq!(sim.run(Stop::Collisions(20_000)), Status::Completed);
    assert!(sim.now() > t1, "time did not advance: {t1} → {}", sim.now());
    // 120 000 collisions of 400 discs take a time of order one (measured 5.02, ν ≈ 120 per
    // disc per unit time); a stall would have them at one instant.
    assert!(sim.now() > 0.1, "t = {}", sim.now());
    let e1 = sim.model.kinetic_energy();
    assert!(((e1 - e0) / e0).abs() < 1e-12, "energy {e0} → {e1}");
}

// --- Grazing collisions --------------------------------------------------------------------

/// Disc 0 at rest at (10, 10), disc 1 at (14, 10 + p) moving at (−1, 0): impact parameter p.
fn grazing(p_offset: f64) -> (System, f64) {
    let y = 12.0 + p_offset;
    let s = common::discs_at(
        Domain::walls(30.0, 30.0),
        &[[10.0, 10.0], [14.0, y]],
        &[[0.0, 0.0], [-1.0, 0.0]],
    );
    // The impact parameter as represented (y − 10 is exact by Sterbenz's lemma).
    (s, y - 10.0)
}

#[test]
fn grazing_hits_1e_minus_12_to_1e_minus_8_inside_the_diameter_kick_by_the_tiny_normal_velocity() {
    for offset in [1e-12, 3e-12, 1e-11, 1e-10, 1e-9, 1e-8] {
        let (s, p) = grazing(-offset);
        assert!(p < 2.0);
        let mut sim = Simulation::new(Discs::new(&s, Elastic).unwrap(), EventHeap::new(), (), 0.0);
        let e = loop {
            let e = sim.step(f64::INFINITY).unwrap();
            if e.is_collision() {
                break e;
            }
        };
        assert_eq!(
            (e.kind, e.i, e.j),
            (EventKind::Pair, 0, 1),
            "offset {offset:e}"
        );
        // Exact: the offset along x at contact is w = √((2 − p)(2 + p)) (2 − p is exact), the
        // contact time 4 − w, and disc 0 leaves with (u·n) n = −(w/4) (w, p).
        let w2 = (2.0 - p) * (2.0 + p);
        let w = w2.sqrt();
        let v0 = sim.model.discs()[0].v;
        let v1 = sim.model.discs()[1].v;
        let exact = Vec2::new(-w * w / 4.0, -w * p / 4.0);
        // The normal speed is w/2 (1e-6 for an offset of 1e-12). The discriminant
        // b² − ac = w² is the difference of two numbers near 16 computed from |d|² ≈ 20, so
        // it carries an absolute error of up to ~ulp(20) = 3.6e-15: the contact point, and
        // with it the kick, have a relative error of up to ulp(20) / (2 w²) (5e-4 at 1e-12).
        let bound = 2.0 * 3.6e-15 / (2.0 * w2);
        let rel = (v0 - exact).norm() / exact.norm();
        assert!(
            rel < bound,
            "offset {offset:e}: v0 = {v0:?}, exact {exact:?}, relative error {rel:e} > {bound:e}"
        );
        assert!((e.time - (4.0 - w)).abs() < bound * w, "t = {}", e.time);
        // Whatever the contact point, the collision itself is exact to rounding: the kick is
        // along the line of centres, momentum and energy are kept.
        let d = sim.model.separation(0, 1, e.time);
        assert!((d.x * v0.y - d.y * v0.x).abs() < 1e-15 * d.norm() * v0.norm());
        let p1 = v0 + v1;
        assert!(
            (p1 - Vec2::new(-1.0, 0.0)).norm() < 1e-16,
            "momentum {p1:?}"
        );
        let k1 = v0.norm_squared() + v1.norm_squared();
        assert!((k1 - 1.0).abs() < 4e-16, "2K = {k1}");
        // Disc 1 goes on nearly undeflected.
        assert!((v1 - Vec2::new(-1.0, 0.0)).norm() < 1.01 * w / 2.0);
    }
}

#[test]
fn grazing_miss_1e_minus_12_outside_the_diameter_gives_no_pair_collision() {
    let (s, p) = grazing(1e-12);
    assert!(p > 2.0);
    let m = Discs::new(&s, Elastic).unwrap();
    let mut pairs = 0;
    m.predict_all(&mut |e: edmd_core::Event| pairs += usize::from(e.kind == EventKind::Pair));
    assert_eq!(pairs, 0);
    // Run past the moment of closest approach (t = 4) and before any wall (t = 13).
    let mut sim = Simulation::new(m, EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Time(10.0)), Status::Completed);
    assert_eq!(sim.counts().collisions(), 0);
    assert_eq!(sim.model.discs()[1].v, Vec2::new(-1.0, 0.0));
}

#[test]
fn discs_at_exact_contact_approaching_obliquely_collide_at_t_0_with_exact_velocities() {
    let s = common::discs_at(
        Domain::walls(30.0, 30.0),
        &[[5.0, 5.0], [7.0, 5.0]],
        &[[0.0, 0.0], [-1.0, 0.5]],
    );
    let mut sim = Simulation::new(Discs::new(&s, Elastic).unwrap(), EventHeap::new(), (), 0.0);
    let e = sim.step(f64::INFINITY).unwrap();
    assert_eq!((e.kind, e.time), (EventKind::Pair, 0.0));
    // Normal (1, 0): the x components are exchanged, the tangential y component stays.
    assert_eq!(sim.model.discs()[0].v, Vec2::new(-1.0, 0.0));
    assert_eq!(sim.model.discs()[1].v, Vec2::new(0.0, 0.5));
    // Afterwards they separate: no second pair collision.
    assert_eq!(sim.run(Stop::Time(3.0)), Status::Completed);
    assert_eq!(sim.counts().pair, 1);
}

#[test]
fn discs_at_exact_contact_receding_or_sliding_tangentially_never_collide() {
    for v in [
        [[-1.0, 0.0], [1.0, 0.0]], // receding along the line of centres
        [[0.0, 0.0], [0.0, 1.0]],  // one slides past the other
        [[0.0, 1.0], [0.0, 1.0]],  // both move together, in contact forever
        [[0.0, -1.0], [0.0, 1.0]], // sliding in opposite directions
    ] {
        // Periodic, so the discs move for ever without walls.
        let s = common::discs_at(Domain::periodic(40.0, 40.0), &[[5.0, 5.0], [7.0, 5.0]], &v);
        let m = Discs::new(&s, Elastic).unwrap();
        // The only pair events predicted are the meetings of periodic images across the box.
        let mut first = f64::INFINITY;
        m.predict_all(&mut |e: edmd_core::Event| {
            if e.kind == EventKind::Pair {
                first = first.min(e.time);
            }
        });
        assert!(first > 15.0, "{v:?}: pair event at {first}");
        let mut sim = Simulation::new(m, EventHeap::new(), (), 0.0);
        // Up to t = 15: the pairs move apart by at most 30 < 40 − σ, so they cannot meet again
        // across the periodic box.
        assert_eq!(sim.run(Stop::Time(15.0)), Status::Completed);
        assert!(sim.counts().crossings > 0, "{v:?}");
        assert_eq!(sim.counts().pair, 0, "{v:?}");
        assert_eq!(sim.model.discs()[0].v, Vec2::new(v[0][0], v[0][1]), "{v:?}");
        assert_eq!(sim.model.discs()[1].v, Vec2::new(v[1][0], v[1][1]), "{v:?}");
    }
}

// --- A strongly inelastic gas --------------------------------------------------------------

fn inelastic_gas() -> System {
    common::system([Boundary::Periodic; 2], 1000, 0.3, 2005)
}

fn e(x: f64) -> Restitution {
    Restitution::new("restitution", x).unwrap()
}

/// Runs a cooling gas under `rule` for at most 10⁶ collisions (cap 1.5·10⁶) and returns the
/// status, the time reached and the ratio of final to initial kinetic energy.
fn cool<R: CollisionRule>(rule: R) -> (Status, f64, f64, u64) {
    let m = Discs::new(&inelastic_gas(), rule).unwrap();
    let k0 = m.kinetic_energy();
    let p0 = momentum(&m);
    let mut sim = Simulation::new(m, EventHeap::new(), (), 0.0).with_limits(Limits {
        max_collisions: 1_500_000,
        detect_collapse: true,
        ..Default::default()
    });
    let status = sim.run(Stop::Collisions(1_000_000));
    let p1 = momentum(&sim.model);
    assert!((p1 - p0).norm() < 1e-9 * 1000.0, "momentum {p0:?} → {p1:?}");
    let ratio = sim.model.kinetic_energy() / k0;
    (status, sim.now(), ratio, sim.counts().collisions())
}

#[test]
fn inelastic_disc_gas_at_e_0_5_without_regularisation_stops_with_status_collapse() {
    let (status, t, ratio, c) = cool(Constant {
        pair: e(0.5),
        wall: e(1.0),
    });
    let Status::Collapse(info) = status else {
        panic!("expected a collapse, got {status:?} after {c} collisions, t = {t}");
    };
    assert!(t > 0.0 && ratio < 1e-2, "t = {t}, K/K0 = {ratio}");
    assert!(c < 1_000_000, "{c}");
    assert!(!info.particles.is_empty());
}

#[test]
fn inelastic_disc_gas_at_e_0_5_under_the_tc_model_completes_1e6_collisions() {
    let tc = TcModel::new(1000, e(0.5), e(1.0), 1e-4).unwrap();
    let (status, t, ratio, c) = cool(tc);
    assert_eq!(status, Status::Completed, "t = {t}, K/K0 = {ratio}");
    assert_eq!(c, 1_000_000);
    assert!(t > 1.0, "t = {t}");
    assert!(ratio < 1e-2, "the gas cools: K/K0 = {ratio}");
}

#[test]
fn inelastic_disc_gas_at_e_0_5_under_a_speed_threshold_completes_1e6_collisions() {
    let rule = SpeedThreshold {
        pair: e(0.5),
        wall: e(1.0),
        v_min: 1e-3,
    };
    let (status, t, ratio, c) = cool(rule);
    assert_eq!(status, Status::Completed, "t = {t}, K/K0 = {ratio}");
    assert_eq!(c, 1_000_000);
    assert!(t > 1.0, "t = {t}");
    assert!(ratio < 1e-2, "the gas cools: K/K0 = {ratio}");
}

// --- Long elastic runs ---------------------------------------------------------------------

#[test]
fn dense_elastic_disc_gas_keeps_energy_to_1e_minus_9_over_1e6_collisions() {
    let s = common::system([Boundary::Periodic; 2], 1000, 0.6, 6);
    let m = Discs::new(&s, Elastic).unwrap();
    let e0 = m.kinetic_energy();
    let p0 = momentum(&m);
    let mut sim = Simulation::new(m, EventHeap::new(), (), 0.0);
    assert_eq!(sim.run(Stop::Collisions(1_000_000)), Status::Completed);
    let drift = (sim.model.kinetic_energy() - e0) / e0;
    assert!(drift.abs() < 1e-9, "drift {drift:e}");
    let p1 = momentum(&sim.model);
    assert!(
        (p1 - p0).norm() < 1e-10 * 1000.0,
        "momentum {p0:?} → {p1:?}"
    );
    sim.synchronise();
    all_pairs_apart(&sim.model, sim.now(), 2.0 * (1.0 - 1e-9));
}

// --- Chaos ---------------------------------------------------------------------------------

/// sqrt(Σ |Δr|² + |Δv|²) between two copies at time `t` (nearest image for positions).
fn phase_distance<R: CollisionRule>(a: &Discs<R>, b: &Discs<R>, t: f64) -> f64 {
    let dom = a.domain();
    (0..a.len())
        .map(|i| {
            let dr = dom.minimum_image(b.position(i, t) - a.position(i, t));
            let dv = b.discs()[i].v - a.discs()[i].v;
            dr.norm_squared() + dv.norm_squared()
        })
        .sum::<f64>()
        .sqrt()
}

#[test]
fn a_velocity_perturbed_by_1e_minus_15_grows_exponentially_while_an_exact_copy_stays_identical() {
    let s = common::system([Boundary::Periodic; 2], 100, 0.3, 15);
    let mut eq = Simulation::new(Discs::new(&s, Elastic).unwrap(), EventHeap::new(), (), 0.0);
    eq.run(Stop::Collisions(2_000));
    eq.rebase();
    let mut s2 = s.clone();
    s2.positions = (0..100).map(|i| eq.model.position(i, 0.0)).collect();
    s2.velocities = eq.model.discs().iter().map(|d| d.v).collect();
    let twin = Discs::new(&s2, Elastic).unwrap();
    // 10⁻¹⁵ of the rms speed √2.
    s2.velocities[0].x += 1e-15 * std::f64::consts::SQRT_2;
    let kicked = Discs::new(&s2, Elastic).unwrap();
    let d0 = phase_distance(&twin, &kicked, 0.0);
    assert!(d0 > 1e-15 && d0 < 2e-15, "d0 = {d0:e}");
    let run = |m: Discs<Elastic>, t: f64| {
        let mut sim = Simulation::new(m, EventHeap::new(), (), 0.0).with_rebase_every(u64::MAX);
        sim.run(Stop::Time(t));
        sim.model
    };
    let a = run(twin.clone(), 20.0);
    assert_eq!(
        phase_distance(&a, &run(twin.clone(), 20.0), 20.0),
        0.0,
        "runs are deterministic"
    );
    let d10 = phase_distance(&run(twin.clone(), 10.0), &run(kicked.clone(), 10.0), 10.0);
    let d20 = phase_distance(&a, &run(kicked, 20.0), 20.0);
    // ν ≈ 1.2 collisions per disc per unit time; the separation grows like e^(λ t) with
    // λ ≈ 1.4 per unit time (docs/numerics.md): ~10⁶ per 10 time units, from 10⁻¹⁵ to ~10⁻³
    // by t = 20, still far below σ.
    let rate10 = (d10 / d0).ln() / 10.0;
    let rate = (d20 / d10).ln() / 10.0;
    assert!(
        (0.7..2.5).contains(&rate) && (0.7..2.5).contains(&rate10),
        "growth rates {rate10}, {rate} (δ = {d0:e}, {d10:e}, {d20:e})"
    );
    assert!(d20 > 1e-6 && d20 < 0.1, "δ(20) = {d20:e}");
}

/// At restitution 0 a pair leaves its collision touching with a normal velocity of a few ulps;
/// where that left it approaching, it collided again at once with a kick below the velocities'
/// last bits, which changed nothing: the same collision for ever. Under a stop at 10⁵
/// collisions this dilute gas (the cooling scene at e = 0) reported `completed` after 99 984
/// collisions of discs 14 and 109 at t = 0.2389; it is now a collapse report naming the pair
/// within two windows of events.
#[test]
fn a_plastic_pair_stuck_below_round_off_is_reported_not_counted() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/disc-cooling.json"
    ))
    .unwrap()
    .replace(r#""restitution": 0.9"#, r#""restitution": 0"#);
    assert!(text.contains(r#""restitution": 0,"#));
    let out = edmd_2d::run_scene(&text, None).unwrap();
    let Status::Collapse(info) = &out.status else {
        panic!("expected a collapse report, got {:?}", out.status);
    };
    let mut named = info.particles.clone();
    named.sort_unstable();
    assert_eq!(named, [14, 109], "{info:?}");
    assert_eq!(info.span, 0.0);
    assert!(
        out.counts.pair < 10_000,
        "{} pair collisions",
        out.counts.pair
    );
}

#[test]
fn two_discs_closing_at_1e_minus_9_stall_after_the_limits_crossings_under_a_time_stop() {
    // They meet at t = 3·10⁹, ~10⁹ crossings away: a time stop at 10¹² stops at the limit of
    // crossings in a row, and a collision resets the count.
    let s = common::discs_at(
        Domain::periodic(20.0, 20.0),
        &[[5.0, 5.0], [5.0, 10.0]],
        &[[1.0, 0.0], [1.0, -1e-9]],
    );
    let limits = Limits {
        max_quiet_events: 5_000,
        ..Limits::default()
    };
    let m = Discs::new(&s, Elastic).unwrap();
    let mut sim = Simulation::new(m, edmd_core::CalendarQueue::new(), (), 0.0).with_limits(limits);
    assert_eq!(sim.run(Stop::Time(1e12)), Status::Stalled);
    assert_eq!(sim.quiet_events(), 5_000);
    assert_eq!(sim.counts().events, 5_000);
    assert_eq!(sim.counts().collisions(), 0);
    // Closing at 1 instead, the same discs collide within the first crossings and run on.
    let s = common::discs_at(
        Domain::periodic(20.0, 20.0),
        &[[5.0, 5.0], [5.0, 10.0]],
        &[[1.0, 0.0], [1.0, -1.0]],
    );
    let m = Discs::new(&s, Elastic).unwrap();
    let mut sim = Simulation::new(m, edmd_core::CalendarQueue::new(), (), 0.0).with_limits(limits);
    assert_eq!(sim.run(Stop::Time(1e3)), Status::Completed);
    assert!(sim.counts().collisions() > 10);
    assert!(sim.quiet_events() < 5_000);
}
