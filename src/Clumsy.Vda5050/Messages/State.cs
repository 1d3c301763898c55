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

    /// <summary>The maps stored on the vehicle (§6.10.6; §6.7.2: an empty array means no maps are available); omitted when unknown.</summary>
    [JsonPropertyName("maps")]
    public IList<AgvMap>? Maps { get; set; }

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
