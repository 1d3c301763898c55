using System.Diagnostics;
using ClumsyCore.Tests.Pilot;
using Xunit.Abstractions;

namespace ClumsyCore.Tests.Reliability;

/// <summary>Load tests measure process-wide threads and memory, so they run alone.</summary>
[CollectionDefinition(Name, DisableParallelization = true)]
public sealed class LoadRunsAlone
{
    public const string Name = "Reliability load (runs alone)";
}

/// <summary>
/// Many DriveTasks: 100,000 one after another in virtual time, and 1,000 at once on real threads
/// and the real-time clock. Threads and managed memory return to their baseline.
/// </summary>
[Collection(LoadRunsAlone.Name)]
public sealed class LoadTests(ITestOutputHelper output)
{
    /// <summary>Threads the runtime may add or retire on its own meanwhile (thread pool, finalizer, GC).</summary>
    private const int ThreadTolerance = 8;

    [Fact]
    public void HundredThousandTasks_OneAfterAnother_InVirtualTime_LeaveNothingBehind()
    {
        int tasks = int.TryParse(Environment.GetEnvironmentVariable("CLUMSY_LOAD_TASKS"), out int n) && n > 0 ? n : 100_000;
        TaskLoad(10); // warm up: JIT, thread pool, first-use statics
        int threadsBefore = ProcessProbe.SettleThreads(0, TimeSpan.Zero);
        long memoryBefore = ProcessProbe.Memory();

        var sw = Stopwatch.StartNew();
        var counts = TaskLoad(tasks);
        sw.Stop();

        int threadsAfter = ProcessProbe.SettleThreads(threadsBefore + ThreadTolerance, TimeSpan.FromSeconds(10));
        long memoryAfter = ProcessProbe.Memory();
        output.WriteLine($"{tasks:N0} sequential DriveTasks in virtual time: {sw.Elapsed.TotalSeconds:0.0} s ({sw.Elapsed.TotalMicroseconds / tasks:0} µs each); outcomes {string.Join(", ", counts.Select(kv => $"{kv.Key}={kv.Value}"))}");
        output.WriteLine($"threads {threadsBefore} -> {threadsAfter}; managed memory {memoryBefore / 1024} KiB -> {memoryAfter / 1024} KiB");

        Assert.Equal(tasks, counts.Values.Sum());
        Assert.InRange(threadsAfter, 0, threadsBefore + ThreadTolerance);
        Assert.InRange(memoryAfter - memoryBefore, long.MinValue, 4L * 1024 * 1024);
        // The time it takes (19–39 s for 100,000 on the idle 2-core machine, 166 s with other builds beside
        // it) is printed, not asserted: a wall-clock limit fails on a loaded machine for no fault of the
        // engine. A hang is caught by the test host's hang timeout.
    }

    [Fact]
    public void ThousandTasks_InParallel_OnePilotEach_RealTime_LeaveNothingBehind()
    {
        const int pilots = 1_000;

        // Round 2 checks that a second wave leaves the process as the first one left it (a leak
        // grows every round; the first round may also pay one-time costs of the runtime).
        var sw = Stopwatch.StartNew();
        int threads0 = ProcessProbe.SettleThreads(0, TimeSpan.Zero);
        long memory0 = ProcessProbe.Memory();
        int peak1 = ParallelRound(pilots);
        TimeSpan round1 = sw.Elapsed;
        int threads1 = ProcessProbe.SettleThreads(threads0 + ThreadTolerance, TimeSpan.FromSeconds(15));
        long memory1 = ProcessProbe.Memory();
        int peak2 = ParallelRound(pilots);
        int threads2 = ProcessProbe.SettleThreads(threads0 + ThreadTolerance, TimeSpan.FromSeconds(15));
        long memory2 = ProcessProbe.Memory();
        output.WriteLine($"{pilots} pilots, one DriveTask each, all at once on real threads (20 ms interval, 25 ticks or until a condition fires): round 1 {round1.TotalSeconds:0.0} s, both rounds {sw.Elapsed.TotalSeconds:0.0} s");
        output.WriteLine($"threads {threads0} -> peak {peak1} -> {threads1} -> peak {peak2} -> {threads2}; managed memory {memory0 / 1024} KiB -> {memory1 / 1024} KiB -> {memory2 / 1024} KiB");

        Assert.True(peak1 >= pilots, $"expected at least {pilots} threads while running, saw {peak1}");
        Assert.InRange(threads1, 0, threads0 + ThreadTolerance);
        Assert.InRange(threads2, 0, threads0 + ThreadTolerance);
        Assert.InRange(memory1 - memory0, long.MinValue, 4L * 1024 * 1024);
        Assert.InRange(memory2 - memory1, long.MinValue, 1L * 1024 * 1024);
    }

