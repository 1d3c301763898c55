using System.Diagnostics;
using BenchmarkDotNet.Attributes;
using BenchmarkDotNet.Columns;
using BenchmarkDotNet.Configs;
using BenchmarkDotNet.Diagnosers;
using BenchmarkDotNet.Jobs;
using BenchmarkDotNet.Loggers;
using BenchmarkDotNet.Reports;
using BenchmarkDotNet.Running;
using BenchmarkDotNet.Toolchains.InProcess.Emit;
using ClumsyCore;

namespace Clumsy.Bench;

/// <summary>
/// BenchmarkDotNet: one operation is one DriveTask of <see cref="Ticks"/> no-op ticks on a fresh
/// virtual clock (start, run, end, <c>Wait()</c>), so per-op / N is the engine's cost per tick with
/// its start-up spread over N ticks.
/// </summary>
[MemoryDiagnoser]
public class DriveTaskOverheadBenchmark
{
    /// <summary>Ticks per DriveTask.</summary>
    public const int Ticks = 100_000;

    /// <summary>Ticks per DriveTask, as an instance field so BenchmarkDotNet measures an instance method.</summary>
    private readonly int _ticks = Ticks;

    /// <summary>One DriveTask of 100,000 no-op ticks on a fresh virtual clock.</summary>
    /// <returns>Its stopped_reason (0).</returns>
    [Benchmark(OperationsPerInvoke = 1)]
    public int VirtualDriveTask100kTicks() => OverheadBench.RunVirtual(_ticks);
}

/// <summary>The result of the overhead section.</summary>
internal sealed record OverheadResult(
    long Ticks,
    int Runs,
    long WallNs,
    long MinWallNs,
    long MaxWallNs,
    long AllocatedBytes,
    int Gen0,
    int Gen1,
    int Gen2,
    long SmallTicks,
    long SmallAllocatedBytes,
    double? BdnMeanNsPerOp,
    double? BdnStdDevNsPerOp,
    long? BdnAllocatedPerOp,
    double? BdnGen0Per1000Ops,
    string BdnNote)
{
    public double NsPerTick => (double)WallNs / Ticks;

    public double BytesPerTick => (double)AllocatedBytes / Ticks;

    /// <summary>Bytes per extra tick: (B(N) − B(n)) / (N − n), which removes the per-task start-up allocations.</summary>
    public double MarginalBytesPerTick => (double)(AllocatedBytes - SmallAllocatedBytes) / (Ticks - SmallTicks);
}

