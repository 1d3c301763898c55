using ClumsyCore;

namespace Clumsy.Sim.Tests;

/// <summary>SteeringLineFollowing takes the vehicle's wheelbase from its pilot unless told otherwise.</summary>
public sealed class WheelbaseTests
{
    [Fact]
    public void LongWheelbaseVehicle_FollowsLineWithPilotsWheelbase()
    {
        LineRun run = Sim.RunLine(0, 0, 5000, 0, 600, seed: 3, options: Sim.Realistic(3) with { Wheelbase = 1600 });

        Assert.Equal(0, run.Result);
        Assert.InRange(run.FinalError, 0, 10);
        Assert.InRange(run.MaxCrossAfter1m, 0, 15);
    }

    [Fact]
    public void PilotWheelbase_IsTheSimulatedOne()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var vehicle = new SimulatedVehicle("sim", clock, new SimulatedVehicleOptions { Wheelbase = 1234 });

        Assert.Equal(1234, vehicle.Wheelbase);
    }
}
