using ClumsyCore;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// <see cref="DriveTaskOptions.KeepCpuAwake"/>: the loop thread pinned, one keeper thread per kept CPU,
/// and no keeper left once the tasks that asked for it have ended, on every way a task ends.
/// The keepers are process-wide: these tests run one after the other (one class) and no other test asks for one.
/// </summary>
public sealed class KeepCpuAwakeTests
{
    public enum Ending
    {
        Completes,
        ConditionFires,
        MovementThrows,
        StopToken,
        StopWhileMoveNextStalls,
    }

    private static DriveTaskOptions Awake(double intervalMs = 2) => new()
    {
        Clock = DriveClock.RealTime,
        Interval = TimeSpan.FromMilliseconds(intervalMs),
        KeepCpuAwake = true,
    };

    [Fact]
    public void WhileRunning_TheLoopThreadIsPinnedToTheKeptCpu_AndTheKeeperIsGoneWhenWaitReturns()
    {
        if (!OperatingSystem.IsLinux())
        {
            return; // Linux only: elsewhere the option is ignored (see the last test)
        }

        var seen = new List<(int Processor, int? Awake, int Kept, int Live)>();
        IEnumerable<bool> M()
        {
            for (int k = 0; k < 20; k++)
            {
                seen.Add((LinuxNative.CurrentCpu(), DriveTask.Current!.AwakeCpu, CpuKeepAwake.KeptCpus, CpuKeepAwake.LiveThreads));
                yield return true;
            }
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(M(), Awake());
        Assert.Equal(0, task.Wait());

        Assert.Equal(20, seen.Count);
        int cpu = Assert.Single(seen.Select(s => s.Awake).Distinct()) ?? -1;
        Assert.Equal(LinuxNative.LastAllowedCpu(), cpu); // the highest-numbered CPU this process may use
        Assert.All(seen, s => Assert.Equal(cpu, s.Processor)); // every tick ran there
        Assert.All(seen, s => Assert.Equal(1, s.Kept));
        Assert.All(seen, s => Assert.InRange(s.Live, 0, 1)); // one keeper (it may still be starting at first)

        Assert.Null(task.AwakeCpu);
        Assert.Equal(0, CpuKeepAwake.KeptCpus);
        Assert.Equal(0, CpuKeepAwake.LiveThreads);
    }

    [Theory]
    [InlineData(Ending.Completes)]
    [InlineData(Ending.ConditionFires)]
    [InlineData(Ending.MovementThrows)]
    [InlineData(Ending.StopToken)]
    [InlineData(Ending.StopWhileMoveNextStalls)]
    public void OnEveryEnd_TheKeeperIsGoneWhenWaitReturns_AndTheMovementIsDisposedOnce(Ending end)
    {
        if (!OperatingSystem.IsLinux())
        {
            return;
        }

        using var started = new ManualResetEventSlim();
        IEnumerable<bool> M()
        {
            for (int k = 0; ; k++)
            {
                started.Set();
                if (end == Ending.Completes && k == 10)
                {
                    yield break;
                }

                if (end == Ending.MovementThrows && k == 10)
                {
                    throw new InvalidOperationException("the movement failed");
                }

                if (end == Ending.StopWhileMoveNextStalls && k == 5)
                {
                    Thread.Sleep(100); // the stop comes meanwhile; the loop thread is held here
                }

                yield return true;
            }
        }

        var movement = new Counted(M());
        DriveTask task = DriveTask.WaitDriveTaskBegin(movement, Awake());
        if (end == Ending.ConditionFires)
        {
            task.DoUntil(FiresAfter(5), 3);
        }

        started.Wait();
        if (end is Ending.StopToken or Ending.StopWhileMoveNextStalls)
        {
            Thread.Sleep(20);
            task.stopToken = true;
        }

        switch (end)
        {
            case Ending.Completes:
                Assert.Equal(0, task.Wait());
                break;
            case Ending.ConditionFires:
                Assert.Equal(3, task.Wait());
                break;
            case Ending.MovementThrows:
                Assert.Equal("the movement failed", Assert.Throws<InvalidOperationException>(() => task.Wait()).Message);
                break;
            default:
                Assert.Throws<DriveStoppedException>(() => task.Wait());
                break;
        }

        Assert.Equal(1, movement.Disposed);
        Assert.Null(task.AwakeCpu);
        Assert.Equal(0, CpuKeepAwake.KeptCpus);
        Assert.Equal(0, CpuKeepAwake.LiveThreads);
    }

    [Fact]
    public void TwoTasks_ShareOneKeeper_WhichEndsWithTheLastOfThem()
    {
        if (!OperatingSystem.IsLinux())
        {
            return;
        }

        static IEnumerable<bool> Forever()
        {
            while (true)
            {
                yield return true;
            }
        }

        DriveTask a = DriveTask.WaitDriveTaskBegin(Forever(), Awake());
        DriveTask b = DriveTask.WaitDriveTaskBegin(Forever(), Awake());
        try
        {
            Assert.True(SpinWait.SpinUntil(() => a.AwakeCpu is not null && b.AwakeCpu is not null, TimeSpan.FromSeconds(10)));
            Assert.Equal(a.AwakeCpu, b.AwakeCpu);
            Assert.Equal(1, CpuKeepAwake.KeptCpus);
            Assert.True(SpinWait.SpinUntil(() => CpuKeepAwake.LiveThreads == 1, TimeSpan.FromSeconds(10)), "the keeper thread never ran");

            a.Stop();
            Assert.Throws<DriveStoppedException>(() => a.Wait());
            Assert.Equal(1, CpuKeepAwake.KeptCpus); // b still runs there
            Assert.NotNull(b.AwakeCpu);
        }
        finally
        {
            a.Stop();
            b.Stop();
            Assert.Throws<DriveStoppedException>(() => b.Wait());
        }

        Assert.Equal(0, CpuKeepAwake.KeptCpus);
        Assert.Equal(0, CpuKeepAwake.LiveThreads);
    }

    [Fact]
    public void OnASharedScheduler_IsRefusedBeforeAnythingStarts()
    {
        using var vt = new VirtualTime();
        using var s = DriveTaskScheduler.Create(vt.Clock);
        var movement = new Counted(new Probe(vt.Clock).Movement(5));

        var ex = Assert.Throws<ArgumentException>(() => DriveTask.WaitDriveTaskBegin(movement, new DriveTaskOptions { Clock = vt.Clock, Scheduler = s, KeepCpuAwake = true }));

        Assert.Equal("options", ex.ParamName);
        Assert.Contains("KeepCpuAwake", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0, movement.Enumerators);
        Assert.Equal(0, s.TaskCount);
    }

    [Fact]
    public void OnAVirtualClock_IsIgnored()
    {
        using var vt = new VirtualTime();
        int? awakeDuringRun = -2;
        IEnumerable<bool> M()
        {
            for (int k = 0; k < 5; k++)
            {
                if (k == 3)
                {
                    awakeDuringRun = DriveTask.Current!.AwakeCpu;
                }

                yield return true;
            }
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(M(), new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), KeepCpuAwake = true });
        Assert.Equal(0, task.Wait());

        Assert.Null(awakeDuringRun);
        Assert.Equal(0, CpuKeepAwake.KeptCpus);
    }

    private static IEnumerable<bool> FiresAfter(int polls)
    {
        for (int i = 0; ; i++)
        {
            yield return i >= polls;
        }
    }
}
