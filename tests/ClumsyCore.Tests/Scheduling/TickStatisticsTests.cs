namespace ClumsyCore.Tests.Scheduling;

/// <summary>The lock-free tick statistics: exact small buckets, lazily allocated large ones, consistent summaries.</summary>
public sealed class TickStatisticsTests
{
    [Fact]
    public void Histogram_ZerosOnly_StaysSmallAndSummarisesToZero()
    {
        var h = default(LatencyHistogram);
        for (int i = 0; i < 1000; i++)
        {
            h.Record(i % 2 == 0 ? 0 : -5); // negative counts as 0
        }

        LatencySummary s = h.Summarize();

        Assert.Equal(new LatencySummary(1000, 0, 0, 0, 0, 0, 0), s);
        Assert.Equal([(0L, 0L, 1000)], h.Buckets());
    }

    [Fact]
    public void Histogram_SmallAndLargeValues_MinMaxMeanExactPercentilesWithin3Percent()
    {
        var h = default(LatencyHistogram);
        h.Record(0); // a zero first: the large buckets do not exist yet
        var values = new List<long> { 0 };
        for (long v = 1; v <= 100_000; v += 7)
        {
            h.Record(v); // crosses 32 ns: the large buckets are allocated on the way
            values.Add(v);
        }

        LatencySummary s = h.Summarize();
        values.Sort();

        Assert.Equal(values.Count, s.Count);
        Assert.Equal(0, s.MinNs);
        Assert.Equal(values[^1], s.MaxNs);
        Assert.Equal(values.Average(), s.MeanNs, 6);
        long exactP50 = values[(int)Math.Ceiling(0.5 * values.Count) - 1];
        long exactP99 = values[(int)Math.Ceiling(0.99 * values.Count) - 1];
        Assert.InRange(s.P50Ns, exactP50 * 0.97, exactP50 * 1.03);
        Assert.InRange(s.P99Ns, exactP99 * 0.97, exactP99 * 1.03);
        Assert.Equal(values.Count, h.Buckets().Sum(b => b.Count));
    }

    [Fact]
    public void Histogram_PositiveSamplesOnly_MinAndMaxAreTheSmallestAndLargestSample()
    {
        var h = default(LatencyHistogram);
        foreach (long v in new long[] { 500, 40, 7_000, 40, 900 })
        {
            h.Record(v);
        }

        LatencySummary s = h.Summarize();

        Assert.Equal(5, s.Count);
        Assert.Equal(40, s.MinNs); // not the 0 of an empty minimum
        Assert.Equal(7_000, s.MaxNs);
        Assert.Equal(8_480.0 / 5, s.MeanNs, 9);

        var single = default(LatencyHistogram);
        single.Record(123_456);
        Assert.Equal(123_456, single.Summarize().MinNs);
    }

    [Fact]
    public void Histogram_Preallocated_CountsTheSameAsLazy()
    {
        var lazy = default(LatencyHistogram);
        var eager = default(LatencyHistogram);
        eager.Preallocate();
        foreach (long v in new long[] { 5, 40, 40, 1_000, 123_456_789, 0, 31, 32 })
        {
            lazy.Record(v);
            eager.Record(v);
        }

        Assert.Equal(lazy.Summarize(), eager.Summarize());
        Assert.Equal(lazy.Buckets(), eager.Buckets());
    }

    [Fact]
    public void Recorder_ZeroTicksCountedByTheTask_AreAddedToTicksAndBothHistogramsAsZeros()
    {
        var r = new TickRecorder(1_000_000, preallocate: false);
        r.RecordTick(0, 500, 40); // the start: its lateness is the start latency
        for (long k = 1; k <= 9; k++)
        {
            r.RecordTick(k, 1_000, 100);
        }

        DriveTaskStatistics s = r.Snapshot(zeroTicks: 90);

        Assert.Equal(100, s.Ticks);
        Assert.Equal(99, s.Lateness.Count);
        Assert.Equal(0, s.Lateness.MinNs);
        Assert.Equal(0, s.Lateness.P50Ns);
        Assert.InRange(s.Lateness.P99Ns, 970, 1_030);
        Assert.Equal(1_000, s.Lateness.MaxNs);
        Assert.Equal(9_000.0 / 99, s.Lateness.MeanNs, 6);
        Assert.Equal(100, s.MoveNextDuration.Count);
        Assert.Equal(0, s.MoveNextDuration.MinNs);
        Assert.Equal(100, s.MoveNextDuration.MaxNs);
        Assert.Equal(TimeSpan.FromTicks(5), s.StartLatency);
        List<(long Lower, long Upper, int Count)> buckets = r.LatenessBuckets(zeroTicks: 90);
        Assert.Equal((0L, 0L, 90), buckets[0]);
        Assert.Equal(99, buckets.Sum(b => b.Count));

        // Only zeros: the summary is all zeros, not the empty histogram's defaults.
        var zerosOnly = new TickRecorder(1_000_000, preallocate: false);
        zerosOnly.RecordTick(0, 0, 0);
        Assert.Equal(new LatencySummary(7, 0, 0, 0, 0, 0, 0), zerosOnly.Snapshot(zeroTicks: 7).Lateness);
    }

