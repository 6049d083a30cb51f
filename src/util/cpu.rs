//! The run-time CPU-feature checks behind every `unsafe` SIMD kernel (the orientation and angle
//! histograms, DTW). A kernel compiled with `#[target_feature]` may run only after its check said
//! yes; std caches the detection, so a check is cheap, but extractors still take it once.

/// The vector units a kernel can be compiled for, widest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512F with FMA.
    #[cfg(target_arch = "x86_64")]
    Avx512,
    /// AVX2 with FMA.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// No x86 vector extension assumed.
    Portable,
}

/// True when the CPU has AVX2 (false on other architectures).
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The widest of AVX-512F + FMA, AVX2 + FMA, or portable code that this CPU runs (the floating
/// point kernels want FMA with either width).
pub fn isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("fma") {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
    }
    Isa::Portable
}

impl Isa {
    /// `self`, narrowed to what `have` (the CPU's [`isa`]) allows: AVX-512 asked of an AVX2 CPU
    /// runs as AVX2, either asked of a CPU without them runs portably.
    pub fn within(self, have: Isa) -> Isa {
        match (self, have) {
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, Isa::Avx512) => Isa::Avx512,
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512 | Isa::Avx2, Isa::Avx512 | Isa::Avx2) => Isa::Avx2,
            _ => Isa::Portable,
        }
    }

    #[cfg(test)]
    /// Every unit, widest first (for tests that run each kernel on all of them).
    pub fn all() -> Vec<Isa> {
        vec![
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2,
            Isa::Portable,
        ]
    }
}
