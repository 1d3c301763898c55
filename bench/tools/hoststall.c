// hoststall: how late this machine wakes a sleeping thread, and whether a busy one is stopped too.
// It has nothing of Clumsy in it: it measures what the guest and its host allow, so that the
// benchmark's tail figures can be read against it (bench/README.md, "Host stalls").
//
//   gcc -O2 -pthread -o /tmp/hoststall bench/tools/hoststall.c
//   /tmp/hoststall wake  PERIOD_US SECONDS [fifo]   absolute sleeps (clock_nanosleep, CLOCK_MONOTONIC,
//                                                   1 ns timer slack) every PERIOD_US: lateness percentiles
//                                                   and the share of wake-ups later than 50 µs ... 2 ms
//   /tmp/hoststall gaps  PERIOD_US SECONDS THRESHOLD_US [fifo]
//                                                   the same loop on each CPU at once (one thread pinned to
//                                                   each): every wake-up later than THRESHOLD_US, with its
//                                                   time, so stalls of one vCPU and of the whole guest can
//                                                   be told apart
//   /tmp/hoststall spin  SECONDS THRESHOLD_US CPU   a thread that never sleeps, pinned to CPU, reading the
//                                                   clock in a loop: every gap longer than THRESHOLD_US
#define _GNU_SOURCE
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

static long long now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1000000000LL + t.tv_nsec;
}

static void sleep_until(long long ns)
{
    struct timespec ts = { ns / 1000000000LL, ns % 1000000000LL };
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) != 0) {
    }
}

static void set_fifo(int fifo)
{
    if (fifo) {
        struct sched_param p = { .sched_priority = 20 };
        if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) != 0) {
            fprintf(stderr, "SCHED_FIFO refused; running at the default policy\n");
        }
    }
}

static void pin(int cpu)
{
    cpu_set_t s;
    CPU_ZERO(&s);
    CPU_SET(cpu, &s);
    if (pthread_setaffinity_np(pthread_self(), sizeof s, &s) != 0) {
        fprintf(stderr, "could not pin to CPU %d\n", cpu);
    }
}

static int by_value(const void *a, const void *b)
{
    long long x = *(const long long *)a, y = *(const long long *)b;
    return x < y ? -1 : x > y;
}

static int wake(long period_us, int seconds, int fifo)
{
    long long period = period_us * 1000LL;
    long n = (long)(seconds * 1000000000LL / period);
    long long *late = malloc(sizeof *late * (size_t)n);
    if (late == NULL || n < 1) {
        fprintf(stderr, "nothing to measure\n");
        return 2;
    }

    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    set_fifo(fifo);
    long long next = now_ns();
    for (long i = 0; i < n; i++) {
        next += period;
        sleep_until(next);
        late[i] = now_ns() - next;
    }

    qsort(late, (size_t)n, sizeof *late, by_value);
    printf("period %ld us, %s, %ld wake-ups: p50 %.1f  p90 %.1f  p99 %.1f  p99.9 %.1f  max %.1f us\n",
           period_us, fifo ? "SCHED_FIFO 20" : "default policy", n, late[n / 2] / 1e3, late[n * 9 / 10] / 1e3,
           late[n * 99 / 100] / 1e3, late[n * 999 / 1000] / 1e3, late[n - 1] / 1e3);
    static const int limits_us[] = { 50, 100, 200, 300, 500, 1000, 2000 };
    printf("later than:");
    for (size_t k = 0; k < sizeof limits_us / sizeof limits_us[0]; k++) {
        long count = 0;
        for (long i = 0; i < n; i++) {
            count += late[i] > limits_us[k] * 1000LL;
        }

        printf("  %d us %.2f %%", limits_us[k], 100.0 * count / n);
    }

    printf("\n");
    free(late);
    return 0;
}

struct gaps_args {
    int cpu;
    long long period, threshold, t0, end;
    int fifo;
};

static void *gaps_thread(void *p)
{
    struct gaps_args *a = p;
    pin(a->cpu);
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    set_fifo(a->fifo);
    long long next = now_ns(), worst = 0;
    long count = 0, n = 0;
    while (next < a->end) {
        next += a->period;
        sleep_until(next);
        long long late = now_ns() - next;
        n++;
        worst = late > worst ? late : worst;
        if (late > a->threshold) {
            count++;
            printf("cpu%d  t=%8.3f s  late %7.3f ms\n", a->cpu, (next - a->t0) / 1e9, late / 1e6);
            fflush(stdout);
        }
    }

    printf("cpu%d: %ld wake-ups, %ld later than %.0f us, worst %.3f ms\n", a->cpu, n, count, a->threshold / 1e3, worst / 1e6);
    return NULL;
}

static int gaps(long period_us, int seconds, long threshold_us, int fifo)
{
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    if (cpus < 1 || cpus > 64) {
        cpus = 1;
    }

    pthread_t threads[64];
    struct gaps_args args[64];
    long long t0 = now_ns();
    for (int i = 0; i < cpus; i++) {
        args[i] = (struct gaps_args){ i, period_us * 1000LL, threshold_us * 1000LL, t0, t0 + seconds * 1000000000LL, fifo };
        pthread_create(&threads[i], NULL, gaps_thread, &args[i]);
    }

    for (int i = 0; i < cpus; i++) {
        pthread_join(threads[i], NULL);
    }

    return 0;
}

static int spin(int seconds, long threshold_us, int cpu)
{
    pin(cpu);
    long long t0 = now_ns(), prev = t0, end = t0 + seconds * 1000000000LL, total = 0;
    long count = 0;
    while (prev < end) {
        long long t = now_ns();
        if (t - prev > threshold_us * 1000LL) {
            count++;
            total += t - prev;
            printf("spin cpu%d  t=%8.3f s  gap %7.3f ms\n", cpu, (prev - t0) / 1e9, (t - prev) / 1e6);
        }

        prev = t;
    }

    printf("spin cpu%d: %ld gaps longer than %ld us in %d s, %.1f ms in all\n", cpu, count, threshold_us, seconds, total / 1e6);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 4 && strcmp(argv[1], "wake") == 0) {
        return wake(atol(argv[2]), atoi(argv[3]), argc > 4 && strcmp(argv[4], "fifo") == 0);
    }

    if (argc >= 5 && strcmp(argv[1], "gaps") == 0) {
        return gaps(atol(argv[2]), atoi(argv[3]), atol(argv[4]), argc > 5 && strcmp(argv[5], "fifo") == 0);
    }

    if (argc >= 5 && strcmp(argv[1], "spin") == 0) {
        return spin(atoi(argv[2]), atol(argv[3]), atoi(argv[4]));
    }

    fprintf(stderr, "usage: %s wake PERIOD_US SECONDS [fifo] | gaps PERIOD_US SECONDS THRESHOLD_US [fifo] | spin SECONDS THRESHOLD_US CPU\n", argv[0]);
    return 2;
}
