using ClumsyCore;
using Xunit.Abstractions;

namespace Clumsy.Sim.Tests;

/// <summary>SteeringLineFollowing with an ObstacleCloseCheck stops short of an obstacle on the line.</summary>
public sealed class ObstacleStopTests(ITestOutputHelper output)
{
    public static TheoryData<int, double> Runs => new()
    {
        { 1, 600 }, { 2, 600 }, { 3, 600 }, { 4, 600 }, { 5, 600 },
        { 1, -600 }, { 2, -600 }, { 3, -600 },
    };

    /// <summary>An obstacle on the line 3 m ahead (behind, reversing): the condition fires, the vehicle stops short.</summary>
    [Theory]
    [MemberData(nameof(Runs))]
    public void StopsBeforeObstacleOnTheLine(int seed, double speed)
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        SimulatedVehicleOptions o = Sim.Realistic(seed) with { StartHeading = speed < 0 ? Math.PI : 0 };
        using var vehicle = new SimulatedVehicle("sim", clock, o);
        var obstacle = new Obstacle("box", 3000, 0, 100);
        vehicle.AddObstacle(obstacle);
        var recorder = new TrajectoryRecorder(vehicle, Sim.Ms(1));

        DriveTask task = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing
        {
            Pilot = vehicle,
            srcX = 0,
            srcY = 0,
            dstX = 5000,
            dstY = 0,
            basespeed = speed,
        }.Follow());
        int id = task.DoUntil(new ObstacleCloseCheck { distThres = 200, Pilot = vehicle }.Get());
        int result = task.Wait();
        clock.Sleep(Sim.Ms(1000)); // let it finish braking
        recorder.Dispose();

        Assert.Equal(id, result);
        Assert.Equal(id, task.stopped_reason);
        Assert.Equal(StopReason.ConditionFired, task.StopReason);
        Assert.Equal((0.0, 0.0), vehicle.DObject.Read());
        Assert.Equal(0.0, vehicle.ActualSpeed);

        IReadOnlyList<SimulatedVehicleState> s = recorder.Samples;
        int fired = -1;
        for (int i = 1; i < s.Count; i++)
        {
            if (s[i].CommandedSpeed == 0 && s[i - 1].CommandedSpeed != 0)
            {
                fired = i;
            }
        }

        Assert.True(fired > 0, "the command never went to zero");
        int still = fired;
        while (still < s.Count && s[still].Speed != 0)
        {
            still++;
        }

        Assert.True(still < s.Count, "the vehicle never stood still");
        SimulatedVehicleState atFire = s[fired - 1]; // the last sample before the zeroing
        double vFire = Math.Abs(atFire.Speed);
        double stopDistance = s[still].Odometer - atFire.Odometer;
        double bound = (vFire * vFire / (2 * o.MaxDeceleration)) + (vFire * o.SpeedLag);
        double maxDecel = 0;
        for (int i = fired; i <= still; i++)
        {
            double dt = (s[i].Timestamp - s[i - 1].Timestamp) / 1e9;
            maxDecel = Math.Max(maxDecel, (Math.Abs(s[i - 1].Speed) - Math.Abs(s[i].Speed)) / dt);
        }

        double clearance = vehicle.MinObstacleClearance;
        output.WriteLine(FormattableString.Invariant(
            $"seed {seed}, {speed} mm/s: fired at {atFire.Timestamp / 1e6:0}-{s[fired].Timestamp / 1e6:0} ms at {vFire:0.0} mm/s, standstill after {(s[still].Timestamp - atFire.Timestamp) / 1e6:0} ms, stop distance {stopDistance:0.0} mm (bound {bound:0.0}), max deceleration {maxDecel:0} mm/s², final clearance {clearance:0.0} mm, rear axle at {vehicle.TruePose.X:0.0} mm"));
        Assert.False(vehicle.Collided);
        Assert.True(clearance > 0, $"clearance {clearance}");
        Assert.True(stopDistance <= bound, $"stop distance {stopDistance:0.0} > {bound:0.0}");
        Assert.True(maxDecel <= o.MaxDeceleration * (1 + 1e-9), $"deceleration {maxDecel} exceeds the braking limit");
    }
}
