using System.Diagnostics;
using System.Reflection;
using System.Runtime.InteropServices;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>The Linux system calls of the real-time clock and the loop threads, checked on a thread of their own.</summary>
public sealed class LinuxNativeTests
{
    /// <summary>prctl's PR_GET_TIMERSLACK: returns the calling thread's timer slack, ns.</summary>
    private const int PrGetTimerSlack = 30;

    /// <summary>prctl PR_SET_TIMERSLACK.</summary>
    private const int PrSetTimerSlack = 29;

    /// <summary>errno EAGAIN: the futex word did not hold the value expected.</summary>
    private const int EAgain = 11;

    /// <summary>errno ETIMEDOUT.</summary>
    private const int ETimedOut = 110;

    [Fact]
    public void IsSupported_OnLinuxOnX64AndArm64_AndNowhereElse()
    {
        bool expected = OperatingSystem.IsLinux() && RuntimeInformation.ProcessArchitecture is Architecture.X64 or Architecture.Arm64;

        Assert.Equal(expected, LinuxNative.IsSupported); // false would fall back to millisecond waits, silently
    }

    [Fact]
    public void MonotonicNanoseconds_IsClockMonotonic_TheStopwatchsClockOnLinux()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        Assert.Equal(1_000_000_000, Stopwatch.Frequency); // .NET on Linux reads CLOCK_MONOTONIC in nanoseconds too
        long before = Stopwatch.GetTimestamp();
        long now = LinuxNative.MonotonicNanoseconds();
        long after = Stopwatch.GetTimestamp();

