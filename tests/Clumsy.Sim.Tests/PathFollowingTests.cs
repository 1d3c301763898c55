using ClumsyCore;
using Xunit.Abstractions;

namespace Clumsy.Sim.Tests;

/// <summary>Control quality of SteeringPathFollowing on the simulated vehicle (virtual time, 2 mm pose noise).</summary>
public sealed class PathFollowingTests(ITestOutputHelper output)
{
    public static TheoryData<int> Seeds => new() { 1, 2, 3 };

    /// <summary>A 90° left arc of radius 1.5 m after 1 m of straight line, and 1 m straight after it.</summary>
    private static AgvPath QuarterCircle() => new(
        PathSegment.Line(0, 0, 1000, 0),
        PathSegment.Arc(1000, 1500, 1500, -Math.PI / 2, 0),
        PathSegment.Line(2500, 1500, 2500, 2500));

    /// <summary>An S-curve: a degree-3 NURBS with 6 control points, 6 m long, clamped at both ends.</summary>
    private static AgvPath SCurve() => new(PathSegment.Nurbs(
        3,
        [(0, 0, 1), (1500, 0, 1), (2500, 1200, 1), (3500, 1800, 1), (4500, 3000, 1), (6000, 3000, 1)],
        [0, 0, 0, 0, 0.33, 0.66, 1, 1, 1, 1]));

    [Theory]
    [MemberData(nameof(Seeds))]
    public void Line5m_At600_EndsWithin5mm_CrossTrackWithin10mmAfterTheFirstMetre(int seed)
    {
        PathRun r = Run(new AgvPath(PathSegment.Line(0, 0, 5000, 0)), 600, seed, progressFrom: 1000);
        output.WriteLine($"line seed {seed}: {r}");
        Assert.True(r.FinalError <= 5, $"final error {r.FinalError:0.00} mm");
        Assert.True(r.MaxCrossTrack <= 10, $"cross-track {r.MaxCrossTrack:0.00} mm");
    }

    [Theory]
    [MemberData(nameof(Seeds))]
    public void QuarterArcRadius1500_At800_CrossTrackWithin15mm(int seed)
    {
        PathRun r = Run(QuarterCircle(), 800, seed, progressFrom: 500);
        output.WriteLine($"arc seed {seed}: {r}");
        Assert.True(r.MaxCrossTrack <= 15, $"cross-track {r.MaxCrossTrack:0.00} mm");
        Assert.True(r.FinalError <= 10, $"final error {r.FinalError:0.00} mm");
        Assert.True(r.PeakSpeed >= 700, $"it crawled: peak {r.PeakSpeed:0} mm/s");
    }

    [Theory]
    [MemberData(nameof(Seeds))]
    public void SCurveNurbs_At1000_CrossTrackWithin20mm(int seed)
    {
        PathRun r = Run(SCurve(), 1000, seed, progressFrom: 500);
        output.WriteLine($"S-curve seed {seed}: {r}");
        Assert.True(r.MaxCrossTrack <= 20, $"cross-track {r.MaxCrossTrack:0.00} mm");
        Assert.True(r.FinalError <= 10, $"final error {r.FinalError:0.00} mm");
    }

    [Fact]
    public void QuarterArc_InReverse_AsAccurateAsForward()
    {
        PathRun r = Run(QuarterCircle(), -600, seed: 4, progressFrom: 500);
        output.WriteLine($"reverse arc: {r}");
        Assert.True(r.MaxCrossTrack <= 15, $"cross-track {r.MaxCrossTrack:0.00} mm");
        Assert.True(r.FinalError <= 10, $"final error {r.FinalError:0.00} mm");
    }

    [Fact]
    public void SharpJoint_IsRoundedAndTakenSlowly_WithoutStopping()
    {
        var corner = new AgvPath(PathSegment.Line(0, 0, 3000, 0), PathSegment.Line(3000, 0, 3000, 3000));
        Assert.Equal(1, corner.SharpJointCount);
        AgvPath rounded = corner.WithRoundedCorners(1000 / Math.Tan(0.75 * 1.2)); // what the movement does
        Assert.Equal(0, rounded.SharpJointCount);
        Assert.True(rounded.Length < corner.Length);

        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var vehicle = new SimulatedVehicle("sim", clock, Sim.Realistic(6));
        var recorder = new TrajectoryRecorder(vehicle, Sim.Ms(10));
        var task = DriveTask.WaitDriveTaskBegin(new SteeringPathFollowing { Pilot = vehicle, path = corner, basespeed = 1000 }.Follow());
        task.DoUntil(Timeout(vehicle.Clock, TimeSpan.FromSeconds(120)));
        Assert.Equal(0, task.Wait());
        recorder.Dispose();

        double least = double.PositiveInfinity;
        double maxCross = 0;
        foreach (SimulatedVehicleState s in recorder.Samples)
        {
            double v = Math.Abs(s.Speed) * Math.Cos(s.SteeringAngle);
            if (s.X > 2500 && s.Y < 500)
            {
                least = Math.Min(least, v); // in the rounded corner
            }

            if (s.X > 1000 && s.Y < 2900)
            {
                maxCross = Math.Max(maxCross, Math.Abs(rounded.CrossTrack(s.X, s.Y)));
            }
        }

        Pose end = vehicle.TruePose;
        double finalError = Math.Sqrt(((end.X - 3000) * (end.X - 3000)) + ((end.Y - 3000) * (end.Y - 3000)));
        output.WriteLine(FormattableString.Invariant($"sharp corner: final error {finalError:0.00} mm, cross-track to the rounded path ≤ {maxCross:0.00} mm, least speed in the corner {least:0} mm/s"));
        Assert.True(finalError <= 10, $"final error {finalError:0.00} mm");
        // 31 mm measured: the wheel swings 0.9 rad at 2 rad/s where the arc's curvature steps in; the
        // profile does not plan for the steering rate yet (issue 12 keeps that open).
        Assert.True(maxCross <= 40, $"cross-track {maxCross:0.00} mm");
        Assert.InRange(least, 100, Math.Sqrt(400 * 794) * 1.15); // slowed for the arc, never stopped
    }

