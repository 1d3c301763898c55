using ClumsyCore.Tests.Pilot;
using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// How a DriveTask starts, in virtual time: which clock it takes when the options name none, the
/// clock it refuses, what it watches before its first cycle, what its loop says about its priority,
/// and a start that fails because its scheduler is disposed meanwhile (nothing left behind).
/// </summary>
public sealed class DriveTaskStartTests
{
    private static IEnumerable<bool> Ticks(int n)
    {
        for (int i = 0; i < n; i++)
        {
            yield return true;
        }
    }

    /// <summary>Options that name a clock other than the vehicle's are refused before the movement is touched.</summary>
    [Fact]
    public void OptionsNamingAnotherClockThanTheVehicles_AreRefused_BeforeTheMovementIsTouched()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, name: "forklift");
        var movement = new Counted(Ticks(3));
        var options = new DriveTaskOptions { Clock = DriveClock.CreateVirtual(), Interval = TimeSpan.FromMilliseconds(20), Name = "elsewhere" };

        var ex = Assert.Throws<ArgumentException>(() => DriveTask.WaitDriveTaskBegin(pilot.Bind(movement), options));

        Assert.StartsWith(
            "DriveTask 'elsewhere': the options name a clock other than the clock of the vehicle the movement drives; a task runs on its vehicle's clock.",
            ex.Message,
            StringComparison.Ordinal);
        Assert.Equal("options", ex.ParamName);
        Assert.Equal(0, movement.Enumerators);
        Assert.Null(pilot.CurrentTask);
    }

    /// <summary>Options without a clock: the task runs on its vehicle's clock, or, with no vehicle, on its scheduler's.</summary>
    [Fact]
    public void WithoutAClockInTheOptions_TheTaskRunsOnItsVehiclesClock_ElseOnItsSchedulersClock()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var probe = new Probe(vt.Clock);

        DriveTask onPilot = DriveTask.WaitDriveTaskBegin(pilot.Bind(probe.Movement(3)), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(20) });
        Assert.Same(vt.Clock, onPilot.Clock);
        Assert.Equal(0, onPilot.Wait());
        Assert.Equal(VirtualTime.Ms(60), vt.Clock.Timestamp);

        DriveTask onScheduler = DriveTask.WaitDriveTaskBegin(probe.Movement(2), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(20), Scheduler = s });
        Assert.Same(vt.Clock, onScheduler.Clock);
        Assert.Equal(0, onScheduler.Wait());
        Assert.Equal(VirtualTime.Ms(100), vt.Clock.Timestamp);
        Assert.Equal([0L, 20, 40, 60, 80], probe.TickTimes.Select(t => t / 1_000_000));
    }

    /// <summary>
    /// Before its first cycle completes, a task's last cycle is its start: a task started at 1 s whose
    /// first MoveNext takes 200 ms (within the 300 ms timeout) is not taken for a stalled one by the watchdog.
    /// </summary>
    [Fact]
    public void ATaskStartedLate_IsWatchedFromItsStart_SoASlowFirstTickWithinTheTimeoutIsNotStopped()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        pilot.Timeout = TimeSpan.FromMilliseconds(300);
        vt.Clock.Sleep(TimeSpan.FromSeconds(1));
        IEnumerable<bool> SlowFirstTick()
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(200));
            yield return true;
            yield return true;
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Bind(SlowFirstTick()), vt.Options());
        Assert.Equal(VirtualTime.Ms(1000), task.StartTimestamp);
        Assert.Equal(VirtualTime.Ms(1000), task.LastCycleTimestamp); // no cycle yet: its start
        Assert.Equal(string.Empty, task.StopDetail); // nothing stopped it yet

        Assert.Equal(0, task.Wait());
        Assert.Equal(0, pilot.WatchdogStops);
        Assert.Equal(StopReason.Completed, task.StopReason);
    }

    /// <summary>A task's own loop logs, once, what priority it asked for and got; a task on a shared worker does not (its worker's priority is the scheduler's).</summary>
    [Fact]
    public void ADedicatedLoop_LogsOnceWhatPriorityItAskedForAndGot_ASharedOneDoesNot()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var log = new ListLogger();

        Assert.Equal(0, DriveTask.WaitDriveTask(Ticks(3), vt.Options(name: "own", logger: log)));
        Assert.Equal(0, DriveTask.WaitDriveTask(Ticks(3), new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "shared", Logger = log, Scheduler = s }));

        lock (log.Entries)
        {
            Assert.Equal(
                ["DriveTask 'own' loop thread priority: asked RealTime, got Virtual."],
                log.Entries.Where(e => e.Level == LogLevel.Debug).Select(e => e.Message));
        }
    }

    /// <summary>
    /// The scheduler is disposed while a task starts on it (here from the vehicle's OnStarting, between
    /// the worker's assignment and the hand-over): the start is refused with ObjectDisposedException,
    /// and nothing is left behind — the movement disposed unrun, the vehicle told the task ended, the
    /// task Ended, the scheduler without it, and the enumerator free to run in another task.
    /// </summary>
    [Fact]
    public void ASchedulerDisposedWhileATaskStartsOnIt_RefusesTheStart_AndLeavesNothingBehind()
    {
        using var vt = new VirtualTime();
        var s = DriveTaskScheduler.Create(vt.Clock, name: "closing");
        var listener = new StartListener(vt.Clock) { WhenStarting = s.Dispose };
        var movement = new CountingEnumerator(ticks: 3);
        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Scheduler = s, Listener = listener, Name = "late" };

        var ex = Assert.Throws<ObjectDisposedException>(() => DriveTask.WaitDriveTaskBegin(movement, options));

        Assert.Equal("closing", ex.ObjectName);
        DriveTask task = Assert.Single(listener.Started);
        Assert.Equal(DriveTaskState.Ended, task.State);
        Assert.Equal(1, listener.Ended);
        Assert.Equal((0, 1), (movement.MoveNexts, movement.Disposed));
        Assert.Equal(0, s.TaskCount);

        Assert.Equal(0, DriveTask.WaitDriveTask(movement, vt.Options())); // not "already being run by 'late'"
        Assert.Equal((4, 2), (movement.MoveNexts, movement.Disposed));
    }

    /// <summary>A task started on a scheduler already disposed is refused before its vehicle hears of it, and its enumerator is disposed.</summary>
    [Fact]
    public void ATaskStartedOnADisposedScheduler_IsRefusedBeforeItsVehicleHearsOfIt()
    {
        using var vt = new VirtualTime();
        var s = DriveTaskScheduler.Create(vt.Clock, name: "gone");
        s.Dispose();
        var listener = new StartListener(vt.Clock);
        var movement = new Counted(Ticks(3));
        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Scheduler = s, Listener = listener };

        var ex = Assert.Throws<ObjectDisposedException>(() => DriveTask.WaitDriveTaskBegin(movement, options));

        Assert.Equal(typeof(DriveTaskScheduler).FullName, ex.ObjectName);
        Assert.Empty(listener.Started);
        Assert.Equal(0, listener.Ended);
        Assert.Equal((1, 0, 1), (movement.Enumerators, movement.MoveNexts, movement.Disposed));
    }

    /// <summary>A vehicle that records the tasks it is told about and runs an action as one starts.</summary>
    private sealed class StartListener(DriveClock clock) : IDriveTaskListener
    {
        private int _ended;

        public DriveClock Clock => clock;

        public Action? WhenStarting { get; init; }

        public List<DriveTask> Started { get; } = [];

        public int Ended => Volatile.Read(ref _ended);

        public void OnStarting(DriveTask task)
        {
            Started.Add(task);
            WhenStarting?.Invoke();
        }

        public void OnCycle(DriveTask task)
        {
        }

        public void OnStopping(DriveTask task, StopReason reason)
        {
        }

        public void OnEnded(DriveTask task) => Interlocked.Increment(ref _ended);
    }
}
