using System.Collections;
using ClumsyCore.Tests.Pilot;
using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// How a stop ends when something fails after it was decided, in virtual time, with a listener of
/// the test's own in place of a pilot: a finally block that throws, a vehicle that fails while the
/// task stops or ends, a movement that throws once the stop is decided. The stop keeps its reason,
/// the vehicle is told once per stop (and once more only to zero after a normal end), and no
/// exception is swallowed.
/// </summary>
public sealed class DriveTaskListenerFailureTests
{
    private static DriveTaskOptions Options(VirtualTime vt, RecordingListener listener, string name, ILogger? logger = null) =>
        new() { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = name, Listener = listener, Logger = logger };

    private static IEnumerable<bool> Forever()
    {
        while (true)
        {
            yield return true;
        }
    }

    private static IEnumerable<bool> FinallyThrows(Exception ex)
    {
        try
        {
            while (true)
            {
                yield return true;
            }
        }
        finally
        {
            throw ex;
        }
    }

    /// <summary>
    /// A stop from outside whose movement's finally block throws: the stop keeps its reason, the
    /// vehicle is told once (no second zeroing as after a normal end), and the finally's exception is
    /// the DriveStoppedException's inner one. A second Stop() says it stopped nothing.
    /// </summary>
    [Fact]
    public void OutsideStop_ThenTheFinallyThrows_KeepsTheReason_TellsTheVehicleOnce_AndCarriesTheException()
    {
        using var vt = new VirtualTime();
        var listener = new RecordingListener(vt.Clock);
        var thrown = new InvalidDataException("the brake would not release");
        DriveTask task = DriveTask.WaitDriveTaskBegin(FinallyThrows(thrown), Options(vt, listener, "braked"));
        Assert.Equal(-1, task.StopTimestamp); // running
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(60));

