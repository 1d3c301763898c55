using ClumsyCore;
using Xunit.Abstractions;

namespace Clumsy.Sim.Tests;

/// <summary>
/// The simulator's plant-like imperfections, one at a time, open loop in virtual time: the
/// localisation's rate, latency and jumps, the odometry and its fusion, sideslip and backlash.
/// </summary>
public sealed class RealismTests(ITestOutputHelper output)
{
    /// <summary>Ideal but for the localisation's rate and latency (no noise, no jumps).</summary>
    private static readonly SimulatedVehicleOptions s_lateLocalization = SimulatedVehicleOptions.Ideal with
    {
        LocalizationRate = 12.5,
        LocalizationLatency = 40,
        OdometryFusionGain = 0,
    };

    [Fact]
    public void Defaults_AreThePlantTheIssueDescribes()
    {
        SimulatedVehicleOptions d = SimulatedVehicleOptions.Default;
        Assert.Equal(12.5, d.LocalizationRate);
        Assert.Equal(40, d.LocalizationLatency);
        Assert.InRange(d.LocalizationJump, 1, 9.99);
        Assert.InRange(d.LocalizationJumpProbability, 0.001, 0.1);
        Assert.True(d.LateralSlip > 0);
        Assert.True(d.SteeringBacklash > 0);
        Assert.Equal(2, d.PoseNoise);
        Assert.Empty(d.Validate());
        Assert.Empty(SimulatedVehicleOptions.Ideal.Validate());
    }

