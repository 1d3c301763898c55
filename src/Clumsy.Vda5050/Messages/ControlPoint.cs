using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
