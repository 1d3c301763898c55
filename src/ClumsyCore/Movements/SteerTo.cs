namespace ClumsyCore;

/// <summary>
/// A movement that turns the drive wheel to <see cref="angle"/> with the vehicle standing still,
/// and ends once the measured steering angle is within <see cref="tolerance"/> — the usual step
/// before starting a movement whose first command is a sharp steering angle.
/// </summary>
/// <example><code>DriveTask.WaitDriveTask(new SteerTo { angle = 0.3 }.Get());</code></example>
public sealed class SteerTo : MovementDefinition
{
    /// <summary>The steering angle to reach, rad. Required; within ±π/2.</summary>
    public double angle { get; init; } = double.NaN;

    /// <summary>How close is close enough, rad. Default 0.01; 0.0001 – 0.5.</summary>
    public double tolerance { get; init; } = 0.01;

    /// <summary>Give up after this long, ms (the movement then throws <see cref="TimeoutException"/>). Default 5000; 1 – 600000.</summary>
    public double timeout { get; init; } = 5000;

    /// <summary>The movement sequence.</summary>
    /// <returns>A sequence that ends when the wheel is at the angle.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A parameter out of range.</exception>
    public IEnumerable<bool> Get()
    {
        RequireFinite(angle, nameof(angle), "rad");
        ParameterRange.Require(angle, nameof(angle), -Math.PI / 2, Math.PI / 2, "SteerTo.angle must be within ±π/2 rad");
        ParameterRange.Require(tolerance, nameof(tolerance), 0.0001, 0.5, "SteerTo.tolerance must be between 0.0001 and 0.5 rad");
        ParameterRange.Require(timeout, nameof(timeout), 1, 600000, "SteerTo.timeout must be between 1 and 600000 ms");

        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Run(pilot));
    }

    private IEnumerable<bool> Run(PilotBase pilot)
    {
        DObject drive = pilot.DObject;
        long giveUp = pilot.Clock.Timestamp + (long)(timeout * DriveClock.NanosecondsPerMillisecond);
        for (int cycle = 0; ; cycle++)
        {
            drive.Set(0, angle);
            double measured = pilot.ReadSteeringAngle();
            if (cycle > 0 && Math.Abs(measured - angle) <= tolerance)
            {
                yield break; // one control cycle at least, even when the wheel is already there
            }

            if (pilot.Clock.Timestamp >= giveUp)
            {
                throw new TimeoutException($"SteerTo: the wheel reached {measured:0.###} rad, not {angle:0.###} rad ±{tolerance}, within {timeout} ms.");
            }

            yield return true;
        }
    }
}
