namespace ClumsyCore;

/// <summary>
/// Base for movements: a movement is an iterator with one <c>yield return</c> per control cycle,
/// run by <see cref="DriveTask"/>. Each cycle it reads the vehicle through <see cref="Pilot"/>
/// and writes its drives; it yields <c>true</c> while it goes on (the value is informational for
/// movements; for stop conditions, <c>true</c> means "stop now"), and returns when it is done.
/// </summary>
/// <remarks>
/// <para>A movement finds its vehicle through <see cref="PilotBase.Default"/> unless
/// <see cref="Pilot"/> is set. Its sequence method (for example <c>Follow()</c>) checks the
/// parameters at once, throwing before anything moves, and returns a sequence bound to that
/// pilot, so a DriveTask runs it on the pilot's clock and reports to the pilot.</para>
/// <para>A movement never sleeps or blocks: it yields and is called again one interval later.
/// Its <c>finally</c> blocks run exactly once, when the DriveTask disposes it, on every exit path.
/// Instances are plain parameter holders; each call of the sequence method makes an independent
/// sequence.</para>
/// </remarks>
public abstract class MovementDefinition
{
    /// <summary>The vehicle to drive; null means <see cref="PilotBase.Default"/> at the time the sequence is made.</summary>
    public PilotBase? Pilot { get; init; }

    /// <summary>The pilot this movement drives: <see cref="Pilot"/> or the default.</summary>
    /// <returns>The pilot.</returns>
    /// <exception cref="InvalidOperationException">No pilot was given and there is no default pilot.</exception>
    protected PilotBase ResolvePilot() => Pilot ?? PilotBase.Default ?? throw new InvalidOperationException(
        $"{GetType().Name}: no vehicle to drive. Set PilotBase.Default or give the movement a Pilot.");

    /// <summary>Binds an iterator to its pilot, so a DriveTask runs it on that pilot.</summary>
    /// <param name="pilot">The pilot.</param>
    /// <param name="sequence">The iterator.</param>
    /// <returns>The bound sequence.</returns>
    protected static IEnumerable<bool> Bind(PilotBase pilot, IEnumerable<bool> sequence)
    {
        ArgumentNullException.ThrowIfNull(pilot);
        return pilot.Bind(sequence);
    }

    /// <summary>Throws when <paramref name="value"/> is NaN or infinite.</summary>
    /// <param name="value">The value.</param>
    /// <param name="name">The parameter's name.</param>
    /// <param name="unit">Its unit, for the message.</param>
    /// <exception cref="ArgumentOutOfRangeException">The value is not finite.</exception>
    protected void RequireFinite(double value, string name, string unit) =>
        ParameterRange.RequireFinite(value, GetType().Name, name, unit);

    /// <summary>Throws when <paramref name="value"/> is not within [<paramref name="min"/>, <paramref name="max"/>] (NaN included).</summary>
    /// <param name="value">The value.</param>
    /// <param name="name">The parameter's name.</param>
    /// <param name="min">The least value allowed.</param>
    /// <param name="max">The largest value allowed.</param>
    /// <param name="unit">Its unit, for the message.</param>
    /// <exception cref="ArgumentOutOfRangeException">The value is out of range; the message names the movement, the parameter and the range.</exception>
    protected void RequireRange(double value, string name, double min, double max, string unit) =>
        ParameterRange.Require(value, GetType().Name, name, min, max, unit);
}
