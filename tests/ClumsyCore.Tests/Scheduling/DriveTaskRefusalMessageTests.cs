namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// What a refused DriveTask or scheduler says, in full, and the limits that are still accepted: the
/// messages name the task and the value that was wrong, so that a misconfigured vehicle says why it
/// does not drive.
/// </summary>
public sealed class DriveTaskRefusalMessageTests
{
    [Fact]
    public void IntervalOutOfRange_SaysTheRange_NamingTheTask()
    {
        using var vt = new VirtualTime();
        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromSeconds(2), Name = "slow" };

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => DriveTask.WaitDriveTaskBegin(Ticks(3), options));

        Assert.StartsWith("DriveTask 'slow': the interval must be between 50 µs and 1 s.", ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void SchedulerOnAnotherClock_SaysWhichScheduler_NamingTheTask()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(DriveClock.CreateVirtual(), name: "elsewhere");
        var options = new DriveTaskOptions { Clock = vt.Clock, Scheduler = s, Name = "mover" };

        var ex = Assert.Throws<ArgumentException>(() => DriveTask.WaitDriveTaskBegin(Ticks(3), options));

        Assert.StartsWith("DriveTask 'mover': the scheduler 'elsewhere' runs on another clock than the task's; give it the vehicle's clock.", ex.Message, StringComparison.Ordinal);
        Assert.Equal("options", ex.ParamName);
    }

    [Fact]
    public void IntervalNotLongerThanTheTolerance_SaysBoth_NamingTheTaskAndTheScheduler()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock, name: "fleet", tolerance: TimeSpan.FromMilliseconds(10));
        var options = new DriveTaskOptions { Clock = vt.Clock, Scheduler = s, Interval = TimeSpan.FromMilliseconds(10), Name = "mover" };

        var ex = Assert.Throws<ArgumentException>(() => DriveTask.WaitDriveTaskBegin(Ticks(3), options));

        Assert.StartsWith(
            "DriveTask 'mover': its interval (10 ms) is not longer than the tolerance (10 ms) of the scheduler 'fleet', so every tick would overrun. Use a longer interval or a scheduler with a smaller tolerance.",
            ex.Message,
            StringComparison.Ordinal);
        Assert.Equal(0, s.TaskCount);
    }

    [Fact]
    public void ASpinOfHalfTheInterval_IsAccepted_JustOverIsRefused()
    {
        using var vt = new VirtualTime();
        var half = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Spin = TimeSpan.FromMilliseconds(10) };
        var over = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Spin = TimeSpan.FromMilliseconds(10.001) };

        Assert.Equal(0, DriveTask.WaitDriveTask(Ticks(3), half));
        Assert.Throws<ArgumentOutOfRangeException>(() => DriveTask.WaitDriveTaskBegin(Ticks(3), over));
    }

    [Fact]
    public void ASpinOutOfRange_SaysTheRange_NamingTheTask()
    {
        using var vt = new VirtualTime();
        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Spin = TimeSpan.FromMilliseconds(-1), Name = "spinner" };

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => DriveTask.WaitDriveTaskBegin(Ticks(3), options));

        Assert.StartsWith("DriveTask 'spinner': the spin must be between 0 and half the interval (10 ms).", ex.Message, StringComparison.Ordinal);
        Assert.Equal("options", ex.ParamName);
    }

    [Fact]
    public void AnUnnamedTask_IsCalledDriveTaskAndItsId()
    {
        using var vt = new VirtualTime();

        DriveTask task = DriveTask.WaitDriveTaskBegin(Ticks(3), vt.Options());
        Assert.Equal(0, task.Wait());

        Assert.Equal($"DriveTask#{task.Id}", task.Name);
        Assert.Equal($"DriveTask#{task.Id} (Ended)", task.ToString());
    }

    [Fact]
    public void SchedulerArguments_AreRefusedByName_AndTheLimitsAccepted()
    {
        using var vt = new VirtualTime();

        Assert.Equal("clock", Assert.Throws<ArgumentNullException>(() => DriveTaskScheduler.Create(null!)).ParamName);
        Assert.Equal("name", Assert.Throws<ArgumentNullException>(() => DriveTaskScheduler.Create(vt.Clock, name: null!)).ParamName);
        Assert.Equal("workers", Assert.Throws<ArgumentOutOfRangeException>(() => DriveTaskScheduler.Create(vt.Clock, workers: 0)).ParamName);
        Assert.Equal("workers", Assert.Throws<ArgumentOutOfRangeException>(() => DriveTaskScheduler.Create(vt.Clock, workers: 65)).ParamName);
        var tooLoose = Assert.Throws<ArgumentOutOfRangeException>(() => DriveTaskScheduler.Create(vt.Clock, tolerance: TimeSpan.FromMilliseconds(101)));
        Assert.StartsWith("The scheduler's tolerance must be between 0 and 100 ms.", tooLoose.Message, StringComparison.Ordinal);

        using DriveTaskScheduler widest = DriveTaskScheduler.Create(vt.Clock, workers: 64, name: "widest", tolerance: TimeSpan.FromMilliseconds(100));
        Assert.Equal(64, widest.WorkerCount);
        Assert.Equal(TimeSpan.FromMilliseconds(100), widest.Tolerance);
        Assert.Equal("widest", widest.Name);
    }

    private static IEnumerable<bool> Ticks(int n)
    {
        for (int i = 0; i < n; i++)
        {
            yield return true;
        }
    }
}
