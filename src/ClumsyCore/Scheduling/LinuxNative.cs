using System.Runtime.InteropServices;

namespace ClumsyCore;

/// <summary>The few Linux system calls the real-time clock and the loop thread need.</summary>
/// <remarks>
/// Everything here is guarded by <see cref="IsSupported"/>; other platforms fall back to
/// managed primitives. <c>syscall</c> is variadic in C; on x86-64 and AArch64 Linux a
/// call with only integer and pointer arguments has the same convention as a fixed one.
/// </remarks>
internal static unsafe partial class LinuxNative
{
    private const string Libc = "libc";

    /// <summary>CLOCK_MONOTONIC, the clock futex absolute timeouts are measured on.</summary>
    private const int ClockMonotonic = 1;

    /// <summary>FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG: wait with an absolute CLOCK_MONOTONIC timeout.</summary>
    private const int FutexWaitBitsetPrivate = 9 | 128;

    /// <summary>FUTEX_WAKE | FUTEX_PRIVATE_FLAG.</summary>
    private const int FutexWakePrivate = 1 | 128;

    /// <summary>FUTEX_BITSET_MATCH_ANY.</summary>
    private const int FutexBitsetMatchAny = unchecked((int)0xffffffff);

    /// <summary>prctl option PR_SET_TIMERSLACK.</summary>
    private const int PrSetTimerSlack = 29;

    /// <summary>sched_setscheduler policy SCHED_FIFO.</summary>
    private const int SchedFifo = 1;

    /// <summary>Whether this process runs on Linux on an architecture whose syscall numbers are known here.</summary>
    public static readonly bool IsSupported =
        OperatingSystem.IsLinux() &&
        (RuntimeInformation.ProcessArchitecture is Architecture.X64 or Architecture.Arm64);

    /// <summary>The futex system call number on this architecture.</summary>
    private static readonly long s_sysFutex = RuntimeInformation.ProcessArchitecture == Architecture.Arm64 ? 98 : 202;

    /// <summary>The gettid system call number on this architecture.</summary>
    private static readonly long s_sysGettid = RuntimeInformation.ProcessArchitecture == Architecture.Arm64 ? 178 : 186;

    [StructLayout(LayoutKind.Sequential)]
    private struct Timespec
    {
        public long Seconds;
        public long Nanoseconds;
    }

    [StructLayout(LayoutKind.Sequential)]
    private struct SchedParam
    {
        public int Priority;
    }

    [LibraryImport(Libc, EntryPoint = "clock_gettime")]
    [SuppressGCTransition]
    private static partial int ClockGettime(int clockId, Timespec* tp);

    [LibraryImport(Libc, EntryPoint = "syscall", SetLastError = true)]
    private static partial long Syscall6(long number, nint a1, nint a2, nint a3, nint a4, nint a5, nint a6);

    [LibraryImport(Libc, EntryPoint = "syscall")]
    private static partial long Syscall0(long number);

    [LibraryImport(Libc, EntryPoint = "prctl", SetLastError = true)]
    private static partial int Prctl(int option, nuint arg2, nuint arg3, nuint arg4, nuint arg5);

    [LibraryImport(Libc, EntryPoint = "setpriority", SetLastError = true)]
    private static partial int SetPriority(int which, int who, int prio);

    [LibraryImport(Libc, EntryPoint = "sched_setscheduler", SetLastError = true)]
    private static partial int SchedSetScheduler(int pid, int policy, SchedParam* param);

    /// <summary>CLOCK_MONOTONIC in nanoseconds.</summary>
    public static long MonotonicNanoseconds()
    {
        Timespec ts;
        _ = ClockGettime(ClockMonotonic, &ts);
        return (ts.Seconds * 1_000_000_000L) + ts.Nanoseconds;
    }

    /// <summary>
    /// Sleeps while <c>*word == expected</c>, until woken or until the absolute
    /// CLOCK_MONOTONIC time <paramref name="deadlineNs"/> (<see cref="long.MaxValue"/>: no timeout).
    /// Returns on timeout, wake, signal or a changed word; the caller re-checks.
    /// </summary>
    public static void FutexWaitUntil(int* word, int expected, long deadlineNs)
    {
        if (deadlineNs == long.MaxValue)
        {
            _ = Syscall6(s_sysFutex, (nint)word, FutexWaitBitsetPrivate, expected, 0, 0, FutexBitsetMatchAny);
            return;
        }

        Timespec ts;
        ts.Seconds = deadlineNs / 1_000_000_000L;
        ts.Nanoseconds = deadlineNs % 1_000_000_000L;
        _ = Syscall6(s_sysFutex, (nint)word, FutexWaitBitsetPrivate, expected, (nint)(&ts), 0, FutexBitsetMatchAny);
    }

    /// <summary>Wakes every thread sleeping on <paramref name="word"/>.</summary>
    public static void FutexWakeAll(int* word) =>
        _ = Syscall6(s_sysFutex, (nint)word, FutexWakePrivate, int.MaxValue, 0, 0, 0);

    /// <summary>Sets the calling thread's timer slack to 1 ns so absolute sleeps are not deferred by the default 50 µs.</summary>
    public static bool TrySetMinimalTimerSlack() => Prctl(PrSetTimerSlack, 1, 0, 0, 0) == 0;

    /// <summary>Raises the calling thread's nice value to <paramref name="nice"/> (negative is higher priority).</summary>
    public static bool TrySetThreadNice(int nice)
    {
        int tid = (int)Syscall0(s_sysGettid);
        return SetPriority(0 /* PRIO_PROCESS: a tid names one thread on Linux */, tid, nice) == 0;
    }

    /// <summary>Puts the calling thread in SCHED_FIFO at <paramref name="priority"/> (1–99).</summary>
    public static bool TrySetThreadFifo(int priority)
    {
        SchedParam p;
        p.Priority = priority;
        return SchedSetScheduler(0 /* the calling thread */, SchedFifo, &p) == 0;
    }
}
