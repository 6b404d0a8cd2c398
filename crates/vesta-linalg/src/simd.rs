//! Which SIMD instruction set the vectorised kernels of vesta run on, and how to pin it.
//!
//! Every vectorised kernel in vesta (convolution rows, Sobel, the Harris tensor, the
//! RANSAC consensus counts, the dot products here) is compiled once per [`SimdLevel`] and
//! chosen at run time from what the CPU supports. (The Kalman filter bank's kernel, on
//! `pulp`'s vectors, has two versions under the same level: AVX2 from x86-64-v3 up, and
//! scalar.) The kernels use plain adds and
//! multiplies and the correctly rounded `mul_add`, in a fixed order, so **every level gives
//! the same bits**; the level only changes the speed. Pinning a lower level is how that
//! claim is tested (`tests/simd_levels.rs` runs every filter on every level this machine
//! supports and compares the bits), and how a user rules the SIMD code out when chasing a
//! difference.
//!
//! The active level is the best level the CPU supports, capped by
//! [`set_max_simd_level`] or, before the first call, by the environment variable
//! `VESTA_SIMD` (a level's [`name`](SimdLevel::name) or one of the aliases `scalar`,
//! `sse4.2`, `avx2`, `avx512`; an unknown value is ignored, see [`SimdLevel::from_env`]).
//! The setting is process-wide and takes effect at the next kernel call, on every thread.
//!
//! ```
//! use vesta_linalg::simd::{self, SimdLevel};
//! let best = SimdLevel::detected();
//! let before = simd::set_max_simd_level(Some(SimdLevel::Baseline));
//! assert_eq!(simd::simd_level(), SimdLevel::Baseline);
//! // the same dot product on the baseline and on the best level
//! let x: Vec<f64> = (0..1000).map(|i| (i as f64).sin()).collect();
//! let slow = vesta_linalg::dot(&x, &x).unwrap();
//! simd::set_max_simd_level(before);
//! assert_eq!(simd::simd_level(), best.min(before.unwrap_or(best)));
//! assert_eq!(vesta_linalg::dot(&x, &x).unwrap().to_bits(), slow.to_bits());
//! ```

use std::fmt;
use std::str::FromStr;
use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction-set level a kernel can be compiled for, lowest first (the order is
/// [`Ord`]'s). On x86-64 these are the psABI's microarchitecture levels; every other
/// architecture runs its compiler baseline (NEON on AArch64).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// The target's baseline: SSE2 on x86-64, what the compiler assumes without detection.
    Baseline = 0,
    /// x86-64-v2: SSE3, SSSE3, SSE4.1, SSE4.2, POPCNT (4 `f32` lanes).
    X86V2 = 1,
    /// x86-64-v3: AVX, AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE (8 `f32` lanes, fused multiply-add).
    X86V3 = 2,
    /// x86-64-v4: AVX-512 F/BW/CD/DQ/VL, and the Ice Lake extensions without which AVX-512
    /// is often slower than AVX2 (BITALG, IFMA, VBMI, VBMI2, VNNI, VPOPCNTDQ, GFNI, VAES,
    /// VPCLMULQDQ) (16 `f32` lanes).
    X86V4 = 3,
}

impl SimdLevel {
    /// Every level, lowest first.
    pub const ALL: [SimdLevel; 4] =
        [SimdLevel::Baseline, SimdLevel::X86V2, SimdLevel::X86V3, SimdLevel::X86V4];

