using System.Diagnostics;
using ClumsyCore.Tests.Pilot;
using CsCheck;
using Xunit.Abstractions;

namespace ClumsyCore.Tests.Reliability;

/// <summary>
/// Random DriveTask scenarios in virtual time, each checked against <see cref="DriveTaskModel"/>:
/// outcome, iterator disposal, drive outputs, refused late writes, watchdog stops, threads.
/// </summary>
/// <remarks>
/// Normal run: 10,000 scenarios. Longer: <c>CLUMSY_PROPERTY_ITERATIONS=200000</c>. A failure
/// prints the scenario and CsCheck's seed; replay with <c>CsCheck_Seed=&lt;seed&gt;</c>.
/// </remarks>
public sealed class DriveTaskPropertyTests(ITestOutputHelper output)
{
    private static readonly TimeSpan HangLimit = TimeSpan.FromSeconds(30);

    /// <summary>Set once a case hung: the remaining cases are skipped.</summary>
    private int _hung;

    [Fact]
    public void RandomScenarios_MatchTheModel()
    {
        long iterations = PropertyRun.Iterations(10_000);
        var sw = Stopwatch.StartNew();
        DriveTaskScenario.Gen.Sample(
            sc => HangGuard.RunCase(ref _hung, () => DriveTaskScenarioRunner.RunAndCheck(sc), HangLimit, sc.ToString),
            iter: iterations,
            seed: PropertyRun.Seed,
            writeLine: output.WriteLine);
        output.WriteLine($"{iterations} DriveTask scenarios in {sw.Elapsed.TotalSeconds:0.0} s");
    }

    [Fact]
    public void TheModel_AgreesWithHandWorkedCases()
    {
        // The model itself, on cases worked out by hand from docs/ARCHITECTURE.md ("The tick engine", "How a DriveTask ends").
        static DriveTaskScenario S(int p, int t, int n, int stallTick = -1, int stallMs = 0, bool write = false, int throwTick = -1, StopperKind stopper = StopperKind.None, int stopAt = 0, params ConditionSpec[] c) =>
            new(1, p, t, n, throwTick, stallTick, stallMs, write, c, stopper, stopAt);
        const int never = ConditionSpec.Never;

        // Plain run: N ticks at 0, P, …; MoveNext N returns false at N·P.
        var e = DriveTaskModel.Predict(S(20, 300, 5));
        Assert.Equal((ModelCause.Completed, DriveTaskModel.Ms(100), 6), (e.Cause, e.EndTime, e.MovementMoveNexts));

        // A stall of T−P after tick 3: the watchdog fires at lastCycle(tick 2 = 40 ms) + 300 = 340 ms,
        // exactly when the stall ends; the watchdog wins the tie, the late write is refused.
        e = DriveTaskModel.Predict(S(20, 300, 50, stallTick: 3, stallMs: 280, write: true));
        Assert.Equal((ModelCause.Watchdog, DriveTaskModel.Ms(340), DriveTaskModel.Ms(340), 1L), (e.Cause, e.CauseTime, e.EndTime, e.RefusedWrites));

        // One ms less: no watchdog; the tick after the stall runs at the next slot in phase (340 ms).
        e = DriveTaskModel.Predict(S(20, 300, 5, stallTick: 3, stallMs: 279));
        Assert.Equal((ModelCause.Completed, DriveTaskModel.Ms(360), 1L, 13L), (e.Cause, e.EndTime, e.Overruns, e.MissedSlots));

        // A condition firing at poll 2 ends the task at 2·P, after that slot's movement tick.
        e = DriveTaskModel.Predict(S(10, 300, 100, c: new ConditionSpec(null, 2, never, never)));
        Assert.Equal((ModelCause.ConditionFired, 1, DriveTaskModel.Ms(20), 3, 3), (e.Cause, e.ConditionId, e.EndTime, e.MovementMoveNexts, e.ConditionMoveNexts[0]));

        // Conditions keep being polled while the movement stalls; stop lands mid-stall, Wait returns at the stall's end.
        e = DriveTaskModel.Predict(S(10, 900, 100, stallTick: 1, stallMs: 500, c: new ConditionSpec(7, 30, never, never)));
        Assert.Equal((ModelCause.ConditionFired, 7, DriveTaskModel.Ms(300), DriveTaskModel.Ms(510), 31), (e.Cause, e.ConditionId, e.CauseTime, e.EndTime, e.ConditionMoveNexts[0]));

        // Two conditions fire in the same round: the lower id wins, whatever the registration order.
        e = DriveTaskModel.Predict(S(10, 300, 100, c: [new ConditionSpec(4, 3, never, never), new ConditionSpec(2, 3, never, never)]));
        Assert.Equal((ModelCause.ConditionFired, 2), (e.Cause, e.ConditionId));

        // Duplicate explicit id: refused.
        e = DriveTaskModel.Predict(S(10, 300, 5, c: [new ConditionSpec(null, never, never, never), new ConditionSpec(1, 0, never, never)]));
        Assert.Equal((ModelCause.Completed, (int?)null), (e.Cause, e.ConditionIds[1]));

        // A stop in the very instant of a tick comes after the tick; a throw at that tick wins.
        e = DriveTaskModel.Predict(S(10, 300, 100, throwTick: 4, stopper: StopperKind.StopToken, stopAt: 40));
        Assert.Equal(ModelCause.MovementThrew, e.Cause);
        e = DriveTaskModel.Predict(S(10, 300, 100, throwTick: 4, stopper: StopperKind.DriveStop, stopAt: 39));
        Assert.Equal((ModelCause.DriveStop, 4), (e.Cause, e.MovementMoveNexts));

        // Rule (b): one tick, stalled 120 ms without rewriting, P = 100, T = 150: the task ends
        // normally at 200 ms with a command 200 ms old, so the watchdog zeroes it at once.
        e = DriveTaskModel.Predict(S(100, 150, 1, stallTick: 0, stallMs: 120));
        Assert.Equal((ModelCause.Completed, true, 1L), (e.Cause, e.RuleBFired, e.WatchdogStops));
    }
}

