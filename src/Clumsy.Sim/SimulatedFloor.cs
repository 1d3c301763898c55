namespace Clumsy.Sim;

/// <summary>
/// A floor shared by simulated vehicles: each vehicle on it sees the others' bodies with its obstacle
/// sensor and collides with them, as it does with its own <see cref="Obstacle"/>s. A fleet that drives
/// into itself is not a fleet.
/// </summary>
/// <remarks>
/// <para><b>Bodies.</b> A vehicle's body is its footprint rectangle (rear overhang + wheelbase + front
/// overhang long, <see cref="SimulatedVehicleOptions.Width"/> wide) at its true pose. Each vehicle
/// publishes its pose to the floor whenever its physics advances (at every reading and command, so at
/// least once per control cycle of a running movement); the others read that published pose. A
/// vehicle nobody reads and nothing commands does not move, so its published pose stays true.</para>
/// <para><b>Threads.</b> Thread-safe. A vehicle reads the others' published poses under a small lock
/// of each, which is never held while another lock is taken, so vehicles reading each other at the
/// same moment cannot deadlock.</para>
/// </remarks>
public sealed class SimulatedFloor
{
    private readonly Lock _lock = new();
    private SimulatedVehicle[] _vehicles = [];

    /// <summary>The vehicles on the floor.</summary>
    public IReadOnlyList<SimulatedVehicle> Vehicles => Snapshot;

    /// <summary>The vehicles on the floor as an array (iterated without allocating).</summary>
    internal SimulatedVehicle[] Snapshot => Volatile.Read(ref _vehicles);

    /// <summary>Puts a vehicle on the floor: from now on it and the others see each other.</summary>
    /// <param name="vehicle">The vehicle; it may be on one floor only.</param>
    /// <exception cref="ArgumentNullException"><paramref name="vehicle"/> is null.</exception>
    /// <exception cref="InvalidOperationException">The vehicle is already on a floor (this or another).</exception>
    public void Add(SimulatedVehicle vehicle)
    {
        ArgumentNullException.ThrowIfNull(vehicle);
        lock (_lock)
        {
            vehicle.JoinFloor(this);
            Volatile.Write(ref _vehicles, [.. _vehicles, vehicle]);
        }
    }
}
