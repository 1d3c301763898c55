using System.Collections;
using System.Reflection;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>The virtual clock on its own: advancing, ordering, signals, visitors and argument checks.</summary>
public sealed class VirtualClockTests
{
    private static readonly TimeSpan JoinTimeout = TimeSpan.FromSeconds(30);

    [Fact]
    public void NewClock_StartsAtZero()
    {
        VirtualClock clock = DriveClock.CreateVirtual();

        Assert.Equal(0, clock.Timestamp);
        Assert.Equal(TimeSpan.Zero, clock.Now);
        Assert.True(clock.IsVirtual);
        Assert.Equal(TimeSpan.Zero, clock.Spin);
        Assert.Equal(0, clock.ParticipantCount);
        Assert.Equal(0, clock.Advances);
    }

    [Fact]
    public void Sleep_AdvancesExactly()
    {
        using var vt = new VirtualTime();

        vt.Clock.Sleep(TimeSpan.FromTicks(137_123)); // 13.7123 ms
        Assert.Equal(13_712_300, vt.Clock.Timestamp);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(20));
        Assert.Equal(33_712_300, vt.Clock.Timestamp);
        Assert.Equal(2, vt.Clock.Advances);

        vt.Clock.Sleep(TimeSpan.Zero); // returns at once, time stays
        Assert.Equal(33_712_300, vt.Clock.Timestamp);
        Assert.Equal(2, vt.Clock.Advances);
    }

    [Fact]
    public void ParticipantsWakingAtTheSameInstant_RunInRegistrationOrder()
    {
        using var vt = new VirtualTime();
        var order = new List<(string Name, long At)>();
        void Woke(string name)
        {
            lock (order)
            {
                order.Add((name, vt.Clock.Timestamp));
            }
        }

        // All three are due at 10 ms, but they queue their deadlines in the reverse of their registration order.
        var a = vt.Clock.StartThread("a", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(7));
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(3));
            Woke("a");
        });
        var b = vt.Clock.StartThread("b", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(4));
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(6));
            Woke("b");
        });
        var c = vt.Clock.StartThread("c", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(10));
            Woke("c");
        });

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(20));
        JoinAll(a, b, c);

        Assert.Equal([("a", VirtualTime.Ms(10)), ("b", VirtualTime.Ms(10)), ("c", VirtualTime.Ms(10))], order);
    }

    [Fact]
    public void Signal_WakesAWaiterAtTheCurrentInstant_WithoutAdvancingTime()
    {
        using var vt = new VirtualTime();
        ClockSignal signal = vt.Clock.CreateSignal();
        ClockSignal done = vt.Clock.CreateSignal();
        bool woken = false;
        long wokeAt = -1;
        var waiter = vt.Clock.StartThread("waiter", () =>
        {
            woken = vt.Clock.WaitUntil(vt.Clock.Timestamp + VirtualTime.Ms(1000), signal);
            wokeAt = vt.Clock.Timestamp;
            done.Set();
        });

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(5));
        long advances = vt.Clock.Advances;
        signal.Set();
        Assert.True(signal.IsSet);
        Assert.Equal(VirtualTime.Ms(5), vt.Clock.Timestamp);
        vt.Clock.Wait(done);
        JoinAll(waiter);

        Assert.True(woken);
        Assert.Equal(VirtualTime.Ms(5), wokeAt);
        Assert.Equal(VirtualTime.Ms(5), vt.Clock.Timestamp);
        Assert.Equal(advances, vt.Clock.Advances);
    }

    [Fact]
    public void SetSignal_StaysSetUntilReset_AndWaitsDoNotConsumeIt()
    {
        using var vt = new VirtualTime();
        ClockSignal signal = vt.Clock.CreateSignal();
        signal.Set();

        Assert.True(vt.Clock.WaitUntil(VirtualTime.Ms(50), signal));
        Assert.True(vt.Clock.WaitUntil(VirtualTime.Ms(50), signal));
        Assert.Equal(0, vt.Clock.Timestamp);

        signal.Reset();
        Assert.False(signal.IsSet);
        Assert.False(vt.Clock.WaitUntil(VirtualTime.Ms(50), signal));
        Assert.Equal(VirtualTime.Ms(50), vt.Clock.Timestamp);
    }

    [Fact]
    public void WaitUntil_PastDeadline_ReturnsFalseAtOnce()
    {
        using var vt = new VirtualTime();
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(10));
        long advances = vt.Clock.Advances;
        ClockSignal unset = vt.Clock.CreateSignal();
        ClockSignal set = vt.Clock.CreateSignal();
        set.Set();

        Assert.False(vt.Clock.WaitUntil(VirtualTime.Ms(5), null));
        Assert.False(vt.Clock.WaitUntil(VirtualTime.Ms(10), null)); // now is not in the future either
        Assert.False(vt.Clock.WaitUntil(VirtualTime.Ms(5), unset));
        Assert.True(vt.Clock.WaitUntil(VirtualTime.Ms(5), set)); // the signal is checked first

        Assert.Equal(VirtualTime.Ms(10), vt.Clock.Timestamp);
        Assert.Equal(advances, vt.Clock.Advances);
    }

    [Fact]
    public void NonParticipant_Sleep_AloneOnTheClock_AdvancesExactly()
    {
        VirtualClock clock = DriveClock.CreateVirtual();

        clock.Sleep(TimeSpan.FromMilliseconds(7)); // this thread is a visitor for the length of the wait

        Assert.Equal(VirtualTime.Ms(7), clock.Timestamp);
        Assert.Equal(0, clock.ParticipantCount);
    }

    [Fact]
    public void NonParticipant_Sleep_BesideAParticipant_WakesAtItsDeadline()
    {
        using var vt = new VirtualTime();
        var visitor = new Thread(() => vt.Clock.Sleep(TimeSpan.FromMilliseconds(7))) { IsBackground = true, Name = "visitor" };
        visitor.Start();

        // This thread holds time at 0 until the visitor is parked (it counts as a participant while it waits).
        Assert.True(SpinWait.SpinUntil(() => vt.Clock.ParticipantCount == 2, JoinTimeout));
        Assert.Equal(0, vt.Clock.Timestamp);

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(6));
        Assert.Equal(2, vt.Clock.ParticipantCount); // still waiting at 6 ms
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(2));
        Assert.Equal(1, vt.Clock.ParticipantCount); // woke at 7 ms and left
        Assert.Equal(3, vt.Clock.Advances); // 0 -> 6 -> 7 -> 8
        JoinAll(visitor);
    }

    [Fact]
    public void TimeDoesNotAdvance_WhileAParticipantIsBusyOutsideTheClock()
    {
        VirtualClock clock = DriveClock.CreateVirtual(); // after the setup, this thread does not take part: it only watches
        using var busyRunning = new ManualResetEventSlim(false);
        using var release = new ManualResetEventSlim(false);
        long waiterWokeAt = -1;
        long busyAfterRelease = -1;

        // This thread holds time while both register, then leaves. The waiter, registered first, runs
        // first and parks on a deadline; then the busy one gets the baton.
        Thread waiter;
        Thread busy;
        using (clock.Participate("setup"))
        {
            waiter = clock.StartThread("waiter", () =>
            {
                clock.Sleep(TimeSpan.FromMilliseconds(10));
                waiterWokeAt = clock.Timestamp;
            });
            busy = clock.StartThread("busy", () =>
            {
                busyRunning.Set();
                release.Wait(); // blocked outside the clock
                busyAfterRelease = clock.Timestamp;
            });
        }

        Assert.True(busyRunning.Wait(JoinTimeout));
        Assert.Equal(0, clock.Timestamp); // the waiter is parked at 10 ms, but the busy participant holds time
        Assert.Equal(0, clock.Advances);
        Assert.Equal(-1, Volatile.Read(ref waiterWokeAt));
        release.Set();
        JoinAll(busy, waiter);

        Assert.Equal(0, busyAfterRelease);
        Assert.Equal(VirtualTime.Ms(10), waiterWokeAt);
        Assert.Equal(VirtualTime.Ms(10), clock.Timestamp);
        Assert.Equal(0, clock.ParticipantCount);
    }

    [Fact]
    public void Participate_TwiceOnOneThread_IsANoOpScope()
    {
        using var vt = new VirtualTime();
        Assert.Equal(1, vt.Clock.ParticipantCount);

        IDisposable inner = vt.Clock.Participate("again");
        Assert.Equal(1, vt.Clock.ParticipantCount);
        inner.Dispose();
        inner.Dispose();

        Assert.Equal(1, vt.Clock.ParticipantCount); // the outer participation is intact
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(3));
        Assert.Equal(VirtualTime.Ms(3), vt.Clock.Timestamp);
    }

    [Fact]
    public void Participate_InASecondVirtualClock_ThrowsInvalidOperation()
    {
        using var vt = new VirtualTime();
        VirtualClock other = DriveClock.CreateVirtual();

        var ex = Assert.Throws<InvalidOperationException>(() => other.Participate("second"));
        Assert.Contains("already takes part in another virtual clock as 'test'", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, other.ParticipantCount);
    }

    [Fact]
    public void Participate_ScopeEnded_LeavesTheClock()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        using (clock.Participate("scope"))
        {
            Assert.Equal(1, clock.ParticipantCount);
        }

        Assert.Equal(0, clock.ParticipantCount);
    }

    [Fact]
    public void SignalFromAnotherClock_ThrowsArgument()
    {
        using var vt = new VirtualTime();
        ClockSignal foreignVirtual = DriveClock.CreateVirtual().CreateSignal();
        ClockSignal foreignReal = DriveClock.RealTime.CreateSignal();

        Assert.Equal("signal", Assert.Throws<ArgumentException>(() => vt.Clock.WaitUntil(VirtualTime.Ms(5), foreignVirtual)).ParamName);
        Assert.Equal("signal", Assert.Throws<ArgumentException>(() => vt.Clock.WaitUntil(VirtualTime.Ms(5), foreignReal)).ParamName);
        Assert.Equal("signal", Assert.Throws<ArgumentException>(() => vt.Clock.Wait(foreignVirtual)).ParamName);
        Assert.Contains("The signal was created by another clock.", Assert.Throws<ArgumentException>(() => vt.Clock.WaitUntil(0, foreignVirtual)).Message, StringComparison.Ordinal);
        Assert.Equal(0, vt.Clock.Timestamp);
    }

    [Fact]
    public void WaitUntil_ForeverWithoutSignal_ThrowsArgument()
    {
        using var vt = new VirtualTime();

        var ex = Assert.Throws<ArgumentException>(() => vt.Clock.WaitUntil(long.MaxValue, null));

        Assert.Equal("deadline", ex.ParamName);
        Assert.Contains("Waiting forever with no signal would never return.", ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void Wait_NullSignal_ThrowsArgumentNull()
    {
        using var vt = new VirtualTime();

        Assert.Equal("signal", Assert.Throws<ArgumentNullException>(() => vt.Clock.Wait(null!)).ParamName);
    }

    [Fact]
    public void Sleep_Negative_ThrowsArgumentOutOfRange()
    {
        using var vt = new VirtualTime();

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => vt.Clock.Sleep(TimeSpan.FromTicks(-1)));

        Assert.Equal("duration", ex.ParamName);
        Assert.Equal(0, vt.Clock.Timestamp);
    }

    [Fact]
    public void AWaiterWokenEarlyByItsSignal_LeavesNoDeadlineBehind_TimeMovesToTheNextLiveOne()
    {
        using var vt = new VirtualTime();
        ClockSignal signal = vt.Clock.CreateSignal();
        bool woken = false;
        long wokeAt = -1, sleptUntil = -1;
        var waiter = vt.Clock.StartThread("waiter", () =>
        {
            woken = vt.Clock.WaitUntil(VirtualTime.Ms(10), signal);
            wokeAt = vt.Clock.Timestamp;
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(20)); // its first wait's 10 ms is stale now
            sleptUntil = vt.Clock.Timestamp;
        });

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(5));
        long advances = vt.Clock.Advances;
        signal.Set();
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(30));
        JoinAll(waiter);

        Assert.True(woken);
        Assert.Equal(VirtualTime.Ms(5), wokeAt);
        Assert.Equal(VirtualTime.Ms(25), sleptUntil);
        Assert.Equal(VirtualTime.Ms(35), vt.Clock.Timestamp);
        Assert.Equal(advances + 2, vt.Clock.Advances); // 5 -> 25 -> 35: never to the stale 10
    }

    [Fact]
    public void SleepZero_ReturnsAtOnce_WithoutLettingAReadyParticipantRunFirst()
    {
        using var vt = new VirtualTime();
        var log = new List<string>();
        var other = vt.Clock.StartThread("other", () =>
        {
            lock (log)
            {
                log.Add("other");
            }
        });

        // 'other' is registered and ready, but this thread holds the baton: a wait that is over before it starts keeps it.
        vt.Clock.Sleep(TimeSpan.Zero);
        Assert.False(vt.Clock.WaitUntil(vt.Clock.Timestamp, null));
        lock (log)
        {
            log.Add("test");
        }

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1));
        JoinAll(other);

        Assert.Equal(["test", "other"], log);
    }

    [Fact]
    public void Sleep_LongerThanTheTimeLeft_EndsAtTheLastTimestamp()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        long wokeAt = -1;
        var sleeper = clock.StartThread("sleeper", () =>
        {
            clock.Sleep(TimeSpan.FromMilliseconds(1));
            clock.Sleep(TimeSpan.FromTicks(long.MaxValue / 100)); // 1 ms + this overflows a long of nanoseconds
            wokeAt = clock.Timestamp;
        });

        JoinAll(sleeper); // a wait until long.MaxValue itself ("no deadline") would never end

        Assert.Equal(long.MaxValue - 1, wokeAt);
    }

    [Theory]
    [InlineData(1L, 2L, 3L)]
    [InlineData(5L, 0L, 5L)]
    [InlineData(0L, 5L, 5L)]
    [InlineData(-7L, 3L, -4L)]
    [InlineData(long.MaxValue, 1L, long.MaxValue)]
    [InlineData(long.MaxValue - 10, 100L, long.MaxValue)]
    [InlineData(long.MaxValue, long.MaxValue, long.MaxValue)]
    [InlineData(long.MinValue, -1L, long.MinValue)]
    [InlineData(-10L, long.MinValue, long.MinValue)]
    [InlineData(long.MaxValue, long.MinValue, -1L)]
    public void SaturatingAdd_IsTheSum_OrTheEndOfTheRangeItWouldOverflow(long a, long b, long expected)
    {
        Assert.Equal(expected, DriveClock.SaturatingAdd(a, b));
    }

    [Theory]
    [InlineData(0, 0)]
    [InlineData(-15, -1_500)]
    [InlineData(long.MaxValue / 100, long.MaxValue / 100 * 100)] // the last tick that converts exactly
    [InlineData((long.MaxValue / 100) + 1, long.MaxValue)] // and the first beyond it
    [InlineData(long.MinValue / 100, long.MinValue / 100 * 100)]
    [InlineData((long.MinValue / 100) - 1, long.MinValue)]
    public void ToNanoseconds_IsTheTicksTimes100_SaturatingJustBeyondTheRange(long ticks, long expected)
    {
        Assert.Equal(expected, DriveClock.ToNanoseconds(TimeSpan.FromTicks(ticks)));
    }

    [Fact]
    public void StartThread_StartsANamedBackgroundThread()
    {
        using var vt = new VirtualTime();
        string? name = null;
        Thread t = vt.Clock.StartThread("named", () => name = Thread.CurrentThread.Name);

        Assert.True(t.IsBackground); // an engine thread left behind must not keep the process alive
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1));
        JoinAll(t);
        Assert.Equal("named", name);
    }

    [Fact]
    public void AWaitWokenByItsSignal_DoesNotMakeTheNextWaitSaySignaled()
    {
        using var vt = new VirtualTime();
        ClockSignal signal = vt.Clock.CreateSignal();
        var setter = vt.Clock.StartThread("setter", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(5));
            signal.Set();
        });

        Assert.True(vt.Clock.WaitUntil(VirtualTime.Ms(10), signal)); // parks; the signal wakes it at 5 ms
        Assert.Equal(VirtualTime.Ms(5), vt.Clock.Timestamp);
        signal.Reset();
        Assert.False(vt.Clock.WaitUntil(VirtualTime.Ms(20), signal)); // parks again and reaches its deadline: not the signal
        Assert.Equal(VirtualTime.Ms(20), vt.Clock.Timestamp);
        JoinAll(setter);
    }

    [Fact]
    public void AThreadWhoseParticipationEnded_MayTakePartInAnotherClock()
    {
        VirtualClock first = DriveClock.CreateVirtual();
        using (first.Participate("first"))
        {
            first.Sleep(TimeSpan.FromMilliseconds(1));
        }

        VirtualClock second = DriveClock.CreateVirtual();
        using (second.Participate("second")) // the thread no longer counts as the first clock's
        {
            Assert.Equal(1, second.ParticipantCount);
            second.Sleep(TimeSpan.FromMilliseconds(3));
            Assert.Equal(VirtualTime.Ms(3), second.Timestamp);
        }

        Assert.Equal(0, first.ParticipantCount);
        Assert.Equal(0, second.ParticipantCount);
    }

    [Fact]
    public void WhenTheRunningParticipantLeavesWhileTheOthersWaitForASignal_ASignalSetFromOutsideWakesThem()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        ClockSignal signal = clock.CreateSignal();
        long wokeAt = -1;
        Thread waiter;
        using (clock.Participate("setup"))
        {
            waiter = clock.StartThread("waiter", () =>
            {
                clock.Wait(signal);
                wokeAt = clock.Timestamp;
            });
            clock.Sleep(TimeSpan.FromMilliseconds(1)); // the waiter runs and parks on the signal, with no deadline
        }

        // Nobody holds the baton now; this thread no longer takes part.
        signal.Set();
        JoinAll(waiter);

        Assert.Equal(VirtualTime.Ms(1), wokeAt);
        Assert.Equal(0, clock.ParticipantCount);
    }

    [Fact]
    public void ASignalSetFromOutside_WakesAVisitorThatWaitsForItAlone()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        ClockSignal signal = clock.CreateSignal();
        bool woken = false;
        var visitor = new Thread(() => woken = clock.WaitUntil(long.MaxValue, signal)) { IsBackground = true, Name = "visitor" };
        visitor.Start();
        Assert.True(SpinWait.SpinUntil(() => clock.ParticipantCount == 1, JoinTimeout)); // parked: it counts while it waits

        signal.Set(); // from this thread, which does not take part
        JoinAll(visitor);

        Assert.True(woken);
        Assert.Equal(0, clock.ParticipantCount);
        Assert.Equal(0, clock.Timestamp);
    }

    [Fact]
    public void WaitUntilSpinning_OnAVirtualClock_IgnoresTheSpinAndMeasuresNoOvershoot()
    {
        using var vt = new VirtualTime();

        Assert.False(vt.Clock.WaitUntilSpinning(VirtualTime.Ms(5), null, VirtualTime.Ms(1), out long overshoot));

        Assert.Equal(-1, overshoot); // no wake-up of the operating system's to learn from
        Assert.Equal(VirtualTime.Ms(5), vt.Clock.Timestamp);
    }

    [Fact]
    public void WaitsForASignalEndedByTheirDeadlineOrByTheSignal_LeaveNoEntryInTheSignalsWaiters()
    {
        using var vt = new VirtualTime();
        ClockSignal signal = vt.Clock.CreateSignal();
        for (int i = 1; i <= 100; i++)
        {
            Assert.False(vt.Clock.WaitUntil(VirtualTime.Ms(i), signal)); // as a task's loop waits each tick: for its deadline or its stop signal
        }

        Assert.Equal(0, WaitersOf(signal)); // not one entry left per tick

        var waiter = vt.Clock.StartThread("waiter", () => vt.Clock.Wait(signal));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1)); // it runs and parks on the signal
        Assert.Equal(1, WaitersOf(signal));
        signal.Set();
        Assert.Equal(0, WaitersOf(signal));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1)); // lets the woken waiter run and end
        JoinAll(waiter);
    }

    [Fact]
    public void StartThread_RefusesANullName_WithoutTakingPartInTheClock()
    {
        using var vt = new VirtualTime();

        Assert.Equal("name", Assert.Throws<ArgumentNullException>(() => vt.Clock.StartThread(null!, () => { })).ParamName);

        Assert.Equal(1, vt.Clock.ParticipantCount); // only the test: no participant registered for a thread never started
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1));
        Assert.Equal(VirtualTime.Ms(1), vt.Clock.Timestamp);
    }

    [Fact]
    public void StartThread_RefusesANullBody_AtTheCall_NotWithACrashOnTheNewThread()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        var release = new ManualResetEventSlim();
        Thread holder = clock.StartThread("holder", release.Wait); // holds the baton (busy outside the clock) until released
        try
        {
            Assert.Equal("body", Assert.Throws<ArgumentNullException>(() => clock.StartThread("no body", null!)).ParamName);
            Assert.Equal(1, clock.ParticipantCount); // the holder only
        }
        finally
        {
            if (clock.ParticipantCount == 1)
            {
                release.Set();
                JoinAll(holder);
                release.Dispose();
            }

            // Otherwise a thread with no body waits for the baton: handing it on would end the test host with a
            // NullReferenceException on that thread, so the holder keeps it (a background thread, blocked on an
            // event left undisposed).
        }
    }

    [Fact]
    public void AVisitorsWaits_DoNotUpsetTheRegistrationOrderOfTheParticipantsAfterThem()
    {
        VirtualClock clock = DriveClock.CreateVirtual(); // the test thread is no participant: each of its waits is a visitor's
        ClockSignal go = clock.CreateSignal();
        var order = new System.Collections.Concurrent.ConcurrentQueue<string>();
        long due = VirtualTime.Ms(100);
        void Body(string name)
        {
            clock.Wait(go);
            clock.WaitUntil(due, null); // both due at the same instant: registration order decides
            order.Enqueue(name);
        }

        Thread a = clock.StartThread("a", () => Body("a"));
        for (int i = 0; i < 3; i++)
        {
            clock.Sleep(TimeSpan.FromMilliseconds(1));
        }

        Thread b = clock.StartThread("b", () => Body("b"));
        go.Set();
        JoinAll(a, b);

        Assert.Equal(["a", "b"], order);
        Assert.Equal(due, clock.Timestamp);
    }

    /// <summary>How many participants a virtual signal holds as waiting for it (its private list: nothing public tells).</summary>
    private static int WaitersOf(ClockSignal signal) =>
        ((ICollection)signal.GetType().GetField("_waiters", BindingFlags.Instance | BindingFlags.NonPublic)!.GetValue(signal)!).Count;

    private static void JoinAll(params Thread[] threads)
    {
        foreach (Thread t in threads)
        {
            Assert.True(t.Join(JoinTimeout), $"{t.Name} did not end");
        }
    }
}
