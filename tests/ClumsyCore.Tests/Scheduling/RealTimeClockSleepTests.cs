using System.Diagnostics;
using System.Reflection;
using System.Runtime.InteropServices;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// How the real-time clock waits, on both of its paths: the Linux futex calls (native) and the portable fallback of
/// Stopwatch time and event waits, which runs off Linux and which <c>new RealTimeClock(spin, native: false)</c> runs
/// here too. Each wait runs on a thread of its own, watched through /proc: a wait with time left must sleep in the
/// kernel, not spin, and a Set must wake it long before its deadline. Outcomes and lower bounds only, no exact times.
/// </summary>
public sealed class RealTimeClockSleepTests
{
    /// <summary>Native, then the fallback.</summary>
    public static TheoryData<bool> Paths => new() { true, false };

    /// <summary>Each path with no spin and with 1 ms of spin.</summary>
    public static TheoryData<bool, long> PathsAndSpins => new() { { true, 0 }, { true, 1000 }, { false, 0 }, { false, 1000 } };

    [Theory]
    [MemberData(nameof(Paths))]
    public void Timestamp_IsTheStopwatchsTime_InNanoseconds(bool native)
    {
        if (!Runs(native))
        {
            return;
        }

        RealTimeClock clock = Clock(native, 0);
        long before = StopwatchNs();
        long now = clock.Timestamp;
        long after = StopwatchNs();

        Assert.InRange(now, before, after);
    }

    [Theory]
    [MemberData(nameof(PathsAndSpins))]
    public void AWaitWithoutSignal_SleepsInTheKernel_AndEndsAtOrAfterItsDeadline(bool native, long spinUs)
    {
        if (!Watchable(native))
        {
            return;
        }

        RealTimeClock clock = Clock(native, spinUs);
        long deadline = clock.Timestamp + VirtualTime.Ms(4000); // room for the samples (about 100 ms, longer on a loaded machine) before it ends
        long end = 0;
        var waiter = new Waiter(() =>
        {
            bool woken = clock.WaitUntil(deadline, null);
            end = clock.Timestamp;
            return woken;
        });

        KernelView.AssertSleeps(waiter.Tid, "a wait without signal");

        Assert.False(waiter.Result());
        Assert.True(end >= deadline, $"ended {deadline - end} ns before its deadline");
    }

    [Theory]
    [MemberData(nameof(PathsAndSpins))]
    public void ASet_WakesASleepingWait_LongBeforeItsDeadline(bool native, long spinUs)
    {
        if (!Watchable(native))
        {
            return;
        }

        RealTimeClock clock = Clock(native, spinUs);
        ClockSignal signal = clock.CreateSignal();
        long deadline = clock.Timestamp + VirtualTime.Ms(60_000);
        var waiter = new Waiter(() => clock.WaitUntil(deadline, signal));

        KernelView.AssertSleeps(waiter.Tid, "a wait for a signal");
        Assert.False(waiter.Ended);
        signal.Set();

        Assert.True(waiter.Result()); // within 30 s: half the deadline
        Assert.True(signal.IsSet);
    }

    [Theory]
    [MemberData(nameof(Paths))]
    public void AWaitForTheSignalAlone_SleepsWithoutPolling_UntilSet(bool native)
    {
        if (!Watchable(native))
        {
            return;
        }

        RealTimeClock clock = Clock(native, 0);
        ClockSignal signal = clock.CreateSignal();
        var waiter = new Waiter(() => clock.WaitUntil(long.MaxValue, signal));

        KernelView.AssertSleeps(waiter.Tid, "a wait with no deadline"); // one that woke every millisecond to look would block ~100 times
        signal.Set();

        Assert.True(waiter.Result());
    }

    [Theory]
    [MemberData(nameof(Paths))]
    public void AfterReset_AWaitSleepsAgain_AndEndsAtItsDeadline(bool native)
    {
        if (!Watchable(native))
        {
            return;
        }

        RealTimeClock clock = Clock(native, 0);
        ClockSignal signal = clock.CreateSignal();
        signal.Set();
        Assert.True(clock.WaitUntil(clock.Timestamp + VirtualTime.Ms(60_000), signal)); // set: at once
        signal.Reset();
        Assert.False(signal.IsSet);

        long deadline = clock.Timestamp + VirtualTime.Ms(4000); // room for the samples (about 100 ms, longer on a loaded machine) before it ends
        long end = 0;
        var waiter = new Waiter(() =>
        {
            bool woken = clock.WaitUntil(deadline, signal);
            end = clock.Timestamp;
            return woken;
        });

        KernelView.AssertSleeps(waiter.Tid, "a wait after Reset"); // not woken at once, over and over, by the Set before

        Assert.False(waiter.Result());
        Assert.True(end >= deadline, $"ended {deadline - end} ns before its deadline");
    }

    [Theory]
    [MemberData(nameof(PathsAndSpins))]
    public void AShortWait_WithAnUnsetSignal_EndsAtOrAfterItsDeadline(bool native, long spinUs)
    {
        if (!Runs(native))
        {
            return;
        }

        RealTimeClock clock = Clock(native, spinUs);
        ClockSignal signal = clock.CreateSignal();
        for (int i = 0; i < 5; i++)
        {
            long deadline = clock.Timestamp + VirtualTime.Ms(5);
            long end = 0;
            var waiter = new Waiter(() =>
            {
                bool woken = clock.WaitUntil(deadline, signal);
                end = clock.Timestamp;
                return woken;
            });

            Assert.False(waiter.Result()); // within 30 s: its last 2 ms are not a wait for the signal alone
            Assert.True(end >= deadline, $"ended {deadline - end} ns before its deadline");
        }
    }

