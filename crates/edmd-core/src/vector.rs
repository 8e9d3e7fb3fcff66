//! The vector space particles live in. `f64` is the line, `nalgebra::SVector<f64, D>` any
//! other dimension; the core never asks which.

use nalgebra::SVector;
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A Euclidean vector of positions or velocities.
pub trait Vector:
    Copy
    + PartialEq
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + Send
    + Sync
    + 'static
{
    /// Number of components.
    const DIM: usize;
    /// Scalar product.
    fn dot(&self, other: &Self) -> f64;
    /// Squared length.
    fn norm_squared(&self) -> f64 {
        self.dot(self)
    }
    /// Component `k` (`k < DIM`).
    fn component(&self, k: usize) -> f64;
    /// Builds a vector from its components.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// The zero vector.
    fn zero() -> Self {
        Self::from_fn(|_| 0.0)
    }
}

impl Vector for f64 {
    const DIM: usize = 1;
    #[inline]
    fn dot(&self, other: &Self) -> f64 {
        self * other
    }
    #[inline]
    fn component(&self, _k: usize) -> f64 {
        *self
    }
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
}

impl<const D: usize> Vector for SVector<f64, D> {
    const DIM: usize = D;
    #[inline]
    fn dot(&self, other: &Self) -> f64 {
        let mut s = 0.0;
        for k in 0..D {
            s += self[k] * other[k];
        }
        s
    }
    #[inline]
    fn component(&self, k: usize) -> f64 {
        self[k]
    }
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        SVector::<f64, D>::from_fn(|k, _| f(k))
    }
}