/// <summary>Runs one <see cref="DriveTaskScenario"/> for real and checks it against the model.</summary>
internal static class DriveTaskScenarioRunner
{
    /// <summary>Runs and checks <paramref name="sc"/>; returns a classification for the coverage summary.</summary>
    public static string RunAndCheck(DriveTaskScenario sc)
    {
        ExpectedOutcome expected = DriveTaskModel.Predict(sc);
        try
        {
            Check(sc, expected);
            return Classify(sc, expected);
        }
        catch (Exception ex) when (ex is not TimeoutException)
        {
            throw new ScenarioFailedException($"Scenario: {sc}\nModel:    {expected}\n{ex.Message}", ex);
        }
    }

    /// <summary>The cause and the interesting side effects, for CsCheck's classification summary.</summary>
    private static string Classify(DriveTaskScenario sc, ExpectedOutcome e)
    {
        string s = (sc.Shared ? "shared:" : string.Empty) + e.Cause;
        if (e.EndTime > e.CauseTime)
        {
            s += "/mid-stall";
        }

        if (e.RefusedWrites > 0)
        {
            s += "/late-write-refused";
        }

        if (e.MovementThrowSuppressed)
        {
            s += "/suppressed";
        }

        if (e.RuleBFired)
        {
            s += "/rule-b";
        }

        if (e.StopperZeroedAfterEnd)
        {
            s += "/drivestop-same-instant";
        }

        return s;
    }

    private static void Check(DriveTaskScenario sc, ExpectedOutcome expected)
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        using var participation = clock.Participate("scenario");
        int baseline = clock.ParticipantCount;
        var pilot = new TestPilot(clock, sc.Drives);
        DObject[] drives = [.. pilot.Writers.OfType<DObject>()];
        pilot.Timeout = TimeSpan.FromMilliseconds(sc.TimeoutMs);
        var rec = new Recording(sc.Conditions.Length);
        var movement = new Counted(Movement(sc, clock, drives, rec));
        var log = new RecordingLogger();
        DriveTaskScheduler? scheduler = sc.Shared ? DriveTaskScheduler.Create(clock, 1, "shared") : null;

        DriveTask task = DriveTask.WaitDriveTaskBegin(
            PilotStopTests.Bound(pilot, movement),
            new DriveTaskOptions { Clock = clock, Interval = TimeSpan.FromMilliseconds(sc.IntervalMs), Logger = log, Scheduler = scheduler });

        var conditions = new Counted[sc.Conditions.Length];
        var ids = new int?[sc.Conditions.Length];
        for (int i = 0; i < sc.Conditions.Length; i++)
        {
            conditions[i] = new Counted(Condition(sc.Conditions[i], i, rec));
            try
            {
                ids[i] = sc.Conditions[i].ExplicitId is int id ? task.DoUntil(conditions[i], id) : task.DoUntil(conditions[i]);
            }
            catch (ArgumentException) when (sc.Conditions[i].ExplicitId is not null)
            {
                ids[i] = null;
            }
        }

        ClockSignal cancelStopper = clock.CreateSignal();
        ClockSignal stopperExited = clock.CreateSignal();
        Thread? stopper = null;
        if (sc.Stopper != StopperKind.None)
        {
            stopper = clock.StartThread("stopper", () =>
            {
                try
                {
                    if (!clock.WaitUntil(clock.Timestamp + DriveTaskModel.Ms(sc.StopAtMs), cancelStopper))
                    {
                        if (sc.Stopper == StopperKind.StopToken)
                        {
                            task.stopToken = true;
                        }
                        else
                        {
                            pilot.DriveStop();
                        }
                    }
                }
                finally
                {
                    stopperExited.Set();
                }
            });
        }

