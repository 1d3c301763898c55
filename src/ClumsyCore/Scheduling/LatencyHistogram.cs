namespace ClumsyCore;

/// <summary>
/// A log-linear histogram of non-negative nanosecond values: exact below 32, then 32 buckets
/// per power of two (relative error under 3 %), up to about 2^40 ns (18 min). Fixed size: at most
/// one allocation in its life (the buckets from 32 ns up, see below). One writer; readers on other
/// threads may read while it writes.
/// </summary>
/// <remarks>
/// A struct kept as a field of its owner (never copied): its counters and the 32 exact buckets
/// below 32 ns are inline, next to each other; the other buckets (4.6 KB) are an array allocated
/// by <see cref="Preallocate"/> or at the first sample of 32 ns or more. On a virtual clock, where
/// a tick's lateness and duration are 0, a task's statistics then stay a few hundred bytes, and
/// such a tick touches none of them (the task counts it beside its other per-tick fields; see
/// <see cref="TickRecorder.Snapshot"/>): most of what 10,000 tasks on one thread cost per tick is
/// memory traffic.
/// <para>Written by one thread without a lock; every counter is read and written whole (volatile
/// 64-bit accesses), so a reader on another thread never sees a torn value, only a summary that
/// may be one sample behind in some of its parts while a sample is being added.</para>
/// </remarks>
internal struct LatencyHistogram
{
    /// <summary>Sub-buckets per power of two, as a shift.</summary>
    private const int SubBits = 5;

    /// <summary>Sub-buckets per power of two.</summary>
    private const int Sub = 1 << SubBits;

    /// <summary>The highest power of two tracked; larger values land in the last bucket.</summary>
    private const int MaxExponent = 40;

    /// <summary>Number of buckets.</summary>
    private const int BucketCount = ((MaxExponent - SubBits + 1) * Sub) + Sub;

    /// <summary>Number of samples.</summary>
    private long _count;

    /// <summary>Sum of samples, for the mean.</summary>
    private double _sum;

    /// <summary>Smallest sample (meaningful once <see cref="_count"/> &gt; 0).</summary>
    private long _min;

    /// <summary>Largest sample.</summary>
    private long _max;

    /// <summary>The exact buckets 0 – 31 ns, inline (after the counters, so bucket 0 is next to them).</summary>
    private Small _small;

    /// <summary>The buckets from 32 ns up, or null until needed.</summary>
    private int[]? _large;

    /// <summary>Allocates the buckets from 32 ns up now, so that recording never allocates.</summary>
    public void Preallocate() => _large ??= new int[BucketCount - Sub];

    /// <summary>Number of samples.</summary>
    public readonly long Count => Volatile.Read(in _count);

    /// <summary>Adds one sample (negative values count as 0).</summary>
    public void Record(long value)
    {
        if (value <= 0)
        {
            RecordZero();
            return;
        }

        if (value < Sub)
        {
            _small[(int)value]++;
        }
        else
        {
            int[] large = _large ?? AllocateLarge();
            large[IndexOf(value) - Sub]++;
        }

        long n = _count;
        if (n == 0 || value < _min)
        {
            Volatile.Write(ref _min, value);
        }

        if (value > _max)
        {
            Volatile.Write(ref _max, value);
        }

        Volatile.Write(ref _sum, _sum + value);
        Volatile.Write(ref _count, n + 1);
    }

    /// <summary>Adds a sample of 0 (negative ones count as 0): the common case on a virtual clock, kept short.</summary>
    private void RecordZero()
    {
        _small[0]++;
        long n = _count;
        if (n == 0 || _min > 0)
        {
            Volatile.Write(ref _min, 0);
        }

        Volatile.Write(ref _count, n + 1);
    }

    /// <summary>Summarises the samples so far.</summary>
    /// <param name="zeros">Samples of 0 counted outside the histogram (see <see cref="TickRecorder"/>), added to it.</param>
    public readonly LatencySummary Summarize(long zeros = 0)
    {
        long counted = Volatile.Read(in _count);
        long n = counted + zeros;
        if (n == 0)
        {
            return default;
        }

        long min = zeros > 0 ? 0 : Volatile.Read(in _min);
        long max = counted == 0 ? 0 : Volatile.Read(in _max);
        double mean = Volatile.Read(in _sum) / n;
        return new LatencySummary(n, min, mean, Percentile(0.50, n, min, max, zeros), Percentile(0.99, n, min, max, zeros), Percentile(0.999, n, min, max, zeros), max);
    }

    /// <summary>The percentile among the first <paramref name="n"/> samples (a writer may be adding more), <paramref name="zeros"/> of them 0 and not in the buckets.</summary>
    private readonly long Percentile(double q, long n, long min, long max, long zeros)
    {
        long rank = Math.Max(1, (long)Math.Ceiling(q * n));
        long seen = zeros;
        int[]? large = Volatile.Read(in _large);
        for (int i = 0; i < BucketCount; i++)
        {
            seen += CountAt(i, large);
            if (seen >= rank)
            {
                (long lo, long hi) = BoundsOf(i);
                long mid = lo + ((hi - lo) / 2);
                return Math.Clamp(mid, min, Math.Max(min, max));
            }
        }

        return max;
    }

    /// <summary>Copies the non-empty buckets as (lower bound ns, upper bound ns, count), for plots.</summary>
    /// <param name="zeros">Samples of 0 counted outside the histogram, added to its first bucket.</param>
    public readonly List<(long Lower, long Upper, int Count)> Buckets(long zeros = 0)
    {
        var list = new List<(long, long, int)>();
        int[]? large = Volatile.Read(in _large);
        for (int i = 0; i < BucketCount; i++)
        {
            int c = CountAt(i, large) + (i == 0 ? (int)Math.Min(zeros, int.MaxValue - CountAt(0, large)) : 0);
            if (c != 0)
            {
                (long lo, long hi) = BoundsOf(i);
                list.Add((lo, hi, c));
            }
        }

        return list;
    }

    /// <summary>The count of bucket <paramref name="i"/>.</summary>
    private readonly int CountAt(int i, int[]? large) => i < Sub ? _small[i] : large is null ? 0 : large[i - Sub];

    /// <summary>Allocates the large buckets (once, on the writer's thread) and publishes them.</summary>
    private int[] AllocateLarge()
    {
        int[] large = new int[BucketCount - Sub];
        Volatile.Write(ref _large, large);
        return large;
    }

    /// <summary>The exact buckets below 32 ns, stored inline.</summary>
    [System.Runtime.CompilerServices.InlineArray(Sub)]
    private struct Small
    {
        /// <summary>The first element (the rest follow it).</summary>
        private int _element;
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
