using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Timing limits, s.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Timing
{
    /// <summary>Minimum interval between orders, s.</summary>
    [JsonPropertyName("minOrderInterval")]
    public double MinOrderInterval { get; set; }

    /// <summary>Minimum interval between states, s.</summary>
    [JsonPropertyName("minStateInterval")]
    public double MinStateInterval { get; set; }

    /// <summary>Default interval between states, s.</summary>
    [JsonPropertyName("defaultStateInterval")]
    public double? DefaultStateInterval { get; set; }

    /// <summary>Default interval between visualization messages, s.</summary>
    [JsonPropertyName("visualizationInterval")]
    public double? VisualizationInterval { get; set; }
}
