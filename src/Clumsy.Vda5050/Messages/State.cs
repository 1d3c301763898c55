using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The <c>state</c> message (§6.10), AGV to master control. Lengths in metres, angles in radians.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>). A
/// <c>Vda5050Vehicle</c> hands out a fresh copy for every snapshot.</remarks>
public sealed class State : Vda5050Message
{
    /// <summary>The current or last order; "" when there was none.</summary>
    [JsonPropertyName("orderId")]
    public string OrderId { get; set; } = "";

    /// <summary>The last accepted order update; 0 when there was none.</summary>
    [JsonPropertyName("orderUpdateId")]
    public long OrderUpdateId { get; set; }

    /// <summary>The zone set in use; omitted when zones are not used.</summary>
    [JsonPropertyName("zoneSetId")]
    public string? ZoneSetId { get; set; }

    /// <summary>The last node reached (or the one the AGV stands on); "" when none.</summary>
    [JsonPropertyName("lastNodeId")]
    public string LastNodeId { get; set; } = "";

    /// <summary>Sequence id of <see cref="LastNodeId"/>; 0 when none.</summary>
    [JsonPropertyName("lastNodeSequenceId")]
    public long LastNodeSequenceId { get; set; }

    /// <summary>The nodes still to traverse, base and horizon; empty when idle.</summary>
    [JsonPropertyName("nodeStates")]
    public IList<NodeState> NodeStates { get; set; } = [];

    /// <summary>The edges still to traverse, base and horizon; empty when idle.</summary>
    [JsonPropertyName("edgeStates")]
    public IList<EdgeState> EdgeStates { get; set; } = [];

    /// <summary>Whether the AGV is driving or rotating.</summary>
    [JsonPropertyName("driving")]
    public bool Driving { get; set; }

    /// <summary>Whether the AGV is paused (instant action or a button).</summary>
    [JsonPropertyName("paused")]
    public bool? Paused { get; set; }

    /// <summary>True when the AGV nears the end of its base and wants more.</summary>
    [JsonPropertyName("newBaseRequest")]
    public bool? NewBaseRequest { get; set; }

    /// <summary>Distance driven past <see cref="LastNodeId"/>, m.</summary>
    [JsonPropertyName("distanceSinceLastNode")]
    public double? DistanceSinceLastNode { get; set; }

    /// <summary>Where the AGV is.</summary>
    [JsonPropertyName("agvPosition")]
    public AgvPosition? AgvPosition { get; set; }

    /// <summary>The AGV's velocity in its own frame.</summary>
    [JsonPropertyName("velocity")]
    public Velocity? Velocity { get; set; }

    /// <summary>The loads on the AGV; null (omitted) when it cannot tell, empty when unloaded.</summary>
    [JsonPropertyName("loads")]
    public IList<Load>? Loads { get; set; }

    /// <summary>Every action of the current order and every instant action since.</summary>
    [JsonPropertyName("actionStates")]
    public IList<ActionState> ActionStates { get; set; } = [];

    /// <summary>The battery.</summary>
    [JsonPropertyName("batteryState")]
    public BatteryState BatteryState { get; set; } = new();

    /// <summary>Who controls the AGV.</summary>
    [JsonPropertyName("operatingMode")]
    public OperatingMode OperatingMode { get; set; }

    /// <summary>The active errors; empty when none.</summary>
    [JsonPropertyName("errors")]
    public IList<Vda5050Error> Errors { get; set; } = [];

    /// <summary>Information for visualisation and debugging only.</summary>
    [JsonPropertyName("information")]
    public IList<Info>? Information { get; set; }

    /// <summary>The safety state.</summary>
    [JsonPropertyName("safetyState")]
    public SafetyState SafetyState { get; set; } = new();
}

/// <summary>A node still to traverse.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class NodeState
{
    /// <summary>Node identification.</summary>
    [JsonPropertyName("nodeId")]
    public string NodeId { get; set; } = "";

    /// <summary>Its sequence id in the order.</summary>
    [JsonPropertyName("sequenceId")]
    public long SequenceId { get; set; }

    /// <summary>Additional information on the node.</summary>
    [JsonPropertyName("nodeDescription")]
    public string? NodeDescription { get; set; }

    /// <summary>True: base; false: horizon.</summary>
    [JsonPropertyName("released")]
    public bool Released { get; set; }

    /// <summary>Where the node is (optional).</summary>
    [JsonPropertyName("nodePosition")]
    public NodeStatePosition? NodePosition { get; set; }
}

