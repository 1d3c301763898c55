namespace ClumsyCore.Tests.Pilot;

/// <summary>The watchdog is its own thread, started when the pilot first has something to watch, not from the base constructor.</summary>
public sealed class WatchdogStartTests
{
    [Fact]
    public void A_pilot_without_writers_has_no_watchdog_thread_until_its_first_drive()
    {
        var clock = DriveClock.CreateVirtual();
        using var me = clock.Participate("test");
        using var pilot = new TestPilot(clock, drives: 0);
        Assert.Equal(1, clock.ParticipantCount); // only this thread: the constructor started nothing

        pilot.AddDrive("d");
        Assert.Equal(2, clock.ParticipantCount); // the watchdog now takes part in the clock

        pilot.AddDrive("e");
        Assert.Equal(2, clock.ParticipantCount); // started once

        pilot.Dispose();
        Assert.Equal(1, clock.ParticipantCount); // and ended with the pilot
    }

    [Fact]
    public void The_watchdog_started_by_the_first_drive_stops_a_command_held_with_no_task()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 0);
        DObject d = pilot.AddDrive("d");

        d.Set(300, 0.1);
        vt.Clock.Sleep(pilot.WatchedTimeout + TimeSpan.FromMilliseconds(1));

        Assert.Equal((0.0, 0.0), d.Read());
        Assert.Equal(1, pilot.WatchdogStops);
    }

    [Fact]
    public void A_task_started_on_a_pilot_with_no_writers_is_watched_too()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 0);
        IEnumerable<bool> Stuck()
        {
            yield return true;
            vt.Clock.Sleep(TimeSpan.FromSeconds(5)); // blocked inside MoveNext (a dead sensor, say)
            yield return true;
        }

        var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Stuck()), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(20) });
        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.Equal(StopReason.Watchdog, ex.Reason);
        Assert.Equal(1, pilot.WatchdogStops);
    }
}
