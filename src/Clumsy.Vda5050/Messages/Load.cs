using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
