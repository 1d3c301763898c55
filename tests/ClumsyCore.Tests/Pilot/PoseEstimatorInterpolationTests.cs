namespace ClumsyCore.Tests.Pilot;

/// <summary>
/// <see cref="PoseEstimator"/> off the straight line along X: a fix between two odometry samples is
/// held against the odometry interpolated in X, Y and heading (the short way across ±π), and the
/// correction is a rigid motion, so with gain 1 the odometry pose of the fix's instant maps exactly
/// onto the fix, and any other odometry pose keeps its distance and bearing to it.
/// </summary>
public sealed class PoseEstimatorInterpolationTests
{
    private const long Ms = DriveClock.NanosecondsPerMillisecond;

    private static void AssertPose(Pose expected, Pose actual)
    {
        Assert.Equal(expected.X, actual.X, 9);
        Assert.Equal(expected.Y, actual.Y, 9);
        Assert.Equal(expected.Heading, actual.Heading, 9);
        Assert.Equal(expected.Timestamp, actual.Timestamp);
    }

    [Fact]
    public void AFixBetweenTwoSamples_IsHeldAgainstTheOdometryInterpolatedInEveryCoordinate()
    {
        var e = new PoseEstimator(gain: 1);
        e.AddOdometry(new Pose(0, 0, 0, 0));
        e.AddOdometry(new Pose(10, 20, 0.4, 10 * Ms));
        e.AddOdometry(new Pose(30, 40, 0.6, 20 * Ms));

        // At 5 ms the odometry was at (5, 10, 0.2); the map says the vehicle was at (1000, 2000, 1.2).
        var fix = new Pose(1000, 2000, 1.2, 5 * Ms);
        Assert.True(e.AddFix(fix));

        AssertPose(fix, e.Correct(new Pose(5, 10, 0.2, 5 * Ms)));

        // Rigid: the odometry pose at 20 ms, (25, 30) from (5, 10) and turned 0.4 further, is rotated by 1.0.
        double dx = 25, dy = 30;
        Pose later = e.Correct(new Pose(30, 40, 0.6, 20 * Ms));
        AssertPose(
            new Pose(1000 + (Math.Cos(1.0) * dx) - (Math.Sin(1.0) * dy), 2000 + (Math.Sin(1.0) * dx) + (Math.Cos(1.0) * dy), 1.6, 20 * Ms),
            later);
    }

    [Fact]
    public void AFixBetweenTwoSamplesAwayFromTheOrigin_IsHeldAgainstTheInterpolatedOdometry()
    {
        var e = new PoseEstimator(gain: 1);
        e.AddOdometry(new Pose(40, 100, 0.2, 0));
        e.AddOdometry(new Pose(60, 120, 0.4, 10 * Ms));

        var fix = new Pose(-70, 35, -0.5, 5 * Ms); // at 5 ms the odometry was at (50, 110, 0.3)
        Assert.True(e.AddFix(fix));

        AssertPose(fix, e.Correct(new Pose(50, 110, 0.3, 5 * Ms)));
    }

    [Fact]
    public void ALaterFix_MovesTheEstimateByTheGain_FromWhatTheCorrectionPredicted()
    {
        var e = new PoseEstimator(gain: 0.5);
        e.AddOdometry(new Pose(10, 20, 0.1, 0));
        e.AddOdometry(new Pose(30, 60, 0.3, 10 * Ms));
        Assert.True(e.AddFix(new Pose(500, -300, 1.0, 0))); // a map frame shifted and turned against the odometry's

        var odometry = new Pose(30, 60, 0.3, 10 * Ms);
        Pose predicted = e.Correct(odometry);
        Assert.True(e.AddFix(new Pose(predicted.X + 8, predicted.Y - 6, predicted.Heading + 0.02, 10 * Ms)));

        AssertPose(new Pose(predicted.X + 4, predicted.Y - 3, predicted.Heading + 0.01, 10 * Ms), e.Correct(odometry));
    }