        int? result = null;
        Exception? thrown = null;
        try
        {
            result = task.Wait();
        }
        catch (Exception ex)
        {
            thrown = ex;
        }

        // What the next action would find, before anything else can run.
        long endTime = clock.Timestamp;
        (double Speed, double Angle)[] outputs = [.. drives.Select(d => d.Read())];
        long refused = pilot.RefusedWrites;
        long watchdogStops = pilot.WatchdogStops;
        DriveTaskStatistics stats = task.Statistics;
        bool loopAlive = rec.LoopThread?.IsAlive ?? false;
        bool conditionThreadAlive = rec.ConditionThreads.Any(t => t.IsAlive);
        cancelStopper.Set();
        if (stopper is not null)
        {
            clock.Wait(stopperExited);
            stopper.Join();
        }

        // DoUntil after the end does not start the condition, whatever the end was, and changes nothing.
        var late = new Counted(Condition(new ConditionSpec(null, 0, ConditionSpec.Never, ConditionSpec.Never), -1, rec));
        task.DoUntil(late);
        Assert.Equal(0, late.MoveNexts);
        Assert.Equal(0, late.Enumerators);
        Assert.Equal(DriveTaskState.Ended, task.State);

        pilot.Dispose();
        scheduler?.Dispose();
        int participantsAfter = clock.ParticipantCount;

        // ---- the outcome (the end-of-task table)
        Assert.Equal(expected.ConditionIds, ids);
        Assert.True(task.IsCompleted, "Wait returned before the task ended");
        Assert.Equal(expected.EndTime, endTime);
        switch (expected.Cause)
        {
            case ModelCause.Completed:
                Assert.Null(thrown);
                Assert.Equal(0, result);
                Assert.Equal(0, task.stopped_reason);
                Assert.Equal(StopReason.Completed, task.StopReason);
                break;
            case ModelCause.ConditionFired:
                Assert.Null(thrown);
                Assert.Equal(expected.ConditionId, result);
                Assert.Equal(expected.ConditionId, task.stopped_reason);
                Assert.Equal(StopReason.ConditionFired, task.StopReason);
                break;
            case ModelCause.MovementThrew:
                Assert.NotNull(rec.MovementError);
                Assert.Same(rec.MovementError, thrown);
                Assert.Same(rec.MovementError, task.Exception);
                Assert.Equal(-1, task.stopped_reason);
                Assert.Equal(StopReason.Faulted, task.StopReason);
                Assert.Contains(nameof(Movement), thrown!.StackTrace ?? string.Empty, StringComparison.Ordinal);
                break;
            case ModelCause.ConditionThrew:
                Assert.NotNull(rec.ConditionErrors[expected.ThrowingCondition]);
                Assert.Same(rec.ConditionErrors[expected.ThrowingCondition], thrown);
                Assert.Equal(-1, task.stopped_reason);
                Assert.Equal(StopReason.Faulted, task.StopReason);
                break;
            default:
                var stopped = Assert.IsType<DriveStoppedException>(thrown);
                StopReason want = expected.Cause switch
                {
                    ModelCause.StopToken => StopReason.StopRequested,
                    ModelCause.DriveStop => StopReason.DriveStop,
                    _ => StopReason.Watchdog,
                };
                Assert.Equal(want, stopped.Reason);
                Assert.Equal(want, task.StopReason);
                Assert.Equal(-1, task.stopped_reason);
                if (expected.MovementThrowSuppressed)
                {
                    Assert.Same(rec.MovementError, stopped.InnerException);
                }
                else
                {
                    Assert.Null(stopped.InnerException);
                }

                break;
        }

        if (expected.MovementThrowSuppressed)
        {
            Assert.NotNull(rec.MovementError);
            Assert.Equal([rec.MovementError], task.SuppressedExceptions);
        }
        else
        {
            Assert.Empty(task.SuppressedExceptions);
        }

        // ---- every exception of the movement or a condition is logged, also one that came after the stop
        if (thrown is not null and not DriveStoppedException)
        {
            Assert.True(log.LoggedError(thrown), "the exception Wait threw was not logged");
        }

        foreach (Exception s in task.SuppressedExceptions)
        {
            Assert.True(log.LoggedError(s), $"the suppressed exception '{s.Message}' was not logged");
        }

