namespace ClumsyCore;

/// <summary>
/// Advises how long a dedicated loop should spin before each deadline, from the wake-up lateness
/// actually observed on this host: how late the operating system woke the thread from its sleep
/// (the overshoot), in a histogram of recent wake-ups; the advice is a high percentile of it plus
/// a margin, within bounds.
/// </summary>
/// <remarks>
/// <para>A tick is late only when a wake-up overshoots by more than the spin, so a spin at the
/// <see cref="Quantile"/> of the overshoot leaves at most 1 − <see cref="Quantile"/> of the ticks to
/// the wake-ups: on a quiet host that is a few tens of microseconds of spin, on a noisy one a few
/// hundred, where a fixed 1 % of the interval was too little on one and too much on the other.</para>
/// <para>The first advice comes after <see cref="FirstAdviceAfter"/> wake-ups, then one every
/// <see cref="AdviceEvery"/>; after each, the counts are halved, so the advice follows the host as
/// its load changes, and one stall is forgotten in a few thousand ticks. Not thread-safe: the loop's
/// own thread alone uses it.</para>
/// </remarks>
internal sealed class SpinAdvisor
{
    /// <summary>The share of wake-ups the advised spin covers.</summary>
    public const double Quantile = 0.995;

    /// <summary>Wake-ups before the first advice.</summary>
    public const int FirstAdviceAfter = 64;

    /// <summary>Wake-ups between two advices.</summary>
    public const int AdviceEvery = 256;

    /// <summary>Added to the percentile: the time from a wake-up to the loop's first look at the clock.</summary>
    public const long MarginNs = 10_000;

    /// <summary>Histogram buckets: bucket i holds overshoots up to 1 µs · 2^(i/4) (quarter octaves, 1 µs to ~55 ms).</summary>
    private const int Buckets = 64;

    /// <summary>The upper bound of each bucket, in nanoseconds.</summary>
    private static readonly long[] s_upper = MakeUpperBounds();

    /// <summary>The counts.</summary>
    private readonly int[] _counts = new int[Buckets];

    /// <summary>The least spin advised, ns.</summary>
    private readonly long _minNs;

    /// <summary>The most spin advised, ns.</summary>
    private readonly long _maxNs;

    /// <summary>The samples in the histogram.</summary>
    private int _samples;

    /// <summary>The samples until the next advice.</summary>
    private int _untilAdvice = FirstAdviceAfter;

    /// <summary>Creates an advisor whose advice stays within [<paramref name="minNs"/>, <paramref name="maxNs"/>].</summary>
    /// <param name="minNs">The least spin, ns (0 or more).</param>
    /// <param name="maxNs">The most spin, ns (at least <paramref name="minNs"/>).</param>
    public SpinAdvisor(long minNs, long maxNs)
    {
        ArgumentOutOfRangeException.ThrowIfNegative(minNs);
        ArgumentOutOfRangeException.ThrowIfLessThan(maxNs, minNs);
        _minNs = minNs;
        _maxNs = maxNs;
    }

    /// <summary>The upper bound of the bucket an overshoot of <paramref name="ns"/> falls in.</summary>
    /// <param name="ns">An overshoot, ns.</param>
    /// <returns>The bucket's upper bound, ns.</returns>
    public static long BucketUpperBound(long ns) => s_upper[BucketOf(ns)];

    /// <summary>Records one wake-up's overshoot; returns a new advice when one is due, else -1.</summary>
    /// <param name="overshootNs">How late the thread woke from its sleep, ns (negative counts as 0).</param>
    /// <returns>The advised spin in ns, or -1.</returns>
    public long Observe(long overshootNs)
    {
        _counts[BucketOf(overshootNs)]++;
        _samples++;
        if (--_untilAdvice > 0)
        {
            return -1;
        }

        _untilAdvice = AdviceEvery;
        long advice = Advise();
        Decay();
        return advice;
    }

    /// <summary>The quantile's bucket bound plus the margin, within the bounds.</summary>
    private long Advise()
    {
        long rank = (long)Math.Ceiling(Quantile * _samples);
        long seen = 0;
        long percentile = s_upper[Buckets - 1];
        for (int i = 0; i < Buckets; i++)
        {
            seen += _counts[i];
            if (seen >= rank)
            {
                percentile = s_upper[i];
                break;
            }
        }

        return Math.Clamp(percentile + MarginNs, _minNs, _maxNs);
    }

    /// <summary>Halves every count, so older wake-ups weigh less.</summary>
    private void Decay()
    {
        _samples = 0;
        for (int i = 0; i < Buckets; i++)
        {
            _counts[i] >>= 1;
            _samples += _counts[i];
        }
    }

    private static int BucketOf(long ns)
    {
        if (ns <= 1_000)
        {
            return 0;
        }

        int i = (int)Math.Ceiling(4 * Math.Log2(ns / 1_000.0));
        return Math.Min(i, Buckets - 1);
    }

    private static long[] MakeUpperBounds()
    {
        long[] upper = new long[Buckets];
        for (int i = 0; i < Buckets; i++)
        {
            upper[i] = (long)Math.Ceiling(1_000 * Math.Pow(2, i / 4.0));
        }

        return upper;
    }
}
