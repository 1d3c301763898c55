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
    /// command only every <paramref name="rewriteEvery"/> control cycles and otherwise just ticking,
    /// so that keep-alives hold the controller's timeout off in between. (A motor the controller
    /// stopped by its timeout — the host stalled — starts again at the next write.)
    /// </summary>
    /// <param name="speed">mm/s.</param>
    /// <param name="duration">How long.</param>
    /// <param name="started">Called once, after the first control cycle wrote the command.</param>
    /// <param name="rewriteEvery">Cycles between writes of the command, at least 1.</param>
    /// <returns>The movement, bound to this pilot.</returns>
    public IEnumerable<bool> Cruise(double speed, TimeSpan duration, Action? started = null, int rewriteEvery = 25)
    {
        ArgumentOutOfRangeException.ThrowIfNegativeOrZero(rewriteEvery);
        return Bind(CruiseCore(speed, duration, started, rewriteEvery));
    }

    private IEnumerable<bool> CruiseCore(double speed, TimeSpan duration, Action? started, int rewriteEvery)
    {
        long end = Clock.Timestamp + DriveClock.ToNanoseconds(duration);
        try
        {
            DObject.Set(speed, 0);
            yield return true;
            started?.Invoke();
            for (int cycle = 1; Clock.Timestamp < end; cycle++)
            {
                if (cycle % rewriteEvery == 0)
                {
                    DObject.Set(speed, 0);
                }

                yield return true;
            }
        }
        finally
        {
            DObject.Set(0, 0);
        }
    }
}
