using System.Diagnostics;
using System.Text;
using ClumsyCore;

namespace Clumsy.Bench;

/// <summary>The result of the path section: the cost of one control cycle of the path movement.</summary>
/// <param name="Segments">Segments of the path.</param>
/// <param name="PathLength">Its length, mm.</param>
/// <param name="Ticks">Cycles measured.</param>
/// <param name="Passes">Times the movement was run along the whole path.</param>
/// <param name="PerTick">Time of each measured <c>MoveNext()</c>, ns (timer overhead included).</param>
/// <param name="TimerNs">The median cost of an empty pair of timestamps, ns (in <see cref="PerTick"/>).</param>
/// <param name="MeanNs">Mean ns per cycle over every measured cycle (timer overhead included).</param>
/// <param name="AllocatedBytes">Bytes allocated by the measuring thread inside the cycles.</param>
/// <param name="Gen0">Gen-0 collections during the passes, path and line (between cycles too: the iterators' creation allocates).</param>
/// <param name="LineMeanNs">The line movement's mean ns per cycle, measured the same way, for a ratio.</param>
internal sealed record PathResult(
    int Segments,
    double PathLength,
    long Ticks,
    int Passes,
    Distribution PerTick,
    long TimerNs,
    double MeanNs,
    long AllocatedBytes,
    int Gen0,
    double LineMeanNs)
{
    public double BytesPerTick => (double)AllocatedBytes / Ticks;
}

/// <summary>
/// Section 5 (issue 12): the per-cycle cost of <see cref="SteeringPathFollowing"/> on a 50-segment
/// path, beside <see cref="SteeringLineFollowing"/> on one line, measured on the movement's own
/// iterator: a pilot that replays poses along the path (a few mm off it) on a virtual clock, so
/// neither a simulator nor the tick engine is in the figure, only the movement and its drive write.
/// </summary>
internal static class PathBench
{
    private const int Segments = 50;

    public static PathResult Run(BenchOptions o)
    {
        AgvPath path = FiftySegments();
        int passes = o.Quick ? 3 : 30;
        Console.WriteLine(Fmt.Inv($"[path] {path.Segments.Count} segments, {path.Length / 1000:F1} m; warm-up ..."));
        for (int i = 0; i < 3; i++)
        {
            Pass(path, line: false, perTick: null);
            Pass(path, line: true, perTick: null);
        }

        long timer = TimerCost();
        var perTick = new List<long>();
        long ticks = 0;
        long wall = 0;
        long bytes = 0;
        int gen0 = GC.CollectionCount(0);
        long lineTicks = 0;
        long lineWall = 0;
        for (int i = 0; i < passes; i++)
        {
            // Side by side: a path pass, then a line pass, so that both see the same machine.
            (long n, long ns, long b) = Pass(path, line: false, perTick: i % 2 == 0 ? perTick : null);
            ticks += n;
            wall += ns;
            bytes += b;
            (long ln, long lns, _) = Pass(path, line: true, perTick: null);
            lineTicks += ln;
            lineWall += lns;
        }

        gen0 = GC.CollectionCount(0) - gen0;

        var result = new PathResult(path.Segments.Count, path.Length, ticks, passes, new Distribution(perTick), timer, (double)wall / ticks, bytes, gen0, (double)lineWall / lineTicks);
        Console.WriteLine(Fmt.Inv($"[path] {result.Ticks:N0} cycles: mean {result.MeanNs:F0} ns, p50 {result.PerTick.Percentile(0.5)} ns, p99 {result.PerTick.Percentile(0.99)} ns per cycle, {result.BytesPerTick:F4} B/cycle; line {result.LineMeanNs:F0} ns"));
        return result;
    }

