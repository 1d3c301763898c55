using ClumsyCore;

namespace Clumsy.Bench;

/// <summary>Everything measured for one contender in one scenario, over all its chunks.</summary>
internal sealed class ContenderResult(Contender contender)
{
    /// <summary>Engine lateness histogram buckets merged over the chunks: lower bound → (upper, count).</summary>
    private readonly SortedDictionary<long, (long Upper, long Count)> _engineBuckets = [];

    public Contender Contender { get; } = contender;

    /// <summary>Lateness of every tick but each chunk's first, against t0 + k·P (t0 = the contender's schedule origin), in ns.</summary>
    public List<long> Lateness { get; } = [];

    /// <summary>The same with t0 = each chunk's first tick, for comparison.</summary>
    public List<long> LatenessFromFirstTick { get; } = [];

    /// <summary>Lateness against the slot each tick was due in when a tick that ends past the next deadline moves the schedule to the next slot in phase (no catch-up): the engine's definition.</summary>
    public List<long> LatenessSkipAware { get; } = [];

    /// <summary>First-tick timestamp minus schedule origin (start latency), per chunk, in ns.</summary>
    public List<long> StartLatency { get; } = [];

    public long Ticks { get; set; }

    public int Chunks { get; set; }

    /// <summary>Sum over chunks of (t_last − t0), t0 = the schedule origin.</summary>
    public long SpanNs { get; set; }

    /// <summary>Sum over chunks of (n − 1).</summary>
    public long Intervals { get; set; }

    public long MissedSlots { get; set; }

    public long EngineOverruns { get; set; }

    public long EngineMissedSlots { get; set; }

    public int Overlaps { get; set; }

    public int TimedOutChunks { get; set; }

    public HashSet<GrantedPriority> Priorities { get; } = [];

    public ProcessDelta Resources { get; set; }

    public Distribution? Dist { get; private set; }

    public Distribution? DistFromFirstTick { get; private set; }

    public Distribution? DistSkipAware { get; private set; }

    /// <summary>Mean period error: mean of (t_last − t0)/(n − 1) over the chunks, weighted by n − 1, minus P.</summary>
    public double MeanPeriodErrorNs(long periodNs) => Intervals == 0 ? double.NaN : ((double)SpanNs / Intervals) - periodNs;

    public void AddEngineBuckets(IReadOnlyList<(long LowerNs, long UpperNs, int Count)> buckets)
    {
        foreach ((long lo, long hi, int count) in buckets)
        {
            _engineBuckets[lo] = _engineBuckets.TryGetValue(lo, out var cur) ? (hi, cur.Count + count) : (hi, count);
        }
    }

    /// <summary>The p99 the engine's own histogram reports, merged over chunks (bucket midpoint), or null.</summary>
    public long? EngineP(double q)
    {
        long total = _engineBuckets.Values.Sum(b => b.Count);
        if (total == 0)
        {
            return null;
        }

        long rank = Math.Max(1, (long)Math.Ceiling(q * total));
        long seen = 0;
        foreach ((long lo, (long hi, long count)) in _engineBuckets)
        {
            seen += count;
            if (seen >= rank)
            {
                return lo + ((hi - lo) / 2);
            }
        }

        return null;
    }

    public void Finish()
    {
        Dist = new Distribution(Lateness);
        DistFromFirstTick = new Distribution(LatenessFromFirstTick);
        DistSkipAware = new Distribution(LatenessSkipAware);
    }
}

/// <summary>One scenario's results.</summary>
internal sealed record LatencyScenarioResult(Scenario Scenario, IReadOnlyList<ContenderResult> Contenders, int Rounds, TimeSpan Chunk, int LoadProcesses, IReadOnlyList<string> Plots, (double BusyPercent, double StealPercent)? MachineBusy)
{
    public ContenderResult Get(string id) => Contenders.First(c => c.Contender.Id == id);
}