    [Fact]
    public void PathsAreValidated_WithMessagesThatNameTheProblem()
    {
        var gap = Assert.Throws<ArgumentException>(() => new AgvPath(PathSegment.Line(0, 0, 1000, 0), PathSegment.Line(1100, 0, 2000, 0)));
        Assert.Contains("segment 1 starts at (1100, 0) but segment 0 ends at (1000, 0)", gap.Message, StringComparison.Ordinal);
        Assert.Throws<ArgumentException>(() => new AgvPath());
        Assert.Throws<ArgumentOutOfRangeException>(() => PathSegment.Line(-1e308, 0, 1e308, 0));
        Assert.Throws<ArgumentException>(() => PathSegment.Line(5, 5, 5, 5));
        Assert.Contains("radius", Assert.Throws<ArgumentOutOfRangeException>(() => PathSegment.Arc(0, 0, double.NaN, 0, 1)).Message, StringComparison.Ordinal);
        Assert.Throws<ArgumentOutOfRangeException>(() => PathSegment.Arc(0, 0, 1000, 0, 0));
        Assert.Contains("degree", Assert.Throws<ArgumentException>(() => PathSegment.Nurbs(4, [(0, 0, 1), (1, 0, 1), (2, 0, 1), (3, 0, 1), (4, 0, 1)], [0, 0, 0, 0, 0, 1, 1, 1, 1, 1])).Message, StringComparison.Ordinal);
        Assert.Contains("knot vector must have", Assert.Throws<ArgumentException>(() => PathSegment.Nurbs(2, [(0, 0, 1), (1000, 0, 1), (2000, 0, 1)], [0, 0, 1, 1])).Message, StringComparison.Ordinal);
        Assert.Contains("weight", Assert.Throws<ArgumentException>(() => PathSegment.Nurbs(1, [(0, 0, 1), (1000, 0, 0)], [0, 0, 1, 1])).Message, StringComparison.Ordinal);
        Assert.Contains("non-decreasing", Assert.Throws<ArgumentException>(() => PathSegment.Nurbs(1, [(0, 0, 1), (1000, 0, 1)], [0, 1, 0.5, 1])).Message, StringComparison.Ordinal);
        Assert.Throws<ArgumentNullException>(() => new SteeringPathFollowing { basespeed = 100 }.Follow());
        Assert.Contains("basespeed", Assert.Throws<ArgumentOutOfRangeException>(() => new SteeringPathFollowing { path = QuarterCircle(), basespeed = 9000, Pilot = null }.Follow()).Message, StringComparison.Ordinal);
    }

    [Fact]
    public void Geometry_ArcsAndNurbs_MeasureWhatTheyShould()
    {
        PathSegment arc = PathSegment.Arc(0, 0, 1000, 0, Math.PI / 2);
        Assert.Equal(Math.PI * 500, arc.Length, 6);
        Assert.Equal(Math.PI / 2, arc.StartHeading, 9);
        (double ex, double ey) = arc.End;
        Assert.Equal(0, ex, 6);
        Assert.Equal(1000, ey, 6);

        PathSegment through = PathSegment.ArcThrough(0, 0, 1000, 1000, 1000, counterClockwise: true);
        Assert.Equal(Math.PI * 500, through.Length, 3); // the shorter arc: a quarter circle
        Assert.Equal(0, through.StartHeading, 6);

        // A degree-1 NURBS is its control polygon; a quarter circle as a rational quadratic is exact.
        PathSegment poly = PathSegment.Nurbs(1, [(0, 0, 1), (3000, 0, 1), (3000, 4000, 1)], [0, 0, 0.5, 1, 1]);
        Assert.Equal(7000, poly.Length, 1);
        double w = Math.Sqrt(0.5);
        PathSegment quarter = PathSegment.Nurbs(2, [(1000, 0, 1), (1000, 1000, w), (0, 1000, 1)], [0, 0, 0, 1, 1, 1]);
        Assert.Equal(Math.PI * 500, quarter.Length, 1);
        for (double s = 0; s <= quarter.Length; s += 100)
        {
            (double x, double y) = quarter.PointAt(s);
            Assert.Equal(1000, Math.Sqrt((x * x) + (y * y)), 3);
        }

        var path = new AgvPath(quarter);
        Assert.Equal(0, path.CrossTrack(0, 1000), 3);
        Assert.True(path.CrossTrack(700, 700) > 0, "inside a left turn is left of the path");
    }

