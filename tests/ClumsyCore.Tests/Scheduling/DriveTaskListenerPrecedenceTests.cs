using ClumsyCore.Tests.Pilot;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// Which pilot a DriveTask reports to: the options' listener, else the pilot the movement is bound
/// to, else the process's default pilot. A bound movement reporting to the default pilot would have
/// its own pilot's drives refused (and a stop of the task would not reach them).
/// </summary>
[Collection(DefaultPilotGroup.Name)]
public sealed class DriveTaskListenerPrecedenceTests
{
    private static IEnumerable<bool> Jog(PilotBase pilot, double speed)
    {
        pilot.DObject.Set(speed, 0);
        yield return true;
    }

    [Fact]
    public void ABoundMovement_ReportsToItsOwnPilot_NotToTheDefaultPilot()
    {
        using var vt = new VirtualTime();
        using var fallback = new TestPilot(vt.Clock, name: "default");
        using var own = new TestPilot(vt.Clock, name: "own");
        try
        {
            PilotBase.Default = fallback;
            DriveTask task = DriveTask.WaitDriveTaskBegin(own.Bind(Jog(own, 150)), vt.Options(name: "bound"));
            Assert.Equal(0, task.Wait());
            Assert.Same(own, task.Listener);
            Assert.Equal((150.0, 0.0), own.DObject.Read()); // its write was accepted: the task drives that pilot
            Assert.Equal((0.0, 0.0), fallback.DObject.Read());
        }
        finally
        {
            PilotBase.Default = null;
        }
    }

    [Fact]
    public void TheOptionsListener_ComesBeforeTheMovementsPilot_AndTheDefaultPilot()
    {
        using var vt = new VirtualTime();
        using var fallback = new TestPilot(vt.Clock, name: "default");
        using var own = new TestPilot(vt.Clock, name: "own");
        using var chosen = new TestPilot(vt.Clock, name: "chosen");
        try
        {
            PilotBase.Default = fallback;
            var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "chosen", Listener = chosen };
            DriveTask task = DriveTask.WaitDriveTaskBegin(own.Bind(Jog(chosen, 90)), options);
            Assert.Equal(0, task.Wait());
            Assert.Same(chosen, task.Listener);
            Assert.Equal((90.0, 0.0), chosen.DObject.Read());

            // An unbound iterator with no listener in its options runs on the default pilot.
            DriveTask unbound = DriveTask.WaitDriveTaskBegin(Jog(fallback, 40), vt.Options(name: "unbound"));
            Assert.Equal(0, unbound.Wait());
            Assert.Same(fallback, unbound.Listener);
            Assert.Equal((40.0, 0.0), fallback.DObject.Read());
        }
        finally
        {
            PilotBase.Default = null;
        }
    }
}
