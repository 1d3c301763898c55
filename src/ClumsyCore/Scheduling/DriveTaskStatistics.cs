namespace ClumsyCore;

/// <summary>A summary of a distribution of durations, in nanoseconds.</summary>
/// <param name="Count">Number of samples.</param>
/// <param name="MinNs">Smallest sample.</param>
/// <param name="MeanNs">Mean.</param>
/// <param name="P50Ns">Median (histogram estimate, within about 3 %).</param>
/// <param name="P99Ns">99th percentile (histogram estimate).</param>
/// <param name="P999Ns">99.9th percentile (histogram estimate).</param>
/// <param name="MaxNs">Largest sample.</param>
public readonly record struct LatencySummary(long Count, long MinNs, double MeanNs, long P50Ns, long P99Ns, long P999Ns, long MaxNs)
{
    /// <summary>Formats the summary in microseconds.</summary>
    /// <returns>A one-line summary.</returns>
    public override string ToString() => Count == 0
        ? "no samples"
        : $"min {MinNs / 1e3:F1} µs, mean {MeanNs / 1e3:F1} µs, p50 {P50Ns / 1e3:F1} µs, p99 {P99Ns / 1e3:F1} µs, p99.9 {P999Ns / 1e3:F1} µs, max {MaxNs / 1e3:F1} µs (n={Count})";
}

/// <summary>A snapshot of a DriveTask's tick statistics.</summary>
/// <param name="Ticks">Completed or attempted <c>MoveNext()</c> calls of the movement.</param>
/// <param name="Overruns">Ticks whose <c>MoveNext()</c> ended after the next tick's deadline.</param>
/// <param name="MissedSlots">Deadlines skipped because of overruns (no catch-up ticks are run).</param>
/// <param name="Lateness">Tick start minus its deadline <c>t0 + k·P</c>, for every tick but the first.</param>
/// <param name="MoveNextDuration">How long the movement's <c>MoveNext()</c> took.</param>
/// <param name="StartLatency">The first tick's lateness: from <c>WaitDriveTaskBegin</c> to the first <c>MoveNext()</c> (thread start included).</param>
/// <param name="Interval">The tick period P this task runs with.</param>
/// <param name="Priority">What the loop thread obtained from the operating system.</param>
/// <param name="ConditionPolls">Rounds in which the <c>DoUntil</c> conditions were polled.</param>
public readonly record struct DriveTaskStatistics(
    long Ticks,
    long Overruns,
    long MissedSlots,
    LatencySummary Lateness,
    LatencySummary MoveNextDuration,
    TimeSpan StartLatency,
    TimeSpan Interval,
    GrantedPriority Priority,
    long ConditionPolls)
{
    /// <summary>Formats the statistics on one line.</summary>
    /// <returns>A summary.</returns>
    public override string ToString() =>
        $"{Ticks} ticks at {Interval.TotalMilliseconds:0.###} ms, {Overruns} overruns ({MissedSlots} slots missed), lateness: {Lateness}; MoveNext: {MoveNextDuration}; priority {Priority}";
}

/// <summary>
/// A log-linear histogram of non-negative nanosecond values: exact below 32, then 32 buckets
/// per power of two (relative error under 3 %), up to about 2^40 ns (18 min). Fixed size; no
/// allocation after construction. Not thread-safe: the owner locks.
/// </summary>
internal sealed class LatencyHistogram
{
    /// <summary>Sub-buckets per power of two, as a shift.</summary>
    private const int SubBits = 5;

    /// <summary>Sub-buckets per power of two.</summary>
    private const int Sub = 1 << SubBits;

    /// <summary>The highest power of two tracked; larger values land in the last bucket.</summary>
    private const int MaxExponent = 40;

    /// <summary>Counts per bucket.</summary>
    private readonly int[] _counts = new int[((MaxExponent - SubBits + 1) * Sub) + Sub];

    /// <summary>Number of samples.</summary>
    private long _count;

    /// <summary>Sum of samples, for the mean.</summary>
    private double _sum;

    /// <summary>Smallest sample.</summary>
    private long _min = long.MaxValue;

    /// <summary>Largest sample.</summary>
    private long _max;

    /// <summary>Number of samples.</summary>
    public long Count => _count;

    /// <summary>Adds one sample (negative values count as 0).</summary>
    public void Record(long value)
    {
        if (value < 0)
        {
            value = 0;
        }

        _counts[IndexOf(value)]++;
        _count++;
        _sum += value;
        if (value < _min)
        {
            _min = value;
        }

        if (value > _max)
        {
            _max = value;
        }
    }

