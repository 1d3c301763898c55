namespace ClumsyCore;

/// <summary>A movement that holds the vehicle still (speed 0, steering kept) for <see cref="duration"/>.</summary>
/// <example><code>DriveTask.WaitDriveTask(new TimedWait { duration = 1500 }.Get());</code></example>
public sealed class TimedWait : MovementDefinition
{
    /// <summary>How long to wait, ms. Required; 0 – 86 400 000 (a day).</summary>
    public double duration { get; init; } = double.NaN;

    /// <summary>The movement sequence.</summary>
    /// <returns>A sequence that ends after <see cref="duration"/>.</returns>
    /// <exception cref="ArgumentOutOfRangeException"><see cref="duration"/> out of range.</exception>
    public IEnumerable<bool> Get()
    {
        RequireFinite(duration, nameof(duration), "ms");
        ParameterRange.Require(duration, nameof(duration), 0, 86400000, "TimedWait.duration must be between 0 and 86400000 ms");

        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Run(pilot, (long)(duration * DriveClock.NanosecondsPerMillisecond)));
    }

    private static IEnumerable<bool> Run(PilotBase pilot, long durationNs)
    {
        DObject drive = pilot.DObject;
        long end = pilot.Clock.Timestamp + durationNs;
        for (int cycle = 0; ; cycle++)
        {
            drive.Set(0, drive.Read().Angle);
            if (cycle > 0 && pilot.Clock.Timestamp >= end)
            {
                yield break; // always one control cycle at least, so a zero wait is not a movement that never yields
            }

            yield return true;
        }
    }
}