    [Theory]
    [MemberData(nameof(Paths))]
    public void ASetDuringTheSpin_EndsTheWait_AndAnUnsetSignalAtTheEndOfTheSpinDoesNot(bool native)
    {
        if (!Runs(native))
        {
            return;
        }

        RealTimeClock clock = Clock(native, 0);
        ClockSignal signal = clock.CreateSignal();

        // All of it within the spin: no sleep; the spin itself watches the signal.
        Assert.False(clock.WaitUntilSpinning(clock.Timestamp + VirtualTime.Ms(2), signal, VirtualTime.Ms(10)));
        Assert.False(clock.WaitUntilSpinning(clock.Timestamp + VirtualTime.Ms(2), null, VirtualTime.Ms(10)));

        var waiter = new Waiter(() => clock.WaitUntilSpinning(clock.Timestamp + VirtualTime.Ms(60_000), signal, VirtualTime.Ms(60_000)));
        if (OperatingSystem.IsLinux())
        {
            // Set once the waiter has spun for 5 ms of CPU time: well inside the spin, past the check before it.
            long started = KernelView.CpuNs(waiter.Tid);
            Assert.True(SpinWait.SpinUntil(() => waiter.Ended || KernelView.CpuNs(waiter.Tid) - started >= VirtualTime.Ms(5), TimeSpan.FromSeconds(30)), "the waiter did not spin");
            Assert.False(waiter.Ended);
        }

        signal.Set();

        Assert.True(waiter.Result());
    }

    [Fact]
    public void ANativeWait_SleepsOnTheSignalsFutexWord_UntilItsDeadlineOrWithoutOne()
    {
        if (!Watchable(native: true))
        {
            return;
        }

        RealTimeClock clock = Clock(native: true, 0);
        foreach (long deadline in new[] { clock.Timestamp + VirtualTime.Ms(60_000), long.MaxValue })
        {
            ClockSignal signal = clock.CreateSignal();
            IntPtr word = WordOf(signal);
            var waiter = new Waiter(() => clock.WaitUntil(deadline, signal));

            Assert.True(KernelView.AwaitFutexWait(waiter.Tid, word), "never seen asleep on the signal's word");
            ulong[] args = KernelView.BlockedIn(waiter.Tid)!.Value.Args;
            signal.Set();

            Assert.True(waiter.Result());
            Assert.Equal((ulong)KernelView.FutexWaitBitsetPrivate, args[1]);
            Assert.Equal(0UL, args[2]); // sleeps while the word is 0, not set
            Assert.Equal(deadline == long.MaxValue, args[3] == 0); // a timeout, absolute, or none
            Assert.Equal(0xffff_ffffUL, args[5] & 0xffff_ffffUL); // FUTEX_BITSET_MATCH_ANY
        }
    }

    [Fact]
    public void NativeWaitsWithoutASignal_AllocateNothing_TheThreadsIdleWordIsMadeOnce()
    {
        if (!Runs(native: true))
        {
            return;
        }

        RealTimeClock clock = Clock(native: true, 0);
        (long allocated, int[]? before, int[]? after) = LinuxNativeTests.OnNewThread(() =>
        {
            FieldInfo idle = typeof(RealTimeClock).GetField("t_idleWord", BindingFlags.NonPublic | BindingFlags.Static)!;
            for (int i = 0; i < 3; i++)
            {
                clock.WaitUntil(clock.Timestamp + VirtualTime.Ms(1), null); // the first wait makes the thread's word
            }

            var first = (int[]?)idle.GetValue(null);
            long bytes = GC.GetAllocatedBytesForCurrentThread();
            for (int i = 0; i < 20; i++)
            {
                clock.WaitUntil(clock.Timestamp + VirtualTime.Ms(1), null);
            }

            return (GC.GetAllocatedBytesForCurrentThread() - bytes, first, (int[]?)idle.GetValue(null));
        });

        Assert.Equal(0, allocated); // a loop thread's waits make no garbage
        Assert.NotNull(before);
        Assert.Same(before, after);
    }

    /// <summary>Whether the path can run here: the fallback anywhere, the futex calls where <see cref="LinuxNative.IsSupported"/>.</summary>
    private static bool Runs(bool native) => !native || LinuxNative.IsSupported;

    /// <summary>Whether the path can run and /proc can show the waiting thread (Linux).</summary>
    private static bool Watchable(bool native) => Runs(native) && OperatingSystem.IsLinux();

    private static RealTimeClock Clock(bool native, long spinUs) => new(TimeSpan.FromMicroseconds(spinUs), native);

    private static long StopwatchNs() => (long)(Stopwatch.GetTimestamp() * (1_000_000_000.0 / Stopwatch.Frequency));

    /// <summary>The address of a real-time signal's pinned futex word.</summary>
    private static IntPtr WordOf(ClockSignal signal)
    {
        var word = (int[])signal.GetType().GetProperty("Word")!.GetValue(signal)!;
        return Marshal.UnsafeAddrOfPinnedArrayElement(word, 0);
    }
}
