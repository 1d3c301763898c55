using ClumsyCore;

namespace Clumsy.Vda5050;

/// <summary>The parameters of a <see cref="Vda5050Vehicle"/>. Protocol-facing values (capabilities) are in metres and radians; driving values are in Clumsy's millimetres.</summary>
/// <remarks><b>Threads.</b> Immutable once made; any thread.</remarks>
public sealed record Vda5050VehicleOptions
{
    /// <summary>Manufacturer of the AGV, as in headers and topics. Default <c>Clumsy</c>.</summary>
    public string Manufacturer { get; init; } = "Clumsy";

    /// <summary>Serial number of the AGV (A–Z a–z 0–9 _ . : -). Required.</summary>
    public required string SerialNumber { get; init; }

    /// <summary>What the vehicle can do with an order; its map and tolerances.</summary>
    public VehicleCapabilities Capabilities { get; init; } = new();

    /// <summary>Cruising speed on an edge, mm/s, unless the edge's <c>maxSpeed</c> is lower. Default 600; up to <see cref="SteeringLineFollowing.MaxBaseSpeed"/>.</summary>
    public double Speed { get; init; } = 600;

    /// <summary>
    /// Whether each edge runs with a <see cref="ProtectiveFieldCheck"/> (the stopping distance at the
    /// current speed): an obstacle in it stops the vehicle, which reports <c>fieldViolation</c> and
    /// drives the edge on once the way has been clear for <see cref="ClearHoldTime"/>. Default true.
    /// </summary>
    public bool ProtectiveField { get; init; } = true;

    /// <summary>Beyond this the way counts as clear again after a field violation, mm. Default 1000.</summary>
    public double ClearDistance { get; init; } = 1000;

    /// <summary>How long the way must stay clear before the vehicle drives on. Default 1 s.</summary>
    public TimeSpan ClearHoldTime { get; init; } = TimeSpan.FromSeconds(1);

    /// <summary>How often the pose is sampled for <c>velocity</c> and <c>driving</c>. Default 50 ms; 5 ms – 1 s.</summary>
    public TimeSpan MonitorInterval { get; init; } = TimeSpan.FromMilliseconds(50);

    /// <summary>
    /// How often the pose is sampled while the vehicle brakes with nothing driving it (after a
    /// <c>startPause</c>, a <c>cancelOrder</c> or a stop): the moment it stands is reported this much
    /// after it happens at most, instead of <see cref="MonitorInterval"/>. Default 5 ms; 5 ms – 1 s,
    /// and never slower than <see cref="MonitorInterval"/>.
    /// </summary>
    public TimeSpan BrakingMonitorInterval { get; init; } = TimeSpan.FromMilliseconds(5);

    /// <summary>
    /// The state's <c>newBaseRequest</c> turns true when the vehicle drives with an unreleased horizon
    /// ahead and at most this distance of released base left (straight from node to node), mm: the
    /// master's cue to release more before the vehicle slows for the decision point. Default 3000; 0 – 1e6 (0: never).
    /// </summary>
    public double NewBaseRequestDistance { get; init; } = 3000;

    /// <summary>Below this speed (mm/s) and <see cref="StandstillTurnRate"/> the vehicle counts as standing. Default 5.</summary>
    public double StandstillSpeed { get; init; } = 5;

    /// <summary>Below this turn rate (rad/s) and <see cref="StandstillSpeed"/> the vehicle counts as standing. Default 0.01.</summary>
    public double StandstillTurnRate { get; init; } = 0.01;

    /// <summary>Where the DriveTasks of edges run; null for a thread per task (the engine's default).</summary>
    public DriveTaskScheduler? Scheduler { get; init; }

    /// <summary>The operating mode reported. Default AUTOMATIC.</summary>
    public OperatingMode OperatingMode { get; init; } = OperatingMode.Automatic;

    /// <summary>How long a simulated <c>pick</c> or <c>drop</c> takes. Default 2 s; 0 – 10 min.</summary>
    public TimeSpan LoadHandlingTime { get; init; } = TimeSpan.FromSeconds(2);

    /// <summary>Width of the vehicle for the factsheet, mm. Default 800 (the simulator's).</summary>
    public double Width { get; init; } = 800;

    /// <summary>Length of the vehicle for the factsheet, mm. Default 1600 (the simulator's overhangs and wheelbase).</summary>
    public double Length { get; init; } = 1600;

    /// <summary>Height of the vehicle for the factsheet, mm. Default 500.</summary>
    public double Height { get; init; } = 500;

    /// <summary>
    /// Reads the battery for the state; called under the vehicle's lock, must be quick and thread-safe.
    /// Default: a vehicle without battery telemetry (the simulator), reported as 100 %, not charging.
    /// </summary>
    public Func<BatteryState> Battery { get; init; } = static () => new BatteryState { BatteryCharge = 100, Charging = false };

