using ClumsyCore;

namespace Clumsy.Sim.Tests;

/// <summary>The figures of one simulated line run.</summary>
internal sealed record LineRun(
    int Result,
    Pose End,
    double FinalError,
    double MaxCrossAfter1m,
    double DurationS,
    long Ticks,
    IReadOnlyList<SimulatedVehicleState> Samples)
{
    public override string ToString() =>
        FormattableString.Invariant($"final error {FinalError:0.00} mm, max cross-track after 1 m {MaxCrossAfter1m:0.00} mm, duration {DurationS:0.000} s, {Ticks} ticks, end ({End.X:0.00}, {End.Y:0.00})");
}

/// <summary>Helpers for simulated runs in virtual time.</summary>
internal static class Sim
{
    /// <summary>Realistic options: 2 mm pose noise, 0.002 rad heading noise, 80 ms / 50 ms lag.</summary>
    public static SimulatedVehicleOptions Realistic(int seed) => new()
    {
        PoseNoise = 2,
        HeadingNoise = 0.002,
        SpeedLag = 0.08,
        SteeringLag = 0.05,
        Seed = seed,
    };

    public static TimeSpan Ms(double ms) => TimeSpan.FromMilliseconds(ms);

    /// <summary>
    /// Runs SteeringLineFollowing from src to dst in virtual time, starting <paramref name="offset"/>
    /// mm left of the line with the heading along it (reversed for a negative speed).
    /// </summary>
    public static LineRun RunLine(double sx, double sy, double dx, double dy, double speed, int seed, double offset = 50, SimulatedVehicleOptions? options = null)
    {
        double len = Math.Sqrt(((dx - sx) * (dx - sx)) + ((dy - sy) * (dy - sy)));
        double ux = (dx - sx) / len;
        double uy = (dy - sy) / len;
        double heading = Math.Atan2(uy, ux) + (speed < 0 ? Math.PI : 0);
        SimulatedVehicleOptions o = (options ?? Realistic(seed)) with
        {
            StartX = sx - (uy * offset),
            StartY = sy + (ux * offset),
            StartHeading = heading,
        };

        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var vehicle = new SimulatedVehicle("sim", clock, o);
        var recorder = new TrajectoryRecorder(vehicle, Ms(10));
        DriveTask task = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing
        {
            Pilot = vehicle,
            srcX = sx,
            srcY = sy,
            dstX = dx,
            dstY = dy,
            basespeed = speed,
        }.Follow());
        int result = task.Wait();
        long endTicks = task.Statistics.Ticks;
        double duration = (clock.Timestamp - task.StartTimestamp) / 1e9;
        clock.Sleep(Ms(1000)); // let it come to rest
        recorder.Dispose();

        Pose end = vehicle.TruePose;
        double maxCross = 0;
        foreach (SimulatedVehicleState s in recorder.Samples)
        {
            double progress = ((s.X - sx) * ux) + ((s.Y - sy) * uy);
            double cross = Math.Abs((-(s.X - sx) * uy) + ((s.Y - sy) * ux));
            if (progress >= 1000)
            {
                maxCross = Math.Max(maxCross, cross);
            }
        }

        double finalError = Math.Sqrt(((end.X - dx) * (end.X - dx)) + ((end.Y - dy) * (end.Y - dy)));
        return new LineRun(result, end, finalError, maxCross, duration, endTicks, recorder.Samples);
    }
}
