using System.Text.Json;
using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The <c>order</c> message (§6.6), master control to AGV: a graph of nodes and edges, base then horizon. Lengths in metres, angles in radians.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class Order : Vda5050Message
{
    /// <summary>Order identification, shared by all updates of one order.</summary>
    [JsonPropertyName("orderId")]
    public string OrderId { get; set; } = "";

    /// <summary>Order update identification, unique per <see cref="OrderId"/> (uint32).</summary>
    [JsonPropertyName("orderUpdateId")]
    public long OrderUpdateId { get; set; }

    /// <summary>Zone set to use; optional.</summary>
    [JsonPropertyName("zoneSetId")]
    public string? ZoneSetId { get; set; }

    /// <summary>The nodes, in the order they are traversed.</summary>
    [JsonPropertyName("nodes")]
    public IList<Node> Nodes { get; set; } = [];

    /// <summary>The edges, in the order they are traversed; one fewer than <see cref="Nodes"/>.</summary>
    [JsonPropertyName("edges")]
    public IList<Edge> Edges { get; set; } = [];
}

/// <summary>A node of an order.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Node
{
    /// <summary>Node identification.</summary>
    [JsonPropertyName("nodeId")]
    public string NodeId { get; set; } = "";

    /// <summary>Position in the order's sequence: even for nodes (0, 2, 4, …).</summary>
    [JsonPropertyName("sequenceId")]
    public long SequenceId { get; set; }

    /// <summary>Additional information on the node.</summary>
    [JsonPropertyName("nodeDescription")]
    public string? NodeDescription { get; set; }

    /// <summary>True: part of the base; false: part of the horizon.</summary>
    [JsonPropertyName("released")]
    public bool Released { get; set; }

    /// <summary>Where the node is; optional in the protocol, required by a Clumsy vehicle.</summary>
    [JsonPropertyName("nodePosition")]
    public NodePosition? NodePosition { get; set; }

    /// <summary>Actions to execute on the node; empty when none.</summary>
    [JsonPropertyName("actions")]
    public IList<VdaAction> Actions { get; set; } = [];
}

/// <summary>A node's position on a map (§6.6.6): metres and radians.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class NodePosition
{
    /// <summary>X on the map, m.</summary>
    [JsonPropertyName("x")]
    public double X { get; set; }

    /// <summary>Y on the map, m.</summary>
    [JsonPropertyName("y")]
    public double Y { get; set; }

    /// <summary>Absolute orientation of the AGV on the node, rad in [−π, π]; null when free.</summary>
    [JsonPropertyName("theta")]
    public double? Theta { get; set; }

    /// <summary>Radius within which the node counts as traversed, m; 0 or absent: the vehicle's own tolerance.</summary>
    [JsonPropertyName("allowedDeviationXY")]
    public double? AllowedDeviationXY { get; set; }

    /// <summary>How far the orientation may be from <see cref="Theta"/>, rad; 0 or absent: the vehicle's own tolerance.</summary>
    [JsonPropertyName("allowedDeviationTheta")]
    public double? AllowedDeviationTheta { get; set; }

    /// <summary>The map the position is on.</summary>
    [JsonPropertyName("mapId")]
    public string MapId { get; set; } = "";

    /// <summary>Additional information on the map.</summary>
    [JsonPropertyName("mapDescription")]
    public string? MapDescription { get; set; }
}

/// <summary>An edge of an order: a directed connection from <see cref="StartNodeId"/> to <see cref="EndNodeId"/>.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Edge
{
    /// <summary>Edge identification.</summary>
    [JsonPropertyName("edgeId")]
    public string EdgeId { get; set; } = "";

    /// <summary>Position in the order's sequence: odd for edges (1, 3, 5, …).</summary>
    [JsonPropertyName("sequenceId")]
    public long SequenceId { get; set; }

    /// <summary>Additional information on the edge.</summary>
    [JsonPropertyName("edgeDescription")]
    public string? EdgeDescription { get; set; }

    /// <summary>True: part of the base; false: part of the horizon.</summary>
    [JsonPropertyName("released")]
    public bool Released { get; set; }

    /// <summary>The node the edge starts at.</summary>
    [JsonPropertyName("startNodeId")]
    public string StartNodeId { get; set; } = "";

    /// <summary>The node the edge ends at.</summary>
    [JsonPropertyName("endNodeId")]
    public string EndNodeId { get; set; } = "";

    /// <summary>Permitted maximum speed on the edge, m/s.</summary>
    [JsonPropertyName("maxSpeed")]
    public double? MaxSpeed { get; set; }

    /// <summary>Permitted maximum height of vehicle and load, m.</summary>
    [JsonPropertyName("maxHeight")]
    public double? MaxHeight { get; set; }

    /// <summary>Permitted minimum height of the load handling device, m.</summary>
    [JsonPropertyName("minHeight")]
    public double? MinHeight { get; set; }

    /// <summary>Orientation of the AGV on the edge, rad.</summary>
    [JsonPropertyName("orientation")]
    public double? Orientation { get; set; }

    /// <summary><c>GLOBAL</c> or <c>TANGENTIAL</c> (the default).</summary>
    [JsonPropertyName("orientationType")]
    public string? OrientationType { get; set; }

    /// <summary>Direction at junctions for line-guided vehicles.</summary>
    [JsonPropertyName("direction")]
    public string? Direction { get; set; }

    /// <summary>Whether rotation is allowed on the edge.</summary>
    [JsonPropertyName("rotationAllowed")]
    public bool? RotationAllowed { get; set; }

    /// <summary>Maximum rotation speed, rad/s.</summary>
    [JsonPropertyName("maxRotationSpeed")]
    public double? MaxRotationSpeed { get; set; }

    /// <summary>Length of the path, m.</summary>
    [JsonPropertyName("length")]
    public double? Length { get; set; }

    /// <summary>The path as a NURBS; absent: the vehicle's own path.</summary>
    [JsonPropertyName("trajectory")]
    public Trajectory? Trajectory { get; set; }

    /// <summary>Boundaries within which the vehicle may deviate from its path.</summary>
    [JsonPropertyName("corridor")]
    public Corridor? Corridor { get; set; }

    /// <summary>Actions active while the edge is traversed; empty when none.</summary>
    [JsonPropertyName("actions")]
    public IList<VdaAction> Actions { get; set; } = [];
}

