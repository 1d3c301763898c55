using ClumsyCore;

namespace SerialVehicle;

/// <summary>
/// A vehicle with one steering-wheel drive and no sensors wired in: its pose stays where it was set
/// and the way ahead reads clear. A real vehicle reads its localisation and its scanner here.
/// </summary>
/// <remarks>Thread-safe, as <see cref="PilotBase"/> requires of its readers.</remarks>
public sealed class SerialPilot : PilotBase
{
    /// <summary>Creates the pilot, on real time, with its drive (<see cref="PilotBase.DObject"/>).</summary>
    /// <param name="name">The pilot's name.</param>
    public SerialPilot(string name = "serial-vehicle")
        : base(name, DriveClock.RealTime)
    {
        AddDrive("drive");
    }

    /// <inheritdoc/>
    public override Pose ReadPose() => new(0, 0, 0, Clock.Timestamp);

    /// <inheritdoc/>
    public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, true);

    /// <summary>
    /// A movement: drives at <paramref name="speed"/> for <paramref name="duration"/>, writing the
    /// command once and then only ticking, so the controller's timeout is held off by keep-alives.
    /// </summary>
    /// <param name="speed">mm/s.</param>
    /// <param name="duration">How long.</param>
    /// <param name="started">Called once, after the first control cycle wrote the command.</param>
    /// <returns>The movement, bound to this pilot.</returns>
    public IEnumerable<bool> Cruise(double speed, TimeSpan duration, Action? started = null) => Bind(CruiseCore(speed, duration, started));

    private IEnumerable<bool> CruiseCore(double speed, TimeSpan duration, Action? started)
    {
        long end = Clock.Timestamp + DriveClock.ToNanoseconds(duration);
        try
        {
            DObject.Set(speed, 0);
            yield return true;
            started?.Invoke();
            while (Clock.Timestamp < end)
            {
                yield return true;
            }
        }
        finally
        {
            DObject.Set(0, 0);
        }
    }
}
