using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
