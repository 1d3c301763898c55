namespace ClumsyCore.Tests.Pilot;

/// <summary><see cref="PoseEstimator"/>: late fixes corrected against odometry of their own instant, smoothed by the gain.</summary>
public sealed class PoseEstimatorTests
{
    private const long Ms = DriveClock.NanosecondsPerMillisecond;

    /// <summary>Odometry of a vehicle driving along +X at 1 mm/ms, sampled every 10 ms from 0 to <paramref name="untilMs"/>.</summary>
    private static void DriveAlongX(PoseEstimator e, int untilMs, int fromMs = 0)
    {
        for (int t = fromMs; t <= untilMs; t += 10)
        {
            e.AddOdometry(new Pose(t, 0, 0, t * Ms));
        }
    }

    [Fact]
    public void BeforeAnyFix_TheEstimateIsTheOdometry()
    {
        var e = new PoseEstimator();
        Assert.False(e.HasFix);
        Assert.Equal(new Pose(3, 4, 0.5, 7), e.Correct(new Pose(3, 4, 0.5, 7)));
        Assert.Equal(Math.PI - 0.5, e.Correct(new Pose(0, 0, Math.PI - 0.5 + (4 * Math.PI), 0)).Heading, 9);
        Assert.False(e.AddFix(new Pose(1, 1, 0, 0))); // no odometry yet: nothing to correct against
    }

    [Fact]
    public void ALateFix_IsAppliedAtTheInstantItWasMeasured()
    {
        var e = new PoseEstimator(gain: 0.5);
        DriveAlongX(e, 100);

        // The localisation says: at 45 ms the vehicle was at (45 + 10, 2): the odometry is 10 mm short, 2 mm right.
        Assert.True(e.AddFix(new Pose(55, 2, 0, 45 * Ms)));
        Assert.True(e.HasFix);

        // The first fix is taken as it is (whatever the gain), and carried forward with the odometry.
        Pose now = e.Correct(new Pose(100, 0, 0, 100 * Ms));
        Assert.Equal(110, now.X, 9);
        Assert.Equal(2, now.Y, 9);
        Assert.Equal(100 * Ms, now.Timestamp);
    }

    [Fact]
    public void LaterFixes_CorrectByTheGain()
    {
        var e = new PoseEstimator(gain: 0.25);
        DriveAlongX(e, 200);
        e.AddFix(new Pose(50, 0, 0, 50 * Ms)); // agrees with odometry
        Assert.True(e.AddFix(new Pose(108, 0, 0.04, 100 * Ms))); // 8 mm ahead and 0.04 rad: a quarter is taken

        Pose at100 = e.Correct(new Pose(100, 0, 0, 100 * Ms));
        Assert.Equal(102, at100.X, 9);
        Assert.Equal(0, at100.Y, 9);
        Assert.Equal(0.01, at100.Heading, 9);

        // The rotation turns about the fix's point: 100 mm further along odometry, the heading error shows as Y.
        Pose at200 = e.Correct(new Pose(200, 0, 0, 200 * Ms));
        Assert.Equal(102 + (100 * Math.Cos(0.01)), at200.X, 9);
        Assert.Equal(100 * Math.Sin(0.01), at200.Y, 9);
    }

    [Fact]
    public void AnOdometryFrameRotatedAgainstTheMap_IsMappedOntoIt()
    {
        var e = new PoseEstimator(gain: 1);
        for (int t = 0; t <= 100; t += 10)
        {
            e.AddOdometry(new Pose(t, 0, 0, t * Ms)); // odometry: along its own X
        }

        // In the map the vehicle drives along +Y from (1000, 500), facing π/2.
        e.AddFix(new Pose(1000, 500 + 20, Math.PI / 2, 20 * Ms));
        Pose now = e.Correct(new Pose(100, 0, 0, 100 * Ms));
        Assert.Equal(1000, now.X, 9);
        Assert.Equal(600, now.Y, 9);
        Assert.Equal(Math.PI / 2, now.Heading, 9);
    }

    [Fact]
    public void HeadingsAcrossPi_AreCorrectedTheShortWay()
    {
        var e = new PoseEstimator(gain: 0.5);
        e.AddOdometry(new Pose(0, 0, Math.PI - 0.01, 0));
        e.AddFix(new Pose(0, 0, Math.PI - 0.01, 0));
        e.AddOdometry(new Pose(0, 0, Math.PI - 0.01, 10 * Ms));
        e.AddFix(new Pose(0, 0, -Math.PI + 0.01, 10 * Ms)); // 0.02 rad further on, across ±π
        double h = e.Correct(new Pose(0, 0, Math.PI - 0.01, 10 * Ms)).Heading;
        Assert.Equal(Math.PI, Math.Abs(h), 9); // half of 0.02: exactly at ±π
    }