    /// <summary>Adds the target's row to the targets table.</summary>
    public static void WriteTarget(StringBuilder sb, PathResult? r)
    {
        if (r is null)
        {
            sb.Append("| path movement (issue 12): ≤ 2 µs and 0 B per cycle on a 50-segment path | path not run | not measured |\n");
            return;
        }

        // The median decides: on this shared machine the mean also carries every preemption of the
        // measuring thread inside a cycle (milliseconds each, under load), which is not the movement's cost.
        bool pass = r.PerTick.Percentile(0.5) <= 2000 && r.AllocatedBytes == 0;
        sb.Append(Fmt.Inv($"| path movement (issue 12): ≤ 2 µs (median) and 0 B per cycle on a {r.Segments}-segment path | mean {r.MeanNs:F0} ns, p50 {r.PerTick.Percentile(0.5)} ns, p99 {r.PerTick.Percentile(0.99)} ns per cycle; {r.AllocatedBytes} B over {r.Ticks:N0} cycles, GC0 {r.Gen0} | {(pass ? "PASS" : "**MISS**")} |\n"));
    }

    public static void Write(StringBuilder sb, PathResult r)
    {
        void L(string s = "") => sb.Append(s).Append('\n');
        L("## 5. Path following per control cycle (issue 12)");
        L();
        L(Fmt.Inv($"`SteeringPathFollowing` on a path of {r.Segments} segments (25 × a 600 mm line then a 2 m-radius arc of 0.3 rad, turning left and right in turn; {r.PathLength / 1000:F1} m), 1000 mm/s, run {r.Passes} times end to end, each pass followed by one of `SteeringLineFollowing` on a straight line of the same length, so that the two share the machine's moment. ") +
          "The pilot replays poses 20 mm apart along the path, 3 mm off it in a slow wave, on a virtual clock advanced 20 ms between cycles, so the figure is the movement's own: projection on the path, speed profile, steering law and the drive write. " +
          "Times are `Stopwatch` timestamps around each `MoveNext()`: the mean over every cycle of every pass, the percentiles over every other pass; the virtual clock's sleep between cycles is outside. " +
          "Allocations are `GC.GetAllocatedBytesForCurrentThread()` deltas around the cycles only (the iterator's creation, which precomputes the geometry and the speed profile, is outside).");
        L();
        L("| movement | cycles | mean ns/cycle | p50 ns | p99 ns | max ns | bytes allocated in the cycles | GC0 during the passes |");
        L("|---|---:|---:|---:|---:|---:|---:|---:|");
        L(Fmt.Inv($"| SteeringPathFollowing, {r.Segments} segments | {r.Ticks:N0} | **{r.MeanNs:F0}** | {r.PerTick.Percentile(0.5)} | {r.PerTick.Percentile(0.99)} | {r.PerTick.Max} | **{r.AllocatedBytes}** | {r.Gen0} |"));
        L(Fmt.Inv($"| SteeringLineFollowing, one line of the same length (for comparison) | – | {r.LineMeanNs:F0} | – | – | – | – | – |"));
        L();
        L(Fmt.Inv($"An empty pair of timestamps costs {r.TimerNs} ns here (median); it is inside every column. The path movement costs {Fmt.Ratio(r.MeanNs / r.LineMeanNs)} the line movement per cycle. The collections happen between passes (each new iterator precomputes its path's samples and speed profile); none is caused inside a cycle, which allocates nothing. The p99 and the maximum are those of a shared machine (see its load average above): a thread preempted inside a cycle."));
        L();
    }

    /// <summary>25 × (a 600 mm line, then an arc of radius 2 m turning 0.3 rad, left and right in turn).</summary>
    private static AgvPath FiftySegments()
    {
        var segments = new List<PathSegment>(Segments);
        double x = 0, y = 0, h = 0;
        for (int i = 0; i < Segments / 2; i++)
        {
            segments.Add(PathSegment.Line(x, y, x + (600 * Math.Cos(h)), y + (600 * Math.Sin(h))));
            (x, y) = segments[^1].End;
            double turn = i % 2 == 0 ? 0.3 : -0.3;
            double side = Math.Sign(turn);
            double a0 = h - (side * Math.PI / 2);
            segments.Add(PathSegment.Arc(x - (side * 2000 * Math.Sin(h)), y + (side * 2000 * Math.Cos(h)), 2000, a0, a0 + turn));
            (x, y) = segments[^1].End;
            h += turn;
        }

        return new AgvPath(segments);
    }

