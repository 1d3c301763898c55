using ClumsyCore;
using Xunit.Abstractions;

namespace Clumsy.Sim.Tests;

/// <summary>The same movement code on the simulated vehicle in real time.</summary>
public sealed class RealTimeTests(ITestOutputHelper output)
{
    [Fact]
    public void ShortLine_InRealTime()
    {
        using var vehicle = new SimulatedVehicle("rt", DriveClock.RealTime, Sim.Realistic(1) with { StartY = 30 });
        long t0 = vehicle.Clock.Timestamp;

        int r = DriveTask.WaitDriveTask(new SteeringLineFollowing
        {
            Pilot = vehicle,
            srcX = 0,
            srcY = 0,
            dstX = 600,
            dstY = 0,
            basespeed = 500,
        }.Follow());

        // Real time on a loaded machine: wait (bounded) for the vehicle to come to rest, not a fixed time.
        for (int i = 0; i < 60 && vehicle.ActualSpeed != 0; i++)
        {
            vehicle.Clock.Sleep(Sim.Ms(50));
        }

        Pose end = vehicle.TruePose;
        output.WriteLine(FormattableString.Invariant($"end ({end.X:0.0}, {end.Y:0.0}) after {(end.Timestamp - t0) / 1e9:0.00} s"));
        Assert.Equal(0, r);
        Assert.InRange(end.X, 580, 620); // real-time scheduling jitter: loose bounds
        Assert.InRange(end.Y, -30, 40);
        Assert.Equal(0.0, vehicle.ActualSpeed);
    }
}
