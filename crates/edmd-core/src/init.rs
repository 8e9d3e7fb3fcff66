//! Seeded initial conditions shared by the engines: velocities at a temperature.

use crate::vector::Vector;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The random number generator of edmd: xoshiro256++ seeded from the scene's seed, so runs are
/// bit-reproducible on every platform.
pub type Rng = Xoshiro256PlusPlus;

/// A generator from a seed.
pub fn rng(seed: u64) -> Rng {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// `n` velocities drawn from the Maxwell–Boltzmann distribution at `temperature` (k_B = 1) for
/// particles of mass `mass`. With `zero_momentum` the mean is subtracted; then the velocities are
/// rescaled so that the kinetic energy is exactly `D N T / 2` (to rounding).
pub fn maxwell_boltzmann<V: Vector>(
    rng: &mut Rng,
    n: usize,
    temperature: f64,
    mass: f64,
    zero_momentum: bool,
) -> Vec<V> {
    let sd = (temperature / mass).sqrt();
    let mut v: Vec<V> = (0..n)
        .map(|_| {
            V::from_fn(|_| {
                let z: f64 = StandardNormal.sample(rng);
                z * sd
            })
        })
        .collect();
    if zero_momentum && n > 1 {
        let mut mean = V::zero();
        for x in &v {
            mean += *x;
        }
        let mean = mean * (1.0 / n as f64);
        for x in &mut v {
            *x = *x - mean;
        }
    }
    let ke: f64 = v.iter().map(|x| 0.5 * mass * x.norm_squared()).sum();
    let target = 0.5 * (V::DIM * n) as f64 * temperature;
    if ke > 0.0 && target > 0.0 {
        let s = (target / ke).sqrt();
        for x in &mut v {
            *x = *x * s;
        }
    }
    v
}

/// The scene key `generate.velocities.maxwell`: checks the temperature (finite, ≥ 0, named in
/// the error) and draws [`maxwell_boltzmann`] velocities. Shared by every engine's loader.
pub fn maxwell_from_scene<V: Vector>(
    rng: &mut Rng,
    n: usize,
    temperature: f64,
    mass: f64,
    zero_momentum: bool,
) -> crate::Result<Vec<V>> {
    const KEY: &str = "generate.velocities.maxwell.temperature";
    let t = crate::error::finite(|| KEY.into(), temperature)?;
    if t < 0.0 {
        return Err(crate::EdmdError::scene(
            KEY,
            format!("must be >= 0, got {t}"),
        ));
    }
    Ok(maxwell_boltzmann(rng, n, t, mass, zero_momentum))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn maxwell_boltzmann_hits_the_target_energy_with_zero_momentum() {
        let mut r = rng(7);
        let v: Vec<Vector2<f64>> = maxwell_boltzmann(&mut r, 1000, 2.0, 1.5, true);
        let ke: f64 = v.iter().map(|x| 0.75 * x.norm_squared()).sum();
        assert!((ke - 2000.0).abs() < 1e-9);
        let p: Vector2<f64> = v.iter().sum();
        assert!(p.norm() < 1e-10);
        let w: Vec<Vector2<f64>> = maxwell_boltzmann(&mut rng(7), 1000, 2.0, 1.5, true);
        assert_eq!(v, w, "same seed, same velocities");
    }
}
