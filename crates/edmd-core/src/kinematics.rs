//! Root finding for free flight and the collision law for smooth (perfect-slip) spheres, written
//! once for every dimension.

use crate::vector::Vector;

/// The later of two times that are never NaN: the clock a pair prediction starts from (the
/// later of the two particles'), or a time step held at 0 or after.
///
/// One compare, where `f64::max` also pays for NaN handling (a blend of four more
/// instructions per candidate pair in the prediction loops). Every prediction, in the hot
/// loops and in the all-pairs reference, goes through this one function, so they agree to the
/// bit.
///
/// ```
/// assert_eq!(edmd_core::kinematics::later(1.0, 2.5), 2.5);
/// ```
#[inline]
pub fn later(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// Time after which two spheres with centre separation `d` (from i to j) and relative velocity `u`
/// (`v_j - v_i`) touch, `|d + u t| = sigma`, or `None` if they never do.
///
/// Uses the cancellation-free root `t = c / (-b + sqrt(b² - a c))` with `b = d·u`, `a = u·u`,
/// `c = d·d - sigma²`: the textbook `(-b - sqrt(·))/a` loses all digits for grazing or slow
/// approaches. Round-off can leave a pair slightly overlapped (`c <= 0`): an approaching pair
/// then collides at once (`Some(0.0)`), a receding one never (`None`), so the event loop can
/// neither run backwards nor trap a pair inside each other.
///
/// ```
/// use edmd_core::kinematics::contact_time;
/// use nalgebra::Vector2;
/// // Head-on: gap 2 between surfaces, closing at speed 2.
/// let t = contact_time(Vector2::new(4.0, 0.0), Vector2::new(-2.0, 0.0), 2.0);
/// assert_eq!(t, Some(1.0));
/// // Receding pair at exact contact: no event.
/// assert_eq!(contact_time(Vector2::new(2.0, 0.0), Vector2::new(1.0, 0.0), 2.0), None);
/// // A particle paired with itself (zero separation, zero relative velocity) never touches:
/// // the 2D cell walk relies on this instead of skipping the predicted disc.
/// assert_eq!(contact_time(Vector2::new(0.0, 0.0), Vector2::new(0.0, 0.0), 2.0), None);
/// ```
#[inline]
pub fn contact_time<V: Vector>(d: V, u: V, sigma: f64) -> Option<f64> {
    Approach::new(d, u, sigma).time()
}

/// The quantities of [`contact_time`]'s quadratic for one pair, split from its root so that a
/// prediction loop can sort out the pairs that meet without a branch per pair and take the
/// square root and the division only for those ([`Approach::meets`], then
/// [`Approach::time`]). [`contact_time`] is `Approach::new(d, u, sigma).time()`, so both
/// paths give the same bits.
///
/// ```
/// use edmd_core::kinematics::{contact_time, Approach};
/// use nalgebra::Vector2;
/// let (d, u) = (Vector2::new(4.0, 0.0), Vector2::new(-2.0, 0.0));
/// let a = Approach::new(d, u, 2.0);
/// assert!(a.meets());
/// assert_eq!(a.time(), contact_time(d, u, 2.0));
/// // Receding: it does not meet, and has no time.
/// let r = Approach::new(d, -u, 2.0);
/// assert!(!r.meets());
/// assert_eq!(r.time(), None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Approach {
    /// `d·u`: negative while the pair closes in.
    pub b: f64,
    /// `d·d − σ²`: positive while the pair is apart.
    pub c: f64,
    /// `b² − (u·u) c`: negative for a pair that passes by.
    pub disc: f64,
}

impl Approach {
    /// The quadratic of a pair with separation `d` (from i to j) and relative velocity `u`.
    #[inline]
    pub fn new<V: Vector>(d: V, u: V, sigma: f64) -> Self {
        let b = d.dot(&u);
        let c = d.norm_squared() - sigma * sigma;
        let disc = b * b - u.norm_squared() * c;
        Self { b, c, disc }
    }