/// <summary>Section 2: the engine's own cost per tick and its allocations, on the virtual clock.</summary>
internal static class OverheadBench
{
    /// <summary>Runs one DriveTask of <paramref name="ticks"/> no-op ticks at 20 ms on a fresh virtual clock; returns its stopped_reason.</summary>
    public static int RunVirtual(int ticks)
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        DriveTask task = DriveTask.WaitDriveTaskBegin(Noop(ticks), new DriveTaskOptions { Clock = clock, Interval = TimeSpan.FromMilliseconds(20), Name = "overhead" });
        return task.Wait();
    }

    /// <summary>A movement that does nothing for <paramref name="ticks"/> ticks.</summary>
    public static IEnumerable<bool> Noop(int ticks)
    {
        for (int i = 1; i < ticks; i++)
        {
            yield return true;
        }
    }

    public static OverheadResult Run(BenchOptions o)
    {
        const int n = 1_000_000;
        const int small = 100_000;
        // Warm-up: long enough (> 1 s, hundreds of tasks) for tiered compilation to promote the loop and
        // the clock to tier 1 (the runtime waits ~100 ms after the last tier-0 activity before it does).
        Console.WriteLine("[overhead] warm-up (tiered JIT) ...");
        long warmUntil = Stopwatch.GetTimestamp() + Stopwatch.Frequency;
        while (Stopwatch.GetTimestamp() < warmUntil)
        {
            RunVirtual(10_000);
        }

        Thread.Sleep(300);
        RunVirtual(100_000);

        // The marginal-allocation reference: a 10⁵-tick task.
        Settle();
        long sb0 = GC.GetTotalAllocatedBytes(precise: true);
        RunVirtual(small);
        long sb1 = GC.GetTotalAllocatedBytes(precise: true);

        // Three runs of 10⁶ ticks: the machine is shared and noisy, so report the median and the spread.
        const int runs = 3;
        var direct = new List<(long WallNs, long Bytes, int G0, int G1, int G2)>();
        for (int run = 0; run < runs; run++)
        {
            Console.Write($"[overhead] direct {run + 1}/{runs}: one DriveTask of {n:N0} virtual-time ticks started ... ");
            Settle();
            int g0 = GC.CollectionCount(0), g1 = GC.CollectionCount(1), g2 = GC.CollectionCount(2);
            long b0 = GC.GetTotalAllocatedBytes(precise: true);
            long t0 = Stopwatch.GetTimestamp();
            RunVirtual(n);
            long t1 = Stopwatch.GetTimestamp();
            long b1 = GC.GetTotalAllocatedBytes(precise: true);
            (long WallNs, long Bytes, int G0, int G1, int G2) m = ((long)((t1 - t0) * (1e9 / Stopwatch.Frequency)), b1 - b0, GC.CollectionCount(0) - g0, GC.CollectionCount(1) - g1, GC.CollectionCount(2) - g2);
            direct.Add(m);
            Console.WriteLine(Fmt.Inv($"finished: {m.WallNs / (double)n:F1} ns/tick, {m.Bytes:N0} bytes in all ({m.Bytes / (double)n:F4} B/tick), GC {m.G0}/{m.G1}/{m.G2}"));
        }

        var byTime = direct.OrderBy(d => d.WallNs).ToList();
        long wallNs = byTime[runs / 2].WallNs;
        long bytes = direct.Max(d => d.Bytes);
        int d0 = direct.Sum(d => d.G0), d1 = direct.Sum(d => d.G1), d2 = direct.Sum(d => d.G2);

        double? mean = null, sd = null, g0per1000 = null;
        long? alloc = null;
        string note;
        if (o.Quick || o.NoBdn)
        {
            note = o.Quick ? "skipped in --quick (direct measurement only)" : "skipped (--no-bdn)";
            Console.WriteLine($"[overhead] BenchmarkDotNet {note}");
        }
        else
        {
            Console.WriteLine("[overhead] BenchmarkDotNet (in-process, 3 warm-up + 10 measured iterations) started ... (log: bdn/benchmarkdotnet.log)");
            string artifacts = Path.Combine(o.OutDir, "bdn");
            Directory.CreateDirectory(artifacts);
            using var log = new StreamLogger(Path.Combine(artifacts, "benchmarkdotnet.log"));
            Job job = Job.Default
                .WithToolchain(InProcessEmitToolchain.Instance)
                .WithWarmupCount(3)
                .WithIterationCount(10)
                .WithId("InProcess");
            IConfig config = ManualConfig.CreateEmpty()
                .AddJob(job)
                .AddDiagnoser(MemoryDiagnoser.Default)
                .AddColumnProvider(DefaultColumnProviders.Instance)
                .AddLogger(log)
                .WithArtifactsPath(artifacts)
                .WithOptions(ConfigOptions.DisableLogFile);
            Summary summary = BenchmarkRunner.Run<DriveTaskOverheadBenchmark>(config);
            BenchmarkReport? report = summary.Reports.FirstOrDefault();
            if (report?.ResultStatistics is { } stats)
            {
                mean = stats.Mean;
                sd = stats.StandardDeviation;
                alloc = report.GcStats.GetBytesAllocatedPerOperation(report.BenchmarkCase);
                g0per1000 = report.GcStats.Gen0Collections * 1000.0 / Math.Max(1, report.GcStats.TotalOperations);
                note = "in-process (InProcessEmitToolchain), MemoryDiagnoser, 3 warm-up + 10 measured iterations";
                Console.WriteLine(Fmt.Inv($"[overhead] BenchmarkDotNet finished: {mean / 1e6:F2} ms/op = {mean / DriveTaskOverheadBenchmark.Ticks:F1} ns/tick, {alloc:N0} B/op"));
            }
            else
            {
                note = "BenchmarkDotNet produced no result: see bdn/benchmarkdotnet.log";
                Console.WriteLine($"[overhead] {note}");
            }
        }

        return new OverheadResult(n, runs, wallNs, byTime[0].WallNs, byTime[^1].WallNs, bytes, d0, d1, d2, small, sb1 - sb0, mean, sd, alloc, g0per1000, note);
    }

    private static void Settle()
    {
        GC.Collect();
        GC.WaitForPendingFinalizers();
        GC.Collect();
    }
}
