using System.Globalization;
using Clumsy.Sim.Missions;
using ClumsyCore;
using Xunit.Abstractions;

namespace Clumsy.Sim.Tests;

/// <summary>ProtectiveFieldCheck on the simulated vehicle (virtual time): never touches, never stops far too early.</summary>
public sealed class ProtectiveFieldTests(ITestOutputHelper output)
{
    [Fact]
    public void OverSpeedsAndObstaclePositions_NeverTouches_NeverStopsMoreThan300mmEarly()
    {
        double[] speeds = [100, 300, 600, 1000, 1500, 2000];
        double[] obstacleAt = [4500, 7000, 9500];
        var failures = new List<string>();
        int seed = 0;
        foreach (double speed in speeds)
        {
            foreach (double x in obstacleAt)
            {
                seed++;
                (bool touched, double clearance, double speedAtFire, string cause) = Run(speed, x, seed);
                string line = string.Create(CultureInfo.InvariantCulture, $"speed {speed,5} mm/s, obstacle at {x} mm: stopped {clearance,6:0.0} mm short, {speedAtFire,6:0} mm/s when it fired ({cause})");
                output.WriteLine(line);
                if (touched || clearance <= 0 || clearance > 300)
                {
                    failures.Add(line + (touched ? " TOUCHED" : string.Empty));
                }
            }
        }

        Assert.True(failures.Count == 0, string.Join(Environment.NewLine, failures));
    }

    [Fact]
    public void MissingOrStaleReading_CountsAsAnObstacle()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var vehicle = new SimulatedVehicle("sim", clock, Sim.Realistic(1));
        var field = new ProtectiveFieldCheck { Pilot = vehicle };
        var task = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing { Pilot = vehicle, srcX = 0, srcY = 0, dstX = 20000, dstY = 0, basespeed = 600 }.Follow());
        task.DoUntil(field.Get());
        clock.Sleep(TimeSpan.FromSeconds(2));
        vehicle.SensorFailed = true;
        Assert.Equal(1, task.Wait());
        Assert.Equal("no obstacle reading", field.LastCause);
        Assert.Throws<ArgumentOutOfRangeException>(() => new ProtectiveFieldCheck { Pilot = vehicle, deceleration = 0 }.Get());
        Assert.Contains("margin", Assert.Throws<ArgumentOutOfRangeException>(() => new ProtectiveFieldCheck { Pilot = vehicle, margin = double.NaN }.Get()).Message, StringComparison.Ordinal);
    }

    [Fact]
    public void Mission_ALineWithNoObstacleCondition_IsGuardedByTheField_AndFailsItsRow()
    {
        using var temp = new TempFolder();
        string mission = temp.Write("blind.json", """
            {
              "name": "no obstacle condition",
              "obstacles": [ { "name": "pallet", "x": 5000, "y": 0, "radius": 300 } ],
              "rows": [
                { "name": "drive at it", "actions": [ { "type": "line", "srcX": 0, "srcY": 0, "dstX": 9000, "dstY": 0, "basespeed": 1500 } ] },
                { "name": "next", "actions": [ { "type": "wait", "duration": 100 } ] }
              ]
            }
            """);
        (MissionResult result, string text, _) = MissionTestSupport.RunVirtual(mission, temp);
        output.WriteLine(text);

        Assert.Equal(QueueItemState.Failed, result.Rows[0].State);
        Assert.Contains("protective field", result.Rows[0].Exception!.Message, StringComparison.Ordinal);
        Assert.Contains("no collision", text, StringComparison.Ordinal);
        double front = result.EndPose.X + 1000 + 300; // wheelbase + front overhang
        Assert.InRange(5000 - 300 - front, 1, 300);
    }

    [Fact]
    public void Mission_AnObstacleConditionWithoutDistThres_IsTheField_AndOnObstacleResumes()
    {
        using var temp = new TempFolder();
        string mission = temp.Write("field.json", """
            {
              "name": "field and recovery",
              "obstacles": [ { "name": "pallet", "x": 5000, "y": 0, "radius": 300, "appearAt": 1000, "disappearAt": 12000 } ],
              "rows": [
                { "name": "aisle", "actions": [ { "type": "line", "srcX": 0, "srcY": 0, "dstX": 9000, "dstY": 0, "basespeed": 1200,
                  "until": [ { "type": "obstacle" } ], "onObstacle": { "waitClear": { "distClear": 1500 } } } ] }
              ]
            }
            """);
        (MissionResult result, string text, _) = MissionTestSupport.RunVirtual(mission, temp);
        output.WriteLine(text);

        Assert.True(result.Succeeded, text);
        Assert.Contains(result.Rows[0].Notes, n => n.Contains("obstacle stop #1", StringComparison.Ordinal) && n.EndsWith("resumed", StringComparison.Ordinal));
        Assert.Contains("no collision", text, StringComparison.Ordinal);
        Assert.InRange(result.EndPose.X, 8990, 9010);
    }

    private static (bool Touched, double Clearance, double SpeedAtFire, string Cause) Run(double speed, double obstacleX, int seed)
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var vehicle = new SimulatedVehicle("sim", clock, Sim.Realistic(seed));
        vehicle.AddObstacle(new Obstacle("pallet", obstacleX, 0, 300));
        // The field set for this vehicle, as one sets a scanner's fields: its braking, and no brake lag
        // (the simulated drive's 80 ms speed lag would ask for more than MaxDeceleration, so it brakes at
        // that limit from the first step).
        var field = new ProtectiveFieldCheck { Pilot = vehicle, deceleration = vehicle.Options.MaxDeceleration, brakeLag = 0 };
        var task = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing
        {
            Pilot = vehicle,
            srcX = 0,
            srcY = 0,
            dstX = obstacleX + 5000,
            dstY = 0,
            basespeed = speed,
            acceleration = vehicle.Options.MaxAcceleration,
        }.Follow());
        task.DoUntil(field.Get());
        int why = task.Wait();
        double atFire = Math.Abs(vehicle.ActualSpeed);
        clock.Sleep(TimeSpan.FromSeconds(3)); // come to rest
        Assert.Equal(1, why);
        return (vehicle.Collided, vehicle.ReadObstacle().Distance, atFire, field.LastCause ?? "?");
    }
}
