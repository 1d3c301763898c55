namespace Clumsy.Sim.Fleet;

/// <summary>What the <c>fleet</c> command runs.</summary>
/// <remarks><b>Threads.</b> Immutable; any thread.</remarks>
internal sealed record FleetOptions
{
    /// <summary>The serial numbers, one vehicle each.</summary>
    public IReadOnlyList<string> Serials { get; init; } = ["sim1", "sim2", "sim3"];

    /// <summary>The manufacturer in topics and headers.</summary>
    public string Manufacturer { get; init; } = "Clumsy";

    /// <summary>The first topic level.</summary>
    public string InterfaceName { get; init; } = "uagv";

    /// <summary>The protocol version in headers.</summary>
    public string ProtocolVersion { get; init; } = "2.1.0";

    /// <summary>An external broker; null to start the embedded one.</summary>
    public Uri? Broker { get; init; }

    /// <summary>The embedded broker's port on 127.0.0.1.</summary>
    public int BrokerPort { get; init; } = 1883;

    /// <summary>The vehicles' watchdog timeout; null for the configuration's <c>DriveTaskTimeout</c>.</summary>
    public TimeSpan? WatchdogTimeout { get; init; }

    /// <summary>The map every vehicle is on.</summary>
    public string MapId { get; init; } = "map";

    /// <summary>A private CA (PEM) for a <c>mqtts://</c> broker (<c>--ca</c>); null: the system's trust.</summary>
    public string? CaCertificateFile { get; init; }

    /// <summary>Start poses by serial (<c>--map</c>); null: vehicle i at (0, 3·(i−1)) m heading +x.</summary>
    public FleetMap? Map { get; init; }

    /// <summary>
    /// Run the vehicles on a virtual clock held to <see cref="Pace"/> × the wall clock (<c>--virtual-time</c>):
    /// their control loops tick exactly on time whatever the host does, so tests on a loaded machine
    /// see no lateness and no watchdog stop; MQTT and the master stay in real time.
    /// </summary>
    public bool VirtualTime { get; init; }

    /// <summary>With <see cref="VirtualTime"/>: how many times as fast as the wall clock the vehicles' time goes (<c>--pace</c>). Default 1.</summary>
    public double Pace { get; init; } = 1;
}
