using System.Collections;
using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>What a DriveTask does when it is used wrongly, or from many threads at once.</summary>
public sealed class DriveTaskMisuseTests
{
    // ---------------------------------------------------------------- argument checks

    [Fact]
    public void NullMovementOrOptions_ThrowArgumentNullNamingTheParameter()
    {
        using var vt = new VirtualTime();
        var movement = new Counted(new Probe(vt.Clock).Movement(3));

        Assert.Equal("movement", Assert.Throws<ArgumentNullException>(() => DriveTask.WaitDriveTask(null!)).ParamName);
        Assert.Equal("movement", Assert.Throws<ArgumentNullException>(() => DriveTask.WaitDriveTask(null!, vt.Options())).ParamName);
        Assert.Equal("movement", Assert.Throws<ArgumentNullException>(() => DriveTask.WaitDriveTask(null!, CancellationToken.None)).ParamName);
        Assert.Equal("movement", Assert.Throws<ArgumentNullException>(() => DriveTask.WaitDriveTaskBegin(null!)).ParamName);
        Assert.Equal("movement", Assert.Throws<ArgumentNullException>(() => DriveTask.WaitDriveTaskBegin(null!, vt.Options())).ParamName);
        Assert.Equal("options", Assert.Throws<ArgumentNullException>(() => DriveTask.WaitDriveTaskBegin(movement, null!)).ParamName);
        Assert.Equal("options", Assert.Throws<ArgumentNullException>(() => DriveTask.WaitDriveTask(movement, null!)).ParamName);
        Assert.Equal(0, movement.Enumerators); // refused before the movement was touched

        // No participant was left behind: the clock still moves for this thread.
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1));
        Assert.Equal(VirtualTime.Ms(1), vt.Clock.Timestamp);
    }

    [Fact]
    public void DoUntil_NullCondition_ThrowsArgumentNull()
    {
        using var vt = new VirtualTime();
        var task = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(3), vt.Options());

        Assert.Equal("condition", Assert.Throws<ArgumentNullException>(() => task.DoUntil(null!)).ParamName);
        Assert.Equal("condition", Assert.Throws<ArgumentNullException>(() => task.DoUntil(null!, 3)).ParamName);
        Assert.Equal(0, task.Wait());
    }

    [Theory]
    [InlineData(0)]
    [InlineData(-1)]
    [InlineData(int.MinValue)]
    public void DoUntil_IdZeroOrNegative_ThrowsArgumentOutOfRange(int id)
    {
        using var vt = new VirtualTime();
        var task = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(3), vt.Options());
        var condition = new Counted(new Probe(vt.Clock).Condition(firesAt: 0));

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => task.DoUntil(condition, id));

        Assert.Equal("id", ex.ParamName);
        Assert.Equal(0, condition.Enumerators);
        Assert.Equal(0, task.Wait()); // the refused condition would have fired at once
    }

    [Fact]
    public void DoUntil_DuplicateId_ThrowsArgumentAndDisposesTheRefusedCondition()
    {
        using var vt = new VirtualTime();
        var probe = new Probe(vt.Clock);
        var task = DriveTask.WaitDriveTaskBegin(probe.Movement(1000), vt.Options());
        var first = new Counted(probe.Condition(firesAt: 5));
        var duplicate = new Counted(probe.Condition(firesAt: 0));
        Assert.Equal(3, task.DoUntil(first, 3));

        var ex = Assert.Throws<ArgumentException>(() => task.DoUntil(duplicate, 3));

        Assert.Equal("id", ex.ParamName);
        Assert.Contains("3", ex.Message, StringComparison.Ordinal);
        Assert.Equal(1, duplicate.Disposed);
        Assert.Equal(0, duplicate.MoveNexts);
        Assert.Equal(3, task.Wait()); // the first condition, at its poll 5
        Assert.Equal(6, first.MoveNexts);
        Assert.Equal(1, first.Disposed);
    }

    [Fact]
    public void DoUntil_AfterTheTaskEnded_DoesNotStartTheCondition_ReturnsItsId_AndWaitReportsTheEnd()
    {
        using var vt = new VirtualTime();
        var task = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(3), vt.Options());
        Assert.Equal(0, task.Wait());
        var condition = new Counted(new Probe(vt.Clock).Condition(firesAt: 0));

        Assert.Equal(1, task.DoUntil(condition)); // the id it would have had
        Assert.Equal(8, task.DoUntil(condition, 8));

        Assert.Equal(0, condition.Enumerators); // never enumerated, so nothing to dispose
        Assert.Equal(0, condition.MoveNexts);
        Assert.Equal(0, task.Wait()); // the seed's "DoUntil, then Wait" still returns the movement's end
        Assert.Equal(StopReason.Completed, task.StopReason);
    }

    [Fact]
    public void DoUntil_OnATaskThatEndsOnItsFirstTick_TheSeedSnippetReturnsZero_RealTime()
    {
        for (int i = 0; i < 200; i++)
        {
            var condition = new Counted(new Probe(DriveClock.RealTime).Condition(firesAt: 1_000_000));
            var driveTask = DriveTask.WaitDriveTaskBegin(new Probe(DriveClock.RealTime).Movement(0), new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(1) });
            driveTask.DoUntil(condition);
            Assert.Equal(0, driveTask.Wait()); // whether DoUntil came before or after the end
            Assert.Equal(condition.Enumerators, condition.Disposed);
        }
    }

    [Fact]
    public void DoUntil_TaskStopsWhileTheConditionIsBeingAdded_DisposesTheEnumeratorUnrun()
    {
        using var vt = new VirtualTime();
        var task = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(1000), vt.Options());

        // The stop lands between DoUntil's first check and its registration: inside GetEnumerator().
        var condition = new Counted(new StopsTaskOnGetEnumerator(task, new Probe(vt.Clock).Condition(firesAt: 0)));
        Assert.Equal(1, task.DoUntil(condition)); // not started: the task is stopping

        Assert.Equal(1, condition.Enumerators);
        Assert.Equal(1, condition.Disposed);
        Assert.Equal(0, condition.MoveNexts);
        Assert.Throws<DriveStoppedException>(() => task.Wait());
    }

    [Theory]
    [InlineData(0L)]
    [InlineData(10L)]
    [InlineData(2_000_000L)]
    [InlineData(-20_000L)]
    public void IntervalOutOfRange_ThrowsArgumentOutOfRange(long microseconds)
    {
        using var vt = new VirtualTime();
        var movement = new Counted(new Probe(vt.Clock).Movement(3));
        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMicroseconds(microseconds) };

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => DriveTask.WaitDriveTaskBegin(movement, options));

        Assert.Equal("options", ex.ParamName);
        Assert.Equal(0, movement.Enumerators);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(1)); // no participant left behind
        Assert.Equal(VirtualTime.Ms(1), vt.Clock.Timestamp);
    }

    [Theory]
    [InlineData(50L)]
    [InlineData(1_000_000L)]
    public void IntervalAtTheLimits_IsAccepted(long microseconds)
    {
        using var vt = new VirtualTime();
        var probe = new Probe(vt.Clock);
        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMicroseconds(microseconds) };

        Assert.Equal(0, DriveTask.WaitDriveTask(probe.Movement(3), options));

        Assert.Equal(3 * microseconds * 1000, vt.Clock.Timestamp);
    }

    // ---------------------------------------------------------------- Wait twice

    [Fact]
    public void Wait_Twice_ReturnsTheSameValue()
    {
        using var vt = new VirtualTime();
        var probe = new Probe(vt.Clock);
        var task = DriveTask.WaitDriveTaskBegin(probe.Movement(1000), vt.Options());
        task.DoUntil(probe.Condition(firesAt: 4), 6);

        Assert.Equal(6, task.Wait());
        Assert.Equal(6, task.Wait());
        Assert.Equal(6, task.stopped_reason);
    }

    [Fact]
    public void Wait_Twice_OnAFaultedTask_ThrowsTheSameExceptionObject()
    {
        using var vt = new VirtualTime();
        var task = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(100, i =>
        {
            if (i == 2)
            {
                throw new InvalidDataException("tick 2 failed");
            }
        }), vt.Options());

        var first = Assert.Throws<InvalidDataException>(() => task.Wait());
        var second = Assert.Throws<InvalidDataException>(() => task.Wait());

        Assert.Same(first, second);
        Assert.Same(first, task.Exception);
    }

    [Fact]
    public void Wait_Twice_OnAStoppedTask_ThrowsDriveStoppedBothTimes()
    {
        using var vt = new VirtualTime();
        var task = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(1000), vt.Options());
        var stopper = vt.Clock.StartThread("stopper", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(30));
            task.stopToken = true;
        });

        var first = Assert.Throws<DriveStoppedException>(() => task.Wait());
        var second = Assert.Throws<DriveStoppedException>(() => task.Wait());
        stopper.Join();

        Assert.Equal(StopReason.StopRequested, first.Reason);
        Assert.Equal(StopReason.StopRequested, second.Reason);
        Assert.Equal(task.Name, second.TaskName);
    }

    // ---------------------------------------------------------------- waiting for itself

    [Fact]
    public void Wait_FromInsideTheMovement_FaultsTheTaskInsteadOfHanging()
    {
        using var vt = new VirtualTime();
        var movement = new Counted(WaitsForItself());
        static IEnumerable<bool> WaitsForItself()
        {
            yield return true;
            DriveTask.Current!.Wait();
            yield return true;
        }

        var task = DriveTask.WaitDriveTaskBegin(movement, vt.Options());
        var ex = Assert.Throws<InvalidOperationException>(() => task.Wait());

        Assert.Contains("own movement", ex.Message, StringComparison.Ordinal);
        Assert.Contains(task.Name, ex.Message, StringComparison.Ordinal);
        Assert.Equal(StopReason.Faulted, task.StopReason);
        Assert.Equal(1, movement.Disposed);
        Assert.Equal(VirtualTime.Ms(20), vt.Clock.Timestamp);
    }

    [Fact]
    public void Wait_FromInsideACondition_FaultsTheTaskInsteadOfHanging()
    {
        using var vt = new VirtualTime();
        static IEnumerable<bool> WaitsForItself()
        {
            yield return false;
            DriveTask.Current!.Wait();
            yield return false;
        }

        var task = DriveTask.WaitDriveTaskBegin(new Probe(vt.Clock).Movement(1000), vt.Options());
        task.DoUntil(WaitsForItself());
        var ex = Assert.Throws<InvalidOperationException>(() => task.Wait());

        Assert.Contains("own movement or condition", ex.Message, StringComparison.Ordinal);
        Assert.Equal(StopReason.Faulted, task.StopReason);
    }

    // ---------------------------------------------------------------- one enumerator, two tasks

    [Fact]
    public void SameEnumeratorInTwoTasksAtOnce_SecondIsRefusedNamingTheFirst_ReusableAfterwards()
    {
        using var vt = new VirtualTime();
        var shared = new SharedSequence(ticks: 4);

        var first = DriveTask.WaitDriveTaskBegin(shared, vt.Options(name: "first-task"));
        var ex = Assert.Throws<InvalidOperationException>(() => DriveTask.WaitDriveTaskBegin(shared, vt.Options(name: "second-task")));

        Assert.Contains("'first-task'", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, shared.Enumerator.Disposed); // the refusal did not touch the running task's enumerator
        Assert.Equal(0, first.Wait());
        Assert.Equal(5, shared.Enumerator.MoveNexts);
        Assert.Equal(1, shared.Enumerator.Disposed);

        var again = DriveTask.WaitDriveTaskBegin(shared, vt.Options(name: "third-task"));
        Assert.Equal(0, again.Wait());
        Assert.Equal(10, shared.Enumerator.MoveNexts);
        Assert.Equal(2, shared.Enumerator.Disposed);
        Assert.Equal(VirtualTime.Ms(160), vt.Clock.Timestamp);
    }

    // ---------------------------------------------------------------- many threads

    [Fact]
    public void WaitDriveTask_From16PlainThreadsOnOneVirtualClock_AllComplete()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        var options = new DriveTaskOptions { Clock = clock, Interval = TimeSpan.FromMilliseconds(20) };
        RunFromManyThreads(16, options, ticks: 10);

        Assert.True(clock.Timestamp >= VirtualTime.Ms(200));
        Assert.Equal(0, clock.ParticipantCount);
    }

    [Fact]
    public void WaitDriveTask_From16ThreadsOnTheRealTimeClock_AllComplete()
    {
        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(1) };
        RunFromManyThreads(16, options, ticks: 5);
    }

    // ---------------------------------------------------------------- never yields

    [Fact]
    public void MovementThatNeverYields_ReturnsZeroAndLogsAWarning()
    {
        using var vt = new VirtualTime();
        var logger = new ListLogger();
        var movement = new Counted(Empty());
        static IEnumerable<bool> Empty()
        {
            yield break;
        }

        Assert.Equal(0, DriveTask.WaitDriveTask(movement, vt.Options(logger: logger)));

        Assert.Equal(1, movement.MoveNexts);
        Assert.Equal(1, movement.Disposed);
        lock (logger.Entries)
        {
            Assert.Contains(logger.Entries, e => e.Level == LogLevel.Warning && e.Message.Contains("yield", StringComparison.Ordinal));
        }
    }

    [Fact]
    public void MovementThatYieldsOnce_LogsNoNeverYieldedWarning()
    {
        using var vt = new VirtualTime();
        var logger = new ListLogger();

        Assert.Equal(0, DriveTask.WaitDriveTask(new Probe(vt.Clock).Movement(1), vt.Options(logger: logger)));

        lock (logger.Entries)
        {
            Assert.DoesNotContain(logger.Entries, e => e.Level >= LogLevel.Warning);
            Assert.NotEmpty(logger.Entries); // the logger was used (the end is logged)
        }
    }

    // ---------------------------------------------------------------- WaitAsync

    [Fact]
    public async Task WaitAsync_ReturnsTheResult()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        var probe = new Probe(clock);
        var movement = new Counted(probe.Movement(1000));
        DriveTask task;
        using (clock.Participate("setup"))
        {
            task = DriveTask.WaitDriveTaskBegin(movement, Options(clock));
            task.DoUntil(probe.Condition(firesAt: 4), 7);
        }

        int result = await task.WaitAsync();

        Assert.Equal(7, result);
        Assert.True(task.IsCompleted);
        Assert.Equal(1, movement.Disposed); // completes only after the iterators are disposed
        using var cts = new CancellationTokenSource();
        Assert.Equal(7, await task.WaitAsync(cts.Token)); // and again, once ended
    }

    [Fact]
    public async Task WaitAsync_OnAFaultedTask_ThrowsTheOriginalException()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        var movement = new Counted(new Probe(clock).Movement(100, i =>
        {
            if (i == 3)
            {
                throw new InvalidDataException("tick 3 failed");
            }
        }));
        DriveTask task;
        using (clock.Participate("setup"))
        {
            task = DriveTask.WaitDriveTaskBegin(movement, Options(clock));
        }

        var ex = await Assert.ThrowsAsync<InvalidDataException>(() => task.WaitAsync());

        Assert.Equal("tick 3 failed", ex.Message);
        Assert.Same(task.Exception, ex);
        Assert.Equal(1, movement.Disposed);
    }

    [Fact]
    public async Task WaitAsync_OnAStoppedTask_ThrowsDriveStopped()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        DriveTask task;
        using (clock.Participate("setup"))
        {
            task = DriveTask.WaitDriveTaskBegin(new Probe(clock).Movement(1000), Options(clock));
            task.Stop();
        }

        var ex = await Assert.ThrowsAsync<DriveStoppedException>(() => task.WaitAsync());
        Assert.Equal(StopReason.StopRequested, ex.Reason);
    }

    [Fact]
    public async Task WaitAsync_CancelledToken_AbandonsTheWaitButDoesNotStopTheTask()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        var probe = new Probe(clock);
        var movement = new Counted(probe.Movement(10));
        using var cts = new CancellationTokenSource();
        DriveTask task;
        Task<int> alreadyCancelled;
        Task<int> cancelledWhileWaiting;
        using (clock.Participate("setup"))
        {
            // While this thread takes part, virtual time stands still: the task cannot end meanwhile.
            task = DriveTask.WaitDriveTaskBegin(movement, Options(clock));
            alreadyCancelled = task.WaitAsync(new CancellationToken(canceled: true));
            cancelledWhileWaiting = task.WaitAsync(cts.Token);
            Assert.False(cancelledWhileWaiting.IsCompleted);
            cts.Cancel();

            Assert.True(alreadyCancelled.IsCanceled);
            Assert.True(cancelledWhileWaiting.IsCanceled);
            Assert.Equal(DriveTaskState.Running, task.State);
            Assert.False(task.stopToken);
        }

        var ex1 = await Assert.ThrowsAnyAsync<OperationCanceledException>(() => alreadyCancelled);
        var ex2 = await Assert.ThrowsAnyAsync<OperationCanceledException>(() => cancelledWhileWaiting);
        Assert.IsNotType<DriveStoppedException>(ex1);
        Assert.IsNotType<DriveStoppedException>(ex2);

        Assert.Equal(0, await task.WaitAsync());
        Assert.Equal(StopReason.Completed, task.StopReason);
        Assert.Equal(11, movement.MoveNexts);
        Assert.Equal(10, probe.TickTimes.Count);
    }

    [Fact]
    public void WaitDriveTask_AlreadyCancelledToken_ThrowsWithoutStarting()
    {
        using var vt = new VirtualTime();
        var movement = new Counted(new Probe(vt.Clock).Movement(3));

        Assert.ThrowsAny<OperationCanceledException>(() => DriveTask.WaitDriveTask(movement, vt.Options(), new CancellationToken(canceled: true)));

        Assert.Equal(0, movement.Enumerators);
    }

    // ---------------------------------------------------------------- threads end

    [Fact]
    public void AfterWait_TheTasksThreadsHaveEnded()
    {
        using var vt = new VirtualTime();
        Thread? loopThread = null;
        Thread? conditionThread = null;
        IEnumerable<bool> Movement()
        {
            loopThread = Thread.CurrentThread;
            while (true)
            {
                yield return true;
            }
        }

        IEnumerable<bool> Condition()
        {
            conditionThread = Thread.CurrentThread;
            yield return false;
            yield return false;
            yield return true;
        }

        var task = DriveTask.WaitDriveTaskBegin(Movement(), vt.Options(name: "threads-end"));
        task.DoUntil(Condition());
        Assert.Equal(1, task.Wait());

        Assert.NotNull(loopThread);
        Assert.NotNull(conditionThread);
        Assert.NotSame(loopThread, conditionThread);
        Assert.NotSame(Thread.CurrentThread, loopThread);
        Assert.NotSame(Thread.CurrentThread, conditionThread);
        Assert.Equal("threads-end", loopThread.Name);
        Assert.Equal("threads-end.conditions", conditionThread.Name);
        Assert.False(loopThread.IsAlive);
        Assert.False(conditionThread.IsAlive);
        Assert.Equal(1, vt.Clock.ParticipantCount); // only this thread still takes part
    }

    [Fact]
    public void AfterWait_OnTheRealTimeClock_TheTasksThreadsHaveEnded()
    {
        Thread? loopThread = null;
        Thread? conditionThread = null;
        IEnumerable<bool> Movement()
        {
            loopThread = Thread.CurrentThread;
            for (int i = 0; i < 5000; i++)
            {
                yield return true;
            }
        }

        IEnumerable<bool> Condition()
        {
            conditionThread = Thread.CurrentThread;
            yield return false;
            yield return true;
        }

        var task = DriveTask.WaitDriveTaskBegin(Movement(), new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(1) });
        task.DoUntil(Condition());
        Assert.Equal(1, task.Wait());

        Assert.NotNull(loopThread);
        Assert.NotNull(conditionThread);
        Assert.False(loopThread.IsAlive);
        Assert.False(conditionThread.IsAlive);
    }

    private static DriveTaskOptions Options(DriveClock clock) => new() { Clock = clock, Interval = TimeSpan.FromMilliseconds(20) };

    private static void RunFromManyThreads(int threads, DriveTaskOptions options, int ticks)
    {
        var movements = new Counted[threads];
        var results = new int[threads];
        var errors = new Exception?[threads];
        using var start = new Barrier(threads);
        var workers = new Thread[threads];
        for (int i = 0; i < threads; i++)
        {
            int me = i;
            movements[me] = new Counted(new Probe(options.Clock!).Movement(ticks));
            results[me] = -99;
            workers[me] = new Thread(() =>
            {
                try
                {
                    start.SignalAndWait();
                    results[me] = DriveTask.WaitDriveTask(movements[me], options);
                }
                catch (Exception ex)
                {
                    errors[me] = ex;
                }
            })
            {
                IsBackground = true,
                Name = $"caller-{me}",
            };
            workers[me].Start();
        }

        foreach (Thread w in workers)
        {
            Assert.True(w.Join(TimeSpan.FromSeconds(45)), $"{w.Name} did not return");
        }

        Assert.All(errors, e => Assert.Null(e));
        Assert.All(results, r => Assert.Equal(0, r));
        Assert.All(movements, m => Assert.Equal(1, m.Disposed));
        Assert.All(movements, m => Assert.Equal(ticks + 1, m.MoveNexts));
    }

    /// <summary>A condition sequence whose GetEnumerator() stops the task, to land a stop inside DoUntil.</summary>
    private sealed class StopsTaskOnGetEnumerator(DriveTask task, IEnumerable<bool> inner) : IEnumerable<bool>
    {
        public IEnumerator<bool> GetEnumerator()
        {
            task.Stop();
            return inner.GetEnumerator();
        }

        IEnumerator IEnumerable.GetEnumerator() => GetEnumerator();
    }

    /// <summary>A sequence whose GetEnumerator() hands out one shared enumerator; it yields <c>ticks</c> times per run.</summary>
    private sealed class SharedSequence(int ticks) : IEnumerable<bool>
    {
        public CountingEnumerator Enumerator { get; } = new(ticks);

        public IEnumerator<bool> GetEnumerator() => Enumerator;

        IEnumerator IEnumerable.GetEnumerator() => GetEnumerator();
    }
}
