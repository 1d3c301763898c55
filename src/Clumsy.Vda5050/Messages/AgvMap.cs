using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>A map stored on the vehicle, as the state's <c>maps</c> lists it (§6.10.6, §6.7.2).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class AgvMap
{
    /// <summary>The map's id, as the nodes' <c>mapId</c> and <c>agvPosition.mapId</c> name it.</summary>
    [JsonPropertyName("mapId")]
    public string MapId { get; set; } = "";

    /// <summary>The map's version.</summary>
    [JsonPropertyName("mapVersion")]
    public string MapVersion { get; set; } = "";

    /// <summary>Additional information on the map.</summary>
    [JsonPropertyName("mapDescription")]
    public string? MapDescription { get; set; }

    /// <summary><c>ENABLED</c> (in use; at most one version of a map id) or <c>DISABLED</c>.</summary>
    [JsonPropertyName("mapStatus")]
    public string MapStatus { get; set; } = "ENABLED";
}
