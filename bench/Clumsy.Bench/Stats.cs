using System.Diagnostics;
using System.Globalization;
using ClumsyCore;

namespace Clumsy.Bench;

/// <summary>Exact order statistics of a set of nanosecond samples.</summary>
internal sealed class Distribution
{
    private readonly long[] _sorted;

    public Distribution(IEnumerable<long> samples)
    {
        _sorted = samples.ToArray();
        Array.Sort(_sorted);
    }

    public int Count => _sorted.Length;

    public long Min => _sorted.Length == 0 ? 0 : _sorted[0];

    public long Max => _sorted.Length == 0 ? 0 : _sorted[^1];

    public double Mean => _sorted.Length == 0 ? 0 : _sorted.Average(x => (double)x);

    public ReadOnlySpan<long> Sorted => _sorted;

    /// <summary>The smallest sample with at least a fraction <paramref name="q"/> of samples at or below it.</summary>
    public long Percentile(double q)
    {
        if (_sorted.Length == 0)
        {
            return 0;
        }

        int rank = (int)Math.Ceiling(q * _sorted.Length);
        return _sorted[Math.Clamp(rank - 1, 0, _sorted.Length - 1)];
    }
}

/// <summary>A preallocated log of tick-start timestamps, written by the movement under test.</summary>
internal sealed class TickLog
{
    public TickLog(int capacity)
    {
        Times = new long[capacity];

        // Touch every page now, so page faults do not land inside the measured ticks.
        Array.Fill(Times, 1L);
        Array.Clear(Times);
    }

    public long[] Times { get; }

    public int Count { get; set; }

    /// <summary>
    /// The measured movement: a no-op iterator that records <see cref="DriveClock.RealTime"/>'s timestamp
    /// at each <c>MoveNext()</c>. It ends after <paramref name="ticks"/> ticks, or once the tick it has
    /// just recorded is <paramref name="durationNs"/> after the first (whichever comes first), so a loop
    /// that runs slow gets the same wall time as the others, with fewer ticks.
    /// </summary>
    public static IEnumerable<bool> Record(TickLog log, int ticks, long durationNs = long.MaxValue)
    {
        DriveClock clock = DriveClock.RealTime;
        long[] times = log.Times;
        while (true)
        {
            int n = log.Count;
            long now = clock.Timestamp;
            times[n] = now;
            log.Count = n + 1;
            if (n + 1 >= ticks || n + 1 >= times.Length || now - times[0] >= durationNs)
            {
                yield break;
            }

            yield return true;
        }
    }

    /// <summary>Like <see cref="Record"/>, but never ends by itself (stop the task); stops logging when the log is full.</summary>
    public static IEnumerable<bool> RecordForever(TickLog log)
    {
        DriveClock clock = DriveClock.RealTime;
        long[] times = log.Times;
        while (true)
        {
            int n = log.Count;
            if (n < times.Length)
            {
                times[n] = clock.Timestamp;
                log.Count = n + 1;
            }

            yield return true;
        }
    }

    /// <summary>
    /// Appends, for each tick in [<paramref name="from"/>, <paramref name="to"/>], its lateness against
    /// the deadline the engine gave it: deadline k+1 after tick k, or — when tick k ended past that
    /// deadline (an overrun) — the first slot at or after its end, in phase with t0 = <paramref name="origin"/>.
    /// The movement is a no-op, so a tick's end is taken as its start. Returns the slots skipped in the window.
    /// </summary>
    public long AddEngineLateness(long periodNs, long origin, List<long> into, long from = long.MinValue, long to = long.MaxValue)
    {
        long slot = 0;
        long skipped = 0;
        for (int i = 0; i < Count; i++)
        {
            if (i > 0)
            {
                long next = slot + 1;
                long prevEnd = Times[i - 1];
                if (prevEnd > origin + (next * periodNs))
                {
                    long s = ((prevEnd - origin) + periodNs - 1) / periodNs;
                    if (Times[i] >= from && Times[i] <= to)
                    {
                        skipped += s - next;
                    }

                    next = s;
                }

                slot = next;
            }

            if (i > 0 && Times[i] >= from && Times[i] <= to)
            {
                into.Add(Times[i] - (origin + (slot * periodNs)));
            }
        }

        return skipped;
    }

