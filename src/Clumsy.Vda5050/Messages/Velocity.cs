using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
