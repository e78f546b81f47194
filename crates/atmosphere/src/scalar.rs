//! The scalar trait every smooth formula of the ilc crates is generic over.

use num_dual::DualNum;

/// A real number or a forward-mode dual number over `f64`.
///
/// `f64` implements it, and so do `num_dual::Dual64`, `DualVec64<N>` and the other dual types
/// over `f64`. Branches (tropopause, clamps) are taken on the real part, [`Scalar::value`]; the
/// derivative is that of the branch taken.
pub trait Scalar: DualNum<Primitive = f64> + Copy {
    /// The real part of the number.
    fn value(&self) -> f64 {
        self.re()
    }

    /// A constant (zero derivative).
    fn cst(value: f64) -> Self {
        Self::from(value)
    }

    /// The smaller of two numbers, compared by their real parts.
    fn min_re(self, other: Self) -> Self {
        if other.value() < self.value() { other } else { self }
    }

    /// The larger of two numbers, compared by their real parts.
    fn max_re(self, other: Self) -> Self {
        if other.value() > self.value() { other } else { self }
    }
}

impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}
