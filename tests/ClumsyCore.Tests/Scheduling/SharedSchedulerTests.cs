using ClumsyCore.Tests.Pilot;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>The end-of-task table and the tick schedule hold on a shared scheduler too.</summary>
public sealed class SharedSchedulerTests
{
    private static DriveTaskOptions Shared(VirtualTime vt, DriveTaskScheduler s, double intervalMs = 20) =>
        new() { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(intervalMs), Scheduler = s };

    [Fact]
    public void NormalEnd_TicksAtExactDeadlinesAndDisposesOnce()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var probe = new Probe(vt.Clock);
        var movement = new Counted(probe.Movement(5));

        var task = DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s));
        Assert.Equal(0, task.Wait());

        Assert.Equal([0L, VirtualTime.Ms(20), VirtualTime.Ms(40), VirtualTime.Ms(60), VirtualTime.Ms(80)], probe.TickTimes);
        Assert.Equal(1, movement.Disposed);
        Assert.Equal(1, probe.FinallyRan);
        Assert.Same(s, task.Scheduler);
        Assert.Equal(GrantedPriority.Virtual, task.Statistics.Priority);
        Assert.Equal(0, s.TaskCount);
    }

    [Fact]
    public void ConditionFires_ReturnsLowestIdOfThatTickAndDisposesAll()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var probe = new Probe(vt.Clock);
        var movement = new Counted(probe.Movement(1000));
        var c1 = new Counted(probe.Condition(firesAt: 4));
        var c2 = new Counted(probe.Condition(firesAt: 4));

        var task = DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s));
        task.DoUntil(c1, 9);
        task.DoUntil(c2, 3);

        Assert.Equal(3, task.Wait());
        Assert.Equal(VirtualTime.Ms(80), vt.Clock.Timestamp);
        Assert.Equal(5, movement.MoveNexts); // ticks 0..4; the conditions fired after tick 4's movement
        Assert.All([movement, c1, c2], c => Assert.Equal(1, c.Disposed));
    }

    [Fact]
    public void MovementThrows_RethrowsOriginal()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var probe = new Probe(vt.Clock);
        var movement = new Counted(probe.Movement(100, i => { if (i == 3) { throw new InvalidDataException("tick 3"); } }));

        var ex = Assert.Throws<InvalidDataException>(() => DriveTask.WaitDriveTask(movement, Shared(vt, s)));

        Assert.Equal("tick 3", ex.Message);
        Assert.Equal(1, movement.Disposed);
    }

    [Fact]
    public void ConditionThrows_Rethrows()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var probe = new Probe(vt.Clock);
        var movement = new Counted(probe.Movement(100));
        var c = new Counted(probe.Condition(throwsAt: 2));
        var task = DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s));
        task.DoUntil(c);

        Assert.Throws<InvalidDataException>(() => task.Wait());
        Assert.Equal(1, movement.Disposed);
        Assert.Equal(1, c.Disposed);
    }

    [Fact]
    public void StopToken_ThrowsDriveStoppedAtThatInstant()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var probe = new Probe(vt.Clock);
        var movement = new Counted(probe.Movement(1000));
        var task = DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s));
        vt.Clock.StartThread("stopper", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(70));
            task.stopToken = true;
        });

        Assert.Throws<DriveStoppedException>(() => task.Wait());
        Assert.Equal(VirtualTime.Ms(70), vt.Clock.Timestamp);
        Assert.Equal(4, probe.TickTimes.Count);
        Assert.Equal(1, movement.Disposed);
    }

    [Fact]
    public void Overrun_KeepsPhase()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var probe = new Probe(vt.Clock);
        var movement = probe.Movement(8, i => { if (i == 2) { vt.Clock.Sleep(TimeSpan.FromMilliseconds(50)); } });

        var task = DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s));
        task.Wait();

        Assert.Equal([0L, 20, 40, 100, 120, 140, 160, 180], probe.TickTimes.Select(t => t / 1_000_000));
        Assert.Equal(1, task.Statistics.Overruns);
        Assert.Equal(2, task.Statistics.MissedSlots); // the slots at 60 and 80 ms
    }

    [Fact]
    public void Tolerance_NearbyDeadlinesRunInOneWakeUp_AtMostToleranceLate_OnTheirOwnSlots()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock, tolerance: TimeSpan.FromMilliseconds(5));
        var pa = new Probe(vt.Clock);
        var pb = new Probe(vt.Clock);
        var a = DriveTask.WaitDriveTaskBegin(pa.Movement(4), Shared(vt, s));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(2));
        var b = DriveTask.WaitDriveTaskBegin(pb.Movement(4), Shared(vt, s));

        Assert.Equal(0, a.Wait());
        Assert.Equal(0, b.Wait());

        // First ticks at start; then a's deadline (20k) opens a 5 ms window that takes b's (20k + 2) along.
        Assert.Equal([0L, 25, 45, 65], pa.TickTimes.Select(t => t / 1_000_000));
        Assert.Equal([2L, 25, 45, 65], pb.TickTimes.Select(t => t / 1_000_000));
        Assert.Equal(TimeSpan.FromMilliseconds(5), s.Tolerance);
        Assert.Equal(VirtualTime.Ms(5), a.Statistics.Lateness.MaxNs);
        Assert.Equal(VirtualTime.Ms(3), b.Statistics.Lateness.MaxNs);
        Assert.Equal(0, a.Statistics.Overruns + b.Statistics.Overruns);
    }

    [Fact]
    public void Tolerance_StaggeredFleet_EveryTickOnItsOwnSlot_NeverEarly_AtMostToleranceLate_InFewWakeUps()
    {
        // 50 tasks started 0.37 ms apart: every deadline differs. With a 4 ms tolerance the worker files
        // them in 2 ms windows and wakes once per window; no tick may run before its slot or more than
        // the tolerance after it, or skip a slot.
        const int n = 50, ticks = 10;
        long tolerance = VirtualTime.Ms(4), period = VirtualTime.Ms(20);
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock, tolerance: TimeSpan.FromMilliseconds(4));
        var times = new long[n][];
        var tasks = new DriveTask[n];
        for (int i = 0; i < n; i++)
        {
            long[] log = times[i] = new long[ticks];
            IEnumerable<bool> M()
            {
                for (int k = 0; k < ticks; k++)
                {
                    log[k] = vt.Clock.Timestamp;
                    yield return true;
                }
            }

            tasks[i] = DriveTask.WaitDriveTaskBegin(M(), Shared(vt, s));
            if (i % 5 == 0)
            {
                tasks[i].DoUntil(FiresAfter(3), 7); // a condition's work joins the windows too, and its stop wakes the worker
            }

            vt.Clock.Sleep(TimeSpan.FromMicroseconds(370));
        }

        for (int i = 0; i < n; i++)
        {
            Assert.Equal(i % 5 == 0 ? 7 : 0, tasks[i].Wait());
        }

        for (int i = 0; i < n; i++)
        {
            long t0 = tasks[i].StartTimestamp;
            int ran = (int)Math.Min(ticks, tasks[i].Statistics.Ticks);
            Assert.Equal(i % 5 == 0 ? 4 : ticks, ran); // polls 0-3 after ticks 0-3: the fourth poll fires
            for (int k = 1; k < ran; k++)
            {
                Assert.InRange(times[i][k] - (t0 + (k * period)), 0, tolerance);
            }

            Assert.Equal(0, tasks[i].Statistics.Overruns);
            Assert.InRange(tasks[i].Statistics.Lateness.MaxNs, 0, tolerance);
        }

        int instants = times.Where((_, i) => i % 5 != 0).SelectMany(t => t.Skip(1)).Distinct().Count();
        Assert.InRange(instants, 1, n * (ticks - 1) / 5); // batched: 360 ticks in far fewer wake-ups
    }

    [Fact]
    public void Tolerance_ANewTasksFirstTickRunsAtStart_EvenWhenItsWindowHoldsALaterDeadline()
    {
        // Tolerance 4 ms = windows of 2 ms. A's deadline 20.5 ms sits in window [20, 22) until the worker
        // wakes at 24.5 ms; B starts at 20.2 ms, in the same window: its first tick must not wait for A's.
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock, tolerance: TimeSpan.FromMilliseconds(4));
        var pa = new Probe(vt.Clock);
        var pb = new Probe(vt.Clock);
        vt.Clock.Sleep(TimeSpan.FromMicroseconds(500));
        var a = DriveTask.WaitDriveTaskBegin(pa.Movement(3), Shared(vt, s));
        vt.Clock.Sleep(TimeSpan.FromMicroseconds(19_700));
        var b = DriveTask.WaitDriveTaskBegin(pb.Movement(3), Shared(vt, s));

        Assert.Equal(0, a.Wait());
        Assert.Equal(0, b.Wait());

        // From then on both share windows: A's 40.5 ms and B's 40.2 ms run together at 40.2 + 4 ms.
        Assert.Equal([500L, 24_500, 44_200], pa.TickTimes.Select(t => t / 1_000));
        Assert.Equal(20_200L, pb.TickTimes[0] / 1_000);
        Assert.Equal(TimeSpan.Zero, b.Statistics.StartLatency);
        Assert.All(pb.TickTimes.Skip(1).Select((t, k) => t - (b.StartTimestamp + ((k + 1) * VirtualTime.Ms(20)))), late => Assert.InRange(late, 0, VirtualTime.Ms(4)));
    }

    [Fact]
    public void Tolerance_DoesNotDelayAStop()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock, tolerance: TimeSpan.FromMilliseconds(15));
        var probe = new Probe(vt.Clock);
        var movement = new Counted(probe.Movement(1000));
        var task = DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s));
        vt.Clock.StartThread("stopper", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(21));
            task.stopToken = true;
        });

        Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(VirtualTime.Ms(21), vt.Clock.Timestamp); // not at the tolerance's 35 ms
        Assert.Equal([0L], probe.TickTimes); // tick 1 (due 20 ms, planned for 35 ms) never ran
        Assert.Equal(1, movement.Disposed);
    }

    [Theory]
    [InlineData(-1.0)]
    [InlineData(100.001)]
    public void Tolerance_OutOfRange_IsRefused(double ms)
    {
        using var vt = new VirtualTime();

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => DriveTaskScheduler.Create(vt.Clock, tolerance: TimeSpan.FromMilliseconds(ms)));

        Assert.Equal("tolerance", ex.ParamName);
        Assert.Contains("between 0 and 100 ms", ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void Tolerance_NotShorterThanTheInterval_RefusesTheTaskBeforeItStarts()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock, tolerance: TimeSpan.FromMilliseconds(10));
        var movement = new Counted(new Probe(vt.Clock).Movement(5));

        var ex = Assert.Throws<ArgumentException>(() => DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s, intervalMs: 10)));

        Assert.Contains("not longer than the tolerance (10 ms)", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, movement.Enumerators);
        Assert.Equal(0, s.TaskCount);
    }

    [Fact]
    public void Current_OnTheWorker_IsTheTaskWhoseMovementOrConditionRuns_AndNullBetween()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var seen = new List<(string Who, DriveTask? Current)>();
        DriveTask? a = null, b = null;
        IEnumerable<bool> Movement(string who)
        {
            for (int i = 0; i < 3; i++)
            {
                seen.Add((who, DriveTask.Current));
                yield return true;
            }
        }

        IEnumerable<bool> Condition()
        {
            while (true)
            {
                seen.Add(("b-condition", DriveTask.Current));
                yield return false;
            }
        }

        a = DriveTask.WaitDriveTaskBegin(Movement("a"), Shared(vt, s));
        b = DriveTask.WaitDriveTaskBegin(Movement("b"), Shared(vt, s));
        b.DoUntil(Condition());
        Assert.Null(DriveTask.Current);
        a.Wait();
        b.Wait();

        Assert.NotEmpty(seen);
        Assert.All(seen, x => Assert.Same(x.Who == "a" ? a : b, x.Current));
        Assert.Contains(seen, x => x.Who == "b-condition");
        Assert.Null(DriveTask.Current);
    }

    [Fact]
    public void ThousandTasksOnOneWorker_AllEndAtTheirExactTimeDeterministically()
    {
        static long[] Run()
        {
            using var vt = new VirtualTime();
            using var s = DriveTaskScheduler.Create(vt.Clock);
            var tasks = new DriveTask[1000];
            var ends = new long[1000];
            for (int i = 0; i < tasks.Length; i++)
            {
                int n = 10 + (i % 37);
                int idx = i;
                IEnumerable<bool> M()
                {
                    for (int k = 0; k < n; k++)
                    {
                        yield return true;
                    }

                    ends[idx] = vt.Clock.Timestamp;
                }

                tasks[i] = DriveTask.WaitDriveTaskBegin(M(), Shared(vt, s));
                if (i % 3 == 0)
                {
                    tasks[i].DoUntil(FiresAfter(n / 2), 1);
                }
            }

            var results = tasks.Select(t => (long)t.Wait()).ToArray();
            return [.. results, .. ends];
        }

        long[] a = Run();
        long[] b = Run();

        Assert.Equal(a, b);
        for (int i = 0; i < 1000; i++)
        {
            int n = 10 + (i % 37);
            Assert.Equal(i % 3 == 0 ? 1 : 0, a[i]);
            if (i % 3 != 0)
            {
                Assert.Equal(VirtualTime.Ms(20L * n), a[1000 + i]);
            }
        }
    }

    [Fact]
    public void MixedPeriods_TicksThatShareAnInstantRunThereInTaskOrder_EachOnItsOwnSlot()
    {
        // Periods 20/30/20/50/30 ms share some instants (60, 100, 120 ms ...) and not others, and two
        // tasks end early: the worker keeps a bucket whose works come back in phase and merges it
        // into the one already filed at their next deadline; neither may lose, repeat or reorder a tick.
        double[] periods = [20, 30, 20, 50, 30];
        int[] ticks = [12, 9, 5, 6, 3];
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var log = new List<(long At, int Task)>();
        var tasks = new DriveTask[periods.Length];
        for (int i = 0; i < periods.Length; i++)
        {
            int idx = i;
            IEnumerable<bool> M()
            {
                for (int k = 0; k < ticks[idx]; k++)
                {
                    log.Add((vt.Clock.Timestamp, idx)); // the one worker thread: no lock needed
                    yield return true;
                }
            }

            tasks[i] = DriveTask.WaitDriveTaskBegin(M(), Shared(vt, s, periods[i]));
        }

        Assert.All(tasks, t => Assert.Equal(0, t.Wait()));

        for (int i = 0; i < periods.Length; i++)
        {
            long[] expected = Enumerable.Range(0, ticks[i]).Select(k => VirtualTime.Ms((long)(k * periods[i]))).ToArray();
            Assert.Equal(expected, log.Where(e => e.Task == i).Select(e => e.At).ToArray());
            Assert.Equal(ticks[i] + 1, tasks[i].Statistics.Ticks); // and the MoveNext that ended it
        }

        Assert.Equal(log.OrderBy(e => e.At).ThenBy(e => e.Task).ToArray(), log.ToArray());
        Assert.Contains(log, e => e.At == VirtualTime.Ms(60) && e.Task == 1); // an instant shared by 20 and 30 ms tasks
    }

    [Fact]
    public void Dispose_StopsRunningTasks()
    {
        using var vt = new VirtualTime();
        var s = DriveTaskScheduler.Create(vt.Clock, workers: 2);
        var probe = new Probe(vt.Clock);
        var m1 = new Counted(probe.Movement(100000));
        var m2 = new Counted(probe.Movement(100000));
        var t1 = DriveTask.WaitDriveTaskBegin(m1, Shared(vt, s));
        var t2 = DriveTask.WaitDriveTaskBegin(m2, Shared(vt, s));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));

        s.Dispose();

        Assert.Throws<DriveStoppedException>(() => t1.Wait());
        Assert.Throws<DriveStoppedException>(() => t2.Wait());
        Assert.Equal(1, m1.Disposed);
        Assert.Equal(1, m2.Disposed);
        Assert.Throws<ObjectDisposedException>(() => DriveTask.WaitDriveTaskBegin(probe.Movement(1), Shared(vt, s)));
    }

    [Fact]
    public void SchedulerOnAnotherClock_IsRefused()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(DriveClock.CreateVirtual());
        var movement = new Counted(new Probe(vt.Clock).Movement(1));

        var ex = Assert.Throws<ArgumentException>(() => DriveTask.WaitDriveTaskBegin(movement, Shared(vt, s)));

        Assert.Contains("another clock", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, movement.Enumerators);
    }

    [Fact]
    public void WaitOnTheWorkerThread_FailsInsteadOfDeadlocking()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        DriveTask? other = null;
        IEnumerable<bool> WaitsForOther()
        {
            yield return true;
            other!.Wait(); // other runs on the same (only) worker
            yield return true;
        }

        other = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(10), Shared(vt, s));
        var task = DriveTask.WaitDriveTaskBegin(WaitsForOther(), Shared(vt, s));

        var ex = Assert.Throws<InvalidOperationException>(() => task.Wait());
        Assert.Contains("shared scheduler worker", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, other.Wait());
    }

    [Fact]
    public void WatchdogOnSharedWorker_StopsAStalledMovementAndZeroesDrives()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        using var pilot = new TestPilot(vt.Clock, drives: 2);
        pilot.Timeout = TimeSpan.FromMilliseconds(300);
        IEnumerable<bool> Stalls()
        {
            for (int i = 0; ; i++)
            {
                pilot.DObject.Set(500, 0);
                if (i == 3)
                {
                    vt.Clock.Sleep(TimeSpan.FromSeconds(1));
                }

                yield return true;
            }
        }

        var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, Stalls()), Shared(vt, s));
        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(StopReason.Watchdog, ex.Reason);
        Assert.True(pilot.AllDrivesZero());
    }

    [Fact]
    public void RealTime_StartDoUntilWait_RaceWithTheWorkersFirstTick()
    {
        using var s = DriveTaskScheduler.Create(DriveClock.RealTime, 1, "rt");
        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(2), Scheduler = s };
        static IEnumerable<bool> Forever()
        {
            while (true)
            {
                yield return true;
            }
        }

        for (int i = 0; i < 50; i++)
        {
            var task = DriveTask.WaitDriveTaskBegin(Forever(), options);
            int id = task.DoUntil(FiresAfter(1));
            Assert.Equal(id, task.Wait());
            Assert.Equal(StopReason.ConditionFired, task.StopReason);
        }

        var stopped = DriveTask.WaitDriveTaskBegin(Forever(), options);
        stopped.Stop();
        Assert.Throws<DriveStoppedException>(() => stopped.Wait());
    }

    /// <summary>
    /// On the real-time clock a worker asks the operating system for the scheduler's priority and its
    /// tasks say what it got (Normal when Normal is asked; Raised or Refused for Raised, never
    /// Virtual, which only a virtual clock's workers report). No timing is judged.
    /// </summary>
    [Theory]
    [InlineData(DriveThreadPriority.Normal)]
    [InlineData(DriveThreadPriority.Raised)]
    public void RealTime_TheWorkersPriority_IsAskedFor_AndReported(DriveThreadPriority asked)
    {
        using var s = DriveTaskScheduler.Create(DriveClock.RealTime, 1, "rt-priority", asked);
        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(1), Scheduler = s };
        static IEnumerable<bool> Twice()
        {
            yield return true;
            yield return true;
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(Twice(), options);
        Assert.Equal(0, task.Wait());

        GrantedPriority granted = task.Statistics.Priority;
        if (asked == DriveThreadPriority.Normal)
        {
            Assert.Equal(GrantedPriority.Normal, granted);
        }
        else
        {
            Assert.True(granted is GrantedPriority.Raised or GrantedPriority.Refused, granted.ToString());
        }
    }

    private static IEnumerable<bool> FiresAfter(int polls)
    {
        for (int i = 0; ; i++)
        {
            yield return i >= polls;
        }
    }
}
