// Which instruction set's contact-law kernels run (include/granheat/forces/contact_laws.hpp).
#include <atomic>
#include <cstdlib>
#include <mutex>
#include <string>

#include "granheat/core/error.hpp"
#include "granheat/forces/contact_laws.hpp"

namespace granheat {

namespace detail {
namespace simd_generic {
const ContactLawsKernel* kernel_table();
PairGeometryKernel pair_geometry_kernel();
ConductionKernel conduction_kernel(std::size_t fields, bool uniform);
}  // namespace simd_generic
#if GRANHEAT_SIMD_X86
namespace simd_avx2 {
const ContactLawsKernel* kernel_table();
PairGeometryKernel pair_geometry_kernel();
ConductionKernel conduction_kernel(std::size_t fields, bool uniform);
}  // namespace simd_avx2
namespace simd_avx512 {
const ContactLawsKernel* kernel_table();
PairGeometryKernel pair_geometry_kernel();
ConductionKernel conduction_kernel(std::size_t fields, bool uniform);
}  // namespace simd_avx512
#endif
}  // namespace detail

namespace {

struct SimdKernel {
  const char* name;
  // cppcheck-suppress unusedStructMember ; read through current().table() (a false positive)
  const detail::ContactLawsKernel* (*table)();
  // cppcheck-suppress unusedStructMember ; read through current().geometry() (a false positive)
  detail::PairGeometryKernel (*geometry)();
  // cppcheck-suppress unusedStructMember ; read through current().conduction() (a false positive)
  detail::ConductionKernel (*conduction)(std::size_t fields, bool uniform);
  bool (*supported)();
};

#if GRANHEAT_SIMD_X86
// __builtin_cpu_supports also checks that the OS saves the vector state.
// (FMA too: Eigen, included, insists on it with AVX-512; nothing here contracts.)
bool avx2_supported() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }
bool avx512_supported() {
  return avx2_supported() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw");
}
#endif
bool always() { return true; }

// Narrowest first.
const SimdKernel kKernels[] = {
    {"generic", &detail::simd_generic::kernel_table, &detail::simd_generic::pair_geometry_kernel,
     &detail::simd_generic::conduction_kernel, &always},
#if GRANHEAT_SIMD_X86
    {"avx2", &detail::simd_avx2::kernel_table, &detail::simd_avx2::pair_geometry_kernel,
     &detail::simd_avx2::conduction_kernel, &avx2_supported},
    {"avx512", &detail::simd_avx512::kernel_table, &detail::simd_avx512::pair_geometry_kernel,
     &detail::simd_avx512::conduction_kernel, &avx512_supported},
#endif
};

const SimdKernel& find(const std::string& name) {
  std::string known;
  for (const SimdKernel& k : kKernels) {
    if (name == k.name) {
      if (!k.supported()) throw Error("SIMD kernel '" + name + "' is not supported by this CPU");
      return k;
    }
    known += std::string(known.empty() ? "" : ", ") + k.name;
  }
  throw Error("unknown SIMD kernel '" + name + "' (this build has: " + known + ")");
}

// The widest supported, unless GRANHEAT_SIMD names one.
const SimdKernel* initial() {
  if (const char* env = std::getenv("GRANHEAT_SIMD"); env != nullptr && *env != '\0') {
    try {
      return &find(env);
    } catch (const Error& e) {
      throw Error(std::string("GRANHEAT_SIMD: ") + e.what());
    }
  }
  const SimdKernel* best = &kKernels[0];
  for (const SimdKernel& k : kKernels)
    if (k.supported()) best = &k;
  return best;
}

std::once_flag g_once;
const SimdKernel* g_kernel = nullptr;
std::atomic<unsigned> g_selection{0};  // detail::simd_selection()

const SimdKernel& current() {
  std::call_once(g_once, [] {
    if (g_kernel == nullptr) g_kernel = initial();
    g_selection = 1;
  });
  return *g_kernel;
}

}  // namespace

unsigned detail::simd_selection() {
  current();  // (the first choice counts)
  return g_selection;
}

detail::ContactKernels detail::select_contact_kernels(const ContactModel& model) {
  const SimdKernel& isa = current();
  ContactKernels k;
  // The instruction set's table is indexed by rolling | twisting << 1 | energy << 2.
  const int laws = (model.use_rolling ? 1 : 0) | (model.use_twisting ? 2 : 0);
  k.laws = isa.table()[laws];
  k.laws_with_energy = isa.table()[laws | 4];
  k.geometry = isa.geometry();
  for (std::size_t fields = 0; fields <= kMaxFusedFields; ++fields) {
    k.conduction[fields][0] = isa.conduction(fields, false);
    k.conduction[fields][1] = isa.conduction(fields, true);
  }
  k.rolling = model.use_rolling;
  k.twisting = model.use_twisting;
  k.selection = g_selection;
  return k;
}

std::vector<std::string> available_simd_kernels() {
  std::vector<std::string> names;
  for (const SimdKernel& k : kKernels)
    if (k.supported()) names.emplace_back(k.name);
  return names;
}

std::string simd_kernel() { return current().name; }

void select_simd_kernel(const std::string& name) {
  const SimdKernel& k = find(name);
  current();  // the environment's choice is made (and checked) first
  g_kernel = &k;
  ++g_selection;  // the kernels selected before are stale
}

}  // namespace granheat
