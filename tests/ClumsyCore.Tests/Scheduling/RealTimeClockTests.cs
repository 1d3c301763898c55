using System.Diagnostics;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>The real-time path works; outcomes only (lower bounds at most), never exact times.</summary>
public sealed class RealTimeClockTests
{
    private static readonly TimeSpan Generous = TimeSpan.FromSeconds(30);

    private static DriveTaskOptions Options(double intervalMs, DriveClock? clock = null) => new()
    {
        Clock = clock ?? DriveClock.RealTime,
        Interval = TimeSpan.FromMilliseconds(intervalMs),
    };

    [Fact]
    public void RealTime_IsNotVirtual_AndDoesNotSpin()
    {
        Assert.False(DriveClock.RealTime.IsVirtual);
        Assert.Equal(TimeSpan.Zero, DriveClock.RealTime.Spin);
        Assert.Same(DriveClock.RealTime, DriveClock.RealTime);
    }

    [Fact]
    public void Spin_OfAClockWithItsOwnSpin_IsThatSpin_AndVirtualOrSharedTasksNeverSpin()
    {
        DriveClock spinning = DriveClock.CreateRealTime(TimeSpan.FromMicroseconds(300));
        var onSpinning = DriveTask.WaitDriveTaskBegin(new Probe(spinning).Movement(1), Options(20, spinning));
        using var vt = new VirtualTime();
        var onVirtual = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(1), new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20) });
        using var scheduler = DriveTaskScheduler.Create(DriveClock.RealTime);
        var onShared = DriveTask.WaitDriveTaskBegin(new Probe(DriveClock.RealTime).Movement(1), new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(20), Scheduler = scheduler });

        Assert.Equal(0, onSpinning.Wait());
        Assert.Equal(0, onVirtual.Wait());
        Assert.Equal(0, onShared.Wait());

        Assert.Equal(TimeSpan.FromMicroseconds(300), onSpinning.Spin);
        Assert.Equal(TimeSpan.Zero, onVirtual.Spin);
        Assert.Equal(TimeSpan.Zero, onShared.Spin);
    }

    [Theory]
    [InlineData(-1.0)]
    [InlineData(10_001.0)] // more than half of 20 ms
    public void Spin_OutOfRange_IsRefusedBeforeAnythingStarts(double spinUs)
    {
        var movement = new Counted(new Probe(DriveClock.RealTime).Movement(5));
        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(20), Spin = TimeSpan.FromMicroseconds(spinUs) };

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => DriveTask.WaitDriveTaskBegin(movement, options));

        Assert.Contains("the spin must be between 0 and half the interval (10 ms)", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, movement.Enumerators);
    }

    [Fact]
    public void WaitUntilSpinning_ReturnsAtOrAfterTheDeadline_OrAtOnceForASetSignal()
    {
        DriveClock clock = DriveClock.RealTime;
        long deadline = clock.Timestamp + VirtualTime.Ms(3);

        Assert.False(clock.WaitUntilSpinning(deadline, null, VirtualTime.Ms(2)));
        Assert.True(clock.Timestamp >= deadline);

        ClockSignal set = clock.CreateSignal();
        set.Set();
        long before = clock.Timestamp;
        Assert.True(clock.WaitUntilSpinning(before + VirtualTime.Ms(10_000), set, VirtualTime.Ms(2)));
        Assert.True(clock.Timestamp - before < VirtualTime.Ms(5_000));

        Assert.Throws<ArgumentException>(() => clock.WaitUntilSpinning(deadline, DriveClock.CreateVirtual().CreateSignal(), 0));
    }

    [Fact]
    public void WaitDriveTask_TenTicksAt2ms_ReturnsZero()
    {
        var movement = new Counted(new Probe(DriveClock.RealTime).Movement(10));
        var task = DriveTask.WaitDriveTaskBegin(movement, Options(2));

        Assert.Equal(0, task.Wait());

        DriveTaskStatistics stats = task.Statistics;
        Assert.Equal(11, stats.Ticks); // 10 yields + the call that returns false
        Assert.Equal(TimeSpan.FromMilliseconds(2), stats.Interval);
        Assert.Equal(1, movement.Disposed);
        Assert.Equal(StopReason.Completed, task.StopReason);
        Assert.True(task.LastCycleTimestamp - task.StartTimestamp >= VirtualTime.Ms(20)); // the 11th call is at t0 + 10 P or later
    }

    [Fact]
    public void Statistics_Priority_IsNotVirtual()
    {
        var task = DriveTask.WaitDriveTaskBegin(new Probe(DriveClock.RealTime).Movement(2), Options(1));
        Assert.Equal(0, task.Wait());

        GrantedPriority granted = task.Statistics.Priority;
        Assert.NotEqual(GrantedPriority.Virtual, granted);
        Assert.True(Enum.IsDefined(granted));
    }

    [Fact]
    public void DoUntil_ConditionFiresAtPoll5_WaitReturnsItsId()
    {
        var probe = new Probe(DriveClock.RealTime);
        var movement = new Counted(probe.Movement(5000)); // 10 s if nothing stops it
        var condition = new Counted(new Probe(DriveClock.RealTime).Condition(firesAt: 5));

        var task = DriveTask.WaitDriveTaskBegin(movement, Options(2));
        Assert.Equal(1, task.DoUntil(condition));

        Assert.Equal(1, task.Wait());
        Assert.Equal(StopReason.ConditionFired, task.StopReason);
        Assert.Equal(6, condition.MoveNexts);
        Assert.Equal(1, condition.Disposed);
        Assert.Equal(1, movement.Disposed);
        Assert.True(movement.MoveNexts < 5000);
    }

    [Fact]
    public void StopTokenSetFromAnotherThread_ThrowsDriveStopped()
    {
        using var ticking = new ManualResetEventSlim(false);
        var movement = new Counted(new Probe(DriveClock.RealTime).Movement(5000, i =>
        {
            if (i == 3)
            {
                ticking.Set();
            }
        }));
        var task = DriveTask.WaitDriveTaskBegin(movement, Options(2));
        var stopper = new Thread(() =>
        {
            if (ticking.Wait(Generous))
            {
                task.stopToken = true;
            }
        })
        { IsBackground = true };
        stopper.Start();

        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());
        Assert.True(stopper.Join(Generous));

        Assert.Equal(StopReason.StopRequested, ex.Reason);
        Assert.Equal(-1, task.stopped_reason);
        Assert.Equal(1, movement.Disposed);
        Assert.InRange(movement.MoveNexts, 4, 4999);
    }

    [Fact]
    public void CreateRealTime_WithSpin_Works()
    {
        DriveClock clock = DriveClock.CreateRealTime(TimeSpan.FromMicroseconds(200));
        Assert.False(clock.IsVirtual);
        Assert.Equal(TimeSpan.FromMicroseconds(200), clock.Spin);

        var movement = new Counted(new Probe(clock).Movement(10));
        Assert.Equal(0, DriveTask.WaitDriveTask(movement, Options(1, clock)));
        Assert.Equal(11, movement.MoveNexts);
        Assert.Equal(1, movement.Disposed);

        long before = Stopwatch.GetTimestamp();
        clock.Sleep(TimeSpan.FromMilliseconds(3));
        Assert.True(Stopwatch.GetElapsedTime(before) >= TimeSpan.FromMilliseconds(3));
    }

    [Theory]
    [InlineData(0L)]
    [InlineData(2000L)]
    public void CreateRealTime_SpinAtTheLimits_IsAccepted(long microseconds)
    {
        DriveClock clock = DriveClock.CreateRealTime(TimeSpan.FromMicroseconds(microseconds));

        Assert.Equal(TimeSpan.FromMicroseconds(microseconds), clock.Spin);
    }

    [Theory]
    [InlineData(-1L)]
    [InlineData(3000L)]
    public void CreateRealTime_SpinOutOfRange_ThrowsArgumentOutOfRange(long microseconds)
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => DriveClock.CreateRealTime(TimeSpan.FromMicroseconds(microseconds)));

        Assert.Equal("spin", ex.ParamName);
        Assert.Contains("must be between 0 and 2 ms", ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void Sleep_5ms_TakesAtLeast5msOfStopwatchTime()
    {
        long before = Stopwatch.GetTimestamp();
        long clockBefore = DriveClock.RealTime.Timestamp;

        DriveClock.RealTime.Sleep(TimeSpan.FromMilliseconds(5));

        Assert.True(Stopwatch.GetElapsedTime(before) >= TimeSpan.FromMilliseconds(5));
        Assert.True(DriveClock.RealTime.Timestamp - clockBefore >= VirtualTime.Ms(5));
    }

    [Fact]
    public void WaitUntil_PastDeadline_ReturnsFalse_SetSignal_ReturnsTrue()
    {
        DriveClock clock = DriveClock.RealTime;
        ClockSignal signal = clock.CreateSignal();

        Assert.False(clock.WaitUntil(clock.Timestamp - VirtualTime.Ms(1), null));
        Assert.False(clock.WaitUntil(clock.Timestamp - VirtualTime.Ms(1), signal));
        signal.Set();
        Assert.True(signal.IsSet);
        Assert.True(clock.WaitUntil(clock.Timestamp + VirtualTime.Ms(10_000), signal)); // set: returns at once
        signal.Reset();
        Assert.False(signal.IsSet);
    }

    [Theory]
    [InlineData(0L)]
    [InlineData(1000L)]
    public void SignalSetFromAnotherThread_WakesAWaitWithAFarDeadline(long spinMicroseconds)
    {
        DriveClock clock = spinMicroseconds == 0 ? DriveClock.RealTime : DriveClock.CreateRealTime(TimeSpan.FromMicroseconds(spinMicroseconds));
        ClockSignal signal = clock.CreateSignal();
        var setter = new Thread(() =>
        {
            clock.Sleep(TimeSpan.FromMilliseconds(20)); // usually lets the waiter fall asleep first; correct either way
            signal.Set();
        })
        { IsBackground = true };
        long before = Stopwatch.GetTimestamp();
        setter.Start();

        bool woken = clock.WaitUntil(clock.Timestamp + VirtualTime.Ms(10_000), signal);

        Assert.True(woken);
        Assert.True(Stopwatch.GetElapsedTime(before) < TimeSpan.FromSeconds(5));
        Assert.True(setter.Join(Generous));
    }

    [Fact]
    public void ForeignSignal_ThrowsArgument()
    {
        ClockSignal other = DriveClock.CreateRealTime(TimeSpan.Zero).CreateSignal();

        Assert.Equal("signal", Assert.Throws<ArgumentException>(() => DriveClock.RealTime.WaitUntil(0, other)).ParamName);
    }

    [Fact]
    public void Participate_OnTheRealTimeClock_DoesNothing()
    {
        using IDisposable scope = DriveClock.RealTime.Participate("nothing");
        long before = Stopwatch.GetTimestamp();

        DriveClock.RealTime.Sleep(TimeSpan.FromMilliseconds(1));

        Assert.True(Stopwatch.GetElapsedTime(before) >= TimeSpan.FromMilliseconds(1));
    }

    [Fact]
    public void WaitUntilSpinning_SaysHowLateItWokeFromASleepToTheDeadline_AndMinusOneWhenItDidNotSleep()
    {
        DriveClock clock = DriveClock.RealTime;

        // No spin: it sleeps to the deadline itself. A reading taken after the wait bounds the overshoot; a thread held
        // up before the wait may find its deadline gone and not sleep (-1), so a few tries, one of which sleeps.
        int slept = 0;
        for (int i = 0; i < 20; i++)
        {
            long deadline = clock.Timestamp + VirtualTime.Ms(1);
            Assert.False(clock.WaitUntilSpinning(deadline, null, 0, out long overshoot));
            long after = clock.Timestamp;
            if (overshoot != -1)
            {
                Assert.InRange(overshoot, 0, after - deadline);
                slept++;
            }
        }

        Assert.True(slept > 0, "no wait slept");

        Assert.False(clock.WaitUntilSpinning(clock.Timestamp - 1, null, 0, out long past)); // the deadline has gone: no sleep
        Assert.Equal(-1, past);
        Assert.False(clock.WaitUntilSpinning(clock.Timestamp + VirtualTime.Ms(1), null, VirtualTime.Ms(2), out long spun)); // all within the spin
        Assert.Equal(-1, spun);
    }
}
