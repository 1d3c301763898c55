using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>Merges the tick statistics of several DriveTasks (counts added, lateness histograms merged bucket by bucket).</summary>
internal static class TickStatistics
{
    /// <summary>Merges the statistics of <paramref name="tasks"/>.</summary>
    /// <param name="tasks">The tasks (ended).</param>
    /// <returns>The merged statistics.</returns>
    public static TickSummary Merge(IReadOnlyList<DriveTask> tasks)
    {
        long ticks = 0;
        long overruns = 0;
        long missed = 0;
        long max = 0;
        long min = long.MaxValue;
        long moveNextMax = 0;
        var buckets = new SortedDictionary<(long Lower, long Upper), long>();
        foreach (DriveTask task in tasks)
        {
            DriveTaskStatistics s = task.Statistics;
            ticks += s.Ticks;
            overruns += s.Overruns;
            missed += s.MissedSlots;
            moveNextMax = Math.Max(moveNextMax, s.MoveNextDuration.MaxNs);
            if (s.Lateness.Count > 0)
            {
                max = Math.Max(max, s.Lateness.MaxNs);
                min = Math.Min(min, s.Lateness.MinNs);
            }

            foreach ((long lower, long upper, int count) in task.GetLatenessHistogram())
            {
                buckets[(lower, upper)] = buckets.GetValueOrDefault((lower, upper)) + count;
            }
        }

        (long LowerNs, long UpperNs, long Count)[] histogram = [.. buckets.Select(b => (b.Key.Lower, b.Key.Upper, b.Value))];
        return new TickSummary(
            tasks.Count,
            ticks,
            overruns,
            missed,
            Percentile(histogram, 0.50, min, max),
            Percentile(histogram, 0.99, min, max),
            max,
            moveNextMax,
            histogram);
    }

    /// <summary>The bucket midpoint at quantile <paramref name="q"/>, clamped to the true min and max (as the engine estimates it).</summary>
    private static long Percentile((long LowerNs, long UpperNs, long Count)[] histogram, double q, long min, long max)
    {
        long total = histogram.Sum(b => b.Count);
        if (total == 0)
        {
            return 0;
        }

        long rank = Math.Max(1, (long)Math.Ceiling(q * total));
        long seen = 0;
        foreach ((long lower, long upper, long count) in histogram)
        {
            seen += count;
            if (seen >= rank)
            {
                return Math.Clamp(lower + ((upper - lower) / 2), min, max);
            }
        }

        return max;
    }
}