    [Fact]
    public void AFixNotNewerThanTheLast_IsIgnored()
    {
        var e = new PoseEstimator(gain: 1);
        DriveAlongX(e, 100);
        Assert.True(e.AddFix(new Pose(60, 0, 0, 50 * Ms)));
        Assert.False(e.AddFix(new Pose(0, 500, 0, 50 * Ms)));
        Assert.False(e.AddFix(new Pose(0, 500, 0, 40 * Ms)));
        Assert.Equal(110, e.Correct(new Pose(100, 0, 0, 100 * Ms)).X, 9);
    }

    [Fact]
    public void AFixOlderThanTheHistory_IsCorrectedAgainstTheOldestSampleKept()
    {
        var e = new PoseEstimator(gain: 1, capacity: 4);
        DriveAlongX(e, 100); // keeps 70, 80, 90, 100
        e.AddFix(new Pose(75, 0, 0, 10 * Ms)); // measured at 10 ms: taken as if against the odometry at 70
        Assert.Equal(105, e.Correct(new Pose(100, 0, 0, 100 * Ms)).X, 9);

        e.AddFix(new Pose(210, 0, 0, 500 * Ms)); // newer than the history: against the newest sample
        Assert.Equal(210, e.Correct(new Pose(100, 0, 0, 500 * Ms)).X, 9);
    }

    [Fact]
    public void AnOdometrySampleNotNewerThanTheLast_ReplacesIt()
    {
        var e = new PoseEstimator(gain: 1);
        e.AddOdometry(new Pose(0, 0, 0, 0));
        e.AddOdometry(new Pose(10, 0, 0, 10 * Ms));
        e.AddOdometry(new Pose(12, 0, 0, 10 * Ms)); // same instant, better value
        e.AddOdometry(new Pose(20, 0, 0, 20 * Ms));
        e.AddFix(new Pose(12, 0, 0, 10 * Ms));
        Assert.Equal(20, e.Correct(new Pose(20, 0, 0, 20 * Ms)).X, 9); // the odometry at 10 ms was 12
    }

    [Fact]
    public void Reset_ForgetsHistoryAndCorrection()
    {
        var e = new PoseEstimator(gain: 1);
        DriveAlongX(e, 100);
        e.AddFix(new Pose(500, 500, 1, 100 * Ms));
        e.Reset();
        Assert.False(e.HasFix);
        Assert.Equal(new Pose(5, 6, 0.1, 1), e.Correct(new Pose(5, 6, 0.1, 1)));
        Assert.False(e.AddFix(new Pose(0, 0, 0, 200 * Ms)));
        e.AddOdometry(new Pose(0, 0, 0, 0)); // time may start again after a reset
        Assert.True(e.AddFix(new Pose(1, 0, 0, 0)));
    }

    [Theory]
    [InlineData(0)]
    [InlineData(-0.1)]
    [InlineData(1.01)]
    [InlineData(double.NaN)]
    public void AGainOutOfRange_IsRefusedByName(double gain)
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => new PoseEstimator(gain));
        Assert.Equal("gain", ex.ParamName);
        Assert.Contains("greater than 0 and at most 1", ex.Message, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData(1)]
    [InlineData(100_001)]
    public void ACapacityOutOfRange_IsRefused(int capacity) =>
        Assert.Equal("capacity", Assert.Throws<ArgumentOutOfRangeException>(() => new PoseEstimator(0.5, capacity)).ParamName);

    [Fact]
    public void NonFinitePoses_AreRefusedAndChangeNothing()
    {
        var e = new PoseEstimator(gain: 1);
        DriveAlongX(e, 100);
        e.AddFix(new Pose(110, 0, 0, 100 * Ms));
        Assert.Throws<ArgumentException>(() => e.AddFix(new Pose(double.NaN, 0, 0, 110 * Ms)));
        Assert.Throws<ArgumentException>(() => e.AddFix(new Pose(0, 0, double.PositiveInfinity, 110 * Ms)));
        var ex = Assert.Throws<ArgumentException>(() => e.AddOdometry(new Pose(0, double.NaN, 0, 110 * Ms)));
        Assert.Equal("odometry", ex.ParamName);
        Assert.Equal(110, e.Correct(new Pose(100, 0, 0, 100 * Ms)).X, 9);
        Assert.True(e.AddFix(new Pose(120, 0, 0, 100 * Ms + 1))); // still takes the next good fix
    }

    [Fact]
    public void SteadyUse_AllocatesNothing()
    {
        var e = new PoseEstimator();
        DriveAlongX(e, 100);
        long before = GC.GetAllocatedBytesForCurrentThread();
        for (int t = 110; t < 10_000; t += 10)
        {
            e.AddOdometry(new Pose(t, 0, 0, t * Ms));
            if (t % 80 == 0)
            {
                e.AddFix(new Pose(t - 40, 1, 0, (t - 40) * Ms));
            }

            _ = e.Correct(new Pose(t, 0, 0, t * Ms));
        }

        Assert.Equal(0, GC.GetAllocatedBytesForCurrentThread() - before);
    }
}