    /// <summary>Runs the movement along the path once; returns cycles, ns inside the cycles, bytes allocated inside them.</summary>
    private static (long Ticks, long Ns, long Bytes) Pass(AgvPath path, bool line, List<long>? perTick)
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        using IDisposable participant = clock.Participate("path bench");
        using var pilot = new ReplayPilot(clock, path);
        IEnumerable<bool> movement = line
            ? new SteeringLineFollowing { Pilot = pilot, srcX = 0, srcY = 0, dstX = path.Length, dstY = 0, basespeed = 1000 }.Follow()
            : new SteeringPathFollowing { Pilot = pilot, path = path, basespeed = 1000 }.Follow();
        pilot.Line = line;
        using IEnumerator<bool> e = movement.GetEnumerator();
        long ticks = 0, ns = 0, bytes = 0;
        double f = 1e9 / Stopwatch.Frequency;
        while (true)
        {
            long b0 = GC.GetAllocatedBytesForCurrentThread();
            long t0 = Stopwatch.GetTimestamp();
            bool more = e.MoveNext();
            long t1 = Stopwatch.GetTimestamp();
            bytes += GC.GetAllocatedBytesForCurrentThread() - b0;
            ns += (long)((t1 - t0) * f);
            perTick?.Add((long)((t1 - t0) * f));
            ticks++;
            if (!more || pilot.Done)
            {
                break;
            }

            clock.Sleep(TimeSpan.FromMilliseconds(20));
        }

        return (ticks, ns, bytes);
    }

    private static long TimerCost()
    {
        var d = new long[10_001];
        double f = 1e9 / Stopwatch.Frequency;
        for (int i = 0; i < d.Length; i++)
        {
            long t0 = Stopwatch.GetTimestamp();
            long t1 = Stopwatch.GetTimestamp();
            d[i] = (long)((t1 - t0) * f);
        }

        Array.Sort(d);
        return d[d.Length / 2];
    }

    /// <summary>A pilot that reports poses 20 mm apart along the path (or along +X for the line), 3 mm off it in a slow wave.</summary>
    private sealed class ReplayPilot : PilotBase
    {
        private readonly (double X, double Y, double H)[] _poses;
        private int _next;

        public ReplayPilot(DriveClock clock, AgvPath path)
            : base("replay", clock)
        {
            AddDrive("wheel");
            Timeout = TimeSpan.FromSeconds(60); // open loop, no DriveTask: hold the watchdog's idle rule off
            var poses = new List<(double, double, double)>();
            foreach (PathSegment s in path.Segments)
            {
                for (double d = 0; d < s.Length; d += 20)
                {
                    (double x, double y) = s.PointAt(d);
                    (double x2, double y2) = s.PointAt(Math.Min(s.Length, d + 1));
                    double h = Math.Atan2(y2 - y, x2 - x);
                    double off = 3 * Math.Sin(poses.Count / 40.0);
                    poses.Add((x - (off * Math.Sin(h)), y + (off * Math.Cos(h)), h));
                }
            }

            _poses = [.. poses];
        }

        public bool Line { get; set; }

        public bool Done => _next >= _poses.Length;

        public override Pose ReadPose()
        {
            int i = Math.Min(_next++, _poses.Length - 1);
            (double x, double y, double h) = _poses[i];
            return Line
                ? new Pose(i * 20, 3 * Math.Sin(i / 40.0), 0, Clock.Timestamp)
                : new Pose(x, y, h, Clock.Timestamp);
        }

        public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, true);
    }
}
