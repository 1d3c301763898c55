using Clumsy.Hosting;
using ClumsyCore;

namespace HostedVehicle;

/// <summary>
/// Drives the vehicle up the aisle and back in reverse, one queue row per lap, awaiting the queue
/// without blocking a thread; stops the application after <c>Patrol:Laps</c> laps (0: until stopped).
/// </summary>
internal sealed partial class Patrol(ClumsyVehicle vehicle, IConfiguration configuration, IHostApplicationLifetime lifetime, ILogger<Patrol> logger) : BackgroundService
{
    protected override async Task ExecuteAsync(CancellationToken stoppingToken)
    {
        int laps = configuration.GetValue("Patrol:Laps", 0);
        double length = configuration.GetValue("Patrol:Length", 3000.0);
        PilotBase pilot = vehicle.Pilot;
        for (int lap = 1; laps == 0 || lap <= laps; lap++)
        {
            vehicle.Queue.Queue(
                $"lap {lap}",
                new QueueAction("out", ct => Drive(pilot, 0, length, 600, "aisle out", ct)),
                new QueueAction("back", ct => Drive(pilot, length, 0, -600, "aisle back", ct)));
            try
            {
                await vehicle.Queue.WaitIdleAsync(stoppingToken);
            }
            catch (OperationCanceledException)
            {
                return; // the host is stopping: it has zeroed the drive and stops the queue itself
            }

            QueueRowInfo row = vehicle.Queue.queueInfo[^1];
            double x = pilot.ReadPose().X;
            LapDone(logger, row.Name, row.State, row.Duration.TotalSeconds, x);
            if (vehicle.Queue.State == QueueState.Halted)
            {
                Halted(logger, row.SafetyStop);
                break; // after a safety stop the vehicle does not move on by itself
            }
        }

        lifetime.StopApplication();
    }

    /// <summary>One DriveTask along the aisle, named for the metrics' clumsy.drivetask.name tag.</summary>
    private static Task<int> Drive(PilotBase pilot, double fromX, double toX, double speed, string name, CancellationToken ct) =>
        DriveTask.WaitDriveTaskBegin(
            new SteeringLineFollowing { Pilot = pilot, srcX = fromX, srcY = 0, dstX = toX, dstY = 0, basespeed = speed }.Follow(),
            new DriveTaskOptions { Name = name }).WaitAsync(ct);

    [LoggerMessage(Level = LogLevel.Information, Message = "{Row}: {State} in {Seconds:0.0} s (vehicle time), x = {X:0} mm")]
    private static partial void LapDone(ILogger logger, string row, QueueItemState state, double seconds, double x);

    [LoggerMessage(Level = LogLevel.Warning, Message = "The queue halted after a safety stop ({Reason}); the patrol ends.")]
    private static partial void Halted(ILogger logger, StopReason? reason);
}
