//! The arithmetic the newton model's helpers are written in, for one edge (`f64`) or for a batch of
//! `LANES` edges at once ([`Lanes`]): the same generic helper serves both, so each lane performs exactly
//! the scalar operations in the same order by construction. Branches are [`Real::pick`]: the scalar form
//! takes one side, the lane form computes both and keeps each lane's side (the dropped side may be
//! infinite or NaN; it is never looked at).

use super::lanes::LANES;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A float, or a batch of them operated on lane by lane.
pub(super) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// A comparison's outcome: `bool`, or one per lane.
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask> + Not<Output = Self::Mask>;
    fn splat(v: f64) -> Self;
    /// `f64::max` (lane by lane).
    fn max(self, o: Self) -> Self;
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn gt(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn is_nan(self) -> Self::Mask;
    /// `if m { yes() } else { no() }`, lane by lane (a batch evaluates both).
    fn pick(m: Self::Mask, yes: impl FnOnce() -> Self, no: impl FnOnce() -> Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn max(self, o: f64) -> f64 {
        f64::max(self, o)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn gt(self, o: f64) -> bool {
        self > o
    }
    #[inline(always)]
    fn lt(self, o: f64) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: f64) -> bool {
        self <= o
    }
    #[inline(always)]
    fn ge(self, o: f64) -> bool {
        self >= o
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn pick(m: bool, yes: impl FnOnce() -> f64, no: impl FnOnce() -> f64) -> f64 {
        if m { yes() } else { no() }
    }
}

/// `LANES` floats, one per edge of a batch.
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
pub(super) struct Lanes(pub(super) [f64; LANES]);

/// One flag per lane, all bits set or none (the form vector compares give, so that flags never leave
/// the vector registers).
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
pub(super) struct Mask([u64; LANES]);

impl Mask {
    #[inline(always)]
    fn flag(v: bool) -> u64 {
        (v as u64).wrapping_neg()
    }
    #[inline(always)]
    pub(super) fn splat(v: bool) -> Mask {
        Mask([Mask::flag(v); LANES])
    }
    #[inline(always)]
    pub(super) fn from_fn(mut f: impl FnMut(usize) -> bool) -> Mask {
        let mut out = [0; LANES];
        for (l, v) in out.iter_mut().enumerate() {
            *v = Mask::flag(f(l));
        }
        Mask(out)
    }
    /// Lane `l`'s flag.
    #[inline(always)]
    pub(super) fn get(self, l: usize) -> bool {
        self.0[l] != 0
    }
    #[inline(always)]
    pub(super) fn set(&mut self, l: usize, v: bool) {
        self.0[l] = Mask::flag(v);
    }
    #[inline(always)]
    pub(super) fn any(self) -> bool {
        let mut or = 0;
        for v in self.0 {
            or |= v;
        }
        or != 0
    }
}

#[inline(always)]
fn map2(a: [f64; LANES], b: [f64; LANES], f: impl Fn(f64, f64) -> f64) -> [f64; LANES] {
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        out[l] = f(a[l], b[l]);
    }
    out
}

#[inline(always)]
fn cmp(a: [f64; LANES], b: [f64; LANES], f: impl Fn(f64, f64) -> bool) -> Mask {
    let mut out = [0; LANES];
    for l in 0..LANES {
        out[l] = Mask::flag(f(a[l], b[l]));
    }
    Mask(out)
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                Lanes(map2(self.0, o.0, |a, b| a $op b))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        let mut out = self.0;
        for v in &mut out {
            *v = -*v;
        }
        Lanes(out)
    }
}

macro_rules! mask_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Mask {
            type Output = Mask;
            #[inline(always)]
            fn $f(self, o: Mask) -> Mask {
                let mut out = self.0;
                for l in 0..LANES {
                    out[l] $op o.0[l];
                }
                Mask(out)
            }
        }
    };
}
mask_op!(BitAnd, bitand, &=);
mask_op!(BitOr, bitor, |=);

impl Not for Mask {
    type Output = Mask;
    #[inline(always)]
    fn not(self) -> Mask {
        let mut out = self.0;
        for v in &mut out {
            *v = !*v;
        }
        Mask(out)
    }
}

impl Lanes {
    /// `==` lane by lane.
    #[inline(always)]
    pub(super) fn eq(self, o: Lanes) -> Mask {
        cmp(self.0, o.0, |a, b| a == b)
    }

    /// Each lane's `yes` where `m` is set, else its `no`.
    #[inline(always)]
    pub(super) fn select(m: Mask, yes: Lanes, no: Lanes) -> Lanes {
        let mut out = [0.0; LANES];
        for l in 0..LANES {
            out[l] = f64::from_bits((yes.0[l].to_bits() & m.0[l]) | (no.0[l].to_bits() & !m.0[l]));
        }
        Lanes(out)
    }
}

impl Real for Lanes {
    type Mask = Mask;
    #[inline(always)]
    fn splat(v: f64) -> Lanes {
        Lanes([v; LANES])
    }
    #[inline(always)]
    fn max(self, o: Lanes) -> Lanes {
        Lanes(map2(self.0, o.0, f64::max))
    }
    #[inline(always)]
    fn abs(self) -> Lanes {
        let mut out = self.0;
        for v in &mut out {
            *v = v.abs();
        }
        Lanes(out)
    }
    #[inline(always)]
    fn sqrt(self) -> Lanes {
        let mut out = self.0;
        for v in &mut out {
            *v = v.sqrt();
        }
        Lanes(out)
    }
    #[inline(always)]
    fn gt(self, o: Lanes) -> Mask {
        cmp(self.0, o.0, |a, b| a > b)
    }
    #[inline(always)]
    fn lt(self, o: Lanes) -> Mask {
        cmp(self.0, o.0, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: Lanes) -> Mask {
        cmp(self.0, o.0, |a, b| a <= b)
    }
    #[inline(always)]
    fn ge(self, o: Lanes) -> Mask {
        cmp(self.0, o.0, |a, b| a >= b)
    }
    #[inline(always)]
    fn is_nan(self) -> Mask {
        cmp(self.0, self.0, |a, b| a != b)
    }
    #[inline(always)]
    fn pick(m: Mask, yes: impl FnOnce() -> Lanes, no: impl FnOnce() -> Lanes) -> Lanes {
        let (y, n) = (yes(), no());
        Lanes::select(m, y, n)
    }
}