    /// <summary>Starts one DriveTask on each of <paramref name="pilots"/> real-time pilots at once, waits for all; returns the peak thread count.</summary>
    private static int ParallelRound(int pilots)
    {
        var loopThreads = new Thread?[pilots];
        var fleet = new TestPilot[pilots];
        var running = new DriveTask[pilots];
        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(20), Priority = DriveThreadPriority.Normal };
        for (int i = 0; i < pilots; i++)
        {
            fleet[i] = new TestPilot(DriveClock.RealTime, drives: 1, name: $"agv{i}") { Timeout = TimeSpan.FromSeconds(20) };
        }

        for (int i = 0; i < pilots; i++)
        {
            int me = i;
            TestPilot p = fleet[i];
            // Every fifth task runs until its condition fires (at its 10th poll); on a machine this
            // loaded the condition thread may start late and skip slots, so the movement runs long.
            int ticks = i % 5 == 0 ? 5_000 : 25;
            running[i] = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(p, Drive(p, ticks, t => loopThreads[me] = t)), options);
            if (i % 5 == 0)
            {
                running[i].DoUntil(FiresAt(10));
            }
        }

        int peak = ProcessProbe.ThreadCount();
        for (int i = 0; i < pilots; i++)
        {
            int expected = i % 5 == 0 ? 1 : 0;
            Assert.Equal(expected, running[i].Wait());
            Assert.Equal(expected == 0 ? 250.0 : 0.0, fleet[i].DObject.vCmd);
        }

        foreach (TestPilot p in fleet)
        {
            p.Dispose();
            Assert.True(p.AllDrivesZero());
        }

        Assert.All(loopThreads, t => Assert.False(t!.IsAlive));
        return peak;
    }

    /// <summary>Runs <paramref name="count"/> tiny tasks back to back on one pilot in virtual time, through every way of ending.</summary>
    private static Dictionary<StopReason, int> TaskLoad(int count)
    {
        var counts = new Dictionary<StopReason, int>();
        using var vt = new VirtualTime();
        var pilot = new TestPilot(vt.Clock, drives: 2) { Timeout = TimeSpan.FromMilliseconds(50) };
        var options = new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(10) };
        for (int i = 0; i < count; i++)
        {
            int kind = i % 8;
            IEnumerable<bool> movement = kind switch
            {
                5 => Throws(pilot),
                6 => Stalls(pilot, vt.Clock),
                _ => Drive(pilot, 1 + (i % 3)),
            };
            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, movement), options);
            if (kind == 3)
            {
                task.DoUntil(FiresAt(1));
            }
            else if (kind == 4)
            {
                task.Stop();
            }

            try
            {
                task.Wait();
            }
            catch (InvalidDataException)
            {
            }
            catch (DriveStoppedException)
            {
            }

            counts[task.StopReason] = counts.GetValueOrDefault(task.StopReason) + 1;
        }

        Assert.Null(pilot.CurrentTask);
        pilot.Dispose();
        Assert.Equal(1, vt.Clock.ParticipantCount);
        return counts;
    }

    private static IEnumerable<bool> Drive(TestPilot pilot, int ticks, Action<Thread>? seen = null)
    {
        seen?.Invoke(Thread.CurrentThread);
        for (int i = 0; i < ticks; i++)
        {
            pilot.DObject.Set(250, 0.05);
            yield return true;
        }
    }

    private static IEnumerable<bool> Throws(TestPilot pilot)
    {
        pilot.DObject.Set(250, 0.05);
        yield return true;
        throw new InvalidDataException("tick 1 failed");
    }

    private static IEnumerable<bool> Stalls(TestPilot pilot, DriveClock clock)
    {
        pilot.DObject.Set(250, 0.05);
        yield return true;
        clock.Sleep(TimeSpan.FromMilliseconds(80)); // past the 50 ms watchdog timeout
        yield return true;
    }

    private static IEnumerable<bool> FiresAt(int poll)
    {
        for (int i = 0; ; i++)
        {
            yield return i >= poll;
        }
    }
}