/// <summary>Section 1: tick lateness of five ways to run a loop, side by side, alternating in chunks.</summary>
internal static class LatencyBench
{
    public static List<LatencyScenarioResult> Run(BenchOptions o)
    {
        var results = new List<LatencyScenarioResult>();
        foreach (Scenario sc in o.Scenarios)
        {
            results.Add(RunScenario(o, sc));
        }

        return results;
    }

    private static LatencyScenarioResult RunScenario(BenchOptions o, Scenario sc)
    {
        IReadOnlyList<Contender> contenders = Contender.All;
        long periodNs = DriveClock.ToNanoseconds(sc.Period);
        int ticksPerChunk = (int)(o.LatencyChunk.Ticks / sc.Period.Ticks);
        int rounds = (int)Math.Ceiling(o.LatencyPerContender.Ticks / (double)o.LatencyChunk.Ticks);

        // A chunk ends after ticksPerChunk ticks or when its last tick is (n − 1.5)·P after its first: the same wall time for every contender.
        long endAfterNs = ((ticksPerChunk - 1) * periodNs) - (periodNs / 2);
        var results = contenders.Select(c => new ContenderResult(c)).ToList();
        string tag = $"[latency {sc.Name}]";
        Console.WriteLine($"{tag} {contenders.Count} contenders × {rounds} rounds × {o.LatencyChunk.TotalSeconds:0.#} s (up to {ticksPerChunk} ticks of {sc.Period.TotalMilliseconds:0.###} ms per chunk), round-robin{(sc.Loaded ? $", {Environment.ProcessorCount} busy processes loading the cores" : string.Empty)}");
        CpuLoad? load = null;
        (long Total, long Idle, long Steal)? jiffies0 = null;
        (long Total, long Idle, long Steal)? jiffies1 = null;
        try
        {
            if (sc.Loaded)
            {
                load = CpuLoad.Start(Environment.ProcessorCount);
                Thread.Sleep(500);
            }

            // Warm-up: JIT and thread-pool start for every contender, not measured.
            int warmTicks = (int)Math.Max(5, TimeSpan.FromMilliseconds(200).Ticks / sc.Period.Ticks);
            foreach (Contender c in contenders)
            {
                var log = new TickLog(warmTicks + 1);
                using var guard = new CancellationTokenSource(TimeSpan.FromSeconds(5));
                c.Run(TickLog.Record(log, warmTicks, durationNs: 200_000_000), sc.Period, guard.Token);
            }

            jiffies0 = Machine.CpuJiffies();
            for (int round = 0; round < rounds; round++)
            {
                for (int j = 0; j < contenders.Count; j++)
                {
                    // Rotate the starting contender each round, so no contender always follows the same one.
                    int idx = (j + round) % contenders.Count;
                    Contender c = contenders[idx];
                    ContenderResult r = results[idx];
                    Console.Write($"{tag} round {round + 1}/{rounds} {c.Id,-20} started ... ");
                    var log = new TickLog(ticksPerChunk + 1);
                    using var guard = new CancellationTokenSource(TimeSpan.FromTicks((o.LatencyChunk.Ticks * 2) + TimeSpan.FromSeconds(0.5).Ticks));
                    ProcessSample before = ProcessSample.Take();
                    ChunkOutcome outcome = c.Run(TickLog.Record(log, ticksPerChunk, endAfterNs), sc.Period, guard.Token);
                    ProcessSample after = ProcessSample.Take();

                    var chunkLateness = new List<long>(log.Count);
                    log.AddLateness(periodNs, chunkLateness, outcome.ScheduleOrigin);
                    r.Lateness.AddRange(chunkLateness);
                    log.AddLateness(periodNs, r.LatenessFromFirstTick);
                    if (log.Count > 0)
                    {
                        log.AddEngineLateness(periodNs, outcome.ScheduleOrigin ?? log.Times[0], r.LatenessSkipAware);
                    }

                    if (outcome.ScheduleOrigin is long origin && log.Count > 0)
                    {
                        r.StartLatency.Add(log.Times[0] - origin);
                    }

                    r.Ticks += log.Count;
                    r.Chunks++;
                    if (log.Count >= 2)
                    {
                        r.SpanNs += log.Times[log.Count - 1] - (outcome.ScheduleOrigin ?? log.Times[0]);
                        r.Intervals += log.Count - 1;
                    }

                    r.MissedSlots += log.MissedSlots(periodNs, outcome.ScheduleOrigin);
                    r.Overlaps += outcome.Overlaps;
                    r.TimedOutChunks += outcome.TimedOut ? 1 : 0;
                    ProcessDelta d = after - before;
                    r.Resources += d;
                    if (outcome.EngineStats is DriveTaskStatistics st)
                    {
                        r.EngineOverruns += st.Overruns;
                        r.EngineMissedSlots += st.MissedSlots;
                        r.Priorities.Add(st.Priority);
                    }

                    if (outcome.EngineBuckets is not null)
                    {
                        r.AddEngineBuckets(outcome.EngineBuckets);
                    }

                    var cd = new Distribution(chunkLateness);
                    Console.WriteLine(Fmt.Inv($"finished: {log.Count} ticks in {d.WallNs / 1e9:F2} s, p99 {Fmt.Us(cd.Percentile(0.99))} µs, max {Fmt.Us(cd.Max)} µs, CPU {d.CpuPercentOfOneCore:F1} % of a core{(outcome.SpinAtEnd is TimeSpan spin ? Fmt.Inv($", spin at the end {spin.TotalMicroseconds:F0} µs") : string.Empty)}{(outcome.TimedOut ? ", CUT OFF by the time guard" : string.Empty)}"));
                }
            }
        }
        finally
        {
            jiffies1 = Machine.CpuJiffies();
            load?.Dispose();
        }

        var machineBusy = Machine.Busy(jiffies0, jiffies1);
        if (machineBusy is { } mb)
        {
            Console.WriteLine(Fmt.Inv($"{tag} the machine's cores were {mb.BusyPercent:F1} % busy (all processes), {mb.StealPercent:F1} % steal"));
        }

        foreach (ContenderResult r in results)
        {
            r.Finish();
        }

        Console.WriteLine($"{tag} summary (lateness against t0 + k·P, all chunks):");
        foreach (ContenderResult r in results)
        {
            Distribution d = r.Dist!;
            Console.WriteLine(Fmt.Inv($"{tag}   {r.Contender.Id,-20} n={d.Count,7}  p50 {Fmt.Us(d.Percentile(0.5)),9} µs  p99 {Fmt.Us(d.Percentile(0.99)),9} µs  p99.9 {Fmt.Us(d.Percentile(0.999)),9} µs  max {Fmt.Us(d.Max),9} µs  (skip-aware p99 {Fmt.Us(r.DistSkipAware!.Percentile(0.99))} µs)  period error {r.MeanPeriodErrorNs(periodNs):F1} ns  CPU {r.Resources.CpuPercentOfOneCore:F2} %"));
        }

        var plots = new List<string>();
        foreach (ContenderResult r in results)
        {
            string file = $"latency-{sc.Name}-{r.Contender.Id}.png";
            Plots.LatenessHistogram(Path.Combine(o.OutDir, file), $"{r.Contender.Title} — {sc.Name} (P = {sc.Period.TotalMilliseconds:0.###} ms)", r.Dist!, r.DistSkipAware);
            plots.Add(file);
        }

        string overlay = $"latency-{sc.Name}-all.png";
        Plots.LatenessOverlay(Path.Combine(o.OutDir, overlay), $"All contenders — {sc.Name} (P = {sc.Period.TotalMilliseconds:0.###} ms)", results.Select(r => (r.Contender.Title, r.Dist!)).ToList());
        plots.Add(overlay);
        Console.WriteLine($"{tag} plots: {string.Join(", ", plots)}");
        return new LatencyScenarioResult(sc, results, rounds, o.LatencyChunk, sc.Loaded ? Environment.ProcessorCount : 0, plots, machineBusy);
    }
}
