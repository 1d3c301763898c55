using ClumsyCore;

namespace Clumsy.Sim;

/// <summary>
/// A stop condition that fires once <see cref="timeout"/> has passed on the vehicle's clock since it
/// was first polled: <c>driveTask.DoUntil(new TimeoutCheck { timeout = 5000 }.Get())</c> bounds how long
/// a movement may take.
/// </summary>
/// <example><code>
/// var driveTask = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing { ... }.Follow());
/// int id = driveTask.DoUntil(new TimeoutCheck { timeout = 20000 }.Get());
/// bool timedOut = driveTask.Wait() == id;
/// </code></example>
public sealed class TimeoutCheck : MovementDefinition
{
    /// <summary>How long until the condition fires, ms. Required; 1 – 86 400 000 (a day).</summary>
    public double timeout { get; init; } = double.NaN;

    /// <summary>The condition sequence for <see cref="DriveTask.DoUntil(IEnumerable{bool})"/>.</summary>
    /// <returns>A sequence yielding false until the time is up, then true.</returns>
    /// <exception cref="ArgumentOutOfRangeException"><see cref="timeout"/> out of range.</exception>
    /// <exception cref="InvalidOperationException">No pilot.</exception>
    public IEnumerable<bool> Get()
    {
        RequireFinite(timeout, nameof(timeout), "ms");
        ParameterRange.Require(timeout, nameof(timeout), 1, 86400000, "TimeoutCheck.timeout must be between 1 and 86400000 ms");

        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Poll(pilot.Clock, (long)(timeout * DriveClock.NanosecondsPerMillisecond)));
    }

    private static IEnumerable<bool> Poll(DriveClock clock, long timeoutNs)
    {
        long end = clock.Timestamp + timeoutNs;
        while (clock.Timestamp < end)
        {
            yield return false;
        }

        yield return true;
    }
}
