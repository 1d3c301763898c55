using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