    /// <summary>Throws when an option is out of range.</summary>
    /// <exception cref="ArgumentException">The message names the option.</exception>
    public void ThrowIfInvalid()
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(Manufacturer, nameof(Manufacturer));
        ArgumentException.ThrowIfNullOrWhiteSpace(SerialNumber, nameof(SerialNumber));
        if (SerialNumber.Any(c => !(char.IsAsciiLetterOrDigit(c) || c is '_' or '.' or ':' or '-')))
        {
            throw new ArgumentException($"SerialNumber '{SerialNumber}' may hold only A-Z a-z 0-9 _ . : - (§6.3).", nameof(SerialNumber));
        }

        if (!(Speed > 0 && Speed <= SteeringLineFollowing.MaxBaseSpeed))
        {
            throw new ArgumentException($"Speed must be above 0 and at most {SteeringLineFollowing.MaxBaseSpeed} mm/s; it is {Speed}.", nameof(Speed));
        }

        if (MonitorInterval < TimeSpan.FromMilliseconds(5) || MonitorInterval > TimeSpan.FromSeconds(1))
        {
            throw new ArgumentException($"MonitorInterval must be between 5 ms and 1 s; it is {MonitorInterval}.", nameof(MonitorInterval));
        }

        if (BrakingMonitorInterval < TimeSpan.FromMilliseconds(5) || BrakingMonitorInterval > TimeSpan.FromSeconds(1))
        {
            throw new ArgumentException($"BrakingMonitorInterval must be between 5 ms and 1 s; it is {BrakingMonitorInterval}.", nameof(BrakingMonitorInterval));
        }

        if (!(NewBaseRequestDistance >= 0 && NewBaseRequestDistance <= 1e6))
        {
            throw new ArgumentException($"NewBaseRequestDistance must be between 0 and 1e6 mm; it is {NewBaseRequestDistance}.", nameof(NewBaseRequestDistance));
        }

        if (!(StandstillSpeed > 0) || !(StandstillTurnRate > 0))
        {
            throw new ArgumentException("StandstillSpeed and StandstillTurnRate must be positive.", nameof(StandstillSpeed));
        }

        if (!(Width > 0) || !(Length > 0) || !(Height > 0))
        {
            throw new ArgumentException("Width, Length and Height must be positive (mm).", nameof(Width));
        }

        ArgumentNullException.ThrowIfNull(Capabilities, nameof(Capabilities));
        if (!(ClearDistance > 0) || ClearHoldTime < TimeSpan.Zero || ClearHoldTime > TimeSpan.FromMinutes(10))
        {
            throw new ArgumentException("ClearDistance must be positive (mm) and ClearHoldTime between 0 and 10 min.", nameof(ClearDistance));
        }

        if (LoadHandlingTime < TimeSpan.Zero || LoadHandlingTime > TimeSpan.FromMinutes(10))
        {
            throw new ArgumentException($"LoadHandlingTime must be between 0 and 10 min; it is {LoadHandlingTime}.", nameof(LoadHandlingTime));
        }

        if (Capabilities.NodeActionTypes is null || Capabilities.EdgeActionTypes is null)
        {
            throw new ArgumentException("Capabilities.NodeActionTypes and Capabilities.EdgeActionTypes must not be null (an empty set: no such actions).", nameof(Capabilities));
        }

        if (Capabilities.NodeActionTypes.FirstOrDefault(t => !OrderActionRunner.Types.Contains(t)) is string unknownNode)
        {
            throw new ArgumentException($"Capabilities.NodeActionTypes lists {unknownNode}, which this vehicle does not perform; it performs {string.Join(", ", OrderActionRunner.Types)}.", nameof(Capabilities));
        }

        if (Capabilities.EdgeActionTypes.FirstOrDefault(t => !OrderActionRunner.Types.Contains(t)) is string unknownEdge)
        {
            throw new ArgumentException($"Capabilities.EdgeActionTypes lists {unknownEdge}, which this vehicle does not perform; it performs {string.Join(", ", OrderActionRunner.Types)}.", nameof(Capabilities));
        }

        if (Capabilities.ZoneSetId is "")
        {
            throw new ArgumentException("Capabilities.ZoneSetId must be null (no zones) or a zone set's id, not empty.", nameof(Capabilities));
        }

        if (string.IsNullOrWhiteSpace(Capabilities.MapId) || string.IsNullOrWhiteSpace(Capabilities.MapVersion))
        {
            throw new ArgumentException($"Capabilities.MapId and Capabilities.MapVersion must name the vehicle's map and its version; they are '{Capabilities.MapId}' and '{Capabilities.MapVersion}'.", nameof(Capabilities));
        }

        if (Capabilities.Height is double h && !(h is > 0 and < 1e3))
        {
            throw new ArgumentException($"Capabilities.Height must be a positive number of metres (or null: Height); it is {h}.", nameof(Capabilities));
        }

        ArgumentNullException.ThrowIfNull(Battery, nameof(Battery));
    }
}