    [Fact]
    public void TheHeadingIsInterpolatedTheShortWay_AcrossPi()
    {
        var e = new PoseEstimator(gain: 1);
        e.AddOdometry(new Pose(0, 0, Math.PI - 0.1, 0));
        e.AddOdometry(new Pose(0, 0, -Math.PI + 0.1, 10 * Ms)); // turned 0.2 rad left, across ±π

        Assert.True(e.AddFix(new Pose(0, 0, 1.0, 5 * Ms))); // at 5 ms the odometry faced π

        Assert.Equal(1.0, e.Correct(new Pose(0, 0, Math.PI, 5 * Ms)).Heading, 9);
        Assert.Equal(1.1, e.Correct(new Pose(0, 0, -Math.PI + 0.1, 10 * Ms)).Heading, 9);
    }

    [Fact]
    public void ALaterFix_IsCorrectedByTheGain_InARotatedFrame()
    {
        var e = new PoseEstimator(gain: 0.5);
        e.AddOdometry(new Pose(0, 0, 0, 0));
        e.AddOdometry(new Pose(100, 0, 0, 100 * Ms));
        Assert.True(e.AddFix(new Pose(0, 0, Math.PI / 2, 0))); // the map is the odometry turned by π/2

        // At 100 ms the estimate is (0, 100, π/2); the map says (20, 110, π/2 + 0.2): half of it is taken.
        Assert.True(e.AddFix(new Pose(20, 110, (Math.PI / 2) + 0.2, 100 * Ms)));

        AssertPose(new Pose(10, 105, (Math.PI / 2) + 0.1, 100 * Ms), e.Correct(new Pose(100, 0, 0, 100 * Ms)));
    }

    [Fact]
    public void AReplacedSample_IsTheOneInterpolatedFrom()
    {
        var e = new PoseEstimator(gain: 1);
        e.AddOdometry(new Pose(0, 0, 0, 0));
        e.AddOdometry(new Pose(10, 0, 0, 10 * Ms));
        e.AddOdometry(new Pose(12, 0, 0, 10 * Ms)); // replaces the sample at 10 ms

        Assert.True(e.AddFix(new Pose(106, 0, 0, 5 * Ms))); // odometry at 5 ms: 6, halfway to 12

        Assert.Equal(112, e.Correct(new Pose(12, 0, 0, 10 * Ms)).X, 9);
    }

    [Fact]
    public void AFixOlderThanAHistoryNotYetFull_IsHeldAgainstTheOldestSample_NotAnEmptySlot()
    {
        var e = new PoseEstimator(gain: 1, capacity: 8);
        e.AddOdometry(new Pose(100, 0, 0, 100 * Ms));
        e.AddOdometry(new Pose(110, 0, 0, 110 * Ms));
        e.AddOdometry(new Pose(120, 0, 0, 120 * Ms)); // 3 of 8 slots used

        Assert.True(e.AddFix(new Pose(150, 0, 0, 50 * Ms))); // before the history: against the sample at 100 ms

        Assert.Equal(170, e.Correct(new Pose(120, 0, 0, 120 * Ms)).X, 9);
    }

    [Fact]
    public void ANonFinitePose_IsRefusedWithItsCoordinatesInTheMessage()
    {
        var e = new PoseEstimator();
        e.AddOdometry(new Pose(0, 0, 0, 0));
        foreach (Pose bad in new[] { new Pose(0, double.NaN, 0, Ms), new Pose(0, 0, double.NegativeInfinity, Ms), new Pose(double.PositiveInfinity, 0, 0, Ms) })
        {
            var fix = Assert.Throws<ArgumentException>(() => e.AddFix(bad));
            Assert.Equal("fix", fix.ParamName);
            Assert.StartsWith($"PoseEstimator: the pose ({bad.X}, {bad.Y}, {bad.Heading}) must have finite coordinates and heading.", fix.Message, StringComparison.Ordinal);
            Assert.Equal("odometry", Assert.Throws<ArgumentException>(() => e.AddOdometry(bad)).ParamName);
        }

        Assert.False(e.HasFix);
    }
}
