namespace ClumsyCore.Tests.Scheduling;

/// <summary>The <see cref="TimeProvider"/> view of a <see cref="DriveClock"/>; virtual-clock cases are driven from the test thread.</summary>
public sealed class TimeProviderTests
{
    private static readonly AsyncLocal<string?> s_flowing = new();

    [Fact]
    public void VirtualView_TimestampsAreTheClocksNanoseconds_AndUtcIsTheStartPlusVirtualTime()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        Assert.Same(time, vt.Clock.AsTimeProvider());
        Assert.Same(vt.Clock, time.Clock);
        Assert.Equal(1_000_000_000, time.TimestampFrequency);
        Assert.Equal(DateTimeOffset.UnixEpoch, time.VirtualUtcStart);
        Assert.Same(TimeZoneInfo.Utc, time.LocalTimeZone);

        long t0 = time.GetTimestamp();
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1500));
        Assert.Equal(vt.Clock.Timestamp, time.GetTimestamp());
        Assert.Equal(TimeSpan.FromMilliseconds(1500), time.GetElapsedTime(t0));
        Assert.Equal(DateTimeOffset.UnixEpoch.AddMilliseconds(1500), time.GetUtcNow());

        var start = new DateTimeOffset(2026, 3, 1, 8, 0, 0, TimeSpan.FromHours(1));
        var own = new DriveClockTimeProvider(vt.Clock, start);
        Assert.Equal(start.AddMilliseconds(1500), own.GetUtcNow());
        Assert.Equal(TimeSpan.Zero, own.GetUtcNow().Offset);
    }

    [Fact]
    public void RealTimeView_FollowsTheRealTimeClockAndTheSystemsUtc()
    {
        DriveClockTimeProvider time = DriveClock.RealTime.AsTimeProvider();
        Assert.Null(time.VirtualUtcStart);
        Assert.Equal(TimeProvider.System.LocalTimeZone, time.LocalTimeZone);
        long before = DriveClock.RealTime.Timestamp;
        long ts = time.GetTimestamp();
        long after = DriveClock.RealTime.Timestamp;
        Assert.InRange(ts, before, after);

        DateTimeOffset utcBefore = TimeProvider.System.GetUtcNow();
        DateTimeOffset utc = time.GetUtcNow();
        DateTimeOffset utcAfter = TimeProvider.System.GetUtcNow();
        Assert.InRange(utc, utcBefore, utcAfter);
        Assert.Throws<ArgumentException>(() => new DriveClockTimeProvider(DriveClock.RealTime, DateTimeOffset.UnixEpoch));
    }

    [Fact]
    public void RealTimeView_TimersAreTheSystems_AndFire()
    {
        using var fired = new ManualResetEventSlim();
        using ITimer timer = DriveClock.RealTime.AsTimeProvider().CreateTimer(_ => fired.Set(), null, TimeSpan.FromMilliseconds(1), Timeout.InfiniteTimeSpan);
        Assert.True(fired.Wait(TimeSpan.FromSeconds(30)));
    }

    [Fact]
    public void VirtualTimer_DueInTheFarFuture_DoesNotFire_AndDurationsSaturate()
    {
        // TimeSpan.MaxValue * 100 overflowed to -100 ns: a timer due "never" fired at once, and a wait that long returned at once.
        Assert.Equal(long.MaxValue, DriveClock.ToNanoseconds(TimeSpan.MaxValue));
        Assert.Equal(long.MinValue, DriveClock.ToNanoseconds(TimeSpan.MinValue));
        Assert.Equal(long.MaxValue / 100 * 100, DriveClock.ToNanoseconds(TimeSpan.FromTicks(long.MaxValue / 100)));
        Assert.Equal(1_500_000_000L, DriveClock.ToNanoseconds(TimeSpan.FromMilliseconds(1500)));

        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        int fired = 0;
        using ITimer timer = time.CreateTimer(_ => Interlocked.Increment(ref fired), null, TimeSpan.MaxValue, Timeout.InfiniteTimeSpan);
        vt.Clock.Sleep(TimeSpan.FromDays(365));
        Assert.Equal(0, Volatile.Read(ref fired));
    }

    [Fact]
    public void VirtualTimer_FiresWhenVirtualTimeReachesIt_OnItsOwnParticipatingThread_ThenTheThreadLeaves()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        var fired = new List<(long At, object? State, string? Thread)>();
        using ITimer timer = time.CreateTimer(s => fired.Add((vt.Clock.Timestamp, s, Thread.CurrentThread.Name)), "state", TimeSpan.FromMilliseconds(250), Timeout.InfiniteTimeSpan);
        Assert.Equal(1, time.PendingTimers);
        Assert.Equal(2, vt.Clock.ParticipantCount); // the test and the timer thread

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(249));
        Assert.Empty(fired);
        vt.Clock.Sleep(TimeSpan.FromSeconds(1));

        Assert.Equal([(VirtualTime.Ms(250), (object?)"state", (string?)"DriveClockTimeProvider.Timers")], fired);
        Assert.Equal(0, time.PendingTimers);
        Assert.Equal(1, vt.Clock.ParticipantCount); // nothing pending: the timer thread is gone
    }

    [Fact]
    public void PeriodicTimer_FiresEveryPeriodAfterItWasDue_ChangeAndDisposeTakeEffect()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        var fired = new List<long>();
        ITimer timer = time.CreateTimer(_ => fired.Add(vt.Clock.Timestamp), null, TimeSpan.FromMilliseconds(100), TimeSpan.FromMilliseconds(50));

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(275));
        Assert.Equal([VirtualTime.Ms(100), VirtualTime.Ms(150), VirtualTime.Ms(200), VirtualTime.Ms(250)], fired);

        Assert.True(timer.Change(TimeSpan.FromMilliseconds(500), Timeout.InfiniteTimeSpan)); // from now (275): once at 775
        vt.Clock.Sleep(TimeSpan.FromSeconds(2));
        Assert.Equal(VirtualTime.Ms(775), fired[^1]);
        Assert.Equal(5, fired.Count);

        Assert.True(timer.Change(TimeSpan.FromMilliseconds(10), TimeSpan.FromMilliseconds(10)));
        Assert.True(timer.Change(Timeout.InfiniteTimeSpan, Timeout.InfiniteTimeSpan)); // disabled again
        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
        Assert.Equal(5, fired.Count);

        Assert.True(timer.Change(TimeSpan.FromMilliseconds(10), TimeSpan.Zero)); // a zero period fires once
        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
        Assert.Equal(6, fired.Count);

        Assert.True(timer.Change(TimeSpan.FromMilliseconds(10), TimeSpan.FromMilliseconds(10)));
        timer.Dispose();
        Assert.False(timer.Change(TimeSpan.Zero, Timeout.InfiniteTimeSpan));
        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
        Assert.Equal(6, fired.Count);
        Assert.Equal(0, time.PendingTimers);
    }

    [Fact]
    public void TimersDueAtTheSameInstant_FireInTheOrderTheyWereSet()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        var order = new List<int>();
        var timers = new List<ITimer>();
        for (int i = 0; i < 5; i++)
        {
            int n = i;
            timers.Add(time.CreateTimer(_ => order.Add(n), null, TimeSpan.FromMilliseconds(i % 2 == 0 ? 100 : 50), Timeout.InfiniteTimeSpan));
        }

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(200));
        Assert.Equal([1, 3, 0, 2, 4], order);
        timers.ForEach(t => t.Dispose());
    }

    [Fact]
    public void TaskDelay_CancellationAfter_AndPeriodicTimer_RunOnVirtualTime()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();

        Task delay = Task.Delay(TimeSpan.FromSeconds(5), time);
        using var cts = new CancellationTokenSource(TimeSpan.FromSeconds(2), time);
        using var periodic = new PeriodicTimer(TimeSpan.FromSeconds(1), time);
        ValueTask<bool> tick = periodic.WaitForNextTickAsync();

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(999));
        Assert.False(tick.IsCompleted);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(2));
        Assert.True(tick.IsCompleted);
        Assert.False(cts.IsCancellationRequested);
        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
        Assert.True(cts.IsCancellationRequested);
        Assert.False(delay.IsCompleted);
        vt.Clock.Sleep(TimeSpan.FromSeconds(3));
        Assert.True(delay.IsCompletedSuccessfully);
        Assert.Equal(TimeSpan.FromMilliseconds(5001), vt.Clock.Now);
    }

    [Fact]
    public void VirtualTimer_RunsItsCallbackInTheExecutionContextItWasCreatedIn()
    {
        using var vt = new VirtualTime();
        string? seen = null;
        s_flowing.Value = "created here";
        using ITimer timer = vt.Clock.AsTimeProvider().CreateTimer(_ => seen = s_flowing.Value, null, TimeSpan.FromMilliseconds(1), Timeout.InfiniteTimeSpan);
        s_flowing.Value = null;
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(2));
        Assert.Equal("created here", seen);
    }

    [Fact]
    public void CreateTimer_RefusesBadArguments()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        Assert.Throws<ArgumentNullException>(() => time.CreateTimer(null!, null, TimeSpan.Zero, TimeSpan.Zero));
        Assert.Throws<ArgumentOutOfRangeException>(() => time.CreateTimer(_ => { }, null, TimeSpan.FromMilliseconds(-2), Timeout.InfiniteTimeSpan));
        Assert.Throws<ArgumentOutOfRangeException>(() => time.CreateTimer(_ => { }, null, TimeSpan.Zero, TimeSpan.FromTicks(-1)));
        Assert.Throws<ArgumentNullException>(() => new DriveClockTimeProvider(null!));
        using ITimer t = time.CreateTimer(_ => { }, null, Timeout.InfiniteTimeSpan, Timeout.InfiniteTimeSpan);
        Assert.Throws<ArgumentOutOfRangeException>(() => t.Change(TimeSpan.FromMilliseconds(-5), Timeout.InfiniteTimeSpan));
        Assert.Equal(0, time.PendingTimers);
    }

    [Fact]
    public void ATimerSetEarlierThanTheOneTheTimerThreadWaitsFor_FiresOnTime_FromTheSameThread()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        var fired = new List<(string Name, long At)>();
        using ITimer late = time.CreateTimer(_ => fired.Add(("late", vt.Clock.Timestamp)), null, TimeSpan.FromSeconds(1), Timeout.InfiniteTimeSpan);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(10)); // the timer thread now waits for 1 s

        using ITimer early = time.CreateTimer(_ => fired.Add(("early", vt.Clock.Timestamp)), null, TimeSpan.FromMilliseconds(100), Timeout.InfiniteTimeSpan);
        Assert.Equal(2, vt.Clock.ParticipantCount); // the test and the one timer thread
        Assert.Equal(2, time.PendingTimers);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(200));
        Assert.Equal([("early", VirtualTime.Ms(110))], fired);

        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
        Assert.Equal([("early", VirtualTime.Ms(110)), ("late", VirtualTime.Ms(1000))], fired);
    }

    [Fact]
    public void ATimerDisposedByTheCallbackOfOneDueAtTheSameInstant_DoesNotFire()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        var fired = new List<string>();
        ITimer? second = null;
        using ITimer first = time.CreateTimer(_ =>
        {
            fired.Add("first");
            second!.Dispose();
        }, null, TimeSpan.FromMilliseconds(50), Timeout.InfiniteTimeSpan);
        second = time.CreateTimer(_ => fired.Add("second"), null, TimeSpan.FromMilliseconds(50), Timeout.InfiniteTimeSpan);

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));

        Assert.Equal(["first"], fired);
    }

    [Fact]
    public void DisposeAsync_CancelsAVirtualTimer()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        int fired = 0;
        ITimer timer = time.CreateTimer(_ => fired++, null, TimeSpan.FromMilliseconds(10), TimeSpan.FromMilliseconds(10));

        ValueTask disposing = timer.DisposeAsync();

        Assert.True(disposing.IsCompletedSuccessfully);
        Assert.Equal(0, time.PendingTimers);
        Assert.False(timer.Change(TimeSpan.Zero, Timeout.InfiniteTimeSpan));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));
        Assert.Equal(0, fired);
    }

    [Fact]
    public void AVirtualTimerCreatedWithTheExecutionContextsFlowSuppressed_StillFires()
    {
        using var vt = new VirtualTime();
        string? seen = "not fired";
        s_flowing.Value = "created here";
        ITimer timer;
        using (ExecutionContext.SuppressFlow())
        {
            timer = vt.Clock.AsTimeProvider().CreateTimer(s => seen = s_flowing.Value + " " + (string?)s, "state", TimeSpan.FromMilliseconds(1), Timeout.InfiniteTimeSpan);
        }

        s_flowing.Value = null;
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(2));
        timer.Dispose();

        Assert.Equal(" state", seen); // no context captured: the callback runs in the timer thread's own, where nothing flows
    }

    [Fact]
    public void BadArguments_AreRefusedWithTheirNameAndWhy()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();

        var due = Assert.Throws<ArgumentOutOfRangeException>(() => time.CreateTimer(_ => { }, null, TimeSpan.FromMilliseconds(-2), Timeout.InfiniteTimeSpan));
        Assert.Equal("dueTime", due.ParamName);
        Assert.Contains("must be zero or more, or Timeout.InfiniteTimeSpan", due.Message, StringComparison.Ordinal);
        Assert.Equal("period", Assert.Throws<ArgumentOutOfRangeException>(() => time.CreateTimer(_ => { }, null, TimeSpan.Zero, TimeSpan.FromTicks(-1))).ParamName);

        var start = Assert.Throws<ArgumentException>(() => new DriveClockTimeProvider(DriveClock.RealTime, DateTimeOffset.UnixEpoch));
        Assert.Equal("virtualUtcStart", start.ParamName);
        Assert.Contains("a start time applies to a virtual clock only", start.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void ATimerDisposedWhileTheTimerThreadWaitsForIt_DoesNotKeepTheNextTimerOfThatInstantFromFiring()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        var fired = new List<(string Name, long At)>();
        ITimer first = time.CreateTimer(_ => fired.Add(("first", vt.Clock.Timestamp)), null, TimeSpan.FromMilliseconds(50), Timeout.InfiniteTimeSpan);
        using ITimer second = time.CreateTimer(_ => fired.Add(("second", vt.Clock.Timestamp)), null, TimeSpan.FromMilliseconds(50), Timeout.InfiniteTimeSpan);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(10)); // the timer thread now waits for 50 ms

        first.Dispose(); // wakes nobody: its entry stays queued, stale, ahead of the second's
        Assert.Equal(1, time.PendingTimers);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));

        Assert.Equal([("second", VirtualTime.Ms(50))], fired);
    }

    [Fact]
    public void APeriodicTimerSetAgain_FiresBeforeATimerSetLaterForTheSameInstant()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        var fired = new List<(string Name, long At)>();
        using ITimer periodic = time.CreateTimer(_ => fired.Add(("periodic", vt.Clock.Timestamp)), null, TimeSpan.FromMilliseconds(10), TimeSpan.FromMilliseconds(10));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(15)); // it fired at 10 and was set again, at 10, for 20

        using ITimer once = time.CreateTimer(_ => fired.Add(("once", vt.Clock.Timestamp)), null, TimeSpan.FromMilliseconds(5), Timeout.InfiniteTimeSpan); // set at 15, also for 20
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(10));

        Assert.Equal([("periodic", VirtualTime.Ms(10)), ("periodic", VirtualTime.Ms(20)), ("once", VirtualTime.Ms(20))], fired);
    }

    [Fact]
    public void ATimerNotSet_StartsNoTimerThread_NorASecondOneBesideTheRunningOne()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        int fired = 0;

        using ITimer idle = time.CreateTimer(_ => fired++, null, Timeout.InfiniteTimeSpan, Timeout.InfiniteTimeSpan);
        Assert.Equal(1, vt.Clock.ParticipantCount); // the test alone
        Assert.Equal(0, time.PendingTimers);

        using ITimer set = time.CreateTimer(_ => fired++, null, TimeSpan.FromSeconds(1), Timeout.InfiniteTimeSpan);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1)); // the timer thread runs and waits for 1 s
        Assert.Equal(2, vt.Clock.ParticipantCount);
        Assert.True(idle.Change(Timeout.InfiniteTimeSpan, TimeSpan.FromMilliseconds(5)));
        Assert.Equal(2, vt.Clock.ParticipantCount);

        vt.Clock.Sleep(TimeSpan.FromSeconds(2));
        Assert.Equal(1, fired);
        Assert.Equal(1, vt.Clock.ParticipantCount); // no timer pending: the thread has left
    }

    [Fact]
    public void Change_RefusesABadDueTimeOrPeriod_WithItsName_AndLeavesTheTimerAsItWas()
    {
        using var vt = new VirtualTime();
        DriveClockTimeProvider time = vt.Clock.AsTimeProvider();
        int fired = 0;
        using ITimer timer = time.CreateTimer(_ => fired++, null, TimeSpan.FromMilliseconds(10), Timeout.InfiniteTimeSpan);

        Assert.Equal("dueTime", Assert.Throws<ArgumentOutOfRangeException>(() => timer.Change(TimeSpan.FromMilliseconds(-2), Timeout.InfiniteTimeSpan)).ParamName);
        var period = Assert.Throws<ArgumentOutOfRangeException>(() => timer.Change(TimeSpan.Zero, TimeSpan.FromMilliseconds(-2)));
        Assert.Equal("period", period.ParamName);

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(50));
        Assert.Equal(1, fired); // once, at 10 ms, as it was set
    }
}
