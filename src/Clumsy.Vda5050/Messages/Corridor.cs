using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
