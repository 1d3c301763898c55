using ClumsyCore.Tests.Pilot;
using ClumsyCore.Tests.Reliability;
using Microsoft.Extensions.Logging;
using Xunit.Abstractions;
using Cfg = ClumsyCore.Configuration;

namespace ClumsyCore.Tests.Safety;

/// <summary>
/// Issue 14's defects 1–8: each is a way for a vehicle to keep moving (or the process to die) when
/// it must not. Every test here failed (or hung, or crashed the test host) on the code before the fix.
/// </summary>
public sealed class SafetyChainTests(ITestOutputHelper output)
{
    private static readonly TimeSpan Limit = TimeSpan.FromSeconds(30);

    private static DriveTaskOptions Options(PilotBase pilot, double intervalMs = 20, ILogger? logger = null, DriveTaskScheduler? scheduler = null) =>
        new() { Clock = pilot.Clock, Interval = TimeSpan.FromMilliseconds(intervalMs), Logger = logger, Scheduler = scheduler, Name = "safety" };

    private static IEnumerable<bool> Drive(PilotBase pilot, double speed, int ticks = int.MaxValue, Action<int>? onTick = null)
    {
        for (int i = 0; i < ticks; i++)
        {
            pilot.DObject.Set(speed, 0.1);
            onTick?.Invoke(i);
            yield return true;
        }
    }

    // ---- 1. A logger that throws kills the process; a stop logs before it zeroes.

    [Fact]
    public void ThrowingLogger_OnEveryClumsyThread_NeverEscapes_AndTheStopStillZeroes()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                var log = new ThrowingLogger();
                using var pilot = new LoggingTestPilot(vt.Clock, log).Init();
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                long failuresBefore = GuardedLoggerFailures();

                // Loop thread: the movement throws, the engine logs the failure (through the throwing logger).
                var boom = new InvalidDataException("movement failed");
                IEnumerable<bool> Throws()
                {
                    pilot.DObject.Set(500, 0);
                    yield return true;
                    throw boom;
                }

