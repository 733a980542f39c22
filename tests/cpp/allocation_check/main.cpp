// The allocation check of the real-time step (tests/test_installed_cpp.py): for each step record
// file given, ControllerStep::step over `steps` control periods after `warmup` ones, with every heap
// allocation of the process counted and its page faults read from getrusage, as a 1 kHz loop would
// see them. Built against the installed package, as a user's program.
//
// malloc, calloc, realloc, free, the aligned allocations and every operator new and delete are
// replaced in this executable (exported: every library's calls reach them) and counted, forwarding
// to glibc's own (__libc_malloc, ...). Memory is locked by mlockall(MCL_CURRENT | MCL_FUTURE) where
// that is permitted, else the stack is prefaulted; the first line says which.
//
// The state fed to the step is the reference at t plus a smooth tracking error of 0.02 rad, so every
// law adapts (outside its dead zones) through the whole window.
//
//   allocation_check [--warmup N] [--steps N] [--probe] STEP_FILE...
// prints one line per file:
//   file F law NAME dynamics D construction_allocations N steps N allocations N releases N
//   minor_faults N major_faults N faulted N ns_per_step X checksum_finite 0|1
// --probe allocates and frees 16 bytes and faults one page in every measured period, beside the
// step: the allocations, releases and minor faults must then be `steps` (the check of the check).
#include <sys/mman.h>
#include <sys/resource.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "nnsmc/controllers/controller_step.hpp"
#include "nnsmc/realtime/record_file.hpp"

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* pointer, size_t size);
void __libc_free(void* pointer);
void* __libc_memalign(size_t alignment, size_t size);
}

namespace {

std::atomic<long> g_allocations{0};  // every call that may take memory from the heap
std::atomic<long> g_releases{0};     // every call that gives some back

void* counted(void* pointer) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return pointer;
}

void released(void* pointer) {
  if (pointer != nullptr) g_releases.fetch_add(1, std::memory_order_relaxed);
  __libc_free(pointer);
}

void* new_or_throw(void* pointer) {
  if (pointer == nullptr) throw std::bad_alloc();
  return pointer;
}

}  // namespace

extern "C" {
void* malloc(size_t size) { return counted(__libc_malloc(size)); }
void* calloc(size_t count, size_t size) { return counted(__libc_calloc(count, size)); }
void* realloc(void* pointer, size_t size) { return counted(__libc_realloc(pointer, size)); }
void free(void* pointer) { released(pointer); }
void* memalign(size_t alignment, size_t size) { return counted(__libc_memalign(alignment, size)); }
void* aligned_alloc(size_t alignment, size_t size) { return counted(__libc_memalign(alignment, size)); }
int posix_memalign(void** out, size_t alignment, size_t size) {
  *out = counted(__libc_memalign(alignment, size));
  return *out == nullptr && size != 0 ? ENOMEM : 0;
}
}