    /// Whether [`Approach::time`] can be `Some`: the pair closes in and then touches (or
    /// already overlaps). Evaluated without branches (`&` and `|` of the three compares), so a
    /// loop can keep or drop a candidate by moving a cursor. A `false` always means `None`
    /// (NaN included); a `true` can still give `None` when the time overflows or is NaN.
    // `!(b >= 0)` and not `b < 0`: a NaN `b` must not be dropped here, as `time` (the test
    // `b >= 0` fails for NaN) goes on with it.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    #[inline]
    pub fn meets(&self) -> bool {
        !(self.b >= 0.0) & ((self.c <= 0.0) | (self.disc >= 0.0))
    }

    /// [`Approach::time`] of a pair that [`Approach::meets`], without the tests `meets` has
    /// already made (`b ≥ 0` and `disc < 0` cannot hold then). For a loop that keeps the
    /// candidates by `meets` first; [`Approach::time`] is `meets` and then this.
    #[inline]
    pub fn time_when_met(&self) -> Option<f64> {
        debug_assert!(self.meets());
        let Self { b, c, disc } = *self;
        if c <= 0.0 {
            return Some(0.0);
        }
        // A pair so slow that the time overflows never meets in representable time.
        Some(c / (-b + disc.sqrt())).filter(|t| t.is_finite())
    }

    /// The time to contact, as [`contact_time`] defines it.
    #[inline]
    pub fn time(&self) -> Option<f64> {
        if self.meets() {
            self.time_when_met()
        } else {
            None
        }
    }
}

/// Time after which a gap `gap` (surface to surface, along a line) closes at speed `closing`
/// (positive when approaching), or `None` if it never closes. No quadratic: on a line the order
/// of particles never changes and the contact condition is linear. A gap made negative by
/// round-off closes at once if approaching; a gap so large (or a speed so small) that the time
/// overflows never closes in representable time.
#[inline]
pub fn closing_time(gap: f64, closing: f64) -> Option<f64> {
    if closing > 0.0 {
        let t = if gap > 0.0 { gap / closing } else { 0.0 };
        // `t` is 0 or a positive quotient, never NaN: finite exactly when below ∞, one
        // compare where `is_finite` takes the bits apart (610 → 603 instructions a collision
        // in a chain of 10⁵ beads).
        (t < f64::INFINITY).then_some(t)
    } else {
        None
    }
}

/// Velocity change of particle i in a smooth collision of equal masses with restitution `e`:
/// only the component along the line of centres changes (perfect slip). `d` is the contact
/// vector from i to j, `u = v_j - v_i`. Particle j receives the opposite change.
#[inline]
pub fn normal_kick<V: Vector>(d: V, u: V, e: f64) -> V {
    let s = 0.5 * (1.0 + e) * d.dot(&u) / d.norm_squared();
    d * s
}

