namespace ClumsyCore.Tests.Pilot;

/// <summary>
/// What a pilot does when a vehicle overrides nothing, who may write its drives, and
/// <see cref="PilotBase.SecurityCheck"/> called by hand: the documented defaults (wheelbase, steering
/// angle, no odometry), a null clock refused by name, a write from a DriveTask of another pilot or of
/// none refused with a message naming both, and a check by hand that stops and says so.
/// </summary>
public sealed class PilotDefaultsTests
{
    private static DriveTaskOptions Options(PilotBase pilot) => new() { Clock = pilot.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "run" };

    [Fact]
    public void APilotThatOverridesNothing_HasTheDocumentedDefaults()
    {
        using var vt = new VirtualTime();
        using var pilot = new PlainPilot(vt.Clock);
        DObject drive = pilot.AddDrive();
        drive.Set(0, 0.25);

        Assert.Equal(1000, pilot.Wheelbase);
        Assert.Equal(0.25, pilot.ReadSteeringAngle()); // no encoder: the commanded angle
        Assert.False(pilot.TryReadOdometry(out Pose odometry));
        Assert.Equal(default, odometry);
        Assert.Equal("clock", Assert.Throws<ArgumentNullException>(() => new PlainPilot(null!)).ParamName);
    }

    [Fact]
    public void AWriteFromAnotherPilotsTask_IsRefused_NamingBothPilots()
    {
        using var vt = new VirtualTime();
        using var a = new TestPilot(vt.Clock, name: "a");
        using var b = new TestPilot(vt.Clock, name: "b");
        IEnumerable<bool> WritesA()
        {
            a.DObject.Set(300, 0);
            yield return true;
        }

        var ex = Assert.Throws<InvalidOperationException>(() => DriveTask.WaitDriveTask(b.Bind(WritesA()), Options(b)));

        Assert.Equal(
            "DriveTask 'run' drives pilot 'b' but wrote drive 'drive0' of pilot 'a': stopping that task would not stop this drive, so the write is refused. Run the movement on pilot 'a' (MovementDefinition.Pilot, PilotBase.Bind).",
            ex.Message);
        Assert.Equal((0.0, 0.0), a.DObject.Read());
    }

    [Fact]
    public void AWriteFromATaskOfNoPilot_IsRefused_SayingSo()
    {
        using var vt = new VirtualTime();
        using var a = new TestPilot(vt.Clock, name: "a");
        IEnumerable<bool> WritesA()
        {
            a.DObject.Set(300, 0);
            yield return true;
        }

        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "loose" };
        var ex = Assert.Throws<InvalidOperationException>(() => DriveTask.WaitDriveTask(WritesA(), options));

        Assert.StartsWith("DriveTask 'loose' drives no pilot but wrote drive 'drive0' of pilot 'a':", ex.Message, StringComparison.Ordinal);
        Assert.Equal((0.0, 0.0), a.DObject.Read());
    }

    [Fact]
    public void SecurityCheckByHand_StopsWhatARuleHolds_AndSaysItDid()
    {
        using var vt = new VirtualTime();
        var log = new ListLogger();
        var pilot = new TestPilot(vt.Clock, logger: log) { Timeout = TimeSpan.FromMilliseconds(100) };
        var lift = new CustomWriter(vt.Clock, "lift");
        pilot.RegisterWriter(lift);
        pilot.Dispose(); // the watchdog's thread is gone: only a check by hand can find the lift

        lift.Write(7); // its own driver wrote it, behind the pilot's back
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));

        Assert.True(pilot.SecurityCheck());
        Assert.Equal(0, lift.Value);
        Assert.Equal(1, pilot.WatchdogStops);
        Assert.False(pilot.SecurityCheck()); // nothing left to stop
        lock (log.Entries)
        {
            Assert.Contains(log.Entries, e => e.Message == "Pilot 'test-pilot': SecurityCheck watchdog stopped the vehicle: drive 'lift' has held a non-zero command for 100 ms with no DriveTask running, DriveTaskTimeout is 100 ms.");
        }
    }

    [Fact]
    public void ARunningTask_KeepsTheTimeoutItStartedWith_WhenTheTimeoutIsShortened()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock) { Timeout = TimeSpan.FromMilliseconds(300) };
        IEnumerable<bool> StallsOnce()
        {
            for (int i = 0; i < 10; i++)
            {
                pilot.DObject.Set(300, 0);
                if (i == 5)
                {
                    vt.Clock.Sleep(TimeSpan.FromMilliseconds(200)); // longer than the new timeout, shorter than its own
                }

                yield return true;
            }
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Bind(StallsOnce()), Options(pilot));
        pilot.Timeout = TimeSpan.FromMilliseconds(100);
        Assert.Equal(TimeSpan.FromMilliseconds(300), pilot.WatchedTimeout);

        Assert.Equal(0, task.Wait()); // not stopped by the watchdog
        Assert.Equal(0, pilot.WatchdogStops);
        Assert.Equal(TimeSpan.FromMilliseconds(100), pilot.WatchedTimeout); // no task: the pilot's own
        pilot.DObject.Set(0, 0);
    }

    /// <summary>A pilot overriding only what it must.</summary>
    private sealed class PlainPilot(DriveClock clock) : PilotBase("plain", clock)
    {
        public override Pose ReadPose() => new(0, 0, 0, Clock.Timestamp);

        public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, true);
    }
}

/// <summary>Runs alone: <see cref="PilotBase.Default"/> is process-wide, and other tests rely on it being null.</summary>
[CollectionDefinition(Name, DisableParallelization = true)]
public sealed class DefaultPilotGroup
{
    /// <summary>The collection's name.</summary>
    public const string Name = "DefaultPilot";
}

/// <summary>The process's default pilot: what unbound iterators run on, until it is disposed.</summary>
[Collection(DefaultPilotGroup.Name)]
public sealed class DefaultPilotTests
{
    [Fact]
    public void AnUnboundIterator_DrivesTheDefaultPilot_UntilItIsDisposed()
    {
        using var vt = new VirtualTime();
        var pilot = new TestPilot(vt.Clock, name: "default");
        IEnumerable<bool> Jog()
        {
            pilot.DObject.Set(120, 0);
            yield return true;
        }

        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "jog" };
        try
        {
            PilotBase.Default = pilot;
            Assert.Same(pilot, PilotBase.Default);

            Assert.Equal(0, DriveTask.WaitDriveTask(Jog(), options)); // no Bind: it runs on the default pilot
            Assert.Equal((120.0, 0.0), pilot.DObject.Read());

            pilot.Dispose();
            Assert.Null(PilotBase.Default);
            var ex = Assert.Throws<InvalidOperationException>(() => DriveTask.WaitDriveTask(Jog(), options));
            Assert.StartsWith("DriveTask 'jog' drives no pilot", ex.Message, StringComparison.Ordinal);
        }
        finally
        {
            PilotBase.Default = null;
            pilot.Dispose();
        }
    }
}
