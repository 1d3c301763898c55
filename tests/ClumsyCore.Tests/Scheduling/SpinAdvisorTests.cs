namespace ClumsyCore.Tests.Scheduling;

/// <summary>The adaptive spin's advice: a high percentile of the wake-ups seen, plus a margin, within bounds.</summary>
public sealed class SpinAdvisorTests
{
    private static long Us(double us) => (long)(us * 1_000);

    /// <summary>Feeds <paramref name="count"/> wake-ups of <paramref name="overshootNs"/>; returns the last advice given (-1 if none).</summary>
    private static long Feed(SpinAdvisor advisor, int count, long overshootNs)
    {
        long last = -1;
        for (int i = 0; i < count; i++)
        {
            long advice = advisor.Observe(overshootNs);
            if (advice >= 0)
            {
                last = advice;
            }
        }

        return last;
    }

    [Fact]
    public void The_first_advice_comes_after_64_wake_ups_then_one_every_256()
    {
        var advisor = new SpinAdvisor(0, Us(2_000));
        for (int i = 1; i < SpinAdvisor.FirstAdviceAfter; i++)
        {
            Assert.Equal(-1, advisor.Observe(Us(30)));
        }

        Assert.True(advisor.Observe(Us(30)) > 0);
        for (int i = 1; i < SpinAdvisor.AdviceEvery; i++)
        {
            Assert.Equal(-1, advisor.Observe(Us(30)));
        }

        Assert.True(advisor.Observe(Us(30)) > 0);
    }

    [Fact]
    public void Steady_wake_ups_give_their_bucket_plus_the_margin_which_covers_them()
    {
        var advisor = new SpinAdvisor(0, Us(2_000));
        long advice = Feed(advisor, SpinAdvisor.FirstAdviceAfter, Us(30));

        Assert.Equal(SpinAdvisor.BucketUpperBound(Us(30)) + SpinAdvisor.MarginNs, advice);
        Assert.InRange(advice, Us(30) + SpinAdvisor.MarginNs, Us(30 * 1.19) + SpinAdvisor.MarginNs);
    }

    [Fact]
    public void A_wake_up_rarer_than_one_in_two_hundred_does_not_raise_the_spin()
    {
        var advisor = new SpinAdvisor(0, Us(2_000));
        Feed(advisor, SpinAdvisor.FirstAdviceAfter, Us(20));
        Feed(advisor, SpinAdvisor.AdviceEvery - 1, Us(20));

        long advice = advisor.Observe(Us(5_000)); // 1 of 288 in the histogram: beyond the 99.5th percentile

        Assert.Equal(SpinAdvisor.BucketUpperBound(Us(20)) + SpinAdvisor.MarginNs, advice);
    }

    [Fact]
    public void Late_wake_ups_more_often_than_one_in_two_hundred_raise_the_spin_to_cover_them()
    {
        var advisor = new SpinAdvisor(0, Us(2_000));
        Feed(advisor, SpinAdvisor.FirstAdviceAfter, Us(20));
        long advice = -1;
        for (int i = 0; i < SpinAdvisor.AdviceEvery; i++)
        {
            long a = advisor.Observe(i % 50 == 0 ? Us(400) : Us(20)); // 2 % of the wake-ups are 400 µs late
            advice = a >= 0 ? a : advice;
        }

        Assert.Equal(SpinAdvisor.BucketUpperBound(Us(400)) + SpinAdvisor.MarginNs, advice);
        Assert.True(advice >= Us(400));
    }

    [Fact]
    public void One_late_wake_up_among_the_first_64_is_beyond_the_quantile_and_the_first_advice_covers_it()
    {
        var advisor = new SpinAdvisor(0, Us(2_000));
        Feed(advisor, SpinAdvisor.FirstAdviceAfter - 1, Us(10));

        long advice = advisor.Observe(Us(400)); // 1 of 64 is 1.6 %, more than the 0.5 % the spin may leave late

        Assert.Equal(SpinAdvisor.BucketUpperBound(Us(400)) + SpinAdvisor.MarginNs, advice);
    }

    [Fact]
    public void The_advice_follows_the_host_down_once_a_bad_spell_has_passed()
    {
        var advisor = new SpinAdvisor(0, Us(2_000));
        long high = Feed(advisor, SpinAdvisor.FirstAdviceAfter, Us(300));
        Assert.True(high >= Us(300));

        long low = Feed(advisor, 8 * SpinAdvisor.AdviceEvery, Us(10)); // the old counts are halved at every advice

        Assert.Equal(SpinAdvisor.BucketUpperBound(Us(10)) + SpinAdvisor.MarginNs, low);
    }

    [Fact]
    public void The_advice_stays_within_its_bounds()
    {
        var capped = new SpinAdvisor(0, Us(400));
        Assert.Equal(Us(400), Feed(capped, SpinAdvisor.FirstAdviceAfter, Us(5_000)));

        var floored = new SpinAdvisor(Us(50), Us(400));
        Assert.Equal(Us(50), Feed(floored, SpinAdvisor.FirstAdviceAfter, 0));
    }

    [Theory]
    [InlineData(0)]
    [InlineData(1_000)]
    [InlineData(1_001)]
    [InlineData(7_777)]
    [InlineData(123_456)]
    [InlineData(999_999)]
    [InlineData(20_000_000)]
    public void A_bucket_bound_is_at_least_the_overshoot_and_at_most_a_quarter_octave_above(long ns)
    {
        long bound = SpinAdvisor.BucketUpperBound(ns);
        Assert.True(bound >= ns, $"{bound} < {ns}");
        Assert.True(bound <= Math.Max(1_000, (long)Math.Ceiling(ns * Math.Pow(2, 0.25))) + 1, $"{bound} is more than a quarter octave above {ns}");
    }

    [Fact]
    public void A_stall_longer_than_the_last_bucket_counts_in_the_last_bucket_and_the_advice_stays_within_its_bound()
    {
        long last = SpinAdvisor.BucketUpperBound(60_000_000); // just above the last bucket's 2^15.75 µs
        Assert.Equal(last, SpinAdvisor.BucketUpperBound(100_000_000));
        Assert.Equal(last, SpinAdvisor.BucketUpperBound(long.MaxValue));
        Assert.True(last >= 55_000_000 && last < 60_000_000, last.ToString(System.Globalization.CultureInfo.InvariantCulture));

        var advisor = new SpinAdvisor(0, Us(2_000));
        Assert.Equal(Us(2_000), Feed(advisor, SpinAdvisor.FirstAdviceAfter, 100_000_000)); // wake-ups 100 ms late: a stalled host
    }

    [Fact]
    public void Bad_bounds_are_refused()
    {
        Assert.Throws<ArgumentOutOfRangeException>(() => new SpinAdvisor(-1, 10));
        Assert.Throws<ArgumentOutOfRangeException>(() => new SpinAdvisor(10, 5));
    }
}
