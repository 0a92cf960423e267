// What synchronising two host threads costs on this machine: the numbers behind the host team
// (kernels/host_team.hpp) and [run] serial_below (perf/README.md "Session 16").
//
//   ./perf/bench_threads [--reps 200000]
//
// 1. round trip of one cache line between two threads pinned to CPUs 0 and 1 (a flag set by one
//    and answered by the other): the latency of any hand-over between cores;
// 2. 256 KiB written by one core and then read by the other, against both on one core: what
//    moving a step's worth of per-pair data (N = 500: the operator's blocks) between cores adds;
// 3. an empty `#pragma omp parallel` of 2 threads (fork and join) and an OpenMP barrier inside
//    one region: what a Kokkos region per row loop costs against a barrier per loop;
// 4. HostTeam::barrier, the team's own.
// Needs two usable CPUs (pins to 0 and 1).
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <pthread.h>
#include <sched.h>

#include "kernels/host_team.hpp"

namespace {
double seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
bool pin(int cpu) {
  cpu_set_t s;
  CPU_ZERO(&s);
  CPU_SET(cpu, &s);
  return pthread_setaffinity_np(pthread_self(), sizeof s, &s) == 0;
}
}  // namespace

int main(int argc, char** argv) {
  int reps = 200000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--reps n]\n", argv[0]);
      return 2;
    }
  }
  if (std::thread::hardware_concurrency() < 2) {
    std::fprintf(stderr, "bench_threads: needs two CPUs\n");
    return 1;
  }
  {  // 1. cache-line round trip
    alignas(64) std::atomic<int> flag{0};
    std::thread t([&] {
      pin(1);
      for (int i = 0; i < reps; ++i) {
        while (flag.load(std::memory_order_acquire) != 2 * i + 1) {
        }
        flag.store(2 * i + 2, std::memory_order_release);
      }
    });
    pin(0);
    const double t0 = seconds();
    for (int i = 0; i < reps; ++i) {
      flag.store(2 * i + 1, std::memory_order_release);
      while (flag.load(std::memory_order_acquire) != 2 * i + 2) {
      }
    }
    const double t1 = seconds();
    t.join();
    std::printf("cache-line round trip CPU 0 <-> 1: %.0f ns\n", (t1 - t0) / reps * 1e9);
  }
  {  // 2. 256 KiB handed over
    std::vector<double> a(32768, 1.0);
    std::atomic<int> phase{0};
    double sink = 0;
    const int R = 2000;
    std::thread u([&] {
      pin(1);
      for (int r = 0; r < R; ++r) {
        while (phase.load() != 2 * r + 1) {
        }
        double s = 0;
        for (double x : a) s += x;
        sink += s;
        phase.store(2 * r + 2);
      }
    });
    pin(0);
    const double b0 = seconds();
    for (int r = 0; r < R; ++r) {
      for (auto& x : a) x += 1.0;
      phase.store(2 * r + 1);
      while (phase.load() != 2 * r + 2) {
      }
    }
    const double b1 = seconds();
    u.join();
    const double c0 = seconds();
    for (int r = 0; r < R; ++r) {
      for (auto& x : a) x += 1.0;
      double s = 0;
      for (double x : a) s += x;
      sink += s;
    }
    const double c1 = seconds();
    std::printf("256 KiB written on CPU 0, read on CPU 1: %.1f us per round; both on CPU 0: %.1f us (%g)\n",
                (b1 - b0) / R * 1e6, (c1 - c0) / R * 1e6, sink > 0 ? 1.0 : 0.0);
  }
  {
    cpu_set_t all;
    CPU_ZERO(&all);
    CPU_SET(0, &all);
    CPU_SET(1, &all);
    pthread_setaffinity_np(pthread_self(), sizeof all, &all);
  }
#ifdef _OPENMP
  {  // 3. OpenMP fork/join and barrier, 2 threads
    volatile int s = 0;
    double t0 = omp_get_wtime();
    for (int i = 0; i < reps; ++i) {
#pragma omp parallel num_threads(2)
      {
        if (omp_get_thread_num() == 1) s = s + 1;
      }
    }
    const double fj = (omp_get_wtime() - t0) / reps;
    t0 = omp_get_wtime();
#pragma omp parallel num_threads(2)
    for (int i = 0; i < reps; ++i) {
#pragma omp barrier
    }
    const double bar = (omp_get_wtime() - t0) / reps;
    std::printf("OpenMP, 2 threads: empty parallel region (fork + join) %.2f us, barrier %.2f us\n", fj * 1e6,
                bar * 1e6);
  }
  {  // 4. the host team's barrier
    double t = 0;
    lfdem::run_host_team(2, [&] {
      lfdem::HostTeam* tm = lfdem::current_host_team();
      const int me = lfdem::host_team_rank();
      tm->barrier(me);
      const double t0 = seconds();
      for (int i = 0; i < reps; ++i) tm->barrier(me);
      if (me == 0) t = (seconds() - t0) / reps;
    });
    std::printf("HostTeam::barrier, 2 members: %.2f us\n", t * 1e6);
  }
#endif
  return 0;
}
