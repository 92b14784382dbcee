/* Coverage of ufbx's C code for libFuzzer, under GCC (scripts/fuzz_cc.sh).
 *
 * libFuzzer takes its feedback from clang's inline 8-bit counters; GCC cannot emit those, and libFuzzer
 * ignores GCC's -fsanitize-coverage=trace-pc callbacks (its __sanitizer_cov_trace_pc only warns).
 * fuzz_cc.sh compiles ufbx.c with trace-pc, renames the callback to mocapseg_fuzz_trace_pc, and links
 * this file into the same object. Each callback comes from one basic block; the pair (this block, the
 * block before) is hashed, AFL's way, to one of N counters that this file registers with libFuzzer as
 * a module of inline 8-bit counters, so that libFuzzer counts ufbx's edges as it counts Rust's. The
 * "PCs" it is given for them are the counter numbers (libFuzzer only prints them, with -print_pcs). */
#include <stdint.h>

#define N (1u << 16)

void __sanitizer_cov_8bit_counters_init(uint8_t *start, uint8_t *stop);
void __sanitizer_cov_pcs_init(const uintptr_t *start, const uintptr_t *stop);

static uint8_t counters[N];
static uintptr_t pcs[2 * N]; /* (pc, flags) pairs, one per counter */
static uintptr_t previous;

__attribute__((constructor)) static void mocapseg_fuzz_coverage_init(void) {
    for (uintptr_t i = 0; i < N; i++) pcs[2 * i] = i + 1;
    __sanitizer_cov_8bit_counters_init(counters, counters + N);
    __sanitizer_cov_pcs_init(pcs, pcs + 2 * N);
}

void mocapseg_fuzz_trace_pc(void) {
    uintptr_t pc = (uintptr_t)__builtin_return_address(0);
    uint64_t edge = (uint64_t)(pc ^ previous) * 0x9E3779B97F4A7C15ull;
    counters[edge >> 48]++;
    previous = pc >> 1;
}