    /// <summary>Summarises the samples so far.</summary>
    public LatencySummary Summarize() => _count == 0
        ? default
        : new LatencySummary(_count, _min, _sum / _count, Percentile(0.50), Percentile(0.99), Percentile(0.999), _max);

    /// <summary>The value below which a fraction <paramref name="q"/> of samples lie (bucket midpoint, clamped to min/max).</summary>
    public long Percentile(double q)
    {
        if (_count == 0)
        {
            return 0;
        }

        long rank = Math.Max(1, (long)Math.Ceiling(q * _count));
        long seen = 0;
        for (int i = 0; i < _counts.Length; i++)
        {
            seen += _counts[i];
            if (seen >= rank)
            {
                (long lo, long hi) = BoundsOf(i);
                long mid = lo + ((hi - lo) / 2);
                return Math.Clamp(mid, _min, _max);
            }
        }

        return _max;
    }

    /// <summary>Copies the non-empty buckets as (lower bound ns, upper bound ns, count), for plots.</summary>
    public List<(long Lower, long Upper, int Count)> Buckets()
    {
        var list = new List<(long, long, int)>();
        for (int i = 0; i < _counts.Length; i++)
        {
            if (_counts[i] != 0)
            {
                (long lo, long hi) = BoundsOf(i);
                list.Add((lo, hi, _counts[i]));
            }
        }

        return list;
    }

    private static int IndexOf(long v)
    {
        if (v < Sub)
        {
            return (int)v;
        }

        int exp = 63 - (int)long.LeadingZeroCount(v);
        if (exp > MaxExponent)
        {
            return ((MaxExponent - SubBits + 1) * Sub) + Sub - 1;
        }

        int sub = (int)((v >> (exp - SubBits)) & (Sub - 1));
        return ((exp - SubBits + 1) * Sub) + sub;
    }

    private static (long Lower, long Upper) BoundsOf(int index)
    {
        if (index < Sub)
        {
            return (index, index);
        }

        int exp = (index / Sub) - 1 + SubBits;
        int sub = index % Sub;
        long lo = (1L << exp) + ((long)sub << (exp - SubBits));
        long width = 1L << (exp - SubBits);
        return (lo, lo + width - 1);
    }
}

/// <summary>Collects a DriveTask's tick statistics; written by the loop, read by anyone, under a lock.</summary>
internal sealed class TickRecorder
{
    /// <summary>Guards every field.</summary>
    private readonly Lock _lock = new();

    /// <summary>Lateness of every tick but the first.</summary>
    private readonly LatencyHistogram _lateness = new();

    /// <summary>MoveNext durations.</summary>
    private readonly LatencyHistogram _duration = new();

    /// <summary>The tick period in nanoseconds.</summary>
    private readonly long _periodNs;

    /// <summary>Ticks so far.</summary>
    private long _ticks;

    /// <summary>Overrunning ticks.</summary>
    private long _overruns;

    /// <summary>Slots skipped after overruns.</summary>
    private long _missed;

    /// <summary>The first tick's lateness.</summary>
    private long _startLatency;

    /// <summary>Condition polling rounds.</summary>
    private long _conditionPolls;

    /// <summary>The priority the loop thread obtained.</summary>
    private GrantedPriority _priority;

    public TickRecorder(long periodNs)
    {
        _periodNs = periodNs;
    }

    public void RecordTick(long tickIndex, long lateness, long duration)
    {
        lock (_lock)
        {
            _ticks++;
            if (tickIndex == 0)
            {
                _startLatency = lateness;
            }
            else
            {
                _lateness.Record(lateness);
            }

            _duration.Record(duration);
        }
    }

    public void RecordOverrun(long missedSlots)
    {
        lock (_lock)
        {
            _overruns++;
            _missed += missedSlots;
        }
    }

    public void RecordConditionPoll()
    {
        lock (_lock)
        {
            _conditionPolls++;
        }
    }

    public void SetPriority(GrantedPriority priority)
    {
        lock (_lock)
        {
            _priority = priority;
        }
    }

    public DriveTaskStatistics Snapshot()
    {
        lock (_lock)
        {
            return new DriveTaskStatistics(
                _ticks,
                _overruns,
                _missed,
                _lateness.Summarize(),
                _duration.Summarize(),
                DriveClock.ToTimeSpan(_startLatency),
                DriveClock.ToTimeSpan(_periodNs),
                _priority,
                _conditionPolls);
        }
    }

    /// <summary>Copies the lateness histogram's buckets.</summary>
    public List<(long Lower, long Upper, int Count)> LatenessBuckets()
    {
        lock (_lock)
        {
            return _lateness.Buckets();
        }
    }
}
