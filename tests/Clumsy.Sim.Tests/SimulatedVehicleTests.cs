using ClumsyCore;

namespace Clumsy.Sim.Tests;

/// <summary>The simulated vehicle's physics and sensors, driven open loop in virtual time.</summary>
public sealed class SimulatedVehicleTests
{
    private const double Tol = 1e-9;

    [Fact]
    public void SpeedFollowsLimitsAndLag()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal);
        using var rec = new TrajectoryRecorder(v, Sim.Ms(1));

        v.DObject.Set(600, 0);
        clock.Sleep(Sim.Ms(3000));
        Assert.InRange(v.ActualSpeed, 599.9, 600);
        v.DObject.Set(0, 0);
        clock.Sleep(Sim.Ms(2000));
        rec.Dispose();

        IReadOnlyList<SimulatedVehicleState> s = rec.Samples;
        for (int i = 1; i < s.Count; i++)
        {
            double rate = (s[i].Speed - s[i - 1].Speed) / ((s[i].Timestamp - s[i - 1].Timestamp) / 1e9);
            Assert.InRange(rate, -1000 - Tol, 600 + Tol);
        }

        Assert.Equal(0.0, v.ActualSpeed);
        Assert.Equal(0.0, v.TruePose.Y, 9);
        Assert.Equal(v.TruePose.X, v.Odometer, 6);
    }

    [Fact]
    public void ReversalBrakesToZeroFirst()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { SpeedLag = 0 });
        v.DObject.Set(300, 0);
        clock.Sleep(Sim.Ms(1000));
        Assert.Equal(300, v.ActualSpeed, 6);

        v.DObject.Set(-300, 0);
        clock.Sleep(Sim.Ms(300)); // braking at 1000 mm/s² takes 300 ms
        Assert.Equal(0, v.ActualSpeed, 6);
        clock.Sleep(Sim.Ms(250));
        Assert.Equal(-150, v.ActualSpeed, 6); // then accelerating at 600 mm/s²
    }

    [Fact]
    public void SteeringFollowsRateLimitAndEndStop()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { SteeringLag = 0, MaxSteeringRate = 2, MaxSteeringAngle = 1 });
        v.DObject.Set(0, 1.5);
        clock.Sleep(Sim.Ms(250));
        Assert.Equal(0.5, v.ReadSteeringAngle(), 9);
        clock.Sleep(Sim.Ms(1000));
        Assert.Equal(1.0, v.ActualSteeringAngle, 9);
        Assert.Equal(0.0, v.Odometer);
    }

    [Fact]
    public void ConstantSteering_DrivesTheKinematicCircle()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal);
        const double delta = 0.4;
        v.DObject.Set(0, delta);
        clock.Sleep(Sim.Ms(2000));
        Assert.Equal(delta, v.ActualSteeringAngle, 9);

        using var rec = new TrajectoryRecorder(v, Sim.Ms(20));
        v.DObject.Set(400, delta);
        clock.Sleep(Sim.Ms(45000));
        rec.Dispose();

        double radius = 1000 / Math.Tan(delta); // rear-axle radius R = L / tan δ, centre at (0, R)
        Assert.All(rec.Samples, s => Assert.InRange(Math.Sqrt((s.X * s.X) + ((s.Y - radius) * (s.Y - radius))), radius - 1e-3, radius + 1e-3));
        Assert.True(v.Odometer > 2 * Math.PI * radius, "it went once round");
    }

    [Fact]
    public void ObstacleSensor_Geometry()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { StartX = 0, StartY = 0 });

        Assert.Equal(new ObstacleReading(double.PositiveInfinity, clock.Timestamp, true), v.ReadObstacle());

        var ahead = new Obstacle("ahead", 3000, 0, 100);
        v.AddObstacle(ahead);
        Assert.Equal(3000 - 100 - 1300, v.ReadObstacle().Distance, 9); // front = wheelbase + front overhang

        v.RemoveObstacle(ahead);
        v.AddObstacle(new Obstacle("edge", 3000, 450, 100)); // 50 mm outside the 400 mm half-width
        Assert.Equal(3000 - Math.Sqrt((100 * 100) - (50 * 50)) - 1300, v.ReadObstacle().Distance, 9);
        v.AddObstacle(new Obstacle("beside", 2000, 600, 100));   // outside the corridor
        v.AddObstacle(new Obstacle("far", 8000, 0, 100));        // beyond the 5 m range
        v.AddObstacle(new Obstacle("behind", -1000, 0, 100));
        Assert.Equal(3000 - Math.Sqrt((100 * 100) - (50 * 50)) - 1300, v.ReadObstacle().Distance, 9);

        v.DObject.Set(-100, 0); // reversing: the sensor looks backwards from the rear overhang
        Assert.Equal(1000 - 100 - 300, v.ReadObstacle().Distance, 6);

        v.SensorFailed = true;
        Assert.False(v.ReadObstacle().Valid);
        v.SensorFailed = false;
        Assert.True(v.ReadObstacle().Valid);
        Assert.Equal(4, v.Obstacles.Count);
        Assert.False(v.Collided);
    }

    [Fact]
    public void DrivingIntoAnObstacle_IsACollision()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal);
        v.AddObstacle(new Obstacle("wall", 2000, 0, 100));
        Assert.Equal(2000 - 100 - 1300, v.MinObstacleClearance, 9);

        v.DObject.Set(500, 0);
        clock.Sleep(Sim.Ms(3000));

        Assert.True(v.Collided);
        Assert.True(v.MinObstacleClearance <= 0);
    }

    [Fact]
    public void PoseNoise_IsGaussianWithTheGivenSigma()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { PoseNoise = 2, HeadingNoise = 0.01, Seed = 3, StartX = 100, StartY = 200 });
        const int n = 4000;
        double sx = 0, sxx = 0, sh = 0, shh = 0;
        for (int i = 0; i < n; i++)
        {
            Pose pose = v.ReadPose();
            sx += pose.X - 100;
            sxx += (pose.X - 100) * (pose.X - 100);
            sh += pose.Heading;
            shh += pose.Heading * pose.Heading;
        }

        Assert.InRange(sx / n, -0.15, 0.15);
        Assert.InRange(Math.Sqrt(sxx / n), 1.9, 2.1);
        Assert.InRange(sh / n, -0.001, 0.001);
        Assert.InRange(Math.Sqrt(shh / n), 0.0095, 0.0105);
        Assert.Equal(new Pose(100, 200, 0, clock.Timestamp), v.TruePose);
    }

    [Fact]
    public void NoNoise_ReadPoseIsTruePose()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal with { StartX = 5, StartY = 6, StartHeading = 0.5 });
        v.DObject.Set(300, 0.2);
        clock.Sleep(Sim.Ms(777.5));
        Assert.Equal(v.TruePose, v.ReadPose());
    }

    [Fact]
    public void ReadingAtOddTimes_DoesNotChangeTheTrajectory()
    {
        static Pose Run(bool peek)
        {
            var clock = DriveClock.CreateVirtual();
            using var p = clock.Participate("test");
            using var v = OpenLoop(clock, SimulatedVehicleOptions.Ideal);
            v.DObject.Set(500, 0.3);
            for (int i = 0; i < 1000; i++)
            {
                clock.Sleep(TimeSpan.FromMicroseconds(1370));
                if (peek)
                {
                    _ = v.TruePose;
                    _ = v.ReadObstacle();
                }

                if (i == 500)
                {
                    v.DObject.Set(200, -0.2);
                }
            }

            return v.TruePose;
        }

        Assert.Equal(Run(false), Run(true));
    }

    [Fact]
    public void Dispose_EndsTheWatchdogThread()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        var v = new SimulatedVehicle("sim", clock);
        Assert.Equal(2, clock.ParticipantCount);
        v.DObject.Set(300, 0);
        v.Dispose();
        Assert.Equal(1, clock.ParticipantCount);
        Assert.Equal((0.0, 0.0), v.DObject.Read());
    }

    /// <summary>A vehicle for open-loop commands with no DriveTask: the watchdog's rule (b) is held off.</summary>
    private static SimulatedVehicle OpenLoop(DriveClock clock, SimulatedVehicleOptions o) =>
        new("sim", clock, o) { Timeout = TimeSpan.FromSeconds(60) };
}