/// <summary>A node's position as the state reports it, m and rad.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class NodeStatePosition
{
    /// <summary>X, m.</summary>
    [JsonPropertyName("x")]
    public double X { get; set; }

    /// <summary>Y, m.</summary>
    [JsonPropertyName("y")]
    public double Y { get; set; }

    /// <summary>Orientation, rad.</summary>
    [JsonPropertyName("theta")]
    public double? Theta { get; set; }

    /// <summary>The map.</summary>
    [JsonPropertyName("mapId")]
    public string MapId { get; set; } = "";
}

/// <summary>An edge still to traverse.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class EdgeState
{
    /// <summary>Edge identification.</summary>
    [JsonPropertyName("edgeId")]
    public string EdgeId { get; set; } = "";

    /// <summary>Its sequence id in the order.</summary>
    [JsonPropertyName("sequenceId")]
    public long SequenceId { get; set; }

    /// <summary>Additional information on the edge.</summary>
    [JsonPropertyName("edgeDescription")]
    public string? EdgeDescription { get; set; }

    /// <summary>True: base; false: horizon.</summary>
    [JsonPropertyName("released")]
    public bool Released { get; set; }

    /// <summary>The path the AGV takes (optional).</summary>
    [JsonPropertyName("trajectory")]
    public Trajectory? Trajectory { get; set; }
}

/// <summary>The AGV's position on a map, m and rad.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class AgvPosition
{
    /// <summary>X, m.</summary>
    [JsonPropertyName("x")]
    public double X { get; set; }

    /// <summary>Y, m.</summary>
    [JsonPropertyName("y")]
    public double Y { get; set; }

    /// <summary>Orientation, rad in [−π, π].</summary>
    [JsonPropertyName("theta")]
    public double Theta { get; set; }

    /// <summary>The map the position is on.</summary>
    [JsonPropertyName("mapId")]
    public string MapId { get; set; } = "";

    /// <summary>Additional information on the map.</summary>
    [JsonPropertyName("mapDescription")]
    public string? MapDescription { get; set; }

    /// <summary>Whether the position is initialised.</summary>
    [JsonPropertyName("positionInitialized")]
    public bool PositionInitialized { get; set; }

    /// <summary>Quality of the localisation, 0 – 1.</summary>
    [JsonPropertyName("localizationScore")]
    public double? LocalizationScore { get; set; }

    /// <summary>Deviation range of the position, m.</summary>
    [JsonPropertyName("deviationRange")]
    public double? DeviationRange { get; set; }
}

/// <summary>The AGV's velocity in its own frame (x forward), m/s and rad/s.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Velocity
{
    /// <summary>Along the AGV's x axis, m/s.</summary>
    [JsonPropertyName("vx")]
    public double? Vx { get; set; }

    /// <summary>Along the AGV's y axis, m/s.</summary>
    [JsonPropertyName("vy")]
    public double? Vy { get; set; }

    /// <summary>Turning rate about z, rad/s.</summary>
    [JsonPropertyName("omega")]
    public double? Omega { get; set; }
}

/// <summary>A load on the AGV.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Load
{
    /// <summary>Identification of the load.</summary>
    [JsonPropertyName("loadId")]
    public string? LoadId { get; set; }

    /// <summary>Type of the load.</summary>
    [JsonPropertyName("loadType")]
    public string? LoadType { get; set; }

    /// <summary>Which load position carries it.</summary>
    [JsonPropertyName("loadPosition")]
    public string? LoadPosition { get; set; }

    /// <summary>Weight, kg.</summary>
    [JsonPropertyName("weight")]
    public double? Weight { get; set; }
}

/// <summary>The state of one action.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ActionState
{
    /// <summary>The action's id.</summary>
    [JsonPropertyName("actionId")]
    public string ActionId { get; set; } = "";

    /// <summary>The action's type (informational).</summary>
    [JsonPropertyName("actionType")]
    public string? ActionType { get; set; }

    /// <summary>Additional information on the action.</summary>
    [JsonPropertyName("actionDescription")]
    public string? ActionDescription { get; set; }

    /// <summary>Where the action stands.</summary>
    [JsonPropertyName("actionStatus")]
    public ActionStatus ActionStatus { get; set; }

    /// <summary>What came of it.</summary>
    [JsonPropertyName("resultDescription")]
    public string? ResultDescription { get; set; }
}