/// Post-collision velocities of two equal masses on a line with restitution `e`:
/// `v_i' = ((1-e) v_i + (1+e) v_j)/2` and the mirror. For `e = 1` the velocities are exchanged
/// as they are, which keeps the multiset of velocities to the last bit. (The formula gives the
/// same numbers, `0·v_i + 2 v_j` halving without rounding, but for the sign of a zero and a
/// `2 v_j` that overflows. With `e` a constant 1, as for an elastic rule, the exchange is free,
/// while the compiler may not drop the formula's multiplies by 0 (NaN, −0): 622 → 610
/// instructions a collision in a chain of 10⁵ beads.)
///
/// ```
/// use edmd_core::kinematics::line_collision;
/// assert_eq!(line_collision(1.5, -0.5, 1.0), (-0.5, 1.5));
/// assert_eq!(line_collision(1.0, -1.0, 0.0), (0.0, 0.0));
/// assert_eq!(line_collision(2.0, 0.0, 0.5), (0.5, 1.5));
/// ```
#[inline]
pub fn line_collision(vi: f64, vj: f64, e: f64) -> (f64, f64) {
    if e == 1.0 {
        return (vj, vi);
    }
    let a = 1.0 - e;
    let b = 1.0 + e;
    (0.5 * (a * vi + b * vj), 0.5 * (a * vj + b * vi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// The contact time written in one piece, with its early returns (as it was before the
    /// split into [`Approach`]): the split must give the same bits.
    fn in_one_piece(d: Vector2<f64>, u: Vector2<f64>, sigma: f64) -> Option<f64> {
        let b = d.dot(&u);
        if b >= 0.0 {
            return None;
        }
        let c = d.norm_squared() - sigma * sigma;
        if c <= 0.0 {
            return Some(0.0);
        }
        let disc = b * b - u.norm_squared() * c;
        if disc < 0.0 {
            return None;
        }
        Some(c / (-b + disc.sqrt())).filter(|t| t.is_finite())
    }

    /// The 2D walk drops every candidate whose [`Approach::meets`] is false without asking
    /// for its time, so "does not meet" must mean "no contact" everywhere: receding, grazing,
    /// passing by, overlapped, at rest, at zero separation, and with NaN or infinite parts.
    #[test]
    fn meeting_decides_the_contact_time_and_the_split_keeps_the_bits() {
        let values = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.999_999_999_999_999_8,
            2.0,
            -2.0,
            3.0,
            -7.25,
            1e154,
            -1e200,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let (mut met, mut checked) = (0, 0);
        for &dx in &values {
            for &dy in &values[..10] {
                for &ux in &values {
                    for &uy in &values[..10] {
                        let (d, u) = (Vector2::new(dx, dy), Vector2::new(ux, uy));
                        let a = Approach::new(d, u, 2.0);
                        let t = contact_time(d, u, 2.0);
                        let whole = in_one_piece(d, u, 2.0);
                        assert_eq!(t.map(f64::to_bits), whole.map(f64::to_bits), "{d:?} {u:?}");
                        if a.meets() {
                            met += 1;
                            assert_eq!(
                                a.time_when_met().map(f64::to_bits),
                                t.map(f64::to_bits),
                                "{d:?} {u:?}"
                            );
                        } else {
                            assert_eq!(
                                t, None,
                                "d = {d:?}, u = {u:?} does not meet yet has a time"
                            );
                        }
                        checked += 1;
                    }
                }
            }
        }
        // Both branches of the filter were exercised.
        assert!(met > 0 && met < checked, "{met} of {checked} met");
    }

    #[test]
    fn elastic_line_collision_exchanges_zeros_and_the_largest_speeds_as_they_are() {
        // The formula would give +0 for a −0 partner and ∞ where 2 v_j overflows.
        for (vi, vj) in [
            (3.0, -0.0),
            (-0.0, 0.0),
            (f64::MAX, -f64::MAX),
            (1e-320, -2.5),
        ] {
            let (a, b) = line_collision(vi, vj, 1.0);
            assert_eq!((a.to_bits(), b.to_bits()), (vj.to_bits(), vi.to_bits()));
        }
        // Below e = 1 momentum is kept and the relative speed shrinks by e.
        let (a, b) = line_collision(2.0, -1.0, 0.5);
        assert_eq!(a + b, 1.0);
        assert_eq!(b - a, 0.5 * 3.0);
    }

    #[test]
    fn closing_time_is_linear_at_once_for_an_overlap_and_none_beyond_representable_time() {
        assert_eq!(closing_time(3.0, 2.0), Some(1.5));
        // Overlapped by round-off: approaching closes now, receding or at rest never.
        assert_eq!(closing_time(-1e-15, 1.0), Some(0.0));
        assert_eq!(closing_time(-1e-15, -1.0), None);
        assert_eq!(closing_time(1.0, 0.0), None);
        // A quotient past the largest float never closes; one just below it does.
        assert_eq!(closing_time(1e300, 1e-300), None);
        assert_eq!(closing_time(f64::MAX, 1.0), Some(f64::MAX));
    }
}
