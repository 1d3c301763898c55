namespace ClumsyCore.Tests.Pilot;

/// <summary>Every stop path leaves every writer at zero; a normal end leaves what the movement set.</summary>
public sealed class PilotStopTests
{
    private static IEnumerable<bool> Drive(PilotBase pilot, double speed, int ticks = int.MaxValue, int throwAt = -1)
    {
        for (int i = 0; i < ticks; i++)
        {
            if (i == throwAt)
            {
                throw new InvalidDataException("movement failed");
            }

            foreach (DObject d in pilot.Writers.OfType<DObject>())
            {
                d.Set(speed, 0.2);
            }

            yield return true;
        }
    }

    private static DriveTaskOptions Options(TestPilot pilot) => new() { Clock = pilot.Clock, Interval = TimeSpan.FromMilliseconds(20) };

    [Fact]
    public void NormalEnd_LeavesWhatTheMovementSet()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 3);

        int r = DriveTask.WaitDriveTask(Bound(pilot, Drive(pilot, 300, ticks: 5)), Options(pilot));

        Assert.Equal(0, r);
        Assert.All(pilot.Writers.OfType<DObject>(), d => Assert.Equal((300.0, 0.2), d.Read()));
        Assert.Null(pilot.CurrentTask);
    }

    [Fact]
    public void ConditionFires_AllWritersZeroBeforeWaitReturns()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 3);
        var lift = new CustomWriter(vt.Clock, "lift");
        pilot.RegisterWriter(lift);
        IEnumerable<bool> LiftToo()
        {
            foreach (bool b in Drive(pilot, 400))
            {
                lift.Write(50);
                yield return b;
            }
        }

        var task = DriveTask.WaitDriveTaskBegin(Bound(pilot, LiftToo()), Options(pilot));
        task.DoUntil(FiresAt(3));

        Assert.Equal(1, task.Wait());
        Assert.True(pilot.AllDrivesZero());
        Assert.Equal(0, lift.Value);
    }

    [Fact]
    public void MovementThrows_AllWritersZero()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 2);

        Assert.Throws<InvalidDataException>(() => DriveTask.WaitDriveTask(Bound(pilot, Drive(pilot, 500, throwAt: 4)), Options(pilot)));

        Assert.True(pilot.AllDrivesZero());
    }

    [Fact]
    public void ConditionThrows_AllWritersZero()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 2);
        var task = DriveTask.WaitDriveTaskBegin(Bound(pilot, Drive(pilot, 500)), Options(pilot));
        task.DoUntil(ThrowsAt(2));

        Assert.Throws<InvalidOperationException>(() => task.Wait());
        Assert.True(pilot.AllDrivesZero());
    }

    [Fact]
    public void StopToken_AllWritersZero()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 2);
        var task = DriveTask.WaitDriveTaskBegin(Bound(pilot, Drive(pilot, 500)), Options(pilot));
        vt.Clock.StartThread("stopper", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(90));
            task.stopToken = true;
        });

        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());
        Assert.Equal(StopReason.StopRequested, ex.Reason);
        Assert.True(pilot.AllDrivesZero());
    }

    [Fact]
    public void DriveStop_ZeroesEveryWriterAndStopsTheTask()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 3);
        var lift = new CustomWriter(vt.Clock, "lift");
        pilot.RegisterWriter(lift);
        lift.Write(12);
        var task = DriveTask.WaitDriveTaskBegin(Bound(pilot, Drive(pilot, 500)), Options(pilot));
        vt.Clock.StartThread("stopper", () =>
        {
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(50));
            pilot.DriveStop();
        });

        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(StopReason.DriveStop, ex.Reason);
        Assert.Contains("DriveStop", ex.Message, StringComparison.Ordinal);
        Assert.True(pilot.AllDrivesZero());
        Assert.Equal(0, lift.Value);
        Assert.Null(pilot.CurrentTask);
    }

    [Fact]
    public void DriveStop_WithNoTask_ZeroesEveryWriterEveryTime()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 2);
        var lift = new CustomWriter(vt.Clock, "lift");
        pilot.RegisterWriter(lift);

        for (int i = 0; i < 3; i++)
        {
            pilot.DObject.Set(100 + i, 0.1);
            lift.Write(1);
            pilot.DriveStop();
            Assert.True(pilot.AllDrivesZero());
        }

        Assert.Equal(3, lift.ZeroCalls);
        pilot.DObject.vCmd = 42; // with no task, writes are accepted again after a stop
        Assert.Equal(42, pilot.DObject.vCmd);
    }

    [Fact]
    public void WriterFailsToZero_OthersStillZeroedAndFailureReported()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 2);
        var broken = new CustomWriter(vt.Clock, "brokenlift", failOnZero: true);
        pilot.RegisterWriter(broken);
        var task = DriveTask.WaitDriveTaskBegin(Bound(pilot, Drive(pilot, 500)), Options(pilot));
        task.DoUntil(FiresAt(2));

        // The condition's stop keeps its reason and carries the zeroing failure (issue 14, defect 8).
        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(StopReason.ConditionFired, ex.Reason);
        Assert.Equal(StopReason.ConditionFired, task.StopReason);
        Assert.NotNull(ex.ZeroingFailure);
        Assert.Contains("brokenlift", ex.ZeroingFailure!.InnerExceptions[0].Message, StringComparison.Ordinal);
        Assert.Contains("ZEROING FAILED", ex.Message, StringComparison.Ordinal);
        Assert.All(pilot.Writers.OfType<DObject>(), d => Assert.Equal((0.0, 0.0), d.Read()));
        Assert.Equal(1, task.stopped_reason);

        var direct = Assert.Throws<AggregateException>(pilot.DriveStop);
        Assert.Contains("brokenlift", direct.Message + direct.InnerExceptions[0].Message, StringComparison.Ordinal);
    }

    [Fact]
    public void SecondTaskOnSamePilot_FailsAtOnceNamingTheRunningTask()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        var first = DriveTask.WaitDriveTaskBegin(Bound(pilot, Drive(pilot, 100)), new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "first" });
        var second = new Counted(Drive(pilot, 200));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(10)); // let the first task tick once

        var ex = Assert.Throws<InvalidOperationException>(() => DriveTask.WaitDriveTaskBegin(Bound(pilot, second), Options(pilot)));

        Assert.Contains("'first'", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, second.MoveNexts);
        Assert.Equal(1, second.Disposed);
        Assert.Equal(100, pilot.DObject.vCmd); // the running task is untouched
        first.Stop();
        Assert.Throws<DriveStoppedException>(() => first.Wait());
        Assert.Equal(0, DriveTask.WaitDriveTask(Bound(pilot, Drive(pilot, 10, ticks: 2)), Options(pilot)));
    }

    [Fact]
    public void TwoPilots_RunOneTaskEachSideBySide()
    {
        using var vt = new VirtualTime();
        using var a = new TestPilot(vt.Clock, name: "agv-a");
        using var b = new TestPilot(vt.Clock, name: "agv-b");
        var ta = DriveTask.WaitDriveTaskBegin(Bound(a, Drive(a, 100, ticks: 10)), Options(a));
        var tb = DriveTask.WaitDriveTaskBegin(Bound(b, Drive(b, 200, ticks: 10)), Options(b));

        Assert.Equal(0, ta.Wait());
        Assert.Equal(0, tb.Wait());
        Assert.Equal(100, a.DObject.vCmd);
        Assert.Equal(200, b.DObject.vCmd);
    }

    [Fact]
    public void WriteNaN_IsRefusedAndChangesNothing()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        pilot.DObject.Set(10, 0.1);

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => pilot.DObject.vCmd = double.NaN);
        Assert.Contains("speed", ex.Message, StringComparison.Ordinal);
        Assert.Throws<ArgumentOutOfRangeException>(() => pilot.DObject.Set(1, double.PositiveInfinity));
        Assert.Equal((10.0, 0.1), pilot.DObject.Read());
        pilot.DriveStop();
    }

    [Fact]
    public void Dispose_StopsVehicleAndWatchdogThread()
    {
        using var vt = new VirtualTime();
        var pilot = new TestPilot(vt.Clock);
        Thread? watchdog = null;
        pilot.DObject.vCmd = 100;
        foreach (var t in new[] { pilot })
        {
            object dog = typeof(PilotBase).GetField("_watchdog", System.Reflection.BindingFlags.NonPublic | System.Reflection.BindingFlags.Instance)!.GetValue(t)!;
            watchdog = typeof(PilotWatchdog).GetField("_thread", System.Reflection.BindingFlags.NonPublic | System.Reflection.BindingFlags.Instance)!.GetValue(dog) as Thread;
        }

        pilot.Dispose();

        Assert.NotNull(watchdog);
        Assert.False(watchdog!.IsAlive);
        Assert.True(pilot.AllDrivesZero());
        Assert.Throws<ObjectDisposedException>(() => DriveTask.WaitDriveTaskBegin(Bound(pilot, Drive(pilot, 1)), Options(pilot)));
    }

    internal static IEnumerable<bool> Bound(PilotBase pilot, IEnumerable<bool> seq) => new BoundMovement(pilot, seq).Get();

    private static IEnumerable<bool> FiresAt(int poll)
    {
        for (int i = 0; ; i++)
        {
            yield return i >= poll;
        }
    }

    private static IEnumerable<bool> ThrowsAt(int poll)
    {
        for (int i = 0; ; i++)
        {
            if (i == poll)
            {
                throw new InvalidOperationException("condition failed");
            }

            yield return false;
        }
    }

    /// <summary>Binds a raw iterator to a pilot the way built-in movements do.</summary>
    private sealed class BoundMovement(PilotBase pilot, IEnumerable<bool> seq) : MovementDefinition
    {
        public IEnumerable<bool> Get() => Bind(pilot, seq);
    }
}