/// <summary>The battery.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class BatteryState
{
    /// <summary>State of charge, %.</summary>
    [JsonPropertyName("batteryCharge")]
    public double BatteryCharge { get; set; }

    /// <summary>Voltage, V.</summary>
    [JsonPropertyName("batteryVoltage")]
    public double? BatteryVoltage { get; set; }

    /// <summary>Health, % (0 – 100).</summary>
    [JsonPropertyName("batteryHealth")]
    public int? BatteryHealth { get; set; }

    /// <summary>Whether it is charging.</summary>
    [JsonPropertyName("charging")]
    public bool Charging { get; set; }

    /// <summary>Estimated reach, m.</summary>
    [JsonPropertyName("reach")]
    public long? Reach { get; set; }
}

/// <summary>An error the AGV reports (§6.10.5).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Vda5050Error
{
    /// <summary>Type of the error, e.g. <c>validationError</c>, <see cref="ErrorTypes"/>.</summary>
    [JsonPropertyName("errorType")]
    public string ErrorType { get; set; } = "";

    /// <summary>References that help to find the cause (headerId, topic, orderId, nodeId, …).</summary>
    [JsonPropertyName("errorReferences")]
    public IList<Reference> ErrorReferences { get; set; } = [];

    /// <summary>What went wrong, in words.</summary>
    [JsonPropertyName("errorDescription")]
    public string? ErrorDescription { get; set; }

    /// <summary>How to approach it.</summary>
    [JsonPropertyName("errorHint")]
    public string? ErrorHint { get; set; }

    /// <summary>WARNING: self-resolving; FATAL: needs a human.</summary>
    [JsonPropertyName("errorLevel")]
    public ErrorLevel ErrorLevel { get; set; }

    /// <summary>The value of the reference with this key, or null.</summary>
    /// <param name="key">A reference key, e.g. <c>orderId</c>.</param>
    /// <returns>Its value, or null when there is no such reference.</returns>
    public string? Ref(string key) => ErrorReferences.FirstOrDefault(r => r.ReferenceKey == key)?.ReferenceValue;
}

/// <summary>A key/value reference of an error or an information.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Reference
{
    /// <summary>Creates an empty reference (for the serializer).</summary>
    public Reference()
    {
    }

    /// <summary>Creates a reference.</summary>
    /// <param name="key">The reference key.</param>
    /// <param name="value">The value.</param>
    public Reference(string key, string value)
    {
        ReferenceKey = key;
        ReferenceValue = value;
    }

    /// <summary>What is referenced, e.g. <c>nodeId</c>.</summary>
    [JsonPropertyName("referenceKey")]
    public string ReferenceKey { get; set; } = "";

    /// <summary>Its value.</summary>
    [JsonPropertyName("referenceValue")]
    public string ReferenceValue { get; set; } = "";
}

/// <summary>An information entry (§6.10.4).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Info
{
    /// <summary>Type of the information.</summary>
    [JsonPropertyName("infoType")]
    public string InfoType { get; set; } = "";

    /// <summary>References.</summary>
    [JsonPropertyName("infoReferences")]
    public IList<Reference>? InfoReferences { get; set; }

    /// <summary>Description.</summary>
    [JsonPropertyName("infoDescription")]
    public string? InfoDescription { get; set; }

    /// <summary>DEBUG or INFO.</summary>
    [JsonPropertyName("infoLevel")]
    public InfoLevel InfoLevel { get; set; }
}

/// <summary>The safety state.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class SafetyState
{
    /// <summary>Acknowledge type of an active e-stop, or NONE.</summary>
    [JsonPropertyName("eStop")]
    public EStop EStop { get; set; }

    /// <summary>Whether a protective field is violated.</summary>
    [JsonPropertyName("fieldViolation")]
    public bool FieldViolation { get; set; }
}

/// <summary>Status of an action (§6.11). <c>PAUSED</c> is in the protocol text although the 2.1.0 state schema lacks it.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<ActionStatus>))]
public enum ActionStatus
{
    /// <summary>Received, waiting to be triggered.</summary>
    [JsonStringEnumMemberName("WAITING")]
    Waiting,