/// <summary>A NURBS path (§6.6.6); control points in metres.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Trajectory
{
    /// <summary>Degree of the NURBS, at least 1.</summary>
    [JsonPropertyName("degree")]
    public double Degree { get; set; } = 1;

    /// <summary>Knot values in [0, 1]; as many as control points + degree + 1.</summary>
    [JsonPropertyName("knotVector")]
    public IList<double> KnotVector { get; set; } = [];

    /// <summary>Control points, start and end point included.</summary>
    [JsonPropertyName("controlPoints")]
    public IList<ControlPoint> ControlPoints { get; set; } = [];
}

/// <summary>A NURBS control point.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ControlPoint
{
    /// <summary>X, m.</summary>
    [JsonPropertyName("x")]
    public double X { get; set; }

    /// <summary>Y, m.</summary>
    [JsonPropertyName("y")]
    public double Y { get; set; }

    /// <summary>Weight; default 1.</summary>
    [JsonPropertyName("weight")]
    public double? Weight { get; set; }
}

/// <summary>Corridor of an edge (§6.6.5), m.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Corridor
{
    /// <summary>Width to the left of the path, m.</summary>
    [JsonPropertyName("leftWidth")]
    public double LeftWidth { get; set; }

    /// <summary>Width to the right of the path, m.</summary>
    [JsonPropertyName("rightWidth")]
    public double RightWidth { get; set; }

    /// <summary><c>KINEMATICCENTER</c> (default) or <c>CONTOUR</c>.</summary>
    [JsonPropertyName("corridorRefPoint")]
    public string? CorridorRefPoint { get; set; }
}

/// <summary>An action of a node, an edge or an instantActions message (§6.8).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class VdaAction
{
    /// <summary>The action's type, e.g. <c>pick</c>, <c>startPause</c>.</summary>
    [JsonPropertyName("actionType")]
    public string ActionType { get; set; } = "";

    /// <summary>Unique id of the action, matched by its <see cref="ActionState"/>.</summary>
    [JsonPropertyName("actionId")]
    public string ActionId { get; set; } = "";

    /// <summary>Additional information on the action.</summary>
    [JsonPropertyName("actionDescription")]
    public string? ActionDescription { get; set; }

    /// <summary>What else may happen while it runs.</summary>
    [JsonPropertyName("blockingType")]
    public BlockingType BlockingType { get; set; }

    /// <summary>Parameters of the action.</summary>
    [JsonPropertyName("actionParameters")]
    public IList<ActionParameter>? ActionParameters { get; set; }
}

/// <summary>One parameter of an action: a key and a value of any JSON type.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ActionParameter
{
    /// <summary>The key, e.g. <c>duration</c>.</summary>
    [JsonPropertyName("key")]
    public string Key { get; set; } = "";

    /// <summary>The value: array, boolean, number, string or object.</summary>
    [JsonPropertyName("value")]
    public JsonElement Value { get; set; }
}

/// <summary>An action's blocking type (§6.6.6).</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<BlockingType>))]
public enum BlockingType
{
    /// <summary>Allows driving and other actions.</summary>
    [JsonStringEnumMemberName("NONE")]
    None,

    /// <summary>Allows other actions but not driving.</summary>
    [JsonStringEnumMemberName("SOFT")]
    Soft,

    /// <summary>The only action allowed at that time.</summary>
    [JsonStringEnumMemberName("HARD")]
    Hard,
}