    [Fact]
    public void VirtualTask_EveryTickAfterTheFirstIsAZeroTick_AndTheStatisticsStillCountThemAll()
    {
        var clock = DriveClock.CreateVirtual();
        using IDisposable _ = clock.Participate("test");
        IEnumerable<bool> M()
        {
            for (int k = 0; k < 49; k++)
            {
                yield return true;
            }
        }

        var task = DriveTask.WaitDriveTaskBegin(M(), new DriveTaskOptions { Clock = clock, Interval = TimeSpan.FromMilliseconds(10) });
        Assert.Equal(0, task.Wait());

        DriveTaskStatistics s = task.Statistics;
        Assert.Equal(50, s.Ticks);
        Assert.Equal(49, s.Lateness.Count);
        Assert.Equal(0, s.Lateness.MaxNs);
        Assert.Equal(50, s.MoveNextDuration.Count);
        Assert.Equal([(0L, 0L, 49)], task.GetLatenessHistogram());
    }

    [Fact]
    public void VirtualTask_StatisticsReadFromAnotherThreadWhileZeroTicksAreCounted_NeverGoBackwards()
    {
        const int ticks = 300_000;
        var clock = DriveClock.CreateVirtual();
        DriveTask task;
        using (clock.Participate("starter"))
        {
            task = DriveTask.WaitDriveTaskBegin(Ticks(ticks), new DriveTaskOptions { Clock = clock, Interval = TimeSpan.FromMilliseconds(1) });
        }

        // This thread does not take part in the clock: it reads while the loop runs at full speed.
        int reads = 0;
        long lastTicks = 0, lastSamples = 0;
        while (!task.IsCompleted)
        {
            DriveTaskStatistics s = task.Statistics;
            reads++;
            Assert.True(s.Ticks >= lastTicks, "ticks went backwards");
            Assert.True(s.Lateness.Count >= lastSamples, "lateness samples went backwards");
            Assert.InRange(s.Lateness.Count, 0, s.Ticks);
            Assert.Equal(0, s.Lateness.MaxNs);
            (lastTicks, lastSamples) = (s.Ticks, s.Lateness.Count);
        }

        Assert.Equal(0, task.Wait());
        DriveTaskStatistics end = task.Statistics;
        Assert.True(reads > 0);
        Assert.Equal(ticks, end.Ticks);
        Assert.Equal(ticks - 1, end.Lateness.Count);
        Assert.Equal(ticks, end.MoveNextDuration.Count);
    }

    private static IEnumerable<bool> Ticks(int n)
    {
        for (int k = 1; k < n; k++)
        {
            yield return true;
        }
    }

    [Fact]
    public void Recorder_ReadWhileWritten_SeesGrowingCountsAndNoTornSummary()
    {
        var r = new TickRecorder(1_000_000, preallocate: false);
        var writer = new Thread(() =>
        {
            for (long k = 0; k < 2_000_000; k++)
            {
                r.RecordTick(k, k % 3 == 0 ? 0 : 1_000 + (k % 50_000), 10 + (k % 100));
            }
        });
        writer.Start();

        int reads = 0;
        long lastTicks = 0, lastSamples = 0;
        while (writer.IsAlive)
        {
            DriveTaskStatistics s = r.Snapshot();
            reads++;
            Assert.True(s.Ticks >= lastTicks, "ticks went backwards");
            Assert.True(s.Lateness.Count >= lastSamples, "samples went backwards");
            (lastTicks, lastSamples) = (s.Ticks, s.Lateness.Count);
            if (s.Lateness.Count > 0)
            {
                Assert.InRange(s.Lateness.MaxNs, 0, 50_999);
                Assert.InRange(s.Lateness.MinNs, 0, s.Lateness.MaxNs);
                Assert.InRange(s.Lateness.P99Ns, s.Lateness.MinNs, s.Lateness.MaxNs);
                Assert.InRange(s.Lateness.MeanNs, 0, 50_999);
            }
        }

        writer.Join();
        DriveTaskStatistics end = r.Snapshot();
        Assert.True(reads > 0);
        Assert.Equal(2_000_000, end.Ticks);
        Assert.Equal(1_999_999, end.Lateness.Count); // tick 0's lateness is the start latency
        Assert.Equal(2_000_000, end.MoveNextDuration.Count);
        Assert.Equal(50_999, end.Lateness.MaxNs);
        Assert.Equal(109, end.MoveNextDuration.MaxNs);
    }

    [Fact]
    public void Histogram_AZeroAfterPositiveSamples_MakesTheMinimumZero()
    {
        var h = default(LatencyHistogram);
        h.Record(500);
        h.Record(40);
        h.Record(0);

        Assert.Equal(0, h.Summarize().MinNs);

        var negative = default(LatencyHistogram);
        negative.Record(7_000);
        negative.Record(-3); // counts as 0
        Assert.Equal(0, negative.Summarize().MinNs);
        Assert.Equal(7_000, negative.Summarize().MaxNs);
    }

