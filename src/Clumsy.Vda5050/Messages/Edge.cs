using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
