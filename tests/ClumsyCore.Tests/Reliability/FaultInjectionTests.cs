using System.Collections;
using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Reliability;

/// <summary>How a task ends, for the fault-injection matrix.</summary>
public enum ExitPath
{
    Completed,
    ConditionFired,
    MovementThrew,
    ConditionThrew,
    StopToken,
    DriveStop,
    Watchdog,
}

/// <summary>What goes wrong in the movement's clean-up.</summary>
public enum MovementFault
{
    None,

    /// <summary>The iterator's <c>finally</c> block throws (it runs inside the last MoveNext or inside Dispose).</summary>
    FinallyThrows,

    /// <summary>The enumerator's <c>Dispose()</c> throws (a hand-written enumerator).</summary>
    DisposeThrows,
}

/// <summary>
/// Faults in clean-up code, on every exit path: the movement's finally or Dispose, a condition's
/// Dispose, a drive writer failing to zero. Whatever fails, every other writer is zeroed, every
/// iterator is disposed once, no thread is left, and every failure is reported — carried by what
/// Wait() throws, in <see cref="DriveTask.SuppressedExceptions"/>, thrown to the caller of
/// DriveStop(), and logged.
/// </summary>
public sealed class FaultInjectionTests
{
    private const int IntervalMs = 10;
    private const int TimeoutMs = 200;

    public static IEnumerable<object[]> Matrix()
    {
        foreach (ExitPath path in Enum.GetValues<ExitPath>())
        {
            foreach (MovementFault m in Enum.GetValues<MovementFault>())
            {
                foreach (bool conditionDispose in new[] { false, true })
                {
                    foreach (bool writer in new[] { false, true })
                    {
                        yield return [path, m, conditionDispose, writer];
                    }
                }
            }
        }
    }

    [Theory]
    [MemberData(nameof(Matrix))]
    public void EveryFault_OnEveryExitPath_IsReportedAndTheVehicleStopsClean(ExitPath path, MovementFault movementFault, bool conditionDisposeThrows, bool writerFailsToZero) =>
        HangGuard.Run(
            () => Run(path, movementFault, conditionDisposeThrows, writerFailsToZero),
            TimeSpan.FromSeconds(20),
            () => $"{path} movement={movementFault} conditionDispose={conditionDisposeThrows} writer={writerFailsToZero}");