    [Fact]
    public void Localization_ReportsAt12_5Hz_WhatWasTrue40msEarlier()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, s_lateLocalization);
        using var rec = new TrajectoryRecorder(v, Sim.Ms(1));
        v.DObject.Set(800, 0.2);
        long start = clock.Timestamp;

        var changes = new List<(long At, Pose Fix)>();
        Pose last = v.ReadLocalization();
        for (int ms = 1; ms <= 2000; ms++)
        {
            clock.Sleep(Sim.Ms(1));
            Pose fix = v.ReadLocalization();
            if (fix != last)
            {
                changes.Add((clock.Timestamp - start, fix));
                last = fix;
            }
        }

        rec.Dispose();
        Assert.Equal(25, changes.Count); // 2 s at 12.5 Hz
        for (int i = 0; i < changes.Count; i++)
        {
            (long at, Pose fix) = changes[i];
            Assert.Equal((i + 1) * 80 * DriveClock.NanosecondsPerMillisecond, at); // reported on the 80 ms grid
            Assert.Equal(at - (40 * DriveClock.NanosecondsPerMillisecond), fix.Timestamp - start); // measured 40 ms before
            SimulatedVehicleState then = rec.Samples.Single(s => s.Timestamp == fix.Timestamp);
            Assert.Equal(then.X, fix.X, 9);
            Assert.Equal(then.Y, fix.Y, 9);
        }

        // And with fusion off, that stale fix is what the movements steer on.
        Assert.Equal(v.ReadLocalization(), v.ReadPose());
    }

    [Fact]
    public void Fusion_UndoesTheLatency_TheRawFixIsOneSpeedTimesTheLatencyBehind()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, s_lateLocalization with { OdometryFusionGain = 0.5, OdometryError = 0.002 });
        v.DObject.Set(1000, 0.3);
        double worstFused = 0;
        double worstRaw = 0;
        for (int tick = 0; tick < 150; tick++)
        {
            clock.Sleep(Sim.Ms(20));
            if (tick < 50)
            {
                continue; // up to speed first
            }

            Pose truth = v.TruePose;
            Pose fused = v.ReadPose();
            Pose raw = v.ReadLocalization();
            Assert.Equal(clock.Timestamp, fused.Timestamp);
            worstFused = Math.Max(worstFused, Distance(truth, fused));
            worstRaw = Math.Max(worstRaw, Distance(truth, raw));
        }

        output.WriteLine($"at 1000 mm/s in a curve: fused pose within {worstFused:0.000} mm of the truth, the raw fix up to {worstRaw:0.0} mm behind");
        Assert.True(worstRaw > 40, $"the raw fix should lag by latency + up to one period: {worstRaw:0.0} mm");
        Assert.True(worstFused < 1, $"fused pose {worstFused:0.000} mm from the truth");
    }

    [Fact]
    public void Jump_MovesTheFixByTheConfiguredDistance_AndTheFusedPoseFollowsItGradually()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, s_lateLocalization with { LocalizationJumpProbability = 1, LocalizationJump = 5, OdometryFusionGain = 0.5 });
        using var rec = new TrajectoryRecorder(v, Sim.Ms(1));
        clock.Sleep(Sim.Ms(100)); // standing still: the first fix (at 80 ms) already jumped
        Pose fix = v.ReadLocalization();
        SimulatedVehicleState then = rec.Samples.Single(s => s.Timestamp == fix.Timestamp);
        Assert.Equal(5, Math.Sqrt(((fix.X - then.X) * (fix.X - then.X)) + ((fix.Y - then.Y) * (fix.Y - then.Y))), 9);

        // The fused pose moved half-way towards the first jumped fix, not all the way.
        Pose fused = v.ReadPose();
        Assert.Equal(2.5, Distance(v.TruePose, fused), 6);
    }

    [Fact]
    public void Slip_WidensTheCircle_AndTheOdometryDoesNotSeeIt()
    {
        double Radius(double slip, bool odometry)
        {
            var clock = DriveClock.CreateVirtual();
            using var p = clock.Participate("test");
            using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { LateralSlip = slip, SpeedLag = 0, SteeringLag = 0, MaxSteeringRate = 100 });
            v.DObject.Set(1000, Math.Atan(1000.0 / 1500)); // kinematic radius 1500 mm
            clock.Sleep(Sim.Ms(200));
            var points = new List<(double X, double Y)>();
            for (int i = 0; i < 40; i++)
            {
                clock.Sleep(Sim.Ms(100));
                Pose q = odometry ? v.ReadOdometry() : v.TruePose;
                points.Add((q.X, q.Y));
            }

            return FitRadius(points);
        }

        double kinematic = Radius(0, odometry: false);
        double slipping = Radius(1, odometry: false);
        double odometryOfSlipping = Radius(1, odometry: true);
        output.WriteLine($"radius: kinematic {kinematic:0.0} mm, slipping {slipping:0.0} mm, its odometry {odometryOfSlipping:0.0} mm");
        Assert.Equal(1500, kinematic, 0.5);
        Assert.True(slipping > kinematic + 5, $"slip should widen the circle: {slipping:0.0} mm");
        Assert.Equal(kinematic, odometryOfSlipping, 0.5);
    }

    [Fact]
    public void Backlash_TheWheelLagsTheMotorByHalfThePlay_WhenTheSteeringReverses()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { SteeringBacklash = 0.02, SteeringLag = 0 });
        v.DObject.Set(0, 0.3);
        clock.Sleep(Sim.Ms(500));
        Assert.Equal(0.3, v.ReadSteeringAngle(), 9); // the encoder: on the motor
        Assert.Equal(0.29, v.ActualSteeringAngle, 9); // the wheel: dragged, half the play behind

        v.DObject.Set(0, 0.295); // back within the play: the wheel does not move
        clock.Sleep(Sim.Ms(500));
        Assert.Equal(0.295, v.ReadSteeringAngle(), 9);
        Assert.Equal(0.29, v.ActualSteeringAngle, 9);

        v.DObject.Set(0, 0);
        clock.Sleep(Sim.Ms(500));
        Assert.Equal(0.01, v.ActualSteeringAngle, 9);
    }

    [Fact]
    public void OdometryError_ReadsThatMuchLong()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { OdometryError = 0.01 });
        v.DObject.Set(500, 0);
        clock.Sleep(Sim.Ms(4000));
        Assert.Equal(v.TruePose.X * 1.01, v.ReadOdometry().X, 6);
        Assert.Equal(0, v.ReadOdometry().Y, 9);
    }

    [Fact]
    public void Localization_DoesNotDependOnWhoReadsWhen()
    {
        Pose[] Run(int readEveryMs)
        {
            var clock = DriveClock.CreateVirtual();
            using var p = clock.Participate("test");
            using var v = OpenLoop(clock, SimulatedVehicleOptions.Default with { Seed = 7 });
            var samples = new List<Pose>();
            v.DObject.Set(700, 0.1);
            for (int ms = readEveryMs; ms <= 3000; ms += readEveryMs)
            {
                clock.Sleep(Sim.Ms(readEveryMs));
                v.ReadLocalization();
                if (ms % 100 == 0)
                {
                    samples.Add(v.ReadPose());
                }
            }

            v.DObject.Set(0, 0);
            clock.Sleep(Sim.Ms(2000)); // and a rest, which the physics skips over
            samples.Add(v.ReadPose());
            samples.Add(v.ReadLocalization());
            return [.. samples];
        }

        Assert.Equal(Run(100), Run(1));
        Assert.Equal(Run(100), Run(50));
    }

    [Theory]
    [InlineData(1000, 40)]
    [InlineData(25, 100)]
    [InlineData(10, 0)]
    public void Localization_AnyRateAndLatency_ReportsEachFixOnceAndInOrder(double rateHz, double latencyMs)
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, s_lateLocalization with { LocalizationRate = rateHz, LocalizationLatency = latencyMs });
        v.DObject.Set(500, 0);
        long start = clock.Timestamp;
        long lastStamp = long.MinValue;
        int fixes = 0;
        for (int ms = 1; ms <= 1000; ms++)
        {
            clock.Sleep(Sim.Ms(1));
            Pose fix = v.ReadLocalization();
            if (fix.Timestamp != lastStamp)
            {
                Assert.True(fix.Timestamp > lastStamp);
                Assert.True(clock.Timestamp - fix.Timestamp >= (long)(latencyMs * DriveClock.NanosecondsPerMillisecond) || fix.Timestamp == start);
                lastStamp = fix.Timestamp;
                fixes++;
            }
        }

        double period = 1000 / rateHz;
        int expected = (int)Math.Floor(1000 / period) - (latencyMs >= period ? (int)Math.Ceiling(latencyMs / period) - 1 : 0);
        Assert.InRange(fixes, expected - 1, expected + 1);
    }

    private static double Distance(Pose a, Pose b) => Math.Sqrt(((a.X - b.X) * (a.X - b.X)) + ((a.Y - b.Y) * (a.Y - b.Y)));

    /// <summary>The radius of the circle through three well-spread points of the list.</summary>
    private static double FitRadius(List<(double X, double Y)> pts)
    {
        (double ax, double ay) = pts[0];
        (double bx, double by) = pts[pts.Count / 3];
        (double cx, double cy) = pts[2 * pts.Count / 3];
        double d = 2 * ((ax * (by - cy)) + (bx * (cy - ay)) + (cx * (ay - by)));
        double ux = (((ax * ax) + (ay * ay)) * (by - cy) + ((bx * bx) + (by * by)) * (cy - ay) + ((cx * cx) + (cy * cy)) * (ay - by)) / d;
        double uy = (((ax * ax) + (ay * ay)) * (cx - bx) + ((bx * bx) + (by * by)) * (ax - cx) + ((cx * cx) + (cy * cy)) * (bx - ax)) / d;
        return Math.Sqrt(((ax - ux) * (ax - ux)) + ((ay - uy) * (ay - uy)));
    }

    /// <summary>A vehicle for open-loop commands with no DriveTask: the watchdog's rule (b) is held off.</summary>
    private static SimulatedVehicle OpenLoop(DriveClock clock, SimulatedVehicleOptions o) =>
        new("sim", clock, o) { Timeout = TimeSpan.FromSeconds(60) };
}
