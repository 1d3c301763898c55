using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>An information entry (§6.10.4).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Info
{
    /// <summary>Type of the information.</summary>
    [JsonPropertyName("infoType")]
    public string InfoType { get; set; } = "";

    /// <summary>References.</summary>
    [JsonPropertyName("infoReferences")]
    public IList<Reference>? InfoReferences { get; set; }

    /// <summary>Description.</summary>
    [JsonPropertyName("infoDescription")]
    public string? InfoDescription { get; set; }

    /// <summary>DEBUG or INFO.</summary>
    [JsonPropertyName("infoLevel")]
    public InfoLevel InfoLevel { get; set; }
}
