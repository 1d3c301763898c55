namespace ClumsyCore;

/// <summary>
/// How long one dedicated loop spins before each deadline instead of sleeping: a fixed spin (its
/// options' or its clock's), or the adaptive default, granted within a process-wide budget.
/// </summary>
/// <remarks>
/// <para><b>The default</b> starts at the spin last advised to any loop of the process (the host's
/// wake-ups do not depend on which loop sleeps), or at 1 % of the interval (at most 200 µs) before the
/// first advice; then a <see cref="SpinAdvisor"/> follows the wake-up overshoot this loop observes,
/// at most 2.5 % of the interval and 2 ms.</para>
/// <para><b>The budget.</b> The default spins of all running loops together may cost at most
/// <see cref="BudgetPpm"/> (10 % of one core): a loop started when it is used up starts without a
/// spin (its first advice then takes what has come free), an advice to spin longer takes only what
/// is left, and an advice to spin less, or the loop's end, gives share back at once. A few loops spin; a thousand do not each burn a core.</para>
/// <para>Threads: <see cref="Observe"/> and <see cref="Apply"/> from the loop's thread only; <see cref="Ns"/> from any.</para>
/// </remarks>
internal sealed class LoopSpin
{
    /// <summary>What the default spins of all running loops may cost together: 10 % of one core, in millionths.</summary>
    public const long BudgetPpm = 100_000;

    /// <summary>The longest start value of a default spin.</summary>
    private static readonly TimeSpan s_maxStart = TimeSpan.FromMicroseconds(200);

    /// <summary>The share of a core the default spins of the running loops cost now, in millionths.</summary>
    private static long s_inUsePpm;

    /// <summary>See <see cref="LastAdviceNs"/>.</summary>
    private static long s_lastAdviceNs;

    /// <summary>The loop's period, ns.</summary>
    private readonly long _periodNs;

    /// <summary>The default spin's start value, ns; 0 for a fixed spin.</summary>
    private readonly long _startNs;

    /// <summary>Adapts a default spin; null for a fixed one.</summary>
    private readonly SpinAdvisor? _advisor;

    /// <summary>The spin now, ns.</summary>
    private long _ns;

    /// <summary>The share of a core, in millionths, this loop's default spin holds in the budget.</summary>
    private long _sharePpm;

    private LoopSpin(long periodNs, long fixedNs, long startNs, SpinAdvisor? advisor)
    {
        _periodNs = periodNs;
        _ns = fixedNs;
        _startNs = startNs;
        _advisor = advisor;
    }

    /// <summary>Whether default spins adapt to the wake-ups observed (off only in the budget's own tests).</summary>
    internal static bool Adaptive { get; set; } = true;

    /// <summary>The last spin advised to any loop of the process, ns (0 before the first).</summary>
    internal static long LastAdviceNs
    {
        get => Volatile.Read(ref s_lastAdviceNs);
        set => Volatile.Write(ref s_lastAdviceNs, value);
    }

    /// <summary>The share of a core the default spins of the running loops cost now, in millionths.</summary>
    internal static long InUsePpm => Volatile.Read(ref s_inUsePpm);

    /// <summary>The spin now, ns (0 until a default spin is granted).</summary>
    public long Ns => Volatile.Read(ref _ns);

    /// <summary>A fixed spin of <paramref name="spin"/>.</summary>
    /// <param name="spin">The spin.</param>
    /// <param name="interval">The loop's interval.</param>
    /// <returns>The spin.</returns>
    public static LoopSpin Fixed(TimeSpan spin, TimeSpan interval) => new(DriveClock.ToNanoseconds(interval), DriveClock.ToNanoseconds(spin), 0, null);

    /// <summary>The adaptive default for a loop of <paramref name="interval"/>; nothing is granted until <see cref="Take"/>.</summary>
    /// <param name="interval">The loop's interval.</param>
    /// <returns>The spin.</returns>
    public static LoopSpin Default(TimeSpan interval)
    {
        long maxNs = DriveClock.ToNanoseconds(interval / 40 < TimeSpan.FromMilliseconds(2) ? interval / 40 : TimeSpan.FromMilliseconds(2));
        long remembered = Adaptive ? LastAdviceNs : 0;
        TimeSpan onePercent = interval / 100;
        long startNs = remembered > 0 ? Math.Min(remembered, maxNs) : DriveClock.ToNanoseconds(onePercent < s_maxStart ? onePercent : s_maxStart);
        return new(DriveClock.ToNanoseconds(interval), 0, startNs, new SpinAdvisor(0, maxNs));
    }

    /// <summary>Grants a default spin its start value if the budget has room for it; a fixed spin needs nothing.</summary>
    public void Take()
    {
        if (_startNs == 0)
        {
            return;
        }

        long share = Math.Max(1, _startNs * 1_000_000 / _periodNs);
        long current = Volatile.Read(ref s_inUsePpm);
        while (current + share <= BudgetPpm)
        {
            long seen = Interlocked.CompareExchange(ref s_inUsePpm, current + share, current);
            if (seen == current)
            {
                Volatile.Write(ref _sharePpm, share);
                Volatile.Write(ref _ns, _startNs);
                return;
            }

            current = seen;
        }
    }

    /// <summary>Gives the default spin's share back (once), when the loop ends.</summary>
    public void Return()
    {
        long share = Interlocked.Exchange(ref _sharePpm, 0);
        if (share != 0)
        {
            Interlocked.Add(ref s_inUsePpm, -share);
        }
    }

    /// <summary>A wake-up of the loop was <paramref name="overshootNs"/> late: adapt a default spin when advice is due.</summary>
    /// <param name="overshootNs">The overshoot, ns.</param>
    public void Observe(long overshootNs)
    {
        if (_advisor is null || !Adaptive)
        {
            return;
        }

        long advice = _advisor.Observe(overshootNs);
        if (advice >= 0)
        {
            LastAdviceNs = advice;
            Apply(advice);
        }
    }

    /// <summary>
    /// Sets a default spin to <paramref name="spinNs"/> within the budget: a smaller spin gives share
    /// back at once; a larger one takes what the budget has left, and no more.
    /// </summary>
    /// <param name="spinNs">The advised spin, ns.</param>
    public void Apply(long spinNs)
    {
        long wanted = Math.Max(1, spinNs * 1_000_000 / _periodNs);
        long held = Volatile.Read(ref _sharePpm);
        if (wanted <= held)
        {
            Interlocked.Add(ref s_inUsePpm, wanted - held);
            Volatile.Write(ref _sharePpm, wanted);
            Volatile.Write(ref _ns, spinNs);
            return;
        }

        long current = Volatile.Read(ref s_inUsePpm);
        while (true)
        {
            long grant = Math.Min(wanted - held, BudgetPpm - current);
            if (grant <= 0)
            {
                return; // the budget is used up: keep the spin held
            }

            long seen = Interlocked.CompareExchange(ref s_inUsePpm, current + grant, current);
            if (seen == current)
            {
                Volatile.Write(ref _sharePpm, held + grant);
                Volatile.Write(ref _ns, grant == wanted - held ? spinNs : (held + grant) * _periodNs / 1_000_000);
                return;
            }

            current = seen;
        }
    }
}
