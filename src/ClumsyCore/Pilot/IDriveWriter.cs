namespace ClumsyCore;

/// <summary>
/// A drive output of a vehicle (for a steering-wheel AGV: a wheel's speed and steering angle),
/// registered with a <see cref="PilotBase"/> so that <see cref="PilotBase.DriveStop"/> and the
/// watchdog can zero it.
/// </summary>
/// <remarks>
/// Implementations must make <see cref="Zero"/> safe to call from any thread at any time, and
/// must never throw from <see cref="IsZero"/> or <see cref="LastWriteTimestamp"/>. Derive from
/// <see cref="DriveWriter"/> to get the pilot's no-late-write guarantee for free.
/// </remarks>
public interface IDriveWriter
{
    /// <summary>A name for logs and errors.</summary>
    string Name { get; }

    /// <summary>Whether every output of this writer is zero.</summary>
    bool IsZero { get; }

    /// <summary>When a command was last written, on the pilot's clock (for the watchdog's rule (b)).</summary>
    long LastWriteTimestamp { get; }

    /// <summary>Sets every output to zero.</summary>
    void Zero();
}
