using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim;

/// <summary>The simulator's entry point (for now: one 5 m line in real time).</summary>
internal static class Program
{
    /// <summary>Drives a 5 m line on the simulated vehicle in real time and prints what happened.</summary>
    /// <returns>0 on success, 1 if the movement failed.</returns>
    private static int Main()
    {
        var options = new SimulatedVehicleOptions { PoseNoise = 2, HeadingNoise = 0.002, Seed = 1, StartY = 50 };
        using var vehicle = new SimulatedVehicle("sim", DriveClock.RealTime, options);
        var movement = new SteeringLineFollowing
        {
            Pilot = vehicle,
            srcX = 0, srcY = 0, dstX = 5000, dstY = 0,
            basespeed = 600,
            wheelbase = options.Wheelbase,
        };

        CultureInfo inv = CultureInfo.InvariantCulture;
        Console.WriteLine(string.Create(inv, $"Following (0, 0) -> (5000, 0) at 600 mm/s, starting 50 mm off the line, in real time..."));
        long t0 = vehicle.Clock.Timestamp;
        try
        {
            using var recorder = new TrajectoryRecorder(vehicle, TimeSpan.FromMilliseconds(20));
            var task = DriveTask.WaitDriveTaskBegin(movement.Follow());
            task.Wait();
            vehicle.Clock.Sleep(TimeSpan.FromMilliseconds(500));
            recorder.Dispose();

            IReadOnlyList<SimulatedVehicleState> samples = recorder.Samples;
            double maxCross = samples.Where(s => s.X >= 1000).Select(s => Math.Abs(s.Y)).DefaultIfEmpty(0).Max();
            Pose end = vehicle.TruePose;
            DriveTaskStatistics stats = task.Statistics;
            Console.WriteLine(string.Create(inv, $"  duration          {(end.Timestamp - t0) / 1e9:0.000} s ({stats.Ticks} ticks, {stats.Overruns} overruns)"));
            Console.WriteLine(string.Create(inv, $"  end (true)        ({end.X:0.0}, {end.Y:0.0}) mm, heading {end.Heading * 180 / Math.PI:0.00} deg"));
            Console.WriteLine(string.Create(inv, $"  end error         {Math.Sqrt(((end.X - 5000) * (end.X - 5000)) + (end.Y * end.Y)):0.0} mm"));
            Console.WriteLine(string.Create(inv, $"  max cross-track after 1 m  {maxCross:0.0} mm"));
            Console.WriteLine(string.Create(inv, $"  odometer          {vehicle.Odometer:0} mm"));
            return 0;
        }
        catch (Exception ex)
        {
            Console.Error.WriteLine($"The movement failed: {ex.Message}");
            return 1;
        }
    }
}