    /// The level's name: `baseline`, `x86-64-v2`, `x86-64-v3` or `x86-64-v4`.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Baseline => "baseline",
            SimdLevel::X86V2 => "x86-64-v2",
            SimdLevel::X86V3 => "x86-64-v3",
            SimdLevel::X86V4 => "x86-64-v4",
        }
    }

    /// `true` if this CPU can run code compiled for the level (the baseline always).
    pub fn is_supported(self) -> bool {
        self <= SimdLevel::detected()
    }

    /// Every level this CPU supports, lowest first (the baseline is always among them).
    pub fn supported() -> Vec<SimdLevel> {
        SimdLevel::ALL.into_iter().filter(|l| l.is_supported()).collect()
    }

    /// The best level this CPU supports, detected once and remembered.
    pub fn detected() -> SimdLevel {
        static DETECTED: AtomicU8 = AtomicU8::new(UNSET);
        match DETECTED.load(Ordering::Relaxed) {
            UNSET => {
                let level = detect();
                DETECTED.store(level as u8, Ordering::Relaxed);
                level
            }
            v => SimdLevel::from_u8(v),
        }
    }

    /// The cap `VESTA_SIMD` asks for: `None` when the variable is unset, empty, or not a
    /// level (the kernels then run the best level; parse the value with [`str::parse`] to
    /// see why it was refused).
    pub fn from_env() -> Option<SimdLevel> {
        std::env::var("VESTA_SIMD").ok().and_then(|v| v.parse().ok())
    }

    fn from_u8(v: u8) -> SimdLevel {
        match v {
            1 => SimdLevel::X86V2,
            2 => SimdLevel::X86V3,
            3 => SimdLevel::X86V4,
            _ => SimdLevel::Baseline,
        }
    }
}

impl fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A string that names no [`SimdLevel`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown SIMD level `{0}`: expected baseline (or scalar), x86-64-v2 (or sse4.2), x86-64-v3 (or avx2) or x86-64-v4 (or avx512)"
)]
pub struct UnknownSimdLevel(pub String);

impl FromStr for SimdLevel {
    type Err = UnknownSimdLevel;

    /// Reads a level's [`name`](SimdLevel::name), or an alias (`scalar`, `sse4.2`,
    /// `avx2`, `avx512`), ignoring case and surrounding space.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "baseline" | "scalar" | "none" => Ok(SimdLevel::Baseline),
            "x86-64-v2" | "v2" | "sse4.2" | "sse42" => Ok(SimdLevel::X86V2),
            "x86-64-v3" | "v3" | "avx2" => Ok(SimdLevel::X86V3),
            "x86-64-v4" | "v4" | "avx512" => Ok(SimdLevel::X86V4),
            _ => Err(UnknownSimdLevel(s.to_string())),
        }
    }
}

const UNSET: u8 = u8::MAX;

/// The level the kernels run: never above [`SimdLevel::detected`], which is what makes the
/// dispatch sound (a kernel compiled for a level only runs when the CPU has it).
static ACTIVE: AtomicU8 = AtomicU8::new(UNSET);

