namespace ClumsyCore;

/// <summary>
/// A stop condition: yields <c>true</c> once the obstacle reading is closer than
/// <see cref="distThres"/>. A reading that is missing (<c>Valid = false</c>), not a number, or older
/// than <see cref="staleAfter"/> counts as an obstacle: the condition fails safe.
/// </summary>
/// <example><code>
/// var driveTask = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing { ... }.Follow());
/// driveTask.DoUntil(new ObstacleCloseCheck { distThres = 200 }.Get());
/// driveTask.Wait();
/// </code></example>
public sealed class ObstacleCloseCheck : MovementDefinition
{
    /// <summary>The distance below which to stop, mm. Required; finite and positive.</summary>
    public double distThres { get; init; } = double.NaN;

    /// <summary>How old a reading may be before it counts as an obstacle, ms. Default 200; 1 – 60000.</summary>
    public double staleAfter { get; init; } = 200;

    /// <summary>What made the condition fire last time, for diagnostics.</summary>
    public string? LastCause { get; private set; }

    /// <summary>The condition sequence for <see cref="DriveTask.DoUntil(IEnumerable{bool})"/>.</summary>
    /// <returns>A sequence yielding false while the way is clear and true when it is not.</returns>
    /// <exception cref="ArgumentOutOfRangeException"><see cref="distThres"/> or <see cref="staleAfter"/> out of range.</exception>
    /// <exception cref="InvalidOperationException">No pilot.</exception>
    public IEnumerable<bool> Get()
    {
        RequireFinite(distThres, nameof(distThres), "mm");
        if (distThres <= 0)
        {
            throw ParameterRange.OutOfRange(nameof(distThres), distThres, $"ObstacleCloseCheck.distThres must be positive (mm); it is {distThres}");
        }

        ParameterRange.Require(staleAfter, nameof(staleAfter), 1, 60000, "ObstacleCloseCheck.staleAfter must be between 1 and 60000 ms");

        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Poll(pilot));
    }

    private IEnumerable<bool> Poll(PilotBase pilot)
    {
        long staleNs = (long)(staleAfter * DriveClock.NanosecondsPerMillisecond);
        while (true)
        {
            ObstacleReading r = pilot.ReadObstacle();
            long age = pilot.Clock.Timestamp - r.Timestamp;
            string? cause =
                !r.Valid ? "no obstacle reading" :
                double.IsNaN(r.Distance) ? "the obstacle reading is not a number" :
                age > staleNs ? $"the obstacle reading is {age / 1e6:0.#} ms old" :
                r.Distance < distThres ? $"obstacle at {r.Distance:0} mm < {distThres:0} mm" :
                null;
            if (cause is not null)
            {
                LastCause = cause;
                yield return true;
                yield break;
            }

            yield return false;
        }
    }
}
