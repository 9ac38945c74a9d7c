//! The integer types lanes are held in: `u64` for any netlist, `u32` when every signal is at
//! most 32 bits wide and every fast-path intermediate provably fits `i32` (twice the lanes per
//! vector register, and the 32-bit multiplies, shifts and clamps every x86-64 vector unit has).

use std::fmt::Debug;
use std::ops::{Add, BitAnd, BitOr, BitXor, Mul, Not, Shl, Shr, Sub};

/// The signed integer arithmetic of a lane word (`i32` or `i64`).
pub trait Int:
    Copy
    + Ord
    + Default
    + Debug
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Shl<u32, Output = Self>
    + Shr<u32, Output = Self>
{
    /// A constant known to fit (the kernel's compiler checked it).
    fn of(v: i64) -> Self;
}

impl Int for i32 {
    #[inline(always)]
    fn of(v: i64) -> i32 {
        v as i32
    }
}

impl Int for i64 {
    #[inline(always)]
    fn of(v: i64) -> i64 {
        v
    }
}

/// A lane word: the code of a signal in one lane.
pub trait Elem:
    Copy
    + Default
    + Eq
    + Debug
    + Send
    + Sync
    + 'static
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + BitXor<Output = Self>
    + Not<Output = Self>
    + Shl<u32, Output = Self>
    + Shr<u32, Output = Self>
{
    /// Its signed counterpart.
    type I: Int;
    /// Width in bits.
    const BITS: u32;
    /// 0.
    const ZERO: Self;
    /// A code that fits (the kernel's compiler checked it).
    fn of(v: u64) -> Self;
    /// The code as a `u64`.
    fn get(self) -> u64;
    /// The same bits as a signed integer.
    fn signed(self) -> Self::I;
    /// The same bits as a word.
    fn unsigned(i: Self::I) -> Self;
    /// 1 or 0.
    fn bit(b: bool) -> Self;
    /// All ones when `self` is nonzero, else 0.
    fn all_if_nonzero(self) -> Self;
}

impl Elem for u32 {
    type I = i32;
    const BITS: u32 = 32;
    const ZERO: u32 = 0;
    #[inline(always)]
    fn of(v: u64) -> u32 {
        v as u32
    }
    #[inline(always)]
    fn get(self) -> u64 {
        self as u64
    }
    #[inline(always)]
    fn signed(self) -> i32 {
        self as i32
    }
    #[inline(always)]
    fn unsigned(i: i32) -> u32 {
        i as u32
    }
    #[inline(always)]
    fn bit(b: bool) -> u32 {
        b as u32
    }
    #[inline(always)]
    fn all_if_nonzero(self) -> u32 {
        ((self != 0) as u32).wrapping_neg()
    }
}

impl Elem for u64 {
    type I = i64;
    const BITS: u32 = 64;
    const ZERO: u64 = 0;
    #[inline(always)]
    fn of(v: u64) -> u64 {
        v
    }
    #[inline(always)]
    fn get(self) -> u64 {
        self
    }
    #[inline(always)]
    fn signed(self) -> i64 {
        self as i64
    }
    #[inline(always)]
    fn unsigned(i: i64) -> u64 {
        i as u64
    }
    #[inline(always)]
    fn bit(b: bool) -> u64 {
        b as u64
    }
    #[inline(always)]
    fn all_if_nonzero(self) -> u64 {
        ((self != 0) as u64).wrapping_neg()
    }
}
