using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim;

/// <summary>
/// A deliberately broken movement for the example missions: it drives straight on at
/// <see cref="speed"/> for <see cref="after"/> ms, then blocks inside <c>MoveNext()</c> for
/// <see cref="duration"/> ms (on the vehicle's clock, so virtual time moves meanwhile) — what a
/// movement must never do. The pilot's <c>SecurityCheck</c> watchdog stops the vehicle.
/// </summary>
internal sealed class StallMovement : MovementDefinition
{
    /// <summary>Wheel speed while driving and when the stall begins, mm/s; within ±5000.</summary>
    public double speed { get; init; } = 500;

    /// <summary>How long to drive before stalling, ms; 0 – 600 000.</summary>
    public double after { get; init; } = 1000;

    /// <summary>How long <c>MoveNext()</c> blocks, ms; 1 – 600 000.</summary>
    public double duration { get; init; } = double.NaN;

    /// <summary>The movement sequence.</summary>
    /// <returns>The sequence.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A parameter is out of range.</exception>
    public IEnumerable<bool> Get()
    {
        TestMovementChecks.Speed(speed, nameof(speed));
        TestMovementChecks.Range(after, nameof(after), 0, 600_000);
        TestMovementChecks.Range(duration, nameof(duration), 1, 600_000);
        PilotBase pilot = ResolvePilot();
        return Bind(pilot, Run(pilot, speed, after, duration));
    }

    private static IEnumerable<bool> Run(PilotBase pilot, double speed, double afterMs, double durationMs)
    {
        DObject drive = pilot.DObject;
        DriveClock clock = pilot.Clock;
        long stallAt = clock.Timestamp + (long)(afterMs * DriveClock.NanosecondsPerMillisecond);
        while (clock.Timestamp < stallAt)
        {
            drive.Set(speed, drive.Read().Angle);
            yield return true;
        }

        drive.Set(speed, drive.Read().Angle);
        clock.Sleep(TimeSpan.FromMilliseconds(durationMs)); // the bug under test: blocking inside MoveNext
        drive.Set(speed, drive.Read().Angle);               // the late write: refused once the watchdog has stopped the task
        yield return true;
        drive.Set(0, drive.Read().Angle);
    }
}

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

/// <summary>The range checks of the test movements.</summary>
internal static class TestMovementChecks
{
    /// <summary>Throws unless <paramref name="value"/> is a speed within ±5000 mm/s.</summary>
    public static void Speed(double value, string name)
    {
        if (!(Math.Abs(value) <= SteeringLineFollowing.MaxBaseSpeed))
        {
            throw ParameterRange.OutOfRange(name, value, string.Create(CultureInfo.InvariantCulture, $"{name} must be a finite speed within ±{SteeringLineFollowing.MaxBaseSpeed} mm/s; it is {value}"));
        }
    }

    /// <summary>Throws unless <paramref name="value"/> is within [<paramref name="min"/>, <paramref name="max"/>] ms.</summary>
    public static void Range(double value, string name, double min, double max)
    {
        if (!(value >= min && value <= max))
        {
            throw ParameterRange.OutOfRange(name, value, string.Create(CultureInfo.InvariantCulture, $"{name} must be between {min} and {max} ms; it is {value}"), min, max);
        }
    }
}
