// What the CPU we run on can do, read once at start-up: instruction-set
// extensions (cpuid + xgetbv on x86, so an extension the OS does not save
// state for counts as absent; HWCAP on aarch64) and cache sizes (sysfs, with
// cpuid / conservative fallbacks). Kernels size their cache blocking from
// these numbers, never from constants for one machine.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace synet {

// Kernel sets, ordered by preference within an architecture. Values are
// used in SYNET_ISA and SessionOptions::isa.
enum class IsaLevel : uint8_t {
  kScalar = 0,  // portable reference kernels
  kAvx2 = 1,    // x86-64 AVX2 + FMA
  kAvx512 = 2,  // x86-64 AVX-512 F/BW/VL/DQ (+ VNNI when has_avx512_vnni)
  kNeon = 3,    // aarch64 Advanced SIMD (+ dotprod when has_neon_dotprod)
};

const char* isa_name(IsaLevel isa);                       // "scalar", "avx2", "avx512", "neon"
bool isa_from_name(std::string_view name, IsaLevel* out);  // inverse; false for junk

struct CpuFeatures {
  bool has_avx2 = false;
  bool has_fma = false;
  bool has_avx512f = false;
  bool has_avx512bw = false;
  bool has_avx512vl = false;
  bool has_avx512dq = false;
  bool has_avx512_vnni = false;
  bool has_avx_vnni = false;
  bool has_neon = false;
  bool has_neon_dotprod = false;
  size_t l1d_bytes = 32 * 1024;   // per core
  size_t l2_bytes = 512 * 1024;   // per core
  size_t l3_bytes = 8 * 1024 * 1024;  // shared
  std::string summary() const;    // "avx512 (vnni), L1d 48 KiB, L2 1 MiB, L3 32 MiB"
};

// Detected once (thread-safe), then cached.
const CpuFeatures& cpu_features();

// The best kernel set this CPU supports.
IsaLevel best_isa(const CpuFeatures& f);
// True when `isa` can run on `f` (scalar always can).
bool isa_supported(IsaLevel isa, const CpuFeatures& f);

// The kernel set a session runs: `requested` (SessionOptions; empty = unset)
// wins over `env_value` (the caller passes getenv("SYNET_ISA"); may be null),
// else best_isa(f). "auto" also means best_isa. An unknown name, or a set this
// CPU cannot run, returns false with the reason in *error (may be null): a
// forced set never silently falls back, so a test that asked for avx2 never
// passes on scalar.
bool resolve_isa(std::string_view requested, const char* env_value, const CpuFeatures& f,
                 IsaLevel* out, std::string* error);

// Detection internals, exposed so tests can feed them fixed inputs.
namespace cpu_detail {
// A sysfs cache "size" value ("48K", "1024K", "32M", optional trailing
// newline) in bytes; 0 for anything else.
size_t parse_cache_size(std::string_view text);
// Reads <cache_dir>/index*/{level,type,size} (the layout of
// /sys/devices/system/cpu/cpu0/cache) into f's cache fields. Levels not found
// keep their value, except that an L2 with no L3 above it sets l3_bytes to
// the L2 (it is the last level). True when at least one level was read.
bool read_sysfs_cache_sizes(const std::string& cache_dir, CpuFeatures* f);
}  // namespace cpu_detail

}  // namespace synet
