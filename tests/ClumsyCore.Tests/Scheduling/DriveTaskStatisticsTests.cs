namespace ClumsyCore.Tests.Scheduling;

/// <summary><see cref="DriveTaskStatistics"/> as a task's end is logged and read: its one-line summary says every figure.</summary>
public sealed class DriveTaskStatisticsTests
{
    [Fact]
    public void TheSummary_SaysTicksIntervalOverrunsMissedSlotsLatenessDurationAndPriority()
    {
        using var vt = new VirtualTime();
        IEnumerable<bool> Movement()
        {
            yield return true;
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(50)); // tick 1 ends at 62.5 ms: the slots at 25, 37.5 and 50 ms are missed
            yield return true;
            yield return true;
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(Movement(), vt.Options(12.5));
        Assert.Equal(0, task.Wait());
        DriveTaskStatistics stats = task.Statistics;

        Assert.Equal(
            $"4 ticks at 12.5 ms, 1 overruns (3 slots missed), lateness: {stats.Lateness}; MoveNext: {stats.MoveNextDuration}; priority Virtual",
            stats.ToString());
    }
}