    private static void Run(ExitPath path, MovementFault movementFault, bool conditionDisposeThrows, bool writerFailsToZero)
    {
        var pilotLog = new RecordingLogger();
        var taskLog = new RecordingLogger();
        var injected = new List<Exception>();
        Exception? original = null;
        int movementFinally = 0;

        VirtualClock clock = DriveClock.CreateVirtual();
        using var participation = clock.Participate("fault-test");
        int baseline = clock.ParticipantCount;
        var pilot = new LoggingPilot(clock, pilotLog);
        DObject[] drives = [pilot.AddDrive("left"), pilot.AddDrive("right")];
        var lift = new TestWriter(clock, "lift", fails: false, injected);
        pilot.RegisterWriter(lift);
        var broken = new TestWriter(clock, "brokenlink", fails: writerFailsToZero, injected);
        pilot.RegisterWriter(broken);
        pilot.Timeout = TimeSpan.FromMilliseconds(TimeoutMs);

        IEnumerable<bool> Movement()
        {
            try
            {
                for (int k = 0; k < (path == ExitPath.Completed ? 5 : 1000); k++)
                {
                    foreach (DObject d in drives)
                    {
                        d.Set(300, 0.1);
                    }

                    lift.Write(5);
                    broken.Write(7);
                    if (path == ExitPath.Watchdog && k == 3)
                    {
                        clock.Sleep(TimeSpan.FromMilliseconds(500));
                    }

                    if (path == ExitPath.MovementThrew && k == 3)
                    {
                        original = new InvalidDataException("movement failed at tick 3");
                        throw original;
                    }

                    yield return true;
                }
            }
            finally
            {
                movementFinally++;
                if (movementFault == MovementFault.FinallyThrows)
                {
                    var f = new InvalidOperationException("the movement's finally failed");
                    lock (injected)
                    {
                        injected.Add(f);
                    }

                    throw f;
                }
            }
        }

        IEnumerable<bool> PathCondition()
        {
            for (int i = 0; ; i++)
            {
                if (path == ExitPath.ConditionThrew && i == 3)
                {
                    original = new InvalidDataException("condition failed at poll 3");
                    throw original;
                }

                yield return path == ExitPath.ConditionFired && i == 3;
            }
        }

        static IEnumerable<bool> NeverFires()
        {
            while (true)
            {
                yield return false;
            }
        }

        IEnumerable<bool> movementSeq = Movement();
        if (movementFault == MovementFault.DisposeThrows)
        {
            movementSeq = new ThrowingDispose(movementSeq, "the movement's Dispose failed", injected);
        }

        var movement = new Counted(movementSeq);
        var pathCondition = new Counted(PathCondition());
        var otherCondition = new Counted(conditionDisposeThrows ? new ThrowingDispose(NeverFires(), "a condition's Dispose failed", injected) : NeverFires());

        var task = DriveTask.WaitDriveTaskBegin(
            Bound(pilot, movement),
            new DriveTaskOptions { Clock = clock, Interval = TimeSpan.FromMilliseconds(IntervalMs), Logger = taskLog, Name = $"{path}-{movementFault}-{conditionDisposeThrows}-{writerFailsToZero}" });
        Assert.Equal(1, task.DoUntil(pathCondition));
        Assert.Equal(2, task.DoUntil(otherCondition));

        Exception? toDriveStopCaller = null;
        ClockSignal stopperDone = clock.CreateSignal();
        Thread? stopper = null;
        if (path is ExitPath.StopToken or ExitPath.DriveStop)
        {
            stopper = clock.StartThread("stopper", () =>
            {
                try
                {
                    clock.Sleep(TimeSpan.FromMilliseconds(35));
                    if (path == ExitPath.StopToken)
                    {
                        task.stopToken = true;
                    }
                    else
                    {
                        pilot.DriveStop();
                    }
                }
                catch (AggregateException ex)
                {
                    toDriveStopCaller = ex;
                }
                finally
                {
                    stopperDone.Set();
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

        (double, double)[] drivesAfterWait = [.. drives.Select(d => d.Read())];
        double liftAfterWait = lift.Value;
        int faultsDuringTask;
        lock (injected)
        {
            faultsDuringTask = injected.Count;
        }

        if (stopper is not null)
        {
            clock.Wait(stopperDone);
            stopper.Join();
        }

        pilot.Dispose();

        // ---- what must hold whatever failed
        Assert.True(task.IsCompleted);
        Assert.Equal(1, movement.Disposed);
        Assert.Equal(1, movementFinally);
        Assert.Equal(1, pathCondition.Disposed);
        Assert.Equal(1, otherCondition.Disposed);
        Assert.Equal(baseline, clock.ParticipantCount);

        bool faultOccurred = faultsDuringTask > 0;
        bool normalEnd = path == ExitPath.Completed && !faultOccurred;
        if (normalEnd)
        {
            Assert.Equal(0, result);
            Assert.Null(thrown);
            Assert.All(drivesAfterWait, d => Assert.Equal((300.0, 0.1), d)); // as the movement left them
            Assert.Equal(5, liftAfterWait);
        }
        else
        {
            Assert.All(drivesAfterWait, d => Assert.Equal((0.0, 0.0), d));
            Assert.Equal(0, liftAfterWait);
            if (path != ExitPath.ConditionFired || faultOccurred)
            {
                Assert.NotNull(thrown);
            }
        }

        // The writer that cannot zero is tried on every zeroing; the good ones are zero.
        if (writerFailsToZero && !normalEnd)
        {
            Assert.NotEmpty(injected.OfType<IOException>());
        }

        // ---- the outcome: the first failure decides; without a fault the table holds
        switch (path)
        {
            case ExitPath.MovementThrew when movementFault == MovementFault.FinallyThrows:
                // C#: an exception thrown by a finally replaces the one in flight, inside MoveNext().
                Assert.IsType<InvalidOperationException>(thrown);
                Assert.Contains("finally", thrown!.Message, StringComparison.Ordinal);
                break;
            case ExitPath.MovementThrew:
            case ExitPath.ConditionThrew:
                Assert.Same(original, thrown);
                break;
            case ExitPath.ConditionFired when !faultOccurred:
                Assert.Equal(1, result);
                break;
            case ExitPath.StopToken or ExitPath.DriveStop or ExitPath.Watchdog:
                // A stop from outside keeps its reason whatever fails after it — a clean-up that throws,
                // a drive that cannot be zeroed (issue 14, defect 8; the queue halts on that reason).
                var outside = Assert.IsType<DriveStoppedException>(thrown);
                Assert.Equal(ExpectedReason(path), task.StopReason);
                Assert.Equal(ExpectedReason(path), outside.Reason);
                Assert.Equal(-1, task.stopped_reason);
                if (writerFailsToZero)
                {
                    Assert.NotNull(outside.ZeroingFailure);
                    Assert.Contains("brokenlink", outside.ZeroingFailure!.InnerExceptions[0].Message, StringComparison.Ordinal);
                    Assert.Same(outside.ZeroingFailure, task.ZeroingFailure);
                }

                break;
            case ExitPath.ConditionFired when injected.TrueForAll(e => e is IOException):
                // Only the zeroing failed: the condition's stop keeps its reason and carries the failure.
                var stopped = Assert.IsType<DriveStoppedException>(thrown);
                Assert.Equal(StopReason.ConditionFired, task.StopReason);
                Assert.Equal(StopReason.ConditionFired, stopped.Reason);
                Assert.NotNull(stopped.ZeroingFailure);
                Assert.Contains("brokenlink", stopped.ZeroingFailure!.InnerExceptions[0].Message, StringComparison.Ordinal);
                Assert.Same(stopped.ZeroingFailure, task.ZeroingFailure);
                Assert.Equal(1, task.stopped_reason);
                break;
            default:
                if (faultOccurred)
                {
                    Assert.Equal(StopReason.Faulted, task.StopReason);
                    Assert.Contains(injected, e => Faults.Carries(thrown, e));
                }

                break;
        }

        static StopReason ExpectedReason(ExitPath p) => p switch
        {
            ExitPath.ConditionFired => StopReason.ConditionFired,
            ExitPath.StopToken => StopReason.StopRequested,
            ExitPath.DriveStop => StopReason.DriveStop,
            _ => StopReason.Watchdog,
        };

        if (thrown is not null && thrown is not DriveStoppedException)
        {
            Assert.Equal(StopReason.Faulted, task.StopReason);
            Assert.Equal(-1, task.stopped_reason);
        }

        // ---- every failure is reported and logged, none swallowed
        IReadOnlyList<Exception> suppressed = task.SuppressedExceptions;
        if (original is not null && !(path == ExitPath.MovementThrew && movementFault == MovementFault.FinallyThrows))
        {
            Assert.True(Faults.Carries(thrown, original) || suppressed.Any(s => Faults.Carries(s, original)), "the original exception was lost");
            Assert.True(taskLog.LoggedError(original), "the original exception was not logged");
        }

        foreach (Exception e in injected)
        {
            bool viaWait = Faults.Carries(thrown, e);
            bool viaSuppressed = suppressed.Any(s => Faults.Carries(s, e));
            bool viaCaller = Faults.Carries(toDriveStopCaller, e);
            bool viaTaskLog = taskLog.LoggedError(e);
            bool viaPilotLog = pilotLog.LoggedError(e);
            Assert.True(viaWait || viaSuppressed || viaCaller || viaPilotLog, $"'{e.Message}' was swallowed: not thrown by Wait, not in SuppressedExceptions, not thrown to DriveStop's caller, not in the pilot's log");
            Assert.True(viaCaller || viaTaskLog || viaPilotLog, $"'{e.Message}' was reported but never logged");
        }

        // Nothing but the injected failures (and the original) is reported.
        Assert.All(suppressed, s => Assert.True(injected.Any(e => Faults.Carries(s, e)) || (original is not null && Faults.Carries(s, original)), $"unexpected suppressed exception {s}"));
        Assert.DoesNotContain(taskLog.Entries, e => e.Level >= LogLevel.Error && e.Exception is not null
            && !injected.Any(i => Faults.Carries(e.Exception, i)) && !(original is not null && Faults.Carries(e.Exception, original)));
    }

    [Fact]
    public void WriterThatCannotBeZeroed_WatchdogRetriesOncePerTimeout_InsteadOfSpinning()
    {
        // Found by the matrix above: rule (b) saw the broken writer still non-zero right after its
        // failed zeroing and fired again at once, forever: virtual time froze (a hang), and on the
        // real-time clock the watchdog spun a core and flooded the log.
        HangGuard.Run(
            () =>
            {
                var log = new RecordingLogger();
                var injected = new List<Exception>();
                using var vt = new VirtualTime();
                using var pilot = new LoggingPilot(vt.Clock, log);
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                var broken = new TestWriter(vt.Clock, "brokenlink", fails: true, injected);
                pilot.RegisterWriter(broken);
                broken.Write(3);
                pilot.RegisterWriter(new TestWriter(vt.Clock, "wake", fails: false, injected)); // wakes the watchdog to plan

                vt.Clock.Sleep(TimeSpan.FromMilliseconds(1050));

                // Fires at 100, 200, …, 1000 ms: once per timeout, each failure logged once.
                Assert.Equal(10, pilot.WatchdogStops);
                Assert.Equal(10, injected.Count);
                Assert.Equal(10, log.Entries.Count(e => e.Level == LogLevel.Critical));
            },
            TimeSpan.FromSeconds(20),
            () => "virtual-time watchdog with a writer that cannot be zeroed");
    }

    [Fact]
    public void WriterThatCannotBeZeroed_OnTheRealTimeClock_WatchdogDoesNotSpin()
    {
        var injected = new List<Exception>();
        using var pilot = new LoggingPilot(DriveClock.RealTime, new RecordingLogger());
        pilot.Timeout = TimeSpan.FromMilliseconds(50);
        var broken = new TestWriter(DriveClock.RealTime, "brokenlink", fails: true, injected);
        pilot.RegisterWriter(broken);
        broken.Write(3);
        pilot.RegisterWriter(new TestWriter(DriveClock.RealTime, "wake", fails: false, injected));
        Thread.Sleep(600);
        long stops = pilot.WatchdogStops;

        // About 12 in 600 ms; a spinning watchdog makes hundreds of thousands.
        Assert.InRange(stops, 3, 30);
    }

    private static IEnumerable<bool> Bound(PilotBase pilot, IEnumerable<bool> seq) => Pilot.PilotStopTests.Bound(pilot, seq);

    /// <summary>A pilot whose log can be read.</summary>
    private sealed class LoggingPilot(DriveClock clock, ILogger logger) : PilotBase("fault-pilot", clock, logger)
    {
        public override Pose ReadPose() => default;

        public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, true);
    }

    /// <summary>A writer that is not a DObject (a lift, a link); optionally failing every time it is zeroed.</summary>
    private sealed class TestWriter(DriveClock clock, string name, bool fails, List<Exception> injected) : IDriveWriter
    {
        private double _value;
        private long _last;

        public string Name => name;

        public bool IsZero => Volatile.Read(ref _value) == 0;

        public long LastWriteTimestamp => Volatile.Read(ref _last);

        public double Value => Volatile.Read(ref _value);

        public void Write(double v)
        {
            Volatile.Write(ref _value, v);
            Volatile.Write(ref _last, clock.Timestamp);
        }

        public void Zero()
        {
            if (fails)
            {
                var ex = new IOException($"{name}: link down while zeroing");
                lock (injected)
                {
                    injected.Add(ex);
                }

                throw ex;
            }

            Volatile.Write(ref _value, 0);
        }
    }

    /// <summary>Wraps a sequence; its enumerator's Dispose disposes the inner one, then throws.</summary>
    private sealed class ThrowingDispose(IEnumerable<bool> inner, string message, List<Exception> injected) : IEnumerable<bool>
    {
        public IEnumerator<bool> GetEnumerator() => new Enumerator(inner.GetEnumerator(), message, injected);

        IEnumerator IEnumerable.GetEnumerator() => GetEnumerator();

        private sealed class Enumerator(IEnumerator<bool> e, string message, List<Exception> injected) : IEnumerator<bool>
        {
            public bool Current => e.Current;

            object IEnumerator.Current => Current;

            public bool MoveNext() => e.MoveNext();

            public void Reset() => throw new NotSupportedException();

            public void Dispose()
            {
                e.Dispose();
                var ex = new InvalidOperationException(message);
                lock (injected)
                {
                    injected.Add(ex);
                }

                throw ex;
            }
        }
    }
}