// The feature lists here and in `simd_fn!` must match, level by level (attributes and
// `is_x86_feature_detected!` both need literals, so they cannot share a constant).
#[cfg(target_arch = "x86_64")]
fn detect() -> SimdLevel {
    macro_rules! all {
        ($($f:tt),*) => { true $(&& std::arch::is_x86_feature_detected!($f))* };
    }
    let v2 = all!("cmpxchg16b", "popcnt", "sse3", "sse4.1", "sse4.2", "ssse3");
    let v3 = v2 && all!("avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "lzcnt", "movbe", "xsave");
    let v4 = v3
        && all!(
            "avx512f",
            "avx512bw",
            "avx512cd",
            "avx512dq",
            "avx512vl",
            "avx512bitalg",
            "avx512ifma",
            "avx512vbmi",
            "avx512vbmi2",
            "avx512vnni",
            "avx512vpopcntdq",
            "gfni",
            "vaes",
            "vpclmulqdq"
        );
    match (v2, v3, v4) {
        (_, _, true) => SimdLevel::X86V4,
        (_, true, _) => SimdLevel::X86V3,
        (true, ..) => SimdLevel::X86V2,
        _ => SimdLevel::Baseline,
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn detect() -> SimdLevel {
    SimdLevel::Baseline
}

fn capped(cap: Option<SimdLevel>) -> SimdLevel {
    let best = SimdLevel::detected();
    cap.map_or(best, |c| c.min(best))
}

/// The level the kernels run now: the best the CPU supports, capped by
/// [`set_max_simd_level`] (or by `VESTA_SIMD` if that was never called).
#[inline]
pub fn simd_level() -> SimdLevel {
    match ACTIVE.load(Ordering::Relaxed) {
        UNSET => {
            let level = capped(SimdLevel::from_env());
            // a concurrent `set_max_simd_level` wins over the environment
            let _ = ACTIVE.compare_exchange(UNSET, level as u8, Ordering::Relaxed, Ordering::Relaxed);
            SimdLevel::from_u8(ACTIVE.load(Ordering::Relaxed))
        }
        v => SimdLevel::from_u8(v),
    }
}

/// Caps the level every kernel runs at (`None`: no cap, the best the CPU supports), for
/// the whole process, from the next kernel call on; a cap above what the CPU supports runs
/// the best it supports. Returns the cap in force before, to restore it with.
///
/// This overrides `VESTA_SIMD`. Results do not depend on the level, only speed does.
pub fn set_max_simd_level(cap: Option<SimdLevel>) -> Option<SimdLevel> {
    let before = match ACTIVE.swap(capped(cap) as u8, Ordering::Relaxed) {
        UNSET => SimdLevel::from_env(),
        v => Some(SimdLevel::from_u8(v)),
    };
    // report "no cap" for a cap at or above the CPU's best, which behaves the same
    before.filter(|&b| b < SimdLevel::detected())
}

/// Defines a function whose body is compiled once per [`SimdLevel`] and chosen at each
/// call from [`simd_level`]. The body is an `#[inline(always)]` function, so what it calls
/// inline is compiled for the level too. Arguments are plain `name: Type` pairs.
#[doc(hidden)]
#[macro_export]
macro_rules! simd_fn {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn imp($($arg: $ty),*) $(-> $ret)? $body

            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "cmpxchg16b,popcnt,sse3,sse4.1,sse4.2,ssse3,avx,avx2,bmi1,bmi2,f16c,fma,lzcnt,movbe,xsave,avx512f,avx512bw,avx512cd,avx512dq,avx512vl,avx512bitalg,avx512ifma,avx512vbmi,avx512vbmi2,avx512vnni,avx512vpopcntdq,gfni,vaes,vpclmulqdq")]
                unsafe fn v4($($arg: $ty),*) $(-> $ret)? { imp($($arg),*) }
                #[target_feature(enable = "cmpxchg16b,popcnt,sse3,sse4.1,sse4.2,ssse3,avx,avx2,bmi1,bmi2,f16c,fma,lzcnt,movbe,xsave")]
                unsafe fn v3($($arg: $ty),*) $(-> $ret)? { imp($($arg),*) }
                #[target_feature(enable = "cmpxchg16b,popcnt,sse3,sse4.1,sse4.2,ssse3")]
                unsafe fn v2($($arg: $ty),*) $(-> $ret)? { imp($($arg),*) }
                match $crate::simd::simd_level() {
                    // SAFETY: `simd_level` never exceeds the level the CPU was detected to
                    // support, whose features are exactly the ones each version enables
                    $crate::simd::SimdLevel::X86V4 => return unsafe { v4($($arg),*) },
                    // SAFETY: as above
                    $crate::simd::SimdLevel::X86V3 => return unsafe { v3($($arg),*) },
                    // SAFETY: as above
                    $crate::simd::SimdLevel::X86V2 => return unsafe { v2($($arg),*) },
                    $crate::simd::SimdLevel::Baseline => {}
                }
            }
            imp($($arg),*)
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_aliases_are_read() {
        for l in SimdLevel::ALL {
            assert_eq!(l.name().parse::<SimdLevel>().unwrap(), l);
            assert_eq!(l.to_string(), l.name());
        }
        assert_eq!(" AVX2 ".parse::<SimdLevel>().unwrap(), SimdLevel::X86V3);
        assert_eq!("scalar".parse::<SimdLevel>().unwrap(), SimdLevel::Baseline);
        let e = "avx3".parse::<SimdLevel>().unwrap_err();
        assert!(e.to_string().contains("`avx3`"), "{e}");
    }

    #[test]
    fn the_cap_never_exceeds_the_cpu_and_is_restored() {
        let best = SimdLevel::detected();
        assert!(SimdLevel::Baseline.is_supported());
        assert_eq!(*SimdLevel::supported().last().unwrap(), best);
        let before = set_max_simd_level(Some(SimdLevel::X86V4));
        assert_eq!(simd_level(), best);
        set_max_simd_level(Some(SimdLevel::Baseline));
        assert_eq!(simd_level(), SimdLevel::Baseline);
        assert_eq!(set_max_simd_level(before), Some(SimdLevel::Baseline));
    }
}