        Assert.InRange(now, before, after);
    }

    [Fact]
    public void TrySetMinimalTimerSlack_SetsTheCallingThreadsSlackTo1ns()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        (bool set, int slack) = OnNewThread(() => (LinuxNative.TrySetMinimalTimerSlack(), GetTimerSlack()));

        Assert.True(set);
        Assert.Equal(1, slack);
    }

    [Fact]
    public void TrySetThreadNice_ToALowerPriority_IsAlwaysGranted()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        Assert.True(OnNewThread(() => LinuxNative.TrySetThreadNice(19))); // any thread may lower its own priority
    }

    [Fact]
    public void FutexWaitUntil_AndFutexWakeAll_AreTheFutexCallsTheKernelAnswers()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        (MethodInfo wait, MethodInfo wakeAll, int[] word, IntPtr address) = FutexCalls();

        word[0] = 1; // not the 0 expected: the kernel returns at once, whatever the deadline
        wait.Invoke(null, [address, 0, long.MaxValue]);
        Assert.Equal(EAgain, Marshal.GetLastPInvokeError());
        wait.Invoke(null, [address, 0, LinuxNative.MonotonicNanoseconds() + VirtualTime.Ms(60_000)]);
        Assert.Equal(EAgain, Marshal.GetLastPInvokeError());

        word[0] = 0; // the value expected, and an absolute deadline already past: a timeout at once
        wait.Invoke(null, [address, 0, LinuxNative.MonotonicNanoseconds() - 1]);
        Assert.Equal(ETimedOut, Marshal.GetLastPInvokeError());

        wakeAll.Invoke(null, [address]); // nobody sleeps on it: woken none, no error
        Assert.Equal(0, Marshal.GetLastPInvokeError());
    }

    [Fact]
    public void FutexWaitUntil_WithoutADeadline_SleepsWithNoTimeout_AndAWakeReturnsIt_TheWordUnchanged()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        (MethodInfo wait, _, int[] word, IntPtr address) = FutexCalls();
        var waiter = new Waiter(() =>
        {
            wait.Invoke(null, [address, 0, long.MaxValue]);
            return Marshal.GetLastPInvokeError() == 0;
        });
        try
        {
            Assert.True(KernelView.AwaitFutexWait(waiter.Tid, address), "never seen asleep on the word");
            Assert.Equal(0UL, KernelView.BlockedIn(waiter.Tid)!.Value.Args[3]); // no timeout
            Assert.Equal(1, KernelView.FutexWake(address, 1)); // the word still 0: a wake alone returns it; the caller re-checks

            Assert.True(waiter.Result(TimeSpan.FromSeconds(10)), "woken, it did not say 0"); // and it does not sleep again by itself
        }
        finally
        {
            for (int i = 0; i < 1000 && !waiter.Ended; i++)
            {
                KernelView.FutexWake(address, int.MaxValue); // a wait that slept again must not outlive the test
                Thread.Sleep(1);
            }
        }
    }

    [Fact]
    public void FutexWaitUntil_ToADeadlineAhead_SleepsUntilThen_AndTimesOut()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        (MethodInfo wait, _, int[] word, IntPtr address) = FutexCalls();
        long deadline = LinuxNative.MonotonicNanoseconds() + VirtualTime.Ms(1500); // seconds and nanoseconds both count
        long end = 0;
        int errno = 0;
        var waiter = new Waiter(() =>
        {
            wait.Invoke(null, [address, 0, deadline]);
            errno = Marshal.GetLastPInvokeError();
            end = LinuxNative.MonotonicNanoseconds();
            return true;
        });

        Assert.True(KernelView.AwaitFutexWait(waiter.Tid, address), "never seen asleep on the word");
        Assert.NotEqual(0UL, KernelView.BlockedIn(waiter.Tid)!.Value.Args[3]); // a timeout
        Assert.True(waiter.Result());

        Assert.Equal(ETimedOut, errno);
        Assert.True(end >= deadline, $"timed out {deadline - end} ns before the deadline");
    }

    [Fact]
    public void FutexWakeAll_WakesEveryThreadSleepingOnTheWord()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        (MethodInfo wait, MethodInfo wakeAll, int[] word, IntPtr address) = FutexCalls();
        Waiter[] waiters = [.. Enumerable.Range(0, 3).Select(_ => new Waiter(() =>
        {
            wait.Invoke(null, [address, 0, long.MaxValue]);
            return true;
        }))];
        try
        {
            Assert.All(waiters, w => Assert.True(KernelView.AwaitFutexWait(w.Tid, address), "never seen asleep on the word"));

            wakeAll.Invoke(null, [address]);

            Assert.All(waiters, w => Assert.True(w.Result(TimeSpan.FromSeconds(10))));
        }
        finally
        {
            for (int i = 0; i < 1000 && waiters.Any(w => !w.Ended); i++)
            {
                KernelView.FutexWake(address, int.MaxValue);
                Thread.Sleep(1);
            }
        }
    }

    /// <summary>The calling thread's timer slack, ns.</summary>
    internal static int GetTimerSlack() => Prctl(PrGetTimerSlack, 0, 0, 0, 0);

    /// <summary>Sets the calling thread's timer slack, ns; returns 0 on success.</summary>
    internal static int SetTimerSlack(int ns) => Prctl(PrSetTimerSlack, (nuint)ns, 0, 0, 0);

    /// <summary>Runs <paramref name="body"/> on a thread of its own (whose priority it may change) and returns what it returned.</summary>
    internal static T OnNewThread<T>(Func<T> body)
    {
        T result = default!;
        var thread = new Thread(() => result = body()) { IsBackground = true, Name = "LinuxNativeTests" };
        thread.Start();
        Assert.True(thread.Join(TimeSpan.FromSeconds(30)), "the thread did not end");
        return result;
    }

    [DllImport("libc", EntryPoint = "prctl")]
    private static extern int Prctl(int option, nuint arg2, nuint arg3, nuint arg4, nuint arg5);

    /// <summary>
    /// LinuxNative's futex calls, which take an int*: reflection passes the address of a pinned word
    /// as an IntPtr, so no unsafe code is needed here. Returns a new word (0) and its address.
    /// </summary>
    private static (MethodInfo Wait, MethodInfo WakeAll, int[] Word, IntPtr Address) FutexCalls()
    {
        int[] word = GC.AllocateArray<int>(1, pinned: true);
        return (
            typeof(LinuxNative).GetMethod("FutexWaitUntil")!,
            typeof(LinuxNative).GetMethod("FutexWakeAll")!,
            word,
            Marshal.UnsafeAddrOfPinnedArrayElement(word, 0));
    }
}