    /// <summary>Being prepared.</summary>
    [JsonStringEnumMemberName("INITIALIZING")]
    Initializing,

    /// <summary>Running.</summary>
    [JsonStringEnumMemberName("RUNNING")]
    Running,

    /// <summary>Paused.</summary>
    [JsonStringEnumMemberName("PAUSED")]
    Paused,

    /// <summary>Done.</summary>
    [JsonStringEnumMemberName("FINISHED")]
    Finished,

    /// <summary>Failed or cancelled.</summary>
    [JsonStringEnumMemberName("FAILED")]
    Failed,
}

/// <summary>Level of an error.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<ErrorLevel>))]
public enum ErrorLevel
{
    /// <summary>Self-resolving; the AGV is ready to start.</summary>
    [JsonStringEnumMemberName("WARNING")]
    Warning,

    /// <summary>The AGV is not in running condition; a human has to intervene.</summary>
    [JsonStringEnumMemberName("FATAL")]
    Fatal,
}

/// <summary>Level of an information.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<InfoLevel>))]
public enum InfoLevel
{
    /// <summary>For debugging.</summary>
    [JsonStringEnumMemberName("DEBUG")]
    Debug,

    /// <summary>For visualisation.</summary>
    [JsonStringEnumMemberName("INFO")]
    Info,
}

/// <summary>Who controls the AGV (§6.10.6, operating modes).</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<OperatingMode>))]
public enum OperatingMode
{
    /// <summary>Under full control of the master control.</summary>
    [JsonStringEnumMemberName("AUTOMATIC")]
    Automatic,

    /// <summary>Master control, speed from the HMI.</summary>
    [JsonStringEnumMemberName("SEMIAUTOMATIC")]
    Semiautomatic,

    /// <summary>Driven by hand.</summary>
    [JsonStringEnumMemberName("MANUAL")]
    Manual,

    /// <summary>Service mode.</summary>
    [JsonStringEnumMemberName("SERVICE")]
    Service,

    /// <summary>Being taught.</summary>
    [JsonStringEnumMemberName("TEACHIN")]
    Teachin,
}

/// <summary>Acknowledge type of an e-stop.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<EStop>))]
public enum EStop
{
    /// <summary>No e-stop active.</summary>
    [JsonStringEnumMemberName("NONE")]
    None,

    /// <summary>Auto-acknowledgeable (bumper, protective field).</summary>
    [JsonStringEnumMemberName("AUTOACK")]
    AutoAck,

    /// <summary>Acknowledged by hand at the vehicle.</summary>
    [JsonStringEnumMemberName("MANUAL")]
    Manual,

    /// <summary>Facility e-stop, acknowledged remotely.</summary>
    [JsonStringEnumMemberName("REMOTE")]
    Remote,
}

/// <summary>The error types Clumsy reports.</summary>
/// <remarks><b>Threads.</b> Constants; any thread.</remarks>
public static class ErrorTypes
{
    /// <summary>A malformed message (§6.6.4.1): not valid against the schema, or a broken structure.</summary>
    public const string ValidationError = "validationError";

    /// <summary>An order the vehicle cannot perform (§6.6.4.2), or a new order while one runs.</summary>
    public const string OrderError = "orderError";

    /// <summary>An order update the vehicle refuses (§6.6.4.3): stale, or not a continuation.</summary>
    public const string OrderUpdateError = "orderUpdateError";

    /// <summary>cancelOrder without an order (§6.6.3.2).</summary>
    public const string NoOrderToCancel = "noOrderToCancel";

    /// <summary>The vehicle was stopped by its safety chain (watchdog, DriveStop) or its movement failed during an order (FATAL).</summary>
    public const string SafetyStop = "safetyStop";

    /// <summary>The vehicle ended an edge but is not within the end node's deviation (FATAL).</summary>
    public const string NodeNotReached = "nodeNotReached";

    /// <summary>An obstacle in the protective field stopped the vehicle on an edge (WARNING while it lasts).</summary>
    public const string FieldViolation = "fieldViolation";

    /// <summary>A node action that failed (a drop without a load).</summary>
    public const string ActionFailed = "actionFailed";

    /// <summary>An instant action the vehicle does not know, or cannot perform now.</summary>
    public const string InstantActionError = "instantActionError";
}