        // ---- iterators: disposed exactly once, finally ran once (if the iterator ever started)
        Assert.Equal(1, movement.Enumerators);
        Assert.Equal(expected.MovementMoveNexts, movement.MoveNexts);
        Assert.Equal(1, movement.Disposed);
        Assert.Equal(1, rec.MovementFinally);
        for (int i = 0; i < conditions.Length; i++)
        {
            Assert.Equal(1, conditions[i].Enumerators);
            Assert.Equal(expected.ConditionMoveNexts[i], conditions[i].MoveNexts);
            Assert.Equal(1, conditions[i].Disposed);
            Assert.Equal(conditions[i].MoveNexts > 0 ? 1 : 0, rec.ConditionFinally[i]);
        }

        // ---- drives: zero after any non-normal end; no late write got through
        if (expected.DrivesZero)
        {
            Assert.All(outputs, o => Assert.Equal((0.0, 0.0), o));
        }
        else
        {
            for (int i = 0; i < outputs.Length; i++)
            {
                Assert.Equal((expected.LastSpeed, Angle(i)), outputs[i]);
            }
        }

        Assert.Equal(expected.RefusedWrites, refused);

        // ---- watchdog: fired iff a cycle (or, with no task, a command) got older than the timeout
        Assert.Equal(expected.WatchdogStops, watchdogStops);

        // ---- statistics
        Assert.Equal(expected.MovementMoveNexts, stats.Ticks);
        Assert.Equal(expected.Overruns, stats.Overruns);
        Assert.Equal(expected.MissedSlots, stats.MissedSlots);
        Assert.Equal(expected.ConditionRounds, stats.ConditionPolls);
        Assert.Equal(0, stats.Lateness.Count == 0 ? 0 : stats.Lateness.MaxNs);

        // ---- threads: none left behind (a shared worker lives until its scheduler is disposed)
        Assert.NotNull(rec.LoopThread);
        Assert.True(rec.ConditionThreads.Count <= 1, "conditions ran on more than one thread");
        if (scheduler is null)
        {
            Assert.False(loopAlive, "the loop thread is still alive after Wait returned");
            Assert.False(conditionThreadAlive, "the condition thread is still alive after Wait returned");
        }
        else
        {
            Assert.Equal("shared.worker0", rec.LoopThread!.Name);
            Assert.All(rec.ConditionThreads, t => Assert.Same(rec.LoopThread, t));
            Assert.False(rec.LoopThread.IsAlive, "the shared worker is still alive after its scheduler was disposed");
        }

        Assert.Equal(baseline, participantsAfter);
    }

    private static double Angle(int drive) => 0.01 * (drive + 1);

    private static IEnumerable<bool> Movement(DriveTaskScenario sc, DriveClock clock, DObject[] drives, Recording rec)
    {
        rec.LoopThread = Thread.CurrentThread;
        try
        {
            for (int k = 0; k < sc.Length; k++)
            {
                for (int i = 0; i < drives.Length; i++)
                {
                    drives[i].Set(100 + k, Angle(i));
                }

                if (k == sc.StallTick)
                {
                    clock.Sleep(TimeSpan.FromMilliseconds(sc.StallMs));
                    if (sc.WriteAfterStall)
                    {
                        for (int i = 0; i < drives.Length; i++)
                        {
                            drives[i].Set(1000 + k, Angle(i));
                        }
                    }
                }

                if (k == sc.ThrowTick)
                {
                    rec.MovementError = new InvalidDataException($"movement threw at tick {k}");
                    throw rec.MovementError;
                }

                yield return true;
            }
        }
        finally
        {
            Interlocked.Increment(ref rec.MovementFinally);
        }
    }

    private static IEnumerable<bool> Condition(ConditionSpec spec, int index, Recording rec)
    {
        lock (rec.ConditionThreads)
        {
            if (!rec.ConditionThreads.Contains(Thread.CurrentThread))
            {
                rec.ConditionThreads.Add(Thread.CurrentThread);
            }
        }

        try
        {
            for (int i = 0; i < spec.EndAfter; i++)
            {
                if (i == spec.ThrowAt)
                {
                    var ex = new InvalidDataException($"condition {index} threw at poll {i}");
                    if (index >= 0)
                    {
                        rec.ConditionErrors[index] = ex;
                    }

                    throw ex;
                }

                yield return i >= spec.FireAt;
            }
        }
        finally
        {
            if (index >= 0)
            {
                Interlocked.Increment(ref rec.ConditionFinally[index]);
            }
        }
    }

    /// <summary>What the scenario's iterators saw.</summary>
    private sealed class Recording(int conditions)
    {
        public int MovementFinally;

        public int[] ConditionFinally { get; } = new int[conditions];

        public Exception?[] ConditionErrors { get; } = new Exception?[conditions];

        public Exception? MovementError { get; set; }

        public Thread? LoopThread { get; set; }

        public List<Thread> ConditionThreads { get; } = [];
    }
}

/// <summary>A scenario did not match the model; the message names the scenario and the prediction.</summary>
internal sealed class ScenarioFailedException(string message, Exception inner) : Exception(message, inner);
