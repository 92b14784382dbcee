//! Which vector build of an inner loop this CPU runs. The segmentation's two hot loops (the newton
//! cost's column in `newton::lanes`, the K-link min-plus scan in `solve`) are each compiled three times,
//! portable and on x86-64 for AVX2 and AVX-512F, and pick one with [`Build::best`]. This module only
//! detects; the loops and their `#[target_feature]` wrappers live with their code.

/// The builds of an inner loop: the portable one, and on x86-64 the same code compiled again for
/// 256-bit (AVX2) and 512-bit (AVX-512F) vectors, chosen at run time. None uses fused multiply-adds
/// (Rust never contracts `a * b + c`), so all give the same numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Build {
    Portable,
    Avx2,
    Avx512,
}

impl Build {
    /// Every build, fastest last.
    pub(crate) const ALL: [Build; 3] = [Build::Portable, Build::Avx2, Build::Avx512];

    /// Whether this CPU can run the build.
    pub(crate) fn supported(self) -> bool {
        match self {
            Build::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Build::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Build::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest build this CPU runs.
    pub(crate) fn best() -> Build {
        Build::ALL.into_iter().rev().find(|b| b.supported()).unwrap_or(Build::Portable)
    }
}
