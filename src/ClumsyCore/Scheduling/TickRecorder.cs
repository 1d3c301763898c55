namespace ClumsyCore;

/// <summary>
/// Collects a DriveTask's tick statistics. Ticks and overruns are written by the one thread that
/// runs the movement, without a lock (a lock per tick is a third of what a tick costs when
/// 10,000 tasks share a thread); condition polls by the thread that polls, atomically. Anyone may
/// read at any time: every value is read whole, and a snapshot taken while a tick is being recorded
/// may be one tick behind in some of its parts.
/// </summary>
[System.Runtime.InteropServices.StructLayout(System.Runtime.InteropServices.LayoutKind.Sequential)]
internal sealed class TickRecorder
{
    // Laid out in this order on purpose: what every tick writes (the tick count, then the lateness
    // counters and their first buckets) comes first.

    /// <summary>Ticks recorded here so far (not counting the zero ticks the task counts itself).</summary>
    private long _ticks;

    /// <summary>Lateness of every tick but the first (a mutable struct: never copy it).</summary>
    private LatencyHistogram _lateness;

    /// <summary>MoveNext durations (a mutable struct: never copy it).</summary>
    private LatencyHistogram _duration;

    /// <summary>The tick period in nanoseconds.</summary>
    private readonly long _periodNs;

    /// <summary>Overrunning ticks.</summary>
    private long _overruns;

    /// <summary>Slots skipped after overruns.</summary>
    private long _missed;

    /// <summary>The first tick's lateness.</summary>
    private long _startLatency;

    /// <summary>Condition polling rounds.</summary>
    private long _conditionPolls;

    /// <summary>The priority the loop thread obtained.</summary>
    private volatile GrantedPriority _priority;

    /// <param name="periodNs">The tick period.</param>
    /// <param name="preallocate">Allocate every bucket now (a real-time clock, whose samples are rarely below 32 ns), so ticks never allocate.</param>
    public TickRecorder(long periodNs, bool preallocate)
    {
        _periodNs = periodNs;
        if (preallocate)
        {
            _lateness.Preallocate();
            _duration.Preallocate();
        }
    }

    /// <summary>Records one tick; the movement's thread only.</summary>
    public void RecordTick(long tickIndex, long lateness, long duration)
    {
        if (tickIndex == 0)
        {
            Volatile.Write(ref _startLatency, lateness);
        }
        else
        {
            _lateness.Record(lateness);
        }

        _duration.Record(duration);
        Volatile.Write(ref _ticks, _ticks + 1);
    }

    /// <summary>Records an overrun; the movement's thread only.</summary>
    public void RecordOverrun(long missedSlots)
    {
        Volatile.Write(ref _missed, _missed + missedSlots);
        Volatile.Write(ref _overruns, _overruns + 1);
    }

    /// <summary>Records a round of condition polls; any thread.</summary>
    public void RecordConditionPoll() => Interlocked.Increment(ref _conditionPolls);

    /// <summary>Records the priority the thread running the movement obtained.</summary>
    public void SetPriority(GrantedPriority priority) => _priority = priority;

    /// <summary>Ticks recorded here so far (add the task's zero ticks for the total).</summary>
    public long Ticks => Volatile.Read(ref _ticks);

    /// <summary>The statistics so far.</summary>
    /// <param name="zeroTicks">
    /// Ticks after the first whose lateness and MoveNext duration were both 0 (or negative), which
    /// the task counts itself instead of recording them here (a tick on a virtual clock then touches
    /// none of the recorder's memory): added to the tick count and to both histograms as samples of 0.
    /// </param>
    public DriveTaskStatistics Snapshot(long zeroTicks = 0) => new(
        Volatile.Read(ref _ticks) + zeroTicks,
        Volatile.Read(ref _overruns),
        Volatile.Read(ref _missed),
        _lateness.Summarize(zeroTicks),
        _duration.Summarize(zeroTicks),
        DriveClock.ToTimeSpan(Volatile.Read(ref _startLatency)),
        DriveClock.ToTimeSpan(_periodNs),
        _priority,
        Interlocked.Read(ref _conditionPolls));

    /// <summary>Copies the lateness histogram's buckets, with <paramref name="zeroTicks"/> more samples of 0 (see <see cref="Snapshot"/>).</summary>
    public List<(long Lower, long Upper, int Count)> LatenessBuckets(long zeroTicks = 0) => _lateness.Buckets(zeroTicks);
}