        Assert.True(task.Stop());
        Assert.False(task.Stop()); // already stopping: this call stopped nothing
        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(StopReason.StopRequested, ex.Reason);
        Assert.Equal(StopReason.StopRequested, task.StopReason);
        Assert.Equal("stopToken was set", task.StopDetail);
        Assert.Equal(VirtualTime.Ms(60), task.StopTimestamp);
        Assert.Same(thrown, ex.InnerException);
        Assert.Contains(thrown, task.SuppressedExceptions);
        Assert.Equal([StopReason.StopRequested], listener.Stopping);
        Assert.Equal(1, listener.Ended);
    }

    /// <summary>
    /// The vehicle fails as a normally ended task ends (OnEnded throws): the task faults with that
    /// exception, the vehicle is told to zero (OnStopping with Faulted after the normal end's), and
    /// Wait rethrows it.
    /// </summary>
    [Fact]
    public void NormalEnd_ThenTheVehicleFailsAtTheEnd_FaultsTheTask_AndZeroesTheDrives()
    {
        using var vt = new VirtualTime();
        var failure = new IOException("the lift controller is gone");
        var listener = new RecordingListener(vt.Clock) { FailEnded = failure };
        DriveTask task = DriveTask.WaitDriveTaskBegin(Ticks(3), Options(vt, listener, "lift"));

        var ex = Assert.Throws<IOException>(() => task.Wait());

        Assert.Same(failure, ex);
        Assert.Equal(StopReason.Faulted, task.StopReason);
        Assert.Equal(-1, task.stopped_reason);
        Assert.Equal("the vehicle failed while the task was ending", task.StopDetail);
        Assert.Equal([StopReason.Completed, StopReason.Faulted], listener.Stopping);
    }

    /// <summary>
    /// The vehicle fails while the task stops with an exception that is not an AggregateException:
    /// the zeroing failure wraps it, saying what happened; the stop keeps its reason.
    /// </summary>
    [Fact]
    public void TheVehicleFailsWhileStopping_ItsExceptionIsWrappedAsTheZeroingFailure_TheReasonIsKept()
    {
        using var vt = new VirtualTime();
        var log = new ListLogger();
        var failure = new IOException("drive 'left' did not answer");
        var listener = new RecordingListener(vt.Clock) { FailStopping = r => r == StopReason.StopRequested ? failure : null };
        DriveTask task = DriveTask.WaitDriveTaskBegin(Forever(), Options(vt, listener, "wrapped", log));

        task.Stop();
        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(StopReason.StopRequested, ex.Reason);
        AggregateException zeroing = Assert.IsType<AggregateException>(task.ZeroingFailure);
        Assert.StartsWith("DriveTask 'wrapped': the vehicle failed while the task was stopping.", zeroing.Message, StringComparison.Ordinal);
        Assert.Same(failure, Assert.Single(zeroing.InnerExceptions));
        Assert.Same(zeroing, ex.ZeroingFailure);
        lock (log.Entries)
        {
            Assert.Single(log.Entries, e => e.Level == LogLevel.Error && e.Message == "DriveTask 'wrapped': the vehicle failed to zero its drives while the task was stopping");
        }
    }

    /// <summary>
    /// An AggregateException from the vehicle (the pilot's form: one inner exception per drive) is
    /// the zeroing failure itself, not wrapped again; a zeroing failure the stopper already found is
    /// kept before a later one, which is kept among the suppressed exceptions.
    /// </summary>
    [Fact]
    public void TheVehiclesOwnAggregate_IsTheZeroingFailure_AndTheStoppersFailureComesFirst()
    {
        using var vt = new VirtualTime();
        var perDrive = new AggregateException(new IOException("drive 'left' did not zero"));
        var listener = new RecordingListener(vt.Clock) { FailStopping = _ => perDrive };
        DriveTask plain = DriveTask.WaitDriveTaskBegin(Forever(), Options(vt, listener, "plain"));
        plain.Stop();
        Assert.Throws<DriveStoppedException>(() => plain.Wait());
        Assert.Same(perDrive, plain.ZeroingFailure);

        var found = new AggregateException(new TimeoutException("drive 'lift' hung"));
        DriveTask byHand = DriveTask.WaitDriveTaskBegin(Forever(), Options(vt, new RecordingListener(vt.Clock) { FailStopping = _ => perDrive }, "byHand"));
        Assert.True(byHand.StopCore(StopReason.DriveStop, "DriveStop() was called", found));
        var ex = Assert.Throws<DriveStoppedException>(() => byHand.Wait());

        Assert.Equal(StopReason.DriveStop, ex.Reason);
        Assert.Same(found, byHand.ZeroingFailure);
        Assert.Same(found, ex.ZeroingFailure);
        Assert.Contains(perDrive, byHand.SuppressedExceptions);
    }

    /// <summary>
    /// A movement blocked in MoveNext when the stop is decided, which then throws: the exception is
    /// kept (suppressed, the DriveStoppedException's inner one) and logged as coming after the stop,
    /// naming the tick; the stop keeps its reason.
    /// </summary>
    [Fact]
    public void AMovementThatThrowsAfterTheStopWasDecided_IsKeptAndLogged_NotSwallowed()
    {
        using var vt = new VirtualTime();
        var log = new ListLogger();
        var listener = new RecordingListener(vt.Clock);
        var late = new InvalidDataException("the encoder failed");
        IEnumerable<bool> Blocks()
        {
            yield return true;
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(100)); // tick 1, from 20 ms to 120 ms
            throw late;
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(Blocks(), Options(vt, listener, "late", log));
        DriveTaskEndingTests.StartParticipant(vt.Clock, () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(50));
            task.Stop();
        });

        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(StopReason.StopRequested, ex.Reason);
        Assert.Equal(VirtualTime.Ms(50), task.StopTimestamp);
        Assert.Same(late, ex.InnerException);
        Assert.Same(late, Assert.Single(task.SuppressedExceptions));
        Assert.Equal([StopReason.StopRequested], listener.Stopping);
        lock (log.Entries)
        {
            Assert.Single(log.Entries, e => e.Level == LogLevel.Error && e.Message == "DriveTask 'late': the movement threw on tick 1 after the task had started stopping");
        }
    }

    /// <summary>
    /// A movement's finally block runs as its task (<see cref="DriveTask.Current"/>), after a stop as
    /// after a normal end: so a write it makes to another pilot's drive is refused as the task's, and
    /// that drive never moves.
    /// </summary>
    [Fact]
    public void TheFinallyBlock_RunsAsItsTask_SoItsWriteToAnotherPilotsDriveIsRefused()
    {
        using var vt = new VirtualTime();
        using var mine = new TestPilot(vt.Clock, name: "mine");
        using var other = new TestPilot(vt.Clock, name: "other");
        DriveTask? current = null;
        Exception? refused = null;
        IEnumerable<bool> Stray()
        {
            try
            {
                while (true)
                {
                    yield return true;
                }
            }
            finally
            {
                current = DriveTask.Current;
                try
                {
                    other.DObject.Set(900, 0.3); // not this task's vehicle
                }
                catch (InvalidOperationException ex)
                {
                    refused = ex;
                }
            }
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(mine.Bind(Stray()), new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20) });
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(40));
        task.Stop();
        Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Same(task, current);
        Assert.NotNull(refused);
        Assert.Contains("'other'", refused.Message, StringComparison.Ordinal);
        Assert.Equal((0.0, 0.0), other.DObject.Read());
        Assert.True(mine.AllDrivesZero());
    }

    /// <summary>
    /// The vehicle is told of each completed cycle (its keep-alive), not of the MoveNext that ended the
    /// movement; a keep-alive that fails faults the task at once, naming the tick, and that tick counts.
    /// </summary>
    [Fact]
    public void TheVehicleIsToldOfEachCompletedCycleOnly_AndAKeepAliveThatFails_FaultsTheTaskNamingTheTick()
    {
        using var vt = new VirtualTime();
        var listener = new RecordingListener(vt.Clock);
        Assert.Equal(0, DriveTask.WaitDriveTask(Ticks(3), Options(vt, listener, "told")));
        Assert.Equal(3, listener.Cycles);

        var failure = new IOException("the drive output is gone");
        var failing = new RecordingListener(vt.Clock) { FailCycle = n => n == 3 ? failure : null };
        DriveTask task = DriveTask.WaitDriveTaskBegin(Forever(), Options(vt, failing, "keepalive"));

        Assert.Same(failure, Assert.Throws<IOException>(() => task.Wait()));
        Assert.Equal(StopReason.Faulted, task.StopReason);
        Assert.Equal("the drive output's keep-alive failed on tick 2", task.StopDetail);
        Assert.Equal([StopReason.Faulted], failing.Stopping);
        DriveTaskStatistics stats = task.Statistics;
        Assert.Equal(3, stats.Ticks); // ticks 0 and 1, and tick 2 whose keep-alive failed
        Assert.Equal(0, stats.Lateness.MaxNs); // tick 2 recorded as it was: on time, taking no time
        Assert.Equal(0, stats.MoveNextDuration.MaxNs);
    }

    /// <summary>
    /// A normal end whose enumerator's Dispose throws, and then the vehicle fails to zero the drives
    /// for that fault: the task faults with the Dispose's exception, the zeroing failure is kept among
    /// the suppressed exceptions, and both are logged, the second saying what the zeroing was for.
    /// </summary>
    [Fact]
    public void NormalEnd_ThenDisposeThrows_AndTheVehicleFailsToZero_BothAreKeptAndLogged()
    {
        using var vt = new VirtualTime();
        var log = new ListLogger();
        var zeroing = new IOException("drive 'left' did not answer");
        var listener = new RecordingListener(vt.Clock) { FailStopping = r => r == StopReason.Faulted ? zeroing : null };
        var thrown = new InvalidDataException("the brake would not release");
        DriveTask task = DriveTask.WaitDriveTaskBegin(new DisposeThrows(2, thrown), Options(vt, listener, "unzeroed", log));

        Assert.Same(thrown, Assert.Throws<InvalidDataException>(() => task.Wait()));

        Assert.Equal(StopReason.Faulted, task.StopReason);
        Assert.Equal("disposing the movement (its finally block) threw", task.StopDetail);
        Assert.Equal([StopReason.Completed, StopReason.Faulted], listener.Stopping);
        Assert.Same(zeroing, Assert.Single(task.SuppressedExceptions));
        lock (log.Entries)
        {
            Assert.Equal(
                [
                    "DriveTask 'unzeroed': disposing the movement (its finally block) threw",
                    "DriveTask 'unzeroed': the vehicle failed to zero its drives after disposing the movement (its finally block) threw",
                ],
                log.Entries.Where(e => e.Level == LogLevel.Error).Select(e => e.Message));
        }
    }

    /// <summary>
    /// A condition stops the task (the drives are zeroed for it), then the movement's finally block
    /// throws: the task faults with that exception, and the vehicle is not told to zero a second time.
    /// </summary>
    [Fact]
    public void AConditionsStop_ThenTheFinallyThrows_FaultsTheTask_WithoutASecondZeroing()
    {
        using var vt = new VirtualTime();
        var listener = new RecordingListener(vt.Clock);
        var thrown = new InvalidDataException("the brake would not release");
        DriveTask task = DriveTask.WaitDriveTaskBegin(FinallyThrows(thrown), Options(vt, listener, "fired"));
        task.DoUntil(FiresAt(2));

        Assert.Same(thrown, Assert.Throws<InvalidDataException>(() => task.Wait()));

        Assert.Equal(StopReason.Faulted, task.StopReason);
        Assert.Equal("disposing the movement (its finally block) threw", task.StopDetail);
        Assert.Equal([StopReason.ConditionFired], listener.Stopping);
        Assert.Equal(1, listener.Ended);
    }

    private static IEnumerable<bool> Ticks(int n)
    {
        for (int i = 0; i < n; i++)
        {
            yield return true;
        }
    }

    private static IEnumerable<bool> FiresAt(int poll)
    {
        for (int i = 0; ; i++)
        {
            yield return i >= poll;
        }
    }

    /// <summary>A hand-written movement that yields <c>ticks</c> times and ends; its Dispose throws.</summary>
    private sealed class DisposeThrows(int ticks, Exception thrown) : IEnumerable<bool>, IEnumerator<bool>
    {
        private int _position;

        public bool Current => true;

        object IEnumerator.Current => Current;

        public IEnumerator<bool> GetEnumerator() => this;

        IEnumerator IEnumerable.GetEnumerator() => this;

        public bool MoveNext() => _position++ < ticks;

        public void Reset() => throw new NotSupportedException();

        public void Dispose() => throw thrown;
    }

    /// <summary>A vehicle that records what it is told, and fails where the test says.</summary>
    private sealed class RecordingListener(DriveClock clock) : IDriveTaskListener
    {
        private readonly List<StopReason> _stopping = [];
        private int _ended;
        private int _cycles;

        public DriveClock Clock => clock;

        public Func<StopReason, Exception?>? FailStopping { get; init; }

        public Exception? FailEnded { get; init; }

        /// <summary>Given the cycle's number (1 for tick 0's), an exception for the keep-alive to throw, or null.</summary>
        public Func<int, Exception?>? FailCycle { get; init; }

        public int Cycles => Volatile.Read(ref _cycles);

        public StopReason[] Stopping
        {
            get
            {
                lock (_stopping)
                {
                    return [.. _stopping];
                }
            }
        }

        public int Ended => Volatile.Read(ref _ended);

        public void OnStarting(DriveTask task)
        {
        }

        public void OnCycle(DriveTask task)
        {
            int n = Interlocked.Increment(ref _cycles);
            if (FailCycle?.Invoke(n) is { } ex)
            {
                throw ex;
            }
        }

        public void OnStopping(DriveTask task, StopReason reason)
        {
            lock (_stopping)
            {
                _stopping.Add(reason);
            }

            if (FailStopping?.Invoke(reason) is { } ex)
            {
                throw ex;
            }
        }

        public void OnEnded(DriveTask task)
        {
            Interlocked.Increment(ref _ended);
            if (FailEnded is { } ex)
            {
                throw ex;
            }
        }
    }
}
