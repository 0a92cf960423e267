// Co-scheduling probe for perf/README.md "Session 21" (shared machines): how much CPU two
// threads that never wait for each other get beside another CPU-bound process, and how often
// both of them run at the same time. Two workers count units of work (a chain of 2000
// multiply-adds each) without any synchronisation; a sampler wakes every 200 us and records
// whether each worker advanced since the last sample.
//   gcc -O2 -pthread -o cosched perf/tools/cosched.c
//   ./cosched 5                                               # alone, 5 s
//   (timeout 7 sh -c 'while :; do :; done' &); ./cosched 5     # beside a busy loop (same session)
//   (setsid timeout 7 sh -c 'while :; do :; done' &); ./cosched 5   # ... in another session
// Prints each worker's units, their total, and the fractions of samples in which both, one or
// neither advanced. Against a team whose members meet at a barrier after every loop (the
// solver's host teams), the total is the CPU a barrier-free split of the same work could use.
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <stdatomic.h>
#include <time.h>
#include <unistd.h>
static _Atomic long cnt[2];
static volatile int stop;
static void* work(void* a) {
  int me = (int)(long)a;
  volatile double x = 1;
  while (!stop) {
    for (int i = 0; i < 2000; ++i) x = x * 1.0000001 + 1e-9;
    atomic_fetch_add_explicit(&cnt[me], 1, memory_order_relaxed);
  }
  return 0;
}
int main(int argc, char** argv) {
  double secs = argc > 1 ? atof(argv[1]) : 5;
  pthread_t t[2];
  for (long i = 0; i < 2; ++i) pthread_create(&t[i], 0, work, (void*)i);
  long prev[2] = {0, 0}, both = 0, one = 0, none = 0, n = 0;
  struct timespec ts = {0, 200000};
  long iters = (long)(secs / 200e-6);
  for (long k = 0; k < iters; ++k) {
    nanosleep(&ts, 0);
    long c0 = cnt[0], c1 = cnt[1];
    int a = c0 > prev[0], b = c1 > prev[1];
    prev[0] = c0, prev[1] = c1;
    both += a && b; one += a != b; none += !a && !b; ++n;
  }
  stop = 1;
  for (int i = 0; i < 2; ++i) pthread_join(t[i], 0);
  printf("work %ld %ld total %ld; samples both %.3f one %.3f none %.3f\n", prev[0], prev[1], prev[0] + prev[1],
         (double)both / n, (double)one / n, (double)none / n);
}
