using ClumsyCore;

namespace Clumsy.Hosting;

/// <summary>
/// One vehicle of a host: its pilot (with its watchdog) and its queue, registered by
/// <c>AddClumsyVehicle</c> and resolved by name (a keyed service) or, for the first vehicle added,
/// without a key.
/// </summary>
/// <remarks>
/// <para><b>Life.</b> The host's vehicle service creates it when the host starts — the pilot's watchdog
/// and the queue's thread start then — and, when the host stops, zeroes its drives before any hosted
/// service stops. The service container disposes it with the host: the queue first, then the pilot.</para>
/// <para><b>Threads.</b> Every member may be called from any thread (see <see cref="PilotBase"/> and
/// <see cref="SimpleAgvInterface"/> for theirs).</para>
/// </remarks>
public sealed class ClumsyVehicle : IDisposable
{
    /// <summary>Whether the vehicle has been disposed (0 or 1).</summary>
    private int _disposed;

    /// <summary>Creates the vehicle around a pilot and a queue on its clock; takes ownership of both.</summary>
    /// <param name="name">The vehicle's name (its service key).</param>
    /// <param name="pilot">The pilot.</param>
    /// <param name="queue">The queue, on the pilot's clock.</param>
    /// <exception cref="ArgumentNullException">An argument is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="name"/> is empty, or the queue runs on another clock than the pilot.</exception>
    public ClumsyVehicle(string name, PilotBase pilot, SimpleAgvInterface queue)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(name);
        ArgumentNullException.ThrowIfNull(pilot);
        ArgumentNullException.ThrowIfNull(queue);
        if (!ReferenceEquals(pilot.Clock, queue.Clock))
        {
            throw new ArgumentException($"Vehicle '{name}': the queue runs on another clock than pilot '{pilot.Name}'; give it the pilot's clock.", nameof(queue));
        }

        Name = name;
        Pilot = pilot;
        Queue = queue;
    }

    /// <summary>The vehicle's name: the key it is registered with.</summary>
    public string Name { get; }

    /// <summary>The pilot: drives, pose, <see cref="PilotBase.DriveStop"/>, the watchdog.</summary>
    public PilotBase Pilot { get; }

    /// <summary>The vehicle's queue of rows of actions, on the pilot's clock.</summary>
    public SimpleAgvInterface Queue { get; }

    /// <summary>The clock the pilot, its DriveTasks and the queue run on.</summary>
    public DriveClock Clock => Pilot.Clock;

    /// <summary>Stops and disposes the queue, then the pilot (which zeroes its drives and stops its watchdog).</summary>
    public void Dispose()
    {
        if (Interlocked.Exchange(ref _disposed, 1) != 0)
        {
            return;
        }

        try
        {
            Queue.Dispose();
        }
        finally
        {
            Pilot.Dispose();
        }
    }

    /// <summary>Formats the vehicle for logs.</summary>
    /// <returns>The name and the pilot.</returns>
    public override string ToString() => $"Vehicle '{Name}': {Pilot}";
}
