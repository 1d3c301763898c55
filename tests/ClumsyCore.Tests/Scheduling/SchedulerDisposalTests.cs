using ClumsyCore.Tests.Reliability;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// What <see cref="DriveTaskScheduler.Dispose"/> promises, in virtual time: every task still running
/// on it is stopped and has ended (its iterators disposed) when Dispose returns, and the workers are gone.
/// </summary>
public sealed class SchedulerDisposalTests
{
    private static DriveTaskOptions Shared(VirtualTime vt, DriveTaskScheduler s) =>
        new() { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Scheduler = s };

    /// <summary>A movement whose finally block takes 50 ms of virtual time (a brake that is released slowly).</summary>
    private static IEnumerable<bool> SlowToWindUp(VirtualClock clock, Action disposed)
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
            clock.Sleep(TimeSpan.FromMilliseconds(50));
            disposed();
        }
    }

    /// <summary>
    /// Dispose waits for its tasks to end: when it returns, a movement whose finally block takes
    /// virtual time has run it to the end, the task is Ended and the scheduler has no task left.
    /// (Virtual time cannot pass while the test thread runs, so a Dispose that returned without
    /// waiting would find the finally blocks still asleep at 100 ms.)
    /// </summary>
    [Fact]
    public void Dispose_ReturnsOnlyOnceEveryTaskHasEnded_ItsIteratorsDisposed()
    {
        using var vt = new VirtualTime();
        var s = DriveTaskScheduler.Create(vt.Clock, workers: 2, name: "fleet");
        int disposed = 0;
        DriveTask t1 = DriveTask.WaitDriveTaskBegin(SlowToWindUp(vt.Clock, () => Interlocked.Increment(ref disposed)), Shared(vt, s));
        DriveTask t2 = DriveTask.WaitDriveTaskBegin(SlowToWindUp(vt.Clock, () => Interlocked.Increment(ref disposed)), Shared(vt, s));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));
        Assert.Equal(2, s.TaskCount);

        s.Dispose();

        Assert.Equal(2, Volatile.Read(ref disposed));
        Assert.Equal(DriveTaskState.Ended, t1.State);
        Assert.Equal(DriveTaskState.Ended, t2.State);
        Assert.Equal(0, s.TaskCount);
        Assert.Equal(VirtualTime.Ms(150), vt.Clock.Timestamp); // both finally blocks, side by side on the two workers
        Assert.Equal(StopReason.StopRequested, t1.StopReason);
        Assert.Equal("the scheduler 'fleet' was disposed", t1.StopDetail);
        Assert.Throws<DriveStoppedException>(() => t1.Wait());
        Assert.Throws<DriveStoppedException>(() => t2.Wait());
        s.Dispose(); // a second time: nothing left to do
    }

    /// <summary>
    /// A task's conditions run on its movement's worker, also with several workers: one worker knows
    /// the task, and it is forgotten when the task ends, so the scheduler can be disposed.
    /// </summary>
    [Fact]
    public void ATasksConditions_RunOnItsMovementsWorker_WhichForgetsTheTaskAtItsEnd()
    {
        using var vt = new VirtualTime();
        var s = DriveTaskScheduler.Create(vt.Clock, workers: 2);
        Thread? movementThread = null;
        Thread? conditionThread = null;
        IEnumerable<bool> Movement()
        {
            movementThread = Thread.CurrentThread;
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

        DriveTask task = DriveTask.WaitDriveTaskBegin(Movement(), Shared(vt, s));
        int id = task.DoUntil(Condition());
        Assert.Equal(1, s.TaskCount);

        Assert.Equal(id, task.Wait());

        Assert.NotNull(movementThread);
        Assert.Same(movementThread, conditionThread);
        Assert.Equal(0, s.TaskCount);
        s.Dispose(); // not in a using: with the task left on a worker this would wait forever after a failed assertion
    }

    /// <summary>The workers' threads are named after the scheduler, one number each, and tasks are spread over them.</summary>
    [Fact]
    public void TheWorkersThreads_AreNamedAfterTheScheduler_AndTasksAreSpreadOverThem()
    {
        using var vt = new VirtualTime();
        var s = DriveTaskScheduler.Create(vt.Clock, workers: 2, name: "fleet");
        var names = new List<string?>();
        IEnumerable<bool> Named()
        {
            lock (names)
            {
                names.Add(Thread.CurrentThread.Name);
            }

            yield return true;
        }

        DriveTask a = DriveTask.WaitDriveTaskBegin(Named(), Shared(vt, s));
        DriveTask b = DriveTask.WaitDriveTaskBegin(Named(), Shared(vt, s));
        Assert.Equal(0, a.Wait());
        Assert.Equal(0, b.Wait());
        s.Dispose();

        Assert.Equal(["fleet.worker0", "fleet.worker1"], names.Order());
    }

    /// <summary>
    /// A task that was given a worker just before the scheduler was disposed, and handed to it only
    /// after Dispose had stopped the tasks it found (here: its start waits in the vehicle's OnStarting
    /// until the first task's stop lets it go on), is stopped too: Dispose returns, with that task
    /// ended and stopped for the scheduler's disposal, instead of waiting forever for a worker that
    /// still runs it.
    /// </summary>
    [Fact]
    public void ATaskHandedOverWhileDisposeStopsTheOthers_IsStoppedToo_AndDisposeReturns() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            var s = DriveTaskScheduler.Create(vt.Clock, name: "closing");
            ClockSignal go = vt.Clock.CreateSignal();
            ClockSignal handedOver = vt.Clock.CreateSignal();
            ClockSignal lateDone = vt.Clock.CreateSignal();
            var first = new HookListener(vt.Clock)
            {
                WhenStopping = () =>
                {
                    go.Set(); // the late start goes on now, after Dispose took its list of tasks
                    vt.Clock.Wait(handedOver);
                },
            };
            var second = new HookListener(vt.Clock) { WhenStarting = () => vt.Clock.Wait(go) };
            DriveTask early = DriveTask.WaitDriveTaskBegin(Forever(), Shared(vt, s, first));
            DriveTask? late = null;
            DriveStoppedException? lateStop = null;
            vt.Clock.StartThread("late-starter", () =>
            {
                late = DriveTask.WaitDriveTaskBegin(Forever(), Shared(vt, s, second)); // waits in OnStarting, its worker assigned
                handedOver.Set();
                try
                {
                    late.Wait();
                }
                catch (DriveStoppedException ex)
                {
                    lateStop = ex;
                }
                finally
                {
                    lateDone.Set();
                }
            });
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(30));

            s.Dispose();
            vt.Clock.Wait(lateDone);

            Assert.Throws<DriveStoppedException>(() => early.Wait());
            Assert.NotNull(late);
            Assert.Equal(DriveTaskState.Ended, late.State);
            Assert.NotNull(lateStop);
            Assert.Equal(StopReason.StopRequested, lateStop.Reason);
            Assert.Equal("the scheduler 'closing' was disposed", lateStop.Detail);
            Assert.Equal(0, s.TaskCount);
        },
        TimeSpan.FromSeconds(30),
        () => "a task handed over while the scheduler is disposed");

    private static IEnumerable<bool> Forever()
    {
        while (true)
        {
            yield return true;
        }
    }

    private static DriveTaskOptions Shared(VirtualTime vt, DriveTaskScheduler s, HookListener listener) =>
        new() { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Scheduler = s, Listener = listener };

    /// <summary>A vehicle that runs an action as a task starts, and as a task stops (the first time only).</summary>
    private sealed class HookListener(DriveClock clock) : IDriveTaskListener
    {
        private int _stops;

        public DriveClock Clock => clock;

        public Action? WhenStarting { get; init; }

        public Action? WhenStopping { get; init; }

        public void OnStarting(DriveTask task) => WhenStarting?.Invoke();

        public void OnCycle(DriveTask task)
        {
        }

        public void OnStopping(DriveTask task, StopReason reason)
        {
            if (Interlocked.Increment(ref _stops) == 1)
            {
                WhenStopping?.Invoke();
            }
        }

        public void OnEnded(DriveTask task)
        {
        }
    }
}