                var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Throws()), Options(pilot, logger: log));
                Assert.Same(boom, Assert.Throws<InvalidDataException>(() => task.Wait()));
                Assert.True(pilot.AllDrivesZero());

                // Watchdog thread: a stalled movement; the watchdog logs through the throwing logger.
                var stalled = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 300, onTick: i =>
                {
                    if (i == 2)
                    {
                        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
                    }
                })), Options(pilot, logger: log));
                var stop = Assert.Throws<DriveStoppedException>(() => stalled.Wait());
                Assert.Equal(StopReason.Watchdog, stop.Reason);
                Assert.True(pilot.AllDrivesZero());

                // Queue thread: an action fails, the queue logs it, and goes on.
                using var queue = new SimpleAgvInterface(pilot, log);
                queue.Queue("fails", () => throw new InvalidOperationException("action failed"));
                queue.Queue("runs", () => DriveTask.WaitDriveTask(pilot.Bind(Drive(pilot, 100, ticks: 3)), Options(pilot, logger: log)));
                queue.WaitIdle();
                Assert.Equal(QueueItemState.Failed, queue.queueInfo[0].State);
                Assert.Equal(QueueItemState.Done, queue.queueInfo[1].State);

                Assert.True(log.Calls > 0, "the logger was never called: the test proves nothing");
                Assert.True(GuardedLoggerFailures() > failuresBefore);
            },
            Limit,
            () => "throwing logger");
    }

    [Fact]
    public void EveryLogCallOfAStop_ComesAfterTheDrivesAreZero()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                LoggingTestPilot? pilotRef = null;
                var log = new ProbeLogger(() => pilotRef!.AllDrivesZero());
                using var pilot = new LoggingTestPilot(vt.Clock, log).Init();
                pilotRef = pilot;
                pilot.Timeout = TimeSpan.FromMilliseconds(100);

                // Faulted: the failure is logged on the loop thread.
                IEnumerable<bool> Throws()
                {
                    for (int i = 0; ; i++)
                    {
                        pilot.DObject.Set(500, 0.2);
                        if (i == 3)
                        {
                            throw new InvalidDataException("boom");
                        }

                        yield return true;
                    }
                }

                log.Armed = true;
                var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Throws()), Options(pilot, logger: log));
                Assert.Throws<InvalidDataException>(() => task.Wait());

                // Watchdog: the stop is logged on the watchdog thread.
                var stalled = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 300, onTick: i =>
                {
                    if (i == 2)
                    {
                        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
                    }
                })), Options(pilot, logger: log));
                Assert.Throws<DriveStoppedException>(() => stalled.Wait());

                output.WriteLine($"{log.ErrorCalls} warning/error log calls, {log.CallsWithDrivesMoving} with a drive still commanded");
                Assert.True(log.ErrorCalls >= 2, "the stops were not logged: the test proves nothing");
                Assert.Equal(0, log.CallsWithDrivesMoving);
            },
            Limit,
            () => "log order");
    }

    // ---- 2. A condition blocked forever lets the movement drive on unwatched.

    [Theory]
    [InlineData(false)]
    [InlineData(true)]
    public void ConditionBlockedInMoveNext_WatchdogStopsTheTask_WithinTheTimeout(bool shared)
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                pilot.Timeout = TimeSpan.FromMilliseconds(300);
                using DriveTaskScheduler? scheduler = shared ? DriveTaskScheduler.Create(vt.Clock) : null;
                long blockedAt = -1;
                IEnumerable<bool> DeadSensor()
                {
                    for (int i = 0; ; i++)
                    {
                        if (i == 5)
                        {
                            blockedAt = vt.Clock.Timestamp;
                            vt.Clock.Sleep(TimeSpan.FromSeconds(5)); // waits for a sensor that never answers
                        }

                        yield return false;
                    }
                }

                var movement = new Counted(Drive(pilot, 400));
                var condition = new Counted(DeadSensor());
                var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(movement), Options(pilot, scheduler: scheduler));
                task.DoUntil(condition);

                var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

                Assert.Equal(StopReason.Watchdog, ex.Reason);
                Assert.True(pilot.AllDrivesZero());
                long stoppedAfter = task.StopTimestamp - blockedAt;
                output.WriteLine($"shared={shared}: stopped {stoppedAfter / 1e6:0.#} ms after the condition blocked; {ex.Message}");
                // Measured from the last completed poll, one tick (20 ms) before the condition blocked.
                Assert.InRange(stoppedAfter, VirtualTime.Ms(300 - 20), VirtualTime.Ms(300));
                Assert.Equal(1, movement.Disposed);
                Assert.Equal(1, condition.Disposed);
                Assert.Equal(1, pilot.WatchdogStops);
            },
            Limit,
            () => $"blocked condition shared={shared}");
    }

    [Fact]
    public void ConditionBlockedOnADeadSensor_RealTime_DriveZeroedLongBeforeOneAndAHalfSeconds()
    {
        // The issue's own scenario, on real threads: the condition waits on a sensor that never answers.
        using var sensor = new ManualResetEventSlim(false);
        using var pilot = new TestPilot(DriveClock.RealTime);
        pilot.Timeout = TimeSpan.FromMilliseconds(100);
        IEnumerable<bool> DeadSensor()
        {
            yield return false;
            sensor.Wait(TimeSpan.FromSeconds(20));
            yield return false;
        }

        var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 400)), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(10), Name = "dead-sensor" });
        task.DoUntil(DeadSensor());
        bool zeroed = SpinWait.SpinUntil(() => task.StopReason == StopReason.Watchdog && pilot.AllDrivesZero(), TimeSpan.FromSeconds(1.5));
        output.WriteLine($"stopped by {task.StopReason} after {(task.StopTimestamp - task.StartTimestamp) / 1e6:0.#} ms");
        sensor.Set();
        Assert.True(zeroed, "1.5 s after the condition blocked the drive was still commanded");
        Assert.Throws<DriveStoppedException>(() => task.Wait());
    }

    // ---- 3. One writer whose Zero() hangs blocks every stop.

    [Fact]
    public void WriterWhoseZeroHangs_StopAndWatchdogReturn_EveryOtherDriveZeroed_HangReported()
    {
        using var gate = new ManualResetEventSlim(false);
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock, drives: 2);
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                var hung = new HangingWriter("hungbrake", gate);
                var lift = new CustomWriter(vt.Clock, "lift");
                pilot.RegisterWriter(hung);
                pilot.RegisterWriter(lift);

                // DriveStop from outside.
                var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 500, onTick: _ => lift.Write(3))), Options(pilot));
                vt.Clock.Sleep(TimeSpan.FromMilliseconds(50));
                var direct = Assert.Throws<AggregateException>(pilot.DriveStop);
                Assert.Contains(direct.InnerExceptions, e => e is TimeoutException && e.Message.Contains("hungbrake", StringComparison.Ordinal));
                Assert.All(pilot.Writers.OfType<DObject>(), d => Assert.Equal((0.0, 0.0), d.Read()));
                Assert.Equal(0, lift.Value);
                var stop = Assert.Throws<DriveStoppedException>(() => task.Wait());
                Assert.Equal(StopReason.DriveStop, stop.Reason);
                Assert.NotNull(stop.ZeroingFailure);
                Assert.Contains("hungbrake", stop.Message, StringComparison.Ordinal);

                // The watchdog, with the writer still hung from before: reported at once, the others zeroed.
                var stalled = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 300, onTick: i =>
                {
                    lift.Write(4);
                    if (i == 2)
                    {
                        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
                    }
                })), Options(pilot));
                var watchdog = Assert.Throws<DriveStoppedException>(() => stalled.Wait());
                Assert.Equal(StopReason.Watchdog, watchdog.Reason);
                Assert.Contains(watchdog.ZeroingFailure!.InnerExceptions, e => e.Message.Contains("earlier Zero()", StringComparison.Ordinal));
                Assert.All(pilot.Writers.OfType<DObject>(), d => Assert.Equal((0.0, 0.0), d.Read()));
                Assert.Equal(0, lift.Value);
                Assert.Equal(1, hung.ZeroCalls); // never asked again while it hangs

                gate.Set();
                Assert.True(SpinWait.SpinUntil(() => hung.Returned, TimeSpan.FromSeconds(10)));
            },
            Limit,
            () => "hanging writer");
        gate.Set();
    }

    // ---- 4. Reloading the configuration changes the watchdog of running tasks.

    [Collection("Configuration")]
    public sealed class ConfigurationReload(ITestOutputHelper output)
    {
        [Fact]
        public void LoosenedWhileRunning_AStalledTaskIsStillStoppedWithTheTimeoutItStartedWith()
        {
            try
            {
                HangGuard.Run(
                    () =>
                    {
                        using var vt = new VirtualTime();
                        using var pilot = new TestPilot(vt.Clock);
                        Assert.Equal(300, Cfg.conf.DriveTaskTimeout);
                        long stalledAt = -1;
                        var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 300, onTick: i =>
                        {
                            if (i == 3)
                            {
                                Cfg.Apply(Cfg.Parse("""{ "DriveTaskTimeout": 60000 }""", "test"));
                                stalledAt = vt.Clock.Timestamp;
                                vt.Clock.Sleep(TimeSpan.FromSeconds(10));
                            }
                        })), Options(pilot));

                        Assert.Throws<DriveStoppedException>(() => task.Wait());
                        long after = task.StopTimestamp - stalledAt;
                        output.WriteLine($"stopped {after / 1e6:0.#} ms after the stall (config says 60 s now); the pilot's Timeout now reads {pilot.Timeout.TotalMilliseconds} ms");
                        // From the last completed cycle, one tick (20 ms) before the stall.
                        Assert.InRange(after, VirtualTime.Ms(300 - 20), VirtualTime.Ms(300));
                        Assert.Equal(TimeSpan.FromSeconds(60), pilot.Timeout); // tasks started from now on get the new value
                    },
                    Limit,
                    () => "loosened");
            }
            finally
            {
                Cfg.ResetToDefault();
            }
        }

        [Fact]
        public void TightenedWhileRunning_AHealthyTaskRunsToItsEnd()
        {
            try
            {
                HangGuard.Run(
                    () =>
                    {
                        using var vt = new VirtualTime();
                        using var pilot = new TestPilot(vt.Clock);
                        var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 300, ticks: 20, onTick: i =>
                        {
                            if (i == 2)
                            {
                                Cfg.Apply(Cfg.Parse("""{ "DriveTaskInterval": 10, "DriveTaskTimeout": 50 }""", "test"));
                            }
                        })), Options(pilot, intervalMs: 100));

                        Assert.Equal(0, task.Wait()); // 100 ms ticks: a 50 ms watchdog would have killed it
                        Assert.Equal(StopReason.Completed, task.StopReason);
                        Assert.Equal(21, task.Statistics.Ticks); // 20 that yielded, and the one that ended it
                    },
                    Limit,
                    () => "tightened");
            }
            finally
            {
                Cfg.ResetToDefault();
            }
        }
    }

    // ---- 5. A movement writing another pilot's drive is not stopped there.

    [Fact]
    public void MovementWritingAnotherPilotsDrive_IsRefused_TheOtherDriveNeverMoves()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var mine = new TestPilot(vt.Clock, name: "mine");
                using var other = new TestPilot(vt.Clock, name: "other");
                IEnumerable<bool> Stray()
                {
                    mine.DObject.Set(200, 0);
                    yield return true;
                    other.DObject.Set(900, 0.3); // not this task's vehicle
                    yield return true;
                }

                var task = DriveTask.WaitDriveTaskBegin(mine.Bind(Stray()), Options(mine));
                var ex = Assert.Throws<InvalidOperationException>(() => task.Wait());

                Assert.Contains("'other'", ex.Message, StringComparison.Ordinal);
                Assert.Contains("'mine'", ex.Message, StringComparison.Ordinal);
                Assert.Equal((0.0, 0.0), other.DObject.Read());
                Assert.True(mine.AllDrivesZero());
                Assert.Equal(StopReason.Faulted, task.StopReason);
            },
            Limit,
            () => "foreign write");
    }

    [Fact]
    public void WritesFromOutsideAnyTask_AndToTheTasksOwnSecondDrive_StillGoThrough()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 2);
        Assert.True(pilot.DObject.Set(100, 0)); // the program itself, no task: allowed (rule (b) watches it)
        DObject second = pilot.Writers.OfType<DObject>().Last();
        IEnumerable<bool> Both()
        {
            second.Set(50, 0);
            yield return true;
        }

        Assert.Equal(0, DriveTask.WaitDriveTask(pilot.Bind(Both()), Options(pilot)));
        Assert.Equal((50.0, 0.0), second.Read());
    }

    // ---- 6. WaitIdle() from inside a queue action deadlocks the queue.

    [Fact]
    public void WaitIdleFromInsideAnAction_OrFromItsDriveTask_IsRefused_TheQueueGoesOn()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                using var queue = new SimpleAgvInterface(pilot);
                queue.Queue("waits for itself", () => queue.WaitIdle());
                queue.Queue("waits from its movement", () =>
                {
                    IEnumerable<bool> Movement()
                    {
                        queue.WaitIdle();
                        yield return true;
                    }

                    DriveTask.WaitDriveTask(pilot.Bind(Movement()), Options(pilot));
                });
                queue.Queue("runs", () => DriveTask.WaitDriveTask(pilot.Bind(Drive(pilot, 100, ticks: 2)), Options(pilot)));

                queue.WaitIdle();

                QueueRowInfo[] rows = [.. queue.queueInfo];
                var first = Assert.IsType<InvalidOperationException>(rows[0].exception);
                Assert.Contains("WaitIdle", first.Message, StringComparison.Ordinal);
                Assert.Contains("wait for itself", first.Message, StringComparison.Ordinal);
                var second = Assert.IsType<InvalidOperationException>(rows[1].exception);
                Assert.Contains("WaitIdle", second.Message, StringComparison.Ordinal);
                Assert.Equal(QueueItemState.Done, rows[2].State);
                Assert.Equal(QueueState.Idle, queue.State);
            },
            Limit,
            () => "WaitIdle inside");
    }

    // ---- 7. The queue goes on after a safety stop.

    public enum SafetyStopKind
    {
        DriveStop,
        Watchdog,
        WatchdogSwallowed,
    }

    [Theory]
    [InlineData(SafetyStopKind.DriveStop)]
    [InlineData(SafetyStopKind.Watchdog)]
    [InlineData(SafetyStopKind.WatchdogSwallowed)]
    public void SafetyStop_FailsTheRow_HaltsTheQueue_UntilResume(SafetyStopKind kind)
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                using var queue = new SimpleAgvInterface(pilot);
                int secondRan = 0;
                void Stalls()
                {
                    IEnumerable<bool> Movement() => Drive(pilot, 300, onTick: i =>
                    {
                        if (i == 3 && kind == SafetyStopKind.DriveStop)
                        {
                            pilot.DriveStop();
                        }
                        else if (i == 3)
                        {
                            vt.Clock.Sleep(TimeSpan.FromSeconds(1));
                        }
                    });

                    try
                    {
                        DriveTask.WaitDriveTask(pilot.Bind(Movement()), Options(pilot));
                    }
                    catch (DriveStoppedException) when (kind == SafetyStopKind.WatchdogSwallowed)
                    {
                        // an action that "handles" the stop and carries on: the row must fail all the same
                    }
                }

                queue.Queue("stopped", Stalls, () => secondRan += 100);
                queue.Queue("after", () => secondRan++);

                queue.WaitIdle(); // returns at the halt: nothing will start by itself

                QueueRowInfo stopped = queue.queueInfo[0];
                StopReason expected = kind == SafetyStopKind.DriveStop ? StopReason.DriveStop : StopReason.Watchdog;
                Assert.Equal(QueueState.Halted, queue.State);
                Assert.Same(stopped, queue.HaltedBy);
                Assert.Equal(QueueItemState.Failed, stopped.State);
                Assert.Equal(expected, stopped.SafetyStop);
                Assert.True(stopped.SafetyStopTimestamp > 0);
                Assert.Equal(expected, Assert.IsType<DriveStoppedException>(stopped.exception).Reason);
                Assert.Equal(QueueItemState.Waiting, queue.queueInfo[1].State);
                vt.Clock.Sleep(TimeSpan.FromSeconds(2));
                Assert.Equal(0, secondRan); // still halted: neither the rest of the row nor the next row ran
                Assert.True(pilot.AllDrivesZero());

                queue.Resume();
                queue.WaitIdle();
                Assert.Equal(1, secondRan);
                Assert.Equal(QueueItemState.Done, queue.queueInfo[1].State);
                Assert.Equal(QueueState.Idle, queue.State);
                Assert.Null(queue.HaltedBy);
            },
            Limit,
            () => $"halt {kind}");
    }

    [Fact]
    public void OrdinaryExceptionAndQueueStop_DoNotHalt()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                using var queue = new SimpleAgvInterface(pilot);
                queue.Queue("throws", () => throw new InvalidOperationException("ordinary"));
                queue.Queue("runs", () => DriveTask.WaitDriveTask(pilot.Bind(Drive(pilot, 100, ticks: 2)), Options(pilot)));
                queue.WaitIdle();
                Assert.Equal(QueueItemState.Done, queue.queueInfo[1].State);
                Assert.Equal(QueueState.Idle, queue.State);

                queue.Queue("stopped by the queue", () => DriveTask.WaitDriveTask(pilot.Bind(Drive(pilot, 100, onTick: i =>
                {
                    if (i == 2)
                    {
                        queue.Stop("operator");
                    }
                })), Options(pilot)));
                queue.WaitIdle();
                Assert.Null(queue.queueInfo[2].SafetyStop);
                Assert.NotEqual(QueueState.Halted, queue.State);
                queue.Queue("after a queue stop", () => DriveTask.WaitDriveTask(pilot.Bind(Drive(pilot, 100, ticks: 2)), Options(pilot)));
                queue.WaitIdle();
                Assert.Equal(QueueItemState.Done, queue.queueInfo[3].State);
            },
            Limit,
            () => "no halt");
    }

    // ---- 8. A failure to zero a drive turns a stop into Faulted: see FaultInjectionTests and PilotStopTests;
    // here the DriveStop and watchdog paths, one each.

    [Theory]
    [InlineData(StopReason.DriveStop)]
    [InlineData(StopReason.Watchdog)]
    public void ZeroingFailure_KeepsTheStopsReason(StopReason reason)
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                pilot.RegisterWriter(new CustomWriter(vt.Clock, "brokenlift", failOnZero: true));
                var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 300, onTick: i =>
                {
                    if (i == 3 && reason == StopReason.DriveStop)
                    {
                        Assert.Throws<AggregateException>(pilot.DriveStop);
                    }
                    else if (i == 3)
                    {
                        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
                    }
                })), Options(pilot));

                var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());
                Assert.Equal(reason, ex.Reason);
                Assert.Equal(reason, task.StopReason);
                Assert.Contains("brokenlift", ex.ZeroingFailure!.InnerExceptions.Single().Message, StringComparison.Ordinal);
                Assert.IsType<IOException>(ex.ZeroingFailure.InnerExceptions.Single().InnerException);
                Assert.Equal((0.0, 0.0), pilot.DObject.Read());
            },
            Limit,
            () => $"zeroing failure {reason}");
    }

    private static long GuardedLoggerFailures() => GuardedLogger.Failures;

    /// <summary>A pilot that logs to the given logger.</summary>
    private sealed class LoggingTestPilot(DriveClock clock, ILogger logger) : PilotBase("logging-pilot", clock, logger)
    {
        private readonly TestPilot _readings = new(clock, drives: 0, name: "readings");

        public LoggingTestPilot Init()
        {
            AddDrive("drive0");
            return this;
        }

        public override Pose ReadPose() => _readings.ReadPose();

        public override ObstacleReading ReadObstacle() => _readings.ReadObstacle();

        public bool AllDrivesZero() => Writers.All(w => w.IsZero);

        protected override void Dispose(bool disposing)
        {
            base.Dispose(disposing);
            _readings.Dispose();
        }
    }

    /// <summary>A log sink that throws on every call (Microsoft.Extensions.Logging rethrows a provider's exception).</summary>
    private sealed class ThrowingLogger : ILogger
    {
        private int _calls;

        public int Calls => Volatile.Read(ref _calls);

        public IDisposable? BeginScope<TState>(TState state)
            where TState : notnull => throw new IOException("log sink down");

        public bool IsEnabled(LogLevel logLevel) => true;

        public void Log<TState>(LogLevel logLevel, EventId eventId, TState state, Exception? exception, Func<TState, Exception?, string> formatter)
        {
            Interlocked.Increment(ref _calls);
            throw new IOException("log sink down");
        }
    }

    /// <summary>Records, at each warning or error, whether every drive was already zero.</summary>
    private sealed class ProbeLogger(Func<bool> drivesZero) : ILogger
    {
        private int _errorCalls;
        private int _moving;

        public bool Armed { get; set; }

        public int ErrorCalls => Volatile.Read(ref _errorCalls);

        public int CallsWithDrivesMoving => Volatile.Read(ref _moving);

        public IDisposable? BeginScope<TState>(TState state)
            where TState : notnull => null;

        public bool IsEnabled(LogLevel logLevel) => true;

        public void Log<TState>(LogLevel logLevel, EventId eventId, TState state, Exception? exception, Func<TState, Exception?, string> formatter)
        {
            if (!Armed || logLevel < LogLevel.Warning)
            {
                return;
            }

            Interlocked.Increment(ref _errorCalls);
            if (!drivesZero())
            {
                Interlocked.Increment(ref _moving);
            }
        }
    }

    /// <summary>A writer whose Zero() blocks until the gate opens (a drive link that hangs).</summary>
    private sealed class HangingWriter(string name, ManualResetEventSlim gate) : IDriveWriter
    {
        private int _zeroCalls;
        private volatile bool _returned;

        public string Name => name;

        public bool IsZero => true;

        public long LastWriteTimestamp => 0;

        public int ZeroCalls => Volatile.Read(ref _zeroCalls);

        public bool Returned => _returned;

        public void Zero()
        {
            Interlocked.Increment(ref _zeroCalls);
            gate.Wait();
            _returned = true;
        }
    }
}
