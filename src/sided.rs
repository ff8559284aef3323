//! Two-sided elements: what an interface (a point on the line, a segment in the plane) does
//! depends on the side light arrives from.
//!
//! Every interface has a normal: in 1D it points to increasing positions (to the right), in
//! 2D it is the segment's chosen normal. The [`Side::Minus`] side lies behind the normal
//! (in 1D: the left), the [`Side::Plus`] side in front of it (in 1D: the right).
//!
//! The one rule, written here and nowhere else: **light travelling along the normal arrives
//! from the minus side** and reads that side's coefficients; light travelling against it
//! arrives from the plus side ([`Side::of_arrival`]). In 1D, light travelling right reads
//! the interface's `from_left` coefficients.
//!
//! # Example
//! ```
//! use tprf::sided::{Side, TwoSided};
//! // Reflectances seen from the left (minus) and from the right (plus) of a 1D interface.
//! let r = TwoSided::new("from the left", "from the right");
//! // Light travelling right (along the +x normal) arrives from the left.
//! assert_eq!(Side::of_arrival(true), Side::Minus);
//! assert_eq!(*r.arriving(true), "from the left");
//! assert_eq!(*r.arriving(false), "from the right");
//! assert_eq!(Side::Minus.opposite(), Side::Plus);
//! ```

use serde::{Deserialize, Serialize};

/// A side of an interface, relative to its normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// Behind the normal (in 1D: the left side, smaller positions).
    Minus,
    /// In front of the normal (in 1D: the right side, larger positions).
    Plus,
}

impl Side {
    /// The side that light arrives from, given whether it travels along the normal
    /// (`along_normal`: its direction has a positive component along the normal) or
    /// against it. Light travelling along the normal comes from behind it: the minus side.
    pub fn of_arrival(along_normal: bool) -> Side {
        if along_normal {
            Side::Minus
        } else {
            Side::Plus
        }
    }

    /// The other side.
    pub fn opposite(self) -> Side {
        match self {
            Side::Minus => Side::Plus,
            Side::Plus => Side::Minus,
        }
    }

    /// 0 for the minus side, 1 for the plus side (for per-side arrays).
    pub fn index(self) -> usize {
        match self {
            Side::Minus => 0,
            Side::Plus => 1,
        }
    }
}

/// One value for each side of an interface: coefficients, sensitivities, plans.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct TwoSided<T> {
    /// The value for the minus side (behind the normal; in 1D, the left).
    pub minus: T,
    /// The value for the plus side (in front of the normal; in 1D, the right).
    pub plus: T,
}

impl<T> TwoSided<T> {
    /// The two values, minus side first.
    pub fn new(minus: T, plus: T) -> Self {
        Self { minus, plus }
    }

    /// The same value on both sides.
    pub fn both(value: T) -> Self
    where
        T: Clone,
    {
        Self {
            minus: value.clone(),
            plus: value,
        }
    }

    /// The value of one side.
    pub fn side(&self, side: Side) -> &T {
        match side {
            Side::Minus => &self.minus,
            Side::Plus => &self.plus,
        }
    }

    /// The value that light reads when it travels along (`along_normal`) or against the
    /// normal: that of the side it arrives from ([`Side::of_arrival`]).
    pub fn arriving(&self, along_normal: bool) -> &T {
        self.side(Side::of_arrival(along_normal))
    }

    /// Both values by reference.
    pub fn as_ref(&self) -> TwoSided<&T> {
        TwoSided {
            minus: &self.minus,
            plus: &self.plus,
        }
    }

    /// Applies `f` to both values.
    pub fn map<U>(self, mut f: impl FnMut(T) -> U) -> TwoSided<U> {
        TwoSided {
            minus: f(self.minus),
            plus: f(self.plus),
        }
    }

    /// The values as an array indexed by [`Side::index`].
    pub fn into_array(self) -> [T; 2] {
        [self.minus, self.plus]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrival_side_follows_the_direction_of_travel() {
        // Along the normal means coming from behind it (minus); against it, from the front.
        let t = TwoSided::new(1, 2);
        assert_eq!(*t.arriving(true), 1);
        assert_eq!(*t.arriving(false), 2);
        assert_eq!(*t.side(Side::of_arrival(false).opposite()), 1);
        assert_eq!(t.map(|x| x * 10).into_array(), [10, 20]);
        assert_eq!(Side::Plus.index(), 1);
    }
}