    [Fact]
    public void PerTick_FiftySegmentPath_AllocatesNothing()
    {
        // 25 × (a 600 mm line, then an arc of radius 2 m turning 0.3 rad, left and right in turn): 50 segments.
        var segments = new List<PathSegment>();
        double x = 0, y = 0, h = 0;
        for (int i = 0; i < 25; i++)
        {
            segments.Add(PathSegment.Line(x, y, x + (600 * Math.Cos(h)), y + (600 * Math.Sin(h))));
            (x, y) = segments[^1].End;
            double turn = i % 2 == 0 ? 0.3 : -0.3;
            double side = Math.Sign(turn);
            double cx = x - (side * 2000 * Math.Sin(h));
            double cy = y + (side * 2000 * Math.Cos(h));
            double a0 = h - (side * Math.PI / 2);
            segments.Add(PathSegment.Arc(cx, cy, 2000, a0, a0 + turn));
            (x, y) = segments[^1].End;
            h += turn;
        }

        var path = new AgvPath(segments);
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var vehicle = new SimulatedVehicle("sim", clock, Sim.Realistic(1));
        using IEnumerator<bool> e = new SteeringPathFollowing { Pilot = vehicle, path = path, basespeed = 1000 }.Follow().GetEnumerator();
        for (int i = 0; i < 10; i++)
        {
            Assert.True(e.MoveNext());
            clock.Sleep(TimeSpan.FromMilliseconds(20));
        }

        long before = GC.GetAllocatedBytesForCurrentThread();
        for (int i = 0; i < 200; i++)
        {
            Assert.True(e.MoveNext());
        }

        long allocated = GC.GetAllocatedBytesForCurrentThread() - before;
        output.WriteLine($"{allocated} bytes over 200 cycles on a {segments.Count}-segment path of {path.Length:0} mm");
        Assert.Equal(0, allocated);
    }

    private static PathRun Run(AgvPath path, double speed, int seed, double progressFrom)
    {
        double heading = path.StartHeading + (speed < 0 ? Math.PI : 0);
        (double sx, double sy) = path.Start;
        SimulatedVehicleOptions o = Sim.Realistic(seed) with { StartX = sx, StartY = sy, StartHeading = heading };
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var vehicle = new SimulatedVehicle("sim", clock, o);
        var recorder = new TrajectoryRecorder(vehicle, Sim.Ms(10));
        var task = DriveTask.WaitDriveTaskBegin(new SteeringPathFollowing { Pilot = vehicle, path = path, basespeed = speed }.Follow());
        task.DoUntil(Timeout(vehicle.Clock, TimeSpan.FromSeconds(120)));
        int result = task.Wait(); // 1: the movement did not end within 2 minutes of vehicle time
        clock.Sleep(Sim.Ms(1000));
        recorder.Dispose();
        Assert.Equal(0, result);

        Pose end = vehicle.TruePose;
        (double ex, double ey) = path.End;
        double maxCross = 0;
        double peak = 0;
        double travelled = 0;
        SimulatedVehicleState? previous = null;
        foreach (SimulatedVehicleState s in recorder.Samples)
        {
            if (previous is { } q)
            {
                travelled += Math.Sqrt(((s.X - q.X) * (s.X - q.X)) + ((s.Y - q.Y) * (s.Y - q.Y)));
            }

            previous = s;
            double v = Math.Abs(s.Speed) * Math.Cos(s.SteeringAngle);
            peak = Math.Max(peak, v);
            if (travelled >= progressFrom && travelled <= path.Length - 50)
            {
                maxCross = Math.Max(maxCross, Math.Abs(path.CrossTrack(s.X, s.Y)));
            }
        }

        return new PathRun(Math.Sqrt(((end.X - ex) * (end.X - ex)) + ((end.Y - ey) * (end.Y - ey))), maxCross, peak);
    }

    private static IEnumerable<bool> Timeout(DriveClock clock, TimeSpan limit)
    {
        long end = clock.Timestamp + DriveClock.ToNanoseconds(limit);
        while (true)
        {
            yield return clock.Timestamp >= end;
        }
    }

    private sealed record PathRun(double FinalError, double MaxCrossTrack, double PeakSpeed)
    {
        public override string ToString() => FormattableString.Invariant($"final error {FinalError:0.00} mm, max cross-track {MaxCrossTrack:0.00} mm, peak {PeakSpeed:0} mm/s");
    }
}