    [Fact]
    public void Histogram_PercentilesOfExactSmallSamples_AreTheSamplesOfTheirRank()
    {
        var h = default(LatencyHistogram);
        foreach (long v in new long[] { 30, 10, 20 })
        {
            h.Record(v); // below 32 ns every bucket is one value
        }

        LatencySummary s = h.Summarize();

        Assert.Equal(20, s.P50Ns); // rank ceil(0.5 * 3) = 2
        Assert.Equal(30, s.P99Ns); // rank ceil(0.99 * 3) = 3
        Assert.Equal(30, s.P999Ns);
        Assert.Equal(10, s.MinNs);
        Assert.Equal(20.0, s.MeanNs, 9);
    }

    [Fact]
    public void Histogram_LargeSamples_LandInTheirLogLinearBucket_AndAPercentileIsItsMiddle()
    {
        var h = default(LatencyHistogram);
        foreach (long v in new long[] { 1_000, 1_500, 2_000 })
        {
            h.Record(v);
        }

        // 1,000 is in [512, 1024) in 32 steps of 16 ns: step 30, 992-1007; 1,500 and 2,000 in [1024, 2048) in steps of 32.
        Assert.Equal([(992L, 1_007L, 1), (1_472L, 1_503L, 1), (1_984L, 2_015L, 1)], h.Buckets());
        Assert.Equal(1_472 + ((1_503 - 1_472) / 2), h.Summarize().P50Ns);
    }

    [Fact]
    public void Histogram_SamplesFrom2To40NsUp_ShareTheLastBuckets_WithinTheTable()
    {
        var h = default(LatencyHistogram);
        h.Record(1L << 40); // the first bucket of the last power of two tracked
        h.Record(1L << 50); // beyond it (a 13-day stall): the very last bucket, not past the table
        h.Record(long.MaxValue);

        const long Width = 1L << 35;
        Assert.Equal([(1L << 40, (1L << 40) + Width - 1, 1), ((1L << 40) + (31 * Width), (1L << 41) - 1, 2)], h.Buckets());
        LatencySummary s = h.Summarize();
        Assert.Equal(3, s.Count);
        Assert.Equal(1L << 40, s.MinNs);
        Assert.Equal(long.MaxValue, s.MaxNs);
    }

    [Fact]
    public void Recorder_Preallocated_RecordsLargeSamplesWithoutAllocating_ALazyOneAllocatesAtTheFirst()
    {
        var warm = new TickRecorder(1_000_000, preallocate: true);
        warm.RecordTick(0, 5_000, 5_000);
        warm.RecordTick(1, 5_000, 5_000); // first calls out of the way

        var eager = new TickRecorder(1_000_000, preallocate: true);
        long before = GC.GetAllocatedBytesForCurrentThread();
        eager.RecordTick(0, 5_000, 5_000); // the first tick's MoveNext duration
        eager.RecordTick(1, 5_000, 5_000); // and the next one's lateness
        Assert.Equal(0, GC.GetAllocatedBytesForCurrentThread() - before);

        var lazy = new TickRecorder(1_000_000, preallocate: false);
        before = GC.GetAllocatedBytesForCurrentThread();
        lazy.RecordTick(0, 5_000, 5_000);
        lazy.RecordTick(1, 5_000, 5_000);
        Assert.True(GC.GetAllocatedBytesForCurrentThread() - before > 0, "a lazy recorder allocates its buckets from 32 ns up at its first such sample");
        Assert.Equal(eager.Snapshot(), lazy.Snapshot());
    }

    [Fact]
    public void Recorder_Overruns_CountsThemAndTheSlotsTheyMissed()
    {
        var r = new TickRecorder(1_000_000, preallocate: false);
        r.RecordOverrun(3);
        r.RecordOverrun(0);
        r.RecordOverrun(2);

        DriveTaskStatistics s = r.Snapshot();

        Assert.Equal(3, s.Overruns);
        Assert.Equal(5, s.MissedSlots);
    }

    [Fact]
    public void Histogram_Empty_SummarisesToNoSamples_WithAMeanOf0_NotNaN()
    {
        var h = default(LatencyHistogram);

        LatencySummary s = h.Summarize();

        Assert.Equal(default, s);
        Assert.Equal(0.0, s.MeanNs); // not 0 / 0
        Assert.Equal("no samples", s.ToString());
        Assert.Empty(h.Buckets());
    }

    [Fact]
    public void Histogram_PreallocatedAfterSamples_KeepsThem()
    {
        var h = default(LatencyHistogram);
        h.Record(1_000); // allocates the buckets from 32 ns up
        h.Record(5);

        h.Preallocate(); // already there: nothing to do, and nothing lost

        Assert.Equal([(5L, 5L, 1), (992L, 1_007L, 1)], h.Buckets());
        Assert.Equal(992 + ((1_007 - 992) / 2), h.Summarize().P99Ns); // the middle of the bucket of 1,000
    }
}
