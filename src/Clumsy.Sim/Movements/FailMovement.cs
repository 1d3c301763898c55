using ClumsyCore;

namespace Clumsy.Sim;

/// <summary>
/// A deliberately failing movement for the example missions: it drives straight on at
/// <see cref="speed"/> (0: stands) for <see cref="after"/> ms, then throws
/// <see cref="InvalidOperationException"/> with <see cref="message"/> from <c>MoveNext()</c>.
/// </summary>
internal sealed class FailMovement : MovementDefinition
{
    /// <summary>The exception's message; not empty.</summary>
    public string message { get; init; } = string.Empty;

    /// <summary>Wheel speed until it throws, mm/s; within ±5000.</summary>
    public double speed { get; init; }

    /// <summary>How long to run before throwing, ms; 0 – 600 000 (0: on the first tick).</summary>
    public double after { get; init; }

    /// <summary>The movement sequence.</summary>
    /// <returns>The sequence.</returns>
    /// <exception cref="ArgumentException">The message is empty.</exception>
    /// <exception cref="ArgumentOutOfRangeException">A parameter is out of range.</exception>
    public IEnumerable<bool> Get()
    {
        if (string.IsNullOrWhiteSpace(message))
        {
            throw ParameterRange.Invalid(nameof(message), "FailMovement.message must not be empty");
        }

        TestMovementChecks.Speed(speed, nameof(speed));
        TestMovementChecks.Range(after, nameof(after), 0, 600_000);
        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Run(pilot, message, speed, after));
    }

    private static IEnumerable<bool> Run(PilotBase pilot, string message, double speed, double afterMs)
    {
        DObject drive = pilot.DObject;
        DriveClock clock = pilot.Clock;
        long failAt = clock.Timestamp + (long)(afterMs * DriveClock.NanosecondsPerMillisecond);
        while (true)
        {
            if (clock.Timestamp >= failAt)
            {
                throw new InvalidOperationException(message);
            }

            drive.Set(speed, drive.Read().Angle);
            yield return true;
        }
    }
}