void* operator new(size_t size) { return new_or_throw(counted(__libc_malloc(size))); }
void* operator new[](size_t size) { return new_or_throw(counted(__libc_malloc(size))); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { return counted(__libc_malloc(size)); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { return counted(__libc_malloc(size)); }
void* operator new(size_t size, std::align_val_t a) {
  return new_or_throw(counted(__libc_memalign(static_cast<size_t>(a), size)));
}
void* operator new[](size_t size, std::align_val_t a) {
  return new_or_throw(counted(__libc_memalign(static_cast<size_t>(a), size)));
}
void* operator new(size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted(__libc_memalign(static_cast<size_t>(a), size));
}
void* operator new[](size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted(__libc_memalign(static_cast<size_t>(a), size));
}
void operator delete(void* p) noexcept { released(p); }
void operator delete[](void* p) noexcept { released(p); }
void operator delete(void* p, size_t) noexcept { released(p); }
void operator delete[](void* p, size_t) noexcept { released(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { released(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { released(p); }
void operator delete(void* p, std::align_val_t) noexcept { released(p); }
void operator delete[](void* p, std::align_val_t) noexcept { released(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { released(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { released(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { released(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { released(p); }

namespace {

struct Usage {
  long allocations, releases, minor_faults, major_faults;
};

Usage usage() {
  rusage r;
  getrusage(RUSAGE_SELF, &r);
  return {g_allocations.load(std::memory_order_relaxed), g_releases.load(std::memory_order_relaxed), r.ru_minflt,
          r.ru_majflt};
}

// Touch the stack a loop may use, so that its pages are there before the window.
__attribute__((noinline)) void prefault_stack() {
  volatile char stack[512 * 1024];
  for (size_t i = 0; i < sizeof stack; i += 4096) stack[i] = 0;
}

std::string lock_memory() {
  std::string how;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    how = "mlockall(MCL_CURRENT|MCL_FUTURE)";
  } else {
    how = std::string("prefaulted stack (mlockall not permitted: ") + std::strerror(errno) + ")";
  }
  prefault_stack();
  return how;
}

std::string law_name(const nnsmc::ControllerStepSpec& spec) {
  return std::visit([](const auto& law) { return std::string(nnsmc::Fields<std::decay_t<decltype(law)>>::name); },
                    spec.controller.law);
}

// Opaque to the optimizer, which may drop a malloc whose result is unused.
void* (*volatile g_probe_allocate)(size_t) = malloc;
void (*volatile g_probe_release)(void*) = free;

int check(const std::string& file, long warmup, long steps, bool probe) {
  std::vector<std::string> notes;
  const long before = g_allocations.load();
  const auto spec = nnsmc::load_record<nnsmc::ControllerStepSpec>(file, &notes);
  auto step = std::make_unique<nnsmc::ControllerStep>(spec);
  const int n = step->nv();
  nnsmc::Vector q(n), v(n), tau(n);
  nnsmc::ReferenceSample reference(n);
  const long construction = g_allocations.load() - before;
  for (const auto& note : notes) std::printf("note: %s\n", note.c_str());

  long faulted = 0;
  double checksum = 0.0;  // the torques, so that no step is optimized away
  const double dt = spec.dt, omega = 2.0 * M_PI * 0.37, amplitude = 0.02;
  auto period = [&](long k) {
    const double t = static_cast<double>(k) * dt;
    nnsmc::sample_reference(spec.reference, t, reference);  // the joints track it with an error
    for (int j = 0; j < n; ++j) {
      q[j] = reference.q[j] + amplitude * std::sin(omega * t + j);
      v[j] = reference.v[j] + amplitude * omega * std::cos(omega * t + j);
    }
    faulted += nnsmc::faulted(step->step(t, q, v, tau));
    checksum += tau.sum();
  };
  for (long k = 0; k < warmup; ++k) period(k);
  char* page = nullptr;  // --probe's page, unlocked and dropped before each touch: one fault a period
  if (probe) {
    page = static_cast<char*>(mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
    if (page == MAP_FAILED) throw std::runtime_error("--probe: mmap failed");
    munlock(page, 4096);
  }
  const Usage start = usage();
  const auto clock = std::chrono::steady_clock::now();
  for (long k = warmup; k < warmup + steps; ++k) {
    period(k);
    if (probe) {
      g_probe_release(g_probe_allocate(16));
      madvise(page, 4096, MADV_DONTNEED);
      *static_cast<volatile char*>(page) = 1;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  const Usage end = usage();
  if (page != nullptr) munmap(page, 4096);
  const bool generated = spec.controller.nominal && spec.controller.nominal->generated;
  std::printf(
      "file %s law %s dynamics %s construction_allocations %ld steps %ld allocations %ld releases %ld "
      "minor_faults %ld major_faults %ld faulted %ld ns_per_step %.0f checksum_finite %d\n",
      file.substr(file.find_last_of('/') + 1).c_str(), law_name(spec).c_str(), generated ? "generated" : "pinocchio", construction, steps,
      end.allocations - start.allocations, end.releases - start.releases, end.minor_faults - start.minor_faults,
      end.major_faults - start.major_faults, faulted, 1e9 * seconds / static_cast<double>(steps),
      std::isfinite(checksum) ? 1 : 0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  long warmup = 10000, steps = 1000000;
  bool probe = false;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--probe") {
      probe = true;
    } else if ((argument == "--warmup" || argument == "--steps") && i + 1 < argc) {
      (argument == "--warmup" ? warmup : steps) = std::atol(argv[++i]);
    } else {
      files.push_back(argument);
    }
  }
  if (files.empty() || warmup < 0 || steps < 1) {
    std::fprintf(stderr, "usage: %s [--warmup N] [--steps N] [--probe] STEP_FILE...\n", argv[0]);
    return 2;
  }
  std::printf("memory: %s\n", lock_memory().c_str());
  std::fflush(stdout);
  try {
    for (const auto& file : files) {
      check(file, warmup, steps, probe);
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
