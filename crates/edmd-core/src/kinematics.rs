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
    let b = d.dot(&u);
    if b >= 0.0 {
        return None;
    }
    let c = d.norm_squared() - sigma * sigma;
    if c <= 0.0 {
        return Some(0.0);
    }
    let a = u.norm_squared();
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    // A pair so slow that the time overflows never meets in representable time.
    Some(c / (-b + disc.sqrt())).filter(|t| t.is_finite())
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
        t.is_finite().then_some(t)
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
/// `v_i' = ((1-e) v_i + (1+e) v_j)/2` and the mirror. For `e = 1` this is an exact exchange
/// (`0·v_i + 2 v_j` halves without rounding), which makes the multiset of velocities invariant to
/// the last bit.
#[inline]
pub fn line_collision(vi: f64, vj: f64, e: f64) -> (f64, f64) {
    let a = 1.0 - e;
    let b = 1.0 + e;
    (0.5 * (a * vi + b * vj), 0.5 * (a * vj + b * vi))
}