    /// <summary>
    /// Appends the lateness of each tick but the first against the ideal schedule <c>t0 + k·P</c>
    /// (t0 = <paramref name="origin"/>, else the first tick's timestamp; k = the tick's ordinal) to <paramref name="into"/>.
    /// </summary>
    public void AddLateness(long periodNs, List<long> into, long? origin = null)
    {
        if (Count == 0)
        {
            return;
        }

        long t0 = origin ?? Times[0];
        for (int k = 1; k < Count; k++)
        {
            into.Add(Times[k] - (t0 + (k * periodNs)));
        }
    }

    /// <summary>The span from the first to the last tick.</summary>
    public long SpanNs => Count < 2 ? 0 : Times[Count - 1] - Times[0];

    /// <summary>Slots of the ideal schedule that passed without a tick: floor((t_last − t0) / P) − (n − 1), t0 = <paramref name="origin"/> or the first tick.</summary>
    public long MissedSlots(long periodNs, long? origin = null) =>
        Count < 2 ? 0 : Math.Max(0, ((Times[Count - 1] - (origin ?? Times[0])) / periodNs) - (Count - 1));
}

/// <summary>Process-wide resource counters, read before and after a measured stretch.</summary>
internal readonly record struct ProcessSample(long WallNs, TimeSpan Cpu, int Gen0, int Gen1, int Gen2, long AllocatedBytes)
{
    public static ProcessSample Take()
    {
        using Process p = Process.GetCurrentProcess();
        return new ProcessSample(
            DriveClock.RealTime.Timestamp,
            p.TotalProcessorTime,
            GC.CollectionCount(0),
            GC.CollectionCount(1),
            GC.CollectionCount(2),
            GC.GetTotalAllocatedBytes(precise: false));
    }

    public static ProcessDelta operator -(ProcessSample b, ProcessSample a) =>
        new(b.WallNs - a.WallNs, b.Cpu - a.Cpu, b.Gen0 - a.Gen0, b.Gen1 - a.Gen1, b.Gen2 - a.Gen2, b.AllocatedBytes - a.AllocatedBytes);

    public static ProcessDelta Subtract(ProcessSample b, ProcessSample a) => b - a;
}

/// <summary>The difference of two <see cref="ProcessSample"/>s.</summary>
internal readonly record struct ProcessDelta(long WallNs, TimeSpan Cpu, int Gen0, int Gen1, int Gen2, long AllocatedBytes)
{
    public static ProcessDelta operator +(ProcessDelta a, ProcessDelta b) =>
        new(a.WallNs + b.WallNs, a.Cpu + b.Cpu, a.Gen0 + b.Gen0, a.Gen1 + b.Gen1, a.Gen2 + b.Gen2, a.AllocatedBytes + b.AllocatedBytes);

    public static ProcessDelta Add(ProcessDelta a, ProcessDelta b) => a + b;

    /// <summary>CPU time as a percentage of one core over the wall time.</summary>
    public double CpuPercentOfOneCore => WallNs <= 0 ? 0 : Cpu.Ticks * 100.0 / WallNs * 100.0;

    public string Gc => $"{Gen0}/{Gen1}/{Gen2}";
}

/// <summary>Number formatting for the tables.</summary>
internal static class Fmt
{
    private static readonly CultureInfo s_inv = CultureInfo.InvariantCulture;

    /// <summary>Nanoseconds as microseconds, with a precision that suits the size.</summary>
    public static string Us(double ns)
    {
        double us = ns / 1e3;
        double a = Math.Abs(us);
        return a >= 1000 ? us.ToString("N0", s_inv) : a >= 100 ? us.ToString("F0", s_inv) : a >= 10 ? us.ToString("F1", s_inv) : us.ToString("F2", s_inv);
    }

    public static string F(double v, int decimals) => v.ToString("F" + decimals.ToString(s_inv), s_inv);

    public static string N(long v) => v.ToString("N0", s_inv);

    public static string Ratio(double v) => double.IsFinite(v) ? v.ToString(v >= 100 ? "F0" : v >= 10 ? "F1" : "F2", s_inv) + "×" : "n/a";

    public static string Mb(long bytes) => (bytes / (1024.0 * 1024.0)).ToString("F1", s_inv);

    public static string Inv(FormattableString s) => s.ToString(s_inv);
}
