namespace ClumsyCore;

/// <summary>
/// A movement that holds the vehicle still until the way ahead has been clear — a valid, fresh
/// obstacle reading farther than <see cref="distClear"/> — for <see cref="holdTime"/>; then it ends.
/// The usual step after an <see cref="ObstacleCloseCheck"/> stop, before resuming the segment.
/// </summary>
/// <example><code>DriveTask.WaitDriveTask(new WaitForClearance { distClear = 400, holdTime = 1000 }.Get());</code></example>
public sealed class WaitForClearance : MovementDefinition
{
    /// <summary>The distance beyond which the way counts as clear, mm. Required; finite and positive.</summary>
    public double distClear { get; init; } = double.NaN;

    /// <summary>How long it must stay clear, ms. Default 1000; 0 – 600000.</summary>
    public double holdTime { get; init; } = 1000;

    /// <summary>How old a reading may be and still count, ms. Default 200; 1 – 60000.</summary>
    public double staleAfter { get; init; } = 200;

    /// <summary>Give up after this long, ms (the movement then throws <see cref="TimeoutException"/>); 0 waits forever. Default 0.</summary>
    public double timeout { get; init; }

    /// <summary>The movement sequence.</summary>
    /// <returns>A sequence that ends once the way has been clear for <see cref="holdTime"/>.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A parameter out of range.</exception>
    public IEnumerable<bool> Get()
    {
        RequireFinite(distClear, nameof(distClear), "mm");
        if (distClear <= 0)
        {
            throw ParameterRange.OutOfRange(nameof(distClear), distClear, "WaitForClearance.distClear must be positive (mm)");
        }

        ParameterRange.Require(holdTime, nameof(holdTime), 0, 600000, "WaitForClearance.holdTime must be between 0 and 600000 ms");
        ParameterRange.Require(staleAfter, nameof(staleAfter), 1, 60000, "WaitForClearance.staleAfter must be between 1 and 60000 ms");
        ParameterRange.Require(timeout, nameof(timeout), 0, 86400000, "WaitForClearance.timeout must be between 0 and 86400000 ms (0: no timeout)");

        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Run(pilot));
    }

    private IEnumerable<bool> Run(PilotBase pilot)
    {
        DObject drive = pilot.DObject;
        long ms = DriveClock.NanosecondsPerMillisecond;
        long start = pilot.Clock.Timestamp;
        long clearSince = long.MinValue;
        for (int cycle = 0; ; cycle++)
        {
            drive.Set(0, drive.Read().Angle);
            long now = pilot.Clock.Timestamp;
            ObstacleReading r = pilot.ReadObstacle();
            bool clear = r.Valid && !double.IsNaN(r.Distance) && now - r.Timestamp <= (long)(staleAfter * ms) && r.Distance > distClear;
            if (!clear)
            {
                clearSince = long.MinValue;
            }
            else if (clearSince == long.MinValue)
            {
                clearSince = now;
            }

            if (cycle > 0 && clearSince != long.MinValue && now - clearSince >= (long)(holdTime * ms))
            {
                yield break;
            }

            if (timeout > 0 && now - start >= (long)(timeout * ms))
            {
                throw new TimeoutException($"WaitForClearance: the way did not clear (> {distClear:0} mm for {holdTime:0} ms) within {timeout:0} ms.");
            }

            yield return true;
        }
    }
}
